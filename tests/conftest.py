"""Shared pieces of the Python test suites (run with `python3 -m pytest tests`; pyproject.toml
puts scripts/ and tests/ on the import path): a fake sbvh binary that writes the JSON the real ones write, and an
environment of fake builds and scenes for the sweep tests."""
from __future__ import annotations

import contextlib
import io
import json
import os
import shutil
import tempfile
from pathlib import Path

import numpy as np
import pytest

from sbvhlib import paths, registry

ROOT = str(paths.ROOT)


@contextlib.contextmanager
def quiet():
    """Swallow what the tools print (pytest shows it for failing tests only anyway)."""
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
        yield


def real_binary(compiler: str = "gcc", variant: str = "NoOpenMP") -> Path | None:
    """A built sbvh binary, or None (the tests that need one skip)."""
    exe = paths.sbvh_binary(paths.BUILD, compiler, variant)
    return exe if os.access(exe, os.X_OK) else None



FAKE = r'''#!/usr/bin/env python3
import json, os, sys, time
exe = os.path.abspath(sys.argv[0])
variant = os.path.basename(exe).split("-", 1)[1]
compiler = os.path.basename(os.path.dirname(os.path.dirname(exe)))
args = sys.argv[1:]
if variant == "embree":  # build/<compiler>/tools/embree/sbvh-embree
    variant, compiler = "Embree", os.path.basename(os.path.dirname(os.path.dirname(os.path.dirname(exe))))
log = os.environ.get("FAKE_SBVH_LOG")
if log:
    with open(log, "a") as f:
        f.write(json.dumps([variant, compiler] + args) + "\n")
args = ["render" if a == "ao" else a for a in args]  # sbvh-embree ao: a render without a tree
if args[:1] == ["--version"]:
    print(f"sbvh {variant} {compiler} 0.0 fake runtime {{}}")
    sys.exit(0)
def opt(name, default=None):
    return args[args.index(name) + 1] if name in args else default
cmd, scene = args[0], args[1]
threads = int(opt("--threads", "1"))
slow = os.environ.get("FAKE_SLOW_VARIANT") == variant
per_build = float(os.environ.get("FAKE_BUILD_S", "0.01")) * (100 if slow else 1)
rt = {"name": "none"} if variant == "NoOpenMP" else {"name": "libfake", "library": "/fake", "max_active_levels": 2,
      "proc_bind": "false", "wait_policy": "default", "max_threads": threads, "openmp_version": 201511}
# Faults to plant, each naming the variant that has it.
fault = {k: os.environ.get("FAKE_" + k.upper()) == variant for k in ("other_tree", "scrambled_order", "bad_verify",
                                                                       "other_image", "crash")}
if fault["crash"]:
    sys.exit("fake sbvh: planted crash")
fixed = variant in os.environ.get("FAKE_FIXED_ORDER", "").split()
order = "0" * 16 if (fixed or threads == 1) and not fault["scrambled_order"] \
        else "%016x" % (hash((time.time(), os.getpid())) & 0xffffffffffffffff)
import random
jitter = float(os.environ.get("FAKE_JITTER", "0"))  # relative spread of the reported times
stolen = os.environ.get("FAKE_STEAL_VARIANT") == variant  # the machine steals time from its reps
def usage(ms, warmup):
    return {"warmup": warmup, "wall_ms": ms, "cpu_ms": ms * threads, "involuntary_switches": 1,
            "steal_ms": 0.5 * ms if stolen else 0.0, "foreign_cpu_ms": 0.0}
if cmd == "build":
    warm, reps = int(opt("--warmup", "0")), int(opt("--reps", "1"))
    times, rep_usage = [], []
    for i in range(warm + reps):
        time.sleep(per_build)
        ms = per_build * 1000 * (1 + 0.01 * i) * (1 + jitter * random.uniform(-1, 1))
        kind = "warm-up" if i < warm else "rep"
        sys.stderr.write(f"  {kind} {i + 1}/{warm + reps}: {ms:.1f} ms\r")
        sys.stderr.flush()
        rep_usage.append(usage(ms, i < warm))
        if i >= warm:
            times.append(ms)
    rep = {"build_ms": times, "build_ms_median": sorted(times)[len(times) // 2], "sah": 12.5, "triangles": 100,
           "references": 110, "nodes": 99, "leaves": 50, "depth": 9, "variant": variant, "compiler": compiler,
           "threads": threads, "openmp_runtime": rt, "tree_hash": "dcba" if fault["other_tree"] else "abcd",
           "tree_order_hash": order,
           "scene": scene, "scene_name": os.path.basename(scene), "rep_usage": rep_usage}
    if "--verify" in args:
        rep["verify"] = {"ok": not fault["bad_verify"], "errors": ["node 3: planted"] if fault["bad_verify"] else []}
    with open(opt("--json"), "w") as f:
        json.dump(rep, f)
    sys.exit(0)
if cmd == "render":
    time.sleep(per_build)
    reps = int(opt("--reps", "5"))
    k = [5.0 + 0.1 * i for i in range(reps)]
    rep = {"kernel_ms": k, "kernel_ms_median": sorted(k)[len(k) // 2], "wall_ms": k, "rays": 1000,
           "rays_per_second": 1000 / (sorted(k)[len(k) // 2] * 1e-3), "mean_value": 0.5,
           "build": {"sah": 12.5}, "build_ms": per_build * 1000, "runtime": rt, "variant": variant,
           "compiler": compiler, "triangles": 100, "platform": "FakeCL", "device": "fake device",
           "device_type": "cpu", "driver": "0", "width": 8, "height": 8, "spp": int(opt("--spp", "1")),
           "image_hash": "beef" if fault["other_image"] else "feed", "deterministic": True, "tree_order_hash": order,
           "tree_hash": "abcd", "rep_usage": [usage(x, False) for x in k]}
    if "--locality" in args:  # the scattered (non-zero) orders miss more, as in the paper's explanation
        misses = 2.0 if order == "0" * 16 or "--relayout" in args else 2.2
        rep["locality"] = {"rays": 1000, "node_fetches_per_ray": 20.0,
                           "misses_per_ray": {"gpu": {"l1": misses, "l2": misses / 4}, "cpu": {"l1": 3.0, "l2": 1.0}},
                           "layout": {"mean_child_distance": 3.0, "next_is_child_share": 1.0}}
    rep["relayout"] = {"kind": opt("--relayout", "none")}
    if "--convergence" in args:
        rep["convergence"] = [{"spp": s, "kernel_ms_median": s * 1.0, "rmse": 0.5 / s ** 0.5, "max_error": 1.0}
                              for s in (1, 2, 4, 8)]
        rep["reference"] = {"spp": 8}
    if opt("--out"):
        with open(os.environ["FAKE_PNG"], "rb") as src, open(opt("--out"), "wb") as dst:
            dst.write(src.read())
    with open(opt("--json"), "w") as f:
        json.dump(rep, f)
    sys.exit(0)
sys.exit(2)
'''


class FakeEnv:
    """A temporary folder with fake binaries in build/<compiler>/base/, two scene files,
    and a results root; env vars steer the fake binaries."""

    def __init__(self):
        self.dir = tempfile.mkdtemp(prefix="test-sweep-")
        self.build = os.path.join(self.dir, "build")
        self.results = os.path.join(self.dir, "results")
        self.log = os.path.join(self.dir, "calls.log")
        for c in paths.COMPILERS:
            base = os.path.join(self.build, c, "base")
            os.makedirs(base)
            for v in registry.names():
                p = os.path.join(base, f"sbvh-{v}")
                with open(p, "w") as f:
                    f.write(FAKE)
                os.chmod(p, 0o755)
        self.scenes = []
        for name in ("alpha", "beta"):
            p = os.path.join(self.dir, f"{name}.glb")
            with open(p, "wb") as f:
                f.write(b"not read by the fake binary")
            self.scenes.append(p)
        self.png = os.path.join(self.dir, "img.png")
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        plt.imsave(self.png, np.linspace(0, 1, 64).reshape(8, 8), cmap="gray")
        self.env = {"FAKE_SBVH_LOG": self.log, "FAKE_PNG": self.png, "FAKE_BUILD_S": "0.005",
                    "FAKE_FIXED_ORDER": " ".join(v.name for v in registry.load() if v.deterministic_order)}

    def add_embree(self):
        """The fake binary as the Embree driver too, where CMake puts it (paths.embree_binary)."""
        for c in paths.COMPILERS:
            p = paths.embree_binary(self.build, c)
            p.parent.mkdir(parents=True)
            p.write_text(FAKE)
            p.chmod(0o755)

    def __enter__(self):
        planted = ["FAKE_SLOW_VARIANT", "FAKE_OTHER_TREE", "FAKE_SCRAMBLED_ORDER", "FAKE_BAD_VERIFY", "FAKE_OTHER_IMAGE",
                   "FAKE_CRASH", "FAKE_JITTER", "FAKE_STEAL_VARIANT"]
        self.saved = {k: os.environ.get(k) for k in list(self.env) + planted}
        os.environ.update(self.env)
        return self

    def __exit__(self, *exc):
        for k, v in self.saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v
        shutil.rmtree(self.dir, ignore_errors=True)

    def args(self, *extra):
        return ["--preset", "smoke", "--build", self.build, "--results", self.results, "--machine", "fake-box",
                "--scenes", *self.scenes, "--no-progress", *extra]

    def calls(self):
        if not os.path.exists(self.log):
            return []
        with open(self.log) as f:
            return [json.loads(line) for line in f if line.strip() and "--version" not in line]

    def cells(self, preset="smoke"):
        out = []
        for dp, _, fs in os.walk(os.path.join(self.results, "fake-box", preset, "cells")):
            out += [os.path.join(dp, f) for f in fs]
        return sorted(out)


@pytest.fixture
def fake_env():
    with FakeEnv() as fx:
        yield fx
