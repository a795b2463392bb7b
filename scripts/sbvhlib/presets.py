"""The sweep's presets: what each measures (scenes, variants, thread counts, samples, budget)
and the thread counts a machine's ladder takes. One table (PRESETS) that scripts/sweep.py runs,
scripts/bundle.py carries and the docs describe (docs/reproducing.md)."""
from __future__ import annotations

import re
from collections.abc import Iterable
from dataclasses import dataclass

from . import registry

BASE = registry.BASE_VARIANT
PAPER_SCENES = ["crytek-sponza", "san-miguel", "bistro", "nvidia-hairball", "happy-buddha", "powerplant"]


def pixels(size: str) -> int:
    """Pixels of a 'WxH' image size, as sbvh render --size reads it."""
    m = re.fullmatch(r"(\d+)[xX](\d+)", size)
    if not m or int(m.group(1)) < 1 or int(m.group(2)) < 1:
        raise SystemExit(f"sweep.py: size '{size}' must be WxH with positive integers")
    return int(m.group(1)) * int(m.group(2))


@dataclass(frozen=True)
class Sampling:
    """How many samples (processes) a cell gets: at least min_samples, then more while its
    median's 95% interval is wider than +/- precision, up to max_samples. A cell that timed out
    is sampled until `timeouts` of its samples have (each a lower bound on its time; claim 7a
    reads no fewer than 3), then no more."""
    min_samples: int
    max_samples: int
    precision: float = 0.03
    timeouts: int = 3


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
    any other; their ratio would be 1 on a quiet machine, and an interval of it that excludes 1
    is a bias of the machine or the schedule (the report's floor). Every preset that compares
    cells has one, sampled to NOISE_SAMPLES an arm where its budget allows (once the other
    cells have their samples, rounds of the two arms alone go on): with the 3-4% spread of one
    sample here, 40 give a 3% difference 80% power (the report prints the power reached)."""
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
    compilers: tuple[str, ...] | None = None  # None: paths.COMPILERS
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
    verify: bool = False                # build samples also verify their tree (sbvh build --verify)


NOISE_SAMPLES = Sampling(40, 40, 0.0)


def noise_arms(scene: str, compiler: str) -> NoisePreset:
    return NoisePreset(scene, compiler, BASE, 2, NOISE_SAMPLES)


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
    # Its render cells take 6 fresh builds (one a round): with 3 against 3, as before, no
    # two-sided test of the fresh builds can reach 5% (Mann-Whitney's smallest p is 0.1). To
    # stay within the budget they render two scenes instead of three: hairball-200k and
    # interior-100k, whose render times varied least (dragon's intervals were +/-15-20%);
    # `sweep.py --dry-run` puts the preset's minimum at 63 min against 58 min before (its
    # rough per-sample estimate, which counts the noise arms' 40 samples, most of them after
    # the other cells are done).
    # A round of its build cells takes about 8 minutes here, so 6 rounds (the fewest that give
    # a 95% interval of a median), the renders and the convergence ladders fill the budget.
    "default": Preset(
        scenes=("hairball-200k", "interior-100k", "dragon"), threads=None, warmup=1, reps=1,
        sampling=Sampling(6, 10), budget_s=56 * 60,
        render=RenderPreset(("hairball-200k", "interior-100k"), ("clang",), "256x256", 16, 5, Sampling(6, 6)),
        convergence=ConvergencePreset(None, (BASE,), ("clang",), "512x512", 512, 2),
        noise=noise_arms("interior-100k", "gcc"), timeout_min=20.0, parallel_only_from=500_000),
    "paper": Preset(
        scenes=tuple(PAPER_SCENES), threads=None, warmup=1, reps=1, sampling=Sampling(6, 12), budget_s=12 * 3600,
        render=RenderPreset(None, ("gcc", "clang"), "512x512", 32, 5, Sampling(6, 6)),
        convergence=ConvergencePreset(None, (BASE, "Tasks"), ("clang",), "512x512", 2048, 3),
        noise=noise_arms("interior-100k", "gcc"), timeout_factor=6.0, timeout_min=120.0, timeout_max=3600.0),
    "bench": Preset(
        scenes=("bunny", "dragon"), threads=(1,), warmup=1, reps=1, sampling=Sampling(6, 10), budget_s=20 * 60,
        variants=(BASE,), noise=noise_arms("bunny", "gcc")),
    "bench-variants": Preset(
        scenes=("dragon", "hairball-200k"), threads=(1, 2), warmup=1, reps=1, sampling=Sampling(6, 8),
        budget_s=60 * 60, embree=True, noise=noise_arms("hairball-200k", "gcc")),
    "noise": Preset(
        scenes=("interior-100k",), threads=(1,), warmup=1, reps=1, sampling=Sampling(0, 0), budget_s=15 * 60,
        variants=(BASE,), noise=noise_arms("interior-100k", "gcc")),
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
    # Its noise arms are two more dragon cells at 1 thread (clang): two serial builds a round
    # out of the budget, so that the floor of these verdicts is this machine's own.
    # The worst case stays within 9 minutes: no sample starts after budget_s, and none runs
    # longer than timeout_max (a time-out of 2.5x the base is also claim 7a's 2x bound).
    "manycore": Preset(
        scenes=("dragon",), threads=(1, 2, 4, 8, 12, 16), warmup=0, reps=1, sampling=Sampling(6, 10),
        budget_s=8 * 60, variants=(BASE, "TaskingOnly", "Tasks", "Taskloop", "NoTaskingTasks", "NoTaskingTaskloop",
                                   "NoTaskingFor", "ParallelFor"),
        variant_threads=(("NoTaskingTasks", (3, 16)), ("NoTaskingTaskloop", (3, 16)), ("NoTaskingFor", (3, 16)),
                         ("ParallelFor", (2, 8, 16))),
        noise=noise_arms("dragon", "clang"),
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
        variants=(BASE, "TaskingOnly", "Tasks") + tuple(registry.group("future")), embree=True,
        noise=noise_arms("interior-100k", "clang")),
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
        parallel_only_from=0, embree=True, noise=noise_arms("interior-100k", "clang")),
    # The two cut-offs swept over 2^8 .. 2^16 references at 2 threads (the paper's section 7:
    # "finding an appropriate metric that can be used for tuning the task creation"):
    # FutureTaskCutoff's if/final/mergeable and FutureParallelTopSerialBottom's plain recursion.
    # 10 cells of the 3 scenes took 14 minutes for 6 samples a cell; 19 take about twice that.
    "cutoff": Preset(
        scenes=("dragon", "hairball-200k", "interior-100k"), threads=(2,), warmup=1, reps=1,
        sampling=Sampling(6, 6), budget_s=28 * 60, compilers=("clang",),
        variants=(BASE,) + tuple(f"{v}@{2 ** k}" for v in ("FutureTaskCutoff", "FutureParallelTopSerialBottom")
                                 for k in range(8, 17)),
        noise=noise_arms("interior-100k", "clang")),
    # The paper's largest scene size (Powerplant, 12,759,246 triangles) as interior-12.8m,
    # generated on demand (issue 43): it builds, verifies and renders with the base, the fastest
    # paper variant (TaskingOnly) and the fastest beyond it (FutureNodeChunks) at 1 and 2
    # threads, with both compilers. Each build sample also verifies its tree, after the clock;
    # each report records the process's peak memory and the pool's slack. One sample a cell,
    # no warm-up build: what it takes and that it works, not a comparison (so no noise arms: a
    # floor would have nothing to bound). Not in make test.
    "large": Preset(
        scenes=("interior-12.8m",), threads=(1, 2), warmup=0, reps=1, sampling=Sampling(1, 1), budget_s=60 * 60,
        variants=(BASE, "TaskingOnly", "FutureNodeChunks"),
        render=RenderPreset(None, ("clang",), "512x512", 8, 2, Sampling(1, 1), locality=False, relayout=()),
        verify=True, timeout_factor=4.0, timeout_min=600.0, timeout_max=1800.0),
}


def thread_ladder(n: int) -> list[int]:
    """Every thread count up to 8 (1..nproc on machines of up to 8 CPUs), sparser above:
    10, 12, 16, 20, 24, 32, 40, 48, 64, ... and nproc itself."""
    out = set(range(1, min(n, 8) + 1))
    t = 8
    while t < n:
        t = t + 2 if t < 12 else (t + 4 if t < 24 else (t + 8 if t < 48 else t + 16))
        out.add(min(t, n))
    out.add(n)
    return sorted(out)


def parse_threads(items: Iterable[object]) -> list[int]:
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
