#!/usr/bin/env python3
"""The instructions one build executes, counted by callgrind, per variant and thread count: so
that a multi-thread build's extra CPU time can be split into more instructions (the variant's
own code, the OpenMP runtime) and the same instructions run slower (memory, caches, the other
thread). Counts do not depend on what else the machine runs, so this works on a noisy host where
timing does not.

One cell is two processes of the same binary under `valgrind --tool=callgrind
--separate-threads=yes`: one build, and a warm-up build then one build. Their difference, per
(object, function) and summed over threads, is one build alone, without the scene loading,
the report or the runtime's thread start-up. Waiting threads are told to sleep at once
(OMP_WAIT_POLICY=passive, KMP_BLOCKTIME=0): valgrind runs one thread at a time, so a spinning
thread's count would measure valgrind's scheduler, not the program.

  instructions.py --scene NAME|FILE [--compiler clang] [--variants V ...] [--threads 1 2]
                  [--results results] [--machine NAME] [--force]

Writes results/<machine>/instructions/<scene>-<compiler>-<variant>-t<P>.json, one file per
cell, each written whole; a cell already there is kept unless --force (so an interrupted run
resumes), or unless it was counted from other builder sources or on another file of the scene
(sbvhlib/provenance.py), which the run then counts again. REPORT.md's "Work in instructions"
section reads them."""
from __future__ import annotations

import argparse
import collections
import os
import shutil
import sys
import tempfile
from pathlib import Path

from sbvhlib import callgrind, paths, progress, provenance, registry, runner
from sbvhlib import machine as machinelib
from sbvhlib import scenes as sceneslib
from sbvhlib.files import read_json, sha256_now, write_json_atomic

SCHEMA = 1
ENV = {"OMP_WAIT_POLICY": "passive", "KMP_BLOCKTIME": "0"}
ROLES = ("builder", "OpenMP runtime", "C library", "other")
TOP = 20      # functions kept per cell, by the size of their count


def role(obj: str, binary: Path) -> str:
    """What an object file is to the build: the sbvh binary (builder and command), the OpenMP
    runtime, the C library (memset, memcpy, malloc, libm) or anything else."""
    name = os.path.basename(obj)
    if obj == str(binary) or name == binary.name:
        return "builder"
    if name.startswith(("libomp", "libgomp", "libiomp")):
        return "OpenMP runtime"
    if name.startswith(("libc.so", "libc-", "libm.so", "libm-")):
        return "C library"
    return "other"


def count_build(exe: Path, scene: Path, threads: int, timeout: float | None) -> dict:
    """One cell: run the two processes side by side (valgrind is one core each) and take
    their difference."""
    with tempfile.TemporaryDirectory(prefix="sbvh-callgrind-") as tmp:
        cmds, outs, jsons = [], [], []
        for warmup in (0, 1):
            out, js = Path(tmp) / f"w{warmup}.cg", Path(tmp) / f"w{warmup}.json"
            cmds.append(["valgrind", "--tool=callgrind", "--separate-threads=yes", f"--callgrind-out-file={out}",
                         exe, "build", scene, "--threads", str(threads), "--warmup", str(warmup), "--reps", "1",
                         "--quiet", "--json", js])
            outs.append(out)
            jsons.append(js)
        env = dict(os.environ, OMP_NUM_THREADS=str(threads), **ENV)
        done = runner.run_together(cmds, timeout=timeout, env=env)
        for f, cmd in zip(done, cmds):
            if f.returncode != 0:
                why = "timed out" if f.returncode is None else f"exit {f.returncode}"
                raise RuntimeError(f"{' '.join(map(str, cmd))}: {why}: {f.output.strip()[-1500:]}")
        one, two = (callgrind.process_costs(o) for o in outs)
        reports = [read_json(j) or {} for j in jsons]
    # The difference is one build only if both processes built the same tree.
    hashes = [r.get("tree_hash") for r in reports]
    if None in hashes or hashes[0] != hashes[1]:
        raise RuntimeError(f"{exe} on {scene} at {threads} thread(s): the two processes report tree hashes "
                           f"{hashes[0]} and {hashes[1]}; their difference would not be one build")
    diff = collections.Counter(two)
    diff.subtract(one)
    by_role = {r: 0 for r in ROLES}
    for (obj, _fn), n in diff.items():
        by_role[role(obj, exe)] += n
    functions = sorted(((role(o, exe), fn, n) for (o, fn), n in diff.items() if n), key=lambda t: -abs(t[2]))
    return {"build": sum(diff.values()), "by_role": by_role, "functions": [list(t) for t in functions[:TOP]],
            "processes": {"one_build": sum(one.values()), "warmup_and_build": sum(two.values())},
            "report": {k: reports[1].get(k) for k in ("tree_hash", "sah", "nodes", "references", "triangles",
                                                       "threads", "openmp_runtime")},
            "command": f"valgrind --tool=callgrind --separate-threads=yes {paths.relative_to_root(exe)} build "
                       f"{paths.relative_to_root(scene)} --threads {threads} --warmup 0|1 --reps 1"}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--scene", required=True, metavar="NAME|FILE")
    ap.add_argument("--compiler", default="clang", choices=paths.COMPILERS)
    ap.add_argument("--variants", nargs="+",
                    default=[registry.BASE_VARIANT, "TaskingOnly", "FutureParallelTopSerialBottom"])
    ap.add_argument("--threads", nargs="+", type=int, default=[1, 2])
    ap.add_argument("--build", type=Path, default=paths.BUILD)
    ap.add_argument("--results", type=Path, default=paths.RESULTS)
    ap.add_argument("--machine", help="results folder name (default: this machine's)")
    ap.add_argument("--timeout", type=float, default=3600.0, help="seconds per cell")
    ap.add_argument("--force", action="store_true", help="count cells that are already there again")
    args = ap.parse_args(argv)

    if shutil.which("valgrind") is None:
        sys.exit("instructions.py: valgrind is not installed (Debian: apt-get install valgrind; `make deps` does)")
    found, skipped = sceneslib.resolve([args.scene])
    if skipped:
        sys.exit(f"instructions.py: scene {args.scene}: {skipped[0][1]}")
    scene = found[0]
    cells = []
    for v in args.variants:
        exe = paths.sbvh_binary(args.build, args.compiler, v)
        if not exe.is_file():
            sys.exit(f"instructions.py: {exe}: no such binary (run `make build`)")
        # The base ignores --threads: its one cell is at 1.
        cells += [(v, exe, t) for t in ([1] if v == registry.BASE_VARIANT else args.threads)]
    machine = machinelib.machine_name(args.machine)
    folder = args.results / machine / "instructions"
    git = machinelib.git_info()
    version = machinelib.command_output(["valgrind", "--version"], timeout=30)
    bar = progress.bar(len(cells), "cells", unit="cell")
    for v, exe, t in cells:
        out = folder / f"{scene.name}-{args.compiler}-{v}-t{t}.json"
        stored = None if args.force else read_json(out)
        why = provenance.measured_apart(stored, git, scene.path) if stored else None
        if stored and not why:
            print(f"kept {paths.relative_to_root(out)} (--force counts it again)")
        else:
            if why:
                print(f"counting {paths.relative_to_root(out)} again: {why}")
            try:
                counted = count_build(exe, scene.path, t, args.timeout)
            except (RuntimeError, callgrind.CallgrindError) as e:
                sys.exit(f"instructions.py: {scene.name} {args.compiler}/{v}/{t}t: {e}")
            write_json_atomic(out, {"schema": SCHEMA, "scene": scene.name,
                                    "scene_path": paths.relative_to_root(scene.path), "triangles": scene.triangles,
                                    "scene_sha256": sha256_now(scene.path),
                                    "compiler": args.compiler, "variant": v, "threads": t, "env": ENV,
                                    "valgrind": version, "machine": machine, "git": git, **counted})
            print(f"{scene.name} {args.compiler}/{v}/{t}t: {counted['build'] / 1e9:.3f} G instructions "
                  f"(builder {counted['by_role']['builder'] / 1e9:.3f} G, runtime "
                  f"{counted['by_role']['OpenMP runtime'] / 1e9:.4f} G) -> {paths.relative_to_root(out)}")
        if bar:
            bar.update()
    if bar:
        bar.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
