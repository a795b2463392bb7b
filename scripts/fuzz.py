#!/usr/bin/env python3
"""Run the fuzz targets (fuzz/: the scene loader from bytes, the builder from a triangle soup,
the render framing): each regression input of fuzz/regressions/<target> once, then libFuzzer
for --seconds a target on its seed corpus (fuzz/corpus/<target>), growing build/fuzz-corpus
(never the seed corpus itself); then, with --coverage-build, the loader's line coverage over
the seeds and what the run added. A crashing input is kept under build/fuzz-findings/<target>:
once fixed it belongs in fuzz/regressions/<target>. `make fuzz` (FUZZ_SECONDS) runs this;
`make test` runs it with --smoke --seconds 5, on a throw-away corpus.

Usage: fuzz.py [--build build/asan] [--seconds 60] [--target NAME ...] [--smoke]
               [--coverage-build build/fuzz-coverage]
Exit: 1 where any target found something, else 0."""
from __future__ import annotations

import argparse
from pathlib import Path

from sbvhlib import fuzzing, paths


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--build", type=Path, default=paths.BUILD / "asan", help="the sanitized build with SBVH_FUZZ")
    ap.add_argument("--seconds", type=int, default=60, help="libFuzzer's time a target (0: replay only)")
    ap.add_argument("--target", action="append", choices=fuzzing.TARGETS, help="only these (repeatable)")
    ap.add_argument("--smoke", action="store_true", help="grow a throw-away corpus instead of build/fuzz-corpus")
    ap.add_argument("--coverage-build", type=Path, help="a build with SBVH_COVERAGE: report the loader's line coverage")
    args = ap.parse_args()

    targets = args.target or list(fuzzing.TARGETS)
    missing = [t for t in targets if not fuzzing.binary(args.build, t).is_file()]
    if missing:
        print(f"fuzz.py: {', '.join(str(fuzzing.binary(args.build, t)) for t in missing)} missing: "
              "`make fuzz` builds them")
        return 2
    work = None if args.smoke else paths.BUILD / "fuzz-corpus"
    runs = fuzzing.run_all(args.build, targets, args.seconds, work, paths.BUILD / "fuzz-findings")
    if args.coverage_build and "scene_loader" in targets:
        corpus = [fuzzing.FUZZ / "corpus" / "scene_loader"] + ([work / "scene_loader"] if work else [])
        print("loader line coverage over", ", ".join(paths.relative_to_root(c) for c in corpus) + ":")
        print(fuzzing.loader_coverage(args.coverage_build, corpus))
    found = [f"{r.target}: {f}" for r in runs for f in r.findings]
    for f in found:
        print("FOUND", f)
    return 1 if found else 0


if __name__ == "__main__":
    raise SystemExit(main())
