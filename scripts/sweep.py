#!/usr/bin/env python3
"""The reproduction sweep: variants x compilers x scenes x thread counts, one process per
cell, each cell's result in its own file under RESULTS/<machine>/cells/, written atomically
(temporary file + rename), so that an interrupted sweep resumes where it stopped: a rerun
skips every cell whose file says it finished (or timed out) with the same settings.

Three kinds of cell:
  build        `sbvh-V build SCENE --threads N --warmup W --reps R` (figures 6, 7, 8)
  render       `sbvh-V render SCENE --threads N ...`: a fresh build, so a fresh node order,
               then R timed renders; several runs per variant (figure 9)
  convergence  `sbvh-V render --convergence`: AO RMSE against render time per spp, and the
               high-spp reference image (figure 5)

Scale presets (--scale, or $SCALE):
  smoke    3 tiny generated scenes, threads 1 2, 2 reps, both compilers, all variants, one
           small render per variant; a few minutes on a 2-core machine (run by `make test`)
  default  hairball-200k, interior-100k, and dragon from ../shared/scenes when present;
           5 reps after a warm-up; renders of each scene, 3 fresh builds per variant
  paper    the paper's six scenes, once `make fetch-scenes` has fetched them

A cell that runs longer than its time-out (a multiple of the same scene's NoOpenMP cell,
see --timeout-factor) is stopped and stored as timed out, with the builds it completed,
instead of holding the sweep up: gcc's nested ParallelFor can take 20x the serial time.

Usage: sweep.py [--scale smoke|default|paper] [--results results] [--machine NAME]
                [--build build] [--scenes NAME|FILE ...] [--threads 1 2 4-8] [--reps 5]
                [--compilers gcc clang] [--variants ...] [--no-render] [--list] [--dry-run]
                [--max-cells N] [--time-budget S] [--force] [--retry-timeouts]"""
from __future__ import annotations

import argparse
import dataclasses
import datetime
import os
import re
import sys
import tempfile
import time
from dataclasses import dataclass, field

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from sbvhlib import machine as machinelib  # noqa: E402
from sbvhlib import paths, runner  # noqa: E402
from sbvhlib import scenes as scenelib  # noqa: E402
from sbvhlib import variants as registry  # noqa: E402
from sbvhlib.files import copy_file_atomic, read_json, write_json_atomic  # noqa: E402

ROOT = str(paths.ROOT)
COMPILERS = list(paths.COMPILERS)
SCHEMA = 1
PAPER_SCENES = ["crytek-sponza", "san-miguel", "bistro", "nvidia-hairball", "happy-buddha", "powerplant"]



def pixels(size: str) -> int:
    """Pixels of a 'WxH' image size, as sbvh render --size reads it."""
    m = re.fullmatch(r"(\d+)[xX](\d+)", size)
    if not m or int(m.group(1)) < 1 or int(m.group(2)) < 1:
        raise SystemExit(f"sweep.py: size '{size}' must be WxH with positive integers")
    return int(m.group(1)) * int(m.group(2))


@dataclass(frozen=True)
class RenderPreset:
    """Render cells: `runs` fresh builds per variant (each a fresh node order), `reps` timed
    renders each (figure 9). scenes None: every scene of the build sweep."""
    scenes: tuple[str, ...] | None
    compilers: tuple[str, ...]
    runs: int
    size: str
    spp: int
    reps: int


@dataclass(frozen=True)
class ConvergencePreset:
    """Convergence cells: AO error against a high-spp reference per spp (figure 5, error vs time)."""
    scenes: tuple[str, ...] | None
    variants: tuple[str, ...]
    compilers: tuple[str, ...]
    size: str
    ref_spp: int
    reps: int


@dataclass(frozen=True)
class Preset:
    scenes: tuple[str, ...]
    threads: tuple[int, ...] | None    # None: thread_ladder(CPUs of this machine)
    reps: int
    warmup: int
    render: RenderPreset
    convergence: ConvergencePreset
    timeout_factor: float
    timeout_min: float
    timeout_max: float


PRESETS = {
    "smoke": Preset(
        scenes=("interior-10k", "hairball-10k", "spanning"), threads=(1, 2), reps=2, warmup=1,
        render=RenderPreset(("interior-10k",), ("clang",), runs=1, size="64x64", spp=4, reps=2),
        convergence=ConvergencePreset(("interior-10k",), ("NoOpenMP",), ("clang",), size="64x64", ref_spp=32, reps=1),
        timeout_factor=4.0, timeout_min=20.0, timeout_max=120.0),
    # Measured on the 2-core reference machine (amd-epyc-2c): one NoOpenMP build takes 2.3 s
    # (hairball-200k), 0.9 s (interior-100k), 5.6 s (dragon); see README.
    "default": Preset(
        scenes=("hairball-200k", "interior-100k", "dragon"), threads=None, reps=5, warmup=1,
        render=RenderPreset(None, ("clang",), runs=3, size="256x256", spp=16, reps=5),
        convergence=ConvergencePreset(None, ("NoOpenMP",), ("clang",), size="256x256", ref_spp=256, reps=2),
        timeout_factor=4.0, timeout_min=60.0, timeout_max=900.0),
    "paper": Preset(
        scenes=tuple(PAPER_SCENES), threads=None, reps=5, warmup=1,
        render=RenderPreset(None, ("gcc", "clang"), runs=5, size="512x512", spp=32, reps=5),
        convergence=ConvergencePreset(None, ("NoOpenMP", "Tasks"), ("clang",), size="512x512", ref_spp=1024, reps=3),
        timeout_factor=6.0, timeout_min=120.0, timeout_max=3600.0),
}


@dataclass
class SweepConfig:
    scale: str
    build: str
    manifest: str
    probe: bool
    device: int | None
    compilers: list[str]
    variants: list[str]
    threads: list[int]
    reps: int
    warmup: int
    timeout_factor: float
    timeout_min: float
    timeout_max: float
    build_sweep: bool
    render: RenderPreset | None             # as overridden by the command line
    render_scenes: list[scenelib.Scene]
    convergence: ConvergencePreset | None
    convergence_scenes: list[scenelib.Scene]


@dataclass
class Cell:
    """One process of the sweep: a build, a render (fresh build + timed renders) or a
    convergence ladder of one variant x compiler x scene x thread count."""
    kind: str
    scene: scenelib.Scene
    compiler: str
    variant: str
    threads: int
    run: int | None = None
    spec: dict = field(default_factory=dict)  # what it measures; set by make_cells

    @property
    def key(self) -> str:
        return cell_key(self.kind, self.scene.name, self.compiler, self.variant, self.threads, self.run)


PROGRESS_RE = re.compile(r"(warm-up|rep) (\d+)/(\d+): ([0-9.]+) ms")


# ---------------------------------------------------------------- cells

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


def cell_key(kind, scene, compiler, variant, threads, run=None):
    key = f"{kind}/{scene}/{compiler}/{variant}/t{threads:03d}"
    return key + (f"/run{run:02d}" if run is not None else "")


def make_cells(cfg: SweepConfig, scenes: list[scenelib.Scene]) -> list[Cell]:
    """The ordered cell list: per scene and compiler the base's 1-thread build first (it
    sets the others' time-outs), then every variant at each thread count, interleaved;
    renders and convergence runs after all builds."""
    base = registry.BASE_VARIANT
    cells: list[Cell] = []
    if cfg.build_sweep:
        for sc in scenes:
            for c in cfg.compilers:
                if base in cfg.variants:
                    cells.append(Cell("build", sc, c, base, 1))
                for t in cfg.threads:
                    for v in cfg.variants:
                        if v != base:  # the base ignores --threads: measured once, at 1 thread
                            cells.append(Cell("build", sc, c, v, t))
    rt = max(cfg.threads)
    r = cfg.render
    if r is not None:
        for run in range(r.runs):
            for sc in cfg.render_scenes:
                for c in r.compilers:
                    for v in cfg.variants:
                        cells.append(Cell("render", sc, c, v, 1 if v == base else rt, run))
    cv = cfg.convergence
    if cv is not None:
        for sc in cfg.convergence_scenes:
            for c in cv.compilers:
                for v in cv.variants:
                    cells.append(Cell("convergence", sc, c, v, 1 if v == base else rt))
    for cell in cells:
        cell.spec = cell_spec(cfg, cell)
    return cells


def cell_spec(cfg: SweepConfig, cell: Cell) -> dict:
    """Everything that decides what a cell measures; a stored cell with another spec is rerun."""
    spec = {"kind": cell.kind, "variant": cell.variant, "compiler": cell.compiler,
            "threads": cell.threads, "scene": cell.scene.name}
    if cell.kind == "build":
        spec.update(reps=cfg.reps, warmup=cfg.warmup)
    elif cell.kind == "render":
        r = cfg.render
        spec.update(spp=r.spp, size=r.size, reps=r.reps, run=cell.run)
    else:
        cv = cfg.convergence
        spec.update(size=cv.size, ref_spp=cv.ref_spp, reps=cv.reps)
    return spec


def cell_path(machine_dir, cell: Cell) -> str:
    return os.path.join(machine_dir, "cells", cell.key + ".json")


def cell_state(machine_dir, cell: Cell, args):
    """'done', 'timed_out' (kept), or the reason it must run."""
    old = read_json(cell_path(machine_dir, cell))
    if old is None:
        return "pending", None
    if args.force:
        return "pending", "forced"
    if old.get("spec") != cell.spec:
        return "pending", "settings changed"
    status = old.get("status")
    if status == "ok":
        return "done", old
    if status == "timed_out":
        if args.retry_timeouts:
            return "pending", "retrying a time-out"
        return "timed_out", old
    return "pending", f"previous run {status}"


# ---------------------------------------------------------------- estimates

def est_build_s(scene: scenelib.Scene, variant, threads, compiler, per_tri_s, baselines):
    """Rough seconds for one build (only steers the progress bar; tqdm rescales it)."""
    base = baselines.get((scene.name, compiler))
    if base is None:
        base = per_tri_s * max(scene.triangles or 100000, 1)
    if variant == registry.BASE_VARIANT or threads == 1:
        return base * (1.0 if variant == registry.BASE_VARIANT else 1.05)
    v = registry.by_name().get(variant)
    if v is not None and v.parallel_recursion:
        # Nested parallel regions per split search: libgomp builds a team for each.
        if "axis-parallel-for.patch" in v.patches:
            return base * (6.0 if compiler == "gcc" else 1.5)
        return base * threads ** -0.75
    return base * min(threads, 3) ** -0.4


def est_cell_s(cfg: SweepConfig, cell: Cell, baselines, per_tri_s=9e-6, rays_per_s=4e6):
    sc = cell.scene
    tri = sc.triangles or 100000
    load = 0.05 + 4e-7 * tri
    b = est_build_s(sc, cell.variant, cell.threads, cell.compiler, per_tri_s, baselines)
    if cell.kind == "build":
        s = load + b * (cfg.reps + cfg.warmup)
    elif cell.kind == "render":
        r = cfg.render
        s = load + b + pixels(r.size) * (r.spp + 1) * (r.reps + 1) / rays_per_s + 0.5
    else:
        cv = cfg.convergence
        s = load + b + pixels(cv.size) * cv.ref_spp * (1 + 2 * (cv.reps + 1)) / rays_per_s + 1.0
    return min(s, cell_timeout(cfg, cell, baselines, estimate_only=True))


def cell_timeout(cfg: SweepConfig, cell: Cell, baselines, estimate_only=False):
    """Seconds before a cell is stopped: timeout_factor x what the same scene's base build
    cell took (per build, times the builds this cell does), within [min, max]."""
    base = baselines.get((cell.scene.name, cell.compiler))
    if base is None or cell.variant == registry.BASE_VARIANT:
        return cfg.timeout_max
    if cell.kind == "build":
        need = base * (cfg.reps + cfg.warmup)
    elif cell.kind == "render":
        r = cfg.render
        need = base + pixels(r.size) * (r.spp + 1) * (r.reps + 1) / 1e6 + 2
    else:
        return cfg.timeout_max
    return max(cfg.timeout_min, min(cfg.timeout_max, cfg.timeout_factor * need))


def baselines_from_results(machine_dir, scenes: list[scenelib.Scene], compilers):
    """(scene, compiler) -> seconds per base build, from finished baseline cells."""
    out = {}
    for sc in scenes:
        for c in compilers:
            key = cell_key("build", sc.name, c, registry.BASE_VARIANT, 1)
            d = read_json(os.path.join(machine_dir, "cells", key + ".json"))
            if d and d.get("status") == "ok":
                out[(sc.name, c)] = d["report"]["build_ms_median"] / 1000.0
    return out


# ---------------------------------------------------------------- running

def cpu_busy_fraction(window=0.25):
    """Share of all CPUs busy during `window` seconds while this sweep runs nothing: load
    from other programs. None where /proc/stat is absent."""
    def snap():
        with open("/proc/stat") as f:
            vals = [int(x) for x in f.readline().split()[1:]]
        idle = vals[3] + (vals[4] if len(vals) > 4 else 0)
        return sum(vals[:8]), idle
    try:
        t0, i0 = snap()
        time.sleep(window)
        t1, i1 = snap()
    except (OSError, ValueError, IndexError):
        return None
    dt = t1 - t0
    return None if dt <= 0 else 1.0 - (i1 - i0) / dt


def camera_args(scene: scenelib.Scene, manifest):
    if scene.in_manifest and scene.camera:
        return ["--manifest", manifest]
    cam = scene.camera
    if isinstance(cam, dict) and cam.get("eye") and cam.get("target"):
        nums = list(cam["eye"]) + list(cam["target"]) + [cam.get("fov_deg", 45.0)]
        return ["--camera", ",".join(repr(float(x)) for x in nums)]
    return []  # the renderer's automatic camera


def build_command(cfg: SweepConfig, cell: Cell, exe, json_out, image_out):
    sc = str(cell.scene.path)
    if cell.kind == "build":
        return [exe, "build", sc, "--threads", str(cell.threads), "--warmup", str(cfg.warmup),
                "--reps", str(cfg.reps), "--json", json_out]
    cmd = [exe, "render", sc, "--threads", str(cell.threads), "--json", json_out, "--quiet"]
    cmd += camera_args(cell.scene, cfg.manifest)
    if cfg.device is not None:
        cmd += ["--device", str(cfg.device)]
    if cell.kind == "render":
        r = cfg.render
        cmd += ["--spp", str(r.spp), "--size", r.size, "--reps", str(r.reps)]
    else:
        cv = cfg.convergence
        cmd += ["--convergence", "--ref-spp", str(cv.ref_spp), "--size", cv.size, "--reps", str(cv.reps),
                "--cache-dir", os.path.join(cfg.build, "render-cache")]
    if image_out:
        cmd += ["--out", image_out]
    return cmd


def keep_image(cfg: SweepConfig, cell: Cell):
    """Which runs keep their PNG: the convergence reference, and run 0 of the first
    rendered variant per scene and compiler (the images of all variants are the same tree's)."""
    if cell.kind == "convergence":
        return True
    return cell.kind == "render" and cell.run == 0 and cell.variant == cfg.variants[0]


def image_relpath(cell: Cell):
    name = f"{cell.compiler}-{cell.variant}-t{cell.threads:03d}"
    name += "-reference.png" if cell.kind == "convergence" else f"-run{cell.run:02d}.png"
    return os.path.join("renders", cell.scene.name, name)


class BusyWarner:
    """Says that the machine is busy on the first busy cell, then at most once a minute."""

    def __init__(self):
        self.last = None
        self.count = 0

    def __call__(self, log, msg):
        self.count += 1
        now = time.monotonic()
        if self.last is None or now - self.last > 60:
            more = f" ({self.count} busy cells so far)" if self.count > 1 else ""
            log(msg + more)
            self.last = now


BUSY = BusyWarner()


def run_cell(cfg: SweepConfig, cell: Cell, machine_meta, machine_dir, baselines, log):
    exe = str(paths.sbvh_binary(cfg.build, cell.compiler, cell.variant))
    timeout = cell_timeout(cfg, cell, baselines)
    load1 = machinelib.load_average()
    busy = cpu_busy_fraction() if cfg.probe else None
    ncpu = machine_meta["cpu"]["usable_cpus"] or 1
    record = {
        "schema": SCHEMA, "key": cell.key, "kind": cell.kind, "scale": cfg.scale,
        "scene": cell.scene.name, "scene_path": os.path.relpath(cell.scene.path, ROOT),
        "compiler": cell.compiler, "variant": cell.variant, "threads": cell.threads,
        "run": cell.run, "spec": cell.spec, "timeout_s": round(timeout, 1),
        "machine": machine_meta, "git": machine_meta["git"],
        "started": datetime.datetime.now().astimezone().isoformat(timespec="seconds"),
        "load_avg_1m_start": load1,
        "busy_cpus_start": None if busy is None else round(busy * ncpu, 2),
    }
    # Busy: the 1-minute load average is above half the cores. The sweep's own previous
    # cell keeps that average up for a minute, so the warning also needs the short probe
    # (CPU use in the 0.25 s before this cell, when the sweep runs nothing) to agree.
    record["machine_busy"] = bool(load1 is not None and load1 > 0.5 * ncpu and (busy is None or busy > 0.25))
    if record["machine_busy"]:
        BUSY(log, f"warning: machine busy before {cell.key}: 1-min load {load1:.2f} > {0.5 * ncpu:g} "
            f"(half of {ncpu} CPUs), other programs use {record['busy_cpus_start']} CPUs; timings may be disturbed")
    if not os.access(exe, os.X_OK):
        record.update(status="failed", error=f"{exe} is not an executable (run `make`)")
        return record
    with tempfile.TemporaryDirectory(prefix="sweep-") as tmp:
        json_out = os.path.join(tmp, "report.json")
        keep = keep_image(cfg, cell)
        image_out = os.path.join(tmp, "image.png") if keep else None
        cmd = build_command(cfg, cell, exe, json_out, image_out)
        shown = {json_out: "REPORT.json", image_out: "IMAGE.png"}
        record["command"] = [shown.get(x) or (os.path.relpath(x, ROOT) if os.path.isabs(x) and x.startswith(ROOT)
                                              else x) for x in cmd]
        done = runner.run(cmd, timeout=timeout, cwd=ROOT)
        stdout, stderr = done.stdout, done.stderr
        record["wall_s"] = round(done.seconds, 3)
        record["finished"] = datetime.datetime.now().astimezone().isoformat(timespec="seconds")
        progress = [(m.group(1), int(m.group(2)), float(m.group(4))) for m in PROGRESS_RE.finditer(stderr + stdout)]
        if done.timed_out:
            builds = [ms for _, _, ms in progress]
            n = cfg.warmup + cfg.reps if cell.kind == "build" else 1
            record.update(status="timed_out", partial_build_ms=builds,
                          partial_reps_ms=[ms for k, i, ms in progress if k == "rep"],
                          # The builds together ran longer than the time-out, so their mean
                          # is above this (a bound, not a measurement):
                          build_ms_mean_lower_bound=round(timeout * 1000.0 / n, 1),
                          stderr_tail=stderr[-1500:])
            return record
        rc = done.returncode
        report = read_json(json_out)
        if rc != 0 or report is None:
            record.update(status="failed", returncode=rc, stderr_tail=(stderr + stdout)[-3000:])
            return record
        record["status"] = "ok"
        record["report"] = report
        rt = report.get("openmp_runtime") or report.get("runtime")
        if rt is not None:
            record["openmp_runtime"] = rt
        if cell.kind != "build":
            record["opencl"] = {k: report.get(k) for k in ("renderer", "platform", "platform_version", "device",
                                                            "device_type", "device_version", "driver",
                                                            "compute_units")}
        if keep and os.path.exists(image_out):
            rel = image_relpath(cell)
            copy_file_atomic(image_out, os.path.join(machine_dir, rel))
            record["image"] = rel
            report["image"] = rel
    return record


# ---------------------------------------------------------------- configuration

def configure(args) -> tuple[SweepConfig, list[scenelib.Scene], list[tuple[str, str]]]:
    scale = args.scale
    preset = PRESETS[scale]
    ncpu = machinelib.cpu_count()
    known = registry.names()
    variants = args.variants or known
    unknown = [v for v in variants if v not in known]
    if unknown:
        raise SystemExit(f"sweep.py: unknown variants {unknown}; known: {known}")
    compilers = args.compilers or COMPILERS
    threads = parse_threads(args.threads) if args.threads else list(preset.threads or thread_ladder(ncpu))
    catalog = scenelib.catalog(args.manifest)
    scenes, skipped = scenelib.resolve(args.scenes or list(preset.scenes), catalog)

    def sub_scenes(want):
        if args.render_scenes:
            chosen, more = scenelib.resolve(args.render_scenes, catalog)
            skipped.extend(more)
            return chosen
        if want is None:
            return scenes
        chosen = [s for s in scenes if s.name in want]
        return chosen or scenes[:1]

    def override(value, default):
        return default if value is None else value

    render = convergence = None
    render_scenes, convergence_scenes = [], []
    if not args.no_render:
        r = preset.render
        render = dataclasses.replace(
            r, compilers=tuple(c for c in (args.render_compilers or r.compilers) if c in compilers) or tuple(compilers[:1]),
            runs=override(args.render_runs, r.runs), size=override(args.render_size, r.size),
            spp=override(args.render_spp, r.spp), reps=override(args.render_reps, r.reps))
        pixels(render.size)  # reject a bad --render-size before anything runs
        render_scenes = sub_scenes(r.scenes)
        if render.runs <= 0:
            render = None
        cv = preset.convergence
        if not args.no_convergence:
            convergence = dataclasses.replace(
                cv, variants=tuple(v for v in cv.variants if v in variants) or tuple(variants[:1]),
                compilers=tuple(c for c in cv.compilers if c in compilers) or tuple(compilers[:1]),
                ref_spp=override(args.ref_spp, cv.ref_spp))
            convergence_scenes = sub_scenes(cv.scenes)
    cfg = SweepConfig(
        scale=scale, build=os.path.abspath(args.build), manifest=os.path.abspath(args.manifest),
        probe=not args.no_probe, device=args.device, compilers=compilers, variants=variants, threads=threads,
        reps=override(args.reps, preset.reps), warmup=override(args.warmup, preset.warmup),
        timeout_factor=override(args.timeout_factor, preset.timeout_factor),
        timeout_min=override(args.timeout_min, preset.timeout_min),
        timeout_max=override(args.timeout_max, preset.timeout_max),
        build_sweep=not args.no_build_sweep, render=render, render_scenes=render_scenes,
        convergence=convergence, convergence_scenes=convergence_scenes)
    return cfg, scenes, skipped


def parse_args(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--scale", choices=sorted(PRESETS), default=os.environ.get("SCALE") or "default")
    ap.add_argument("--results", default=os.path.join(ROOT, "results"), help="results root (default: results/)")
    ap.add_argument("--machine", help="folder name under the results root (default: $SBVH_MACHINE, else a "
                                      "slug of the CPU model and CPU count)")
    ap.add_argument("--build", default=os.path.join(ROOT, "build"))
    ap.add_argument("--manifest", default=str(paths.MANIFEST))
    ap.add_argument("--scenes", nargs="+", metavar="NAME|FILE")
    ap.add_argument("--compilers", nargs="+", choices=COMPILERS)
    ap.add_argument("--variants", nargs="+", metavar="VARIANT")
    ap.add_argument("--threads", nargs="+", metavar="N|A-B", help="thread counts (default: 1..nproc, sparser above 8)")
    ap.add_argument("--reps", type=int, help="timed builds per build cell")
    ap.add_argument("--warmup", type=int, help="untimed builds first, in the same process")
    ap.add_argument("--no-build-sweep", action="store_true", help="renders only")
    ap.add_argument("--no-render", action="store_true", help="no render or convergence cells")
    ap.add_argument("--no-convergence", action="store_true")
    ap.add_argument("--render-scenes", nargs="+", metavar="NAME|FILE")
    ap.add_argument("--render-runs", type=int, help="fresh builds rendered per variant")
    ap.add_argument("--render-size", help="WxH")
    ap.add_argument("--render-spp", type=int)
    ap.add_argument("--render-reps", type=int)
    ap.add_argument("--render-compilers", nargs="+", choices=COMPILERS)
    ap.add_argument("--ref-spp", type=int, help="samples per pixel of the convergence reference")
    ap.add_argument("--device", type=int, help="OpenCL device index passed to sbvh render")
    ap.add_argument("--timeout-factor", type=float, help="a cell may take this many times its NoOpenMP cell")
    ap.add_argument("--timeout-min", type=float, help="seconds, lower bound of a cell's time-out")
    ap.add_argument("--timeout-max", type=float, help="seconds, upper bound (and the time-out without a baseline)")
    ap.add_argument("--max-cells", type=int, help="stop after running this many cells (resume later)")
    ap.add_argument("--time-budget", type=float, help="start no cell after this many seconds (resume later)")
    ap.add_argument("--force", action="store_true", help="rerun finished cells too")
    ap.add_argument("--retry-timeouts", action="store_true", help="rerun cells that timed out")
    ap.add_argument("--list", action="store_true", help="list the cells and their state; run nothing")
    ap.add_argument("--dry-run", action="store_true", help="print what would run and an estimate; run nothing")
    ap.add_argument("--no-progress", action="store_true", help="no progress bar (one line per cell)")
    ap.add_argument("--no-probe", action="store_true", help="skip the 0.25 s idle-CPU probe before each cell")
    return ap.parse_args(argv)


class Progress:
    """tqdm over the estimated seconds of the pending cells, so that its rate and time left
    follow the real cost of the cells rather than their number."""

    def __init__(self, total_s, ncells, enabled):
        self.bar = None
        self.ncells = ncells
        self.done = 0
        if enabled:
            try:
                from tqdm import tqdm
            except ImportError:
                print("note: tqdm is not installed (pip install -r scripts/requirements.txt): no progress bar",
                      file=sys.stderr)
            else:
                self.bar = tqdm(total=max(total_s, 1e-3), unit="s", unit_scale=False, dynamic_ncols=True,
                                bar_format="{desc} {percentage:3.0f}%|{bar}| [{elapsed}<{remaining}]{postfix}",
                                file=sys.stderr, mininterval=0.5 if sys.stderr.isatty() else 30)
                self.bar.set_description_str(f"0/{ncells} cells")

    def write(self, msg):
        if self.bar is not None:
            self.bar.write(msg, file=sys.stderr)
        else:
            print(msg, file=sys.stderr, flush=True)

    def step(self, est_s, label, remaining_total=None):
        self.done += 1
        if self.bar is not None:
            if remaining_total is not None:
                self.bar.total = max(self.bar.n + est_s + remaining_total, 1e-3)
            self.bar.set_description_str(f"{self.done}/{self.ncells} cells", refresh=False)
            self.bar.set_postfix_str(f"last {label}", refresh=False)
            self.bar.update(est_s)
        else:
            print(f"[{self.done}/{self.ncells}] {label}", file=sys.stderr, flush=True)

    def close(self):
        if self.bar is not None:
            self.bar.close()


def main(argv=None):
    args = parse_args(argv)
    cfg, scenes, skipped = configure(args)
    for name, why in skipped:
        print(f"skip scene {name}: {why}", file=sys.stderr)
    if not scenes:
        print("sweep.py: no scene to sweep" + (" (paper scale: run `make fetch-scenes` first)"
                                               if args.scale == "paper" else ""), file=sys.stderr)
        return 2
    meta = machinelib.collect(cfg.build, cfg.compilers, args.machine)
    machine_dir = os.path.join(os.path.abspath(args.results), meta["name"])
    cells = make_cells(cfg, scenes)
    baselines = baselines_from_results(machine_dir, scenes, cfg.compilers)

    states = [cell_state(machine_dir, c, args) for c in cells]
    pending = [c for c, (st, _) in zip(cells, states) if st == "pending"]
    ndone = sum(1 for st, _ in states if st == "done")
    nto = sum(1 for st, _ in states if st == "timed_out")
    est = {c.key: est_cell_s(cfg, c, baselines) for c in pending}
    header = (f"sweep scale={cfg.scale} machine={meta['name']} ({meta['cpu_model']}, "
              f"{meta['cpu']['usable_cpus']} CPUs) -> {machine_dir}\n"
              f"  scenes {', '.join(s.name for s in scenes)}; compilers {' '.join(cfg.compilers)}; "
              f"threads {' '.join(map(str, cfg.threads))}; {cfg.warmup} warm-up + {cfg.reps} reps\n"
              f"  {len(cells)} cells: {ndone} done, {nto} timed out earlier (kept), {len(pending)} to run; "
              f"estimate {sum(est.values()) / 60:.1f} min (at this machine's speed, 9 us/triangle/build)")
    print(header, file=sys.stderr)
    if args.list or args.dry_run:
        for c, (st, why) in zip(cells, states):
            extra = f" ({why})" if why and isinstance(why, str) else ""
            e = f"  ~{est[c.key]:.1f} s" if c.key in est else ""
            print(f"{st:9s} {c.key}{extra}{e}")
        return 0
    ncpu = meta["cpu"]["usable_cpus"] or 1
    load1 = machinelib.load_average()
    if load1 is not None and load1 > 0.5 * ncpu:
        print(f"warning: 1-minute load average {load1:.2f} is above half of the {ncpu} CPUs: another program "
              f"may be running, and timings taken now may be disturbed", file=sys.stderr)
    os.makedirs(machine_dir, exist_ok=True)
    write_json_atomic(os.path.join(machine_dir, "machine.json"), meta)

    progress = Progress(sum(est.values()), len(pending), not args.no_progress)
    start = time.monotonic()
    ran = failed = timed_out = 0
    stopped = None
    try:
        for i, cell in enumerate(pending):
            if args.max_cells is not None and ran >= args.max_cells:
                stopped = f"--max-cells {args.max_cells}"
                break
            if args.time_budget is not None and time.monotonic() - start > args.time_budget:
                stopped = f"--time-budget {args.time_budget:g} s"
                break
            record = run_cell(cfg, cell, meta, machine_dir, baselines, progress.write)
            write_json_atomic(cell_path(machine_dir, cell), record)
            ran += 1
            st = record["status"]
            label = f"{cell.key} {st}"
            if st == "ok" and cell.kind == "build" and cell.variant == registry.BASE_VARIANT:
                baselines[(cell.scene.name, cell.compiler)] = record["report"]["build_ms_median"] / 1000.0
            if st == "timed_out":
                timed_out += 1
                done_ms = ", ".join(f"{x:.0f} ms" for x in record["partial_build_ms"]) or "none"
                progress.write(f"timed out after {record['timeout_s']:g} s: {cell.key} (completed builds: {done_ms})")
            elif st == "failed":
                failed += 1
                progress.write(f"FAILED {cell.key}: {(record.get('error') or record.get('stderr_tail', '')).strip()[-400:]}")
            rest = pending[i + 1:]
            remaining = sum(est_cell_s(cfg, c, baselines) for c in rest)
            progress.step(est[cell.key], label, remaining)
    except KeyboardInterrupt:
        progress.close()
        print(f"\ninterrupted: {ran} cells finished in this run are stored; run the same command again to resume",
              file=sys.stderr)
        return 130
    progress.close()
    elapsed = time.monotonic() - start
    left = len(pending) - ran
    print(f"ran {ran} cells in {elapsed / 60:.1f} min ({timed_out} timed out, {failed} failed); "
          f"{ndone} were already done", file=sys.stderr)
    if stopped:
        print(f"stopped by {stopped} with {left} cells left: run the same command again to resume", file=sys.stderr)
    print(f"results in {machine_dir}", file=sys.stderr)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
