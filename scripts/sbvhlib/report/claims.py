"""The paper's claims, each a function of one machine's results (a Context) that returns its
parts' verdicts with the comparisons behind them; CLAIMS lists them in the paper's order."""
from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

from .. import results as resultslib
from .. import stats
from ..markdown import table
from .rules import (
    ALPHA,
    BASE,
    CONTRA,
    FAILS,
    FIT_PRECISION,
    GAIN_MARGIN,
    HOLDS,
    IN_LINE,
    INCONCLUSIVE,
    LOCALITY_CACHE,
    LOCALITY_LEVEL,
    LOCALITY_MARGIN,
    LOCALITY_REFS,
    NOTASKING,
    NOTEWORTHY,
    REGRESSION,
    REGRESSION_SAMPLES,
    RENDER_MARGIN,
    SAH_MARGIN,
    SMALL_COST,
    SPEEDUP_8,
    SUPPORT,
    TIME_MARGIN,
    UNDECIDED,
    UNTESTABLE,
    Case,
    between,
    case_rows,
    decide,
    fmt_interval,
    fmt_ratio,
    greater_than,
    interval_column,
    verdict_of,
)

if TYPE_CHECKING:
    from .controls import Context


@dataclass
class Part:
    """A claim or one of its parts, judged on one machine."""
    verdict: str
    why: str
    lines: list = field(default_factory=list)


def tasking_variants(mr: resultslib.MachineResults) -> list[str]:
    return [v for v in ("TaskingOnly", "Tasks", "Taskloop") if v in mr.variants()]


def claim1(ctx: Context) -> list[Part]:
    mr = ctx.mr
    t = 8 if mr.max_threads >= 8 else mr.max_threads
    cases, context = [], []
    for scene in mr.scenes():
        for c in mr.compilers():
            base = mr.build_ms(scene, c, BASE, 1)
            best = None
            for v in tasking_variants(mr):
                b = mr.build_ms(scene, c, v, t)
                if base and b and (best is None or stats.median(b) < stats.median(best[1])):
                    best = (v, b)
            if not best:
                continue
            base, b = mr.pair_ms(scene, c, (BASE, 1), (best[0], t))
            if t >= 8:
                cases.append(greater_than(base, b, max(SPEEDUP_8, 1 + ctx.margin(0)), SPEEDUP_8,
                                          f"{scene} {c} {best[0]} at 8 threads", (scene, c), f"speedup >= {SPEEDUP_8:g}x"))
            else:
                r, ci = stats.ratio(base, b)
                context.append([scene, c, t, best[0], fmt_ratio(r, ci)])
    if t < 8:
        return [Part(UNTESTABLE, f"needs 8 threads; the data go to {t}",
                     ["Context, the fastest tasking variant at the most threads measured:", ""] +
                     table(["scene", "compiler", "threads", "variant", "speedup over NoOpenMP [95% interval]"], context))]
    decide(cases, ctx.failed_controls)
    v, why = verdict_of(cases, f"speedup >= {SPEEDUP_8:g}x")
    return [Part(v, why, table(["comparison", "claim", interval_column("speedup", cases), "result"], case_rows(cases)))]


def claim2(ctx: Context) -> list[Part]:
    mr = ctx.mr
    t = min(8, mr.max_threads)
    cases, rows = [], []
    m = ctx.margin(GAIN_MARGIN)
    for scene in mr.scenes():
        for c in mr.compilers():
            for v in ("Tasks", "Taskloop"):
                ref, b = mr.pair_ms(scene, c, ("TaskingOnly", t), (v, t))
                if ref and b:
                    case = greater_than(ref, b, 1 + m, 1 + GAIN_MARGIN, f"{scene} {c} {v} vs TaskingOnly, {t} thr.",
                                        (scene, c), f"TaskingOnly / {v} > {1 + GAIN_MARGIN:.3f}")
                    cases.append(case)
    if t < 4:
        rows = [[c.label, fmt_ratio(c.estimate, c.ci)] for c in cases]
        return [Part(UNTESTABLE, f"the paper's gain is a scaling effect (figures 6-8, up to 8 threads): needs at "
                                 f"least 4 threads, the data go to {t}",
                     ["Context at the threads measured (TaskingOnly time / variant time):", ""] +
                     table(["comparison", "ratio [95% interval]"], rows))]
    decide(cases, ctx.failed_controls)
    v, why = verdict_of(cases, f"faster than TaskingOnly by more than {100 * m:.1f}%")  # noqa
    return [Part(v, why, table(["comparison", "claim", interval_column("ratio", cases), "result"], case_rows(cases)))]


def claim3(ctx: Context) -> list[Part]:
    mr = ctx.mr
    m = ctx.margin(TIME_MARGIN)
    cases = []
    for scene in mr.scenes():
        for c in mr.compilers():
            for t in mr.threads(scene, c):
                if t < 2:
                    continue
                for a, b in (("Tasks", "Taskloop"), ("NoTaskingTasks", "NoTaskingTaskloop")):
                    xa, xb = mr.pair_ms(scene, c, (a, t), (b, t))
                    if xa and xb:
                        cases.append(between(xa, xb, 1 - TIME_MARGIN, 1 + TIME_MARGIN, 1 - m, 1 + m,
                                             f"{scene} {c} {a} / {b}, {t} thr.", (scene, c),
                                             f"within +/-{100 * TIME_MARGIN:g}%"))
    if mr.max_threads < 2:
        return [Part(UNTESTABLE, "needs 2 or more threads")]
    decide(cases, ctx.failed_controls)
    v, why = verdict_of(cases, f"the same within +/-{100 * TIME_MARGIN:g}% (equivalence test)")
    return [Part(v, why, table(["pair", "claim", interval_column("time ratio", cases), "result"], case_rows(cases)))]


def claim4(ctx: Context) -> list[Part]:
    mr = ctx.mr
    if mr.max_threads < 4:
        return [Part(UNTESTABLE, f"needs a result set with at least 4 threads; this one goes to {mr.max_threads}"),
                Part(UNTESTABLE, f"needs a result set with 20 or more threads; this one goes to {mr.max_threads}")]
    scene = mr.scenes()[0]
    rows, fits, stops, loose = [], [], [], 0
    for c in mr.compilers():
        base = mr.build_ms(scene, c, BASE, 1)
        for v in tasking_variants(mr):
            pts = [(t, stats.median(base) / stats.median(mr.build_ms(scene, c, v, t)))
                   for t in mr.threads(scene, c) if base and mr.build_ms(scene, c, v, t)]
            loose += sum(1 for t, _ in pts if stats.relative_half_width(mr.build_ms(scene, c, v, t)) > FIT_PRECISION)
            if len(pts) < 3:
                continue
            ts, ss = zip(*pts)
            a, b, r2 = stats.log_fit(ts, ss)
            t90 = min(t for t, s in pts if s >= 0.9 * max(ss))
            rows.append([scene, c, v, " ".join(f"{t}:{s:.2f}" for t, s in pts), f"{a:.2f} + {b:.2f} ln t", f"{r2:.3f}", t90])
            fits.append(r2 >= 0.9)
            stops.append(8 <= t90 <= 24)
    lines = ["Descriptive (fits of medians, not a test):", ""] + table(
        ["scene", "compiler", "variant", "threads:speedup", "log fit", "R^2", "90% of the top speedup at"], rows)
    if loose:  # a fit through medians known to no better than +/-10% says nothing
        why = (f"{loose} of the medians fitted are known to no better than +/-{100 * FIT_PRECISION:g}% (95% interval); "
               f"the fits cannot decide")
        parts = [Part(INCONCLUSIVE, why, lines), Part(INCONCLUSIVE if mr.max_threads >= 20 else UNTESTABLE,
                                                      why if mr.max_threads >= 20 else "needs 20 or more threads")]
        return parts
    parts = [Part(HOLDS if fits and all(fits) else (FAILS if fits else INCONCLUSIVE),
                  f"{sum(fits)} of {len(fits)} variant x compiler fit speedup = a + b ln(threads) with R^2 >= 0.9", lines)]
    if mr.max_threads < 20:
        parts.append(Part(UNTESTABLE, f"where scaling stops (10-20 threads) needs 20 or more; the data go to "
                                      f"{mr.max_threads}"))
    else:
        parts.append(Part(HOLDS if stops and all(stops) else FAILS,
                          f"{sum(stops)} of {len(stops)} reach 90% of their top speedup between 8 and 24 threads"))
    return parts


def order_summary(mr: resultslib.MachineResults) -> dict[str, tuple[int, int]]:
    """variant -> (builds at 2+ threads, builds whose node order differs from the base's)."""
    base_order = {}
    for (s, c, v, t), cell in mr.builds.items():
        if v == BASE and cell.get("report"):
            base_order[(s, c)] = cell["report"].get("tree_order_hash")
    out = {}
    for (s, c, v, t), cell in mr.builds.items():
        if v == BASE or t < 2:
            continue
        for smp in resultslib.valid_samples(cell):
            h = smp["report"].get("tree_order_hash")
            if h is None or base_order.get((s, c)) is None:
                continue
            d = out.setdefault(v, [0, 0])
            d[0] += 1
            d[1] += h != base_order[(s, c)]
    return out


def detectable_note(x: Sequence[float], y: Sequence[float]) -> str:
    """The smallest effect a render comparison could find with 80% power, from its fresh builds'
    values (one per build: its median, or its CV), two-sided at 5%."""
    x, y = [v for v in x if v > 0], [v for v in y if v > 0]
    e = stats.detectable_effect(x, y, ALPHA)
    return (f"80% power for {100 * e:.1f}% or more ({len(x)} / {len(y)} fresh builds)" if e is not None else
            f"no effect up to 100% has 80% power with {len(x)} / {len(y)} fresh builds")


def claim5(ctx: Context) -> list[Part]:
    mr = ctx.mr
    parts = []
    orders = order_summary(mr)
    rows = [[v, f"{d[1]} of {d[0]}"] for v, d in orders.items()]
    tl = [orders[v][1] > 0 for v in ("Tasks", "Taskloop") if v in orders]
    det = [orders[v][1] == 0 for v in NOTASKING if v in orders]
    lines = ["Node order (tree_order_hash) of every build sample at 2+ threads against the base's:", ""] + \
        table(["variant", "samples whose node order differs from NoOpenMP's"], rows)
    if mr.max_threads < 2 or not tl:
        parts.append(Part(UNTESTABLE, "needs builds at 2 or more threads", lines))
    else:
        parts.append(Part(HOLDS if all(tl) else FAILS,
                          f"Tasks/Taskloop change the node order: {'yes' if all(tl) else 'no'} (deterministic: tree "
                          f"hashes); the axis-only variants keep the base's: {'yes' if det and all(det) else 'no'}",
                          lines))
    # render time and its variation, hierarchical bootstrap (fresh builds, then reps)
    m = max(RENDER_MARGIN, ctx.render_floor, ctx.margin(0.0))  # calling it slower
    comps = []
    for scene in mr.scenes("render"):
        for c in mr.render_compilers(scene):
            for ref in (BASE, "TaskingOnly"):
                for v in ("Tasks", "Taskloop"):
                    if mr.render_groups(scene, c, v) and mr.render_groups(scene, c, ref):
                        comps.append((scene, c, v, ref))
    if not comps:
        parts.append(Part(UNTESTABLE, "no render results (no OpenCL device, or renders not run)"))
        parts.append(Part(UNTESTABLE, "no render results"))
        return parts
    # As decide() does with p values: a 95% interval supports, a family-wise one (Bonferroni
    # over the comparisons: the bootstrap gives intervals, not p values) contradicts.
    levels = (1 - ALPHA, 1 - ALPHA / len(comps))
    slow_cases, var_cases = [], []
    for scene, c, v, ref in comps:
        g, gref = mr.render_groups(scene, c, v), mr.render_groups(scene, c, ref)
        label = f"{scene}, trees by {c}: {v} / {ref}"
        r, (ci, wide) = stats.hierarchical_intervals(g, gref, levels)
        slow = Case(label, (scene, c), r, ci, threshold=f"time ratio > {1 + RENDER_MARGIN:.3f}",
                    note=f"family-wise {fmt_interval(wide)}")
        slow.fixed = SUPPORT if ci[0] > 1 + m else (CONTRA if wide[1] < 1 + RENDER_MARGIN else UNDECIDED)
        rv, (civ, widev) = stats.hierarchical_intervals(g, gref, levels, stat="cv")
        var = Case(label, (scene, c), rv, civ, threshold="CV ratio > 1", note=f"family-wise {fmt_interval(widev)}")
        var.fixed = SUPPORT if civ[0] > 1 else (CONTRA if widev[1] < 1 else UNDECIDED)
        slow.note += "; " + detectable_note([stats.median(x) for x in g], [stats.median(x) for x in gref])
        var.note += "; " + detectable_note([stats.cv(x) for x in g], [stats.cv(x) for x in gref])
        if len(g) < 2 or len(gref) < 2:
            slow.fixed = var.fixed = UNDECIDED
            slow.note = var.note = "fewer than 2 fresh builds"
        slow_cases.append(slow)
        var_cases.append(var)
    decide(slow_cases, ctx.failed_render_controls)
    decide(var_cases, ctx.failed_render_controls)
    dev = next((cell.get("opencl", {}) for cell in mr.renders.values() if cell.get("opencl")), {})
    where = (f" Rendered on {dev.get('device')} ({dev.get('device_type')}), not the paper's GPU: its caches differ."
             if dev and "gpu" not in str(dev.get("device_type", "")).lower() else "")
    v, why = verdict_of(slow_cases, f"slower by more than {100 * m:.1f}%")
    parts.append(Part(v, why + "." + where, [f"Render kernel time, ratio of medians over all reps of all fresh builds "
                                             f"(95% hierarchical-bootstrap intervals; the family-wise ones, at "
                                             f"{100 * levels[1]:.2f}%, decide a contradiction):", ""] +
                      table(["comparison", "claim", "ratio [interval]", "result"], case_rows(slow_cases))))
    v, why = verdict_of(var_cases, "more variable")
    parts.append(Part(v, why, ["Coefficient of variation of the render time, ratio:", ""] +
                      table(["comparison", "claim", "CV ratio [interval]", "result"], case_rows(var_cases))))
    parts.append(locality_part(mr))
    parts.append(relayout_part(ctx, m, levels))
    return parts


def misses_per_ray(loc: dict) -> float | None:
    return resultslib.misses_per_ray(loc, LOCALITY_CACHE, LOCALITY_LEVEL)


def locality_part(mr: resultslib.MachineResults) -> Part:
    """Claim 5d, deterministic: the cache-model replay of every fresh build's rays (sbvh
    render --locality). Each build's count is exact for its node order, so the fresh builds'
    range is the whole uncertainty; no test is needed or done. Tasks and Taskloop are judged
    against the base and against TaskingOnly, whose recursion is tasks too but whose axis
    searches are not: what the claim singles out in them is the second."""
    cases, rows = [], []
    for scene in mr.scenes("render"):
        for c in mr.render_compilers(scene):
            refs = {}   # the median misses per ray of each reference variant's fresh builds
            for ref in LOCALITY_REFS:
                got = [x for x in map(misses_per_ray, mr.render_locality(scene, c, ref)) if x is not None]
                if got:
                    refs[ref] = stats.median(got)
            if BASE not in refs:
                continue
            for v in [BASE] + tasking_variants(mr):
                locs = mr.render_locality(scene, c, v)
                if not locs:
                    continue
                per = [misses_per_ray(x) for x in locs]
                lay = [x.get("layout", {}) for x in locs]
                caches = {}
                for x in locs:
                    for name, lv in (x.get("misses_per_ray") or {}).items():
                        for lvl, val in lv.items():
                            caches.setdefault(f"{name} {lvl}", []).append(val)
                rows.append([f"{scene}, {c}", v, len(locs), f"{stats.median([x['node_fetches_per_ray'] for x in locs]):.2f}",
                             f"{stats.median([y.get('mean_child_distance', float('nan')) for y in lay]):.1f}",
                             f"{stats.median([y.get('next_is_child_share', float('nan')) for y in lay]):.3f}"] +
                            [f"{min(caches.get(k, [float('nan')])):.3f}-{max(caches.get(k, [float('nan')])):.3f}"
                             for k in ("gpu l1", "gpu l2", "cpu l1", "cpu l2")])
                if v not in ("Tasks", "Taskloop"):
                    continue
                for ref, b in refs.items():
                    ratios = sorted(x / b for x in per if x is not None)
                    if not ratios or not b:
                        continue
                    case = Case(f"{scene}, trees by {c}: {v} / {ref}", (scene, c), stats.median(ratios),
                                (ratios[0], ratios[-1]), threshold=f"{LOCALITY_CACHE} {LOCALITY_LEVEL} misses ratio > "
                                                                   f"{1 + LOCALITY_MARGIN:.2f}")
                    case.fixed = (SUPPORT if ratios[0] > 1 + LOCALITY_MARGIN else
                                  CONTRA if ratios[-1] <= 1 + LOCALITY_MARGIN else UNDECIDED)
                    if case.fixed == UNDECIDED:
                        case.note = "some fresh builds above the margin, some not"
                    cases.append(case)
    decide(cases, set())  # deterministic: no test, no null control
    lines = ["Cache-model replay of each fresh build's rays (`sbvh render --locality`, locality/replay.h): misses "
             "per ray, min-max over the fresh builds (exact counts, so the range is all the uncertainty there is); "
             "node fetches per ray and two layout measures (mean |child - parent| in nodes; share of inner nodes whose "
             "next node is a child, 1 for depth-first) as medians:", "",
             *table(["scene, compiler", "variant", "fresh builds", "node fetches / ray", "child distance",
                     "next is child", "gpu L1 misses / ray", "gpu L2", "cpu L1", "cpu L2"], rows), "",
             f"Judged: {LOCALITY_CACHE} {LOCALITY_LEVEL} misses per ray of Tasks and Taskloop against the median "
             f"of {' and of '.join(LOCALITY_REFS)}'s (every comparison must support the claim); the interval column is "
             f"the fresh builds' range:", "",
             *table(["comparison", "claim", "ratio [min, max]", "result"], case_rows(cases))]
    if not cases:
        return Part(INCONCLUSIVE, "no locality data: the render cells were measured without --locality (rerun the "
                                  "render sweep)" if mr.renders else "no render results", lines if rows else [])
    v, why = verdict_of(cases, f"more {LOCALITY_CACHE} {LOCALITY_LEVEL} misses per ray in every fresh build")
    return Part(v, why + " (deterministic: exact counts of a cache model, not a timing)", lines)


def relayout_part(ctx: Context, m: float, levels: Sequence[float]) -> Part:
    """Claim 5e, the causal test: the same comparisons as 5b with every tree renumbered
    depth-first before rendering. If node order is what costs render time, the Tasks/
    Taskloop difference is there in the builder's order and gone after the relayout."""
    mr = ctx.mr
    cases = []
    for scene in mr.scenes("render"):
        for c in mr.render_compilers(scene):
            for v in ("Tasks", "Taskloop"):
                own, own_b = mr.render_groups(scene, c, v), mr.render_groups(scene, c, BASE)
                dfs, dfs_b = (mr.render_groups(scene, c, v, relayout=True),
                              mr.render_groups(scene, c, BASE, relayout=True))
                if not (own and own_b and dfs and dfs_b):
                    continue
                # levels: a 95% interval supports, a family-wise one contradicts (claim 5b's)
                r_own, (ci_own, _) = stats.hierarchical_intervals(own, own_b, levels)
                r, (ci, wide) = stats.hierarchical_intervals(dfs, dfs_b, levels)
                # Two thresholds, as everywhere: calling the own-order slowdown, or one that
                # survives the relayout, needs it beyond the render noise (m); calling the
                # relaid-out renders the same needs them within the stated margin.
                same = RENDER_MARGIN
                case = Case(f"{scene}, trees by {c}: {v} / {BASE}, relaid out", (scene, c), r, ci,
                            threshold=f"own order > {1 + m:.3f}, relaid out within +/-{100 * same:.0f}%")
                slower_own = ci_own[0] > 1 + m
                case.note = (f"own order {fmt_ratio(r_own, ci_own)}; relaid out, family-wise {fmt_interval(wide)}; "
                             + detectable_note([stats.median(x) for x in dfs], [stats.median(x) for x in dfs_b]))
                if wide[0] > 1 + m:
                    case.fixed = CONTRA  # the difference survives the relayout: not the node order
                elif slower_own and 1 - same <= ci[0] and ci[1] <= 1 + same:
                    case.fixed = SUPPORT
                else:
                    case.fixed = UNDECIDED
                    if not slower_own:
                        case.note += "; no own-order slowdown for the relayout to remove"
                if min(len(own), len(own_b), len(dfs), len(dfs_b)) < 2:
                    case.fixed, case.note = UNDECIDED, case.note + "; fewer than 2 fresh builds"
                cases.append(case)
    if not cases:
        why = ("no relayout renders (render cells of kind relayout; rerun the render sweep)" if mr.renders
               else "no render results")
        return Part(INCONCLUSIVE, why)
    decide(cases, ctx.failed_render_controls)
    v, why = verdict_of(cases, "slower in the builder's order and not after a depth-first relayout")
    return Part(v, why, [f"Render kernel time with every tree renumbered depth-first before rendering (`sbvh render "
                         f"--relayout dfs`), ratio of medians (95% hierarchical-bootstrap intervals; the family-wise "
                         f"ones, at {100 * levels[1]:.2f}%, decide a contradiction); "
                         f"the note gives the same comparison in the builder's own order (5b):", ""] +
                table(["comparison", "claim", "ratio [interval]", "result"], case_rows(cases)))


def claim6(ctx: Context) -> list[Part]:
    mr = ctx.mr
    if mr.max_threads < 2:
        return [Part(UNTESTABLE, "needs 2 or more threads")] * 3
    tq = min(3, mr.max_threads)
    m = ctx.margin(GAIN_MARGIN)
    gain, best = [], []
    for scene in mr.scenes():
        for c in mr.compilers():
            for v in NOTASKING:
                base, b = mr.pair_ms(scene, c, (BASE, 1), (v, tq))
                if base and b:
                    gain.append(greater_than(base, b, 1 + m, 1 + GAIN_MARGIN, f"{scene} {c} {v}, {tq} thr.",
                                             (scene, c), f"NoOpenMP / {v} > {1 + GAIN_MARGIN:.3f}"))
            for v in NOTASKING:
                b, f = mr.pair_ms(scene, c, (v, tq), ("NoTaskingFor", tq))
                if v != "NoTaskingFor" and f and b:
                    best.append(greater_than(b, f, 1 + ctx.margin(NOTEWORTHY), 1 + NOTEWORTHY,
                                             f"{scene} {c} {v} / NoTaskingFor, {tq} thr.", (scene, c),
                                             f"> {1 + NOTEWORTHY:.3f}"))
    decide(gain, ctx.failed_controls)
    decide(best, ctx.failed_controls)
    va, whya = verdict_of(gain, f"faster than NoOpenMP by more than {100 * m:.1f}%")
    vb, whyb = verdict_of(best, "NoTaskingFor faster than the other two")
    parts = [Part(va, whya, table(["comparison", "claim", interval_column("speedup", gain), "result"], case_rows(gain))),
             Part(vb, whyb, table(["comparison", "claim", interval_column("time ratio", best), "result"], case_rows(best)))]
    if mr.max_threads < 4:
        parts.append(Part(UNTESTABLE, f"needs 4 or more threads (past 3); the data go to {mr.max_threads}"))
    else:
        stop = []
        mm = ctx.margin(TIME_MARGIN)
        for scene in mr.scenes():
            for c in mr.compilers():
                for v in NOTASKING:
                    b3, bm = mr.pair_ms(scene, c, (v, 3), (v, mr.max_threads))
                    if b3 and bm:  # no faster with more threads: bm / b3 above 1 - margin
                        stop.append(greater_than(bm, b3, 1 - TIME_MARGIN, 1 - mm,
                                                 f"{scene} {c} {v}, {mr.max_threads} vs 3 thr.", (scene, c),
                                                 f"time ratio > {1 - TIME_MARGIN:.3f}"))
        decide(stop, ctx.failed_controls)
        vc, whyc = verdict_of(stop, "no faster past 3 threads")
        parts.append(Part(vc, whyc, table(["comparison", "claim", interval_column("time ratio", stop), "result"],
                                          case_rows(stop))))
    return parts


def timed_out_case(cell: dict, base: Sequence[float], label: str, group: tuple) -> Case:
    """Claim 7a where a cell timed out: each of its samples bounds the cell's time from below
    (a finished one by its time, a timed-out one by its time-out over its builds). The
    smallest bound against the top of the base median's interval supports the regression where
    it is REGRESSION times or more, from REGRESSION_SAMPLES samples at least (one sample
    alone could be a stall of the host); no test, no contradiction."""
    bounds = [s["value"] if s.get("status") == "ok" else s.get("build_ms_mean_lower_bound") or 0.0
              for s in cell.get("samples", []) if s.get("status") in ("ok", "timed_out")]
    bound = min(bounds)
    lo, hi = stats.median_ci(base)
    top = hi if hi == hi else max(base)
    case = Case(label + " / NoOpenMP (timed out)", group, bound / stats.median(base), (bound / top, math.inf),
                threshold=f">= {REGRESSION:g}x slower")
    case.fixed = SUPPORT if bound / top >= REGRESSION and len(bounds) >= REGRESSION_SAMPLES else UNDECIDED
    case.note = (f"a lower bound, the smallest of {len(bounds)} sample{'s' * (len(bounds) != 1)}: timed out after "
                 f"{cell.get('timeout_s', 0):.0f} s")
    if len(bounds) < REGRESSION_SAMPLES:
        case.note += f"; fewer than {REGRESSION_SAMPLES} samples"
    return case


def claim7(ctx: Context) -> list[Part]:
    mr = ctx.mr
    if mr.max_threads < 2:
        return [Part(UNTESTABLE, "needs 2 or more threads (the nested region has one thread otherwise)")] * 2
    gcc, clang = [], []
    for scene in mr.scenes():
        for c in mr.compilers():
            base = mr.build_ms(scene, c, BASE, 1)
            for t in mr.threads(scene, c):
                if t < 2 or not base:
                    continue
                b, base_t = mr.pair_ms(scene, c, ("ParallelFor", t), (BASE, 1))
                to = mr.timed_out(scene, c, "ParallelFor", t)
                label = f"{scene} {c} ParallelFor, {t} thr."
                if c == "gcc":
                    if b and not to:
                        case = greater_than(b, base_t, max(REGRESSION, 1 + ctx.margin(0)), REGRESSION,
                                            label + " / NoOpenMP", (scene, c), f">= {REGRESSION:g}x slower")
                        if len(b) < REGRESSION_SAMPLES:
                            case.fixed, case.note = UNDECIDED, f"{len(b)} samples, fewer than {REGRESSION_SAMPLES}"
                        gcc.append(case)
                    elif to:  # timed out, perhaps after finished samples: the samples' bounds decide
                        gcc.append(timed_out_case(to, base, label, (scene, c)))
                elif c == "clang":
                    b, tasks = mr.pair_ms(scene, c, ("ParallelFor", t), ("Tasks", t))
                    if not (b and tasks):
                        continue
                    wide = ctx.margin(IN_LINE)
                    clang.append(between(b, tasks, 1 - IN_LINE, 1 + IN_LINE, 1 - wide, 1 + wide, label + " / Tasks",
                                         (scene, c), f"within +/-{100 * IN_LINE:g}% of Tasks"))
    decide(gcc, ctx.failed_controls)
    decide(clang, ctx.failed_controls)
    va, whya = verdict_of(gcc, f"at least {REGRESSION:g}x slower than NoOpenMP")
    vb, whyb = verdict_of(clang, f"within +/-{100 * IN_LINE:g}% of Tasks")
    return [Part(va, whya, table(["comparison", "claim", interval_column("time ratio", gcc), "result"], case_rows(gcc))),
            Part(vb, whyb, table(["comparison", "claim", interval_column("time ratio", clang), "result"], case_rows(clang)))]


def claim8(ctx: Context) -> list[Part]:
    mr = ctx.mr
    m = ctx.margin(NOTEWORTHY)
    cases = []
    for scene in mr.scenes():
        for c in mr.compilers():
            for v in mr.variants():
                if v == BASE:
                    continue
                b, base = mr.pair_ms(scene, c, (v, 1), (BASE, 1))
                if not base or not b:
                    continue
                case = between(b, base, 1 + m, 1 + SMALL_COST, 1 + NOTEWORTHY, 1 + max(SMALL_COST, m),
                               f"{scene} {c} {v}, 1 thr.", (scene, c),
                               f"slower by {100 * NOTEWORTHY:g}% to {100 * SMALL_COST:g}%")
                cases.append(case)
    decide(cases, ctx.failed_controls)
    v, why = verdict_of(cases, f"each variant slower than NoOpenMP at 1 thread by more than {100 * m:.1f}% and less "
                               f"than {100 * SMALL_COST:g}%")
    return [Part(v, why, table(["comparison", "claim", interval_column("time ratio", cases), "result"], case_rows(cases)))]


def trees_of(mr: resultslib.MachineResults, scene: str) -> tuple[set, set, list]:
    """(variants, tree hashes, SAHs) over every valid build and render sample of one scene."""
    variants, hashes, sahs = set(), set(), []
    for cell in list(mr.builds.values()) + list(mr.renders.values()):
        if cell["scene"] != scene:
            continue
        for smp in resultslib.valid_samples(cell):
            rep = smp["report"]
            sah = rep.get("sah", (rep.get("build") or {}).get("sah"))
            if sah is not None:
                sahs.append(sah)
                variants.add(cell["variant"])
            if rep.get("tree_hash"):
                hashes.add(rep["tree_hash"])
    return variants, hashes, sahs


def claim9(ctx: Context) -> list[Part]:
    """Deterministic, so any result set can test it: every set of the machine (the study's and
    those beyond the paper) whose scene was built by more than one variant. A scene built by
    one variant alone compares nothing and is listed, not counted."""
    rows, bad, tested, sets = [], 0, 0, []
    for rs in resultslib.every_set(ctx.mr):
        scenes = sorted(set(rs.scenes()) | set(rs.scenes("render")), key=lambda s: -(rs.triangles(s) or 0))
        for scene in scenes:
            variants, hashes, sahs = trees_of(rs, scene)
            if not sahs:
                continue
            spread = (max(sahs) - min(sahs)) / max(abs(min(sahs)), 1e-300)
            if len(variants) < 2:
                result = f"not compared (only {', '.join(sorted(variants))})"
            else:
                ok = len(hashes) <= 1 and spread <= SAH_MARGIN
                tested += 1
                bad += not ok
                result = "equal" if ok else "DIFFER"
                if rs.preset not in sets:
                    sets.append(rs.preset)
            rows.append([rs.preset, scene, len(variants), len(sahs), len(hashes), f"{min(sahs):.6f}", f"{spread:.1e}",
                         result])
    lines = table(["result set", "scene", "variants", "trees (samples)", "distinct tree_hash", "SAH",
                   "relative SAH spread", "result"], rows)
    if not rows:
        return [Part(INCONCLUSIVE, "no finished samples", lines)]
    if not tested:
        return [Part(UNTESTABLE, "needs a scene built by more than one variant; every result set of this machine "
                                 "built each scene with one variant only", lines)]
    return [Part(HOLDS if bad == 0 else FAILS,
                 f"{tested - bad} of {tested} scenes of the result sets {', '.join(sets)}: one tree and an SAH within "
                 f"{100 * SAH_MARGIN:g}% over every variant, compiler, thread count and sample (deterministic: tree "
                 f"hashes)", lines)]


CLAIMS = [
    (1, ["Tasking speeds the build up 3-5x on 8 threads"],
     "\"Up to 5 times faster than the single thread result on our 8-core setup\" (section 5)", claim1),
    (2, ["Per-axis tasks add to TaskingOnly"],
     "\"the additional task parallelization of the object and spatial axis searches ... is able to provide some "
     "additional benefits\" (section 5)", claim2),
    (3, ["Tasks and Taskloop perform the same"],
     "\"only a non-significant difference between using plain tasks (Tasks and NoTaskingTasks) or using the taskloop "
     "directive (Taskloop and NoTaskingTaskloop)\" (section 5)", claim3),
    (4, ["Scaling is logarithmic", "Scaling stops near 10-20 threads on a many-core machine"],
     "\"the scaling is logarithmic ... on a heavily multi-threaded machine scaling almost completely stops between 10 "
     "and 20 threads\" (section 6, figure 8)", claim4),
    (5, ["Tasks/Taskloop make the node order nondeterministic", "... and render time slightly worse",
         "... and render time more variable", "... because their node order costs cache misses (cache-model replay)",
         "... and a depth-first relayout removes the render-time difference (causal test)"],
     "\"particularly noticeable for the Tasks and Taskloop variants ... a minor increase in the average and variation "
     "of the rendering time\" (section 6, figure 9)", claim5),
    (6, ["NoTasking* give a moderate gain", "... with a lead for NoTaskingFor", "... and do not scale past 3 threads"],
     "\"a moderate gain from only parallelizing the object and spatial split axis searches, with a minor lead for the "
     "NoTaskingFor variant ... none of these approaches scale beyond three threads\" (section 6)", claim6),
    (7, ["Nested ParallelFor regresses badly with gcc", "... but is in line with Tasks with clang"],
     "\"when using the clang compiler, it works well to create nested parallel regions ... the gcc implementations "
     "experience dramatic regressions by several times the baseline\" (section 6, figures 6 and 7)", claim7),
    (8, ["Every OpenMP variant costs a little at 1 thread"],
     "\"If the code is serialized, i.e., only a single thread is being used, effectively all variants have a small "
     "but noteworthy penalty\" (section 6)", claim8),
    (9, ["The tree's quality is not reduced"],
     "Parallelism only reorders nodes (section 6): the same tree, so the same SAH, from every variant", claim9),
]
