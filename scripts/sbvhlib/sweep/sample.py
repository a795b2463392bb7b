"""Running one sample: its command, its time-out, the process, and what of it the record keeps."""
from __future__ import annotations

import datetime
import os
import tempfile

from .. import machine as machinelib
from .. import paired, paths, probe, registry, runner
from .. import scenes as scenelib
from ..disturbance import rep_disturbance
from ..files import copy_file_atomic, read_json, sha256_now
from ..presets import RenderPreset, pixels
from ..stats import median
from .cells import BASE, EMBREE, PROGRESS_RE, RENDER_KINDS, ROOT, Cell, SweepConfig, cell_key
from .records import precision_of, sample_value, valid_values


def base_ms(records: dict, group: tuple[str, str]) -> float | None:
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


def camera_args(scene: scenelib.Scene, manifest: str) -> list[str]:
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


def sample_command(cfg: SweepConfig, cell: Cell, exe: str, json_out: str, image_out: str | None) -> list[str]:
    sc = str(cell.scene.path)
    # A tuned spec "V@VALUE" runs V's binary with its Tunable's option set to VALUE.
    tuned = [] if cell.variant == EMBREE else registry.spec_args(cell.variant, registry.by_name())
    if cell.kind in ("build", "noise"):
        verify = ["--verify"] if cell.spec.get("verify") else []  # cell_spec decides
        return [exe, "build", sc, "--threads", str(cell.threads), "--warmup", str(cfg.warmup),
                "--reps", str(cfg.reps), "--json", json_out, *verify, *tuned]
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


def render_env(cell: Cell) -> dict[str, str] | None:
    """A render's OpenCL environment: PoCL's CPU device gets a fixed number of threads, this
    machine's usable CPUs (PoCL 3 reads POCL_MAX_PTHREAD_COUNT, PoCL 4 and later
    POCL_CPU_MAX_CU_COUNT), so that its kernel times do not depend on what its own default
    makes of the machine. Other drivers ignore both. None for other cells."""
    if cell.kind not in RENDER_KINDS + ("convergence",):
        return None
    n = str(machinelib.cpu_count())
    return dict(os.environ, POCL_MAX_PTHREAD_COUNT=n, POCL_CPU_MAX_CU_COUNT=n)


def run_sample(cfg: SweepConfig, cell: Cell, record: dict, pdir: str, round_index: int, position: int,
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
            env = render_env(cell)
            if env is not None:
                sample["pocl_threads"] = int(env["POCL_CPU_MAX_CU_COUNT"])
            done = runner.run(cmd, timeout=timeout, cwd=ROOT, env=env)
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
    elif record["status"] == "timed_out":  # a finished sample after a time-out: the cell stays timed out
        record["report"] = sample["report"]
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
