#!/usr/bin/env python3
"""The paper's figures, redrawn from the stored sweep results alone (no build, no run):
PNG and SVG into RESULTS/figures/, one set per machine (the machine's name is in each
file name and title).

  fig5_renders_<m>            AO renders of each scene: the convergence reference, on a grey
                              background, tone-mapped (gamma 2.2) so that white objects show
  fig6_build_time_gcc_<m>     build time (s, log scale) against threads per variant, gcc (paper fig. 6)
  fig7_build_time_clang_<m>   the same for clang, same scale type (paper fig. 7)
  fig8_scaling_<m>_<scene>    speedup against threads on the machine with the most threads,
                              its largest scene (paper fig. 8: Powerplant on a Xeon w7-3465X)
  fig9_render_time_<m>        render time per variant's tree, box plots (paper fig. 9)
  fig9b_locality_<m>          beside it, the cause: cache misses per ray of each fresh build's
                              node order (cache-model replay) and render time relative to the
                              base's, in the builder's order and after a depth-first relayout
  error_vs_time_<m>           AO RMSE against render time per spp (--convergence)
  time_to_image_<m>           build + render time against AO error, per variant and compiler
  sah_vs_build_<m>            SAH cost against build time, every variant x compiler, and Embree's
                              rtcBuildBVH (high quality) where the sweep has its row (a star)
  speedup.md, speedup.csv     speedup table over NoOpenMP at 1 thread, every machine
  fig8_model_<m>_<scene>      PREDICTED speedup against threads 1..64 from the scaling model
                              (scripts/predict.py, lines), the measured medians overlaid (markers)
  span_by_depth_<m>           where each variant's critical path runs: its time by BVH depth
                              (from the 1-thread task traces; the model's, not a timing)

A cell's point is the median of its samples (one per process) with the 95% order-statistic
interval (the samples' range, dashed, where there are fewer than 6); a speedup is the
Hodges-Lehmann ratio with its 95% interval. A cell that timed out is drawn at the lower bound
of its time with an upward triangle (in speedups: an upper bound, downward triangle), in
every figure that has it.

Usage: figures.py [--results results] [--out results/figures] [--machines NAME ...]"""
from __future__ import annotations

import argparse
import os
import sys

from sbvhlib.figures import draw_all
from sbvhlib.paths import ROOT


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--results", default=str(ROOT / "results"))
    ap.add_argument("--out", help="default: RESULTS/figures")
    ap.add_argument("--machines", nargs="+", help="only these result sets")
    ap.add_argument("--preset", "--scale", dest="preset", default="auto",
                    help="which preset's results (auto: the study's, paper > default > smoke)")
    args = ap.parse_args(argv)
    out_dir = args.out or os.path.join(args.results, "figures")
    drawn = draw_all(args.results, out_dir, args.machines, args.preset)
    if drawn is None:
        print(f"figures.py: no results under {args.results} (run scripts/sweep.py first)", file=sys.stderr)
        return 1
    written, machines = drawn
    for p in written:
        print(os.path.relpath(p, os.getcwd()))
    print(f"figures.py: wrote {len(written)} files for {machines} machine(s) into {out_dir}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
