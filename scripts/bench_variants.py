#!/usr/bin/env python3
"""Variant benchmark: every variant x compiler x thread count on each scene, timed in
interleaved rounds (round r runs every cell once, so slow drifts of the machine hit all
cells alike), one build per process. A cell slower than --slow seconds is measured once. Reports the median build
time, the speedup over NoOpenMP of the same compiler at 1 thread, and each variant's
1-thread overhead. Raw data go to results/<machine>/bench_variants.json (atomically, after
every round, so an interrupted run keeps what it measured).

Usage: bench_variants.py --build build --scenes a.glb ... [--threads 1 2] [--rounds 5]
                         [--compilers gcc clang] [--variants ...] [--timeout S]"""
import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from sbvhlib import paths  # noqa: E402
from sbvhlib import variants as registry  # noqa: E402
from sbvhlib.files import write_json_atomic  # noqa: E402
from sbvhlib.machine import machine_name  # noqa: E402  results/<machine>/, as the sweeps name it


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--build", default=str(paths.BUILD))
    ap.add_argument("--compilers", nargs="+", default=list(paths.COMPILERS))
    ap.add_argument("--variants", nargs="+", default=registry.names())
    ap.add_argument("--threads", nargs="+", type=int, default=[1, 2])
    ap.add_argument("--scenes", nargs="+", required=True)
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--timeout", type=float, default=600, help="seconds per build before a cell is dropped")
    ap.add_argument("--slow", type=float, default=20,
                    help="a cell whose first build takes longer than this many seconds is measured once only")
    ap.add_argument("--out", default=str(paths.RESULTS / machine_name() / "bench_variants.json"))
    args = ap.parse_args()

    scenes = [s for s in args.scenes if os.path.exists(s)]
    for s in set(args.scenes) - set(scenes):
        print(f"skip {s}: absent")
    cells = [(s, c, v, t) for s in scenes for c in args.compilers for v in args.variants for t in args.threads
             if not (v == registry.BASE_VARIANT and t != 1)]
    times = {cell: [] for cell in cells}
    meta = {}
    dropped = set()
    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "r.json")
        for r in range(args.rounds):
            for i, cell in enumerate(cells):
                if cell in dropped:
                    continue
                s, c, v, t = cell
                exe = str(paths.sbvh_binary(args.build, c, v))
                print(f"\rround {r + 1}/{args.rounds} cell {i + 1}/{len(cells)} {os.path.basename(s)} {c} {v} {t}t   ",
                      end="", file=sys.stderr, flush=True)
                try:
                    subprocess.run([exe, "build", s, "--threads", str(t), "--reps", "1",
                                    "--quiet", "--json", out], check=True, timeout=args.timeout)
                except subprocess.TimeoutExpired:
                    dropped.add(cell)
                    print(f"\n{cell}: over {args.timeout} s, dropped", file=sys.stderr)
                    continue
                with open(out) as f:
                    rep = json.load(f)
                times[cell].extend(rep["build_ms"])
                if rep["build_ms"][0] > args.slow * 1000:
                    dropped.add(cell)  # pathological cell: one sample is enough to show it
                meta[cell] = {k: rep[k] for k in ("sah", "nodes", "references", "tree_hash", "compiler",
                                                  "openmp_runtime", "triangles")}
            write_json_atomic(args.out, {
                "machine": platform.node(), "processor": platform.processor(), "cpus": os.cpu_count(),
                "date": time.strftime("%Y-%m-%d %H:%M:%S"), "rounds_done": r + 1,
                "cells": [{"scene": os.path.basename(s), "compiler": c, "variant": v, "threads": t,
                           "build_ms": times[(s, c, v, t)], **meta.get((s, c, v, t), {})} for (s, c, v, t) in cells]})
    print(file=sys.stderr)

    for s in scenes:
        print(f"\n### {os.path.basename(s)}: median build ms of {args.rounds} (speedup over NoOpenMP, same compiler, 1 thread)\n")
        head = "| variant | " + " | ".join(f"{c} {t}t" for c in args.compilers for t in args.threads) + " |"
        print(head)
        print("|---|" + "---:|" * (len(args.compilers) * len(args.threads)))
        for v in args.variants:
            row = []
            for c in args.compilers:
                base = times.get((s, c, registry.BASE_VARIANT, 1))
                base_med = statistics.median(base) if base else None
                for t in args.threads:
                    tt = times.get((s, c, v, t))
                    if not tt:
                        row.append("-")
                        continue
                    med = statistics.median(tt)
                    row.append(f"{med:.0f} ({base_med / med:.2f}x)" if base_med else f"{med:.0f}")
            print(f"| {v} | " + " | ".join(row) + " |")
    print(f"\nwrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
