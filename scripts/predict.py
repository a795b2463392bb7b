#!/usr/bin/env python3
"""The scaling model (issue 10): each OpenMP variant's task graph is traced from its real clang
binary at one thread (omp/trace/task_trace.cpp), and model/ (sbvh-model) gives its work, span
and span by depth and replays it on 1..128 simulated workers. Its costs are calibrated on one
scene and the predictions judged on the others.

  predict.py --calibrate [--scene FILE] [--samples K] [--json OUT]
      On the calibration scene (interior-100k), K interleaved rounds of: a traced and an untraced
      1-thread build of every OpenMP variant (clang: the trace tool's cost per event, from the
      difference), untraced builds at 1 and 2 threads with clang and gcc. Fits, at 2 threads, the
      costs of a deferred task, a steal and a fork per extra thread (clang; gcc with its measured
      work ratio per variant). Writes results/<machine>/model/calibration.json.
  predict.py --scene FILE --variants V... --threads LIST --json OUT
      Traces every variant once on FILE and writes, per variant, work_ms, span_ms, parallelism,
      burdened span, span by depth, predicted_ms (threads -> ms) and measured_ms (threads -> the
      median of the sweep's samples on this machine, where it has them), for clang and gcc.
      A variant whose chunks follow the thread count (--parallel-top) is also traced as one
      worker told each P >= 2 of LIST (OMP_THREAD_LIMIT=1), and its time at P replays that
      graph (graph_by_threads: each one's span and parallelism).
  predict.py --all        (make predict) the calibration, then every default scene present.
  predict.py --remeasure [JSON...]
      The sweep's current medians put beside stored predictions (after `make reproduce`), which
      are not traced again: only cells that built the traced tree are used.

Predictions are labelled as such everywhere they appear; the report and the figures keep them
apart from measurements. The gcc builds cannot be traced (libgomp has no OMPT): their graph is
the clang graph with every duration multiplied by gcc's measured 1-thread time ratio for the
variant, and gcc's own fitted costs.
"""
from __future__ import annotations

import argparse
import sys

from sbvhlib import paths
from sbvhlib.prediction import THREADS, run


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--calibrate", action="store_true", help="calibrate the costs (on --scene, default interior-100k)")
    ap.add_argument("--all", action="store_true", help="calibrate, then predict every default scene present")
    ap.add_argument("--remeasure", nargs="*", metavar="JSON",
                    help="put the sweep's current medians beside stored predictions, tracing nothing "
                         "(default: every scene file of results/<machine>/model)")
    ap.add_argument("--scene", help="a scene name of the manifest or a .glb file")
    ap.add_argument("--variants", nargs="+", help="default: every OpenMP variant")
    ap.add_argument("--threads", default=",".join(str(t) for t in THREADS))
    ap.add_argument("--json", help="output file (default: results/<machine>/model/<scene>.json or calibration.json)")
    ap.add_argument("--calibration", help="calibration file (default: results/<machine>/model/calibration.json)")
    ap.add_argument("--samples", type=int, default=5, help="calibration rounds")
    ap.add_argument("--trace-samples", type=int, default=3, help="traced builds per variant (the median one is used)")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--build", default=str(paths.BUILD))
    ap.add_argument("--results", default=str(paths.RESULTS), help="where the sweep's measurements are")
    ap.add_argument("--machine", help="machine name (default: from the CPU)")
    return run(ap.parse_args(argv))


if __name__ == "__main__":
    sys.exit(main())
