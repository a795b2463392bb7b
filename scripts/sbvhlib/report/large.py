"""REPORT.md's section on the large preset: the paper's largest scene size (12.8 million
triangles) built, verified and rendered on each machine that ran it, with what each build held
in memory and how much of the reference pool's slack it used. One sample a cell: these are
what happened, not timings to compare."""
from __future__ import annotations

from pathlib import Path

from .. import results as resultslib
from .. import stats
from ..markdown import table

GIB = 1024.0 ** 3
BUILD_HEADER = ["variant", "compiler", "threads", "n", "build s", "verify", "references", "slack used", "fallbacks",
                "peak GiB", "bound GiB", "limit GiB", "tree hash"]
RENDER_HEADER = ["variant", "compiler", "threads", "n", "build s", "render", "kernel ms", "device", "peak GiB"]


def _gib(value) -> str:
    return "-" if value is None else f"{value / GIB:.2f}"


def _build_row(cell: dict, samples: list[dict]) -> list:
    rep = samples[-1]["report"]
    mem = rep.get("memory") or {}
    verify = rep.get("verify") or {}
    return [cell["variant"], cell["compiler"], cell["threads"], len(samples),
            f"{stats.median([s['value'] for s in samples]) / 1000:.1f}",
            (("ok" if verify.get("ok") else "FAILED") + f" ({verify.get('rays_checked', 0)} rays, "
             f"{verify.get('points_checked', 0) / 1e6:.0f}M points)") if verify else "-",
            f"{rep.get('references', 0):,} (+{rep.get('duplication_percent', 0):.1f}%)",
            f"{rep.get('slack_used_percent', 0):.1f}%", rep.get("slack_fallbacks", "-"),
            _gib(mem.get("peak_resident_bytes")), _gib(mem.get("build_bytes_bound")), _gib(mem.get("limit_bytes")),
            rep.get("tree_hash", "-")]


def _render_row(cell: dict, samples: list[dict]) -> list:
    rep = samples[-1]["report"]
    mem = rep.get("memory") or {}
    return [cell["variant"], cell["compiler"], cell["threads"], len(samples), f"{rep.get('build_ms', 0) / 1000:.1f}",
            f"{rep.get('width')}x{rep.get('height')}, {rep.get('spp')} spp", f"{rep.get('kernel_ms_median', 0):.0f}",
            rep.get("device", "-"), _gib(mem.get("peak_resident_bytes"))]


def section(results_root: str | Path) -> list[str]:
    sets = {k: v for k, v in resultslib.load(results_root, "large").items() if v.cells}
    if not sets:
        return []
    lines = ["The paper's largest scene size, 12.8 million triangles (Powerplant has 12,759,246), as the generated "
             "interior-12.8m: `make large` (sweep preset `large`, results/<machine>/large/). Each build sample also "
             "verifies its tree (`sbvh build --verify`, after the clock; its rays against brute force are capped by the "
             "triangle count, its points are not). One sample a cell: a demonstration with its "
             "times, not a comparison. *Peak* is the process's peak resident memory (the scene, the builder's arrays "
             "and the tree; for a render also the renderer's); *bound* is what the memory check reserves for the "
             "build beyond the soup (core/build.h build_memory_bytes); *limit* is the memory available when the "
             "process started (MemAvailable). *Slack used* is the share of the pool's room for duplicates "
             "(--slack 0.5: half the triangle count) that spatial splits took; *fallbacks* are nodes that wanted a "
             "spatial split and found no room left.", ""]
    for name, mr in sets.items():
        builds, renders = [], []
        for cell in sorted(mr.cells, key=lambda c: (c["kind"], c["compiler"], c["variant"], c["threads"])):
            samples = resultslib.valid_samples(cell)
            if not samples:
                row = [cell["variant"], cell["compiler"], cell["threads"], 0, cell.get("status", "no sample")]
                header = BUILD_HEADER if cell["kind"] == "build" else RENDER_HEADER
                (builds if cell["kind"] == "build" else renders).append(row + ["-"] * (len(header) - len(row)))
                continue
            if cell["kind"] == "build":
                builds.append(_build_row(cell, samples))
            elif cell["kind"] == "render":
                renders.append(_render_row(cell, samples))
        commits = sorted({str((c.get("git") or {}).get("commit") or "?")[:12] +
                          ("+dirty" if (c.get("git") or {}).get("dirty") else "") for c in mr.cells})
        lines += [f"### {mr.label()}, measured at {', '.join(commits)}", ""]
        if builds:
            lines += table(BUILD_HEADER, builds) + [""]
        if renders:
            lines += table(RENDER_HEADER, renders) + [""]
    return lines
