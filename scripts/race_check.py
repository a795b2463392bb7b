#!/usr/bin/env python3
"""Race freedom of the OpenMP variants: each one, built with clang and ThreadSanitizer,
builds small scenes at 2 and 4 threads with the Archer OMPT tool loaded (it tells TSan
about OpenMP's synchronisation, so tasks, taskwait and barriers are not false positives).
A variant passes when Archer is active and TSan reports nothing. The RaceCanary variant
(TaskingOnly without its critical section, tests/race-canary.series) must be reported:
if it is not, the check itself is blind and fails.

The tool has two blind spots, both seen with LLVM 14's Archer, and the check says which
reports fall into them instead of passing or failing on them:

- Memory that libomp allocates itself (task descriptors with their firstprivate copies)
  is recycled by libomp's own allocator, which TSan does not see (libomp is not
  instrumented): a new task's write into a recycled descriptor is reported against the
  previous task's read. Reports whose memory libomp allocated are counted apart and
  ignored; the program's own memory (the builder's arrays, stacks, globals) is judged.
- ParallelFor alone nests a parallel region inside tasks. tests/archer_nested_probe.cpp is
  a race-free program with that pattern in the builder's shape, run PROBE_RUNS times; when
  the tool flags any run, it cannot judge nested regions inside tasks, so ParallelFor is
  checked with the nested region serialised (OMP_MAX_ACTIVE_LEVELS=1: every task, critical
  section and data-sharing clause still runs concurrently; must be clean) and its nested
  runs are reported as inconclusive. When every probe run is clean, ParallelFor's nested
  runs must be clean too.

Usage: race_check.py --build build/tsan [--threads 2 4] [--scenes ...]"""
from __future__ import annotations

import argparse
import glob
import os
import re
import sys
from dataclasses import dataclass
from pathlib import Path

from sbvhlib import paths, registry, runner
from sbvhlib.tally import Tally

SCENES = [paths.GENERATED_SCENES / "interior-10k.glb", paths.GENERATED_SCENES / "spanning.glb"]
NESTED_REGION_PATCH = "axis-parallel-for.patch"  # opens a parallel for in each split search


def find_archer() -> str:
    for pattern in ("/usr/lib/llvm-*/lib/libarcher.so", "/usr/lib/*/libarcher.so"):
        hits = sorted(glob.glob(pattern))
        if hits:
            return hits[-1]
    sys.exit("race_check: libarcher.so not found (Debian: libomp-14-dev)")


PROBE_RUNS = 5  # each run flags the tool in about 19 of 20 runs here
_LOCATION = re.compile(r"Location is heap block[^\n]*\n((?:[ \t]+#\d+[^\n]*\n)+)")


def in_libomp_memory(report: str) -> bool:
    """Whether a TSan report is about memory that libomp allocated: the first frame of the
    allocation stack that is not the allocator itself lies in libomp."""
    m = _LOCATION.search(report)
    if not m:
        return False
    frames = [f for f in m.group(1).splitlines() if not re.search(r"\b(malloc|calloc|realloc|operator new)\b", f)]
    return bool(frames) and "libomp.so" in frames[0]


@dataclass
class Run:
    returncode: int | None
    races: int          # reports on the program's own memory
    libomp_reports: int  # reports on memory libomp allocated (ignored, see above)
    archer_on: bool
    output: str


def run(exe: Path, scene: Path | None, threads: int, archer: str, extra_env: dict[str, str] | None = None) -> Run:
    env = dict(os.environ, OMP_TOOL_LIBRARIES=archer, ARCHER_OPTIONS="verbose=1", **(extra_env or {}),
               TSAN_OPTIONS="halt_on_error=0 exitcode=66 report_signal_unsafe=0 history_size=4 "
                             "ignore_noninstrumented_modules=1")  # libomp itself is not instrumented
    cmd = [exe] if scene is None else [exe, "build", scene, "--threads", str(threads), "--quiet"]
    f = runner.run(cmd, timeout=600, env=env)
    reports = f.output.split("WARNING: ThreadSanitizer:")[1:]
    libomp = sum(in_libomp_memory(r) for r in reports)
    return Run(f.returncode, len(reports) - libomp, libomp, "Archer detected OpenMP application" in f.output,
               f.output)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--build", type=Path, default=paths.BUILD / "tsan")
    ap.add_argument("--threads", nargs="+", type=int, default=[2, 4])
    ap.add_argument("--scenes", nargs="+", type=Path, default=SCENES)
    args = ap.parse_args()
    archer = find_archer()
    openmp = [v for v in registry.load() if v.uses_openmp]
    # Variants that open a parallel region inside tasks: the tool's blind spot (see above).
    nesting = {v.name for v in openmp if v.parallel_recursion and NESTED_REGION_PATCH in v.patches}
    probe_reports = []
    for _ in range(PROBE_RUNS):
        r = run(args.build / "base" / "archer_nested_probe", None, 4, archer, {"OMP_MAX_ACTIVE_LEVELS": "2"})
        if not r.archer_on or r.returncode not in (0, 66):
            sys.exit(f"race_check: the nested-region probe did not run under Archer (exit {r.returncode}):\n"
                     f"{r.output[-2000:]}")
        probe_reports.append(r.races)
    nested_judgeable = not any(probe_reports)
    print(f"note: race-free nested-region probe, {PROBE_RUNS} runs: {probe_reports} reports -> nested regions "
          "inside tasks are " + ('judged' if nested_judgeable else
                                 'NOT judgeable by this tool; their nested runs are inconclusive'))
    runs = []
    for v in openmp:
        runs.append((v.name, {}))
        if v.name in nesting:
            runs.append((v.name, {"OMP_MAX_ACTIVE_LEVELS": "1"}))
    runs.append(("RaceCanary", {}))
    tally = Tally()
    ignored = 0
    for variant, extra in runs:
        exe = args.build / "base" / f"sbvh-{variant}"
        for scene in args.scenes:
            for t in args.threads:
                r = run(exe, scene, t, archer, extra)
                ignored += r.libomp_reports
                label = f"{variant}{' (nested serialised)' if extra else ''} {scene.name} {t} threads"
                aside = f"; {r.libomp_reports} on libomp's own memory ignored" if r.libomp_reports else ""
                if not r.archer_on:
                    tally.fail(label, f"Archer was not loaded ({archer})\n{r.output[-1500:]}")
                elif variant == "RaceCanary":
                    tally.check(r.races > 0, label,
                                f"canary {'caught' if r.races else 'NOT caught'} ({r.races} reports{aside})")
                elif variant in nesting and not extra and not nested_judgeable and r.races:
                    tally.unsure(label, f"{r.races} reports, inconclusive (the tool flags the race-free probe too)")
                elif r.races or r.returncode not in (0, 66) or (r.returncode == 66 and not r.libomp_reports):
                    tally.fail(label, f"{r.races} ThreadSanitizer reports, exit {r.returncode}\n{r.output[-4000:]}")
                else:
                    tally.ok(label, "no race" + aside)
    if ignored:
        print(f"note: {ignored} reports on memory libomp allocated (its recycled task memory) were ignored")
    return tally.finish()


if __name__ == "__main__":
    sys.exit(main())
