#!/usr/bin/env python3
"""The measurement engine: every timing of the project (the study's sweeps, the builder and
variant benchmarks, the noise floor) is a preset of this one runner, with one cell schema.

Samples are independent and comparable:
  - a sample is one process (`sbvh-V build` with warm-up builds, then `reps` timed builds;
    or `sbvh-V render`: a fresh build, so a fresh node order, then timed renders, and the
    locality replay of the same rays through cache models, locality/replay.h); every
    rep is stored and the process's median is its sample;
  - the sweep runs in rounds; each round visits every cell that still needs samples once, in
    an order shuffled afresh per round (seeded; seed and orders are stored in rounds.json);
    the base variant of a scene x compiler is visited in every round in which any of its
    cells is, so every comparison with it is interleaved;
  - per rep the binary records wall and CPU time, involuntary context switches, and the
    machine's steal and foreign CPU time; a rep is disturbed when (see DISTURBED) the
    hypervisor stole, or other programs used, more than a set share of it, or, at 1 thread,
    the process was off the CPU for a tenth of it. A disturbed sample is measured again
    (at most RETRIES times in a round) and kept, marked; statistics use the undisturbed ones;
  - before and after each sample's process a fixed loop is timed (sbvhlib/probe.py, stored as
    probe_ms): a host that runs the VM slower shows there and nowhere above; it is recorded,
    not used to leave samples out; but a base sample at 1 thread more than 1.5x slower than
    its median in the machine's other result sets (sbvhlib/host_speed.py) stops the sweep
    before it is stored, since nothing it measured then would compare (--slow-host-ok: warn,
    go on; one 1.5x faster is noted and kept);
  - a base build without a sample yet goes first in its round, since its time sets the
    time-outs of its scene x compiler (a cell that has none would get timeout_max);
  - rounds continue until every cell's 95% interval of the median (order statistics, needs
    6 samples) is within +/- the preset's precision, its max samples are reached, or the
    preset's time budget is spent; each cell stores the precision it reached.

Cell files: RESULTS/<machine>/<preset>/cells/<kind>/<scene>/<compiler>/<variant>/t<NNN>.json
(kind: build, render, relayout, convergence, noise; a relayout cell is a render cell whose
tree is renumbered depth-first before rendering, the causal test of the paper's claim that
node order costs render time), written atomically after every sample, so an
interrupted sweep loses nothing and resumes where it stopped (same command). A stored cell
measured from other builder sources (base/, patches/, omp/, tools/, CMakeLists.txt:
git_info's `sources`), or on another file of its scene (its SHA-256), starts again, so that
no cell mixes the times of two builders or two scenes. A cell whose sample runs longer than
its time-out (a multiple of its scene's base build) is stopped, stored as timed out with the
builds it finished (a lower bound, never a measurement) and not run again unless
--retry-timeouts.

Presets (--preset, or $SCALE; --scale is the same option):
  smoke           3 tiny scenes, 2 samples per cell; part of `make test` (about 2 minutes)
  default         the study on hairball-200k, interior-100k and dragon (when ../shared/scenes
                  is there), renders, convergence and the noise arms; budget 55 minutes
  paper           the paper's six scenes once `make fetch-scenes` has fetched them
  bench           the serial builder on bunny and dragon, 1 thread (`make bench`)
  bench-variants  every variant at 1 and 2 threads on dragon and hairball-200k
  noise           the machine's noise floor: one binary as two identical arms (`make noise`)
  manycore        dragon at 1-16 threads in 9 minutes, for a 16-core machine (`make bundle`'s run.sh)
  beyond          the variants beyond the paper against the best paper ones, 1 and 2 threads, clang
  cutoff          FutureTaskCutoff's cut-off swept over 2^8 .. 2^16 references, 2 threads, clang
  target          issue 12's targets to +/-2% on dragon, hairball-300k, hairball-200k and
                  interior-100k: NoOpenMP at 1 thread against the best paper and future
                  variants and Embree at 2 threads, clang (`make target`)

The Embree row (--embree, or --variants ... Embree; bench-variants has it): where
tools/embree/sbvh-embree is built, build cells of variant Embree (rtcBuildBVH, high quality,
with the same report) at the variants' thread counts, and a render cell of Embree's CPU
ambient occlusion on the same rays (`sbvh-embree ao`), under the first compiler that has the
driver. Without the driver the row is absent and the sweep says so; the results keep it out
of every verdict (sbvhlib/registry.py BASELINES).

Usage: sweep.py [--preset NAME] [--results results] [--machine NAME] [--build build]
                [--scenes NAME|FILE ...] [--threads 1 2 4-8] [--compilers gcc clang]
                [--variants ...] [--budget S] [--min-samples N] [--max-samples N]
                [--seed S] [--no-render] [--kinds KIND ...] [--list] [--dry-run] [--max-cells N] [--force]
                [--retry-timeouts] [--no-images] [--embree | --no-embree]"""
from __future__ import annotations

import argparse
import os
import sys

from sbvhlib import paths
from sbvhlib.presets import PRESETS
from sbvhlib.sweep import KINDS, run


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--preset", "--scale", dest="preset", choices=sorted(PRESETS),
                    default=os.environ.get("SCALE") or "default")
    ap.add_argument("--results", default=str(paths.RESULTS), help="results root (default: results/)")
    ap.add_argument("--machine", help="folder name under the results root (default: $SBVH_MACHINE, else a "
                                      "slug of the CPU model and CPU count)")
    ap.add_argument("--build", default=str(paths.BUILD))
    ap.add_argument("--manifest", default=str(paths.MANIFEST))
    ap.add_argument("--scenes", nargs="+", metavar="NAME|FILE")
    ap.add_argument("--compilers", nargs="+", choices=paths.COMPILERS)
    ap.add_argument("--variants", nargs="+", metavar="VARIANT")
    ap.add_argument("--threads", nargs="+", metavar="N|A-B", help="thread counts (default: 1..nproc, sparser above 8)")
    ap.add_argument("--min-samples", type=int, help="samples per build cell at least")
    ap.add_argument("--max-samples", type=int, help="samples per build cell at most")
    ap.add_argument("--budget", type=float, help="seconds after which no sample is started (resume later)")
    ap.add_argument("--seed", type=int, default=20261215, help="seed of the rounds' orders")
    ap.add_argument("--no-render", action="store_true", help="no render or convergence cells")
    ap.add_argument("--no-noise", action="store_true", help="no noise-floor arms")
    ap.add_argument("--kinds", nargs="+", choices=KINDS, metavar="KIND",
                    help=f"only cells of these kinds ({', '.join(KINDS)}); e.g. render relayout to add the "
                         f"render sweep to a result set without measuring its builds again")
    ap.add_argument("--device", type=int, help="OpenCL device index passed to sbvh render")
    ap.add_argument("--embree", action="store_true", help="add the Embree row where tools/embree is built "
                                                          "(bench-variants has it; --no-embree leaves it out)")
    ap.add_argument("--no-embree", action="store_true", help="no Embree row")
    ap.add_argument("--no-images", action="store_true",
                    help="the binaries cannot write images (the portable flavour): renders keep none")
    ap.add_argument("--timeout-min", type=float, help="seconds, lower bound of a sample's time-out")
    ap.add_argument("--timeout-max", type=float, help="seconds, upper bound (and the time-out without a base)")
    ap.add_argument("--max-cells", type=int, help="stop after this many samples (resume later)")
    ap.add_argument("--force", action="store_true", help="start every cell again")
    ap.add_argument("--slow-host-ok", action="store_true",
                    help="go on where a base sample says the host runs slowed (sbvhlib/host_speed.py): warn only")
    ap.add_argument("--retry-timeouts", action="store_true", help="measure timed-out cells again")
    ap.add_argument("--list", action="store_true", help="list the cells and their state; run nothing")
    ap.add_argument("--dry-run", action="store_true", help="print what would run and an estimate; run nothing")
    ap.add_argument("--no-progress", action="store_true", help="no progress bar (one line per sample)")
    return ap.parse_args(argv)


def main(argv: list[str] | None = None) -> int:
    return run(parse_args(argv))


if __name__ == "__main__":
    sys.exit(main())
