"""REPORT.md: every claim judged on every machine (judge), its first screen and the sections
below it, in the order a reader meets them (make_report)."""
from __future__ import annotations

import datetime
import os
from dataclasses import dataclass
from pathlib import Path

from .. import beyond as beyondlib
from .. import model as modellib
from .. import result_basis, stats, work_counts
from .. import results as resultslib
from ..files import write_text_atomic
from ..markdown import table
from ..paths import ROOT
from .claims import CLAIMS, Part
from .controls import Context, measure_noise, null_controls
from .embree import embree_section
from .large import section as large_section
from .machines import figure_links, machine_section
from .predictions import model_section, predicted_verdicts
from .rules import (
    FAILS,
    GAIN_MARGIN,
    HOLDS,
    IN_LINE,
    INCONCLUSIVE,
    NOTEWORTHY,
    RENDER_MARGIN,
    SMALL_COST,
    TIME_MARGIN,
    UNTESTABLE,
)
from .utilisation import utilisation_section


@dataclass
class Judged:
    number: int
    part: int
    title: str
    paper: str
    per_machine: list   # (MachineResults, Part)

    @property
    def key(self) -> str:
        return f"{self.number}" + (chr(ord("a") + self.part) if self.part is not None else "")

    def deciding(self) -> tuple[resultslib.MachineResults, Part] | None:
        """The (MachineResults, Part) the verdict is taken from: the machine with the most
        threads among those that can test the claim (or among all, where none can); None
        without results."""
        testable = [(mr, p) for mr, p in self.per_machine if p.verdict != UNTESTABLE]
        pool = testable or self.per_machine
        return max(pool, key=lambda x: x[0].max_threads) if pool else None

    def overall(self, where: bool = True) -> tuple[str, str]:
        """(verdict, why); `where`: the why names the machine where there are several."""
        if self.deciding() is None:
            return UNTESTABLE, "no results"
        mr, p = self.deciding()
        if len({q.verdict for _, q in self.per_machine if q.verdict != UNTESTABLE}) > 1:
            return p.verdict, (f"on {mr.name}, the machine with the most threads that can test it: {p.why}; "
                               "other machines differ")
        return p.verdict, p.why + (f" (on {mr.name})" if where and len(self.per_machine) > 1 else "")


def judge(machines: dict[str, resultslib.MachineResults], floor: float | None = None) -> list[Judged]:
    """Every claim on every machine; `floor`: judge at this noise floor instead of the measured
    one (the sensitivity table), an unknown floor then no longer making every call inconclusive."""
    contexts = {}
    for name, mr in machines.items():
        ctx = Context(mr)
        measure_noise(ctx)
        if floor is not None:
            ctx.floor = floor
            ctx.failed_controls.discard("*")
            ctx.failed_render_controls.discard("*")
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


SENSITIVITY_FLOORS = (0.0, 0.01, 0.02, 0.05)


def floor_sensitivity(judged: list[Judged], machines: dict, contexts: dict) -> list[str]:
    """Each verdict again at noise floors of 0, 1, 2 and 5% (the rule's own floor beside them),
    so that a reader sees which verdicts the floor decides."""
    again = {f: {j.key: j.overall()[0] for j in judge(machines, f)[0]} for f in SENSITIVITY_FLOORS}
    floors = "; ".join(f"{name} {100 * ctx.floor:.1f}%" for name, ctx in contexts.items())
    rows = []
    for j in judged:
        own = j.overall()[0]
        at = [again[f][j.key] for f in SENSITIVITY_FLOORS]
        rows.append([j.key, own] + [v if v == own else f"**{v}**" for v in at])
    return ["Each verdict judged again with the build-time noise floor set to each value (the rule's own floor, "
            f"the identical arms' bias where one shows: {floors or 'none'}); renders keep their own floor. A verdict "
            "that differs from the rule's is in bold.", ""] + \
        table(["#", "verdict (the rule's floor)"] + [f"floor {100 * f:g}%" for f in SENSITIVITY_FLOORS], rows) + [""]


def reading_for_the_paper(judged: list[Judged], machines: dict, bases: dict) -> list[str]:
    """The first screen's plain sentences: how the claims fall, which claims no machine here can
    test and why, and which result sets were measured with an older builder than today's."""
    by = {}
    for j in judged:
        by.setdefault(j.overall()[0], []).append(j.key)
    counted = "; ".join(f"*{v}* {len(by[v])} ({', '.join(by[v])})" for v in (HOLDS, FAILS, INCONCLUSIVE, UNTESTABLE)
                        if by.get(v))
    most = max(mr.max_threads for mr in machines.values())
    lines = ["What this means for a reader of the paper:", "",
             f"- Of the paper's {len(judged)} claims and parts of claims: {counted}."]
    if by.get(UNTESTABLE):
        lines.append(f"- The machines measured here go to {most} thread{'s' * (most != 1)}; the paper's scaling "
                     "claims need more, so they wait for a many-core result set (docs/reproducing.md, `make bundle`). "
                     "The scaling model's verdicts below are predictions, not measurements.")
    if by.get(INCONCLUSIVE):
        lines.append("- *Inconclusive* means the intervals reached were too wide to decide, not that the claim is "
                     "wrong: the section of each claim below says how wide they were.")
    for name in machines:
        stale = bases[name].staleness()
        if stale:
            lines.append(f"- {stale}.")
    return lines + [""]


def make_report(results_root: str | Path, out_path: str | Path, preset: str = "auto") -> list[Judged] | None:
    """REPORT.md from the result sets under `results_root` into `out_path`: the claims judged
    (returned), or None where there are no results to judge (the report then says so)."""
    skipped = []
    machines = {k: v for k, v in resultslib.load(results_root, preset, skipped).items() if v.cells}
    lines = _header_lines(results_root, skipped)
    if not machines:
        lines += ["No results yet: run `make reproduce` (or `python3 scripts/sweep.py`).", ""]
        write_text_atomic(out_path, "\n".join(lines))
        return None
    judged, contexts = judge(machines)
    bases = {name: result_basis.basis(name, mr.preset, mr.cells) for name, mr in machines.items()}
    lines += _verdict_lines(judged, bases) + reading_for_the_paper(judged, machines, bases)
    predictions = modellib.load(results_root)
    lines += _predicted_verdict_lines(predictions)
    lines += ["## Sensitivity of the verdicts to the noise floor", ""] + floor_sensitivity(judged, machines, contexts)
    lines += ["## Machines, noise and controls", ""]
    for name, mr in machines.items():
        lines += machine_section(mr, contexts[name])
        lines += ["Null controls:", ""] + contexts[name].control_lines
    lines += ["## Figures", ""] + figure_links(results_root, out_path)
    lines += _claim_lines(judged) + _beside_lines(results_root, machines, predictions) + _method_lines()
    write_text_atomic(out_path, "\n".join(lines) + "\n")
    return judged


def _header_lines(results_root: str | Path, skipped: list[resultslib.Skipped]) -> list[str]:
    """The title, where and when the report was generated, and the result sets left out."""
    lines = ["# Reproduction report: Parallel Axis Split Tasks for Bounding Volume Construction with OpenMP", ""]
    lines.append(f"Generated by `scripts/report.py` on {datetime.datetime.now().astimezone().isoformat(timespec='seconds')} "
                 f"from `{os.path.relpath(results_root, ROOT) if results_root.startswith(str(ROOT)) else results_root}` "
                 f"alone; rerun `make figures` after a sweep to update it.")
    lines.append("")
    for s in skipped:
        lines += [f"Not used: `{s.machine}`, {s.why}.", ""]
    return lines


def _verdict_lines(judged: list[Judged], bases: dict[str, result_basis.Basis]) -> list[str]:
    """The first screen: every claim's verdict, what it rests on, and what each verdict means."""
    lines = ["## Verdicts", ""]
    lines += table(["#", "claim of the paper", "verdict", "rests on (result set, project commit, dates)", "why"],
                   [[j.key, j.title, f"**{j.overall()[0]}**",
                     bases[j.deciding()[0].name].short() if j.deciding() else "-", j.overall(where=False)[1]]
                    for j in judged])
    lines += ["", "*holds*: every comparison that decides it lies on the claimed side (one-sided tests at 5%, or an "
              "equivalence test for an equality; since every one must pass, none is corrected for the others); *does "
              "not hold*: a comparison lies on the other side or inside the equivalence margin (Holm-corrected over the "
              "claim's comparisons, since one is enough); *inconclusive*: neither, at the precision reached; *cannot be "
              "tested on this machine*: it needs more threads (or a device) than the data have.", ""]
    return lines


def _predicted_verdict_lines(predictions: dict[str, modellib.Predictions]) -> list[str]:
    """The scaling model's verdicts, apart from the measured ones; [] without predictions."""
    if not predictions:
        return []
    lines = ["## Predicted by the scaling model (not measurements)", "",
             "`make predict` (scripts/predict.py): each variant's task graph traced from its clang binary at 1 "
             "thread, replayed on simulated workers with costs calibrated on another scene. These verdicts are "
             "predictions and never enter the measured ones above. Each predicted time is taken as off by up to "
             "the model's largest error against measurements on the scenes it was not calibrated on (for its "
             "compiler); that error is known only at the thread counts measured, so past them it is widened "
             "by one more error per doubling of the threads (x3 at 8 threads from 2: an assumption, not a "
             "validation; the last column gives both). The section "
             "\"Scaling model\" below has the tables, the validation and what the model leaves out.", ""]
    for name, p in predictions.items():
        lines += [f"On {name}:", ""] + table(["#", "claim", "predicted verdict", "why", "validated error used"],
                                              predicted_verdicts(p)) + [""]
    return lines


def _claim_lines(judged: list[Judged]) -> list[str]:
    """Each claim's own section: the paper's words, the verdict, and each machine's comparisons."""
    lines = ["## Claims", ""]
    for j in judged:
        v, why = j.overall()
        lines += [f"### {j.key}. {j.title}", "", f"Paper: {j.paper}.", "", f"**Verdict: {v}** ({why}).", ""]
        for mr, p in j.per_machine:
            if len(j.per_machine) > 1:
                lines += [f"On {mr.label()}: **{p.verdict}** ({p.why}).", ""]
            if p.lines:
                lines += p.lines + [""]
    return lines


def _beside_lines(results_root: str | Path, machines: dict[str, resultslib.MachineResults],
                  predictions: dict[str, modellib.Predictions]) -> list[str]:
    """The sections beside the paper's verdicts, each where it has results: Embree, the scaling
    model, the threads' time, instruction counts, the variants beyond the paper, the largest
    scene."""
    # The study's Embree row where it has one, else the beyond preset's (its tables sit in
    # "Beyond the paper" beside the future variants too).
    beside = machines if any(mr.baseline_cells for mr in machines.values()) else \
        {k: v for k, v in resultslib.load(results_root, "beyond").items() if v.baseline_cells}
    lines = ["## Beside the paper: Embree", ""] + embree_section(beside or machines)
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
    large = large_section(results_root)
    if large:
        lines += ["## The largest scene size", ""] + large
    return lines


def _method_lines() -> list[str]:
    """How samples are taken and compared, and how a verdict follows from the comparisons."""
    return ["## Method", "",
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
            f"tests of an equivalence test (TOST) against +/-{100 * TIME_MARGIN:g}% (7b: +/-{100 * IN_LINE:g}%); "
            "claim 8's \"small but "
            f"noteworthy\" cost lies between +{100 * NOTEWORTHY:g}% and +{100 * SMALL_COST:g}%; a \"gain\" (claims 2, "
            f"6a) exceeds {100 * GAIN_MARGIN:g}%. Calling a difference needs it beyond the noise floor too; calling no "
            "difference (or the other side) uses the stated margin alone, so an effect the machine cannot resolve is "
            "inconclusive, not contradicted.",
            f"- Renders are compared with a two-level bootstrap (fresh builds, then reps; {stats.B} resamples, fixed seed): "
            "95% intervals support, Bonferroni-adjusted ones contradict; Tasks and Taskloop against NoOpenMP and "
            "against TaskingOnly; "
            f"\"slightly\" slower means beyond {100 * RENDER_MARGIN:g}% or the render noise.",
            "- The noise floor is the bias of two identical arms of one binary, interleaved with the rest and "
            "pooled over the machine's result sets per scene x compiler x threads (each set's arms over their "
            "joint median): the distance from 1 of their Hodges-Lehmann ratio where its 95% interval excludes "
            "1, else 0, the largest over the pools (the interval's width is sampling error, which each "
            "comparison's own interval already carries). The "
            "sensitivity table under the verdicts judges every claim again at floors of 0, 1, 2 and 5%. Null "
            "controls: the base split by round parity (must not differ) "
            "and renders of the axis-only variants, whose trees are the base's bit for bit (must include 1); a failing "
            "control turns the comparisons of its scene x compiler inconclusive.",
            "- A cell that timed out counts with a lower bound of its time (its builds' mean is above time-out / "
            "builds), never as a measurement.", ""]
