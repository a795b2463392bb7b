"""Scratch: does a fixed probe before and after a build track the build's time on this host?
Usage (from the repository root, after make build):
  g++ -O2 -o /tmp/probe results/amd-epyc-2c/probe/probe.cpp
  PROBE=/tmp/probe python3 results/amd-epyc-2c/probe/probe_corr.py 30 > LOG
Writes probe_corr.json beside this script: per build, its ms, steal, CPU ms and the mean of
the probe's two timings (before and after) for each half of the probe."""
import json, os, subprocess, sys
import numpy as np
from scipy.stats import spearmanr
n = int(sys.argv[1]) if len(sys.argv) > 1 else 30
here = os.path.dirname(os.path.abspath(__file__))
root = os.path.abspath(os.path.join(here, "..", "..", ".."))
exe = os.path.join(root, "build/clang/base/sbvh-NoOpenMP")
scene = os.path.join(root, "..", "shared", "scenes", "dragon.glb")
probe_exe = os.environ.get("PROBE", "/tmp/probe")
rows = []
def probe():
    a, b, *_ = subprocess.run([probe_exe], capture_output=True, text=True).stdout.split()
    return float(a), float(b)
for i in range(n):
    p0 = probe()
    subprocess.run([exe, "build", scene, "--threads", "1", "--quiet", "--json", "/tmp/pc.json"], check=True)
    p1 = probe()
    j = json.load(open("/tmp/pc.json")); u = j["rep_usage"][-1]
    rows.append({"ms": j["build_ms"][-1], "steal": u["steal_ms"], "cpu": u["cpu_ms"], "compute": (p0[0] + p1[0]) / 2,
                 "memory": (p0[1] + p1[1]) / 2, "p0": p0, "p1": p1})
    print(i, round(rows[-1]["ms"]), rows[-1]["steal"], [round(v, 1) for v in p0 + p1], flush=True)
json.dump(rows, open(os.path.join(here, "probe_corr.json"), "w"), indent=1)
ms = np.array([r["ms"] for r in rows]); st = np.array([r["steal"] for r in rows])
for k in ("compute", "memory"):
    v = np.array([r[k] for r in rows])
    print(k, "spearman with build ms", spearmanr(v, ms), "with steal", spearmanr(v, st))
print("steal vs ms", spearmanr(st, ms))
print("build ms range", ms.min(), ms.max(), "cv", ms.std() / ms.mean())
z = st == 0
print("samples without steal", int(z.sum()), "their build ms range", ms[z].min(), ms[z].max())
for k in ("compute", "memory"):
    v = np.array([r[k] for r in rows])
    print(k, "spearman with build ms, samples without steal", spearmanr(v[z], ms[z]))
