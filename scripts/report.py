#!/usr/bin/env python3
"""RESULTS/REPORT.md from the stored sweep results alone: for each claim of the paper (split
into its parts where they need different data) a verdict that says what the data can show:

  holds            every comparison that decides it lies on the claimed side
  does not hold    some comparison lies on the other side, or inside the equivalence margin
  inconclusive     neither, at the precision reached (the report says what would decide it)
  cannot be tested on this machine   it needs more threads (or a device) than the data have

How (see "Method" in the report): every sample is one process; two cells are compared by the
Hodges-Lehmann ratio of their samples with its distribution-free 95% interval; a comparison is
decided by one-sided Mann-Whitney tests against the claim's threshold: a claim holds when every
comparison's test supports it at 5% (an intersection-union test: no correction is needed) and
fails when one comparison's test against it is significant after Holm's correction over the
claim's comparisons; equality claims need an equivalence test (TOST) against a stated margin.
No effect smaller than the machine's noise floor (two identical arms of one binary,
interleaved) is called a difference. Null controls (the base split in halves; renders
of trees identical to the base's) must pass, or the verdicts resting on them are inconclusive.

Usage: report.py [--results results] [--out results/REPORT.md] [--preset auto|NAME]"""
from __future__ import annotations

import argparse
import datetime
import math
import os
import sys
from dataclasses import dataclass, field

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from sbvhlib import beyond as beyondlib  # noqa: E402
from sbvhlib import host_speed  # noqa: E402
from sbvhlib import model as modellib  # noqa: E402
from sbvhlib import results as resultslib  # noqa: E402
from sbvhlib import stats  # noqa: E402
from sbvhlib import variants as registry  # noqa: E402
from sbvhlib import work_counts  # noqa: E402
from sbvhlib.files import read_json, write_text_atomic  # noqa: E402
from sbvhlib.markdown import table  # noqa: E402
from sbvhlib.paths import ROOT  # noqa: E402

BASE = registry.BASE_VARIANT
NOTASKING = registry.group("axis-only")  # the variants that parallelise only the axis searches

ALPHA = 0.05
TIME_MARGIN = 0.05        # two times are "the same" within +-5% (or the noise floor, if larger)
GAIN_MARGIN = 0.05        # a "gain" or an "addition" must exceed 5% (or the noise floor)
RENDER_MARGIN = 0.02      # "slightly" slower renders: beyond 2% (or the render noise)
SMALL_COST = 0.25         # claim 8: "a small penalty" is below +25%
NOTEWORTHY = 0.01         # ... and "noteworthy" above +1% (claim 6b: a "minor lead" too)
IN_LINE = 0.25            # claim 7: clang's ParallelFor "in line with" Tasks: within +-25%
REGRESSION = 2.0          # claim 7: gcc's "dramatic regressions by several times": at least 2x
SPEEDUP_8 = 3.0           # claim 1: at least 3x at 8 threads
SAH_MARGIN = 0.001        # claim 9: SAH within 0.1%
LOCALITY_MARGIN = 0.01    # claim 5d: a node order "costs misses" when they rise by more than 1%
LOCALITY_CACHE = "gpu"    # claim 5d judges the GPU-like cache model (the paper rendered on a GPU) ...
LOCALITY_LEVEL = "l1"     # ... at its first level; every level and model is in the table
SUPERLINEAR = 1.10        # plausibility: a speedup above 1.1 x threads
FIT_PRECISION = 0.10      # claim 4 fits medians known to +/-10% or better

HOLDS, FAILS, INCONCLUSIVE, UNTESTABLE = "holds", "does not hold", "inconclusive", "cannot be tested on this machine"
SUPPORT, CONTRA, UNDECIDED = "supports", "contradicts", "undecided"


def _bracket(ci):
    return f"[{ci[0]:.3f}, {'inf' if math.isinf(ci[1]) else f'{ci[1]:.3f}'}]"


def fmt_ratio(r, ci):
    return "n/a" if r != r else f"{r:.3f} {_bracket(ci)}"


def fmt_interval(ci):
    return "n/a" if ci[0] != ci[0] else _bracket(ci)


def fmt_p(p):
    if p != p:
        return "n/a"
    return f"{p:.3f}" if p >= 0.001 else f"{p:.1e}"


# ---------------------------------------------------------------- comparisons

@dataclass
class Case:
    """One comparison that decides part of a claim: a ratio of two cells' times, its interval,
    and the tests for and against the claim (p values before Holm)."""
    label: str
    group: tuple | None          # (scene, compiler) whose null control it rests on
    estimate: float
    ci: tuple
    support: list = field(default_factory=list)   # p values that must all be small to support
    contra: list = field(default_factory=list)    # p values any of which small contradicts
    threshold: str = ""
    result: str = UNDECIDED
    note: str = ""
    fixed: str | None = None     # a result known without a test (deterministic data, lower bounds)


# Two thresholds per comparison: calling a difference needs it beyond the noise floor as well
# as the claim's margin (the support of a directional claim, the contradiction of an
# equality), while calling no difference, or the other side, uses the claim's own stated
# margin (the contradiction of a directional claim, the support of an equality). Between
# them lies what the machine cannot resolve: inconclusive, never "does not hold".

def greater_than(num, den, t_support, t_contra, label, group, what="") -> Case:
    """The claim num/den > t: supported when the data show it above t_support (>= t_contra),
    contradicted when they show it below t_contra."""
    r, ci = stats.ratio(num, den)
    return Case(label, group, r, ci, [stats.shifted_p(num, den, t_support, "greater")],
                [stats.shifted_p(num, den, t_contra, "less")], what or f"> {t_contra:.3g}")


def between(num, den, lo, hi, lo_contra, hi_contra, label, group, what="") -> Case:
    """The claim lo < num/den < hi (an equality when lo = 1 - m, hi = 1 + m): supported by
    both one-sided tests (TOST), contradicted when the data show it below lo_contra (<= lo)
    or above hi_contra (>= hi)."""
    r, ci = stats.ratio(num, den)
    return Case(label, group, r, ci, [stats.shifted_p(num, den, lo, "greater"), stats.shifted_p(num, den, hi, "less")],
                [stats.shifted_p(num, den, lo_contra, "less"), stats.shifted_p(num, den, hi_contra, "greater")],
                what or f"in [{lo:.3g}, {hi:.3g}]")


def decide(cases: list[Case], failed_controls: set) -> None:
    """Each case supports the claim when all its support tests are significant at ALPHA, and
    contradicts it when one of its contra tests is after Holm's correction over every contra
    test of the claim. The two sides differ because the verdicts do: a claim holds only when
    every comparison supports it (an intersection-union test, whose error stays at ALPHA with
    no correction, Berger 1982; correcting would make a claim harder to show the more scenes
    test it), while one comparison is enough to contradict it, so those tests share one
    family-wise ALPHA."""
    tested = [c for c in cases if c.fixed is None]
    against = stats.holm([p for c in tested for p in c.contra])
    i = 0
    for c in tested:
        k = against[i:i + len(c.contra)]
        i += len(c.contra)
        if c.support and all(p == p and p < ALPHA for p in c.support):
            c.result = SUPPORT
        elif any(p == p and p < ALPHA for p in k):
            c.result = CONTRA
        else:
            c.result = UNDECIDED
    for c in cases:
        if c.fixed is not None:
            c.result = c.fixed
        if "*" in failed_controls and c.result != UNDECIDED:
            c.note = (c.note + "; " if c.note else "") + f"was {c.result}, but the noise floor is unknown"
            c.result = UNDECIDED
        elif c.group in failed_controls and c.result != UNDECIDED:
            c.note = (c.note + "; " if c.note else "") + f"was {c.result}, but the null control of {'/'.join(c.group)} failed"
            c.result = UNDECIDED


def verdict_of(cases: list[Case], claim_text: str) -> tuple[str, str]:
    if not cases:
        return INCONCLUSIVE, "no comparison could be made from these data"
    con = [c for c in cases if c.result == CONTRA]
    sup = [c for c in cases if c.result == SUPPORT]
    und = [c for c in cases if c.result == UNDECIDED]
    if con:
        names = ", ".join(c.label for c in con[:4]) + (f" and {len(con) - 4} more" if len(con) > 4 else "")
        return FAILS, f"{len(con)} of {len(cases)} comparisons contradict it ({names})"
    if not und:
        return HOLDS, f"all {len(cases)} comparisons support it ({claim_text})"
    widths = [max(c.estimate - c.ci[0], c.ci[1] - c.estimate) / c.estimate for c in und
              if c.estimate == c.estimate and not math.isinf(c.ci[1]) and c.estimate > 0]
    need = f"; their intervals are up to +/-{100 * max(widths):.1f}% wide" if widths else \
        "; too few samples for an interval (at least 6 per cell)"
    return INCONCLUSIVE, f"{len(sup)} of {len(cases)} comparisons support it, {len(und)} undecided{need}"


def case_rows(cases: list[Case]):
    return [[c.label, c.threshold, fmt_ratio(c.estimate, c.ci), c.result + (f" ({c.note})" if c.note else "")]
            for c in cases]


# ---------------------------------------------------------------- the machine's noise and controls

@dataclass
class Context:
    mr: resultslib.MachineResults
    floor: float = 0.0                 # the noise floor: smallest effect called a difference
    floor_text: str = "no noise arms measured: floor taken as 0"
    render_floor: float = 0.0
    failed_controls: set = field(default_factory=set)
    failed_render_controls: set = field(default_factory=set)
    control_lines: list = field(default_factory=list)

    def margin(self, m):
        """The smallest effect called a difference: the claim's margin, or the noise floor if
        larger. An unknown floor (too few noise samples) makes every comparison inconclusive
        through the "*" control (measure_noise); the thresholds only need to stay finite."""
        return max(m, self.floor if math.isfinite(self.floor) else 0.5)


def measure_noise(ctx: Context) -> list[str]:
    arms = [a for a in ctx.mr.noise_arms() if a]
    lines = []
    if len(arms) >= 2:
        r, ci = stats.ratio(arms[0], arms[1])
        n0 = ctx.mr.noise[0]
        if math.isinf(ci[1]):
            ctx.floor = float("inf")
            ctx.failed_controls.add("*")
            ctx.failed_render_controls.add("*")
            ctx.floor_text = (f"too few samples for an interval ({len(arms[0])} and {len(arms[1])}); every difference "
                              f"is inconclusive")
        else:
            ctx.floor = max(1 - ci[0], ci[1] - 1)
            ctx.floor_text = (f"{100 * ctx.floor:.1f}% (two arms of {n0['variant']} {n0['compiler']} on {n0['scene']}, "
                              f"{len(arms[0])} and {len(arms[1])} samples, interleaved: ratio {fmt_ratio(r, ci)})")
        lines.append(f"Noise floor: {ctx.floor_text}. No effect smaller than it is called a difference.")
    else:
        lines.append("Noise floor: not measured (no noise arms in this result set); no floor is applied.")
    return lines


def null_controls(ctx: Context) -> None:
    mr = ctx.mr
    rows, cases = [], []
    for scene in mr.scenes():
        for c in mr.compilers():
            rs = mr.build_rounds(scene, c, BASE, 1)
            odd = [v for r, v in rs if (r or 0) % 2]
            even = [v for r, v in rs if not (r or 0) % 2]
            if not odd or not even:
                continue
            r, ci = stats.ratio(odd, even)
            case = Case(f"{BASE} {scene} {c}: odd / even rounds", (scene, c), r, ci)
            # A control fails when the halves differ: a two-sided test, Holm-corrected below.
            p_diff = min(1.0, 2 * min(stats.shifted_p(odd, even, 1.0, "greater"), stats.shifted_p(odd, even, 1.0, "less")))
            cases.append((case, p_diff, len(odd), len(even)))
    adj = stats.holm([p for _, p, _, _ in cases])
    for (case, p, n1, n2), pa in zip(cases, adj):
        failed = pa == pa and pa < ALPHA
        if failed:
            ctx.failed_controls.add(case.group)
        rows.append([case.label, f"{n1} / {n2}", fmt_ratio(case.estimate, case.ci), fmt_p(pa),
                     "FAILED" if failed else "passed"])
    # renders of trees identical to the base's
    rrows, rcases = [], []
    for scene in mr.scenes("render"):
        for c in mr.render_compilers(scene):
            base = mr.render_groups(scene, c, BASE)
            for v in NOTASKING:
                g = mr.render_groups(scene, c, v)
                if base and g:
                    rcases.append(((scene, c), v, g, base))
    level = 1 - ALPHA / max(1, len(rcases))  # Bonferroni: the bootstrap gives intervals, not p values
    widths = []
    for group, v, g, base in rcases:
        n1, n2 = len(g), len(base)
        r, ci = stats.hierarchical_ratio(g, base, level)
        failed = not (ci[0] <= 1 <= ci[1])
        widths.append(max(1 - ci[0], ci[1] - 1))
        if failed:
            ctx.failed_render_controls.add(group)
        rrows.append([f"{v} / {BASE} renders, {group[0]} {group[1]}", f"{n1} / {n2} fresh builds",
                      fmt_ratio(r, ci), "FAILED" if failed else "passed"])
    ctx.render_floor = max(widths) if widths else 0.0
    lines = []
    if rows:
        lines += [f"{BASE} split by round parity (the same cell, so the halves must not differ; two-sided "
                  f"Mann-Whitney, Holm over the scenes x compilers):", ""]
        lines += table(["control", "samples", "ratio [95% interval]", "p (Holm)", "result"], rows) + [""]
    if rrows:
        lines += [f"Renders of the axis-only variants' trees, which are {BASE}'s bit for bit (hierarchical "
                  f"bootstrap, {100 * (1 - ALPHA)}% family-wise intervals): the ratio must include 1.", ""]
        lines += table(["control", "samples", "time ratio [interval]", "result"], rrows) + [""]
        lines += [f"Render noise floor: {100 * ctx.render_floor:.1f}% (the widest distance from 1 of these intervals); "
                  f"no render-time effect smaller than it is called a difference.", ""]
    if not rows and not rrows:
        lines += ["No null control could be computed (too few samples or no renders).", ""]
    ctx.control_lines = lines


# ---------------------------------------------------------------- the claims

@dataclass
class Part:
    """A claim or one of its parts, judged on one machine."""
    verdict: str
    why: str
    lines: list = field(default_factory=list)


def tasking_variants(mr):
    return [v for v in ("TaskingOnly", "Tasks", "Taskloop") if v in mr.variants()]


def claim1(ctx):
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
            if t >= 8:
                cases.append(greater_than(base, best[1], max(SPEEDUP_8, 1 + ctx.margin(0)), SPEEDUP_8,
                                          f"{scene} {c} {best[0]} at 8 threads", (scene, c), f"speedup >= {SPEEDUP_8:g}x"))
            else:
                r, ci = stats.ratio(base, best[1])
                context.append([scene, c, t, best[0], fmt_ratio(r, ci)])
    if t < 8:
        return [Part(UNTESTABLE, f"needs 8 threads; the data go to {t}",
                     ["Context, the fastest tasking variant at the most threads measured:", ""] +
                     table(["scene", "compiler", "threads", "variant", "speedup over NoOpenMP [95% interval]"], context))]
    decide(cases, ctx.failed_controls)
    v, why = verdict_of(cases, f"speedup >= {SPEEDUP_8:g}x")
    return [Part(v, why, table(["comparison", "claim", "speedup [95% interval]", "result"], case_rows(cases)))]


def claim2(ctx):
    mr = ctx.mr
    t = min(8, mr.max_threads)
    cases, rows = [], []
    m = ctx.margin(GAIN_MARGIN)
    for scene in mr.scenes():
        for c in mr.compilers():
            ref = mr.build_ms(scene, c, "TaskingOnly", t)
            for v in ("Tasks", "Taskloop"):
                b = mr.build_ms(scene, c, v, t)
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
    return [Part(v, why, table(["comparison", "claim", "ratio [95% interval]", "result"], case_rows(cases)))]


def claim3(ctx):
    mr = ctx.mr
    m = ctx.margin(TIME_MARGIN)
    cases = []
    for scene in mr.scenes():
        for c in mr.compilers():
            for t in mr.threads(scene, c):
                if t < 2:
                    continue
                for a, b in (("Tasks", "Taskloop"), ("NoTaskingTasks", "NoTaskingTaskloop")):
                    xa, xb = mr.build_ms(scene, c, a, t), mr.build_ms(scene, c, b, t)
                    if xa and xb:
                        cases.append(between(xa, xb, 1 - TIME_MARGIN, 1 + TIME_MARGIN, 1 - m, 1 + m,
                                             f"{scene} {c} {a} / {b}, {t} thr.", (scene, c),
                                             f"within +/-{100 * TIME_MARGIN:g}%"))
    if mr.max_threads < 2:
        return [Part(UNTESTABLE, "needs 2 or more threads")]
    decide(cases, ctx.failed_controls)
    v, why = verdict_of(cases, f"the same within +/-{100 * TIME_MARGIN:g}% (equivalence test)")
    return [Part(v, why, table(["pair", "claim", "time ratio [95% interval]", "result"], case_rows(cases)))]


def claim4(ctx):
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


def order_summary(mr):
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


def claim5(ctx):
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


def misses_per_ray(loc):
    return resultslib.misses_per_ray(loc, LOCALITY_CACHE, LOCALITY_LEVEL)


def locality_part(mr):
    """Claim 5d, deterministic: the cache-model replay of every fresh build's rays (sbvh
    render --locality). Each build's count is exact for its node order, so the fresh builds'
    range is the whole uncertainty; no test is needed or done."""
    cases, rows = [], []
    for scene in mr.scenes("render"):
        for c in mr.render_compilers(scene):
            base = [misses_per_ray(x) for x in mr.render_locality(scene, c, BASE)]
            base = [x for x in base if x is not None]
            if not base:
                continue
            b = stats.median(base)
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
                if v not in ("Tasks", "Taskloop") or not b:
                    continue
                ratios = sorted(x / b for x in per if x is not None)
                if not ratios:
                    continue
                case = Case(f"{scene}, trees by {c}: {v} / {BASE}", (scene, c), stats.median(ratios),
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
             f"Judged: {LOCALITY_CACHE} {LOCALITY_LEVEL} misses per ray of Tasks and Taskloop against {BASE}'s; "
             f"the interval column is the fresh builds' range:", "",
             *table(["comparison", "claim", "ratio [min, max]", "result"], case_rows(cases))]
    if not cases:
        return Part(INCONCLUSIVE, "no locality data: the render cells were measured without --locality (rerun the "
                                  "render sweep)" if mr.renders else "no render results", lines if rows else [])
    v, why = verdict_of(cases, f"more {LOCALITY_CACHE} {LOCALITY_LEVEL} misses per ray in every fresh build")
    return Part(v, why + " (deterministic: exact counts of a cache model, not a timing)", lines)


def relayout_part(ctx, m, levels):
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
                case.note = f"own order {fmt_ratio(r_own, ci_own)}; relaid out, family-wise {fmt_interval(wide)}"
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


def claim6(ctx):
    mr = ctx.mr
    if mr.max_threads < 2:
        return [Part(UNTESTABLE, "needs 2 or more threads")] * 3
    tq = min(3, mr.max_threads)
    m = ctx.margin(GAIN_MARGIN)
    gain, best = [], []
    for scene in mr.scenes():
        for c in mr.compilers():
            base = mr.build_ms(scene, c, BASE, 1)
            for v in NOTASKING:
                b = mr.build_ms(scene, c, v, tq)
                if base and b:
                    gain.append(greater_than(base, b, 1 + m, 1 + GAIN_MARGIN, f"{scene} {c} {v}, {tq} thr.",
                                             (scene, c), f"NoOpenMP / {v} > {1 + GAIN_MARGIN:.3f}"))
            f = mr.build_ms(scene, c, "NoTaskingFor", tq)
            for v in NOTASKING:
                b = mr.build_ms(scene, c, v, tq)
                if v != "NoTaskingFor" and f and b:
                    best.append(greater_than(b, f, 1 + ctx.margin(NOTEWORTHY), 1 + NOTEWORTHY,
                                             f"{scene} {c} {v} / NoTaskingFor, {tq} thr.", (scene, c),
                                             f"> {1 + NOTEWORTHY:.3f}"))
    decide(gain, ctx.failed_controls)
    decide(best, ctx.failed_controls)
    va, whya = verdict_of(gain, f"faster than NoOpenMP by more than {100 * m:.1f}%")
    vb, whyb = verdict_of(best, "NoTaskingFor faster than the other two")
    parts = [Part(va, whya, table(["comparison", "claim", "speedup [95% interval]", "result"], case_rows(gain))),
             Part(vb, whyb, table(["comparison", "claim", "time ratio [95% interval]", "result"], case_rows(best)))]
    if mr.max_threads < 4:
        parts.append(Part(UNTESTABLE, f"needs 4 or more threads (past 3); the data go to {mr.max_threads}"))
    else:
        stop = []
        mm = ctx.margin(TIME_MARGIN)
        for scene in mr.scenes():
            for c in mr.compilers():
                for v in NOTASKING:
                    b3, bm = mr.build_ms(scene, c, v, 3), mr.build_ms(scene, c, v, mr.max_threads)
                    if b3 and bm:  # no faster with more threads: bm / b3 above 1 - margin
                        stop.append(greater_than(bm, b3, 1 - TIME_MARGIN, 1 - mm,
                                                 f"{scene} {c} {v}, {mr.max_threads} vs 3 thr.", (scene, c),
                                                 f"time ratio > {1 - TIME_MARGIN:.3f}"))
        decide(stop, ctx.failed_controls)
        vc, whyc = verdict_of(stop, "no faster past 3 threads")
        parts.append(Part(vc, whyc, table(["comparison", "claim", "time ratio [95% interval]", "result"], case_rows(stop))))
    return parts


def claim7(ctx):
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
                b = mr.build_ms(scene, c, "ParallelFor", t)
                tasks = mr.build_ms(scene, c, "Tasks", t)
                to = mr.timed_out(scene, c, "ParallelFor", t)
                label = f"{scene} {c} ParallelFor, {t} thr."
                if c == "gcc":
                    if b and not to:
                        gcc.append(greater_than(b, base, max(REGRESSION, 1 + ctx.margin(0)), REGRESSION,
                                                label + " / NoOpenMP", (scene, c), f">= {REGRESSION:g}x slower"))
                    elif to:  # timed out, perhaps after finished samples: the bound decides
                        bound = to.get("build_ms_mean_lower_bound") or 0
                        lo, hi = stats.median_ci(base)
                        top = hi if hi == hi else max(base)
                        case = Case(label + " / NoOpenMP (timed out)", (scene, c), bound / stats.median(base),
                                    (bound / top, math.inf), threshold=f">= {REGRESSION:g}x slower")
                        case.fixed = SUPPORT if bound / top >= REGRESSION else UNDECIDED
                        case.note = f"a lower bound: timed out after {to.get('timeout_s', 0):.0f} s"
                        gcc.append(case)
                elif c == "clang" and b and tasks:
                    wide = ctx.margin(IN_LINE)
                    clang.append(between(b, tasks, 1 - IN_LINE, 1 + IN_LINE, 1 - wide, 1 + wide, label + " / Tasks",
                                         (scene, c), f"within +/-{100 * IN_LINE:g}% of Tasks"))
    decide(gcc, ctx.failed_controls)
    decide(clang, ctx.failed_controls)
    va, whya = verdict_of(gcc, f"at least {REGRESSION:g}x slower than NoOpenMP")
    vb, whyb = verdict_of(clang, f"within +/-{100 * IN_LINE:g}% of Tasks")
    return [Part(va, whya, table(["comparison", "claim", "time ratio [95% interval]", "result"], case_rows(gcc))),
            Part(vb, whyb, table(["comparison", "claim", "time ratio [95% interval]", "result"], case_rows(clang)))]


def claim8(ctx):
    mr = ctx.mr
    m = ctx.margin(NOTEWORTHY)
    cases = []
    for scene in mr.scenes():
        for c in mr.compilers():
            base = mr.build_ms(scene, c, BASE, 1)
            for v in mr.variants():
                b = mr.build_ms(scene, c, v, 1)
                if v == BASE or not base or not b:
                    continue
                case = between(b, base, 1 + m, 1 + SMALL_COST, 1 + NOTEWORTHY, 1 + max(SMALL_COST, m),
                               f"{scene} {c} {v}, 1 thr.", (scene, c),
                               f"slower by {100 * NOTEWORTHY:g}% to {100 * SMALL_COST:g}%")
                cases.append(case)
    decide(cases, ctx.failed_controls)
    v, why = verdict_of(cases, f"each variant slower than NoOpenMP at 1 thread by more than {100 * m:.1f}% and less "
                               f"than {100 * SMALL_COST:g}%")
    return [Part(v, why, table(["comparison", "claim", "time ratio [95% interval]", "result"], case_rows(cases)))]


def claim9(ctx):
    mr = ctx.mr
    rows, bad = [], 0
    for scene in sorted(set(mr.scenes()) | set(mr.scenes("render")), key=lambda s: -(mr.triangles(s) or 0)):
        hashes, sahs = set(), []
        for cell in list(mr.builds.values()) + list(mr.renders.values()):
            if cell["scene"] != scene:
                continue
            for smp in resultslib.valid_samples(cell):
                rep = smp["report"]
                sah = rep.get("sah", (rep.get("build") or {}).get("sah"))
                if sah is not None:
                    sahs.append(sah)
                if rep.get("tree_hash"):
                    hashes.add(rep["tree_hash"])
        if not sahs:
            continue
        spread = (max(sahs) - min(sahs)) / max(abs(min(sahs)), 1e-300)
        ok = len(hashes) <= 1 and spread <= SAH_MARGIN
        bad += not ok
        rows.append([scene, len(sahs), len(hashes), f"{min(sahs):.6f}", f"{spread:.1e}", "equal" if ok else "DIFFER"])
    lines = table(["scene", "trees (samples)", "distinct tree_hash", "SAH", "relative SAH spread", "result"], rows)
    if not rows:
        return [Part(INCONCLUSIVE, "no finished samples", lines)]
    return [Part(HOLDS if bad == 0 else FAILS,
                 f"{len(rows) - bad} of {len(rows)} scenes: one tree and an SAH within {100 * SAH_MARGIN:g}% over every "
                 f"variant, compiler, thread count and sample (deterministic: tree hashes)", lines)]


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


# ---------------------------------------------------------------- the report

@dataclass
class Judged:
    number: int
    part: int
    title: str
    paper: str
    per_machine: list   # (MachineResults, Part)

    @property
    def key(self):
        return f"{self.number}" + (chr(ord("a") + self.part) if self.part is not None else "")

    def overall(self):
        testable = [(mr, p) for mr, p in self.per_machine if p.verdict != UNTESTABLE]
        pool = testable or self.per_machine
        if not pool:
            return UNTESTABLE, "no results"
        mr, p = max(pool, key=lambda x: x[0].max_threads)
        verdicts = {q.verdict for _, q in testable}
        if len(verdicts) > 1:
            return p.verdict, f"on {mr.name}, the machine with the most threads that can test it: {p.why}; other machines differ"
        return p.verdict, p.why + (f" (on {mr.name})" if len(self.per_machine) > 1 else "")


def plausibility(mr, floor):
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


def probe_lines(cells) -> list[str]:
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


def machine_section(mr, ctx):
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


def measure_noise_lines(ctx):
    return [f"- noise floor: {ctx.floor_text}"]


def figure_links(results_root, out_path):
    fig_dir = os.path.join(results_root, "figures")
    if not os.path.isdir(fig_dir):
        return ["(no figures yet: run `make figures`)", ""]
    rel = os.path.relpath(fig_dir, os.path.dirname(os.path.abspath(out_path)))
    names = sorted(f for f in os.listdir(fig_dir) if f.endswith(".png") or f == "speedup.md")
    return [f"- [{f}]({rel}/{f})" for f in names] + [""]


# ---------------------------------------------------------------- the Embree row (no verdict)

def embree_section(machines) -> list[str]:
    """Embree beside the variants (README "The Embree row"): read from the results' baseline
    cells, which no verdict above sees."""
    lines = ["Embree 3 (`tools/embree/sbvh-embree`) is the row a user would pick instead of the project: `rtcBuildBVH` "
             "with its high-quality (spatial split) settings, binary, max leaf 8, our SAH costs and reference slack, "
             "timed like a variant's build and its binary tree costed with our SAH formula; and Embree's own CPU ambient "
             "occlusion on the renderer's rays. It is no variant of the paper and enters no verdict. Not like for like: "
             "Embree's time leaves out converting its nodes into our tree (our builder's includes making its tree and "
             "its statistics), Embree splits with its own binned heuristics and leaf rules and caps its threads at the "
             "machine's; its AO traverses its own wide BVH with SIMD on the CPU, a ceiling for rays/s and no measure of "
             "our trees.", ""]
    with_row = [mr for mr in machines.values() if mr.baseline_cells]
    if not with_row:
        return lines + ["No Embree row in these results: the sweep ran without `--embree` (the bench-variants preset has "
                        "it), or `tools/embree/sbvh-embree` was not built (libembree-dev not installed).", ""]
    for mr in with_row:
        lines += [f"On {mr.label()}:", ""]
        rows = []
        for (scene, c, v, t), cell in sorted(mr.baseline_builds.items(), key=lambda kv: (-(mr.triangles(kv[0][0]) or 0),
                                                                                        kv[0][1:])):
            e = [x["value"] for x in resultslib.valid_samples(cell)]
            if not e or not cell.get("report"):
                rows.append([scene, c, t, cell.get("status", "?")] + [""] * 6)
                continue
            rep = cell["report"]
            lo, hi = stats.median_ci(e)
            base_cell = mr.build_cell(scene, c, BASE, 1)
            ours = (base_cell or {}).get("report") or {}
            times = {name: mr.build_ms(scene, c, name, 1 if name == BASE else t) for name in mr.variants()}
            times = {k: b for k, b in times.items() if b}
            fastest = min(times, key=lambda k: stats.median(times[k])) if times else None
            vs = fmt_ratio(*stats.ratio(times[fastest], e)) if fastest else "n/a"
            sah_ratio = f"{rep['sah'] / ours['sah']:.3f}" if ours.get("sah") else "n/a"
            rows.append([scene, c, t, f"{stats.median(e):.0f}" + ("" if lo != lo else f" [{lo:.0f}, {hi:.0f}]"),
                         f"{fastest} {stats.median(times[fastest]):.0f}" if fastest else "n/a", vs,
                         f"{rep['sah']:.4f}", f"{ours['sah']:.4f}" if ours.get("sah") else "n/a", sah_ratio,
                         f"{rep.get('duplication_percent', 0):.1f}% / {ours.get('duplication_percent', 0):.1f}%"])
        lines += ["Builds (ms: median [95% interval] of processes; the fastest variant is the fastest at the same thread "
                  "count, NoOpenMP at 1; SAH with Ct = Ci = 1, ours from NoOpenMP, the same for every variant):", ""]
        lines += table(["scene", "compiler", "threads", "Embree ms", "fastest variant ms", "its time / Embree's",
                        "Embree SAH", "our SAH", "SAH Embree / ours", "duplicates Embree / ours"], rows) + [""]
        rrows = []
        for (scene, c, v, t), cell in sorted(mr.baseline_renders.items()):
            reps = [x["report"] for x in resultslib.valid_samples(cell)]
            ours_cell = next((mr.render_cell(scene, rc, BASE) for rc in mr.render_compilers(scene)), None)
            ours = [x["report"] for x in resultslib.valid_samples(ours_cell)] if ours_cell else []
            e_all = [r["rays_per_second"] for r in reps if r.get("rays_per_second")]
            o_all = [r["rays_per_second"] for r in ours if r.get("rays_per_second")]
            if not e_all:
                rrows.append([scene, t, cell.get("status", "?"), "", "", "", ""])
                continue
            e_rps = stats.median(e_all)
            o_rps = stats.median(o_all) if o_all else None
            dev = (ours[0].get("device") or ours[0].get("renderer")) if ours else None
            rrows.append([scene, t, f"{e_rps / 1e6:.2f}", f"{o_rps / 1e6:.2f} ({dev})" if o_rps else "n/a",
                          f"{e_rps / o_rps:.2f}" if o_rps else "n/a", f"{reps[-1].get('mean_value', float('nan')):.4f}",
                          f"{ours[-1].get('mean_value', float('nan')):.4f}" if ours else "n/a"])
        if rrows:
            lines += ["Ambient occlusion on the same rays (M rays/s: median of processes; Embree on the host clock with "
                      "its CPU threads, the OpenCL renderer's kernel time on NoOpenMP's tree; the mean AO agrees where "
                      "the two trace the same rays):", ""]
            lines += table(["scene", "Embree threads", "Embree M rays/s", "OpenCL M rays/s (device)", "Embree / OpenCL",
                            "Embree mean AO", "OpenCL mean AO"], rrows) + [""]
    return lines


# ---------------------------------------------------------------- the scaling model (predictions)

def _band(x, e):
    """The interval a predicted speedup (or time ratio) spans if each predicted time may be off
    by e (relative): a speedup base / t lies in [x / (1 + e), x / (1 - e)]."""
    if e is None or e >= 1:
        return (0.0, math.inf)
    return (x / (1 + e), x / (1 - e))


def _decide_band(cases):
    """holds: every band on the claimed side; does not hold: one wholly on the other; else inconclusive."""
    if not cases:
        return INCONCLUSIVE, "nothing to judge"
    if any(c == FAILS for c, _ in cases):
        return FAILS, "; ".join(w for c, w in cases if c == FAILS)
    if all(c == HOLDS for c, _ in cases):
        return HOLDS, "; ".join(w for c, w in cases)
    return INCONCLUSIVE, "; ".join(w for c, w in cases if c != HOLDS)


def predicted_verdicts(p):
    """Claims 1, 2, 4 and 6 judged on the model's predictions for the scenes it was not
    calibrated on, each predicted time taken as uncertain by the model's largest validated error
    for that compiler. Rows: (claim, title, verdict, why)."""
    cs = modellib.checks(p)
    scenes = [s for s in p.scene_order() if not p.scenes[s].get("is_calibration_scene")]
    rows = []
    err = {c: modellib.validated_error(cs, modellib.TARGET_VARIANTS, (c,)) for c in ("clang", "gcc")}
    err_axis = {c: modellib.validated_error(cs, NOTASKING, (c,)) for c in ("clang", "gcc")}

    def judged_ge(value, e, threshold, label):
        lo, hi = _band(value, e)
        txt = f"{label} {value:.2f}x (band {lo:.2f}-{hi:.2f})"
        return (HOLDS if lo >= threshold else FAILS if hi < threshold else INCONCLUSIVE), txt

    c1, c2, c6a, c6c, c4a, c4b = [], [], [], [], [], []
    for s in scenes:
        d = p.scenes[s]
        for c in ("clang", "gcc"):
            tasking = [v for v in ("TaskingOnly", "Tasks", "Taskloop") if v in d["variants"]]
            s8 = [(modellib.speedup(d, v, c, 8), v) for v in tasking]
            s8 = [x for x in s8 if x[0]]
            if s8:
                best, v = max(s8)
                c1.append(judged_ge(best, err[c], SPEEDUP_8, f"{s} {c} {v} at 8 thr."))
            for v in ("Tasks", "Taskloop"):
                a, b = modellib.speedup(d, v, c, 8), modellib.speedup(d, "TaskingOnly", c, 8)
                if a and b:
                    e = err[c]
                    r = a / b
                    lo, hi = (r * (1 - e) / (1 + e), r * (1 + e) / (1 - e)) if e is not None and e < 1 else (0, math.inf)
                    c2.append((HOLDS if lo > 1 + GAIN_MARGIN else FAILS if hi <= 1 + GAIN_MARGIN else INCONCLUSIVE,
                               f"{s} {c} TaskingOnly/{v} at 8 thr. {r:.2f} (band {lo:.2f}-{hi:.2f})"))
            for v in NOTASKING:
                x3 = modellib.speedup(d, v, c, 3)
                if x3:
                    c6a.append(judged_ge(x3, err_axis[c], 1 + GAIN_MARGIN, f"{s} {c} {v} at 3 thr."))
                x16 = modellib.speedup(d, v, c, 16)
                if x3 and x16:  # no faster past 3 threads: speedup at 16 at most (1 + margin) x that at 3
                    ratio = x16 / x3
                    c6c.append((HOLDS if ratio <= 1 + TIME_MARGIN else FAILS,
                                f"{s} {c} {v}: 16 thr. / 3 thr. speedup {ratio:.2f}"))
            for v in tasking:
                e = d["variants"][v]["by_compiler"].get(c)
                if not e or not modellib.speedup(d, v, c, 1):
                    continue
                pts = sorted((int(t), modellib.speedup(d, v, c, int(t))) for t in e["predicted_ms"])
                fit_pts = [(t, x) for t, x in pts if t <= 64]
                a, b, r2 = stats.log_fit([t for t, _ in fit_pts], [x for _, x in fit_pts])
                c4a.append((HOLDS if r2 >= 0.9 else FAILS, f"{s} {c} {v}: {a:.2f} + {b:.2f} ln t, R^2 {r2:.3f}"))
                top = max(x for _, x in pts)
                t90 = min(t for t, x in pts if x >= 0.9 * top)
                c4b.append((HOLDS if 8 <= t90 <= 24 else FAILS,
                            f"{s} {c} {v}: 90% of its top {top:.2f}x at {t90} thr."))
    note = lambda es: ", ".join(f"{c} {100 * e:.0f}%" for c, e in es.items() if e is not None) or "none"  # noqa: E731
    for key, title, cases, errs in (
            ("1", "Tasking speeds the build up 3-5x on 8 threads", c1, err),
            ("2", "Per-axis tasks add to TaskingOnly (8 threads)", c2, err),
            ("4a", "Scaling is logarithmic (1-64 threads)", c4a, None),
            ("4b", "Scaling stops near 10-20 threads", c4b, None),
            ("6a", "NoTasking* give a moderate gain (3 threads)", c6a, err_axis),
            ("6c", "... and do not scale past 3 threads (16 vs 3)", c6c, None)):
        v, why = _decide_band(cases)
        rows.append([key, title, f"**{v}** (predicted)", why,
                     note(errs) if errs is not None else "the curve's shape (no band)"])
    return rows


def model_section(predictions):
    """The model's own sections: predicted verdicts, calibration, work and span, predicted
    speedups and the validation against every measurement, per machine that has predictions."""
    lines = []
    for name, p in predictions.items():
        cal = p.calibration or {}
        cs = modellib.checks(p)
        lines += [f"### {name}", ""]
        for source, what in (("companion", "the builds measured beside the traces"), ("sweep", "the sweep's medians")):
            target = [c for c in modellib.checks(p, source) if c.variant in modellib.TARGET_VARIANTS
                      and c.compiler == "clang" and c.threads == 2 and c.scene in modellib.TARGET_SCENES
                      and not c.calibration_scene]
            if target:
                worst = max(abs(c.error) for c in target)
                # Met only when every one of the target's cells was judged (a sweep of another
                # tree, or a scene not predicted, leaves a cell out).
                missing = sorted({(s, v) for s in modellib.TARGET_SCENES for v in modellib.TARGET_VARIANTS}
                                 - {(c.scene, c.variant) for c in target})
                verdict = ("not met" if worst > modellib.TARGET_ERROR else "met" if not missing
                           else "not tested in full")
                gap = (f"; nothing to judge {', '.join(f'{s} {v}' for s, v in missing)} against" if missing else "")
                lines += [f"Target (issue 10): within {100 * modellib.TARGET_ERROR:g}% at 2 threads for TaskingOnly, "
                          f"Tasks and Taskloop on dragon and hairball-200k with clang, against {what}: largest error "
                          f"{100 * worst:.1f}% ({', '.join(f'{c.scene} {c.variant} {100 * c.error:+.1f}%' for c in target)}"
                          f"{gap}): **{verdict}**.", ""]
        if cal:
            lines += [f"Calibration on {cal.get('scene')} ({cal.get('samples')} interleaved rounds, commit "
                      f"{((cal.get('machine') or {}).get('git') or {}).get('commit', '?')[:12]}): the trace tool costs "
                      f"{cal.get('event_overhead_ns', 0):.0f} ns per event (traced minus untraced 1-thread builds "
                      f"against events, through the origin):", ""]
            lines += table(["variant", "traced ms", "untraced ms", "events", "ns per event", "overhead"],
                           [[v, f"{x['traced_ms']:.0f}", f"{x['untraced_ms']:.0f}", f"{x['events']:,}",
                             f"{x['ns_per_event']:.0f}" if x.get("ns_per_event") is not None else "-",
                             f"{100 * (x['traced_ms'] / x['untraced_ms'] - 1):+.0f}%"]
                            for v, x in (cal.get("trace_overhead") or {}).items()])
            lines += [""]
            rows = []
            for c, costs in (cal.get("costs") or {}).items():
                fit = (cal.get("fit") or {}).get(c, {})
                rms = ", ".join(f"{k}: {100 * f['rms_log_error']:.0f}%" for k, f in fit.items() if "rms_log_error" in f)
                rows.append([c, f"{costs['spawn_ns']:.0f}", f"{costs['steal_ns']:.0f}", f"{costs['fork_ns']:.0f}",
                             f"{costs['nested_fork_ns']:.0f}", (cal.get("fork_law") or {}).get(c, "?"), rms or "-"])
            lines += table(["compiler", "spawn ns", "steal ns", "fork ns per thread", "nested fork ns per thread",
                            "fork law", "rms log error of the fit at 2 thr."], rows)
            if cal.get("timed_out"):
                lines += ["", f"Timed out in the calibration (not fitted): {', '.join(cal['timed_out'])}."]
            lines += [""]
        matched = [(s, v, e["match_scale"]) for s in p.scene_order() for v, e in p.scenes[s]["variants"].items()
                   if e.get("matched_to_ms") is not None and e.get("match_scale") is not None]
        if matched:
            lines += ["Each graph's own work (after the calibrated cost per event) is scaled to match the untraced "
                      "clang build at 1 thread beside it, by: " +
                      "; ".join(f"{s} {v} {x:.3f}" for s, v, x in matched) + ".", ""]
        lines += ["Work and span (clang task graphs traced at 1 thread; W and S include the serial set-up outside "
                  "the parallel regions, which the trace does not see; burdened: every spawn pays the fitted spawn "
                  "cost and every child a steal):", ""]
        rows = []
        for s in p.scene_order():
            for v, e in p.scenes[s]["variants"].items():
                depth = e.get("span_by_depth_ms") or []
                deep = ""
                if len(depth) > 1:
                    k = max(range(len(depth)), key=lambda i: depth[i])
                    deep = f"{k} ({100 * depth[k] / sum(depth):.0f}%), root {100 * depth[0] / sum(depth):.0f}%"
                rows.append([s, v, f"{e.get('tasks', 0):,}", f"{e['work_ms']:.0f}", f"{e['span_ms']:.0f}",
                             f"{e['parallelism']:.2f}", f"{e['burdened_span_ms']:.0f}", f"{e['burdened_parallelism']:.2f}",
                             f"{e['setup_ms']:.0f}", deep or "serial recursion"])
        lines += table(["scene", "variant", "tasks", "W ms", "S ms", "W/S", "burdened S ms", "burdened W/S",
                        "serial set-up ms", "depth with most of the path"], rows)
        lines += graphs_by_threads(p)
        lines += ["", "Predicted speedup over the measured NoOpenMP 1-thread median (PREDICTIONS):", ""]
        rows = []
        for s in p.scene_order():
            d = p.scenes[s]
            for v in d["variants"]:
                for c in ("clang", "gcc"):
                    xs = [modellib.speedup(d, v, c, t) for t in (2, 8, 16, 64)]
                    if any(xs):
                        rows.append([s, c, v] + [f"{x:.2f}" if x else "-" for x in xs])
        lines += table(["scene", "compiler", "variant", "2 thr.", "8 thr.", "16 thr.", "64 thr."], rows)
        lines += ["", "Validation: predicted against every measured median. *Beside*: the untraced builds "
                  "predict.py measured interleaved with the traces, the same machine at the same time, so the "
                  "difference is the model's own error (these are the errors used above); *sweep*: the sweep's "
                  "medians on this machine, measured at another time, so they also carry the machine's drift "
                  "between the two. The calibration scene's rows are marked and left out of the errors used above. Each "
                  "clang graph's own work is scaled to match the untraced clang build at 1 thread beside it, so those "
                  "rows are *matched, not validated* and left out too; gcc's 1-thread rows and every row at 2 threads "
                  "or more are tests.", ""]
        sweep = {(c.scene, c.compiler, c.variant, c.threads): c for c in modellib.checks(p, "sweep")}
        keys = list(dict.fromkeys([(c.scene, c.compiler, c.variant, c.threads) for c in cs] + list(sweep)))
        now = {(c.scene, c.compiler, c.variant, c.threads): c for c in cs}

        def cell(c):
            if c is None:
                return ["-", "-"]
            err = f"{100 * c.error:+.1f}%" + (" (matched, not validated)" if c.matched else "")
            return [f"{c.measured:.0f} [{c.ci[0]:.0f}, {c.ci[1]:.0f}]", err]
        rows = []
        for k in keys:
            a, b = now.get(k), sweep.get(k)
            first = a or b
            rows.append([k[0] + (" (calibration scene)" if first.calibration_scene else ""), k[1], k[2], k[3],
                         f"{first.predicted:.0f}"] + cell(a) + cell(b))
        lines += table(["scene", "compiler", "variant", "threads", "predicted ms", "beside: measured ms [95%]",
                        "error", "sweep: median ms [95%]", "error"], rows)
        lines += ["", "What the model leaves out: code layout (each task's work is its 1-thread time, so a slowdown "
                  "that only one variant's 2-thread call chain brings, like the cache-line-split stack store that "
                  "chop_reference once had, is not seen), memory bandwidth and caches (threads sharing them run slower than "
                  "alone), oversubscribed cores (a nested team's threads are taken as free), the differences between a loop's iterations (taken as "
                  "equal), libgomp's central task queue (gcc is modelled as libomp with gcc's costs); the fork cost's "
                  "growth past 2 threads (log2 P for libomp, P - 1 for libgomp) is assumed, not fitted. Its error past "
                  "2 threads is unknown until a many-core result set exists.", ""]
    return lines


def graphs_by_threads(p) -> list[str]:
    """The graphs of P threads of the variants whose chunks follow the thread count."""
    shown = ("1", "2", "16", "64")
    rows = []
    for s in p.scene_order():
        for v, e in p.scenes[s]["variants"].items():
            g = e.get("graph_by_threads")
            if not g:
                continue
            at = {"1": e, **g}
            ratios = [x["raw_work_ratio"] for x in g.values()]
            rows.append([s, v, " / ".join(f"{at[t]['tasks']:,}" if t in at else "-" for t in shown),
                         " / ".join(f"{at[t]['span_ms']:.0f}" if t in at else "-" for t in shown),
                         " / ".join(f"{at[t]['parallelism']:.1f}" if t in at else "-" for t in shown),
                         f"{min(ratios):.3f} .. {max(ratios):.3f}"])
    if not rows:
        return []
    return ["", "A variant whose chunks follow the thread count (--parallel-top, Builder::search_chunks) has a "
            "graph per thread count: at P threads the model replays the graph traced as one worker told P "
            "(`OMP_THREAD_LIMIT=1 --threads P`), one traced build for each P. A single traced build varies by more "
            "than the chunks cost at one worker, so each such graph's work is scaled to equal the 1-thread graph's "
            "(the chunks' own cost is taken as nil); the raw ratio, before that scaling, is given. W is the same "
            "for every P; the span and W/S are each graph's:", ""] + table(
        ["scene", "variant", "tasks at 1 / 2 / 16 / 64 thr.", "S ms at 1 / 2 / 16 / 64", "W/S at 1 / 2 / 16 / 64",
         "raw work / 1-thread graph's"], rows)


def judge(machines) -> list[Judged]:
    contexts = {}
    for name, mr in machines.items():
        ctx = Context(mr)
        measure_noise(ctx)
        null_controls(ctx)
        contexts[name] = ctx
    judged = []
    for number, titles, paper, fn in CLAIMS:
        per = [[] for _ in titles]
        for name, mr in machines.items():
            try:
                parts = fn(contexts[name])
            except Exception as e:  # a claim that cannot be computed must not hide the others
                parts = [Part(INCONCLUSIVE, f"could not be evaluated: {type(e).__name__}: {e}")] * len(titles)
            for i, p in enumerate(parts[:len(titles)]):
                per[i].append((mr, p))
        for i, title in enumerate(titles):
            judged.append(Judged(number, i if len(titles) > 1 else None, title, paper, per[i]))
    return judged, contexts


def utilisation_section(results_root) -> list[str]:
    """Traced multi-thread builds (scripts/utilisation.py, results/<machine>/utilisation/):
    per machine, scene, variant and thread count, the range over runs of how busy the threads
    were, what they waited in, and the time outside the build's parallel region."""
    groups: dict[tuple, list[dict]] = {}
    for name, folder in resultslib.machine_folders(results_root, "utilisation"):
        for f in sorted(os.listdir(folder)):
            d = read_json(os.path.join(folder, f)) if f.endswith(".json") else None
            run = (d or {}).get("run")
            if not run or not d.get("threads"):
                continue
            scene = os.path.splitext(os.path.basename(run.get("scene", "?")))[0]
            groups.setdefault((name, scene, run.get("compiler", "?"), run.get("variant", "?"),
                               int(run.get("threads", 0))), []).append(d)
    if not groups:
        return []

    def span(xs, fmt="{:.0f}"):
        lo, hi = min(xs), max(xs)
        return fmt.format(lo) if fmt.format(lo) == fmt.format(hi) else f"{fmt.format(lo)}-{fmt.format(hi)}"

    rows = []
    for (machine, scene, compiler, variant, threads), runs in sorted(groups.items()):
        kinds = sorted({k for d in runs for t in d["threads"].values() for k in t["waiting_ms"]})
        waits = "; ".join(f"{k} {span([t['waiting_ms'].get(k, 0.0) for d in runs for t in d['threads'].values()])}"
                          for k in kinds) or "none"
        firsts = [d["busy_threads_by_bin"][:max(1, len(d["busy_threads_by_bin"]) // 10)] for d in runs]
        head = [sum(b) / len(b) for b in firsts]
        outside = [d["run"]["build_ms"] - d["window_ms"] for d in runs if d["run"].get("build_ms")]
        commits = sorted({(d["run"].get("git") or {}).get("commit", "?")[:7] +
                          ("+dirty" if (d["run"].get("git") or {}).get("dirty") else "") for d in runs})
        rows.append([machine, scene, compiler, variant, threads, len(runs), span([d["window_ms"] for d in runs]),
                     span([100 * d["busy_fraction"] for d in runs], "{:.1f}%"), waits, span(head, "{:.2f}"),
                     span(outside) if outside else "-", ", ".join(commits)])
    return ["Traced multi-thread builds (`python3 scripts/utilisation.py --variant V --scene FILE --threads P`; "
            "results/<machine>/utilisation/): every nanosecond of each thread's share of the build's parallel "
            "window placed as busy (running a task), waiting (by the construct it waits in) or outside a region. "
            "Ranges over the runs; waits per thread; *busy at the start*: mean busy threads over the window's "
            "first tenth; *set-up*: the timed build minus the window (the serial set-up and compaction). Busy "
            "time includes the trace tool's own cost, so a busy share is an upper bound on useful work.", ""] + \
        table(["machine", "scene", "compiler", "variant", "threads", "runs", "window ms", "busy", "waiting ms per thread",
               "busy at the start", "set-up ms", "commit"], rows) + [""]


def make_report(results_root, out_path, preset="auto"):
    skipped = []
    machines = {k: v for k, v in resultslib.load(results_root, preset, skipped).items() if v.cells}
    lines = ["# Reproduction report: Parallel Axis Split Tasks for Bounding Volume Construction with OpenMP", ""]
    lines.append(f"Generated by `scripts/report.py` on {datetime.datetime.now().astimezone().isoformat(timespec='seconds')} "
                 f"from `{os.path.relpath(results_root, ROOT) if results_root.startswith(str(ROOT)) else results_root}` "
                 f"alone; rerun `make figures` after a sweep to update it.")
    lines.append("")
    for s in skipped:
        lines += [f"Not used: `{s.machine}`, {s.why}.", ""]
    if not machines:
        lines += ["No results yet: run `make reproduce` (or `python3 scripts/sweep.py`).", ""]
        write_text_atomic(out_path, "\n".join(lines))
        return None
    judged, contexts = judge(machines)
    lines += ["## Verdicts", ""]
    lines += table(["#", "claim of the paper", "verdict", "why"],
                   [[j.key, j.title, f"**{j.overall()[0]}**", j.overall()[1]] for j in judged])
    lines += ["", "*holds*: every comparison that decides it lies on the claimed side (one-sided tests at 5%, or an "
              "equivalence test for an equality; since every one must pass, none is corrected for the others); *does "
              "not hold*: a comparison lies on the other side or inside the equivalence margin (Holm-corrected over the "
              "claim's comparisons, since one is enough); *inconclusive*: neither, at the precision reached; *cannot be "
              "tested on this machine*: it needs more threads (or a device) than the data have.", ""]
    predictions = modellib.load(results_root)
    if predictions:
        lines += ["## Predicted by the scaling model (not measurements)", "",
                  "`make predict` (scripts/predict.py): each variant's task graph traced from its clang binary at 1 "
                  "thread, replayed on simulated workers with costs calibrated on another scene. These verdicts are "
                  "predictions and never enter the measured ones above. Each predicted time is taken as off by up to "
                  "the model's largest error against measurements on the scenes it was not calibrated on (for its "
                  "compiler); that error is known only at the thread counts measured, not at 8 or more. The section "
                  "\"Scaling model\" below has the tables, the validation and what the model leaves out.", ""]
        for name, p in predictions.items():
            lines += [f"On {name}:", ""] + table(["#", "claim", "predicted verdict", "why", "validated error used"],
                                                  predicted_verdicts(p)) + [""]
    lines += ["## Machines, noise and controls", ""]
    for name, mr in machines.items():
        lines += machine_section(mr, contexts[name])
        lines += ["Null controls:", ""] + contexts[name].control_lines
    lines += ["## Figures", ""] + figure_links(results_root, out_path)
    lines += ["## Claims", ""]
    for j in judged:
        v, why = j.overall()
        lines += [f"### {j.key}. {j.title}", "", f"Paper: {j.paper}.", "", f"**Verdict: {v}** ({why}).", ""]
        for mr, p in j.per_machine:
            if len(j.per_machine) > 1:
                lines += [f"On {mr.label()}: **{p.verdict}** ({p.why}).", ""]
            if p.lines:
                lines += p.lines + [""]
    # The study's Embree row where it has one, else the beyond preset's (its tables sit in
    # "Beyond the paper" beside the future variants too).
    beside = machines if any(mr.baseline_cells for mr in machines.values()) else \
        {k: v for k, v in resultslib.load(results_root, "beyond").items() if v.baseline_cells}
    lines += ["## Beside the paper: Embree", ""] + embree_section(beside or machines)
    if predictions:
        lines += ["## Scaling model", ""] + model_section(predictions)
    used = utilisation_section(results_root)
    if used:
        lines += ["## Where the threads' time went (traced multi-thread builds)", ""] + used
    counted = work_counts.section(results_root)
    if counted:
        lines += ["## Work in instructions (callgrind)", ""] + counted
    beyond = beyondlib.section(results_root)
    if beyond:
        lines += ["## Beyond the paper (not the paper's verdicts)", ""] + beyond
    lines += ["## Method", "",
              "- A sample is one process: `sbvh-<Variant> build` with a warm-up build and its timed builds (scene loading "
              "excluded; the sample is the median of its timed builds), or `sbvh-<Variant> render` with a fresh build "
              "(a fresh node order) and timed renders (OpenCL kernel time from profiling events). Cells are visited in "
              "rounds, each in an order shuffled afresh (seed and orders in rounds.json), the base of each scene x "
              "compiler in every round; disturbed samples are measured again and left out.",
              "- A cell's median gets the distribution-free 95% interval of order statistics (6 samples at least); "
              "two cells are compared by the Hodges-Lehmann ratio of their samples with the distribution-free 95% "
              "interval that inverts the Mann-Whitney test.",
              "- A comparison supports a claim when one-sided Mann-Whitney tests of the log times, shifted by the claim's "
              "threshold, are significant at 5%; it contradicts when a test the other way is significant after Holm's "
              "correction over every such test of the claim. A claim holds only when all its comparisons support it, an "
              "intersection-union test whose error stays at 5% uncorrected (Berger 1982); one contradiction is enough "
              "to fail it, hence the correction on that side alone. An equality (claims 3, 7b) needs both one-sided "
              f"tests of an equivalence test (TOST) against +/-{100 * TIME_MARGIN:g}% (7b: +/-{100 * IN_LINE:g}%); claim 8's \"small but "
              f"noteworthy\" cost lies between +{100 * NOTEWORTHY:g}% and +{100 * SMALL_COST:g}%; a \"gain\" (claims 2, "
              f"6a) exceeds {100 * GAIN_MARGIN:g}%. Calling a difference needs it beyond the noise floor too; calling no "
              "difference (or the other side) uses the stated margin alone, so an effect the machine cannot resolve is "
              "inconclusive, not contradicted.",
              f"- Renders are compared with a two-level bootstrap (fresh builds, then reps; {stats.B} resamples, fixed seed): "
              "95% intervals support, Bonferroni-adjusted ones contradict; Tasks and Taskloop against NoOpenMP and "
              "against TaskingOnly; "
              f"\"slightly\" slower means beyond {100 * RENDER_MARGIN:g}% or the render noise.",
              "- The noise floor is the widest distance from 1 of the 95% interval of two identical arms of one "
              "binary, interleaved with the rest. Null controls: the base split by round parity (must not differ) "
              "and renders of the axis-only variants, whose trees are the base's bit for bit (must include 1); a failing "
              "control turns the comparisons of its scene x compiler inconclusive.",
              "- A cell that timed out counts with a lower bound of its time (its builds' mean is above time-out / "
              "builds), never as a measurement.", ""]
    write_text_atomic(out_path, "\n".join(lines) + "\n")
    return judged


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--results", default=str(ROOT / "results"))
    ap.add_argument("--out", help="default: RESULTS/REPORT.md")
    ap.add_argument("--preset", "--scale", dest="preset", default="auto")
    ap.add_argument("--noise-only", action="store_true", help="print the noise floor of each machine and stop")
    args = ap.parse_args(argv)
    results_root = os.path.abspath(args.results)
    if args.noise_only:
        machines = resultslib.load(results_root, args.preset)
        for name, mr in machines.items():
            ctx = Context(mr)
            print(f"{name}: " + " ".join(measure_noise(ctx)))
        return 0 if machines else 1
    out = args.out or os.path.join(results_root, "REPORT.md")
    judged = make_report(results_root, out, args.preset)
    if judged is None:
        print(f"report.py: no results under {results_root}; wrote an empty {out}", file=sys.stderr)
        return 1
    for j in judged:
        v, _ = j.overall()
        print(f"claim {j.key}: {v}: {j.title}")
    print(f"wrote {out}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
