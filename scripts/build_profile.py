#!/usr/bin/env python3
"""Where the serial builder's time and instructions go, phase by phase (sbvhlib/profile.py says
how): the base (NoOpenMP) at one thread, with each compiler, on each scene.

  build_profile.py [--scenes dragon hairball-200k] [--compilers gcc clang] [--warmup 1] [--reps 3]
                   [--check-scene interior-10k] [--build build] [--results results] [--machine NAME]
                   [--doc docs/profile.md] [--force]

Writes results/<machine>/profile/<scene>-<compiler>.json, one file per cell, each written whole;
a cell already there is kept unless --force, or unless it was measured from other builder
sources or on another file of its scene (then it is measured again). Then docs/profile.md, the
tables of every cell of this machine. The time samples are taken one process at a time; run it
on a quiet machine (the instruction counts do not care)."""
from __future__ import annotations

import argparse
import shutil
import sys
from pathlib import Path

from sbvhlib import machine as machinelib
from sbvhlib import paths, progress, provenance, registry
from sbvhlib import profile as prof
from sbvhlib import scenes as sceneslib
from sbvhlib.files import read_json, sha256_now, write_json_atomic, write_text_atomic

DOC_HEAD = """# Where the serial builder's time goes

The base builder (NoOpenMP) at one thread, phase by phase: instructions counted by callgrind
inside `sbvh::build` alone, and time as perf's cpu-clock samples of a process of a few builds.
Each instruction address is given to the phase of the innermost base/sbvh function it was
compiled from (inlined code counts where it was inlined); `scripts/sbvhlib/profile.py` lists the
rules. Measured with `make profile` (scripts/build_profile.py); the data are in
`results/<machine>/profile/`.

How to read it: an instruction count is exact, and the same again for the same command (a
scene path of another length moved interior-10k's by 32 of 860 million, in memcpy: the heap's
layout); a time share carries the sampling error of its count (its 95% interval beside it).
Time in the C library and the kernel (page faults on first touch of the builder's arrays) cannot
be split between the build and the scene's load, so those rows stand apart; so does the binary's
own code outside base/sbvh (the load, the report, the tree hashes), which the instruction count
leaves out.
"""


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--scenes", nargs="+", default=["dragon", "hairball-200k"], metavar="NAME|FILE")
    ap.add_argument("--compilers", nargs="+", default=list(paths.COMPILERS), choices=paths.COMPILERS)
    ap.add_argument("--warmup", type=int, default=1, help="untimed builds first in the sampled process")
    ap.add_argument("--reps", type=int, default=3, help="builds after them")
    ap.add_argument("--check-scene", default="interior-10k", metavar="NAME|FILE",
                    help="where the profile binary's instructions are compared with the timed binary's")
    ap.add_argument("--build", type=Path, default=paths.BUILD)
    ap.add_argument("--results", type=Path, default=paths.RESULTS)
    ap.add_argument("--machine", help="results folder name (default: this machine's)")
    ap.add_argument("--doc", type=Path, default=paths.ROOT / "docs" / "profile.md")
    ap.add_argument("--timeout", type=float, default=7200.0, help="seconds per measured process")
    ap.add_argument("--jobs", type=int, default=machinelib.cpu_count())
    ap.add_argument("--force", action="store_true", help="measure cells that are already there again")
    args = ap.parse_args(argv)
    if args.warmup < 0 or args.reps < 1:
        ap.error("--warmup must be at least 0 and --reps at least 1")
    return args


def cells_to_measure(found: list, compilers: list[str], folder: Path, git: dict, force: bool) -> list[tuple]:
    """The (scene, compiler) cells not kept: missing, --force, or measured from other sources."""
    todo = []
    for sc in found:
        for c in compilers:
            out = prof.cell_file(folder, sc.name, c)
            stored = None if force else read_json(out)
            why_again = provenance.measured_apart(stored, git, sc.path) if stored else None
            if stored and not why_again:
                print(f"kept {paths.relative_to_root(out)} (--force measures it again)")
                continue
            if why_again:
                print(f"measuring {sc.name} {c} again: {why_again}")
            todo.append((sc, c))
    return todo


def profile_binaries(args: argparse.Namespace, compilers: set[str], check_scene: Path) -> tuple[dict, dict]:
    """Each compiler's profile binary, and its same-code check against the timed binary."""
    exes, same = {}, {}
    for c in sorted(compilers):
        print(f"building the profile binary with {c} (build/profile-{c})")
        try:
            exes[c] = prof.profile_build(args.build, c, args.jobs)
        except RuntimeError as e:
            sys.exit(f"build_profile.py: {e}")
        timed = paths.sbvh_binary(args.build, c, registry.BASE_VARIANT)
        if not timed.is_file():
            sys.exit(f"build_profile.py: {timed}: no such binary (run `make build`): the check needs it")
        same[c] = prof.same_code_check(exes[c], timed, check_scene, args.timeout)
        print(f"{c}: the profile binary executes {same[c]['profile_binary']:,} instructions on "
              f"{check_scene.name}, the timed binary {same[c]['timed_binary']:,}")
    return exes, same


def measure(args: argparse.Namespace, todo: list[tuple], check_scene: Path, no_perf: str | None,
            folder: Path, machine: str, git: dict) -> None:
    """Time samples first, one process at a time; then the instruction counts, two at a time;
    each cell written whole."""
    exes, same = profile_binaries(args, {c for _, c in todo}, check_scene)
    times = {}
    bar = progress.bar(len(todo), "time profiles", unit="cell")
    for sc, c in todo:
        if no_perf:
            times[(sc.name, c)] = {"skipped": no_perf}
        else:
            s = prof.sample_time(exes[c], sc.path, args.warmup, args.reps, args.timeout)
            times[(sc.name, c)] = prof.time_profile(exes[c], s)
        if bar:
            bar.update()
    if bar:
        bar.close()
    print(f"counting instructions of {len(todo)} cells under callgrind, two at a time")
    counted = prof.instruction_cells([(exes[c], sc.path) for sc, c in todo], args.timeout)
    valgrind = machinelib.command_output(["valgrind", "--version"], timeout=30)
    perf = machinelib.command_output(["perf", "--version"], timeout=30)
    for (sc, c), ins in zip(todo, counted):
        out = prof.cell_file(folder, sc.name, c)
        cell = {"schema": prof.SCHEMA, "scene": sc.name, "scene_path": paths.relative_to_root(sc.path),
                "triangles": sc.triangles, "scene_sha256": sha256_now(sc.path), "compiler": c,
                "variant": registry.BASE_VARIANT, "machine": machine, "git": git, "valgrind": valgrind,
                "perf": perf, "warmup": args.warmup, "reps": args.reps,
                "commands": {"instructions": " ".join(prof.callgrind_command(exes[c], sc.path, Path("OUT"))),
                             "time": f"perf record -e cpu-clock -F {prof.PERF_HZ} -- {exes[c]} build "
                                     f"{sc.path} --warmup {args.warmup} --reps {args.reps} --quiet"},
                "same_code": same[c], "instructions": prof.instruction_profile(exes[c], ins),
                "time": times[(sc.name, c)]}
        write_json_atomic(out, cell)
        t = cell["time"]
        print(f"{sc.name} {c}: {ins.total / 1e9:.3f} G instructions"
              + (f", {t['samples']:.0f} samples" if "samples" in t else "") + f" -> {paths.relative_to_root(out)}")


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    if shutil.which("valgrind") is None:
        sys.exit("build_profile.py: valgrind is not installed (Debian: apt-get install valgrind; `make deps` does)")
    found, skipped = sceneslib.resolve(args.scenes)
    for name, why in skipped:
        print(f"build_profile.py: skipping scene {name}: {why}")
    if not found:
        sys.exit("build_profile.py: none of the scenes is available: " + ", ".join(args.scenes))
    check, why = sceneslib.resolve([args.check_scene])
    if not check:
        sys.exit(f"build_profile.py: --check-scene {args.check_scene}: {why[0][1]} (run `make scenes`)")
    no_perf = prof.perf_usable()
    if no_perf:
        print(f"build_profile.py: no time profile: {no_perf}")

    machine = machinelib.machine_name(args.machine)
    folder = args.results / machine / "profile"
    git = machinelib.git_info()
    todo = cells_to_measure(found, args.compilers, folder, git, args.force)
    if todo:
        measure(args, todo, check[0].path, no_perf, folder, machine, git)

    cells = [read_json(f) for f in sorted(folder.glob("*.json"))] if folder.is_dir() else []
    cells = [c for c in cells if c and c.get("schema") == prof.SCHEMA]
    if cells:
        write_text_atomic(args.doc, f"{DOC_HEAD}\n## {machine}\n\n{prof.table(cells)}")
        print(f"wrote {paths.relative_to_root(args.doc)} ({len(cells)} cells)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
