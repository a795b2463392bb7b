"""The task-trace OMPT tool (omp/trace/task_trace.cpp) on the real clang binaries (skipped where
the tool or the binaries are not built): it must record exactly the tasks the variant creates,
each run to completion, leave the tree unchanged, and stay out of a run that does not ask for it."""
import csv
import json
import os
import subprocess

import pytest

from conftest import real_binary
from sbvhlib import paths

SCENE = paths.GENERATED_SCENES / "interior-10k.glb"
TOOL = paths.BUILD / "clang" / "omp" / "libsbvh_task_trace.so"


def traced_build(variant, tmp_path, trace=True):
    exe = real_binary("clang", variant)
    if exe is None or not TOOL.exists() or not SCENE.exists():
        pytest.skip("needs the clang build with the task-trace tool and the generated scenes (make; make scenes)")
    out, report = tmp_path / f"{variant}.csv", tmp_path / f"{variant}.json"
    env = dict(os.environ, OMP_TOOL_LIBRARIES=str(TOOL))
    if trace:
        env["SBVH_TASK_TRACE"] = str(out)
    done = subprocess.run([str(exe), "build", str(SCENE), "--threads", "2", "--reps", "1", "--json", str(report)],
                          env=env, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    rows = []
    if out.exists():
        with open(out) as f:
            rows = list(csv.DictReader(line for line in f if not line.startswith("#")))
    return json.loads(report.read_text()), rows


def test_tasking_only_records_one_task_per_child_call(tmp_path):
    rep, rows = traced_build("TaskingOnly", tmp_path)
    created = [r for r in rows if r["event"] == "create" and int(r["c"]) & 0x4]  # ompt_task_explicit
    # recursive-tasks makes both child calls of every inner node a task: nodes - 1 of them.
    assert len(created) == rep["nodes"] - 1, (len(created), rep["nodes"])
    tasks = {r["b"] for r in created}
    started = {r["c"] for r in rows if r["event"] == "schedule"}
    completed = {r["a"] for r in rows if r["event"] == "schedule" and r["b"] == "1"}  # ompt_task_complete
    assert tasks <= started and tasks <= completed, "every task ran and completed"
    assert {r["a"] for r in created} - tasks - {r["c"] for r in rows if r["event"] == "implicit"} == set(), \
        "every task's parent is a recorded task"
    times = [int(r["t_ns"]) for r in rows if r["thread"] == rows[0]["thread"]]
    assert times == sorted(times), "each thread's events are in time order"


def test_the_axis_tasks_add_tasks_and_a_taskwait(tmp_path):
    only, rows_only = traced_build("TaskingOnly", tmp_path)
    tasks, rows_tasks = traced_build("Tasks", tmp_path)
    n_only = sum(r["event"] == "create" for r in rows_only)
    n_tasks = sum(r["event"] == "create" for r in rows_tasks)
    assert n_tasks > n_only, "Tasks adds a task per axis search"
    assert any(r["event"] == "sync" and r["a"] == "5" for r in rows_tasks), "and waits for them (taskwait)"
    assert not any(r["event"] == "sync" and r["a"] == "5" for r in rows_only), "TaskingOnly has no taskwait"
    assert only["tree_hash"] == tasks["tree_hash"]


def test_without_a_trace_file_the_tool_stays_out(tmp_path):
    rep, rows = traced_build("TaskingOnly", tmp_path, trace=False)
    assert rows == [] and not list(tmp_path.glob("*.csv")), "no trace without SBVH_TASK_TRACE"
    (tmp_path / "traced").mkdir()
    traced, rows = traced_build("TaskingOnly", tmp_path / "traced")
    assert rows and traced["tree_hash"] == rep["tree_hash"], "tracing does not change the tree"


PROBE = paths.BUILD / "clang" / "tests" / "trace_probe"
MODEL = paths.BUILD / "clang" / "model" / "sbvh-model"


def traced_probe(tmp_path, threads):
    if not (PROBE.exists() and TOOL.exists() and MODEL.exists()):
        pytest.skip("needs the clang build's trace probe, trace tool and sbvh-model (make)")
    trace = tmp_path / f"probe-{threads}.csv"
    env = dict(os.environ, OMP_TOOL_LIBRARIES=str(TOOL), SBVH_TASK_TRACE=str(trace))
    done = subprocess.run([str(PROBE), str(threads)], env=env, capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stderr
    return trace


def test_the_model_reads_the_probes_known_task_graph(tmp_path):
    trace = traced_probe(tmp_path, 1)
    done = subprocess.run([str(MODEL), str(trace), "--threads", "1,2,1000"], capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stderr
    m = json.loads(done.stdout)
    # tests/trace_probe.cpp: 2 middle tasks, 4 leaves, 4 taskloop tasks; one nested parallel for.
    assert m["tasks"] == 10 and m["forks"] == 1 and m["team_region"]
    sites = m["task_sites"]
    assert sum(s["tasks"] for s in sites if s["recursion"]) == 2, "only the middle tasks create tasks"
    assert sorted(s["tasks"] for s in sites if not s["recursion"])[-1] == 4, "the taskloop's 4 tasks share a site"
    # Spins last at least their time (longer only if preempted, by however much the machine
    # takes, so no upper bound in ms): work 24 ms, span 8.5 ms.
    assert m["work_ms"] >= 24.0 and m["span_ms"] >= 8.5, (m["work_ms"], m["span_ms"])
    assert sum(m["span_by_depth_ms"]) == pytest.approx(m["span_ms"], rel=1e-9)
    r = m["region_ms"]
    assert r["1"] == pytest.approx(m["work_ms"], rel=1e-9), "one worker does all the work"
    assert r["1000"] == pytest.approx(m["span_ms"], rel=1e-9), "unboundedly many take the span"
    # 2 workers: 2 + (1 + 6 + 0.5) + 2 + 2 = 13.5 ms of spins, the model's schedule of this
    # graph; whatever the spins really took, within the bounds of a greedy schedule (Brent:
    # at most W/2 + S, which a schedule that ran nothing in parallel, W, exceeds unless a
    # preempted serial spin made S that long).
    assert r["2"] >= 13.5 and max(m["work_ms"] / 2, m["span_ms"]) <= r["2"] <= m["work_ms"] / 2 + m["span_ms"]


def test_the_model_refuses_a_trace_of_several_threads(tmp_path):
    trace = traced_probe(tmp_path, 2)
    done = subprocess.run([str(MODEL), str(trace)], capture_output=True, text=True, timeout=60)
    assert done.returncode == 1 and str(trace) in done.stderr and "1-thread run" in done.stderr, done.stderr
    bad = tmp_path / "bad.csv"
    bad.write_text("thread,t_ns,event\n0,1,create\n")
    done = subprocess.run([str(MODEL), str(bad)], capture_output=True, text=True, timeout=60)
    assert done.returncode == 1 and f"{bad}:1" in done.stderr and "v2" in done.stderr, done.stderr
