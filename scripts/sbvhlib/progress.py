"""Progress bars for the long checks and counts: tqdm on stderr where it is installed, else
nothing (callers test for None). Off a terminal it redraws every 30 s, so a CI log stays short."""
from __future__ import annotations

import sys
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from tqdm import tqdm


def bar(total: float, what: str, unit: str = "run", bar_format: str | None = None) -> tqdm | None:
    try:
        from tqdm import tqdm
    except ImportError:
        return None
    return tqdm(total=total, desc=what, unit=unit, file=sys.stderr, dynamic_ncols=True, bar_format=bar_format,
                mininterval=1.0 if sys.stderr.isatty() else 30.0)
