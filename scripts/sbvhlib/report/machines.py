"""The report's section on each machine: what it is, its probe, its noise and its controls."""
from __future__ import annotations

import os
from pathlib import Path
from typing import TYPE_CHECKING

from .. import host_speed, stats
from .. import results as resultslib
from ..markdown import table
from .rules import BASE, GAIN_MARGIN, SUPERLINEAR, fmt_ratio

if TYPE_CHECKING:
    from .controls import Context


def plausibility(mr: resultslib.MachineResults, floor: float) -> list[list[str]]:
    rows = []
    for (scene, c, v, t), cell in mr.builds.items():
        b = mr.build_ms(scene, c, v, t)
        base = mr.build_ms(scene, c, BASE, 1)
        if not b or not base or v == BASE:
            continue
        r, ci = stats.ratio(base, b)
        if t > 1 and ci[0] > SUPERLINEAR * t:
            rows.append([f"{scene} {c} {v}, {t} thr.", f"speedup {fmt_ratio(r, ci)} above {SUPERLINEAR:g} x {t} threads"])
        if t == 1 and ci[0] > 1 + max(floor, GAIN_MARGIN):
            rows.append([f"{scene} {c} {v}, 1 thr.", f"faster than {BASE} at 1 thread: {fmt_ratio(r, ci)}"])
    return rows


def probe_lines(cells: list[dict]) -> list[str]:
    """The host-speed probe (sbvhlib/probe.py) over a result set: its spread, and how closely
    the samples' times follow it (Spearman's rho of each valid sample's mean probe against its
    value divided by its cell's median, pooled over the cells). Nothing when no sample has one."""
    pairs, probes = [], []
    for c in cells:
        valid = [s for s in resultslib.valid_samples(c) if s.get("probe_ms")]
        probes += [p for s in valid for p in s["probe_ms"]]
        if len(valid) < 3:
            continue
        mid = stats.median([s["value"] for s in valid])
        pairs += [(sum(s["probe_ms"]) / len(s["probe_ms"]), s["value"] / mid) for s in valid]
    if not probes:
        return []
    import numpy as np
    p5, p50, p95 = (float(np.percentile(probes, q)) for q in (5, 50, 95))
    line = (f"- host probe (`sbvhlib/probe.py`, a fixed loop timed before and after every sample): median "
            f"{p50:.1f} ms, 5-95% {p5:.1f}-{p95:.1f} ms ({100 * (p95 / p50 - 1):+.0f}% at the 95th percentile)")
    if len(pairs) >= 10:
        from scipy.stats import spearmanr
        rho, p = spearmanr([a for a, _ in pairs], [b for _, b in pairs])
        line += (f"; the samples' times follow it with Spearman's rho {rho:.2f} (p = {p:.2g}, {len(pairs)} samples, "
                 f"each over its cell's median)")
    return [line + ". It is recorded, not used to leave samples out."]


def machine_section(mr: resultslib.MachineResults, ctx: Context) -> list[str]:
    m = mr.meta
    cpu = m.get("cpu", {})
    lines = [f"### {mr.name} (preset `{mr.preset}`)", ""]
    mem = m.get("memory_bytes")
    lines.append(f"- CPU: {m.get('cpu_model', '?')}; {cpu.get('physical_cores', '?')} cores, "
                 f"{cpu.get('logical_cpus', '?')} hardware threads, {cpu.get('usable_cpus', '?')} usable"
                 + (f"; hypervisor {cpu['hypervisor']}" if cpu.get("hypervisor") else ""))
    lines.append(f"- memory: {mem / 2**30:.1f} GiB" if mem else "- memory: unknown")
    osd = m.get("os", {})
    lines.append(f"- OS: {osd.get('name', '?')}, kernel {osd.get('kernel', '?')} ({osd.get('arch', '?')})")
    for c, info in sorted((m.get("compilers") or {}).items()):
        lines.append(f"- {c}: {info.get('cxx_version') or info.get('sbvh_version') or '?'}")
    runtimes = {}
    for cell in mr.cells:
        rt = cell.get("openmp_runtime")
        if rt and rt.get("name") not in (None, "none"):
            runtimes.setdefault(cell["compiler"], rt)
    for c, rt in sorted(runtimes.items()):
        lines.append(f"- OpenMP ({c}): {rt.get('name')} `{rt.get('library')}`, OpenMP {rt.get('openmp_version')}, "
                     f"max_active_levels {rt.get('max_active_levels')}, proc_bind {rt.get('proc_bind')}, "
                     f"wait_policy {rt.get('wait_policy')}")
    ocl = next((c.get("opencl") for c in mr.cells if c.get("opencl")), None)
    if ocl:
        lines.append(f"- OpenCL: {ocl.get('platform')} / {ocl.get('device')} ({ocl.get('device_type')}), driver "
                     f"{ocl.get('driver')}")
    commits = sorted({(c.get("git") or {}).get("commit") or "?" for c in mr.cells})
    dirty = any((c.get("git") or {}).get("dirty") for c in mr.cells)
    lines.append(f"- project commit(s): {', '.join(x[:12] for x in commits)}" + (" (with uncommitted changes)" if dirty else ""))
    samples = list(mr.samples())
    starts = sorted(s.get("started", "") for _, s in samples if s.get("started"))
    if starts:
        lines.append(f"- measured: {starts[0]} to {starts[-1]}, {len((mr.rounds or {}).get('rounds', []))} rounds "
                     f"(order seed {(mr.rounds or {}).get('seed')}); stopped because {(mr.rounds or {}).get('stopped')}")
    dist = sum(1 for _, s in samples if s.get("disturbed"))
    retries = sum(1 for _, s in samples if s.get("retry_of") is not None)
    th = m.get("disturbance_thresholds") or {}
    lines.append(f"- samples: {len(samples)} processes; {dist} disturbed (a timed rep with steal above "
                 f"{100 * th.get('steal', 0):g}% or other processes' CPU above {100 * th.get('foreign', 0):g}% of its wall "
                 f"time, or off the CPU above {100 * th.get('off_cpu', 0):g}% at 1 thread), {retries} of them measured "
                 f"again; statistics use the undisturbed samples")
    lines += probe_lines(mr.cells)
    lines += host_speed.report_lines(mr)
    to = [c["key"] for c in mr.cells if c.get("status") == "timed_out"]
    if to:
        lines.append(f"- timed out (lower bounds only): {', '.join('`' + k + '`' for k in to)}")
    fl = [c["key"] for c in mr.cells if c.get("status") == "failed"]
    if fl:
        lines.append(f"- failed: {', '.join('`' + k + '`' for k in fl[:20])}{' ...' if len(fl) > 20 else ''}")
    lines.append("- scenes: " + ", ".join(f"{s} ({mr.triangles(s) or 0:,} triangles)" for s in mr.scenes()))
    lines.append("")
    lines += measure_noise_lines(ctx) + [""]
    # precision reached per build cell
    rows, reached, total = [], 0, 0
    for (scene, c, v, t), cell in sorted(mr.builds.items()):
        p = cell.get("precision") or {}
        vals = mr.build_ms(scene, c, v, t)
        if not vals:
            continue
        total += 1
        reached += bool(p.get("reached"))
        lo, hi = stats.median_ci(vals)
        hw = p.get("relative_half_width")
        rows.append([f"{scene} {c} {v} {t}", len(vals), f"{stats.median(vals):.0f}",
                     "n/a" if lo != lo else f"[{lo:.0f}, {hi:.0f}]", "n/a" if hw is None else f"+/-{100 * hw:.1f}%",
                     p.get("disturbed_samples", 0)])
    lines += [f"Precision reached: {reached} of {total} build cells within their target "
              f"(95% interval of the median within +/-{100 * ((mr.cells[0].get('precision') or {}).get('target') or 0.03):g}%).",
              "", "<details><summary>Every build cell</summary>", ""]
    lines += table(["cell", "samples", "median ms", "95% interval", "precision", "disturbed"], rows)
    lines += ["", "</details>", ""]
    flags = plausibility(mr, ctx.floor)
    if flags:
        lines += ["Implausible results (flagged, not removed):", ""] + table(["cell", "why"], flags) + [""]
    return lines


def measure_noise_lines(ctx: Context) -> list[str]:
    return [f"- noise floor: {ctx.floor_text}"]


def figure_links(results_root: str | Path, out_path: str | Path) -> list[str]:
    fig_dir = os.path.join(results_root, "figures")
    if not os.path.isdir(fig_dir):
        return ["(no figures yet: run `make figures`)", ""]
    rel = os.path.relpath(fig_dir, os.path.dirname(os.path.abspath(out_path)))
    names = sorted(f for f in os.listdir(fig_dir) if f.endswith(".png") or f == "speedup.md")
    return [f"- [{f}]({rel}/{f})" for f in names] + [""]
