"""Per machine: the noise floor (identical arms) and the null controls that every comparison
on a scene x compiler rests on."""
from __future__ import annotations

import math
from dataclasses import dataclass, field

from .. import results as resultslib
from .. import stats
from ..markdown import table
from .rules import ALPHA, BASE, CONTROL_EFFECT, CONTROL_POWER, NOTASKING, Case, fmt_p, fmt_ratio


@dataclass
class Context:
    mr: resultslib.MachineResults
    floor: float = 0.0                 # the noise floor: the identical arms' bias, where one shows
    floor_text: str = "no noise arms measured: floor taken as 0"
    render_floor: float = 0.0
    failed_controls: set = field(default_factory=set)
    failed_render_controls: set = field(default_factory=set)
    control_lines: list = field(default_factory=list)

    def margin(self, m: float) -> float:
        """The smallest effect called a difference: the claim's margin, or the noise floor if
        larger. An unknown floor (too few noise samples) makes every comparison inconclusive
        through the "*" control (measure_noise); the thresholds only need to stay finite."""
        return max(m, self.floor if math.isfinite(self.floor) else 0.5)


def pooled_arms(mr: resultslib.MachineResults) -> dict[tuple, tuple[list[float], list[float], list[str]]]:
    """The identical-arm pairs of every result set of mr's machine, pooled by (scene, compiler,
    threads): arm 0's values, arm 1's and the sets they came from. Each set's two arms are
    divided by their joint median first, so that sets measured in other host spells pool
    without their speed; what stays is the difference between the arms."""
    out: dict[tuple, tuple[list[float], list[float], list[str]]] = {}
    for rs in resultslib.every_set(mr):
        arms = [a for a in rs.noise_arms() if a]
        if len(arms) < 2:
            continue
        n0 = rs.noise[0]
        mid = stats.median(arms[0] + arms[1])
        x0, x1, sets = out.setdefault((n0["scene"], n0["compiler"], n0.get("threads", 1)), ([], [], []))
        x0 += [v / mid for v in arms[0]]
        x1 += [v / mid for v in arms[1]]
        sets.append(f"{rs.preset} ({len(arms[0])} and {len(arms[1])})")
    return out


def measure_noise(ctx: Context) -> list[str]:
    """The noise floor: the identical arms' bias, pooled over the machine's result sets per
    scene x compiler x threads (pooled_arms), and taken only where its interval excludes 1. The
    arms measure one binary, so their true ratio is 1: an interval that excludes it is a bias of
    the machine or the schedule (what sampling error alone would not give), and every
    comparison must exceed it. An interval that includes 1 shows no bias; its width is sampling
    error, which each comparison's own interval carries. The floor is the largest such bias."""
    groups = pooled_arms(ctx.mr)
    if not groups:
        ctx.floor_text = "not measured (no noise arms in this machine's result sets): no floor is applied"
        return [f"Noise floor: {ctx.floor_text}."]
    texts, biases, finite = [], [], 0
    for (scene, compiler, threads), (x0, x1, sets) in groups.items():
        r, ci = stats.ratio(x0, x1)
        what = (f"two arms of {BASE} {compiler} on {scene} at {threads} thread{'s' * (threads != 1)}, "
                f"{len(x0)} and {len(x1)} samples from the set{'s' * (len(sets) != 1)} {', '.join(sets)}")
        if math.isinf(ci[1]):
            texts.append(f"{what}: too few samples for an interval")
            continue
        finite += 1
        biased = ci[0] > 1 or ci[1] < 1
        if biased:
            biases.append(abs(r - 1))
        texts.append(f"{what}, interleaved: ratio {fmt_ratio(r, ci)}, "
                     + ("whose interval excludes 1: a bias" if biased else "no bias shows, the interval includes 1")
                     + "; " + power_text(x0, x1, ALPHA))
    if not finite:
        ctx.floor = float("inf")
        ctx.failed_controls.add("*")
        ctx.failed_render_controls.add("*")
        ctx.floor_text = "; ".join(texts) + "; every difference is inconclusive"
    else:
        ctx.floor = max(biases, default=0.0)
        ctx.floor_text = (f"{100 * ctx.floor:.1f}%, the largest bias" if biases else "0") + " (" + "; ".join(texts) + ")"
    return [f"Noise floor: {ctx.floor_text}. No effect smaller than it is called a difference."]


def control_power(x: list[float], y: list[float], alpha: float) -> tuple[float, str]:
    """What a control could find: its power for a CONTROL_EFFECT difference at its level, and
    about how many samples per arm CONTROL_POWER would take at its spread (as words)."""
    need = stats.samples_for_power(x, y, CONTROL_EFFECT, alpha, CONTROL_POWER)
    return (stats.power_of_shift(x, y, CONTROL_EFFECT, alpha),
            f"more than {stats.POWER_LIMIT}" if need is None else f"about {need}")


def power_text(x: list[float], y: list[float], alpha: float) -> str:
    pw, need = control_power(x, y, alpha)
    if pw != pw:
        return f"its power for a {100 * CONTROL_EFFECT:g}% difference is unknown (fewer than 2 samples an arm)"
    return (f"power {100 * pw:.0f}% to find a {100 * CONTROL_EFFECT:g}% difference at {fmt_p(alpha)} "
            f"({'as wanted' if pw >= CONTROL_POWER else 'below the ' + f'{100 * CONTROL_POWER:g}% wanted'}; "
            f"{need} an arm would give {100 * CONTROL_POWER:g}% at this spread)")


def power_cell(x: list[float], y: list[float], alpha: float) -> str:
    pw, need = control_power(x, y, alpha)
    return "n/a" if pw != pw else f"{100 * pw:.0f}% ({100 * CONTROL_POWER:g}%: {need} an arm)"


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
            cases.append((case, p_diff, odd, even))
    adj = stats.holm([p for _, p, _, _ in cases])
    first_step = ALPHA / max(1, len(cases))  # Holm's smallest threshold: where one control alone differs
    for (case, p, odd, even), pa in zip(cases, adj):
        failed = pa == pa and pa < ALPHA
        if failed:
            ctx.failed_controls.add(case.group)
        rows.append([case.label, f"{len(odd)} / {len(even)}", fmt_ratio(case.estimate, case.ci), fmt_p(pa),
                     power_cell(odd, even, first_step), "FAILED" if failed else "passed"])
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
    biases = []   # as for builds (measure_noise): a floor only where a control shows a bias
    for group, v, g, base in rcases:
        n1, n2 = len(g), len(base)
        r, ci = stats.hierarchical_ratio(g, base, level)
        failed = not (ci[0] <= 1 <= ci[1])
        if failed:
            biases.append(abs(r - 1))
            ctx.failed_render_controls.add(group)
        # its power, from the fresh builds' medians (the unit the bootstrap resamples first)
        pw = power_cell([stats.median(x) for x in g], [stats.median(x) for x in base], 1 - level)
        rrows.append([f"{v} / {BASE} renders, {group[0]} {group[1]}", f"{n1} / {n2} fresh builds",
                      fmt_ratio(r, ci), pw, "FAILED" if failed else "passed"])
    ctx.render_floor = max(biases) if biases else 0.0
    lines = []
    if rows:
        lines += [f"{BASE} split by round parity (the same cell, so the halves must not differ; two-sided "
                  f"Mann-Whitney, Holm over the scenes x compilers):", ""]
        lines += table(["control", "samples", "ratio [95% interval]", "p (Holm)",
                        f"power for {100 * CONTROL_EFFECT:g}% at {fmt_p(first_step)}", "result"], rows) + [""]
    if rrows:
        lines += [f"Renders of the axis-only variants' trees, which are {BASE}'s bit for bit (hierarchical "
                  f"bootstrap, {100 * (1 - ALPHA)}% family-wise intervals): the ratio must include 1.", ""]
        lines += table(["control", "samples", "time ratio [interval]",
                        f"power for {100 * CONTROL_EFFECT:g}% (fresh builds' medians, at {fmt_p(1 - level)})",
                        "result"], rrows) + [""]
        lines += [f"Render noise floor: {100 * ctx.render_floor:.1f}% (the largest bias of a control whose interval "
                  f"excludes 1, else 0); no render-time effect smaller than it is called a difference.", ""]
    if not rows and not rrows:
        lines += ["No null control could be computed (too few samples or no renders).", ""]
    ctx.control_lines = lines
