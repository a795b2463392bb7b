#!/usr/bin/env python3
"""The machine's throughput ceiling: what P cores give when all of them work. One 1-thread
build runs alone, then P copies of it run at once, one per core; if each copy then takes
k times as long as the one alone (shared caches, memory bandwidth, a host that clocks down or
shares the cores), a P-thread build of the same work can reach a speedup of about P / k, not
P. This measures k, and so the ceiling P / k, for the serial builder (NoOpenMP) on one scene.

It is an estimate, not a bound: the P copies hold P working sets, a P-thread build one, so
a parallel build may meet less contention than the copies do; and a build's serial parts
lower its speedup further. Read it as the speedup a perfectly parallel build of this scene
could expect on this machine (issue 12's target of 1.9x at 2 threads is judged against it).

Samples follow the sweep's rules: a sample is one process (its warm-up, then timed builds,
their median), the two arms ("alone", "together") take turns in an order shuffled afresh each
round, and every timed rep records wall, CPU, steal and foreign CPU time. A "together" sample
is the mean of its P copies' medians; it counts only when every copy ran on a CPU of its own
throughout (off-CPU time and steal below the sweep's thresholds) and beside P - 1 siblings
(foreign CPU time within the sweep's foreign threshold of (P - 1) x its wall time: less means
the copies did not overlap, more that something else ran). A disturbed sample is measured
again, at most twice a round. Every copy must build the same tree as the one alone. The one
alone is held to the sweep's slowed-host rule where it is the base (sbvhlib/host_speed.py): one
more than 1.5x slower than this machine's other result sets on the same scene file stops the
run with exit 3 and keeps no part of its round (--slow-host-ok: warn once, go on).

Usage: ceiling.py [--exe BINARY] [--scene NAME|FILE] [--copies P] [--rounds 8] [--warmup 1]
                  [--reps 1] [--out FILE] [--allow-dirty] [--results DIR] [--slow-host-ok]
Results (default): results/<machine>/ceiling/<scene>.json, rewritten atomically after every
round, so an interrupted run keeps what it measured and the same command resumes it."""
from __future__ import annotations

import argparse
import datetime
import os
import sys
import tempfile
from collections.abc import Sequence

from sbvhlib import files, host_speed, paired, paths, probe, runner, stats
from sbvhlib import machine as machinelib
from sbvhlib import scenes as scenelib
from sbvhlib.disturbance import DISTURBED, rep_disturbance
from sbvhlib.files import read_json, write_json_atomic

TIMEOUT_S = 900.0


def sibling_disturbance(rep: dict, siblings: int) -> list[str]:
    """Why one timed rep of a copy that ran beside `siblings` others does not count: it was
    off its CPU or stolen from (rep_disturbance at 1 thread, foreign time aside), or the
    CPU time of other processes during it was not that of its siblings running throughout."""
    why = rep_disturbance(dict(rep, foreign_cpu_ms=None), 1)
    wall, foreign = rep.get("wall_ms") or 0.0, rep.get("foreign_cpu_ms")
    if foreign is None:
        return why + ["no foreign CPU time recorded"]
    slack = max(DISTURBED["foreign"] * wall, DISTURBED["foreign_floor_ms"])
    expected = siblings * wall
    if foreign < expected - slack:
        why.append(f"siblings overlapped only {foreign:.0f} of {expected:.0f} ms")
    elif foreign > expected + slack:
        why.append(f"other processes {foreign - expected:.0f} ms of CPU beyond the siblings'")
    return why


def one_sample(exe: str, scene: str, copies: int, warmup: int, reps: int,
               guard: host_speed.Guard | None = None) -> dict:
    """`copies` processes of `exe build scene --threads 1` started at once (1: the one alone,
    judged by guard where one is given)."""
    with tempfile.TemporaryDirectory(prefix="ceiling-") as tmp:
        outs = [os.path.join(tmp, f"r{i}.json") for i in range(copies)]
        cmds = [[exe, "build", scene, "--threads", "1", "--warmup", str(warmup), "--reps", str(reps), "--quiet",
                 "--json", out] for out in outs]
        started = datetime.datetime.now().astimezone().isoformat(timespec="seconds")
        with probe.around() as probe_ms:
            done = runner.run_together(cmds, timeout=TIMEOUT_S)
        reports = []
        for out, f in zip(outs, done):
            report = read_json(out) if f.returncode == 0 else None
            if report is None:
                why = "timed out" if f.timed_out else f"exit {f.returncode}"
                raise SystemExit(f"ceiling.py: {exe} build {scene} failed ({why}): {f.output[-1500:]}")
            reports.append(report)
    why = []
    for report in reports:
        for rep in paired.timed_reps(report):
            why += sibling_disturbance(rep, copies - 1) if copies > 1 else rep_disturbance(rep, 1)
    values = [r["build_ms_median"] for r in reports]
    timed = [rep for r in reports for rep in paired.timed_reps(r)]
    return {"value": sum(values) / len(values), "copies_ms": values, "disturbed": bool(why), "disturbance": why[:4],
            "trees": sorted({(r.get("tree_hash"), r.get("tree_order_hash")) for r in reports}),
            **paired.usage_totals(timed), "probe_ms": probe_ms, "started": started,
            **(guard.judge(reports[0]) if guard and copies == 1 else {})}


def ceiling(alone: Sequence[float], together: Sequence[float], copies: int) -> dict:
    """P x alone / together, Hodges-Lehmann with its distribution-free 95% interval."""
    r, (lo, hi) = stats.ratio(alone, together)
    return {"slowdown": 1.0 / r, "ceiling": copies * r, "ci95": [copies * lo, copies * hi]}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--exe", help="the 1-thread binary (default: the clang NoOpenMP build)")
    ap.add_argument("--scene", default="dragon")
    ap.add_argument("--copies", type=int, help="copies run at once (default: the usable CPUs)")
    ap.add_argument("--rounds", type=int, default=8)
    ap.add_argument("--warmup", type=int, default=1)
    ap.add_argument("--reps", type=int, default=1)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--machine")
    ap.add_argument("--out")
    ap.add_argument("--allow-dirty", action="store_true", help="measure from a tree with uncommitted changes")
    ap.add_argument("--results", default=str(paths.RESULTS),
                    help="where this machine's result sets are, for the slowed-host rule (default: results/)")
    ap.add_argument("--slow-host-ok", action="store_true",
                    help="go on where the one alone says the host runs slowed (sbvhlib/host_speed.py): warn only")
    args = ap.parse_args(argv)
    exe = args.exe or str(paths.BUILD / "clang" / "base" / "sbvh-NoOpenMP")
    if not os.access(exe, os.X_OK):
        raise SystemExit(f"ceiling.py: {exe} is not an executable (build it with `make build`)")
    found, skipped = scenelib.resolve([args.scene])
    if not found:
        if args.scene in scenelib.catalog():  # a known scene that is not here: skipped, as the sweep skips it
            print(f"ceiling.py: skipped: {skipped[0][1]}", file=sys.stderr)
            return 0
        raise SystemExit(f"ceiling.py: {skipped[0][0]}: {skipped[0][1]}")
    scene = found[0]
    meta = machinelib.collect(str(paths.BUILD), (), args.machine)
    if meta["git"].get("dirty") and not args.allow_dirty:
        raise SystemExit("ceiling.py: the working tree has uncommitted changes; commit them first (or --allow-dirty)")
    copies = args.copies or meta["cpu"]["usable_cpus"]
    if copies < 2:
        raise SystemExit(f"ceiling.py: --copies must be at least 2 (got {copies})")
    out = args.out or os.path.join(args.results, meta["name"], "ceiling", f"{scene.name}.json")
    fresh = {"scene": scene.name, "scene_path": str(scene.path), "scene_sha256": files.sha256_now(scene.path),
             "exe": exe, "exe_sha256": files.sha256_of(exe),
             "copies": copies, "threads": 1, "warmup": args.warmup, "reps": args.reps, "seed": args.seed,
             "git": meta["git"], "machine": meta["name"], "cpu_model": meta["cpu_model"], "cpu": meta["cpu"],
             "rounds": []}
    # A resumed run must time the same binary (a rebuild changes its bytes) the same way.
    state = paired.resume_or_start(out, fresh, ("scene", "exe_sha256", "copies", "warmup", "reps"), "ceiling.py")

    guard = host_speed.Guard(args.results, meta["name"], scene.name, fresh["scene_sha256"], args.slow_host_ok)

    def sample(arm):
        return one_sample(exe, str(scene.path), 1 if arm == "alone" else copies, args.warmup, args.reps, guard)

    def after_round(state):
        valid = {arm: paired.valid_values(state, arm) for arm in ("alone", "together")}
        state["alone_ms"], state["together_ms"] = valid["alone"], valid["together"]
        state["result"] = ceiling(valid["alone"], valid["together"], copies) if all(valid.values()) else None
        state["same_tree"] = len({tuple(t) for r in state["rounds"] for arm in r["samples"].values()
                                  for s in arm for t in s["trees"]}) == 1
        write_json_atomic(out, state)
        res = state["result"] or {}
        lo, hi = res.get("ci95") or (float("nan"), float("nan"))
        print(f"round {len(state['rounds'])}/{args.rounds}: alone {stats.median(valid['alone'] or [float('nan')]):.0f} ms, "
              f"{copies} together {stats.median(valid['together'] or [float('nan')]):.0f} ms, ceiling "
              f"{res.get('ceiling', float('nan')):.3f} [{lo:.3f}, {hi:.3f}]", file=sys.stderr, flush=True)

    return paired.measure(state, ("alone", "together"), sample, args.rounds, args.seed, after_round, "ceiling.py",
                          ("scene", "copies", "same_tree", "result"), "the copies built different trees")


if __name__ == "__main__":
    sys.exit(main())
