"""The paper's figures and the project's own, drawn from stored results alone (no build, no
run): scripts/figures.py is the command, and its docstring lists every figure and how a cell's
point, interval and time-out are drawn."""
import csv
import io
import math
import os
import textwrap
from collections.abc import Sequence

import matplotlib

from . import beyond, presets, registry, stats
from . import model as modellib
from . import results as resultslib
from .files import temporary_path_for, write_text_atomic

matplotlib.use("Agg")
import matplotlib.image as mpimg
import matplotlib.pyplot as plt
import matplotlib.ticker
import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

# Each variant's colour follows its place in the registry (black for the base), and its line
# style its group: dashed for the axis-only variants, dotted for those beyond the paper.
PALETTE = ["#1f77b4", "#d62728", "#ff7f0e", "#9467bd", "#2ca02c", "#8c564b", "#e377c2", "#bcbd22", "#17becf",
           "#aec7e8", "#ff9896", "#98df8a", "#393b79", "#637939", "#843c39", "#7b4173"]
GROUP_STYLES = {"axis-only": "--", "future": ":"}
_VARIANTS = registry.load()
COLORS = {v.name: ("#000000" if v.is_base else PALETTE[(i - 1) % len(PALETTE)]) for i, v in enumerate(_VARIANTS)}
STYLES = {v.name: GROUP_STYLES[v.group] for v in _VARIANTS if v.group in GROUP_STYLES}
MARKERS = {"gcc": "o", "clang": "s"}
EMBREE_STYLE = {"marker": "*", "color": "#ffbf00", "label": "Embree rtcBuildBVH, high quality (not a variant)"}


def color(v: str) -> str:
    return COLORS.get(v, "#7f7f7f")


def save(fig: Figure, out_dir: str, name: str, written: list[str]) -> None:
    os.makedirs(out_dir, exist_ok=True)
    for ext in ("png", "svg"):
        path = os.path.join(out_dir, f"{name}.{ext}")
        tmp = temporary_path_for(path)
        try:
            fig.savefig(tmp, dpi=130, bbox_inches="tight", format=ext)
            os.replace(tmp, path)
        finally:
            tmp.unlink(missing_ok=True)
        written.append(path)
    plt.close(fig)


def plain_number(v: float) -> str:
    """A tick's label as a reader writes the number: 1, 2, 0.5, 1500; never 6x10^0."""
    if v == int(v) and abs(v) < 1e9:
        return str(int(v))
    return np.format_float_positional(v, precision=3, unique=True, trim="-")


def log_axis(ax: Axes, which: str = "y", base: float = 10) -> None:
    """A log scale on `which` ("x", "y") with plain tick labels; the minor ticks (2, 3, ...
    times a power) are labelled too where the axis spans a decade or less, their 2s and 5s
    where it spans two, none beyond (they would overlap)."""
    (ax.set_xscale if which == "x" else ax.set_yscale)("log", base=base)
    axis = ax.xaxis if which == "x" else ax.yaxis
    lo, hi = ax.get_xlim() if which == "x" else ax.get_ylim()
    decades = math.log(hi / lo, base) if lo > 0 and hi > lo else math.inf
    plain = matplotlib.ticker.FuncFormatter(lambda v, _: plain_number(v))
    axis.set_major_formatter(plain)
    if base != 10 or decades > 2:
        axis.set_minor_formatter(matplotlib.ticker.NullFormatter())
        return
    keep = None if decades <= 1 else (2, 5)

    def minor(v, _):
        mantissa = round(v / 10 ** math.floor(math.log10(v) + 1e-9), 6)
        return plain_number(v) if keep is None or mantissa in keep else ""
    axis.set_minor_formatter(matplotlib.ticker.FuncFormatter(minor))


def missing_note(panels: dict, preset_name: str | None) -> dict:
    """{panel: a note} for each panel (scene) that lacks (variant, threads) points the other
    panels have: which, and why where the preset says (its large scenes run the OpenMP variants
    at their parallel thread counts only)."""
    every = set().union(*panels.values()) if panels else set()
    notes = {}
    preset = presets.PRESETS.get(preset_name or "")
    for panel, have in panels.items():
        lack = sorted(every - have, key=lambda x: (x[1], x[0]))
        if not lack:
            continue
        counts = sorted({t for _, t in lack})
        if counts == [1] and preset and preset.parallel_only_from:
            notes[panel] = (f"no 1-thread points of the OpenMP variants: preset {preset_name} runs them at their "
                            f"parallel thread counts only on scenes of {preset.parallel_only_from:,} triangles or more")
        else:
            shown = ", ".join(f"{v} at {t}" for v, t in lack[:4]) + (" ..." if len(lack) > 4 else "")
            notes[panel] = f"not measured on this scene: {shown}"
    return notes


def grid(n: int, max_cols: int = 3) -> tuple[int, int]:
    cols = min(n, max_cols)
    rows = (n + cols - 1) // cols
    return rows, cols


def scene_title(mr: resultslib.MachineResults, scene: str) -> str:
    tri = mr.triangles(scene)
    return f"{scene} ({tri:,} triangles)" if tri else scene


def timed_out_value(cell: dict) -> float | None:
    """What a timed-out cell's build took at least (ms)."""
    part = cell.get("partial_build_ms") or []
    if part:
        return max(float(np.median(part)), cell.get("build_ms_mean_lower_bound") or 0)
    return cell.get("build_ms_mean_lower_bound")


def interval(values: Sequence[float]) -> tuple[float, float, float, bool]:
    """(median, low, high, exact): the 95% order-statistic interval, or the range when there
    are too few samples for it (exact False)."""
    m = stats.median(values)
    lo, hi = stats.median_ci(values)
    if lo == lo:
        return m, lo, hi, True
    return m, min(values), max(values), False


# ---------------------------------------------------------------- figure 5

def fig_renders(mr: resultslib.MachineResults, out_dir: str, written: list[str]) -> None:
    images = []
    for scene in mr.scenes("build") + [s for s in mr.scenes("render") + mr.scenes("convergence")
                                       if s not in mr.scenes("build")]:
        path = None
        for table in (mr.convergence, mr.renders):
            for k, c in sorted(table.items()):
                if k[0] == scene and c.get("image") and os.path.exists(os.path.join(mr.folder, c["image"])):
                    path = os.path.join(mr.folder, c["image"])
                    break
            if path:
                break
        if path and all(p != path for _, p in images):
            images.append((scene, path))
    if not images:
        return
    rows, cols = grid(len(images))
    fig, axes = plt.subplots(rows, cols, figsize=(5.2 * cols, 5.5 * rows), squeeze=False)
    for ax in axes.flat:
        ax.axis("off")
    for ax, (scene, path) in zip(axes.flat, images):
        img = mpimg.imread(path)
        if img.ndim == 3:
            img = img[..., 0]
        # AO is linear in [0, 1]; gamma 2.2 shows the creases of white objects.
        ax.imshow(np.clip(img, 0, 1) ** (1 / 2.2), cmap="gray", vmin=0, vmax=1, interpolation="lanczos")
        ax.set_title(f"{scene_title(mr, scene)}, {img.shape[1]}x{img.shape[0]}", fontsize=10)
    fig.suptitle(f"AO renders of the scenes (cf. paper fig. 5), the convergence references on a grey background, "
                 f"gamma 2.2\nmachine {mr.label()}", fontsize=11)
    save(fig, out_dir, f"fig5_renders_{mr.name}", written)


# ---------------------------------------------------------------- figures 6 and 7

def fig_build_time(mr: resultslib.MachineResults, compiler: str, number: int, out_dir: str, written: list[str]) -> None:
    scenes = [s for s in mr.scenes("build") if any(k[0] == s and k[1] == compiler for k in mr.builds)]
    if not scenes:
        return
    rows, cols = grid(len(scenes), 2)
    fig, axes = plt.subplots(rows, cols, figsize=(6.2 * cols, 4.4 * rows), squeeze=False)
    for ax in axes.flat[len(scenes):]:
        ax.axis("off")
    shown = {}   # scene -> the (variant, threads) points its panel has
    for ax, scene in zip(axes.flat, scenes):
        threads = mr.threads(scene, compiler)
        shown[scene] = {(v, t) for v in mr.variants() if v != "NoOpenMP" for t in threads
                        if mr.build_ms(scene, compiler, v, t) or mr.timed_out(scene, compiler, v, t)}
        base = mr.build_ms(scene, compiler, "NoOpenMP", 1)
        if base:
            m, lo, hi, exact = interval(base)
            ax.axhline(m / 1000, color=color("NoOpenMP"), lw=1.2, ls=":", label="NoOpenMP, 1 thread (median)")
            ax.axhspan(lo / 1000, hi / 1000, color="#000000", alpha=0.10, lw=0,
                       label="NoOpenMP " + ("95% interval" if exact else "range of samples"))
        for v in mr.variants():
            if v == "NoOpenMP":
                continue
            xs, ms, los, his, tx, ty = [], [], [], [], [], []
            for t in threads:
                b = mr.build_ms(scene, compiler, v, t)
                if b:
                    m, lo, hi, _ = interval(b)
                    xs.append(t)
                    ms.append(m / 1000)
                    los.append((m - lo) / 1000)
                    his.append((hi - m) / 1000)
                elif mr.timed_out(scene, compiler, v, t):
                    val = timed_out_value(mr.timed_out(scene, compiler, v, t))
                    if val:
                        tx.append(t)
                        ty.append(val / 1000)
            if xs:
                ax.errorbar(xs, ms, yerr=[los, his], color=color(v), ls=STYLES.get(v, "-"), marker="o", ms=4,
                            capsize=2, lw=1.4, label=v)
            if tx:
                ax.scatter(tx, ty, marker="^", s=60, color=color(v), edgecolors="k", zorder=5,
                           label=f"{v}: timed out (at least)")
        log_axis(ax, "y")  # figures 6 and 7 alike: gcc's ParallelFor spans orders of magnitude
        ax.set_xlabel("threads")
        ax.set_ylabel("build time (s), median and 95% interval")
        ax.set_xticks(threads)
        ax.set_title(scene_title(mr, scene), fontsize=10)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7, ncol=2)
    notes = missing_note(shown, mr.preset)
    for ax, scene in zip(axes.flat, scenes):
        if scene in notes:
            ax.text(0.02, 0.02, textwrap.fill(notes[scene], 75), transform=ax.transAxes, fontsize=6.5, va="bottom",
                    bbox={"facecolor": "white", "alpha": 0.8, "lw": 0})
    fig.suptitle(f"SBVH build time against threads, {compiler} (cf. paper fig. {number})\n"
                 f"machine {mr.label()}", fontsize=11)
    fig.tight_layout()
    save(fig, out_dir, f"fig{number}_build_time_{compiler}_{mr.name}", written)


# ---------------------------------------------------------------- figure 8

def fig_scaling(mr: resultslib.MachineResults, out_dir: str, written: list[str]) -> str | None:
    scenes = [s for s in mr.scenes("build") if len(mr.threads(s)) > 1]
    if not scenes:
        return None
    scene = scenes[0]  # the largest, as the paper's Powerplant
    compilers = [c for c in mr.compilers() if mr.build_ms(scene, c, "NoOpenMP", 1)]
    if not compilers:
        return None
    fig, axes = plt.subplots(1, len(compilers), figsize=(6.2 * len(compilers), 4.6), squeeze=False)
    for ax, c in zip(axes.flat, compilers):
        base = mr.build_ms(scene, c, "NoOpenMP", 1)
        threads = mr.threads(scene, c)
        for v in mr.variants():
            if v == "NoOpenMP":
                continue
            xs, ys, lo, hi, tx, ty = [], [], [], [], [], []
            for t in threads:
                b = mr.build_ms(scene, c, v, t)
                if b:
                    r, (low, high) = stats.ratio(base, b)
                    xs.append(t)
                    ys.append(r)
                    lo.append(r - low)
                    hi.append(0 if math.isinf(high) else high - r)
                elif mr.timed_out(scene, c, v, t) and timed_out_value(mr.timed_out(scene, c, v, t)):
                    tx.append(t)
                    ty.append(stats.median(base) / timed_out_value(mr.timed_out(scene, c, v, t)))
            if xs:
                ax.errorbar(xs, ys, yerr=[lo, hi], color=color(v), ls=STYLES.get(v, "-"), marker="o", ms=3,
                            capsize=2, lw=1.3, label=v)
            if tx:
                ax.scatter(tx, ty, marker="v", s=50, color=color(v), edgecolors="k", zorder=5,
                           label=f"{v}: timed out (at most)")
        tmax = max(threads)
        ax.plot([1, tmax], [1, tmax], color="#bbbbbb", lw=1, ls="-.", label="linear")
        ax.axhline(1, color="k", lw=0.8, ls=":")
        ax.set_xlabel("threads")
        ax.set_ylabel("speedup over NoOpenMP, 1 thread (x)")
        ax.set_ylim(bottom=0)
        ax.set_xticks(threads if len(threads) <= 12 else [t for t in threads if t in (1, 2, 4, 8, 16, 32, 64, 128)])
        ax.set_title(f"{c}", fontsize=10)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7, ncol=2)
    fig.suptitle(f"Scaling, {scene_title(mr, scene)}: Hodges-Lehmann speedup and 95% interval\n"
                 f"machine {mr.label()} (cf. paper fig. 8: Powerplant on a Xeon w7-3465X)", fontsize=11)
    fig.tight_layout()
    save(fig, out_dir, f"fig8_scaling_{mr.name}_{scene}", written)
    return scene


# ---------------------------------------------------------------- the scaling model (predictions)

def fig_model_scaling(p: modellib.Predictions, out_dir: str, written: list[str], max_threads: int = 64) -> str | None:
    """Figure 8 from the model: predicted speedup (lines) with the measured medians (markers) on
    the largest scene predicted, one panel per compiler."""
    if not p.scenes:
        return None
    scene = p.scene_order()[0]
    d = p.scenes[scene]
    compilers = [c for c in ("clang", "gcc") if modellib.base_ms(d, c)]
    if not compilers:
        return None
    fig, axes = plt.subplots(1, len(compilers), figsize=(6.2 * len(compilers), 4.8), squeeze=False)
    for ax, c in zip(axes.flat, compilers):
        base = modellib.base_ms(d, c)["median"]
        for v, e in d["variants"].items():
            ce = e["by_compiler"].get(c)
            if not ce:
                continue
            pts = sorted((int(t), base / ms) for t, ms in ce["predicted_ms"].items() if int(t) <= max_threads)
            ax.plot([t for t, _ in pts], [x for _, x in pts], color=color(v), ls=STYLES.get(v, "-"), lw=1.4,
                    label=f"{v} (predicted)")
            meas = sorted((int(t), m) for t, m in (ce.get("companion") or ce.get("measured") or {}).items())
            if meas:
                ys = [base / m["median"] for _, m in meas]
                ok = lambda x: x == x and 0 < x < math.inf  # noqa: E731 (an interval end that bounds a speedup)
                lo = [y - base / m["ci"][1] if ok(m["ci"][1]) else 0 for y, (_, m) in zip(ys, meas)]
                hi = [base / m["ci"][0] - y if ok(m["ci"][0]) else 0 for y, (_, m) in zip(ys, meas)]
                ax.errorbar([t for t, _ in meas], ys, yerr=[lo, hi], color=color(v), ls="none", marker="o", ms=5,
                            mfc="white", capsize=2)
        top = max([1.0] + [ln.get_ydata().max() for ln in ax.get_lines() if len(ln.get_ydata())])
        ax.plot([1, max_threads], [1, max_threads], color="#bbbbbb", lw=1, ls="-.", label="linear")
        ax.axhline(1, color="k", lw=0.8, ls=":")
        ax.set_xticks([1, 2, 4, 8, 16, 32, 64])
        log_axis(ax, "x", base=2)
        ax.set_ylim(0, 1.25 * top)  # the predicted curves, not the linear line, set the scale
        ax.set_xlabel("threads")
        ax.set_ylabel("speedup over measured NoOpenMP, 1 thread (x)")
        ax.set_title(f"{c}: lines PREDICTED, open markers measured beside the traces (median, 95%)", fontsize=9)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7, ncol=2)
    errs = {c: modellib.validated_error(modellib.checks(p), compilers=(c,)) for c in compilers}
    said = ", ".join(f"{c} {100 * e:.0f}%" for c, e in errs.items() if e is not None)
    fig.suptitle(f"PREDICTION of the scaling model (scripts/predict.py), {scene}, calibrated on "
                 f"{d.get('calibration_scene')}; machine {p.machine}\n"
                 + (f"largest error at the measured thread counts (TaskingOnly/Tasks/Taskloop, other scenes): {said}"
                    if said else "no measurement to validate against")
                 + "; memory and cache effects are not modelled", fontsize=10)
    fig.tight_layout()
    save(fig, out_dir, f"fig8_model_{p.machine}_{scene}", written)
    return scene


def fig_span_by_depth(p: modellib.Predictions, out_dir: str, written: list[str], compiler: str = "clang") -> list[str] | None:
    """The critical path's time by BVH depth, per tasking variant and scene (from the traces)."""
    scenes = [s for s in p.scene_order() if any(len(e.get("span_by_depth_ms") or []) > 1
                                                 for e in p.scenes[s]["variants"].values())]
    if not scenes:
        return None
    rows, cols = grid(len(scenes))
    fig, axes = plt.subplots(rows, cols, figsize=(5.6 * cols, 4.2 * rows), squeeze=False)
    for ax, scene in zip(axes.flat, scenes):
        d = p.scenes[scene]
        for v, e in d["variants"].items():
            depth = e.get("span_by_depth_ms") or []
            if len(depth) > 1:
                ax.plot(range(len(depth)), depth, color=color(v), ls=STYLES.get(v, "-"), marker="o", ms=2.5, lw=1.2,
                        label=f"{v}: span {e['span_ms']:.0f} ms, W/S {e['parallelism']:.1f}")
        log_axis(ax, "y")
        ax.set_xlabel("BVH depth of the task")
        ax.set_ylabel("critical path's time there (ms)")
        ax.set_title(scene, fontsize=10)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7)
    for ax in list(axes.flat)[len(scenes):]:
        ax.set_visible(False)
    fig.suptitle(f"Where the critical path runs, by BVH depth ({compiler} task graphs traced at 1 thread; "
                 f"span excludes the serial set-up); machine {p.machine}", fontsize=10)
    fig.tight_layout()
    save(fig, out_dir, f"span_by_depth_{p.machine}", written)
    return scenes


# ---------------------------------------------------------------- figure 9

def fig_render_time(mr: resultslib.MachineResults, out_dir: str, written: list[str]) -> None:
    panels = [(s, c) for s in mr.scenes("render") for c in mr.render_compilers(s)]
    if not panels:
        return
    rows, cols = grid(len(panels), 2)
    fig, axes = plt.subplots(rows, cols, figsize=(6.5 * cols, 4.6 * rows), squeeze=False)
    for ax in axes.flat[len(panels):]:
        ax.axis("off")
    device = None
    for ax, (scene, c) in zip(axes.flat, panels):
        data, labels, meds, setup = [], [], [], None
        for v in mr.variants():
            groups = mr.render_groups(scene, c, v)
            if not groups:
                continue
            data.append([k for g in groups for k in g])
            labels.append(v)
            meds.append([stats.median(g) for g in groups])
            r = mr.render_cell(scene, c, v)["report"]
            setup = setup or f"{r.get('width')}x{r.get('height')}, {r.get('spp')} spp, {len(groups)} fresh builds"
            device = device or f"{r.get('device')} ({r.get('platform')})"
        if not data:
            ax.axis("off")
            continue
        try:
            ax.boxplot(data, tick_labels=labels, showfliers=True, widths=0.6)
        except TypeError:  # matplotlib < 3.9 (Debian 12 has 3.6)
            ax.boxplot(data, labels=labels, showfliers=True, widths=0.6)
        for i, (per_run, v) in enumerate(zip(meds, labels), 1):
            ax.scatter(np.full(len(per_run), i) + np.linspace(-0.15, 0.15, len(per_run)), per_run, s=14,
                       color=color(v), zorder=3)
        ax.set_ylabel("render kernel time (ms)")
        ax.set_xlabel("variant that built the tree (dots: median of each fresh build)")
        ax.tick_params(axis="x", rotation=35, labelsize=8)
        ax.set_title(f"{scene_title(mr, scene)}, trees by {c}; {setup}", fontsize=9)
        ax.grid(True, axis="y", alpha=0.3)
    fig.suptitle(f"Render time with each variant's tree (cf. paper fig. 9)\nmachine {mr.label()}; "
                 f"OpenCL device {device}", fontsize=11)
    fig.tight_layout()
    save(fig, out_dir, f"fig9_render_time_{mr.name}", written)


# ---------------------------------------------------------------- figure 9b: the cause

def fig_locality(mr: resultslib.MachineResults, out_dir: str, written: list[str], cache: str = "gpu",
                 level: str = "l1") -> None:
    panels = [(s, c) for s in mr.scenes("render") for c in mr.render_compilers(s)
              if any(mr.render_locality(s, c, v) for v in mr.variants())]
    if not panels:
        return
    fig, axes = plt.subplots(2, len(panels), figsize=(5.2 * len(panels), 8.2), squeeze=False)
    for col, (scene, c) in enumerate(panels):
        top, bottom = axes[0][col], axes[1][col]
        variants = [v for v in mr.variants() if mr.render_locality(scene, c, v)]
        base_t = [stats.median(g) for g in mr.render_groups(scene, c, registry.BASE_VARIANT)]
        base_dfs = [stats.median(g) for g in mr.render_groups(scene, c, registry.BASE_VARIANT, relayout=True)]
        for i, v in enumerate(variants):
            for relaid, dx, mark in ((False, -0.12, "o"), (True, 0.12, "x")):
                vals = [resultslib.misses_per_ray(x, cache, level)
                        for x in mr.render_locality(scene, c, v, relayout=relaid)]
                vals = [x for x in vals if x is not None]
                if vals:
                    top.scatter(np.full(len(vals), i + dx) + np.linspace(-0.05, 0.05, len(vals)), vals, s=18,
                                marker=mark, color=color(v), zorder=3)
                ref = base_dfs if relaid else base_t
                groups = mr.render_groups(scene, c, v, relayout=relaid)
                if groups and ref:
                    r = [stats.median(g) / stats.median(ref) for g in groups]
                    bottom.scatter(np.full(len(r), i + dx) + np.linspace(-0.05, 0.05, len(r)), r, s=18, marker=mark,
                                   color=color(v), zorder=3)
        for ax in (top, bottom):
            ax.set_xticks(range(len(variants)))
            ax.set_xticklabels(variants, rotation=35, fontsize=8)
            ax.set_xlabel("variant that built the tree", fontsize=8)
            ax.grid(True, axis="y", alpha=0.3)
        bottom.axhline(1.0, color="grey", lw=0.8)
        top.set_ylabel(f"{cache} {level} misses per ray (cache model)")
        bottom.set_ylabel(f"render time / {registry.BASE_VARIANT}'s (median per fresh build)")
        top.set_title(f"{scene_title(mr, scene)}, trees by {c}", fontsize=9)
    axes[0][0].scatter([], [], marker="o", color="grey", label="builder's node order")
    axes[0][0].scatter([], [], marker="x", color="grey", label="relaid out depth-first")
    axes[0][0].legend(fontsize=8, loc="best")
    fig.suptitle(f"Node order as the cause of render time (beside paper fig. 9): one mark per fresh build\n"
                 f"machine {mr.label()}; misses are exact counts of a cache model, times are measurements",
                 fontsize=10)
    fig.tight_layout()
    save(fig, out_dir, f"fig9b_locality_{mr.name}", written)


# ---------------------------------------------------------------- error against time

def fig_error_vs_time(mr: resultslib.MachineResults, out_dir: str, written: list[str]) -> None:
    series = []
    for k, c in sorted(mr.convergence.items()):
        if c.get("status") != "ok":
            continue
        ladder = c["report"].get("convergence") or []
        if ladder:
            series.append((k, c, ladder))
    if not series:
        return
    fig, ax = plt.subplots(figsize=(7, 5))
    for (scene, comp, v, t), c, ladder in series:
        xs = [s["kernel_ms_median"] for s in ladder]
        ys = [s["rmse"] for s in ladder]
        ax.plot(xs, ys, marker="o", ms=4, label=f"{scene}, {v} ({comp}, {t} thr.)")
        for s in ladder:
            ax.annotate(str(s["spp"]), (s["kernel_ms_median"], s["rmse"]), fontsize=6,
                        textcoords="offset points", xytext=(3, 3))
    r = series[0][1]["report"]
    log_axis(ax, "x")
    log_axis(ax, "y")
    ax.set_xlabel("render kernel time (ms), median")
    ax.set_ylabel(f"AO RMSE against a {r.get('reference', {}).get('spp', '?')}-spp reference")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7)
    ax.set_title(f"AO error against render time (numbers: samples per pixel)\nmachine {mr.label()}; "
                 f"{r.get('width')}x{r.get('height')}, device {r.get('device')}", fontsize=10)
    fig.tight_layout()
    save(fig, out_dir, f"error_vs_time_{mr.name}", written)


# ---------------------------------------------------------------- time to an image

def fig_time_to_image(mr: resultslib.MachineResults, out_dir: str, written: list[str]) -> None:
    """What a user choosing a variant needs: build + render time against AO error. Every
    variant renders the same image (make test checks it), so the error per spp is the
    convergence ladder's; the render time per spp is the ladder's, scaled by each variant's
    measured render-time ratio to the base (render cells), and the build time is the
    variant's median at the machine's most threads (1 for the base)."""
    series = [(k, c) for k, c in sorted(mr.convergence.items()) if (c.get("report") or {}).get("convergence")]
    if not series:
        return
    (scene, rc, _, _), conv = series[0]
    ladder = conv["report"]["convergence"]
    tmax = max(mr.threads(scene) or [1])
    base_render = mr.render_groups(scene, rc, "NoOpenMP")
    fig, ax = plt.subplots(figsize=(7.5, 5.2))
    drawn = 0
    for c in mr.compilers():
        for v in mr.variants():
            t = 1 if v == "NoOpenMP" else tmax
            b = mr.build_ms(scene, c, v, t)
            groups = mr.render_groups(scene, rc, v)
            if not b or not groups or not base_render:
                continue
            factor = stats.median([k for g in groups for k in g]) / stats.median([k for g in base_render for k in g])
            xs = [(stats.median(b) + factor * s["kernel_ms_median"]) / 1000 for s in ladder]
            ax.plot(xs, [s["rmse"] for s in ladder], color=color(v), ls="-" if c == "gcc" else "--",
                    marker=MARKERS.get(c, "x"), ms=3, lw=1.2, label=f"{v} ({c}, {t} thr.)")
            drawn += 1
    if not drawn:
        plt.close(fig)
        return
    for s in ladder:
        ax.annotate(f"{s['spp']} spp", (ax.get_xlim()[0], s["rmse"]), fontsize=6, textcoords="offset points",
                    xytext=(2, 2))
    log_axis(ax, "x")
    log_axis(ax, "y")
    ax.set_xlabel("time to an image (s): build + render")
    ax.set_ylabel(f"AO RMSE against a {conv['report'].get('reference', {}).get('spp', '?')}-spp reference")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=6, ncol=2)
    ax.set_title(f"Time to an image against its error, {scene_title(mr, scene)}\nmachine {mr.label()}; render "
                 f"times from the ladder scaled by each variant's measured render-time ratio", fontsize=9)
    fig.tight_layout()
    save(fig, out_dir, f"time_to_image_{mr.name}", written)


# ---------------------------------------------------------------- SAH against build time

def fig_sah_vs_build(mr: resultslib.MachineResults, out_dir: str, written: list[str]) -> None:
    scenes = mr.scenes("build")
    if not scenes:
        return
    rows, cols = grid(len(scenes), 3)
    fig, axes = plt.subplots(rows, cols, figsize=(5.2 * cols, 4.2 * rows), squeeze=False)
    for ax in axes.flat[len(scenes):]:
        ax.axis("off")
    for ax, scene in zip(axes.flat, scenes):
        tmax = max(mr.threads(scene))
        sahs = []
        sah_here = next((cell["report"]["sah"] for (s, *_), cell in mr.builds.items()
                         if s == scene and cell.get("report")), None)
        for (s, c, v, t), cell in mr.builds.items():
            if s != scene or t not in (1, tmax):
                continue
            b = mr.build_ms(s, c, v, t)
            if b:
                sahs.append(cell["report"]["sah"])
                ax.scatter(stats.median(b) / 1000, cell["report"]["sah"], marker=MARKERS.get(c, "x"), s=36,
                           facecolors=color(v) if t == tmax else "none", edgecolors=color(v), zorder=3)
            elif cell.get("status") == "timed_out" and timed_out_value(cell) and sah_here is not None:
                ax.annotate("", xy=(timed_out_value(cell) / 1000 * 1.6, sah_here),
                            xytext=(timed_out_value(cell) / 1000, sah_here),
                            arrowprops=dict(arrowstyle="->", color=color(v)))
                ax.scatter(timed_out_value(cell) / 1000, sah_here, marker=">", s=40, color=color(v), edgecolors="k",
                           zorder=4)
        embree = []  # the external baseline: its own builder, our SAH formula on its binary tree
        for (s, c, v, t), cell in mr.baseline_builds.items():
            values = [x["value"] for x in resultslib.valid_samples(cell)]
            if s == scene and t in (1, tmax) and values and cell.get("report"):
                embree.append(cell["report"]["sah"])
                ax.scatter(stats.median(values) / 1000, cell["report"]["sah"], marker=EMBREE_STYLE["marker"], s=150,
                           facecolors=EMBREE_STYLE["color"] if t == tmax else "none",
                           edgecolors="k" if t == tmax else EMBREE_STYLE["color"], zorder=5)
        log_axis(ax, "x")
        ax.set_xlabel("build time (s), median; > and arrow: timed out, at least")
        ax.set_ylabel("SAH cost (Ct = Ci = 1)")
        if sahs:
            spread = max(sahs) - min(sahs)
            ax.set_title(f"{scene_title(mr, scene)}\nSAH {min(sahs):.6g} .. {max(sahs):.6g} "
                         f"(spread {spread:.2g})" + (f"; Embree {embree[0]:.6g}" if embree else ""), fontsize=9)
            m = np.mean(sahs)
            lo, hi = m - max(spread, abs(m) * 0.02), m + max(spread, abs(m) * 0.02)
            pad = 0.02 * abs(m)
            ax.set_ylim(min([lo] + [e - pad for e in embree]), max([hi] + [e + pad for e in embree]))
        ax.grid(True, alpha=0.3)
    handles = [plt.Line2D([], [], ls="", marker="o", color=color(v), label=v) for v in mr.variants()]
    handles += [plt.Line2D([], [], ls="", marker=MARKERS[c], color="k", mfc="none", label=c) for c in mr.compilers()
                if c in MARKERS]
    if mr.baseline_builds:
        handles.append(plt.Line2D([], [], ls="", marker=EMBREE_STYLE["marker"], ms=11, mfc=EMBREE_STYLE["color"],
                                  mec="k", label=EMBREE_STYLE["label"]))
    handles += [plt.Line2D([], [], ls="", marker="o", color="gray", label="filled: most threads, hollow: 1 thread")]
    fig.legend(handles=handles, loc="lower center", ncol=6, fontsize=7, bbox_to_anchor=(0.5, -0.02))
    fig.suptitle(f"Tree quality against build time: SAH cost of every variant x compiler\nmachine {mr.label()}",
                 fontsize=11)
    fig.tight_layout(rect=(0, 0.05, 1, 1))
    save(fig, out_dir, f"sah_vs_build_{mr.name}", written)


# ---------------------------------------------------------------- speedup table

def speedup_rows(machines: dict[str, resultslib.MachineResults]) -> list[dict]:
    rows = []
    for mr in machines.values():
        for scene in mr.scenes("build"):
            for c in mr.compilers():
                base = mr.build_ms(scene, c, "NoOpenMP", 1)
                for v in mr.variants():
                    for t in ([1] if v == "NoOpenMP" else mr.threads(scene, c)):
                        cell = mr.build_cell(scene, c, v, t)
                        if cell is None:
                            continue
                        b = mr.build_ms(scene, c, v, t)
                        row = {"machine": mr.name, "cpus": mr.cpus, "scene": scene, "compiler": c, "variant": v,
                               "threads": t, "status": cell.get("status"), "n": len(b)}
                        if b:
                            lo, hi = stats.median_ci(b)
                            row.update(median_ms=stats.median(b), ci_lo_ms=lo, ci_hi_ms=hi)
                            if base:
                                r, (rl, rh) = stats.ratio(base, b)
                                row.update(speedup=r, speedup_lo=rl, speedup_hi=rh)
                        elif cell.get("status") == "timed_out":
                            row.update(median_ms_at_least=timed_out_value(cell))
                            if base and timed_out_value(cell):
                                row.update(speedup_at_most=stats.median(base) / timed_out_value(cell))
                        rows.append(row)
    return rows


def write_speedup_table(machines: dict[str, resultslib.MachineResults], out_dir: str, written: list[str]) -> None:
    rows = speedup_rows(machines)
    if not rows:
        return
    keys = ["machine", "cpus", "scene", "compiler", "variant", "threads", "status", "n", "median_ms", "ci_lo_ms",
            "ci_hi_ms", "speedup", "speedup_lo", "speedup_hi", "median_ms_at_least", "speedup_at_most"]
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=keys, lineterminator="\n")
    w.writeheader()
    for r in rows:
        w.writerow({k: (f"{r[k]:.4g}" if isinstance(r.get(k), float) else r.get(k, "")) for k in keys})
    path = os.path.join(out_dir, "speedup.csv")
    write_text_atomic(path, buf.getvalue())
    written.append(path)

    md = ["# Speedup over NoOpenMP at 1 thread (same machine, scene and compiler)", "",
          "Median build time in ms over the cell's samples (one per process), and in brackets the speedup "
          "(Hodges-Lehmann ratio) with its 95% interval (`-inf` ends: too few samples). `>` marks a cell that timed "
          "out: its time is at least the value shown.", ""]
    for mname in machines:
        mr = machines[mname]
        for scene in mr.scenes("build"):
            threads = mr.threads(scene)
            md += [f"## {mr.label()}: {scene_title(mr, scene)}", "",
                   "| variant | compiler | " + " | ".join(f"{t} thr." for t in threads) + " |",
                   "|---|---|" + "---:|" * len(threads)]
            for v in mr.variants():
                for c in mr.compilers():
                    cells = []
                    have = False
                    for t in threads:
                        r = next((r for r in rows if r["machine"] == mname and r["scene"] == scene and
                                  r["compiler"] == c and r["variant"] == v and r["threads"] == t), None)
                        if r is None:
                            cells.append("" if v == "NoOpenMP" else "-")
                            continue
                        have = True
                        if "median_ms" in r:
                            s = f"{r['median_ms']:.0f}"
                            if "speedup" in r:
                                s += f" ({r['speedup']:.2f}x, {r['speedup_lo']:.2f}-{r['speedup_hi']:.2f}, n={r['n']})"
                        elif r.get("median_ms_at_least"):
                            s = f"> {r['median_ms_at_least']:.0f}"
                            if r.get("speedup_at_most"):
                                s += f" (< {r['speedup_at_most']:.2f}x)"
                        else:
                            s = r["status"]
                        cells.append(s)
                    if have:
                        md.append(f"| {v} | {c} | " + " | ".join(cells) + " |")
            md.append("")
    path = os.path.join(out_dir, "speedup.md")
    write_text_atomic(path, "\n".join(md) + "\n")
    written.append(path)


# ---------------------------------------------------------------- beyond the paper (issue 12)

def fig_beyond(mr: resultslib.MachineResults, out_dir: str, written: list[str]) -> None:
    """Speedup over NoOpenMP at 2 threads (Hodges-Lehmann, 95% interval) of the best paper
    variants and the future ones (and Embree, when measured), one panel per scene."""
    scenes = [s for s in mr.scenes() if mr.build_ms(s, "clang", "NoOpenMP", 1)]
    if not scenes:
        return
    compiler = "clang" if "clang" in mr.compilers() else mr.compilers()[0]
    fig, axes = plt.subplots(1, len(scenes), figsize=(4.6 * len(scenes), 4.2), squeeze=False)
    for ax, scene in zip(axes[0], scenes):
        base = mr.build_ms(scene, compiler, "NoOpenMP", 1)
        names, est, lo, hi = [], [], [], []
        for v in mr.variants():
            t2 = mr.build_ms(scene, compiler, v, 2)
            if v == "NoOpenMP" or not t2:
                continue
            r, (a, b) = stats.ratio(base, t2)
            names.append(v)
            est.append(r)
            lo.append(r - a)
            hi.append((b - r) if np.isfinite(b) else 0)
        y = np.arange(len(names))
        ax.barh(y, est, xerr=[lo, hi], color=[color(v) for v in names], capsize=3)
        ax.set_yticks(y, names, fontsize=7)
        ax.axvline(1.0, color="k", lw=0.8)
        ax.axvline(1.9, color="k", lw=0.8, ls=":")
        ax.set_xlabel(f"speedup over NoOpenMP at 2 threads ({compiler})")
        ax.set_title(scene_title(mr, scene), fontsize=9)
    fig.suptitle(f"Beyond the paper: the future variants against the paper's (dotted: issue 12's 1.9x target)\n"
                 f"machine {mr.label()}; bars: Hodges-Lehmann ratio, whiskers: its 95% interval", fontsize=9)
    fig.tight_layout()
    save(fig, out_dir, f"beyond_{mr.name}", written)


def fig_cutoff(mr: resultslib.MachineResults, out_dir: str, written: list[str]) -> None:
    """Each swept variant's build time at 2 threads against its cut-off (one panel per
    variant: FutureTaskCutoff, FutureParallelTopSerialBottom), relative to the best cut-off
    of each scene (medians and their 95% intervals)."""
    swept = beyond.swept_specs(mr)
    if not swept:
        return
    compiler = "clang" if "clang" in mr.compilers() else mr.compilers()[0]
    fig, axes = plt.subplots(1, len(swept), figsize=(6.4 * len(swept), 4.4), squeeze=False, sharey=True)
    for ax, (name, specs) in zip(axes[0], swept.items()):
        for scene in mr.scenes():
            pts = [(value, interval(mr.build_ms(scene, compiler, spec, 2))) for value, spec in specs
                   if mr.build_ms(scene, compiler, spec, 2)]
            if not pts:
                continue
            best = min(m for _, (m, _, _, _) in pts)
            xs = [v for v, _ in pts]
            ax.errorbar(xs, [m / best for _, (m, _, _, _) in pts],
                        yerr=[[(m - a) / best for _, (m, a, _, _) in pts], [(b - m) / best for _, (m, _, b, _) in pts]],
                        marker="o", capsize=3, label=scene_title(mr, scene))
        log_axis(ax, "x", base=2)
        ax.set_xlabel(f"cut-off ({beyond.cutoff_meaning(name)})", fontsize=8)
        ax.set_title(name, fontsize=9)
        ax.legend(fontsize=8)
    axes[0][0].set_ylabel(f"build time at 2 threads / best cut-off's ({compiler})")
    fig.suptitle(f"Tuning task creation (paper section 7); machine {mr.label()}; medians with their 95% intervals",
                 fontsize=9)
    fig.tight_layout()
    save(fig, out_dir, f"cutoff_{mr.name}", written)


def draw_all(results: str, out_dir: str, only: list[str] | None = None, preset: str = "auto") -> tuple[list[str], int] | None:
    """Every figure of the result sets under `results` (only those named in `only`, where given)
    into `out_dir`: (the files written, the study's machines drawn), or None where there are no
    results to draw."""
    machines = resultslib.load(results, preset)
    if only:
        machines = {k: v for k, v in machines.items() if k in only}
    machines = {k: v for k, v in machines.items() if v.cells}
    # The variants beyond the paper have presets of their own (sbvhlib/beyond.py).
    extra = {p: [mr for mr in resultslib.load(results, p).values()
                 if mr.cells and (not only or mr.name in only)]
             for p in resultslib.BEYOND_PRESETS} if preset == "auto" else {p: [] for p in resultslib.BEYOND_PRESETS}
    if not machines and not any(extra.values()):
        return None
    written = []
    for mr in extra["beyond"]:
        fig_beyond(mr, out_dir, written)
    for mr in extra["cutoff"]:
        fig_cutoff(mr, out_dir, written)
    for mr in machines.values():
        fig_renders(mr, out_dir, written)
        for comp, number in (("gcc", 6), ("clang", 7)):
            fig_build_time(mr, comp, number, out_dir, written)
        fig_render_time(mr, out_dir, written)
        fig_locality(mr, out_dir, written)
        fig_error_vs_time(mr, out_dir, written)
        fig_time_to_image(mr, out_dir, written)
        fig_sah_vs_build(mr, out_dir, written)
    if machines:
        most = max(machines.values(), key=lambda m: (m.max_threads, m.name))
        fig_scaling(most, out_dir, written)
        write_speedup_table(machines, out_dir, written)
    for name, p in modellib.load(results).items():
        if not only or name in only:
            fig_model_scaling(p, out_dir, written)
            fig_span_by_depth(p, out_dir, written)
    return written, len(machines)
