#!/usr/bin/env python3
"""The measurement engine: every timing of the project (the study's sweeps, the builder and
variant benchmarks, the noise floor) is a preset of this one runner, with one cell schema.

Samples are independent and comparable:
  - a sample is one process (`sbvh-V build` with warm-up builds, then `reps` timed builds;
    or `sbvh-V render`: a fresh build, so a fresh node order, then timed renders, and the
    locality replay of the same rays through cache models, locality/replay.h); every
    rep is stored and the process's median is its sample;
  - the sweep runs in rounds; each round visits every cell that still needs samples once, in
    an order shuffled afresh per round (seeded; seed and orders are stored in rounds.json);
    the base variant of a scene x compiler is visited in every round in which any of its
    cells is, so every comparison with it is interleaved;
  - per rep the binary records wall and CPU time, involuntary context switches, and the
    machine's steal and foreign CPU time; a rep is disturbed when (see DISTURBED) the
    hypervisor stole, or other programs used, more than a set share of it, or, at 1 thread,
    the process was off the CPU for a tenth of it. A disturbed sample is measured again
    (at most RETRIES times in a round) and kept, marked; statistics use the undisturbed ones;
  - before and after each sample's process a fixed loop is timed (sbvhlib/probe.py, stored as
    probe_ms): a host that runs the VM slower shows there and nowhere above; it is recorded,
    not used to leave samples out; but a base sample at 1 thread more than 1.5x slower than
    its median in the machine's other result sets (sbvhlib/host_speed.py) stops the sweep
    before it is stored, since nothing it measured then would compare (--slow-host-ok: warn,
    go on; one 1.5x faster is noted and kept);
  - a base build without a sample yet goes first in its round, since its time sets the
    time-outs of its scene x compiler (a cell that has none would get timeout_max);
  - rounds continue until every cell's 95% interval of the median (order statistics, needs
    6 samples) is within +/- the preset's precision, its max samples are reached, or the
    preset's time budget is spent; each cell stores the precision it reached.

Cell files: RESULTS/<machine>/<preset>/cells/<kind>/<scene>/<compiler>/<variant>/t<NNN>.json
(kind: build, render, relayout, convergence, noise; a relayout cell is a render cell whose
tree is renumbered depth-first before rendering, the causal test of the paper's claim that
node order costs render time), written atomically after every sample, so an
interrupted sweep loses nothing and resumes where it stopped (same command). A stored cell
measured from other builder sources (base/, patches/, omp/, tools/, CMakeLists.txt:
git_info's `sources`), or on another file of its scene (its SHA-256), starts again, so that
no cell mixes the times of two builders or two scenes. A cell whose sample runs longer than
its time-out (a multiple of its scene's base build) is stopped, stored as timed out with the
builds it finished (a lower bound, never a measurement) and not run again unless
--retry-timeouts.

Presets (--preset, or $SCALE; --scale is the same option):
  smoke           3 tiny scenes, 2 samples per cell; part of `make test` (about 2 minutes)
  default         the study on hairball-200k, interior-100k and dragon (when ../shared/scenes
                  is there), renders, convergence and the noise arms; budget 55 minutes
  paper           the paper's six scenes once `make fetch-scenes` has fetched them
  bench           the serial builder on bunny and dragon, 1 thread (`make bench`)
  bench-variants  every variant at 1 and 2 threads on dragon and hairball-200k
  noise           the machine's noise floor: one binary as two identical arms (`make noise`)
  manycore        dragon at 1-16 threads in 9 minutes, for a 16-core machine (`make bundle`'s run.sh)
  beyond          the variants beyond the paper against the best paper ones, 1 and 2 threads, clang
  cutoff          FutureTaskCutoff's cut-off swept over 2^8 .. 2^16 references, 2 threads, clang
  target          issue 12's targets to +/-2% on dragon, hairball-300k, hairball-200k and
                  interior-100k: NoOpenMP at 1 thread against the best paper and future
                  variants and Embree at 2 threads, clang (`make target`)

The Embree row (--embree, or --variants ... Embree; bench-variants has it): where
tools/embree/sbvh-embree is built, build cells of variant Embree (rtcBuildBVH, high quality,
with the same report) at the variants' thread counts, and a render cell of Embree's CPU
ambient occlusion on the same rays (`sbvh-embree ao`), under the first compiler that has the
driver. Without the driver the row is absent and the sweep says so; the results keep it out
of every verdict (sbvhlib/variants.py BASELINES).

Usage: sweep.py [--preset NAME] [--results results] [--machine NAME] [--build build]
                [--scenes NAME|FILE ...] [--threads 1 2 4-8] [--compilers gcc clang]
                [--variants ...] [--budget S] [--min-samples N] [--max-samples N]
                [--seed S] [--no-render] [--kinds KIND ...] [--list] [--dry-run] [--max-cells N] [--force]
                [--retry-timeouts] [--no-images] [--embree | --no-embree]"""
from __future__ import annotations

import argparse
import dataclasses
import datetime
import math
import os
import random
import re
import sys
import tempfile
import time
from dataclasses import dataclass, field

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from sbvhlib import machine as machinelib  # noqa: E402
from sbvhlib import host_speed, paired, paths, probe, provenance, runner  # noqa: E402
from sbvhlib import results as resultslib  # noqa: E402
from sbvhlib import scenes as scenelib  # noqa: E402
from sbvhlib import variants as registry  # noqa: E402
from sbvhlib.files import copy_file_atomic, read_json, sha256_now, write_json_atomic  # noqa: E402
from sbvhlib.progress import bar as progress_bar  # noqa: E402
from sbvhlib.stats import median, relative_half_width  # noqa: E402

ROOT = str(paths.ROOT)
COMPILERS = list(paths.COMPILERS)
BASE = registry.BASE_VARIANT
EMBREE = registry.EMBREE
SCHEMA = 2
RENDER_KINDS = ("render", "relayout")  # timed renders of a fresh build; relayout: renumbered depth-first
KINDS = ("build",) + RENDER_KINDS + ("convergence", "noise")
PAPER_SCENES = ["crytek-sponza", "san-miguel", "bistro", "nvidia-hairball", "happy-buddha", "powerplant"]
PROGRESS_RE = re.compile(r"(warm-up|rep) (\d+)/(\d+): ([0-9.]+) ms")

# A rep is disturbed when the hypervisor stole more than STEAL of its wall time (summed over
# the machine's CPUs), other processes used more than FOREIGN of one CPU over it, or, in a
# 1-thread cell, its wall time exceeds its CPU time by more than OFF_CPU; each with a floor
# of a few jiffies, /proc/stat's resolution (10 ms per CPU).
DISTURBED = {"steal": 0.05, "steal_floor_ms": 20.0, "foreign": 0.10, "foreign_floor_ms": 30.0,
             "off_cpu": 0.10, "off_cpu_floor_ms": 20.0}
RETRIES = 2  # extra samples a cell may take in one round to replace disturbed ones


# ---------------------------------------------------------------- presets

def pixels(size: str) -> int:
    """Pixels of a 'WxH' image size, as sbvh render --size reads it."""
    m = re.fullmatch(r"(\d+)[xX](\d+)", size)
    if not m or int(m.group(1)) < 1 or int(m.group(2)) < 1:
        raise SystemExit(f"sweep.py: size '{size}' must be WxH with positive integers")
    return int(m.group(1)) * int(m.group(2))


@dataclass(frozen=True)
class Sampling:
    """How many samples (processes) a cell gets: at least min_samples, then more while its
    median's 95% interval is wider than +/- precision, up to max_samples."""
    min_samples: int
    max_samples: int
    precision: float = 0.03


# The variants whose recursion is parallel, so whose node order changes from build to build,
# and the base they are compared with: the ones rendered again with a depth-first relayout.
ORDER_VARIANTS = (BASE,) + tuple(registry.group("tasking"))


@dataclass(frozen=True)
class RenderPreset:
    """Render cells: each sample a fresh build (so a fresh node order), `reps` timed renders
    (figure 9) and, with `locality`, the replay of its rays through the cache models. The
    `relayout` variants also get relayout cells: the same, with the tree renumbered
    depth-first first. scenes None: every scene of the build sweep."""
    scenes: tuple[str, ...] | None
    compilers: tuple[str, ...]
    size: str
    spp: int
    reps: int
    sampling: Sampling
    locality: bool = True
    relayout: tuple[str, ...] = ORDER_VARIANTS


@dataclass(frozen=True)
class ConvergencePreset:
    """Convergence cells, one sample: AO error against a high-spp reference per spp, whose image
    is figure 5 (rendered on a grey background so that white objects show)."""
    scenes: tuple[str, ...] | None
    variants: tuple[str, ...]
    compilers: tuple[str, ...]
    size: str
    ref_spp: int
    reps: int
    background: float = 0.3


@dataclass(frozen=True)
class NoisePreset:
    """The noise floor: one binary on one scene as `arms` identical cells, interleaved like
    any other; their ratio would be 1 on a quiet machine, and its spread is the smallest
    effect the machine can show."""
    scene: str
    compiler: str
    variant: str
    arms: int
    sampling: Sampling


@dataclass(frozen=True)
class Preset:
    scenes: tuple[str, ...]
    threads: tuple[int, ...] | None     # None: thread_ladder(CPUs of this machine)
    warmup: int
    reps: int                           # timed builds per process
    sampling: Sampling                  # of build cells
    budget_s: float                     # the sweep stops starting samples after this
    variants: tuple[str, ...] | None = None   # None: every variant of the paper (and the base)
    compilers: tuple[str, ...] | None = None  # None: COMPILERS
    render: RenderPreset | None = None
    convergence: ConvergencePreset | None = None
    noise: NoisePreset | None = None
    timeout_factor: float = 4.0
    timeout_min: float = 60.0
    timeout_max: float = 900.0
    # Scenes of this many triangles and more run the OpenMP variants at their parallel thread
    # counts only (the base still at 1): their 1-thread cells would take a quarter of a
    # 2-core sweep, and the 1-thread cost (claim 8) is measured on the other scenes.
    parallel_only_from: int | None = None
    # (variant, thread counts) pairs: these variants run at these counts instead of `threads`
    # (a variant that does not scale costs a serial build per cell; --threads overrides).
    variant_threads: tuple[tuple[str, tuple[int, ...]], ...] = ()
    embree: bool = False                # the Embree row where its driver is built (--embree)


PRESETS = {
    "smoke": Preset(
        scenes=("interior-10k", "hairball-10k", "spanning"), threads=(1, 2), warmup=1, reps=2,
        sampling=Sampling(2, 2), budget_s=240,
        render=RenderPreset(("interior-10k",), ("clang",), "64x64", 4, 2, Sampling(1, 1)),
        convergence=ConvergencePreset(("interior-10k",), (BASE,), ("clang",), "64x64", 32, 1),
        noise=NoisePreset("interior-10k", "gcc", BASE, 2, Sampling(2, 2)),
        timeout_min=20.0, timeout_max=120.0),
    # One NoOpenMP build on the 2-core VM: 3.0 s (hairball-200k), 0.8 s (interior-100k),
    # 4.5 s (dragon), gcc; gcc's ParallelFor takes 20-160 s at 2 threads and times out.
    # A round of its build cells takes about 8 minutes here, so 6 rounds (the fewest that give
    # a 95% interval of a median), the renders and the convergence ladders fill the budget.
    "default": Preset(
        scenes=("hairball-200k", "interior-100k", "dragon"), threads=None, warmup=1, reps=1,
        sampling=Sampling(6, 10), budget_s=56 * 60,
        render=RenderPreset(None, ("clang",), "256x256", 16, 5, Sampling(3, 3)),
        convergence=ConvergencePreset(None, (BASE,), ("clang",), "512x512", 512, 2),
        noise=NoisePreset("interior-100k", "gcc", BASE, 2, Sampling(6, 10)), timeout_min=20.0,
        parallel_only_from=500_000),
    "paper": Preset(
        scenes=tuple(PAPER_SCENES), threads=None, warmup=1, reps=1, sampling=Sampling(6, 12), budget_s=12 * 3600,
        render=RenderPreset(None, ("gcc", "clang"), "512x512", 32, 5, Sampling(5, 5)),
        convergence=ConvergencePreset(None, (BASE, "Tasks"), ("clang",), "512x512", 2048, 3),
        noise=NoisePreset("interior-100k", "gcc", BASE, 2, Sampling(6, 12)),
        timeout_factor=6.0, timeout_min=120.0, timeout_max=3600.0),
    "bench": Preset(
        scenes=("bunny", "dragon"), threads=(1,), warmup=1, reps=1, sampling=Sampling(6, 10), budget_s=20 * 60,
        variants=(BASE,)),
    "bench-variants": Preset(
        scenes=("dragon", "hairball-200k"), threads=(1, 2), warmup=1, reps=1, sampling=Sampling(6, 8),
        budget_s=60 * 60, embree=True),
    "noise": Preset(
        scenes=("interior-100k",), threads=(1,), warmup=1, reps=1, sampling=Sampling(0, 0), budget_s=15 * 60,
        variants=(BASE,), noise=NoisePreset("interior-100k", "gcc", BASE, 2, Sampling(12, 30, 0.01))),
    # A 16-core machine in 9 minutes, all included (README "Carrying the binaries"): the claims
    # that need more than 2 threads (1: 8 threads; 2: Tasks/Taskloop over TaskingOnly at 8; 4:
    # the scaling of the largest scene; 6: the axis-only variants at 3 threads and past them;
    # 7: ParallelFor). One serial dragon build takes 4.5 s (gcc) and 4.2 s (clang) on the
    # 2-core VM, a server core perhaps 1-1.5x less. At 1.25x, with 0.45 s to start and load,
    # 1.8-5.3x speedups on 2-16 threads for the tasking variants and none for the axis-only
    # ones, a round of these 50 cells takes about 125 s (150 s at 1x), and gcc's ParallelFor
    # costs its time-outs once (about 30 s): the budget gives 3.6 rounds (3 at 1x), so 3 or 4
    # samples a cell. Hence only dragon (hairball-200k would add half as much again), no
    # warm-up build (halves a sample; on the 2-core VM a process's warm-up build took 1.007x
    # its timed one at the median of the default preset's 657 samples), no 1-thread cells of
    # the OpenMP variants (claim 8 is the 2-core VM's), and the axis-only variants (a serial
    # build each) and ParallelFor at few thread counts. Verdicts need about 5 samples a side
    # (a one-sided Mann-Whitney of 3 against 3 cannot go below p = 0.05, before Holm's
    # correction): run the same command again to resume and add rounds.
    # The worst case stays within 9 minutes: no sample starts after budget_s, and none runs
    # longer than timeout_max (a time-out of 2.5x the base is also claim 7a's 2x bound).
    "manycore": Preset(
        scenes=("dragon",), threads=(1, 2, 4, 8, 12, 16), warmup=0, reps=1, sampling=Sampling(6, 10),
        budget_s=8 * 60, variants=(BASE, "TaskingOnly", "Tasks", "Taskloop", "NoTaskingTasks", "NoTaskingTaskloop",
                                   "NoTaskingFor", "ParallelFor"),
        variant_threads=(("NoTaskingTasks", (3, 16)), ("NoTaskingTaskloop", (3, 16)), ("NoTaskingFor", (3, 16)),
                         ("ParallelFor", (2, 8, 16))),
        timeout_factor=2.5, timeout_min=5.0, timeout_max=40.0, parallel_only_from=0),
    # The variants beyond the paper (issue 12) against the best paper variants at 2 threads
    # (TaskingOnly with clang, Tasks with gcc: bench_variants) and the base, clang only (the
    # issue's target compiler; gcc's libgomp is the paper's slower runtime here). hairball-300k
    # is the second scene of 250k+ triangles for the Embree target. With 10 builders a
    # round of the 4 scenes took 4.3 minutes on intel-xeon-2c (7 rounds in 30 minutes at
    # 1dab953), so the budget leaves room for the 6 rounds a cell needs at least.
    "beyond": Preset(
        scenes=("dragon", "hairball-300k", "hairball-200k", "interior-100k"), threads=(1, 2), warmup=1, reps=1,
        sampling=Sampling(6, 8), budget_s=30 * 60, compilers=("clang",),
        variants=(BASE, "TaskingOnly", "Tasks") + tuple(registry.group("future")), embree=True),
    # Issue 12's two targets on dragon, measured to the precision they need: the beyond preset's
    # 6-8 samples a cell left both "not resolved" (intervals of +/-5-10% around 1.78x against
    # 1.9x, and around 1.04 for Embree against ours). Only what the targets compare: NoOpenMP
    # at 1 thread, the best paper variant and the fastest future variants and Embree at 2
    # threads, clang; and the same on hairball-200k and interior-100k, where the issue asks
    # for the speedup "likewise reported"; and hairball-300k, the second scene of 250k+
    # triangles for the Embree target. A round of the 6 dragon cells took 37 s on
    # intel-xeon-2c, of all 18 about 60 s; with FutureParallelTopSerialBottom's 3 cells about
    # 70 s, so the budget gives the 24 samples a cell needs for an interval of about +/-2%.
    # hairball-300k's 7 cells add about a quarter to a round; FutureNodeChunks adds one cell a scene.
    "target": Preset(
        scenes=("dragon", "hairball-300k", "hairball-200k", "interior-100k"), threads=(1, 2), warmup=1, reps=1,
        sampling=Sampling(12, 24, 0.02), budget_s=32 * 60, compilers=("clang",),
        variants=(BASE, "TaskingOnly", "FutureLeafFirst", "FutureTaskCutoff", "FutureLeafFirstParallelTop",
                  "FutureParallelTopSerialBottom", "FutureNodeChunks"),
        parallel_only_from=0, embree=True),
    # The two cut-offs swept over 2^8 .. 2^16 references at 2 threads (the paper's section 7:
    # "finding an appropriate metric that can be used for tuning the task creation"):
    # FutureTaskCutoff's if/final/mergeable and FutureParallelTopSerialBottom's plain recursion.
    # 10 cells of the 3 scenes took 14 minutes for 6 samples a cell; 19 take about twice that.
    "cutoff": Preset(
        scenes=("dragon", "hairball-200k", "interior-100k"), threads=(2,), warmup=1, reps=1,
        sampling=Sampling(6, 6), budget_s=28 * 60, compilers=("clang",),
        variants=(BASE,) + tuple(f"{v}@{2 ** k}" for v in ("FutureTaskCutoff", "FutureParallelTopSerialBottom")
                                 for k in range(8, 17))),
}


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


def thread_ladder(n):
    """Every thread count up to 8 (1..nproc on machines of up to 8 CPUs), sparser above:
    10, 12, 16, 20, 24, 32, 40, 48, 64, ... and nproc itself."""
    out = set(range(1, min(n, 8) + 1))
    t = 8
    while t < n:
        t = t + 2 if t < 12 else (t + 4 if t < 24 else (t + 8 if t < 48 else t + 16))
        out.add(min(t, n))
    out.add(n)
    return sorted(out)


def parse_threads(items):
    out = set()
    for item in items:
        for part in str(item).split(","):
            if not part:
                continue
            if "-" in part:
                a, b = part.split("-", 1)
                out.update(range(int(a), int(b) + 1))
            else:
                out.add(int(part))
    if not out or min(out) < 1:
        raise SystemExit("sweep.py: thread counts must be positive")
    return sorted(out)


def cell_key(kind, scene, compiler, variant, threads, arm=None):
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
    elif cell.kind in RENDER_KINDS:
        r = cfg.render
        spec.update(spp=r.spp, size=r.size, reps=r.reps, locality=r.locality and cell.variant != EMBREE,
                    relayout="dfs" if cell.kind == "relayout" else "none")
    else:
        cv = cfg.convergence
        spec.update(size=cv.size, ref_spp=cv.ref_spp, reps=cv.reps, background=cv.background)
    return spec


# ---------------------------------------------------------------- cell state

def cell_path(pdir, cell: Cell) -> str:
    return os.path.join(pdir, "cells", cell.key + ".json")


def empty_record(cfg: SweepConfig, cell: Cell) -> dict:
    return {"schema": SCHEMA, "key": cell.key, "kind": cell.kind, "preset": cfg.preset, "scene": cell.scene.name,
            "scene_path": os.path.relpath(cell.scene.path, ROOT), "compiler": cell.compiler, "variant": cell.variant,
            "threads": cell.threads, "arm": cell.arm, "spec": cell.spec, "status": "pending", "samples": []}


def load_record(cfg: SweepConfig, pdir, cell: Cell, force: bool, now_git: dict, restarted: dict | None = None) -> dict:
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


def rep_disturbance(rep: dict, threads: int) -> list[str]:
    """Why the machine disturbed one timed rep (empty: it did not)."""
    why = []
    wall = rep.get("wall_ms") or 0.0
    steal, foreign = rep.get("steal_ms"), rep.get("foreign_cpu_ms")
    if steal is not None and steal > max(DISTURBED["steal"] * wall, DISTURBED["steal_floor_ms"]):
        why.append(f"steal {steal:.0f} ms")
    if foreign is not None and foreign > max(DISTURBED["foreign"] * wall, DISTURBED["foreign_floor_ms"]):
        why.append(f"other processes {foreign:.0f} ms of CPU")
    cpu = rep.get("cpu_ms")
    if threads == 1 and cpu is not None and wall - cpu > max(DISTURBED["off_cpu"] * wall, DISTURBED["off_cpu_floor_ms"]):
        why.append(f"off the CPU {wall - cpu:.0f} ms")
    return why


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


def needs_sample(record: dict, cell: Cell) -> bool:
    """More samples while fewer than min_samples are undisturbed, or while the interval is
    wider than the target and fewer than max_samples are; never more than max_samples x
    (1 + RETRIES) samples in all, so a machine that disturbs everything cannot hold a sweep."""
    if record["status"] in ("timed_out", "failed"):
        return False
    ok = [s for s in record["samples"] if s.get("status") == "ok" and s.get("value") is not None]
    clean = [s for s in ok if not s.get("disturbed")]
    if len(ok) >= cell.sampling.max_samples * (1 + RETRIES):
        return False
    if len(clean) < cell.sampling.min_samples:
        return True
    if len(clean) >= cell.sampling.max_samples:
        return False
    return relative_half_width(valid_values(record)) > cell.sampling.precision


# ---------------------------------------------------------------- running one sample

def base_ms(records: dict, group) -> float | None:
    """Median ms of one base build of this scene x compiler, from the samples so far."""
    scene, compiler = group
    rec = records.get(cell_key("build", scene, compiler, BASE, 1))
    vals = valid_values(rec) if rec else []
    return median(vals) if vals else None


def locality_s(r: RenderPreset) -> float:
    """A generous bound on the locality replay's seconds: one thread, every ray through two
    cache models, about 5 us a ray."""
    return pixels(r.size) * (r.spp + 1) * 5e-6 if r.locality else 0.0


def sample_timeout(cfg: SweepConfig, cell: Cell, base: float | None) -> float:
    """Seconds before a sample is stopped: timeout_factor x what this sample would take at
    the base's speed, within [timeout_min, timeout_max]. The base itself and cells without a
    base measurement yet get timeout_max."""
    if base is None or cell.variant == BASE or cell.kind == "convergence":
        return cfg.timeout_max
    if cell.kind in ("build", "noise"):
        need = base / 1000.0 * (cfg.reps + cfg.warmup)
    else:
        r = cfg.render
        need = base / 1000.0 + pixels(r.size) * (r.spp + 1) * (r.reps + 1) / 1e6 + 2 + locality_s(r)
    return max(cfg.timeout_min, min(cfg.timeout_max, cfg.timeout_factor * need))


def camera_args(scene: scenelib.Scene, manifest):
    if scene.in_manifest and scene.camera:
        return ["--manifest", manifest]
    cam = scene.camera
    if isinstance(cam, dict) and cam.get("eye") and cam.get("target"):
        nums = list(cam["eye"]) + list(cam["target"]) + [cam.get("fov_deg", 45.0)]
        return ["--camera", ",".join(repr(float(x)) for x in nums)]
    return []  # the renderer's automatic camera


def binary(cfg: SweepConfig, cell: Cell) -> str:
    if cell.variant == EMBREE:
        return str(paths.embree_binary(cfg.build, cell.compiler))
    return str(paths.sbvh_binary(cfg.build, cell.compiler, cell.variant))


def sample_command(cfg: SweepConfig, cell: Cell, exe, json_out, image_out):
    sc = str(cell.scene.path)
    # A tuned spec "V@VALUE" runs V's binary with its Tunable's option set to VALUE.
    tuned = [] if cell.variant == EMBREE else registry.spec_args(cell.variant, registry.by_name())
    if cell.kind in ("build", "noise"):
        return [exe, "build", sc, "--threads", str(cell.threads), "--warmup", str(cfg.warmup),
                "--reps", str(cfg.reps), "--json", json_out, *tuned]
    if cell.variant == EMBREE:  # sbvh-embree ao: the render cell's rays, Embree's tracer, no image
        r = cfg.render
        return [exe, "ao", sc, "--threads", str(cell.threads), "--json", json_out, "--quiet",
                *camera_args(cell.scene, cfg.manifest), "--spp", str(r.spp), "--size", r.size, "--reps", str(r.reps)]
    cmd = [exe, "render", sc, "--threads", str(cell.threads), "--json", json_out, "--quiet", *tuned]
    cmd += camera_args(cell.scene, cfg.manifest)
    if cfg.device is not None:
        cmd += ["--device", str(cfg.device)]
    if cell.kind in RENDER_KINDS:
        r = cfg.render
        cmd += ["--spp", str(r.spp), "--size", r.size, "--reps", str(r.reps)]
        if r.locality:
            cmd += ["--locality"]
        if cell.kind == "relayout":
            cmd += ["--relayout", "dfs"]
    else:
        cv = cfg.convergence
        cmd += ["--convergence", "--ref-spp", str(cv.ref_spp), "--size", cv.size, "--reps", str(cv.reps),
                "--background", str(cv.background), "--cache-dir", os.path.join(cfg.build, "render-cache")]
    if image_out:
        cmd += ["--out", image_out]
    return cmd


def keep_image(cfg: SweepConfig, cell: Cell, record: dict) -> bool:
    """Which samples keep their PNG: the convergence reference (figure 5), and the first
    sample of the first variant's render cells (every variant renders the same image)."""
    if not cfg.images:
        return False
    if cell.kind == "convergence":
        return True
    return cell.kind == "render" and not record["samples"] and cell.variant == cfg.variants[0] != EMBREE


def image_relpath(cell: Cell) -> str:
    name = f"{cell.compiler}-{cell.variant}-t{cell.threads:03d}"
    name += "-reference.png" if cell.kind == "convergence" else "-render.png"
    return os.path.join("renders", cell.scene.name, name)


def run_sample(cfg: SweepConfig, cell: Cell, record: dict, pdir, round_index: int, position: int,
               timeout: float, retry_of: int | None) -> dict:
    exe = binary(cfg, cell)
    sample = {"round": round_index, "position": position, "retry_of": retry_of, "timeout_s": round(timeout, 1),
              "started": datetime.datetime.now().astimezone().isoformat(timespec="seconds"),
              "load_avg_1m_start": machinelib.load_average()}
    if not os.access(exe, os.X_OK):
        sample.update(status="failed", error=f"{exe} is not an executable (run `make`)")
        return sample
    with tempfile.TemporaryDirectory(prefix="sweep-") as tmp:
        json_out = os.path.join(tmp, "report.json")
        image_out = os.path.join(tmp, "image.png") if keep_image(cfg, cell, record) else None
        cmd = sample_command(cfg, cell, exe, json_out, image_out)
        shown = {json_out: "REPORT.json", image_out: "IMAGE.png"}
        sample["command"] = [shown.get(x) or (os.path.relpath(x, ROOT) if os.path.isabs(x) and x.startswith(ROOT)
                                              else x) for x in cmd]
        with probe.around() as sample["probe_ms"]:
            done = runner.run(cmd, timeout=timeout, cwd=ROOT)
        sample["wall_s"] = round(done.seconds, 3)
        if done.timed_out:
            progress = [(m.group(1), float(m.group(4))) for m in PROGRESS_RE.finditer(done.output)]
            n = cfg.warmup + cfg.reps if cell.kind in ("build", "noise") else 1
            sample.update(status="timed_out", partial_build_ms=[ms for _, ms in progress],
                          partial_reps_ms=[ms for k, ms in progress if k == "rep"],
                          # The builds together ran longer than the time-out, so their mean is
                          # above this (a bound, not a measurement):
                          build_ms_mean_lower_bound=round(timeout * 1000.0 / n, 1),
                          stderr_tail=done.stderr[-1500:])
            return sample
        report = read_json(json_out)
        if done.returncode != 0 or report is None:
            sample.update(status="failed", returncode=done.returncode, stderr_tail=done.output[-3000:])
            return sample
        sample["status"] = "ok"
        sample["report"] = report
        sample["value"] = sample_value(cell.kind, report)
        timed = paired.timed_reps(report)
        why = [w for r in timed for w in rep_disturbance(r, cell.threads)]
        sample["disturbed_reps"] = sum(1 for r in timed if rep_disturbance(r, cell.threads))
        sample["disturbed"] = bool(why) and cell.kind != "convergence"
        if why:
            sample["disturbance"] = why[:6]
        if image_out and os.path.exists(image_out):
            rel = image_relpath(cell)
            copy_file_atomic(image_out, os.path.join(pdir, rel))
            sample["image"] = rel
    return sample


def finish_record(record: dict, cell: Cell, sample: dict, machine_meta: dict) -> None:
    record["samples"].append(sample)
    record["machine"] = machine_meta
    record["git"] = machine_meta["git"]
    record["scene_sha256"] = sha256_now(cell.scene.path)
    if sample["status"] in ("timed_out", "failed"):
        record["status"] = sample["status"]
        for k in ("partial_build_ms", "build_ms_mean_lower_bound", "timeout_s", "error", "stderr_tail"):
            if k in sample:
                record[k] = sample[k]
    else:
        record["status"] = "ok"
        record["report"] = sample["report"]  # the latest process's report, for its tree and settings
        rt = sample["report"].get("openmp_runtime") or sample["report"].get("runtime")
        if rt is not None:
            record["openmp_runtime"] = rt
        if cell.kind in RENDER_KINDS + ("convergence",):
            rep = sample["report"]
            record["opencl"] = {k: rep.get(k) for k in ("renderer", "platform", "platform_version", "device",
                                                        "device_type", "device_version", "driver", "compute_units")}
        if "image" in sample:
            record["image"] = sample["image"]
    record["precision"] = precision_of(record, cell.sampling.precision)


# ---------------------------------------------------------------- estimates and progress

def est_sample_s(cfg: SweepConfig, cell: Cell, records: dict) -> float:
    """Rough seconds for one sample (only steers the progress bar and --dry-run)."""
    rec = records.get(cell.key)
    walls = [s["wall_s"] for s in (rec or {}).get("samples", []) if s.get("status") == "ok"]
    if walls:
        return median(walls)
    tri = cell.scene.triangles or 100000
    build = 9e-6 * tri * (1.0 if cell.threads == 1 else 0.7)
    if cell.kind in ("build", "noise"):
        return 0.1 + 4e-7 * tri + build * (cfg.warmup + cfg.reps)
    if cell.kind in RENDER_KINDS:
        r = cfg.render
        return 1.0 + build + pixels(r.size) * (r.spp + 1) * (r.reps + 1) / 4e6 + locality_s(r)
    cv = cfg.convergence
    return 2.0 + build + pixels(cv.size) * cv.ref_spp * 1.2 / 4e6


class Progress:
    """tqdm over the estimated seconds of a round's samples."""

    def __init__(self, enabled):
        self.enabled = enabled
        self.bar = None

    def start_round(self, index, total_s, n):
        self.close()
        if not self.enabled:
            return
        self.bar = progress_bar(max(total_s, 1e-3), f"round {index + 1}: 0/{n}", unit="s",
                                bar_format="{desc} {percentage:3.0f}%|{bar}| [{elapsed}<{remaining}]{postfix}")
        if self.bar is None:
            self.enabled = False
            print("note: tqdm is not installed (pip install -r scripts/requirements.txt): no progress bar",
                  file=sys.stderr)
            return
        self.n, self.done = n, 0

    def write(self, msg):
        if self.bar is not None:
            self.bar.write(msg, file=sys.stderr)
        else:
            print(msg, file=sys.stderr, flush=True)

    def step(self, est_s, label):
        if self.bar is None:
            print(label, file=sys.stderr, flush=True)
            return
        self.done += 1
        self.bar.set_description_str(f"round {label.split(' ', 1)[0]}", refresh=False)
        self.bar.set_postfix_str(label.split(" ", 1)[1] if " " in label else "", refresh=False)
        self.bar.update(est_s)

    def close(self):
        if self.bar is not None:
            self.bar.close()
            self.bar = None


# ---------------------------------------------------------------- rounds

def round_cells(cells: list[Cell], records: dict) -> list[Cell]:
    """The cells a new round visits: those that need samples, plus the base build of every
    scene x compiler that has one of them, while the base can take more samples."""
    want = [c for c in cells if needs_sample(records[c.key], c)]
    groups = {c.group for c in want if c.kind == "build"}
    for c in cells:
        if (c.kind == "build" and c.variant == BASE and c.group in groups and c not in want
                and records[c.key]["status"] == "ok" and len(valid_values(records[c.key])) < c.sampling.max_samples):
            want.append(c)
    return want


def shuffled(cells: list[Cell], seed: int, index: int, records: dict) -> list[Cell]:
    """The round's order: shuffled, except that a base build without a sample yet goes first,
    since its time sets the time-outs of the other cells of its scene x compiler."""
    order = sorted(cells, key=lambda c: c.key)
    random.Random(f"{seed}/{index}").shuffle(order)
    first = [c for c in order if c.kind == "build" and c.variant == BASE and not valid_values(records[c.key])]
    return first + [c for c in order if c not in first]


def run_sweep(cfg: SweepConfig, cells: list[Cell], pdir: str, machine_meta: dict, args) -> int:
    by_key = {c.key: c for c in cells}
    records = {c.key: load_record(cfg, pdir, c, args.force, machine_meta["git"]) for c in cells}
    rounds_path = os.path.join(pdir, "rounds.json")
    state = read_json(rounds_path) if not args.force else None
    if not state or state.get("seed") != cfg.seed:
        state = {"seed": cfg.seed, "rounds": []}
    progress = Progress(not args.no_progress)
    # The base against this machine's other result sets: a slowed host shows there, not in steal.
    speed_refs = host_speed.references(os.path.abspath(args.results), machine_meta["name"], cfg.preset)
    speed_warned = set()
    start = time.monotonic()
    samples_run = failed = timed_out = retried = 0
    stopped = slowed = None
    round_stored = True
    try:
        while True:
            rounds = state["rounds"]
            if rounds and not rounds[-1].get("finished"):
                rnd = rounds[-1]  # resume the interrupted round in its stored order
                order = [by_key[k] for k in rnd["order"] if k in by_key]
                done_keys = {k for k in rnd["order"] if any(s.get("round") == rnd["index"]
                                                           for s in records.get(k, {}).get("samples", []))}
                order = [c for c in order if c.key not in done_keys]
                round_stored = True
            else:
                todo = round_cells(cells, records)
                if not todo:
                    stopped = "every cell has its samples"
                    break
                index = len(rounds)
                order = shuffled(todo, cfg.seed, index, records)
                rnd = {"index": index, "order": [c.key for c in order],
                       "started": datetime.datetime.now().astimezone().isoformat(timespec="seconds")}
                rounds.append(rnd)
                # Stored with its first sample: a run that stops before one (a slowed host, an
                # interrupt) leaves the stored rounds as they were.
                round_stored = False
            progress.start_round(rnd["index"], sum(est_sample_s(cfg, c, records) for c in order), len(order))
            for cell in order:
                pos = rnd["order"].index(cell.key)
                if time.monotonic() - start > cfg.budget_s:
                    stopped = f"the time budget of {cfg.budget_s / 60:g} min is spent"
                    break
                if args.max_cells is not None and samples_run >= args.max_cells:
                    stopped = f"--max-cells {args.max_cells}"
                    break
                record = records[cell.key]
                if record["status"] in ("timed_out", "failed"):
                    continue
                timeout = sample_timeout(cfg, cell, base_ms(records, cell.group))
                retry_of = None
                for attempt in range(1 + RETRIES):
                    sample = run_sample(cfg, cell, record, pdir, rnd["index"], pos, timeout, retry_of)
                    warning = note = None
                    if sample["status"] == "ok" and cell.kind == "build":
                        key = (cell.scene.name, cell.compiler)
                        ref = host_speed.reference_for(speed_refs, cell.scene.name, sample["report"],
                                                       sha256_now(cell.scene.path))
                        warning = host_speed.sample_warning(ref, sample["value"])
                        note = host_speed.sample_note(ref, sample["value"])
                    if warning and not args.slow_host_ok:
                        progress.write(f"{warning} The sweep stops here and does not keep this sample: run it "
                                       f"again on a steady host, or with --slow-host-ok to measure anyway.")
                        stopped = slowed = "the host ran slowed (a base sample far off this machine's other sets)"
                        break
                    if (warning or note) and key not in speed_warned:  # once per scene x compiler
                        speed_warned.add(key)
                        progress.write(warning or note)
                    finish_record(record, cell, sample, machine_meta)
                    if not samples_run:  # this run's machine, with its first sample
                        write_json_atomic(os.path.join(pdir, "machine.json"), machine_meta)
                    if not round_stored:
                        write_json_atomic(rounds_path, state)
                        round_stored = True
                    write_json_atomic(cell_path(pdir, cell), record)
                    samples_run += 1
                    if sample["status"] == "timed_out":
                        timed_out += 1
                        progress.write(f"timed out after {timeout:g} s: {cell.key} (builds done: "
                                       f"{', '.join(f'{x:.0f} ms' for x in sample['partial_build_ms']) or 'none'})")
                    elif sample["status"] == "failed":
                        failed += 1
                        progress.write(f"FAILED {cell.key}: {(sample.get('error') or sample.get('stderr_tail', ''))[-400:]}")
                    if not sample.get("disturbed") or sample["status"] != "ok":
                        break
                    if time.monotonic() - start > cfg.budget_s:  # a retry is a sample too
                        break
                    retried += attempt < RETRIES
                    retry_of = len(record["samples"]) - 1
                if slowed:
                    break
                progress.step(est_sample_s(cfg, cell, records),
                              f"{rnd['index'] + 1}: {pos + 1}/{len(rnd['order'])} {cell.key} {record['status']}")
            if stopped:
                break
            rnd["finished"] = datetime.datetime.now().astimezone().isoformat(timespec="seconds")
            write_json_atomic(rounds_path, state)
    except KeyboardInterrupt:
        progress.close()
        print(f"\ninterrupted: {samples_run} samples taken in this run are stored; run the same command again "
              f"to resume", file=sys.stderr)
        return 130
    progress.close()
    if not round_stored:
        state["rounds"].pop()
    state["stopped"] = stopped
    if samples_run or not args.force:  # a --force run that stored nothing leaves the old set whole
        write_json_atomic(rounds_path, state)
    reached = sum(1 for c in cells if records[c.key].get("precision", {}).get("reached"))
    print(f"took {samples_run} samples in {(time.monotonic() - start) / 60:.1f} min over {len(state['rounds'])} "
          f"rounds ({retried} retried as disturbed, {timed_out} timed out, {failed} failed); stopped: {stopped}; "
          f"{reached} of {len(cells)} cells reached their precision", file=sys.stderr)
    print(f"results in {pdir}", file=sys.stderr)
    return 3 if slowed else 1 if failed else 0


# ---------------------------------------------------------------- configuration

def configure(args) -> tuple[SweepConfig, list[scenelib.Scene], list[tuple[str, str]]]:
    name = args.preset
    preset = PRESETS[name]
    known = registry.by_name()
    # A preset that names no variants runs the paper's (and the base): the variants beyond
    # the paper have presets of their own (beyond, cutoff) and --variants.
    variants = args.variants or list(preset.variants or [n for n, v in known.items() if v.group != "future"])
    # Embree is no variant of the registry: asking for it by name asks for its row.
    want_embree = (EMBREE in variants or args.embree or (preset.embree and not args.variants)) and not args.no_embree
    # Embree alone still gets the base: it sets the time-outs and is what Embree is read against.
    variants = [v for v in variants if v != EMBREE] or [BASE]
    for spec in variants:
        try:
            registry.check_spec(spec, known)
        except registry.RegistryError as e:
            raise SystemExit(f"sweep.py: {e}") from None
    compilers = args.compilers or list(preset.compilers or COMPILERS)
    threads = parse_threads(args.threads) if args.threads else list(preset.threads or
                                                                    thread_ladder(machinelib.cpu_count()))
    try:
        catalog = scenelib.catalog(args.manifest)
    except scenelib.ManifestError as e:
        raise SystemExit(f"sweep.py: {e}") from None
    scenes, skipped = scenelib.resolve(args.scenes or list(preset.scenes), catalog)

    def sub_scenes(want):
        if want is None:
            return scenes
        return [s for s in scenes if s.name in want] or scenes[:1]

    sampling = preset.sampling
    if args.min_samples is not None or args.max_samples is not None:
        lo = args.min_samples if args.min_samples is not None else sampling.min_samples
        hi = max(lo, args.max_samples if args.max_samples is not None else sampling.max_samples)
        sampling = dataclasses.replace(sampling, min_samples=lo, max_samples=hi)
    render = convergence = noise = None
    render_scenes, convergence_scenes, noise_scene = [], [], None
    if preset.render and not args.no_render:
        r = preset.render
        render = dataclasses.replace(r, compilers=tuple(c for c in r.compilers if c in compilers) or tuple(compilers[:1]))
        render_scenes = sub_scenes(r.scenes)
    if preset.convergence and not args.no_render:
        cv = preset.convergence
        convergence = dataclasses.replace(
            cv, variants=tuple(v for v in cv.variants if v in variants) or tuple(variants[:1]),
            compilers=tuple(c for c in cv.compilers if c in compilers) or tuple(compilers[:1]))
        convergence_scenes = sub_scenes(cv.scenes)
    if preset.noise and not args.no_noise:
        noise = preset.noise
        found, more = scenelib.resolve([noise.scene], catalog)
        skipped.extend(more)
        noise_scene = found[0] if found else None
    cfg = SweepConfig(
        preset=name, build=os.path.abspath(args.build), manifest=os.path.abspath(args.manifest), device=args.device,
        compilers=compilers, variants=variants, threads=threads, warmup=preset.warmup, reps=preset.reps,
        sampling=sampling, budget_s=args.budget if args.budget is not None else preset.budget_s,
        timeout_factor=preset.timeout_factor, timeout_min=args.timeout_min or preset.timeout_min,
        timeout_max=args.timeout_max or preset.timeout_max, seed=args.seed, build_sweep=preset.sampling.max_samples > 0,
        parallel_only_from=None if args.threads else preset.parallel_only_from,
        variant_threads={} if args.threads else dict(preset.variant_threads), images=not args.no_images,
        render=render, render_scenes=render_scenes, convergence=convergence, convergence_scenes=convergence_scenes,
        noise=noise, noise_scene=noise_scene)
    if want_embree:
        cfg.embree = next((c for c in compilers if os.access(paths.embree_binary(cfg.build, c), os.X_OK)), None)
        if cfg.embree is None:
            print(f"note: no Embree row: {paths.embree_binary(cfg.build, compilers[0])} is not built (install "
                  f"libembree-dev and build again; README \"The Embree row\")", file=sys.stderr)
    return cfg, scenes, skipped


def parse_args(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--preset", "--scale", dest="preset", choices=sorted(PRESETS),
                    default=os.environ.get("SCALE") or "default")
    ap.add_argument("--results", default=os.path.join(ROOT, "results"), help="results root (default: results/)")
    ap.add_argument("--machine", help="folder name under the results root (default: $SBVH_MACHINE, else a "
                                      "slug of the CPU model and CPU count)")
    ap.add_argument("--build", default=str(paths.BUILD))
    ap.add_argument("--manifest", default=str(paths.MANIFEST))
    ap.add_argument("--scenes", nargs="+", metavar="NAME|FILE")
    ap.add_argument("--compilers", nargs="+", choices=COMPILERS)
    ap.add_argument("--variants", nargs="+", metavar="VARIANT")
    ap.add_argument("--threads", nargs="+", metavar="N|A-B", help="thread counts (default: 1..nproc, sparser above 8)")
    ap.add_argument("--min-samples", type=int, help="samples per build cell at least")
    ap.add_argument("--max-samples", type=int, help="samples per build cell at most")
    ap.add_argument("--budget", type=float, help="seconds after which no sample is started (resume later)")
    ap.add_argument("--seed", type=int, default=20261215, help="seed of the rounds' orders")
    ap.add_argument("--no-render", action="store_true", help="no render or convergence cells")
    ap.add_argument("--no-noise", action="store_true", help="no noise-floor arms")
    ap.add_argument("--kinds", nargs="+", choices=KINDS, metavar="KIND",
                    help=f"only cells of these kinds ({', '.join(KINDS)}); e.g. render relayout to add the "
                         f"render sweep to a result set without measuring its builds again")
    ap.add_argument("--device", type=int, help="OpenCL device index passed to sbvh render")
    ap.add_argument("--embree", action="store_true", help="add the Embree row where tools/embree is built "
                                                          "(bench-variants has it; --no-embree leaves it out)")
    ap.add_argument("--no-embree", action="store_true", help="no Embree row")
    ap.add_argument("--no-images", action="store_true",
                    help="the binaries cannot write images (the portable flavour): renders keep none")
    ap.add_argument("--timeout-min", type=float, help="seconds, lower bound of a sample's time-out")
    ap.add_argument("--timeout-max", type=float, help="seconds, upper bound (and the time-out without a base)")
    ap.add_argument("--max-cells", type=int, help="stop after this many samples (resume later)")
    ap.add_argument("--force", action="store_true", help="start every cell again")
    ap.add_argument("--slow-host-ok", action="store_true",
                    help="go on where a base sample says the host runs slowed (sbvhlib/host_speed.py): warn only")
    ap.add_argument("--retry-timeouts", action="store_true", help="measure timed-out cells again")
    ap.add_argument("--list", action="store_true", help="list the cells and their state; run nothing")
    ap.add_argument("--dry-run", action="store_true", help="print what would run and an estimate; run nothing")
    ap.add_argument("--no-progress", action="store_true", help="no progress bar (one line per sample)")
    return ap.parse_args(argv)


def main(argv=None):
    args = parse_args(argv)
    cfg, scenes, skipped = configure(args)
    for name, why in skipped:
        print(f"skip scene {name}: {why}", file=sys.stderr)
    if not scenes:
        print("sweep.py: no scene to sweep" + (" (paper preset: run `make fetch-scenes` first)"
                                               if args.preset == "paper" else ""), file=sys.stderr)
        return 2
    meta = machinelib.collect(cfg.build, cfg.compilers, args.machine)
    pdir = os.path.join(os.path.abspath(args.results), meta["name"], cfg.preset)
    cells = [c for c in make_cells(cfg, scenes) if not args.kinds or c.kind in args.kinds]
    if args.retry_timeouts:
        for c in cells:
            rec = read_json(cell_path(pdir, c))
            if rec and rec.get("status") == "timed_out":
                rec.update(status="ok" if valid_values(rec) else "pending")
                write_json_atomic(cell_path(pdir, c), rec)
    restarted = {}
    records = {c.key: load_record(cfg, pdir, c, args.force, meta["git"], restarted) for c in cells}
    for why, keys in restarted.items():
        print(f"note: {len(keys)} cell(s) start again, their stored samples {why} and not mixed with new ones: "
              f"{', '.join(keys[:4])}{' ...' if len(keys) > 4 else ''}", file=sys.stderr)
    pending = [c for c in cells if needs_sample(records[c.key], c)]
    est_min = sum(est_sample_s(cfg, c, records) * max(1, c.sampling.min_samples - len(valid_values(records[c.key])))
                  for c in pending) / 60
    print(f"sweep preset={cfg.preset} machine={meta['name']} ({meta['cpu_model']}, {meta['cpu']['usable_cpus']} CPUs) "
          f"-> {pdir}\n  scenes {', '.join(s.name for s in scenes)}; compilers {' '.join(cfg.compilers)}; threads "
          f"{' '.join(map(str, cfg.threads))}; {cfg.warmup} warm-up + {cfg.reps} timed build(s) per sample\n"
          f"  {len(cells)} cells, {len(pending)} need samples; build cells get {cfg.sampling.min_samples}-"
          f"{cfg.sampling.max_samples} samples (to +/-{cfg.sampling.precision * 100:g}%); estimate of the minimum "
          f"{est_min:.1f} min; budget {cfg.budget_s / 60:g} min", file=sys.stderr)
    if args.list or args.dry_run:
        for c in cells:
            r = records[c.key]
            p = precision_of(r, c.sampling.precision)
            state = r["status"] if r["samples"] else "pending"
            print(f"{state:9s} {c.key} samples {p['n']}/{c.sampling.min_samples}-{c.sampling.max_samples}"
                  f"  ~{est_sample_s(cfg, c, records):.1f} s each")
        return 0
    ncpu = meta["cpu"]["usable_cpus"] or 1
    load1 = machinelib.load_average()
    if load1 is not None and load1 > 0.5 * ncpu:
        print(f"warning: 1-minute load average {load1:.2f} is above half of the {ncpu} CPUs: another program "
              f"may be running; disturbed samples will be measured again", file=sys.stderr)
    meta["disturbance_thresholds"] = DISTURBED
    return run_sweep(cfg, cells, pdir, meta, args)


if __name__ == "__main__":
    sys.exit(main())
