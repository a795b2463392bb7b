"""Progress bars for the long checks and counts: tqdm on stderr where it is installed, else
nothing (callers test for None). Off a terminal it redraws every 30 s, so a CI log stays short."""
from __future__ import annotations

import concurrent.futures
import sys
from collections.abc import Callable, Hashable, Iterable
from typing import TYPE_CHECKING, TypeVar

if TYPE_CHECKING:
    from tqdm import tqdm


Item = TypeVar("Item", bound=Hashable)
Result = TypeVar("Result")


def bar(total: float, what: str, unit: str = "run", bar_format: str | None = None) -> tqdm | None:
    try:
        from tqdm import tqdm
    except ImportError:
        return None
    return tqdm(total=total, desc=what, unit=unit, file=sys.stderr, dynamic_ncols=True, bar_format=bar_format,
                mininterval=1.0 if sys.stderr.isatty() else 30.0)


def map_with_bar(fn: Callable[[Item], Result], items: Iterable[Item], jobs: int, what: str) -> dict[Item, Result]:
    """fn over items on `jobs` threads (each runs a process, so threads suffice), with a bar
    of what is done; {item: its result}."""
    items = list(items)
    results: dict[Item, Result] = {}
    shown = bar(len(items), what)
    with concurrent.futures.ThreadPoolExecutor(jobs) as pool:
        futures = {pool.submit(fn, item): item for item in items}
        for fut in concurrent.futures.as_completed(futures):
            results[futures[fut]] = fut.result()
            if shown is not None:
                shown.update()
    if shown is not None:
        shown.close()
    return results
