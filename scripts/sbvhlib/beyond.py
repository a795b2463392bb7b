"""The report's "Beyond the paper" section (issue 12): the variants of the group "future" and
the external baselines (Embree) against the best paper variants, from the sweep presets
`beyond` and `cutoff`. Kept apart from the paper's verdicts: nothing here enters them.

Every number is a median of one-process samples with its distribution-free 95% interval;
a gain is the Hodges-Lehmann ratio (best paper variant / variant) with its 95% interval."""
from __future__ import annotations

import math
import os
from collections.abc import Sequence
from pathlib import Path

from . import host_speed, registry, stats
from . import model as modellib
from . import results as resultslib
from .files import read_json
from .markdown import table

BASE = registry.BASE_VARIANT
EXTERNAL = ("Embree",)          # baselines that are not builds of base/sbvh
TARGET_SPEEDUP = 1.9            # issue 12: best variant on dragon at 2 threads, over NoOpenMP


def _fmt_ms(x):
    if not x:
        return "-"
    m = stats.median(x)
    lo, hi = stats.median_ci(x)
    return f"{m:.0f} [{lo:.0f}, {hi:.0f}]" if lo == lo else f"{m:.0f} (n={len(x)})"


def _fmt_ratio(x, y):
    if not x or not y:
        return "-"
    r, (lo, hi) = stats.ratio(x, y)
    return f"{r:.3f} [{lo:.3f}, {'inf' if math.isinf(hi) else f'{hi:.3f}'}]"


def _cell(mr, scene, compiler, variant, threads):
    """A build cell of a variant or of an external baseline (held apart by the loader)."""
    if variant in EXTERNAL:
        return mr.baseline_builds.get((scene, compiler, variant, threads))
    return mr.build_cell(scene, compiler, variant, threads)


def _ms(mr, scene, compiler, variant, threads):
    c = _cell(mr, scene, compiler, variant, threads)
    return [s["value"] for s in resultslib.valid_samples(c)] if c else []


def _by_round(mr, scene, compiler, variant, threads) -> dict:
    """{round: ms} of a cell's valid samples (a round's median where it holds more than one)."""
    c = _cell(mr, scene, compiler, variant, threads)
    rounds: dict = {}
    for s in resultslib.valid_samples(c) if c else []:
        if s.get("round") is not None:
            rounds.setdefault(s["round"], []).append(s["value"])
    return {r: stats.median(v) for r, v in rounds.items()}


def _paired(mr, scene, compiler, a, b):
    """stats.paired_ratio of cell a = (variant, threads) over cell b, paired by the sweep's
    round, and the number of rounds both were measured in; None below 6 such rounds."""
    xa, xb = _by_round(mr, scene, compiler, *a), _by_round(mr, scene, compiler, *b)
    common = sorted(set(xa) & set(xb))
    if len(common) < 6:
        return None
    r, ci = stats.paired_ratio([xa[k] for k in common], [xb[k] for k in common])
    return r, ci, len(common)


def _verdict(lo, hi, target, strict=False):
    """"met" where the interval lies at or above target ("at least 1.9x"; strictly above, for
    strict: "faster than"), "not met" where it lies below, else "not resolved"."""
    above = lo > target if strict else lo >= target
    return "met" if above else ("not met" if hi < target else "not resolved")


def _report_field(mr, scene, compiler, variant, threads, key):
    c = _cell(mr, scene, compiler, variant, threads)
    for s in resultslib.valid_samples(c) if c else []:
        if key in (s.get("report") or {}):
            return s["report"][key]
    return None


def _tree_hashes(mr, scene, compiler, variant, threads):
    return resultslib.tree_hashes(_cell(mr, scene, compiler, variant, threads))


def _paper_variants(mr):
    reg = registry.by_name()
    return [v for v in mr.variants() if v in reg and reg[v].group in ("tasking", "axis-only")]


def _future_variants(mr):
    reg = registry.by_name()
    return [v for v in mr.variants() if v in reg and reg[v].group == "future"]


def _best(mr, scene, compiler, variants, threads, base):
    """The variant of the highest speedup over the base's 1-thread samples `base`: the
    Hodges-Lehmann estimate that the tables and the target's verdict print. The lowest median
    can name another on skewed samples, while that one's row shows the higher speedup."""
    timed = [(v, ms) for v in variants if (ms := _ms(mr, scene, compiler, v, threads))]
    return max(timed, key=lambda t: stats.ratio(base, t[1])[0])[0] if timed else None


def variants_table(mr: resultslib.MachineResults) -> list[str]:
    lines = []
    for scene in mr.scenes():
        for compiler in mr.compilers():
            paper = _paper_variants(mr)
            future = _future_variants(mr)
            external = [v for v in EXTERNAL if _ms(mr, scene, compiler, v, 2) or _ms(mr, scene, compiler, v, 1)]
            base = _ms(mr, scene, compiler, BASE, 1)
            if not base:
                continue
            best2 = _best(mr, scene, compiler, paper, 2, base)
            best1 = _best(mr, scene, compiler, paper, 1, base)
            base_hash = _tree_hashes(mr, scene, compiler, BASE, 1)
            if best2 is None:
                continue
            tri = mr.triangles(scene)
            at1 = f", at 1 thread {best1}" if best1 else " (no 1-thread cells but the base's)"
            lines += [f"{scene} ({tri:,} triangles), {compiler}: best paper variant at 2 threads **{best2}**"
                      f"{at1}. Build ms, median [95% interval]; speedup = NoOpenMP at 1 thread / "
                      f"variant; gain = best paper variant / variant at the same thread count (> 1: faster), "
                      f"Hodges-Lehmann with its 95% interval.", ""]
            rows = []
            for v in [BASE] + paper + future + external:
                t1 = _ms(mr, scene, compiler, v, 1)
                t2 = [] if v == BASE else _ms(mr, scene, compiler, v, 2)
                if not t1 and not t2:
                    continue
                hashes = _tree_hashes(mr, scene, compiler, v, 2 if t2 else 1)
                same = ("yes" if hashes == base_hash else "**no**") if v not in EXTERNAL else "(own tree)"
                sah = _report_field(mr, scene, compiler, v, 2 if t2 else 1, "sah")
                rows.append([v, _fmt_ms(t1), _fmt_ms(t2), _fmt_ratio(base, t2) if t2 else "-",
                             _fmt_ratio(_ms(mr, scene, compiler, best1, 1), t1) if t1 and v != BASE else "-",
                             _fmt_ratio(_ms(mr, scene, compiler, best2, 2), t2) if t2 else "-",
                             f"{sah:.2f}" if sah is not None else "-", same])
            lines += table(["variant", "1 thread", "2 threads", "speedup at 2", "gain at 1", "gain at 2",
                            "SAH", "tree = NoOpenMP's"], rows) + [""]
            overall = _best(mr, scene, compiler, paper + future, 2, base)
            if overall:
                fastest = _ms(mr, scene, compiler, overall, 2)
                r, (lo, hi) = stats.ratio(base, fastest)
                lines += [f"Fastest at 2 threads: {overall}, {r:.2f}x over NoOpenMP [{lo:.2f}, {hi:.2f}]; the "
                          f"issue's target of {TARGET_SPEEDUP}x is {_verdict(lo, hi, TARGET_SPEEDUP)} (met: the "
                          f"interval lies above it)."]
                paired = _paired(mr, scene, compiler, (BASE, 1), (overall, 2))
                if paired:
                    r, (lo, hi), n = paired
                    lines += [f"Paired by round ({n} rounds that measured both; the Hodges-Lehmann ratio of each "
                              f"round's two samples with its signed-rank interval, so what the host's speed did to "
                              f"both in that round cancels): {r:.3f}x [{lo:.3f}, {hi:.3f}]; the target is "
                              f"{_verdict(lo, hi, TARGET_SPEEDUP)} by it."]
                lines += ceiling_lines(mr, scene, overall, base, fastest)
                for ext in external:
                    e2 = _ms(mr, scene, compiler, ext, 2)
                    if e2:
                        r, (lo, hi) = stats.ratio(e2, fastest)
                        ours, theirs = (_report_field(mr, scene, compiler, v, 2, "sah") for v in (overall, ext))
                        sah = (f"; SAH {ours:.4g} against {ext}'s {theirs:.4g}" if ours is not None and theirs is not None
                               else "")
                        paired = _paired(mr, scene, compiler, (ext, 2), (overall, 2))
                        by_round = (f" (paired by round, {paired[2]} rounds: {paired[0]:.3f} [{paired[1][0]:.3f}, "
                                    f"{paired[1][1]:.3f}], faster at an SAH no worse: "
                                    f"{external_verdict(*paired[1], ours, theirs)})" if paired else "")
                        lines += [f"{ext} / {overall} at 2 threads: {r:.3f} [{lo:.3f}, {hi:.3f}] (> 1: ours is faster)"
                                  f"{sah}; faster at an SAH no worse: **{external_verdict(lo, hi, ours, theirs)}**"
                                  f"{by_round}."]
                lines += [""]
    return lines


def external_verdict(lo: float, hi: float, sah_ours: float | None, sah_theirs: float | None) -> str:
    """Issue 12's second target on one scene: ours faster than the baseline at 2 threads (the
    95% interval of baseline / ours above 1) at an SAH no worse than the baseline's. A worse
    SAH fails it whatever the times say; an interval that holds 1 leaves it unresolved."""
    if sah_ours is None or sah_theirs is None:
        return "not resolved (no SAH to compare)"
    if sah_ours > sah_theirs:
        return "not met (a worse SAH)"
    verdict = _verdict(lo, hi, 1.0, strict=True)
    return "not met (slower)" if verdict == "not met" else verdict


def load_ceiling(mr: resultslib.MachineResults, scene: str) -> dict | None:
    """scripts/ceiling.py's result for this machine and scene, or None."""
    d = read_json(os.path.join(os.path.dirname(mr.folder), "ceiling", f"{scene}.json"))
    return d if d and d.get("result") else None


def ceiling_share(base: Sequence[float], fastest: Sequence[float], alone: Sequence[float], together: Sequence[float],
                  copies: int) -> tuple[float, tuple[float, float]]:
    """The fastest variant's speedup (base / fastest) as a share of the ceiling (copies x alone
    / together), with an interval of at least 95%: the two come from independent runs, so each
    ratio's 97.5% interval is taken and their ends combined (Bonferroni)."""
    s, (s_lo, s_hi) = stats.ratio(base, fastest, 0.975)
    c, (c_lo, c_hi) = stats.ratio(alone, together, 0.975)
    return s / (copies * c), (s_lo / (copies * c_hi), s_hi / (copies * c_lo) if c_lo > 0 else math.inf)


def ceiling_lines(mr: resultslib.MachineResults, scene: str, fastest: str, base: Sequence[float],
                  fastest_ms: Sequence[float]) -> list[str]:
    """The machine's throughput ceiling beside the fastest variant's speedup (scripts/ceiling.py)."""
    d = load_ceiling(mr, scene)
    if d is None:
        return []
    share, (share_lo, share_hi) = ceiling_share(base, fastest_ms, d["alone_ms"], d["together_ms"], d["copies"])
    res, p = d["result"], d["copies"]
    lo, hi = res["ci95"]
    n = min(len(d["alone_ms"]), len(d["together_ms"]))
    if hi < TARGET_SPEEDUP:
        where = f"the target of {TARGET_SPEEDUP}x lies above the whole interval: out of reach on this machine"
    elif lo > TARGET_SPEEDUP:
        where = f"the target of {TARGET_SPEEDUP}x lies below it"
    else:
        where = f"the target of {TARGET_SPEEDUP}x lies inside it"
    commit = (d.get("git") or {}).get("commit", "?")[:7]
    return [f"Throughput ceiling (`scripts/ceiling.py`, {n}+ interleaved samples an arm, commit {commit}): {p} "
            f"one-thread NoOpenMP builds run at once each took {res['slowdown']:.3f}x as long as one alone, so a "
            f"perfectly parallel {p}-thread build could expect about **{res['ceiling']:.2f}x** [{lo:.2f}, {hi:.2f}] "
            f"here (an estimate, not a bound: the copies hold {p} working sets, a build one); {where}. "
            f"{fastest} reaches **{share:.0%}** of it [{share_lo:.0%}, {share_hi:.0%}] (Hodges-Lehmann ratios; the "
            f"interval joins the two ratios' 97.5% intervals, so it holds at least 95%)."]


# What each swept parameter's value means, for the cut-off tables and figure.
CUTOFF_MEANING = {
    "task-cutoff": "references below which no task is deferred",
    "serial-bottom": "references below which the recursion has no tasking construct",
    "node-chunk": "node slots each thread takes from the shared counter at a time",
}


def swept_specs(mr: resultslib.MachineResults) -> dict[str, list[tuple[int, str]]]:
    """The tuned specs of a result set ("V@VALUE"), by variant in registry order, each
    sorted by value."""
    out: dict[str, list[tuple[int, str]]] = {}
    for spec in mr.variants():
        name, value = registry.parse_spec(spec)
        if value is not None:
            out.setdefault(name, []).append((value, spec))
    order = {n: i for i, n in enumerate(registry.names())}
    return {name: sorted(out[name]) for name in sorted(out, key=lambda n: (order.get(n, len(order)), n))}


def cutoff_meaning(name: str) -> str:
    v = registry.by_name().get(name)
    tunable = v.tunable if v else None
    return f"--{tunable}: {CUTOFF_MEANING.get(tunable, 'its value')}"


def cutoff_table(mr: resultslib.MachineResults) -> list[str]:
    lines = []
    for name, specs in swept_specs(mr).items():
        for scene in mr.scenes():
            for compiler in mr.compilers():
                rows, timed = [], []
                for value, spec in specs:
                    t = _ms(mr, scene, compiler, spec, 2)
                    if t:
                        timed.append((stats.median(t), value, spec))
                    rows.append([f"{value:,}", _fmt_ms(t)])
                if not timed:
                    continue
                _, best_value, best_spec = min(timed)
                best = _ms(mr, scene, compiler, best_spec, 2)
                for row, (value, spec) in zip(rows, specs):
                    row.append("best" if spec == best_spec else _fmt_ratio(_ms(mr, scene, compiler, spec, 2), best))
                worse = [value for value, spec in specs if spec != best_spec and mr.build_ms(scene, compiler, spec, 2)
                         and stats.ratio(mr.build_ms(scene, compiler, spec, 2), best)[1][0] > 1.0]
                tied = [value for value, spec in specs if spec != best_spec and value not in worse
                        and mr.build_ms(scene, compiler, spec, 2)]
                lines += [f"{name} on {scene}, {compiler}, 2 threads: build ms by cut-off ({cutoff_meaning(name)}); "
                          f"ratio = time / the best cut-off's, Hodges-Lehmann with its 95% interval. "
                          f"Lowest median: **{best_value:,}**; slower beyond doubt (interval above 1): "
                          f"{', '.join(f'{x:,}' for x in worse) or 'none'}; not told apart from it: "
                          f"{', '.join(f'{x:,}' for x in tied) or 'none'}.", ""]
                lines += table(["cut-off", "2 threads", "time / best"], rows) + [""]
    return lines


def predicted_table(predictions: dict[str, modellib.Predictions]) -> list[str]:
    """Predicted speedups at 16 and 64 threads of the future variants (scaling model)."""
    reg = registry.by_name()
    lines = []
    for machine, p in predictions.items():
        for scene in p.scene_order():
            pred = p.scenes[scene]
            if pred.get("is_calibration_scene"):
                continue  # its costs were fitted there: not a prediction to show
            rows = []
            for v, d in pred.get("variants", {}).items():
                if v not in reg or reg[v].group not in ("future", "tasking"):
                    continue
                pm = d.get("predicted_ms", {})
                t1 = pm.get("1")
                beside = ((d.get("by_compiler") or {}).get("clang", {}).get("companion") or {}).get("2", {}).get("median")
                check = f"{pm['2']:.0f} / {beside:.0f} ({100 * (pm['2'] / beside - 1):+.1f}%)" if beside and pm.get("2") else "-"
                rows.append([v, f"{d.get('work_ms', float('nan')):.0f}", f"{d.get('span_ms', float('nan')):.0f}",
                             f"{d.get('parallelism', float('nan')):.1f}", check] +
                            [f"{t1 / pm[k]:.2f}" if t1 and pm.get(k) else "-" for k in ("2", "16", "64")])
            if any(reg[r[0]].group == "future" for r in rows):
                cal = pred.get("calibration_file", "?")
                lines += [f"PREDICTED (scaling model, not measured) on {scene} from {machine}'s clang traces, with the "
                          f"costs of `{cal}`: W, S in ms (with the serial set-up), speedup over the variant's own "
                          f"1-thread time (matched to its untraced build). Its error is validated at 2 threads only "
                          f"(REPORT's \"Scaling model\").", ""]
                lines += table(["variant", "W", "S", "W/S", "2 thr.: predicted / measured beside ms", "T1/T2",
                                "T1/T16", "T1/T64"], rows) + [""]
                chunked = [v for v in pred.get("variants", {}) if v in reg and reg[v].graph_depends_on_threads]
                seen = [v for v in chunked if pred["variants"][v].get("graph_by_threads")]
                unseen = [v for v in chunked if v not in seen]
                if seen:
                    lines += [f"{', '.join(seen)} search in chunks whose number follows the thread count: W, S and "
                              "W/S above are of the 1-thread graph (no chunks), and the time at P threads replays "
                              "the graph traced as one worker told P (REPORT's \"Scaling model\" gives each "
                              "graph's span).", ""]
                if unseen:
                    lines += [f"{', '.join(unseen)} search in chunks only at 2 threads "
                              "or more, and this prediction has only their 1-thread graph (no chunk tasks), so the "
                              "model does not see the data-parallel top (a prediction older than predict.py's graphs of "
                              "P threads: run `make predict` again).", ""]
    return lines


def _host_speed(mr) -> list[str]:
    got = host_speed.report_lines(mr)
    return got + [""] if got else []


def section(results_root: str | Path) -> list[str]:
    """The whole section, or [] when neither preset has results."""
    beyond, cutoff, target = ({k: v for k, v in resultslib.load(results_root, preset).items() if v.cells}
                              for preset in ("beyond", "cutoff", "target"))
    if not beyond and not cutoff and not target:
        return []
    lines = ["These variants go beyond the paper (patches/series.Future*, Group: future; docs/variants.md) or are "
             "external baselines. They are measured by `make beyond` (sweep presets `beyond` and `cutoff`) and "
             "`make target` (preset `target`), and are kept out of the paper's verdicts above.", ""]
    for name, mr in target.items():
        lines += [f"### Issue 12's targets on {mr.label()} (preset `target`: only the cells they compare, "
                  f"sampled to +/-2%)", ""] + _host_speed(mr) + variants_table(mr)
    for name, mr in beyond.items():
        lines += [f"### Future variants on {mr.label()}", ""] + _host_speed(mr) + variants_table(mr)
    for name, mr in cutoff.items():
        lines += [f"### Task cut-offs ({', '.join(swept_specs(mr))}) on {mr.label()}", ""] + _host_speed(mr) + \
            cutoff_table(mr)
    predicted = predicted_table(modellib.load(results_root))
    if predicted:
        lines += ["### Predicted many-core speedups", ""] + predicted
    return lines
