"""scripts/predict.py end to end on a small scene (skipped without the clang build, its trace
tool and sbvh-model): calibration, then a prediction, with the interface the figures, the report
and users rely on (issue 10: work_ms, span_ms, parallelism, predicted_ms, measured_ms)."""
import json
import subprocess
import sys

import pytest

from sbvhlib import paths

SCENE = paths.GENERATED_SCENES / "interior-10k.glb"
NEEDS = [paths.BUILD / "clang" / "omp" / "libsbvh_task_trace.so", paths.BUILD / "clang" / "model" / "sbvh-model",
         paths.BUILD / "gcc" / "base" / "sbvh-Tasks", SCENE]


def predict(*args, timeout=600):
    return subprocess.run([sys.executable, str(paths.SCRIPTS / "predict.py"), "--build", str(paths.BUILD), *map(str, args)],
                          capture_output=True, text=True, timeout=timeout)


@pytest.fixture(scope="module")
def calibration(tmp_path_factory):
    if not all(p.exists() for p in NEEDS):
        pytest.skip("needs both builds, the trace tool, sbvh-model and the generated scenes (make; make scenes)")
    out = tmp_path_factory.mktemp("cal") / "calibration.json"
    done = predict("--calibrate", "--scene", SCENE, "--samples", "1", "--variants", "TaskingOnly", "Tasks",
                   "NoTaskingFor", "--json", out)
    assert done.returncode == 0, done.stderr[-3000:]
    return out


def test_calibration_fits_the_costs_it_can(calibration):
    cal = json.loads(calibration.read_text())
    # The tool's cost per event is fitted from timings (traced minus untraced, one sample each
    # here), so its size is a measurement, not a pass/fail matter: the test checks that it is the
    # least-squares fit through the origin of the per-variant numbers it reports, clamped at 0.
    per = cal["trace_overhead"]
    assert set(per) == {"TaskingOnly", "Tasks", "NoTaskingFor"}
    assert all(e["events"] > 0 and e["traced_ms"] > 0 and e["untraced_ms"] > 0 for e in per.values())
    d = {v: (e["traced_ms"] - e["untraced_ms"]) * 1e6 for v, e in per.items()}
    fit = sum(d[v] * e["events"] for v, e in per.items()) / sum(e["events"] ** 2 for e in per.values())
    assert cal["event_overhead_ns"] == pytest.approx(max(0.0, fit), rel=1e-9, abs=1e-9)
    for c in ("clang", "gcc"):
        fit = cal["fit"][c]
        assert set(fit["spawn_ns,steal_ns"]["variants"]) == {"TaskingOnly", "Tasks"}
        assert fit["fork_ns"]["variants"] == ["NoTaskingFor"]
        assert "no measurement" in fit["nested_fork_ns"]["note"], "ParallelFor was not measured: nothing to fit"
        assert all(v >= 0 for v in cal["costs"][c].values())
        assert cal["work_scale"][c]["TaskingOnly"] > 0
    assert all(x == 1.0 for x in cal["work_scale"]["clang"].values()), "the clang graph is clang's own"


def test_prediction_has_the_interface(calibration, tmp_path):
    out = tmp_path / "p.json"
    done = predict("--scene", SCENE, "--variants", "TaskingOnly", "Tasks", "--threads", "1,2,4,64",
                   "--calibration", calibration, "--results", tmp_path / "no-results", "--json", out)
    assert done.returncode == 0, done.stderr[-3000:]
    p = json.loads(out.read_text())
    assert set(p["variants"]) == {"TaskingOnly", "Tasks"}
    assert p["is_calibration_scene"] is True, "judged on the scene it was calibrated on: flagged"
    for v, e in p["variants"].items():
        for key in ("work_ms", "span_ms", "parallelism", "predicted_ms", "measured_ms"):
            assert key in e, (v, key)
        assert set(e["predicted_ms"]) == {"1", "2", "4", "64"}
        assert e["measured_ms"] == {}, "no results folder: nothing measured"
        assert 0 < e["span_ms"] <= e["work_ms"] and e["parallelism"] == pytest.approx(e["work_ms"] / e["span_ms"])
        assert e["burdened_span_ms"] >= e["span_ms"]
        # One worker does the work; many are bounded below by the span.
        assert e["predicted_ms"]["1"] == pytest.approx(e["work_ms"], rel=1e-6)
        assert e["predicted_ms"]["64"] >= e["span_ms"] * (1 - 1e-9)
        assert set(e["by_compiler"]) == {"clang", "gcc"}
    # Untraced builds measured beside the traces: clang at 1 and 2 threads, gcc at 2, the base.
    for e in p["variants"].values():
        assert set(e["by_compiler"]["clang"]["companion"]) == {"1", "2"}
        assert set(e["by_compiler"]["gcc"]["companion"]) == {"2"}
        assert all(x["samples"] == 3 and x["median"] > 0 for x in e["by_compiler"]["clang"]["companion"].values())
    assert all(p["base_companion_ms"][c]["median"] > 0 for c in ("clang", "gcc"))
    # Each graph is matched to its untraced clang build at 1 thread (its own work scaled so);
    # those rows are not validation.
    for e in p["variants"].values():
        beside = e["by_compiler"]["clang"]["companion"]["1"]["median"]
        assert e["matched_to_ms"] == pytest.approx(beside) and e["match_scale"] > 0
        assert e["predicted_ms"]["1"] == pytest.approx(beside, rel=1e-3), "the graph's 1-thread total is matched"
    from sbvhlib import model as modellib
    preds = modellib.Predictions("m", {}, {"interior-10k": p})
    one = [c for c in modellib.checks(preds) if c.threads == 1]
    assert one and all(c.matched == (c.compiler == "clang") for c in one)
    # TaskingOnly makes both child calls of every inner node a task: nodes - 1 tasks.
    tasks_only = p["variants"]["TaskingOnly"]
    assert tasks_only["tasks"] % 2 == 0 and tasks_only["forks"] == 0
    assert p["variants"]["Tasks"]["tasks"] > tasks_only["tasks"]


def test_a_chunked_variant_is_replayed_at_p_on_its_graph_of_p(calibration, tmp_path):
    """FutureParallelTop's chunks follow the thread count (Builder::search_chunks): at P threads
    its time replays a graph traced as one worker told P, with more chunk tasks at 16 than at 2
    and none at 1; each such graph's work is scaled to the 1-thread graph's. A variant whose
    graph does not follow the thread count gets no such graphs.

    Only what holds for any task durations is asserted. Whether a graph of P has a shorter span
    than the 1-thread graph compares two single traced builds: one preemption on a critical task
    (CI runs pytest on both cores) lengthened a 34 ms span to 44 ms, so that is a measurement
    for the report, not a pass/fail check."""
    scene = paths.GENERATED_SCENES / "interior-100k.glb"
    if not scene.exists():
        pytest.skip(f"needs {scene} (make scenes)")
    out = tmp_path / "p.json"
    done = predict("--scene", scene, "--variants", "FutureParallelTop", "TaskingOnly", "--threads", "1,2,16",
                   "--trace-samples", "1", "--calibration", calibration, "--results", tmp_path / "no-results",
                   "--json", out)
    assert done.returncode == 0, done.stderr[-3000:]
    p = json.loads(out.read_text())
    assert "graph_by_threads" not in p["variants"]["TaskingOnly"]
    e = p["variants"]["FutureParallelTop"]
    g = e["graph_by_threads"]
    assert set(g) == {"2", "16"}, "a graph for every P >= 2 asked for, none for 1"
    # interior-100k's root has more than 65536 references: 8 chunks an axis search at 2 threads
    # (4 per thread), up to 12 at 16, where its large children are chunked too.
    assert e["tasks"] < g["2"]["tasks"] < g["16"]["tasks"]
    for t, x in g.items():
        assert x["work_ms"] == pytest.approx(e["work_ms"], rel=1e-6), "scaled to the 1-thread graph's work"
        assert 0 < x["span_ms"] <= x["work_ms"]
        assert x["raw_work_ratio"] > 0 and x["traced_ms"] > 0
        # Its own graph bounds the prediction at P below: no faster than its span or its work / P.
        assert e["predicted_ms"][t] >= max(x["span_ms"], x["work_ms"] / int(t)) * (1 - 1e-9)


def test_bad_arguments_are_clear_errors(calibration, tmp_path):
    done = predict("--scene", SCENE, "--variants", "NoOpenMP", "--calibration", calibration, "--json", tmp_path / "x.json")
    assert done.returncode != 0 and "NoOpenMP" in done.stderr and not (tmp_path / "x.json").exists()
    done = predict("--scene", tmp_path / "missing.glb", "--calibration", calibration)
    assert done.returncode != 0 and "missing.glb" in done.stderr
    done = predict("--scene", SCENE, "--calibration", tmp_path / "none.json")
    assert done.returncode != 0 and "no calibration" in done.stderr


class FakeSweep:
    """The part of sbvhlib.results.MachineResults that predict.measured() reads: three samples
    per cell; the 2-thread cells built tree "new", the 1-thread ones tree "old" (the base's
    1-thread cell is "new" too)."""
    def threads(self, scene, compiler):
        return [1, 2]

    def build_ms(self, scene, compiler, variant, threads):
        return [100.0, 104.0, 108.0] if compiler == "clang" else [200.0, 210.0, 220.0]

    def build_cell(self, scene, compiler, variant, threads):
        tree = "new" if threads == 2 or variant == "NoOpenMP" else "old"
        return {"samples": [{"status": "ok", "value": v, "report": {"tree_hash": tree}} for v in (100, 104, 108)]}


def test_sweep_times_of_another_tree_are_not_the_prediction_s_measurement():
    """measured_ms compares a prediction with the sweep only where the sweep built the traced
    tree: a sweep of an older base (another tree_hash) is left out, not mixed in."""
    from sbvhlib import prediction as predict

    mr = FakeSweep()
    assert set(predict.measured(mr, "s", "clang", "Tasks")) == {"1", "2"}, "no tree given: every cell"
    assert set(predict.measured(mr, "s", "clang", "Tasks", "new")) == {"2"}
    assert predict.measured(mr, "s", "clang", "Tasks", "newer") == {}
    assert predict.measured(mr, "s", "clang", "Tasks", "new")["2"]["median"] == 104.0


def test_remeasure_puts_a_later_sweep_beside_a_stored_prediction(tmp_path):
    """--remeasure (make reproduce, after its sweep): the sweep's medians of the traced tree go
    beside a stored prediction, replacing stale ones; the prediction itself is left as it was."""
    from sbvhlib import prediction as predict

    pred = {"schema": predict.SCHEMA, "scene": "s", "variants": {v: {
        "tree_hash": "new", "predicted_ms": {"1": 90.0, "2": 50.0}, "measured_ms": {"1": 1.0},
        "by_compiler": {c: {"predicted_ms": {"1": 90.0, "2": 50.0}, "measured_ms": {"1": 1.0},
                            "measured": {"1": {"median": 1.0}}, "companion": {"2": {"median": 52.0}}}
                        for c in ("clang", "gcc")}} for v in ("Tasks", "Taskloop")}}
    f = tmp_path / "s.json"
    f.write_text(json.dumps(pred))
    said = []
    assert predict.remeasure([f], FakeSweep(), said.append) == 0
    got = json.loads(f.read_text())
    for v, e in got["variants"].items():
        for c, ce in e["by_compiler"].items():
            assert set(ce["measured"]) == {"2"}, "the 1-thread cells built another tree: left out, the stale one gone"
            assert ce["measured_ms"] == {"2": 104.0 if c == "clang" else 210.0}
            assert ce["measured"]["2"]["samples"] == 3
            assert ce["predicted_ms"] == {"1": 90.0, "2": 50.0} and ce["companion"] == {"2": {"median": 52.0}}
        assert e["measured_ms"] == e["by_compiler"]["clang"]["measured_ms"]
    assert got["base_measured_ms"]["clang"]["median"] == 104.0 and got["base_measured_ms"]["gcc"]["median"] == 210.0
    assert said and "4 of 4" in said[0]
    # Nothing stored that is not a prediction: a clear error naming the file, the file untouched.
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({"schema": 99}))
    with pytest.raises(SystemExit, match="bad.json"):
        predict.remeasure([bad], FakeSweep(), said.append)
    assert json.loads(bad.read_text()) == {"schema": 99}
