#!/usr/bin/env python3
"""The variant matrix, checked: every variant x compiler x thread count (as much of it as
a scene's size calls for, below)

  builds   a tree that passes the independent verifier (`sbvh build --verify`);
  shares   one tree per scene: a single structural hash (children as an unordered pair)
           over every variant, compiler and thread count;
  orders   nodes as the variant's group allows: the variants with serial recursion (the
           base and the axis-only ones) store the base's tree bit for bit (one node-order
           hash per scene over both compilers, every thread count and repeated runs), while
           the tasking variants' distinct orders are counted (section 6's nondeterminism);
  renders  the same AO image (one pixel hash), whatever node order it was given.

How much of the matrix a scene gets follows its size, so that the repetition is cut and not
the checks (the verifier takes about three times as long as the build it checks):

  small    (below MEDIUM triangles: the generated check set, stiff cases included)
           every variant x compiler x --threads (default 1 2 4), every build verified;
  medium   (MEDIUM to LARGE: the shared scenes but dragon) at --medium-threads (default 2,
           the count that is parallel here: 1 thread and the oversubscribed 4 are the small
           scenes' job): every variant x compiler on the smallest of them, and on the others
           what a large scene gets (every variant with --large-compilers, the base with every
           compiler), for the reason below: gcc's ParallelFor alone took 12.9 s on bunny at
           2 threads (clang's 1.1 s, the other variants 0.3-0.6 s), holding both cores;
  large    (LARGE and up: dragon) every variant at --large-threads (default 2) with one
           compiler, --large-compilers (default clang), and the base with every compiler:
           what a variant's source does at this size is the same with either compiler, and
           each compiler's code and runtime meet every variant on the medium scenes (gcc's
           ParallelFor alone took 165 s of dragon's 2.3 minutes here, nested regions in
           libgomp).
  On medium and large scenes the verifier runs once, on the base built with the first of
  --large-compilers; every other build is tied to that verified tree by the structural hash
  (a hash of every node box and leaf reference, children as an unordered pair, so an equal
  hash is the verified tree up to node numbering) and by its reference count, and the
  serial-recursion variants, the other compiler's base among them, by the node-order hash too
  (bit for bit), so a second verifier run on the same tree would be repetition.

Usage: check_variants.py [--build build] [--compilers gcc clang] [--variants V ...]
                         [--threads 1 2 4] [--medium-threads 2] [--large-threads 2]
                         [--large-compilers clang]
                         [--scenes NAME|FILE ...]
                         [--jobs N] [--render-scene NAME|FILE] [--no-render]"""
from __future__ import annotations

import argparse
import collections
import os
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path

from sbvhlib import paths, progress, registry, runner, scenes
from sbvhlib.tally import Tally

MEDIUM = 50_000   # triangles from which a scene is "medium"
LARGE = 500_000   # and "large"
RENDER_SCENE = "interior-10k"


@dataclass(frozen=True)
class Cell:
    kind: str            # build or render
    scene: scenes.Scene
    compiler: str
    variant: str
    threads: int
    verify: bool = True

    @property
    def label(self) -> str:
        return f"{self.scene.name} {self.compiler}/{self.variant}/{self.threads}t"


def run_cell(cell: Cell, build: Path, tmp: str) -> runner.Report:
    exe = paths.sbvh_binary(build, cell.compiler, cell.variant)
    if cell.kind == "build":
        args = ["build", cell.scene.path, "--threads", str(cell.threads), "--quiet"] + (["--verify"] if cell.verify else [])
    else:
        args = ["render", cell.scene.path, "--size", "96x64", "--spp", "8", "--reps", "1", "--threads",
                str(cell.threads), "--quiet", "--out", os.path.join(tmp, f"{abs(hash(cell))}.exr")]
    return runner.run_sbvh(exe, args)


def run_all(cells: list[Cell], build: Path, jobs: int, what: str) -> dict[Cell, runner.Report]:
    with tempfile.TemporaryDirectory() as tmp:
        return progress.map_with_bar(lambda c: run_cell(c, build, tmp), cells, jobs, what)


def judge_builds(tally: Tally, sc: scenes.Scene, results: dict[Cell, runner.Report],
                 known: dict[str, registry.Variant]) -> None:
    by_hash = collections.defaultdict(list)
    fixed_orders = collections.defaultdict(list)   # order hash -> labels, serial-recursion variants
    orders = collections.defaultdict(set)          # variant -> distinct order hashes
    broken = 0
    for cell, r in results.items():
        if cell.scene != sc:
            continue
        if not r.ok:
            broken += 1
            tally.fail(cell.label, r.error())
            continue
        if cell.verify and not r.report.get("verify", {}).get("ok"):
            broken += 1
            tally.fail(cell.label, "verifier: " + "; ".join(r.report.get("verify", {}).get("errors", []))[:2000])
            continue
        # The reference count beside the structural hash: the hash covers the reachable tree,
        # the count also what the reference array holds.
        by_hash[f'{r.report["tree_hash"]} ({r.report["references"]} references)'].append(cell.label)
        orders[cell.variant].add(r.report["tree_order_hash"])
        if known[cell.variant].deterministic_order:
            fixed_orders[r.report["tree_order_hash"]].append(cell.label)
    n = sum(len(v) for v in by_hash.values())
    verified = sum(1 for c in results if c.scene == sc and c.verify)
    if broken == 0:
        tally.ok(f"{sc.name}: {n} builds" + (" verified" if verified == n else f", {verified} of them verified"))
    if len(by_hash) > 1:
        tally.fail(f"{sc.name}: one tree", f"{len(by_hash)} different trees: " + "; ".join(
            f"{h}: {', '.join(sorted(ls)[:4])}{' ...' if len(ls) > 4 else ''}" for h, ls in by_hash.items()))
    elif by_hash:
        tally.ok(f"{sc.name}: one tree {next(iter(by_hash))} from {n} builds")
    if len(fixed_orders) > 1:
        tally.fail(f"{sc.name}: serial-recursion variants store the base's node order",
                   f"{len(fixed_orders)} orders: " + "; ".join(
                       f"{h}: {', '.join(sorted(ls)[:4])}" for h, ls in fixed_orders.items()))
    elif fixed_orders:
        tally.ok(f"{sc.name}: one node order over {len(next(iter(fixed_orders.values())))} serial-recursion builds",
                 "distinct orders per variant: " + ", ".join(f"{v} {len(o)}" for v, o in orders.items()))


def judge_renders(tally: Tally, results: dict[Cell, runner.Report]) -> None:
    images = collections.defaultdict(list)
    orders = collections.defaultdict(set)
    for cell, r in sorted(results.items(), key=lambda kv: kv[0].label):
        if not r.ok:
            tally.fail(f"render {cell.label}", r.error(1000))
            continue
        if not r.report.get("deterministic"):
            tally.fail(f"render {cell.label}", "a timed render's pixels differ from the warm-up's")
        images[r.report["image_hash"]].append(cell.label)
        orders[cell.variant].add(r.report.get("tree_order_hash"))
    if len(images) > 1:
        tally.fail("renders: one image", f"{len(images)} different images: " + "; ".join(
            f"{h[:12]}: {', '.join(ls[:5])}" for h, ls in images.items()))
    elif images:
        (h, labels), = images.items()
        tally.ok(f"renders: one image {h} from {len(labels)} renders",
                 "distinct node orders per variant: " + ", ".join(f"{v} {len(o)}" for v, o in orders.items()))


def build_cells(scene_list: list[scenes.Scene], compilers: list[str], chosen: list[str], threads: list[int],
                medium_threads: list[int], large_threads: list[int], large_compilers: list[str]) -> list[Cell]:
    """The build cells, by scene size (the module's docstring), the largest scenes first so
    that the last cells to finish are short ones."""
    cells = []
    anchor = registry.BASE_VARIANT if registry.BASE_VARIANT in chosen else chosen[0]
    verifier = next((c for c in large_compilers if c in compilers), compilers[0])
    medium = [sc for sc in scene_list if MEDIUM <= (sc.triangles or 0) < LARGE]
    smallest_medium = min(medium, key=lambda sc: sc.triangles) if medium else None
    for sc in scene_list:
        size = sc.triangles or 0
        counts = large_threads if size >= LARGE else medium_threads if size >= MEDIUM else threads
        some_compilers = size >= MEDIUM and sc is not smallest_medium
        for c in compilers:
            for v in chosen:
                if some_compilers and v != anchor and c not in large_compilers:
                    continue
                for t in counts:
                    # A medium or large scene's verifier runs once, on the base: every other build
                    # must give that verified tree's structural hash and reference count.
                    verify = size < MEDIUM or (t == max(counts) and v == anchor and c == verifier)
                    cells.append(Cell("build", sc, c, v, t, verify=verify))
    cells.sort(key=lambda c: -(c.scene.triangles or 0))
    return cells


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--build", type=Path, default=paths.BUILD)
    ap.add_argument("--compilers", nargs="+", default=list(paths.COMPILERS))
    ap.add_argument("--variants", nargs="+", help="default: every variant of the registry")
    ap.add_argument("--threads", nargs="+", type=int, default=[1, 2, 4])
    ap.add_argument("--medium-threads", nargs="+", type=int, default=[2])
    ap.add_argument("--large-threads", nargs="+", type=int, default=[2])
    ap.add_argument("--large-compilers", nargs="+", default=["clang"],
                    help="the compilers of every variant on large scenes (the base: every compiler)")
    ap.add_argument("--scenes", nargs="+", metavar="NAME|FILE", help="default: the check scenes (sbvhlib/scenes.py)")
    ap.add_argument("--jobs", type=int, default=os.cpu_count() or 2)
    ap.add_argument("--render-scene", default=RENDER_SCENE, metavar="NAME|FILE")
    ap.add_argument("--no-render", action="store_true")
    args = ap.parse_args(argv)

    known = registry.by_name()
    chosen = args.variants or list(known)
    unknown = [v for v in chosen if v not in known]
    if unknown:
        sys.exit(f"check_variants.py: unknown variants {unknown}; known: {', '.join(known)}")
    catalog = scenes.catalog()
    scene_list = scenes.named_or_check_scenes(args.scenes, catalog)
    missing = [s.name for s in scene_list if not s.available]
    if missing:
        sys.exit("check_variants.py: missing scenes (run `make scenes`): " + ", ".join(missing))

    large_compilers = [c for c in args.large_compilers if c in args.compilers] or args.compilers[:1]
    cells = build_cells(scene_list, args.compilers, chosen, args.threads, args.medium_threads, args.large_threads,
                        large_compilers)
    print(f"{len(cells)} builds ({sum(c.verify for c in cells)} verified): {len(scene_list)} scenes x "
          f"{len(args.compilers)} compilers x {len(chosen)} variants x threads {' '.join(map(str, args.threads))} "
          f"(scenes of {MEDIUM:,}+ triangles: {' '.join(map(str, args.medium_threads))}; "
          f"of {LARGE:,}+: {' '.join(map(str, args.large_threads))} with {' '.join(large_compilers)}, the base "
          f"with every compiler; the base verified with {large_compilers[0]})", flush=True)
    tally = Tally()
    results = run_all(cells, args.build, args.jobs, "builds")
    for sc in scene_list:
        judge_builds(tally, sc, results, known)

    if not args.no_render:
        found, skipped = scenes.resolve([args.render_scene], catalog)
        if not found:
            sys.exit(f"check_variants.py: render scene {args.render_scene}: {skipped[0][1]}")
        sc = found[0]
        rcells = [Cell("render", sc, c, v, t) for c in args.compilers for v in chosen for t in args.threads]
        judge_renders(tally, run_all(rcells, args.build, args.jobs, "renders"))
    return tally.finish()


if __name__ == "__main__":
    sys.exit(main())
