"""What the README of this folder says, from its cells: each cell's median against the same
cell of ../target (the run of 84b1c53, same builder code), the steal and CPU time the
disturbance rule reads, and the report's host-probe line.
  python3 results/intel-xeon-2c/slow-host-target/compare.py   (from the repository root)"""
import glob
import os
import sys

here = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(here, "..", "..", "..", "scripts"))
import report  # noqa: E402
from sbvhlib import host_speed, results as resultslib, stats  # noqa: E402
from sbvhlib.files import read_json  # noqa: E402

cells, ratios, steal, cpu_wall = [], [], [], []
for path in sorted(glob.glob(os.path.join(here, "cells", "build", "*", "*", "*", "*.json"))):
    slow = read_json(path)
    usual = read_json(path.replace(os.sep + "slow-host-target" + os.sep, os.sep + "target" + os.sep))
    cells.append(slow)
    a = stats.median([s["value"] for s in resultslib.valid_samples(slow)])
    b = stats.median([s["value"] for s in resultslib.valid_samples(usual)])
    same = resultslib.tree_hashes(slow) == resultslib.tree_hashes(usual)
    ratios.append(a / b)
    print(f"{slow['scene']:14} {slow['variant']:30} t{slow['threads']}  {a:7.0f} ms against {b:6.0f} ms: "
          f"{a / b:.2f}x  same tree: {same}")
    for s in slow["samples"]:
        if s.get("status") == "ok":
            for rep in s["report"]["rep_usage"][1:]:  # the timed reps, after the warm-up
                steal.append(rep.get("steal_ms") or 0.0)
                if slow["threads"] == 1:
                    cpu_wall.append(rep["cpu_ms"] / rep["wall_ms"])
print(f"slower by {min(ratios):.2f}-{max(ratios):.2f}x; steal a rep: median {stats.median(steal):.0f} ms, "
      f"max {max(steal):.0f} ms; 1-thread CPU / wall at least {min(cpu_wall):.3f}")
print("\n".join(report.probe_lines(cells)))
# The host-speed line the report would print had this run stayed in ../target: its base against
# the machine's preset folders other than target (sbvhlib/host_speed.py).
print("\n".join(host_speed.report_lines(resultslib.MachineResults("intel-xeon-2c", here, "target", None, cells))))
