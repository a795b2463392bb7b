"""Where the threads' time went in traced multi-thread builds (scripts/utilisation.py)."""
from __future__ import annotations

import os
from pathlib import Path

from .. import results as resultslib
from ..files import read_json
from ..markdown import table


def utilisation_section(results_root: str | Path) -> list[str]:
    """Traced multi-thread builds (scripts/utilisation.py, results/<machine>/utilisation/):
    per machine, scene, variant and thread count, the range over runs of how busy the threads
    were, what they waited in, and the time outside the build's parallel region."""
    groups: dict[tuple, list[dict]] = {}
    for name, folder in resultslib.machine_folders(results_root, "utilisation"):
        for f in sorted(os.listdir(folder)):
            d = read_json(os.path.join(folder, f)) if f.endswith(".json") else None
            run = (d or {}).get("run")
            if not run or not d.get("threads"):
                continue
            scene = os.path.splitext(os.path.basename(run.get("scene", "?")))[0]
            groups.setdefault((name, scene, run.get("compiler", "?"), run.get("variant", "?"),
                               int(run.get("threads", 0))), []).append(d)
    if not groups:
        return []

    def span(xs, fmt="{:.0f}"):
        lo, hi = min(xs), max(xs)
        return fmt.format(lo) if fmt.format(lo) == fmt.format(hi) else f"{fmt.format(lo)}-{fmt.format(hi)}"

    rows = []
    for (machine, scene, compiler, variant, threads), runs in sorted(groups.items()):
        kinds = sorted({k for d in runs for t in d["threads"].values() for k in t["waiting_ms"]})
        waits = "; ".join(f"{k} {span([t['waiting_ms'].get(k, 0.0) for d in runs for t in d['threads'].values()])}"
                          for k in kinds) or "none"
        firsts = [d["busy_threads_by_bin"][:max(1, len(d["busy_threads_by_bin"]) // 10)] for d in runs]
        head = [sum(b) / len(b) for b in firsts]
        outside = [d["run"]["build_ms"] - d["window_ms"] for d in runs if d["run"].get("build_ms")]
        commits = sorted({(d["run"].get("git") or {}).get("commit", "?")[:7] +
                          ("+dirty" if (d["run"].get("git") or {}).get("dirty") else "") for d in runs})
        rows.append([machine, scene, compiler, variant, threads, len(runs), span([d["window_ms"] for d in runs]),
                     span([100 * d["busy_fraction"] for d in runs], "{:.1f}%"), waits, span(head, "{:.2f}"),
                     span(outside) if outside else "-", ", ".join(commits)])
    return ["Traced multi-thread builds (`python3 scripts/utilisation.py --variant V --scene FILE --threads P`; "
            "results/<machine>/utilisation/): every nanosecond of each thread's share of the build's parallel "
            "window placed as busy (running a task), waiting (by the construct it waits in) or outside a region. "
            "Ranges over the runs; waits per thread; *busy at the start*: mean busy threads over the window's "
            "first tenth; *set-up*: the timed build minus the window (the serial set-up and compaction). Busy "
            "time includes the trace tool's own cost, so a busy share is an upper bound on useful work.", ""] + \
        table(["machine", "scene", "compiler", "variant", "threads", "runs", "window ms", "busy", "waiting ms per thread",
               "busy at the start", "set-up ms", "commit"], rows) + [""]
