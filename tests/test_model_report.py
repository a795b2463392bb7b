"""The scaling model's part of the report and figures (scripts/report.py, figures.py,
sbvhlib/model.py) on hand-made predictions whose truth is chosen: validation errors, the
calibration scene kept out of them, and predicted verdicts that hold, fail or stay
inconclusive with the band the validated error gives."""
import math
import os

import pytest

import figures
import report
from conftest import quiet
from sbvhlib import model as modellib
from sbvhlib import report as reportlib
from sbvhlib.files import write_json_atomic

THREADS = [1, 2, 3, 4, 6, 8, 12, 16, 24, 32, 48, 64, 96, 128]
BASE_MS = 1000.0


def tasking_curve(s8):
    """Speedups rising as a + b ln t up to 16 threads, then flat; s8 at 8 threads."""
    b = (s8 - 1) / math.log(8)
    return {t: 1 + b * math.log(min(t, 16)) for t in THREADS}


def variant(speedups, measured_error=0.0, measured_threads=(1, 2), tasks=1000, depth=(5.0, 3.0, 1.0)):
    pred = {str(t): BASE_MS / x for t, x in speedups.items()}
    meas = {str(t): {"median": pred[str(t)] / (1 + measured_error), "ci": [0.0, math.inf], "samples": 6}
            for t in measured_threads}
    e = {"work_ms": BASE_MS, "span_ms": BASE_MS / 20, "parallelism": 20.0, "burdened_span_ms": BASE_MS / 18,
         "burdened_parallelism": 18.0, "span_by_depth_ms": list(depth), "setup_ms": 10.0, "predicted_ms": pred,
         "measured_ms": {t: m["median"] for t, m in meas.items()}, "tasks": tasks}
    e["by_compiler"] = {c: dict(e, measured=meas, companion=meas) for c in ("clang", "gcc")}
    return e


def scene(name, s8, error, calibration=False):
    flat = {t: 1.3 for t in THREADS}
    flat[1] = 0.97
    return {"schema": 1, "scene": name, "is_calibration_scene": calibration, "calibration_scene": "cal",
            "triangles": 100_000 if calibration else 871_000,
            "base_measured_ms": {c: {"median": BASE_MS, "ci": [BASE_MS, BASE_MS], "samples": 6} for c in ("clang", "gcc")},
            "variants": {"TaskingOnly": variant(tasking_curve(s8 * 0.9), error),
                         "Tasks": variant(tasking_curve(s8), error, tasks=4000),
                         "Taskloop": variant(tasking_curve(s8), error, tasks=4000),
                         "NoTaskingFor": variant(flat, error, depth=(40.0,)),
                         "NoTaskingTasks": variant(flat, error, depth=(40.0,)),
                         "NoTaskingTaskloop": variant(flat, error, depth=(40.0,))}}


def write(root, s8, error, cal_error=0.9):
    folder = os.path.join(root, "m-16c", "model")
    write_json_atomic(os.path.join(folder, "calibration.json"), {
        "schema": 1, "scene": "cal", "samples": 3, "event_overhead_ns": 150.0,
        "trace_overhead": {"Tasks": {"traced_ms": 1200.0, "untraced_ms": 1000.0, "events": 1_000_000, "ns_per_event": 200.0}},
        "costs": {c: {"spawn_ns": 500.0, "steal_ns": 0.0, "fork_ns": 2000.0, "nested_fork_ns": 1e4} for c in ("clang", "gcc")},
        "fork_law": {"clang": "log2", "gcc": "linear"}, "fit": {}, "machine": {"git": {"commit": "abc"}}})
    write_json_atomic(os.path.join(folder, "dragon.json"), scene("dragon", s8, error))
    write_json_atomic(os.path.join(folder, "cal.json"), scene("cal", s8, cal_error, calibration=True))
    return modellib.load(root)["m-16c"]


def verdicts(p):
    return {row[0]: row[2] for row in reportlib.predicted_verdicts(p)}


def test_validation_errors_leave_the_calibration_scene_out(tmp_path):
    p = write(str(tmp_path), 4.0, 0.05)
    cs = modellib.checks(p)
    assert {c.scene for c in cs} == {"dragon", "cal"}
    assert all(abs(c.error - 0.05) < 1e-9 for c in cs if c.scene == "dragon")
    assert modellib.validated_error(cs) == pytest.approx(0.05), "the calibration scene's 90% is not counted"
    assert modellib.speedup(p.scenes["dragon"], "Tasks", "clang", 8) == pytest.approx(4.0)


def test_predicted_verdicts_hold_fail_or_stay_open(tmp_path):
    v = verdicts(write(str(tmp_path / "a"), 4.0, 0.05))
    assert v["1"].startswith("**holds"), v  # band 4/1.05 .. 4/0.95 is above 3
    assert v["4a"].startswith("**holds") and v["4b"].startswith("**holds"), v  # log curve, top at 16
    assert v["6c"].startswith("**holds"), v   # the axis-only variants are flat past 3
    assert v["6a"].startswith("**holds"), v   # 1.3x at 3 threads, beyond the 5% gain
    v = verdicts(write(str(tmp_path / "b"), 2.0, 0.05))
    assert v["1"].startswith("**does not hold"), v
    v = verdicts(write(str(tmp_path / "c"), 3.2, 0.15))
    assert v["1"].startswith("**inconclusive"), v  # band 2.78 .. 3.76 straddles 3
    assert all("(predicted)" in x for x in v.values()), "every predicted verdict says it is one"


def test_report_and_figures_keep_predictions_apart(tmp_path):
    import synthetic
    d = str(tmp_path)
    synthetic.write(d, "m-16c", 2, [1, 2], synthetic.Model(), with_renders=False)
    write(d, 4.0, 0.05)
    with quiet():
        assert report.main(["--results", d]) == 0
        assert figures.main(["--results", d]) == 0
    text = open(os.path.join(d, "REPORT.md")).read()
    head, _, rest = text.partition("## Predicted by the scaling model (not measurements)")
    assert rest, "the predictions have their own section"
    assert "(predicted)" not in head, "no predicted verdict among the measured ones"
    assert "## Scaling model" in rest and "Validation" in rest and "What the model leaves out" in rest
    fig = os.path.join(d, "figures")
    for stem in ("fig8_model_m-16c_dragon", "span_by_depth_m-16c"):
        assert os.path.getsize(os.path.join(fig, f"{stem}.png")) > 1000, stem
    assert "PREDICT" in open(os.path.join(fig, "fig8_model_m-16c_dragon.svg")).read()


def test_the_target_is_met_only_when_all_its_cells_are_judged(tmp_path):
    """Dragon within 5% but no hairball-200k prediction: 'not tested in full', naming what is
    missing; with hairball-200k's three variants also within 5%: 'met'; one off by 15%: 'not met'."""
    def target_lines(root, hairball_error=None):
        p = write(str(root), 4.0, 0.05)
        if hairball_error is not None:
            write_json_atomic(os.path.join(str(root), "m-16c", "model", "hairball-200k.json"),
                              scene("hairball-200k", 4.0, hairball_error))
            p = modellib.load(str(root))["m-16c"]
        return [x for x in reportlib.model_section({"m-16c": p}) if x.startswith("Target (issue 10)")]

    lines = target_lines(tmp_path / "a")
    assert len(lines) == 2 and all(x.endswith("**not tested in full**.") for x in lines), lines
    assert all("nothing to judge hairball-200k TaskingOnly, hairball-200k Taskloop, hairball-200k Tasks" in x
               for x in lines), lines
    assert all(x.endswith("**met**.") for x in target_lines(tmp_path / "b", 0.05))
    assert all(x.endswith("**not met**.") for x in target_lines(tmp_path / "c", 0.15))


def test_graphs_of_p_threads_get_their_own_table_and_the_beyond_note(tmp_path):
    """A chunked variant's graphs of P threads (predict.py's graph_by_threads): the report lists
    each one's tasks and span, and the beyond section says the time at P replays them; a stored
    chunked prediction without them is said to be blind to the data-parallel top."""
    from sbvhlib import beyond
    p = write(str(tmp_path), 4.0, 0.05)
    d = p.scenes["dragon"]
    d["variants"]["FutureParallelTop"] = dict(variant(tasking_curve(5.0), 0.0), graph_by_threads={
        t: {"tasks": 1000 + 500 * int(t), "span_ms": 400.0 / int(t), "parallelism": 2.5 * int(t),
            "work_ms": BASE_MS, "raw_work_ratio": r, "traced_ms": 990.0}
        for t, r in (("2", 1.04), ("16", 0.98), ("64", 1.01))})
    d["variants"]["FutureLeafFirstParallelTop"] = variant(tasking_curve(5.0), 0.0)
    text = "\n".join(reportlib.graphs_by_threads(p))
    row = next(x for x in text.splitlines() if "FutureParallelTop" in x)
    assert "1,000 / 2,000 / 9,000 / 33,000" in row and "50 / 200 / 25 / 6" in row and "0.980 .. 1.040" in row
    assert "FutureLeafFirstParallelTop" not in text, "no graphs of P threads: no row"
    note = "\n".join(beyond.predicted_table({"m-16c": p}))
    assert "FutureParallelTop search in chunks whose number follows the thread count" in note
    assert "FutureLeafFirstParallelTop search in chunks only at 2 threads or more" in note


def test_a_speedup_above_p_at_p_workers_is_left_out_of_the_predicted_verdicts(tmp_path):
    # gcc's times replayed on clang's graphs can predict more than P times at P workers: such a
    # point is no prediction, so it decides nothing and the verdict's why names it.
    p = write(str(tmp_path), 4.0, 0.05)
    gcc = p.scenes["dragon"]["variants"]["Tasks"]["by_compiler"]["gcc"]
    gcc["predicted_ms"] = dict(gcc["predicted_ms"], **{"2": BASE_MS / 2.5, "8": BASE_MS / 9.0})
    assert modellib.impossible(p.scenes["dragon"], "Tasks", "gcc", 2)
    assert not modellib.impossible(p.scenes["dragon"], "Tasks", "clang", 2)
    rows = {row[0]: row for row in reportlib.predicted_verdicts(p)}
    assert "dragon gcc Tasks 9.00x at 8 thr." in rows["1"][3] and "left out" in rows["1"][3]
    assert "dragon gcc Tasks: " not in rows["4a"][3] and "dragon gcc Tasks 2.50x at 2 thr." in rows["4a"][3]


def test_no_committed_predicted_verdict_rests_on_an_impossible_speedup():
    import re

    from conftest import ROOT
    for name, p in modellib.load(os.path.join(ROOT, "results")).items():
        for row in reportlib.predicted_verdicts(p):
            used = row[3].split(" (left out")[0]
            for x, t in re.findall(r"(\d+\.\d+)x at (\d+) thr\.", used):
                assert float(x) <= int(t) * (1 + modellib.IMPOSSIBLE_SLACK), (name, row[0], x, t)
            if row[0] == "4a":  # every point of every fitted curve
                for scene, c, v in re.findall(r"(\S+) (clang|gcc) (\w+): -?\d", used):
                    d = p.scenes[scene]
                    for t in d["variants"][v]["by_compiler"][c]["predicted_ms"]:
                        x = modellib.speedup(d, v, c, int(t))
                        assert x <= int(t) * (1 + modellib.IMPOSSIBLE_SLACK), (name, scene, c, v, t, x)


def test_the_band_widens_past_the_measured_thread_counts(tmp_path):
    # Validated at 2 threads with a 5% error: 15% at 8 (one more error per doubling), so a
    # predicted 3.4x at 8, inside 3/1.05 .. but not 3/1.15, no longer holds for sure.
    assert reportlib.predictions.widened(0.05, 2, 2) == 0.05
    assert reportlib.predictions.widened(0.05, 8, 2) == pytest.approx(0.15)
    v = verdicts(write(str(tmp_path), 3.4, 0.05))
    assert v["1"].startswith("**inconclusive"), v
    rows = {row[0]: row for row in reportlib.predicted_verdicts(write(str(tmp_path / "b"), 3.4, 0.05))}
    assert "5% at 2 thr., 15% at 8" in rows["1"][4]
