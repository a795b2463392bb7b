#!/usr/bin/env python3
"""Two builders side by side: do they build the same trees, bit for bit? For a reshaped or
faster base (issue 40: "not one tree changed"): every scene of the check set x every parameter
set below, built by both arms, must give the same tree_hash (the structure), tree_order_hash
(the node numbering), SAH (to the bit), reference count and node count.

  compare_trees.py (--a BINARY | --a-commit REV) (--b BINARY | --b-commit REV)
                   [--compilers gcc clang] [--variant NoOpenMP] [--scenes NAME|FILE ...]
                   [--params all|default] [--threads 1] [--jobs N]

An arm given as a commit is built from that commit's tracked files (sbvhlib/commit_build.py,
kept in build/commits/), once per compiler of --compilers; an arm given as a binary is that one
binary, and --compilers is then ignored. The scenes default to those of check_variants.py (the
stiff generated ones and every shared scene); scenes of LARGE triangles and up get the default
parameters only. Prints one line per scene and compiler; exits 0 when every pair is the same,
1 when any differs (each difference listed), 2 when a build failed or a scene is missing."""
from __future__ import annotations

import argparse
import os
import sys
from dataclasses import dataclass
from pathlib import Path

from sbvhlib import commit_build, paths, progress, runner, scenes
from sbvhlib.tally import Tally

LARGE = 500_000  # triangles from which a scene gets the default parameters only
# Parameter sets that move the search off its defaults: fewer and more bins with a tight pool
# (slack fallbacks), spatial splits everywhere with small leaves.
PARAMS: tuple[tuple[str, ...], ...] = ((), ("--bins", "8"), ("--bins", "256", "--slack", "0.05"),
                                       ("--alpha", "0", "--max-leaf", "2"))
KEYS = ("tree_hash", "tree_order_hash", "sah", "references", "nodes")


@dataclass(frozen=True)
class Cell:
    scene: scenes.Scene
    arm_pair: str         # the compiler, or "binaries"
    params: tuple[str, ...]

    @property
    def label(self) -> str:
        return f"{self.scene.name} {' '.join(self.params) or '(defaults)'}"


def arm_binaries(binary: str | None, rev: str | None, compilers: list[str], variant: str) -> dict[str, Path]:
    """The arm's binary per compiler ("binaries" for a binary given directly)."""
    if binary:
        return {"binaries": Path(binary)}
    sha = commit_build.resolve(rev)
    return {c: commit_build.binary(sha, c, variant) for c in compilers}


def build_report(exe: Path, cell: Cell, threads: int) -> runner.Report:
    return runner.run_sbvh(exe, ["build", cell.scene.path, "--quiet", "--threads", str(threads), *cell.params])


def differences(a: dict, b: dict) -> list[str]:
    """The keys whose values differ (the SAH compared as a float, i.e. to the bit after JSON)."""
    return [f"{k}: {a.get(k)!r} against {b.get(k)!r}" for k in KEYS if a.get(k) != b.get(k)]


def scene_cells(scene_list: list[scenes.Scene], pairs: list[str], which: str) -> list[Cell]:
    cells = []
    for sc in scene_list:
        sets = PARAMS if which == "all" and (sc.triangles or 0) < LARGE else PARAMS[:1]
        cells += [Cell(sc, p, params) for p in pairs for params in sets]
    cells.sort(key=lambda c: -(c.scene.triangles or 0))  # the longest first
    return cells


def compare(cells: list[Cell], a: dict[str, Path], b: dict[str, Path], threads: int, jobs: int,
            tally: Tally) -> int:
    """Runs both arms of every cell and records one tally line per scene and pair; returns 2 when
    a build failed, else 0."""
    binaries = {"a": a, "b": b}
    results: dict[tuple[Cell, str], runner.Report] = progress.map_with_bar(
        lambda job: build_report(binaries[job[1]][job[0].arm_pair], job[0], threads),
        [(c, arm) for c in cells for arm in binaries], jobs, "builds")
    failed = 0
    groups: dict[tuple[str, str], list[Cell]] = {}
    for c in cells:
        groups.setdefault((c.scene.name, c.arm_pair), []).append(c)
    for (scene, pair), group in sorted(groups.items()):
        problems = []
        for c in group:
            ra, rb = results[(c, "a")], results[(c, "b")]
            if not ra.ok or not rb.ok:
                failed = 2
                problems += [f"{c.label}: arm {arm} failed: {r.error(500)}" for arm, r in (("a", ra), ("b", rb)) if not r.ok]
                continue
            problems += [f"{c.label}: {d}" for d in differences(ra.report, rb.report)]
        label = f"{scene} ({pair}): {len(group)} parameter set{'s' if len(group) != 1 else ''}"
        if not problems:
            first = results[(group[0], "a")].report
            tally.ok(label, f"the same trees (defaults: {first['tree_hash']}, order {first['tree_order_hash']})")
        else:
            tally.fail(label, "".join("\n     " + p for p in problems))
    return failed


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    a = ap.add_mutually_exclusive_group(required=True)
    a.add_argument("--a", metavar="BINARY", help="the reference: a binary")
    a.add_argument("--a-commit", metavar="REV", help="the reference: --variant as commit REV builds it")
    b = ap.add_mutually_exclusive_group(required=True)
    b.add_argument("--b", metavar="BINARY", help="the one compared with it: a binary")
    b.add_argument("--b-commit", metavar="REV", help="the one compared with it: --variant as commit REV builds it")
    ap.add_argument("--compilers", nargs="+", default=list(paths.COMPILERS), help="for an arm given as a commit")
    ap.add_argument("--variant", default="NoOpenMP", help="for an arm given as a commit (default: NoOpenMP)")
    ap.add_argument("--scenes", nargs="+", metavar="NAME|FILE", help="default: check_variants.py's scenes")
    ap.add_argument("--params", choices=("all", "default"), default="all",
                    help="all: the parameter sets of PARAMS (default); default: the default parameters only")
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--jobs", type=int, default=os.cpu_count() or 2)
    args = ap.parse_args(argv)

    if bool(args.a) != bool(args.b):
        sys.exit("compare_trees.py: give both arms as binaries or both as commits")
    scene_list = scenes.named_or_check_scenes(args.scenes)
    missing = [s.name for s in scene_list if not s.available]
    if missing or not scene_list:
        print("compare_trees.py: missing scenes (run `make scenes`): " + ", ".join(missing), file=sys.stderr)
        return 2
    try:
        arm_a = arm_binaries(args.a, args.a_commit, args.compilers, args.variant)
        arm_b = arm_binaries(args.b, args.b_commit, args.compilers, args.variant)
    except commit_build.BuildError as e:
        print(f"compare_trees.py: {e}", file=sys.stderr)
        return 2
    cells = scene_cells(scene_list, list(arm_a), args.params)
    print(f"{2 * len(cells)} builds: {len(scene_list)} scenes x {len(arm_a)} arm pairs ({', '.join(arm_a)}), "
          f"parameter sets: {args.params}", flush=True)
    tally = Tally()
    failed = compare(cells, arm_a, arm_b, args.threads, args.jobs, tally)
    code = tally.finish()
    return failed or code


if __name__ == "__main__":
    sys.exit(main())
