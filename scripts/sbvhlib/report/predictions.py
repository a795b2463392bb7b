"""The scaling model's predicted verdicts and tables, labelled as predictions throughout."""
from __future__ import annotations

import math

from .. import model as modellib
from .. import stats
from ..markdown import table
from .rules import FAILS, GAIN_MARGIN, HOLDS, INCONCLUSIVE, NOTASKING, SPEEDUP_8, TIME_MARGIN


def _band(x, e):
    """The interval a predicted speedup (or time ratio) spans if each predicted time may be off
    by e (relative): a speedup base / t lies in [x / (1 + e), x / (1 - e)]."""
    if e is None or e >= 1:
        return (0.0, math.inf)
    return (x / (1 + e), x / (1 - e))


def widened(e: float | None, threads: int, measured: int) -> float | None:
    """The validated error e, known up to `measured` threads, taken at `threads`: one more e per
    doubling past the measured (x3 at 8 threads from 2). An assumption, stated where it is used:
    the error past the measured thread counts is not known, only that it need not stay put."""
    if e is None or threads <= measured:
        return e
    return e * (1 + math.log2(threads / measured))


def _decide_band(cases):
    """holds: every band on the claimed side; does not hold: one wholly on the other; else inconclusive."""
    if not cases:
        return INCONCLUSIVE, "nothing to judge"
    if any(c == FAILS for c, _ in cases):
        return FAILS, "; ".join(w for c, w in cases if c == FAILS)
    if all(c == HOLDS for c, _ in cases):
        return HOLDS, "; ".join(w for c, w in cases)
    return INCONCLUSIVE, "; ".join(w for c, w in cases if c != HOLDS)


def predicted_verdicts(p: modellib.Predictions) -> list[list[str]]:
    """Claims 1, 2, 4 and 6 judged on the model's predictions for the scenes it was not
    calibrated on, each predicted time taken as uncertain by the model's largest validated error
    for that compiler. Rows: (claim, title, verdict, why)."""
    cs = modellib.checks(p)
    scenes = [s for s in p.scene_order() if not p.scenes[s].get("is_calibration_scene")]
    rows = []
    err = {c: modellib.validated_error(cs, modellib.TARGET_VARIANTS, (c,)) for c in ("clang", "gcc")}
    err_axis = {c: modellib.validated_error(cs, NOTASKING, (c,)) for c in ("clang", "gcc")}
    validated = [c.threads for c in cs if not c.calibration_scene and not c.matched]
    measured = max(validated, default=1)  # the most threads any validated error was measured at
    err8 = {c: widened(e, 8, measured) for c, e in err.items()}          # claims 1 and 2 at 8 threads
    err_axis3 = {c: widened(e, 3, measured) for c, e in err_axis.items()}  # claim 6a at 3

    def judged_ge(value, e, threshold, label):
        lo, hi = _band(value, e)
        txt = f"{label} {value:.2f}x (band {lo:.2f}-{hi:.2f})"
        return (HOLDS if lo >= threshold else FAILS if hi < threshold else INCONCLUSIVE), txt

    c1, c2, c6a, c6c, c4a, c4b = [], [], [], [], [], []
    left_out = {}  # claim -> {(scene, compiler, variant, threads, speedup)} above P at P workers

    def possible(d, s, v, c, t, claim):
        if modellib.impossible(d, v, c, t):
            left_out.setdefault(claim, set()).add((s, c, v, t, modellib.speedup(d, v, c, t)))
            return None
        return modellib.speedup(d, v, c, t)

    for s in scenes:
        d = p.scenes[s]
        for c in ("clang", "gcc"):
            tasking = [v for v in ("TaskingOnly", "Tasks", "Taskloop") if v in d["variants"]]
            s8 = [(possible(d, s, v, c, 8, "1"), v) for v in tasking]
            s8 = [x for x in s8 if x[0]]
            if s8:
                best, v = max(s8)
                c1.append(judged_ge(best, err8[c], SPEEDUP_8, f"{s} {c} {v} at 8 thr."))
            for v in ("Tasks", "Taskloop"):
                a, b = possible(d, s, v, c, 8, "2"), possible(d, s, "TaskingOnly", c, 8, "2")
                if a and b:
                    e = err8[c]
                    r = a / b
                    lo, hi = (r * (1 - e) / (1 + e), r * (1 + e) / (1 - e)) if e is not None and e < 1 else (0, math.inf)
                    c2.append((HOLDS if lo > 1 + GAIN_MARGIN else FAILS if hi <= 1 + GAIN_MARGIN else INCONCLUSIVE,
                               f"{s} {c} TaskingOnly/{v} at 8 thr. {r:.2f} (band {lo:.2f}-{hi:.2f})"))
            for v in NOTASKING:
                x3 = possible(d, s, v, c, 3, "6a")
                if x3:
                    c6a.append(judged_ge(x3, err_axis3[c], 1 + GAIN_MARGIN, f"{s} {c} {v} at 3 thr."))
                x16 = possible(d, s, v, c, 16, "6c")
                if x3 and x16:  # no faster past 3 threads: speedup at 16 at most (1 + margin) x that at 3
                    ratio = x16 / x3
                    c6c.append((HOLDS if ratio <= 1 + TIME_MARGIN else FAILS,
                                f"{s} {c} {v}: 16 thr. / 3 thr. speedup {ratio:.2f}"))
            for v in tasking:
                e = d["variants"][v]["by_compiler"].get(c)
                if not e or not modellib.speedup(d, v, c, 1):
                    continue
                pts = sorted((int(t), possible(d, s, v, c, int(t), "4")) for t in e["predicted_ms"])
                if any(x is None for _, x in pts):  # a curve with an impossible point is no curve to fit
                    continue
                fit_pts = [(t, x) for t, x in pts if t <= 64]
                a, b, r2 = stats.log_fit([t for t, _ in fit_pts], [x for _, x in fit_pts])
                c4a.append((HOLDS if r2 >= 0.9 else FAILS, f"{s} {c} {v}: {a:.2f} + {b:.2f} ln t, R^2 {r2:.3f}"))
                top = max(x for _, x in pts)
                t90 = min(t for t, x in pts if x >= 0.9 * top)
                c4b.append((HOLDS if 8 <= t90 <= 24 else FAILS,
                            f"{s} {c} {v}: 90% of its top {top:.2f}x at {t90} thr."))

    def gone(claim):
        """What the claim's verdict left out as impossible, for its why."""
        pts = sorted(left_out.get(claim, ()))
        if not pts:
            return ""
        named = "; ".join(f"{s} {c} {v} {x:.2f}x at {t} thr." for s, c, v, t, x in pts[:4])
        more = f" and {len(pts) - 4} more" if len(pts) > 4 else ""
        return (f" (left out, a speedup over NoOpenMP more than {100 * modellib.IMPOSSIBLE_SLACK:g}% above P at P "
                f"workers, which no schedule gives: {named}{more}"
                f"{'; a curve with such a point is not fitted' if claim == '4' else ''})")
    def note(es, t=None):
        if t is None or t <= measured:
            return ", ".join(f"{c} {100 * e:.0f}%" for c, e in es.items() if e is not None) or "none"
        return ", ".join(f"{c} {100 * e:.0f}% at {measured} thr., {100 * widened(e, t, measured):.0f}% at {t}"
                         for c, e in es.items() if e is not None) or "none"

    for key, title, cases, errs in (
            ("1", "Tasking speeds the build up 3-5x on 8 threads", c1, err),
            ("2", "Per-axis tasks add to TaskingOnly (8 threads)", c2, err),
            ("4a", "The task graphs' parallelism alone gives a logarithmic curve (1-64 threads)", c4a, None),
            ("4b", "... and that curve stops near 10-20 threads (the model has no memory-bandwidth term, so "
                   "it cannot show a plateau that bandwidth makes)", c4b, None),
            ("6a", "NoTasking* give a moderate gain (3 threads)", c6a, err_axis),
            ("6c", "... and do not scale past 3 threads (16 vs 3)", c6c, None)):
        v, why = _decide_band(cases)
        why += gone("4" if key in ("4a", "4b") else key)
        t = {"1": 8, "2": 8, "6a": 3}.get(key)
        rows.append([key, title, f"**{v}** (predicted)", why,
                     note(errs, t) if errs is not None else "the curve's shape (no band)"])
    return rows


def model_section(predictions: dict[str, modellib.Predictions]) -> list[str]:
    """The model's own sections: predicted verdicts, calibration, work and span, predicted
    speedups and the validation against every measurement, per machine that has predictions."""
    lines = []
    for name, p in predictions.items():
        cal = p.calibration or {}
        lines += [f"### {name}", ""] + _target_lines(p)
        if cal:
            lines += _calibration_lines(cal)
        lines += _matched_lines(p) + _work_span_lines(p) + graphs_by_threads(p) + _speedup_lines(p)
        lines += _validation_lines(p) + _LEFT_OUT
    return lines


def _target_lines(p: modellib.Predictions) -> list[str]:
    """Issue 10's target judged against each source of measurements (the builds beside the
    traces, the sweep's medians), where it has cells to judge."""
    lines = []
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
    return lines


def _calibration_lines(cal: dict) -> list[str]:
    """The calibration: the trace tool's cost per event, and the fitted costs per compiler."""
    lines = [f"Calibration on {cal.get('scene')} ({cal.get('samples')} interleaved rounds, commit "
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
    return lines + [""]


def _matched_lines(p: modellib.Predictions) -> list[str]:
    """The factors that matched each graph to its untraced 1-thread build, where any did."""
    matched = [(s, v, e["match_scale"]) for s in p.scene_order() for v, e in p.scenes[s]["variants"].items()
               if e.get("matched_to_ms") is not None and e.get("match_scale") is not None]
    if not matched:
        return []
    return ["Each graph's own work (after the calibrated cost per event) is scaled to match the untraced "
            "clang build at 1 thread beside it, by: " +
            "; ".join(f"{s} {v} {x:.3f}" for s, v, x in matched) + ".", ""]


def _work_span_lines(p: modellib.Predictions) -> list[str]:
    """Each clang graph's work, span and parallelism (plain and burdened), and the BVH depth
    where most of its critical path runs."""
    lines = ["Work and span (clang task graphs traced at 1 thread; W and S include the serial set-up outside "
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
    return lines + table(["scene", "variant", "tasks", "W ms", "S ms", "W/S", "burdened S ms", "burdened W/S",
                          "serial set-up ms", "depth with most of the path"], rows)


def _speedup_lines(p: modellib.Predictions) -> list[str]:
    """The predicted speedups at 2, 8, 16 and 64 threads, per scene, compiler and variant."""
    lines = ["", "Predicted speedup over the measured NoOpenMP 1-thread median (PREDICTIONS):", ""]
    rows = []
    for s in p.scene_order():
        d = p.scenes[s]
        for v in d["variants"]:
            for c in ("clang", "gcc"):
                xs = [modellib.speedup(d, v, c, t) for t in (2, 8, 16, 64)]
                if any(xs):
                    rows.append([s, c, v] + [f"{x:.2f}" if x else "-" for x in xs])
    return lines + table(["scene", "compiler", "variant", "2 thr.", "8 thr.", "16 thr.", "64 thr."], rows)


def _validation_lines(p: modellib.Predictions) -> list[str]:
    """Every prediction against every measured median: the builds beside the traces and the
    sweep's, side by side."""
    lines = ["", "Validation: predicted against every measured median. *Beside*: the untraced builds "
             "predict.py measured interleaved with the traces, the same machine at the same time, so the "
             "difference is the model's own error (these are the errors used above); *sweep*: the sweep's "
             "medians on this machine, measured at another time, so they also carry the machine's drift "
             "between the two. The calibration scene's rows are marked and left out of the errors used above. Each "
             "clang graph's own work is scaled to match the untraced clang build at 1 thread beside it, so those "
             "rows are *matched, not validated* and left out too; gcc's 1-thread rows and every row at 2 threads "
             "or more are tests.", ""]
    cs = modellib.checks(p)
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
    return lines + table(["scene", "compiler", "variant", "threads", "predicted ms", "beside: measured ms [95%]",
                          "error", "sweep: median ms [95%]", "error"], rows)


# What the model leaves out, closing each machine's model section.
_LEFT_OUT = ["", "What the model leaves out: code layout (each task's work is its 1-thread time, so a slowdown "
             "that only one variant's 2-thread call chain brings, like the cache-line-split stack store that "
             "chop_reference once had, is not seen), memory bandwidth and caches (threads sharing them run slower than "
             "alone), oversubscribed cores (a nested team's threads are taken as free), the differences between a "
             "loop's iterations (taken as equal), libgomp's central task queue (gcc is modelled as libomp "
             "with gcc's costs); the fork cost's "
             "growth past 2 threads (log2 P for libomp, P - 1 for libgomp) is assumed, not fitted. Its error past "
             "2 threads is unknown until a many-core result set exists.", ""]


def graphs_by_threads(p: modellib.Predictions) -> list[str]:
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
