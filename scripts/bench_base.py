#!/usr/bin/env python3
"""Single-threaded builder benchmark: median of --reps builds (after a warm-up) per scene
and compiler, scene loading excluded, as `sbvh build` measures it. Prints a table and
writes the raw reports to results/<machine>/bench_base.json (atomically).

Usage: bench_base.py --build build --compilers gcc clang --scenes a.glb b.glb [--reps 5]"""
import argparse
import json
import os
import platform
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from sbvhlib import paths  # noqa: E402
from sbvhlib import variants as registry  # noqa: E402
from sbvhlib.files import write_json_atomic  # noqa: E402
from sbvhlib.machine import machine_name  # noqa: E402  results/<machine>/, as the sweeps name it


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--build", default=str(paths.BUILD))
    ap.add_argument("--compilers", nargs="+", default=list(paths.COMPILERS))
    ap.add_argument("--variant", default=registry.BASE_VARIANT)
    ap.add_argument("--scenes", nargs="+", required=True)
    ap.add_argument("--reps", type=int, default=5)
    ap.add_argument("--out", default=str(paths.RESULTS / machine_name() / "bench_base.json"))
    ap.add_argument("extra", nargs="*", help="builder options passed on to sbvh build (after --)")
    args = ap.parse_args()

    reports = []
    with tempfile.TemporaryDirectory() as tmp:
        for scene in args.scenes:
            if not os.path.exists(scene):
                print(f"skip {scene}: absent")
                continue
            for compiler in args.compilers:
                exe = str(paths.sbvh_binary(args.build, compiler, args.variant))
                out = os.path.join(tmp, "r.json")
                print(f"{os.path.basename(scene)} {compiler}: {args.reps} builds ...", flush=True)
                subprocess.run([exe, "build", scene, "--reps", str(args.reps), "--warmup", "1",
                                "--json", out, "--quiet", *args.extra], check=True)
                with open(out) as f:
                    r = json.load(f)
                r["bench_compiler"] = compiler
                reports.append(r)
    print("\n| scene | compiler | median ms | builds (ms) | SAH | references (+dup %) | nodes |")
    print("|---|---|---:|---|---:|---:|---:|")
    for r in reports:
        times = ", ".join(f"{t:.0f}" for t in r["build_ms"])
        print(f"| {r['scene_name']} | {r['bench_compiler']} | {r['build_ms_median']:.0f} | {times} | "
              f"{r['sah']:.2f} | {r['references']} (+{r['duplication_percent']:.1f}) | {r['nodes']} |")
    write_json_atomic(args.out, {"machine": platform.node(), "cpu": platform.processor(), "reports": reports})
    print(f"\nwrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
