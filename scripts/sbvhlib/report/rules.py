"""The decision rules: the margins each claim is judged against, a comparison (Case) and how
a claim's comparisons make its verdict."""
from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

from .. import registry, stats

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
REGRESSION_SAMPLES = 3    # ... shown by 3 samples of the cell at least (each may be a time-out's bound)
SPEEDUP_8 = 3.0           # claim 1: at least 3x at 8 threads
SAH_MARGIN = 0.001        # claim 9: SAH within 0.1%
LOCALITY_MARGIN = 0.01    # claim 5d: a node order "costs misses" when they rise by more than 1%
LOCALITY_CACHE = "gpu"    # claim 5d judges the GPU-like cache model (the paper rendered on a GPU) ...
LOCALITY_LEVEL = "l1"     # ... at its first level; every level and model is in the table
# ... against the base's order and against TaskingOnly's (tasks for the recursion, none for the
# axes): the claim is about what Tasks and Taskloop add, so both must show it
LOCALITY_REFS = (BASE, "TaskingOnly")
SUPERLINEAR = 1.10        # plausibility: a speedup above 1.1 x threads
CONTROL_EFFECT = 0.03     # a control (identical arms, round parity) should find a 3% difference ...
CONTROL_POWER = 0.80      # ... with 80% power; each prints the power its samples gave
FIT_PRECISION = 0.10      # claim 4 fits medians known to +/-10% or better

HOLDS, FAILS, INCONCLUSIVE, UNTESTABLE = "holds", "does not hold", "inconclusive", "cannot be tested on this machine"
SUPPORT, CONTRA, UNDECIDED = "supports", "contradicts", "undecided"


def _bracket(ci: Sequence[float]) -> str:
    return f"[{ci[0]:.3f}, {'inf' if math.isinf(ci[1]) else f'{ci[1]:.3f}'}]"


def fmt_ratio(r: float, ci: Sequence[float]) -> str:
    return "n/a" if r != r else f"{r:.3f} {_bracket(ci)}"


def fmt_interval(ci: Sequence[float]) -> str:
    return "n/a" if ci[0] != ci[0] else _bracket(ci)


def fmt_p(p: float) -> str:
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
    level: float = 1 - ALPHA     # the interval's: 90% for an equivalence test's (TOST at 5% a side)


# Two thresholds per comparison: calling a difference needs it beyond the noise floor as well
# as the claim's margin (the support of a directional claim, the contradiction of an
# equality), while calling no difference, or the other side, uses the claim's own stated
# margin (the contradiction of a directional claim, the support of an equality). Between
# them lies what the machine cannot resolve: inconclusive, never "does not hold".

def greater_than(num: Sequence[float], den: Sequence[float], t_support: float, t_contra: float, label: str,
                 group: tuple | None, what: str = "") -> Case:
    """The claim num/den > t: supported when the data show it above t_support (>= t_contra),
    contradicted when they show it below t_contra."""
    r, ci = stats.ratio(num, den)
    return Case(label, group, r, ci, [stats.shifted_p(num, den, t_support, "greater")],
                [stats.shifted_p(num, den, t_contra, "less")], what or f"> {t_contra:.3g}")


def between(num: Sequence[float], den: Sequence[float], lo: float, hi: float, lo_contra: float, hi_contra: float,
            label: str, group: tuple | None, what: str = "") -> Case:
    """The claim lo < num/den < hi (an equality when lo = 1 - m, hi = 1 + m): supported by
    both one-sided tests (TOST), contradicted when the data show it below lo_contra (<= lo)
    or above hi_contra (>= hi). Its interval is the 90% one, the interval that matches two
    one-sided tests at 5%: it lies inside [lo, hi] where both support."""
    r, ci = stats.ratio(num, den, 1 - 2 * ALPHA)
    return Case(label, group, r, ci, [stats.shifted_p(num, den, lo, "greater"), stats.shifted_p(num, den, hi, "less")],
                [stats.shifted_p(num, den, lo_contra, "less"), stats.shifted_p(num, den, hi_contra, "greater")],
                what or f"in [{lo:.3g}, {hi:.3g}]", level=1 - 2 * ALPHA)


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
    levels = " or ".join(f"{100 * lv:g}%" for lv in sorted({c.level for c in und}, reverse=True))
    need = f"; their {levels} intervals are up to +/-{100 * max(widths):.1f}% wide" if widths else \
        "; too few samples to decide (a median's interval needs 6 per cell, a time-out's bound 3; the table says how many)"
    return INCONCLUSIVE, f"{len(sup)} of {len(cases)} comparisons support it, {len(und)} undecided{need}"


def interval_column(what: str, cases: list[Case]) -> str:
    """A comparison table's interval header, naming the level of the intervals below it."""
    levels = sorted({c.level for c in cases}, reverse=True)
    named = " or ".join(f"{100 * lv:g}%" for lv in levels) or f"{100 * (1 - ALPHA):g}%"
    return f"{what} [{named} interval{' (90%: an equivalence test)' if len(levels) > 1 else ''}]"


def case_rows(cases: list[Case]) -> list[list[str]]:
    return [[c.label, c.threshold, fmt_ratio(c.estimate, c.ci), c.result + (f" ({c.note})" if c.note else "")]
            for c in cases]
