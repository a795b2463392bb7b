#!/usr/bin/env python3
"""Two sbvh binaries side by side: is B slower than A? For changes that are not variants of
the registry, e.g. a reshaped base against the commit before it (issue 12's rule: the
NoOpenMP tree bit for bit the same and its 1-thread time within 2%).

Samples follow the sweep's rules: a sample is one process (`BINARY build SCENE` with its
warm-up and timed builds, the median of its timed builds), the two arms take turns in an
order shuffled afresh each round, every rep records wall, CPU, steal and foreign CPU time,
and a disturbed sample (rep_disturbance) is measured again, at most twice a round.
The verdict is the Hodges-Lehmann ratio B / A with its distribution-free 95% interval:
"within" when the whole interval lies below 1 + margin, "slower" when it lies above it,
else "not resolved". Both arms must build the same tree (tree_hash, the structure); whether
they also numbered its nodes alike (tree_order_hash) is recorded as same_order, since a
variant with parallel recursion numbers them differently from run to run. Where an arm is the
base at 1 thread, its samples are held to the sweep's slowed-host rule (sbvhlib/host_speed.py):
one more than 1.5x slower than this machine's other result sets on the same scene file stops
the run with exit 3 and keeps no part of its round (--slow-host-ok: warn once, go on).

Either arm may be a commit instead of a binary (--a-commit REV, --b-commit REV): its variant
(--variant, default NoOpenMP) is built from that commit's tracked files with --compiler
(sbvhlib/commit_build.py, kept in build/commits/ for the next run), so that the 2% rule of a
reshaped base is one command, e.g. `ab_compare.py --a-commit 77fe461 --b-commit b0009a9
--scene dragon --rounds 12 --label base-77fe461-vs-b0009a9-clang`.

Usage: ab_compare.py (--a BINARY | --a-commit REV) (--b BINARY | --b-commit REV) --scene NAME|FILE
                     [--compiler clang] [--variant NoOpenMP] [--threads 1] [--rounds 8]
                     [--warmup 1] [--reps 1] [--margin 0.02] [--label NAME] [--out FILE]
                     [--results DIR] [--slow-host-ok]
Results (default): results/<machine>/ab/<label>.json, rewritten atomically after every
round, so an interrupted run keeps what it measured and the same command resumes it."""
from __future__ import annotations

import argparse
import datetime
import os
import sys
import tempfile
from collections.abc import Sequence

from sbvhlib import commit_build, files, host_speed, paired, paths, probe, runner, stats
from sbvhlib import machine as machinelib
from sbvhlib import scenes as scenelib
from sbvhlib.disturbance import rep_disturbance
from sbvhlib.files import read_json, write_json_atomic
from sbvhlib.registry import BASE_VARIANT


def one_sample(exe: str, scene: str, threads: int, warmup: int, reps: int, timeout: float,
               guard: host_speed.Guard | None = None) -> dict:
    with tempfile.TemporaryDirectory(prefix="ab-") as tmp:
        out = os.path.join(tmp, "r.json")
        with probe.around() as probe_ms:
            done = runner.run([exe, "build", scene, "--threads", str(threads), "--warmup", str(warmup), "--reps",
                               str(reps), "--json", out], timeout=timeout)
        report = read_json(out) if done.returncode == 0 else None
        if report is None:
            raise SystemExit(f"ab_compare.py: {exe} build {scene} failed ({done.returncode}): {done.output[-1500:]}")
    timed = paired.timed_reps(report)
    why = [w for r in timed for w in rep_disturbance(r, threads)]
    return {"value": report["build_ms_median"], "disturbed": bool(why), "disturbance": why[:4],
            "tree_hash": report.get("tree_hash"), "tree_order_hash": report.get("tree_order_hash"),
            **paired.usage_totals(timed), "probe_ms": probe_ms, **(guard.judge(report) if guard else {}),
            "started": datetime.datetime.now().astimezone().isoformat(timespec="seconds")}


def verdict(a: Sequence[float], b: Sequence[float], margin: float, statistic: str = "unpaired",
            level: float = 0.95) -> dict:
    """B / A against 1 + margin. "unpaired": the two-sample Hodges-Lehmann ratio (the tool's
    rule from the start); "paired": the Hodges-Lehmann ratio of the rounds' B / A pairs
    (stats.paired_ratio), which lets what a round's two samples share (the host's speed in
    that minute) cancel. `level` is the two-sided interval's; its upper end is a one-sided
    bound at 1 - (1 - level) / 2."""
    if statistic == "paired":   # a and b: paired.paired_values, one of each per round
        r, (lo, hi) = stats.paired_ratio(b, a, level)
    else:
        r, (lo, hi) = stats.ratio(b, a, level)
    if hi < 1 + margin:
        word = "within"
    elif lo > 1 + margin:
        word = "slower"
    else:
        word = "not resolved"
    res = {"ratio_b_over_a": r, "margin": margin, "verdict": word, "statistic": statistic, "level": level}
    res["ci95" if level == 0.95 else "ci"] = [lo, hi]
    return res


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    """The command line (the module docstring's usage)."""
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    for arm, what in (("a", "the reference"), ("b", "the one judged against it")):
        one = ap.add_mutually_exclusive_group(required=True)
        one.add_argument(f"--{arm}", metavar="BINARY", help=f"{what}: a binary")
        one.add_argument(f"--{arm}-commit", metavar="REV", help=f"{what}: --variant as commit REV builds it")
    ap.add_argument("--compiler", default="clang", choices=sorted(paths.CXX),
                    help="for an arm given as a commit (default: clang)")
    ap.add_argument("--variant", default=BASE_VARIANT, help=f"for an arm given as a commit (default: {BASE_VARIANT})")
    ap.add_argument("--scene", required=True)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--rounds", type=int, default=8)
    ap.add_argument("--warmup", type=int, default=1)
    ap.add_argument("--reps", type=int, default=1)
    ap.add_argument("--margin", type=float, default=0.02)
    ap.add_argument("--statistic", choices=("unpaired", "paired"), default="unpaired",
                    help="the ratio's estimate: two-sample (default) or of the rounds' pairs")
    ap.add_argument("--level", type=float, default=0.95,
                    help="the two-sided interval's level (default 0.95)")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--label", default="ab")
    ap.add_argument("--machine")
    ap.add_argument("--out")
    ap.add_argument("--results", default=str(paths.RESULTS),
                    help="where this machine's result sets are, for the slowed-host rule (default: results/)")
    ap.add_argument("--slow-host-ok", action="store_true",
                    help="go on where a base sample says the host runs slowed (sbvhlib/host_speed.py): warn only")
    return ap.parse_args(argv)


def arm_binaries(args: argparse.Namespace) -> dict[str, str]:
    """Each arm's binary: an arm given as a commit is built (commit_build) and `args.a` or
    `args.b` set to its binary. Returns {"a_commit" / "b_commit": sha} of those arms; stops
    where an arm has no executable."""
    commits = {}
    for arm in ("a", "b"):
        rev = getattr(args, f"{arm}_commit")
        if rev:
            try:
                commits[f"{arm}_commit"] = sha = commit_build.resolve(rev)
                setattr(args, arm, str(commit_build.binary(sha, args.compiler, args.variant,
                                                           progress=lambda m: print(m, file=sys.stderr))))
            except commit_build.BuildError as e:
                raise SystemExit(f"ab_compare.py: --{arm}-commit {rev}: {e}")
    for exe in (args.a, args.b):
        if not os.access(exe, os.X_OK):
            raise SystemExit(f"ab_compare.py: {exe} is not an executable")
    return commits


def record_round(state: dict, args: argparse.Namespace, out: str) -> None:
    """After each round: both arms' values, the verdict so far, whether the arms built one
    tree (and numbered it alike), written to `out` at once and summed up on stderr."""
    a, b = paired.valid_values(state, "a"), paired.valid_values(state, "b")
    state["a_ms"], state["b_ms"] = a, b
    if args.statistic == "paired":
        state["a_pairs_ms"], state["b_pairs_ms"] = pa, pb = paired.paired_values(state, ("a", "b"))
        state["result"] = verdict(pa, pb, args.margin, "paired", args.level) if pa else None
    else:
        state["result"] = verdict(a, b, args.margin, "unpaired", args.level) if a and b else None
    samples = [s for r in state["rounds"] for arm in ("a", "b") for s in r["samples"][arm]]
    state["same_tree"] = len({s["tree_hash"] for s in samples}) == 1
    state["same_order"] = len({s["tree_order_hash"] for s in samples}) == 1
    write_json_atomic(out, state)
    res = state["result"] or {}
    print(f"round {len(state['rounds'])}/{args.rounds}: A {stats.median(a):.0f} ms, B {stats.median(b):.0f} ms, "
          f"B/A {res.get('ratio_b_over_a', float('nan')):.4f} {res.get('ci95', res.get('ci'))}", file=sys.stderr,
          flush=True)


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    commits = arm_binaries(args)
    scene = scenelib.resolve([args.scene])[0]
    if not scene:
        raise SystemExit(f"ab_compare.py: no scene {args.scene}")
    scene_name, scene = scene[0].name, str(scene[0].path)
    meta = machinelib.collect(str(paths.BUILD), (), args.machine)
    out = args.out or os.path.join(args.results, meta["name"], "ab", f"{args.label}.json")
    fresh = {"label": args.label, "a": args.a, "b": args.b, "a_sha256": files.sha256_of(args.a),
             "b_sha256": files.sha256_of(args.b), "scene": scene, "scene_sha256": files.sha256_now(scene),
             "threads": args.threads, "warmup": args.warmup,
             "reps": args.reps, "seed": args.seed, "statistic": args.statistic, "level": args.level,
             "git": meta["git"], "machine": meta["name"],
             "cpu_model": meta["cpu_model"], **commits, "rounds": []}
    # A resumed run must measure the same two binaries (by their bytes) the same way.
    state = paired.resume_or_start(out, fresh, ("a", "b", "a_sha256", "b_sha256", "scene", "threads", "warmup", "reps",
                                                 "statistic", "level"),
                                   "ab_compare.py", defaults={"statistic": "unpaired", "level": 0.95})
    timeout = 600.0
    guard = host_speed.Guard(args.results, meta["name"], scene_name, fresh["scene_sha256"], args.slow_host_ok)

    def sample(arm):
        return one_sample(args.a if arm == "a" else args.b, scene, args.threads, args.warmup, args.reps, timeout,
                          guard)

    return paired.measure(state, ("a", "b"), sample, args.rounds, args.seed, lambda st: record_round(st, args, out),
                          "ab_compare.py", ("label", "same_tree", "same_order", "result"),
                          "the two binaries built different trees")

if __name__ == "__main__":
    sys.exit(main())
