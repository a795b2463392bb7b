#!/usr/bin/env python3
"""RESULTS/REPORT.md from the stored sweep results alone: a verdict on each claim of the paper
(holds, does not hold, inconclusive, cannot be tested on this machine), what each verdict rests
on, and the sections behind them. The rules are sbvhlib/report's (its docstring, and "Method"
in the report; docs/measurement.md explains them).

Usage: report.py [--results results] [--out results/REPORT.md] [--preset auto|NAME] [--noise-only]"""
from __future__ import annotations

import argparse
import os
import sys

from sbvhlib import results as resultslib
from sbvhlib.paths import ROOT
from sbvhlib.report import Context, make_report, measure_noise


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--results", default=str(ROOT / "results"))
    ap.add_argument("--out", help="default: RESULTS/REPORT.md")
    ap.add_argument("--preset", "--scale", dest="preset", default="auto")
    ap.add_argument("--noise-only", action="store_true", help="print the noise floor of each machine and stop")
    args = ap.parse_args(argv)
    results_root = os.path.abspath(args.results)
    if args.noise_only:
        machines = resultslib.load(results_root, args.preset)
        for name, mr in machines.items():
            ctx = Context(mr)
            print(f"{name}: " + " ".join(measure_noise(ctx)))
        return 0 if machines else 1
    out = args.out or os.path.join(results_root, "REPORT.md")
    judged = make_report(results_root, out, args.preset)
    if judged is None:
        print(f"report.py: no results under {results_root}; wrote an empty {out}", file=sys.stderr)
        return 1
    for j in judged:
        v, _ = j.overall()
        print(f"claim {j.key}: {v}: {j.title}")
    print(f"wrote {out}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
