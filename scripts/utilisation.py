#!/usr/bin/env python3
"""Where the threads of a multi-thread build spent their time, read from a task trace of the
real binary (omp/trace/task_trace.cpp, clang builds): per thread, the time it ran a task, the
time it waited (taskwait, taskgroup, barrier) and the time it spent outside any parallel region
of the build; and, over the build's window cut into equal bins, how many threads were busy.

The scaling model (predict.py) predicts multi-thread times from a 1-thread graph; this reads
what a real 2-thread (or P-thread) run did, so that a gap between a variant and P x its
1-thread speed can be placed: at the top of the tree (idle at the start), in the tail, or
spread through the build (every thread busy, each slower: memory, layout).

  utilisation.py TRACE.csv [--builds 2] [--bins 20] [--json OUT]
  utilisation.py --variant V --scene FILE [--threads 2] [--compiler clang] [--json OUT]
      (runs one traced build process, a warm-up and one timed build, then reads it)

Busy time includes the trace tool's own cost per event (predict.py's calibration measures it),
so a busy fraction is an upper bound on useful work; waits are not inflated by it.
"""
from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

from sbvhlib import machine as machinelib
from sbvhlib import paths, traced_build
from sbvhlib.files import write_json_atomic

# ompt_sync_region_t
SYNC_KINDS = {1: "barrier", 2: "barrier", 3: "barrier", 4: "barrier", 5: "taskwait", 6: "taskgroup",
              7: "reduction", 8: "barrier", 9: "barrier", 10: "barrier"}
BEGIN, END = 1, 2


class TraceError(Exception):
    pass


def read_trace(path: Path) -> dict[int, list[tuple]]:
    """Thread -> its records (t_ns, event, a, b, c, d) in time order."""
    threads: dict[int, list[tuple]] = {}
    versioned = columns = False
    try:
        f = open(path)
    except OSError as e:
        raise TraceError(f"{path}: cannot open the trace ({e.strerror})")
    with f:
        for n, line in enumerate(f, 1):
            line = line.rstrip("\n")
            if not line:
                continue
            if line.startswith("#"):
                versioned = versioned or line.startswith("# sbvh task trace v2")
                continue
            if not versioned:
                raise TraceError(f"{path}:{n}: not a task trace of omp/trace/task_trace.cpp "
                                 "(no '# sbvh task trace v2' line)")
            if not columns:
                if line != "thread,t_ns,event,a,b,c,d,site":
                    raise TraceError(f"{path}:{n}: unexpected column line '{line}'")
                columns = True
                continue
            parts = line.split(",")
            try:
                thread, t, ev, a, b, c, d = int(parts[0]), int(parts[1]), parts[2], *map(int, parts[3:7])
            except (ValueError, IndexError):
                raise TraceError(f"{path}:{n}: malformed record '{line}'")
            rows = threads.setdefault(thread, [])
            if rows and t < rows[-1][0]:
                raise TraceError(f"{path}:{n}: time goes backwards on thread {thread}")
            rows.append((t, ev, a, b, c, d))
    if not columns:
        raise TraceError(f"{path}: no trace records")
    return threads


def build_window(threads: dict[int, list[tuple]], builds: int) -> tuple[int, int, int]:
    """The last build's (start, end) in ns and the initial thread: from the first top-level
    parallel region after the process's (builds - 1) longest gaps between top-level regions
    (each build begins with its serial set-up) to the end of the last one, as sbvh-model reads it."""
    initial = None
    for th, rows in threads.items():
        for t, ev, a, b, c, d in rows:
            if ev == "implicit" and a == BEGIN and (initial is None or t < initial[0]):
                initial = (t, th, c)
            if ev == "implicit":
                break
    if initial is None:
        raise TraceError("no initial task in the trace")
    _, init_thread, init_task = initial
    begins, ends = {}, {}
    for t, ev, a, b, c, d in threads[init_thread]:
        if ev == "parallel_begin" and a == init_task:
            begins[b] = t
        elif ev == "parallel_end" and b == init_task and a in begins:
            ends[a] = t
    regions = sorted((begins[r], ends[r]) for r in ends)
    if len(regions) < builds:
        raise TraceError(f"fewer top-level parallel regions ({len(regions)}) than builds ({builds})")
    gaps = sorted(((regions[k][0] - regions[k - 1][1], k) for k in range(1, len(regions))), reverse=True)
    start = max([0] + [k for _, k in gaps[:builds - 1]])
    return regions[start][0], regions[-1][1], init_thread


def utilisation(path: Path, builds: int = 2, bins: int = 20) -> dict:
    threads = read_trace(path)
    w0, w1, init_thread = build_window(threads, builds)
    span = max(1, w1 - w0)
    edges = [w0 + span * k // bins for k in range(bins + 1)]
    busy_bins = [0.0] * bins
    out_threads = {}

    def add_busy(a: int, b: int):
        a, b = max(a, w0), min(b, w1)
        k = max(0, min(bins - 1, (a - w0) * bins // span))
        while a < b:
            hi = min(b, edges[k + 1])
            busy_bins[k] += hi - a
            a, k = hi, k + 1

    for th, rows in sorted(threads.items()):
        stack: list[int | None] = []   # tasks suspended under implicit tasks (nested regions)
        cur: int | None = None
        waiting: dict[int, str] = {}   # task -> the kind of wait it is in
        acc = {"busy": 0, "outside": 0}
        waits: dict[str, int] = {}
        last = w0

        def account(t: int):
            nonlocal last
            a, b = max(last, w0), min(t, w1)
            if b > a:
                if cur is None:
                    acc["outside"] += b - a
                elif cur in waiting:
                    waits[waiting[cur]] = waits.get(waiting[cur], 0) + b - a
                else:
                    acc["busy"] += b - a
                    add_busy(a, b)
            last = max(last, t)

        for t, ev, a, b, c, d in rows:
            account(t)
            if ev == "implicit":
                if a == BEGIN:
                    stack.append(cur)
                    cur = c
                elif a == END:
                    cur = stack.pop() if stack else None
            elif ev == "schedule":
                cur = c or None
            elif ev == "sync_wait":
                if b == BEGIN:
                    waiting[d] = SYNC_KINDS.get(a, f"sync {a}")
                elif b == END:
                    waiting.pop(d, None)
        account(w1)
        out_threads[str(th)] = {"busy_ms": acc["busy"] / 1e6, "outside_ms": acc["outside"] / 1e6,
                                "waiting_ms": {k: v / 1e6 for k, v in sorted(waits.items())},
                                "initial": th == init_thread}
    n = len(out_threads)
    bin_ns = [edges[k + 1] - edges[k] for k in range(bins)]
    return {"trace": str(path), "builds": builds, "window_ms": span / 1e6, "threads": out_threads,
            "busy_threads_by_bin": [busy_bins[k] / bin_ns[k] if bin_ns[k] else 0.0 for k in range(bins)],
            "busy_fraction": sum(x["busy_ms"] for x in out_threads.values()) / (n * span / 1e6) if n else 0.0}


def traced_run(variant: str, scene: Path, threads: int, compiler: str, build: Path, trace: Path) -> dict:
    """One traced process (a warm-up and one timed build), run as predict.py runs its traces."""
    if compiler != "clang":
        raise SystemExit("utilisation.py: only the clang builds can be traced (libgomp has no OMPT)")
    s = traced_build.build_once(build, compiler, variant, scene, threads, trace)
    if s is None:
        raise SystemExit(f"utilisation.py: the traced {variant} build of {scene} timed out")
    return s


def print_summary(u: dict, label: str) -> None:
    print(f"{label}: build window {u['window_ms']:.0f} ms, busy {100 * u['busy_fraction']:.1f}% of "
          f"{len(u['threads'])} threads x window")
    for th, x in u["threads"].items():
        waits = ", ".join(f"{k} {v:.0f}" for k, v in x["waiting_ms"].items()) or "none"
        print(f"  thread {th}{' (initial)' if x['initial'] else ''}: busy {x['busy_ms']:.0f} ms, "
              f"waiting {sum(x['waiting_ms'].values()):.0f} ms ({waits}), outside a region {x['outside_ms']:.0f} ms")
    k = len(u["busy_threads_by_bin"])
    print(f"  busy threads in each {100 / k:g}% of the window: " +
          " ".join(f"{x:.2f}" for x in u["busy_threads_by_bin"]))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("trace", nargs="?", help="a task trace (CSV of omp/trace/task_trace.cpp)")
    ap.add_argument("--variant", help="trace a build of this variant (instead of reading TRACE)")
    ap.add_argument("--scene", help="with --variant: the scene (.glb)")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--compiler", default="clang")
    ap.add_argument("--build", default=str(paths.BUILD))
    ap.add_argument("--builds", type=int, default=2, help="builds in the traced process; the last is read")
    ap.add_argument("--bins", type=int, default=20)
    ap.add_argument("--json", help="write the analysis here")
    args = ap.parse_args(argv)
    if (args.trace is None) == (args.variant is None):
        raise SystemExit("utilisation.py: give a TRACE file or --variant V --scene FILE")
    if args.builds < 1 or args.bins < 1 or args.threads < 1:
        raise SystemExit("utilisation.py: --builds, --bins and --threads must be at least 1")
    report = None
    with tempfile.TemporaryDirectory(prefix="sbvh-utilisation-") as tmp:
        if args.variant:
            if not args.scene or not Path(args.scene).exists():
                raise SystemExit(f"utilisation.py: --scene {args.scene}: no such scene file")
            trace = Path(tmp) / "trace.csv"
            report = traced_run(args.variant, Path(args.scene), args.threads, args.compiler, Path(args.build), trace)
            label = f"{args.variant} {Path(args.scene).stem} {args.threads} thr."
        else:
            trace, label = Path(args.trace), args.trace
        try:
            u = utilisation(trace, args.builds, args.bins)
        except TraceError as e:
            raise SystemExit(f"utilisation.py: {e}")
    if report is not None:
        u["trace"] = None  # a temporary file, removed
        u["run"] = {"variant": args.variant, "compiler": args.compiler, "threads": args.threads,
                    "scene": paths.relative_to_root(Path(args.scene).resolve()),
                    "build_ms": report["ms"], "tree_hash": report.get("tree_hash"),
                    "machine": machinelib.machine_name(), "git": machinelib.git_info(),
                    "load_average": machinelib.load_average()}
        label += f", build {u['run']['build_ms']:.0f} ms (traced)"
    if args.json:
        write_json_atomic(Path(args.json), u)
    print_summary(u, label)
    return 0


if __name__ == "__main__":
    sys.exit(main())
