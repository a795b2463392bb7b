"""The sweep's cells: what a sweep configuration (SweepConfig) asks for, one cell each
(scene x compiler x variant x threads x kind), and what a cell's spec records."""
from __future__ import annotations

import re
from dataclasses import dataclass, field

from .. import paths, registry
from .. import scenes as scenelib
from ..presets import ConvergencePreset, NoisePreset, RenderPreset, Sampling

ROOT = str(paths.ROOT)
COMPILERS = list(paths.COMPILERS)
BASE = registry.BASE_VARIANT
EMBREE = registry.EMBREE
SCHEMA = 2
RENDER_KINDS = ("render", "relayout")  # timed renders of a fresh build; relayout: renumbered depth-first
KINDS = ("build",) + RENDER_KINDS + ("convergence", "noise")
PROGRESS_RE = re.compile(r"(warm-up|rep) (\d+)/(\d+): ([0-9.]+) ms")

RETRIES = 2  # extra samples a cell may take in one round to replace disturbed ones


# ---------------------------------------------------------------- cells

@dataclass
class SweepConfig:
    preset: str
    build: str
    manifest: str
    device: int | None
    compilers: list[str]
    variants: list[str]
    threads: list[int]
    warmup: int
    reps: int
    sampling: Sampling
    budget_s: float
    timeout_factor: float
    timeout_min: float
    timeout_max: float
    seed: int
    build_sweep: bool
    parallel_only_from: int | None
    variant_threads: dict[str, tuple[int, ...]]
    images: bool  # False: the binaries cannot write images (the portable flavour); keep none
    render: RenderPreset | None
    render_scenes: list[scenelib.Scene]
    convergence: ConvergencePreset | None
    convergence_scenes: list[scenelib.Scene]
    noise: NoisePreset | None
    noise_scene: scenelib.Scene | None
    embree: str | None = None  # the compiler whose sbvh-embree gives the Embree row; None: no row
    verify: bool = False       # build samples also verify their last tree (after the clock)


@dataclass
class Cell:
    """One thing measured: a variant x compiler x scene x thread count, of one kind (build,
    render, convergence, or noise arm). Its samples are processes."""
    kind: str
    scene: scenelib.Scene
    compiler: str
    variant: str
    threads: int
    sampling: Sampling
    arm: int | None = None                    # noise cells: which of the identical arms
    spec: dict = field(default_factory=dict)  # what one sample measures; set by make_cells

    @property
    def key(self) -> str:
        return cell_key(self.kind, self.scene.name, self.compiler, self.variant, self.threads, self.arm)

    @property
    def group(self) -> tuple[str, str]:
        return (self.scene.name, self.compiler)


def cell_key(kind: str, scene: str, compiler: str, variant: str, threads: int, arm: int | None = None) -> str:
    key = f"{kind}/{scene}/{compiler}/{variant}/t{threads:03d}"
    return key + (f"/arm{arm}" if arm is not None else "")


def make_cells(cfg: SweepConfig, scenes: list[scenelib.Scene]) -> list[Cell]:
    cells: list[Cell] = []
    if cfg.build_sweep:
        for sc in scenes:
            large = cfg.parallel_only_from is not None and (sc.triangles or 0) >= cfg.parallel_only_from
            threads = [t for t in cfg.threads if t > 1 or not large] or cfg.threads
            for c in cfg.compilers:
                for v in cfg.variants:
                    own = cfg.variant_threads.get(v, threads)
                    for t in ([1] if v == BASE else own):  # the base ignores --threads
                        cells.append(Cell("build", sc, c, v, t, cfg.sampling))
            if cfg.embree:
                for t in cfg.variant_threads.get(EMBREE, threads):
                    cells.append(Cell("build", sc, cfg.embree, EMBREE, t, cfg.sampling))
    rt = max(cfg.threads)
    if cfg.render is not None:
        for sc in cfg.render_scenes:
            for c in cfg.render.compilers:
                for v in cfg.variants:
                    cells.append(Cell("render", sc, c, v, 1 if v == BASE else rt, cfg.render.sampling))
                for v in cfg.render.relayout:
                    if v in cfg.variants:
                        cells.append(Cell("relayout", sc, c, v, 1 if v == BASE else rt, cfg.render.sampling))
            if cfg.embree:  # Embree's own BVH and CPU traversal on the same rays: one compiler is enough
                cells.append(Cell("render", sc, cfg.embree, EMBREE, rt, cfg.render.sampling))
    if cfg.convergence is not None:
        for sc in cfg.convergence_scenes:
            for c in cfg.convergence.compilers:
                for v in cfg.convergence.variants:
                    cells.append(Cell("convergence", sc, c, v, 1 if v == BASE else rt, Sampling(1, 1)))
    if cfg.noise is not None and cfg.noise_scene is not None:
        n = cfg.noise
        for arm in range(n.arms):
            cells.append(Cell("noise", cfg.noise_scene, n.compiler, n.variant, 1, n.sampling, arm))
    for cell in cells:
        cell.spec = cell_spec(cfg, cell)
    return cells


def cell_spec(cfg: SweepConfig, cell: Cell) -> dict:
    """Everything that decides what one sample of a cell measures; stored samples with
    another spec are not mixed with new ones (the cell starts again)."""
    spec = {"kind": cell.kind, "variant": cell.variant, "compiler": cell.compiler, "threads": cell.threads,
            "scene": cell.scene.name, "schema": SCHEMA}
    if cell.kind in ("build", "noise"):
        spec.update(reps=cfg.reps, warmup=cfg.warmup)
        if cfg.verify and cell.variant != EMBREE:
            spec.update(verify=True)  # absent otherwise, so that earlier result sets still resume
    elif cell.kind in RENDER_KINDS:
        r = cfg.render
        spec.update(spp=r.spp, size=r.size, reps=r.reps, locality=r.locality and cell.variant != EMBREE,
                    relayout="dfs" if cell.kind == "relayout" else "none")
    else:
        cv = cfg.convergence
        spec.update(size=cv.size, ref_spp=cv.ref_spp, reps=cv.reps, background=cv.background)
    return spec
