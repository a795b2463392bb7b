"""A cell's stored record: where it lives, how a stored one is resumed or started again, and
which of its samples count."""
from __future__ import annotations

import math
import os

from .. import provenance
from .. import results as resultslib
from ..files import read_json
from ..stats import median, relative_half_width
from .cells import RENDER_KINDS, RETRIES, ROOT, SCHEMA, Cell, SweepConfig


def cell_path(pdir: str, cell: Cell) -> str:
    return os.path.join(pdir, "cells", cell.key + ".json")


def empty_record(cfg: SweepConfig, cell: Cell) -> dict:
    return {"schema": SCHEMA, "key": cell.key, "kind": cell.kind, "preset": cfg.preset, "scene": cell.scene.name,
            "scene_path": os.path.relpath(cell.scene.path, ROOT), "compiler": cell.compiler, "variant": cell.variant,
            "threads": cell.threads, "arm": cell.arm, "spec": cell.spec, "status": "pending", "samples": []}


def load_record(cfg: SweepConfig, pdir: str, cell: Cell, force: bool, now_git: dict, restarted: dict | None = None) -> dict:
    """The stored record of a cell, or a new one where --force, another spec, other builder
    sources (now_git: git_info() of this run) or another scene file say to start again;
    restarted collects why."""
    old = read_json(cell_path(pdir, cell))
    if force or old is None or old.get("spec") != cell.spec:
        return empty_record(cfg, cell)
    why = provenance.measured_apart(old, now_git, cell.scene.path) if old.get("samples") else None
    if why:
        if restarted is not None:
            restarted.setdefault(why, []).append(cell.key)
        return empty_record(cfg, cell)
    if old.get("status") == "failed":  # a new run tries a failed cell again; its samples stay
        old["status"] = "ok" if valid_values(old) else "pending"
    return old


def sample_value(kind: str, report: dict) -> float | None:
    """A sample's value: the median of its timed reps (build ms, render kernel ms; for a
    convergence ladder the kernel ms of its 1-spp step)."""
    if kind in ("build", "noise"):
        return report.get("build_ms_median")
    if kind in RENDER_KINDS:
        return report.get("kernel_ms_median")
    ladder = report.get("convergence") or [{}]
    return ladder[0].get("kernel_ms_median")


def valid_values(record: dict) -> list[float]:
    """The values statistics use, chosen as the report chooses them (results.valid_samples)."""
    return [s["value"] for s in resultslib.valid_samples(record)]


def precision_of(record: dict, target: float) -> dict:
    values = valid_values(record)
    hw = relative_half_width(values)
    return {"n": len(values), "median": median(values) if values else None,
            "relative_half_width": None if math.isinf(hw) else round(hw, 5), "target": target,
            "reached": bool(values) and hw <= target,
            "disturbed_samples": sum(1 for s in record["samples"] if s.get("disturbed"))}


def timed_out_samples(record: dict) -> int:
    return sum(1 for s in record["samples"] if s.get("status") == "timed_out")


def needs_sample(record: dict, cell: Cell) -> bool:
    """More samples while fewer than min_samples are undisturbed, or while the interval is
    wider than the target and fewer than max_samples are; never more than max_samples x
    (1 + RETRIES) samples in all, so a machine that disturbs everything cannot hold a sweep.
    A cell that timed out takes samples until Sampling.timeouts of them have timed out."""
    if record["status"] == "failed":
        return False
    if record["status"] == "timed_out":
        return timed_out_samples(record) < cell.sampling.timeouts
    ok = [s for s in record["samples"] if s.get("status") == "ok" and s.get("value") is not None]
    clean = [s for s in ok if not s.get("disturbed")]
    if len(ok) >= cell.sampling.max_samples * (1 + RETRIES):
        return False
    if len(clean) < cell.sampling.min_samples:
        return True
    if len(clean) >= cell.sampling.max_samples:
        return False
    return relative_half_width(valid_values(record)) > cell.sampling.precision
