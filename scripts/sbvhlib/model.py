"""Reading what predict.py stored (RESULTS/<machine>/model/: calibration.json and one
<scene>.json per scene) and judging it: the model's errors against the sweep's measurements,
and its predicted speedups. Everything here is a prediction and is labelled as one wherever it
is shown; the report keeps it apart from the measured verdicts."""
from __future__ import annotations

import os
from collections.abc import Collection
from dataclasses import dataclass
from pathlib import Path

from .files import read_json
from .results import machine_folders

# The target of issue 10: within 10% at 2 threads for these, on the scenes not calibrated on.
TARGET_VARIANTS = ("TaskingOnly", "Tasks", "Taskloop")
TARGET_SCENES = ("dragon", "hairball-200k")
TARGET_ERROR = 0.10


@dataclass
class Predictions:
    machine: str
    calibration: dict | None
    scenes: dict            # scene name -> predict.py's output

    def scene_order(self) -> list[str]:
        """Scenes, largest first (triangles, then the clang work), the calibration scene last."""
        def size(s):
            d = self.scenes[s]
            work = max((e.get("work_ms", 0) for e in d["variants"].values()), default=0)
            return (not d.get("is_calibration_scene"), d.get("triangles") or 0, work)
        return sorted(self.scenes, key=size, reverse=True)


def scene_files(folder: str | Path) -> list[str]:
    """The per-scene prediction files of a model folder (every JSON but the calibration)."""
    if not os.path.isdir(folder):
        return []
    return [os.path.join(folder, f) for f in sorted(os.listdir(folder))
            if f.endswith(".json") and f != "calibration.json" and not f.startswith(".")]


FOLDER = "model"  # results/<machine>/model: make predict's predictions of every OpenMP variant


def load(root: str | Path) -> dict[str, Predictions]:
    """Every machine's predictions under RESULTS/<machine>/model (FOLDER)."""
    out = {}
    for name, folder in machine_folders(root, FOLDER):
        scenes = {}
        for f in scene_files(folder):
            d = read_json(f)
            if d and d.get("variants") is not None and d.get("scene"):
                scenes[d["scene"]] = d
        cal = read_json(os.path.join(folder, "calibration.json"))
        if scenes or cal:
            out[name] = Predictions(name, cal, scenes)
    return out


@dataclass
class Check:
    scene: str
    compiler: str
    variant: str
    threads: int
    predicted: float
    measured: float
    ci: tuple
    calibration_scene: bool
    matched: bool = False   # the graph was matched to this measurement (clang, 1 thread): not a test


    @property
    def error(self) -> float:
        return self.predicted / self.measured - 1

    @property
    def inside(self) -> bool:
        lo, hi = self.ci
        return lo == lo and hi == hi and lo <= self.predicted <= hi


def checks(p: Predictions, source: str = "companion") -> list[Check]:
    """Predicted against measured for every variant x scene x compiler x thread count measured:
    source "companion", the untraced builds predict.py measured beside the traces (the model's
    own error), or "sweep", the sweep's medians of this machine (measured at another time, so
    with the machine's drift in them too)."""
    out = []
    key = "companion" if source == "companion" else "measured"
    for s in p.scene_order():
        d = p.scenes[s]
        for v, e in d["variants"].items():
            for c, ce in e.get("by_compiler", {}).items():
                for t, m in (ce.get(key) or {}).items():
                    pred = ce["predicted_ms"].get(t)
                    if pred is not None and m.get("median"):
                        ci = tuple(m.get("ci") or (float("nan"), float("nan")))
                        # predict.py matches each clang graph's 1-thread total to the untraced
                        # build beside it; the sweep's 1-thread medians are still a test.
                        matched = (source == "companion" and c == "clang" and t == "1"
                                   and e.get("matched_to_ms") is not None)
                        out.append(Check(s, c, v, int(t), pred, m["median"], ci, bool(d.get("is_calibration_scene")),
                                         matched))
    return out


def validated_error(cs: list[Check], variants: Collection[str] = TARGET_VARIANTS, compilers: Collection[str] = ("clang",),
                    threads: Collection[int] | None = None) -> float | None:
    """The largest |error| over the scenes not calibrated on, for these variants and compilers."""
    errs = [abs(c.error) for c in cs if not c.calibration_scene and not c.matched and c.variant in variants
            and c.compiler in compilers
            and (threads is None or c.threads in threads)]
    return max(errs) if errs else None


def base_ms(d: dict, compiler: str) -> dict | None:
    """The NoOpenMP 1-thread median speedups are taken against: the one measured beside the
    traces (same time as the prediction), else the sweep's."""
    return (d.get("base_companion_ms") or {}).get(compiler) or (d.get("base_measured_ms") or {}).get(compiler)


IMPOSSIBLE_SLACK = 0.05


def impossible(d: dict, variant: str, compiler: str, threads: int) -> bool:
    """A predicted speedup over NoOpenMP above `threads` at `threads` workers (by more than
    IMPOSSIBLE_SLACK, room for the measured base median's own error): a paper variant does the
    base's work and its own, so no schedule gives it. It shows costs that do not fit the
    compiler (gcc's times replayed on clang's task graphs), not a prediction; the predicted
    verdicts leave such points out and say so."""
    x = speedup(d, variant, compiler, threads)
    return x is not None and x > threads * (1 + IMPOSSIBLE_SLACK)


def speedup(d: dict, variant: str, compiler: str, threads: int) -> float | None:
    """Predicted speedup over the measured NoOpenMP 1-thread median (None without it)."""
    base = base_ms(d, compiler)
    e = d["variants"].get(variant, {}).get("by_compiler", {}).get(compiler)
    if not base or not e:
        return None
    t = e["predicted_ms"].get(str(threads))
    return base["median"] / t if t else None

