"""Synthetic result sets, as sweep.py writes them (schema 2), from a model of the paper's claims
whose truth each test chooses: every claim true ("holds"), every claim false ("fails"), the
true model under 25% noise, and with a failing null control. The report must give each
claim the verdict its model implies, and never the opposite one."""
from __future__ import annotations

import math
import os
from dataclasses import dataclass, field

import numpy as np

from sbvhlib import files, registry

BASE = registry.BASE_VARIANT
# The variants the model covers: the paper's. The future group (beyond the paper) makes no
# claim, and leaving it out keeps every draw of the random streams what it was before such
# variants existed (a variant more would shift every later cell's draws).
VARIANTS = [v.name for v in registry.load() if v.group != "future"]


@dataclass
class Model:
    holds: bool = True                  # every claim true, or every claim false
    noise: float = 0.01                 # lognormal sigma of one sample
    samples: int = 10                   # per build cell
    render_builds: int = 5              # fresh builds per render cell
    drift_base: float = 0.0             # the base's odd rounds slower by this (breaks its null control)
    render_control_off: float = 0.0     # axis-only renders slower than the base's by this (breaks that control)
    seed: int = 1
    scenes: tuple = (("big", 500000, 4000.0), ("small", 50000, 400.0))
    compilers: tuple = ("gcc", "clang")
    timed_out: list = field(default_factory=list)  # (compiler, variant, threads) stored as time-outs
    timeouts: int = 3                   # ... each with this many timed-out samples


def speedup(m: Model, v: str, c: str, t: int) -> float:
    """The model's true speedup over the base at t threads (1-thread base = 1)."""
    T = m.holds
    if v == BASE:
        return 1.0
    if t == 1:  # claim 8: a small cost (true) or none, slightly faster (false)
        return 1 / 1.06 if T else 1.02
    if v in ("TaskingOnly", "Tasks", "Taskloop"):
        s = 1 + 1.3 * math.log(min(t, 16))        # claims 1 and 4: log scaling, stops at 16
        if not T:
            s = 0.30 * t                           # linear, and below 3x at 8 threads
        if v == "TaskingOnly":                     # claim 2: the axis tasks add 15% (or cost 10%)
            s /= 1.15 if T else 1 / 1.10
        if v == "Taskloop" and not T:              # claim 3: Tasks and Taskloop the same (or 20% apart)
            s /= 1.20
        return s
    if v == "ParallelFor":                          # claim 7: gcc 5x slower; clang in line with Tasks
        if c == "gcc":
            return 0.2 if T else 1.3
        return speedup(m, "Tasks", c, t) / (1.05 if T else 2.0)
    if v in registry.group("axis-only"):            # claim 6: a moderate gain, NoTaskingFor best, flat past 3
        gain = (1.25 if T else 0.9) * (1.0 if t >= 2 else 1.0)
        if v == "NoTaskingFor":
            gain *= 1.10 if T else 0.85
        if v == "NoTaskingTaskloop" and not T:
            gain *= 1.0 / 1.20                      # also breaks claim 3 for the axis-only pair
        if t > 3:
            gain *= 1.0 if T else 1.0 + 0.1 * (t - 3)
        return gain
    return 1.0


def write(root: str, name: str, cpus: int, threads: list[int], m: Model, with_renders: bool = True) -> str:
    rng = np.random.default_rng(m.seed)
    pdir = os.path.join(root, name, "default")
    meta = {"name": name, "cpu_model": f"Synthetic {cpus}-core", "cpu": {"usable_cpus": cpus, "logical_cpus": cpus,
            "physical_cores": cpus}, "memory_bytes": 2 ** 34, "os": {"name": "TestOS", "kernel": "1", "arch": "x"},
            "compilers": {"gcc": {"cxx_version": "g++ 12"}, "clang": {"cxx_version": "clang 14"}},
            "git": {"commit": "f" * 40, "dirty": False}, "disturbance_thresholds": {"steal": 0.05, "foreign": 0.1,
                                                                                     "off_cpu": 0.1}}
    files.write_json_atomic(os.path.join(pdir, "machine.json"), meta)
    files.write_json_atomic(os.path.join(pdir, "rounds.json"), {"seed": 1, "rounds": [{"index": r} for r in range(m.samples)],
                                                                "stopped": "every cell has its samples"})

    def record(kind, scene, c, v, t, samples, arm=None, **extra):
        key = f"{kind}/{scene}/{c}/{v}/t{t:03d}" + (f"/arm{arm}" if arm is not None else "")
        rec = {"schema": 2, "key": key, "kind": kind, "preset": "default", "scene": scene, "scene_path": scene,
               "compiler": c, "variant": v, "threads": t, "arm": arm, "spec": {}, "status": "ok", "samples": samples,
               "machine": meta, "git": meta["git"], "precision": {"target": 0.03, "reached": True},
               "report": next((s["report"] for s in reversed(samples) if "report" in s), None), **extra}
        files.write_json_atomic(os.path.join(pdir, "cells", key + ".json"), rec)

    def build_samples(scene, tris, base_ms, c, v, t):
        out = []
        for r in range(m.samples):
            ms = base_ms / speedup(m, v, c, t) * math.exp(m.noise * rng.standard_normal())
            if v == BASE and r % 2:
                ms *= 1 + m.drift_base
            fixed = v == BASE or v in registry.group("axis-only") or t == 1 or not m.holds  # claim 5a
            order = "0" * 16 if fixed else f"{rng.integers(1 << 60):016x}"
            tree = "cafe" if (m.holds or v != "Taskloop") else "beef"
            out.append({"round": r, "status": "ok", "value": ms, "disturbed": False,
                        "report": {"build_ms": [ms], "build_ms_median": ms, "sah": 20.25 if tree == "cafe" else 21.0,
                                   "tree_hash": tree, "tree_order_hash": order, "triangles": tris}})
        return out

    for scene, tris, base_ms in m.scenes:
        for c in m.compilers:
            for v in VARIANTS:
                for t in ([1] if v == BASE else threads):
                    if (c, v, t) in m.timed_out:  # m.timeouts samples, each timed out at 6x the base
                        bound = {"status": "timed_out", "timeout_s": 60.0, "build_ms_mean_lower_bound": base_ms * 6}
                        record("build", scene, c, v, t, [dict(bound, round=r) for r in range(m.timeouts)],
                               status="timed_out", timeout_s=60.0, build_ms_mean_lower_bound=base_ms * 6,
                               partial_build_ms=[base_ms * 6])
                        continue
                    record("build", scene, c, v, t, build_samples(scene, tris, base_ms, c, v, t))
    for arm in range(2):
        scene, tris, base_ms = m.scenes[-1]
        record("noise", scene, "gcc", BASE, 1, build_samples(scene, tris, base_ms, "gcc", BASE, 1), arm=arm)
    if not with_renders:
        return pdir
    scene, tris, _ = m.scenes[0]

    def locality(misses, scattered):
        """A cache-model report (sbvh render --locality) with `misses` gpu L1 misses per ray."""
        return {"node_fetches_per_ray": 30.0, "rays": 70000,
                "layout": {"mean_child_distance": 900.0 if scattered else 40.0,
                           "next_is_child_share": 0.4 if scattered else 1.0},
                "misses_per_ray": {"gpu": {"l1": misses, "l2": misses / 4}, "cpu": {"l1": 2 * misses, "l2": misses}}}

    # The relayout cells and the locality counts draw from their own stream, so that the
    # render cells' times stay what they were before those existed.
    rng_locality = np.random.default_rng(m.seed + 1000)

    def render_samples(v, factor, spread, relaid):
        slow = v in ("Tasks", "Taskloop")
        g = rng_locality if relaid else rng
        out = []
        for r in range(m.render_builds):
            level = 10.0 * factor * math.exp(spread * g.standard_normal())
            k = list(level * np.exp(spread * g.standard_normal(5)))
            order = "0" * 16 if not slow else f"{g.integers(1 << 60):016x}"
            # claim 5d: the scattered order costs 5-12% more misses (true) or none (false).
            misses = 3.0 * (1 + rng_locality.uniform(0.05, 0.12)) if slow and m.holds and not relaid else 3.0
            out.append({"round": r, "status": "ok", "value": float(np.median(k)), "disturbed": False,
                        "report": {"kernel_ms": k, "kernel_ms_median": float(np.median(k)), "triangles": tris,
                                   "width": 64, "height": 64, "spp": 16, "device": "SynthGPU", "platform": "SynthCL",
                                   "tree_order_hash": order, "tree_hash": "cafe", "build": {"sah": 20.25},
                                   "locality": locality(misses, slow and not relaid)}})
        return out

    for v in VARIANTS:
        slow = v in ("Tasks", "Taskloop")
        factor = (1.10 if m.holds else 0.97) if slow else 1.0
        if v in registry.group("axis-only"):
            factor *= 1 + m.render_control_off
        spread = (0.03 if m.holds else 0.002) if slow else 0.008
        record("render", scene, "clang", v, 1 if v == BASE else max(threads), render_samples(v, factor, spread, False),
               opencl={"device": "SynthGPU", "device_type": "gpu", "platform": "SynthCL"})
        if v == BASE or v in registry.group("tasking"):
            # claim 5e: after a depth-first relayout the difference is gone (true) or persists (false).
            relaid = 1.10 if slow and not m.holds else 1.0
            record("relayout", scene, "clang", v, 1 if v == BASE else max(threads),
                   render_samples(v, relaid, 0.008, True),
                   opencl={"device": "SynthGPU", "device_type": "gpu", "platform": "SynthCL"})
    png = os.path.join(pdir, "renders", scene, "clang-NoOpenMP-t001-reference.png")
    os.makedirs(os.path.dirname(png), exist_ok=True)
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    plt.imsave(png, rng.random((16, 16)), cmap="gray")
    conv = [{"spp": s, "kernel_ms_median": 2.0 * s, "rmse": 0.4 / s ** 0.5} for s in (1, 2, 4, 8, 16)]
    record("convergence", scene, "clang", BASE, 1,
           [{"round": 0, "status": "ok", "value": 2.0, "report": {"convergence": conv, "reference": {"spp": 256},
                                                                  "triangles": tris, "width": 64, "height": 64,
                                                                  "device": "SynthGPU", "build_ms": 100.0}}],
           image=os.path.relpath(png, pdir))
    return pdir
