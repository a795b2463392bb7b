"""The sweep (scripts/sweep.py) against fake sbvh binaries: resuming an interrupted sweep
without rerunning finished cells, atomic cell files, time-outs, Ctrl-C, images kept; and two
real cells when build/gcc/base/sbvh-NoOpenMP exists."""
import contextlib
import io
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time

import pytest

import sweep
from conftest import ROOT, FakeEnv, quiet, real_binary
from sbvhlib import files, paths
from sbvhlib import results as resultslib


def run_sweep(argv):
    with quiet():
        return sweep.main(argv)

def test_atomic_write_keeps_old_file_on_failure():
    d = tempfile.mkdtemp()
    try:
        p = os.path.join(d, "sub", "cell.json")
        files.write_json_atomic(p, {"a": 1})
        assert files.read_json(p) == {"a": 1}, "first write"
        try:
            files.write_json_atomic(p, {"a": object()})  # not serializable: fails half-way
        except TypeError:
            pass
        else:
            raise AssertionError("expected TypeError")
        assert files.read_json(p) == {"a": 1}, "old content kept after a failed write"
        assert os.listdir(os.path.dirname(p)) == ["cell.json"], f"temporary files left: {os.listdir(os.path.dirname(p))}"
    finally:
        shutil.rmtree(d)


def test_resume_skips_finished_cells():
    with FakeEnv() as fx:
        argv = fx.args("--variants", "NoOpenMP", "Tasks", "NoTaskingFor", "--no-render")
        assert run_sweep(argv + ["--max-cells", "3"]) == 0, "budgeted run exits 0"
        first = fx.calls()
        assert len(first) == 3, f"3 cells run under --max-cells 3, saw {len(first)}"
        assert len(fx.cells()) == 3, f"3 cell files, saw {len(fx.cells())}"
        done_keys = {tuple(c[:2] + [c[3], c[c.index('--threads') + 1]]) for c in first}
        # 2 scenes x 2 compilers x (NoOpenMP at 1 + 2 variants x 2 thread counts) = 20 cells
        assert run_sweep(argv) == 0, "resumed run exits 0"
        second = fx.calls()[len(first):]
        assert len(second) == 17, f"resume runs only the 17 missing cells, ran {len(second)}"
        again = {tuple(c[:2] + [c[3], c[c.index('--threads') + 1]]) for c in second}
        assert not (done_keys & again), f"finished cells rerun: {done_keys & again}"
        assert len(fx.cells()) == 20, f"20 cell files, saw {len(fx.cells())}"
        assert run_sweep(argv) == 0 and len(fx.calls()) == 20, "a third run runs nothing"
        # Changed settings rerun the affected cells, and only those.
        assert run_sweep(argv + ["--reps", "3"]) == 0 and len(fx.calls()) == 40, "--reps 3 reruns every build cell"
        rec = files.read_json(fx.cells()[0])
        for k in ("machine", "git", "load_avg_1m_start", "started", "spec", "status", "report", "command", "wall_s"):
            assert k in rec, f"cell record lacks {k}"
        assert rec["spec"]["reps"] == 3 and len(rec["report"]["build_ms"]) == 3, "new spec stored"
        assert rec["machine"]["name"] == "fake-box", "machine name from --machine"
        leftovers = [f for f in fx.cells() if not f.endswith(".json")]
        assert not leftovers, f"temporary files in cells/: {leftovers}"


def test_dry_run_and_list_run_nothing():
    with FakeEnv() as fx:
        out = io.StringIO()
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(io.StringIO()):
            assert sweep.main(fx.args("--dry-run")) == 0, "dry run exits 0"
        assert not fx.calls() and not fx.cells(), "dry run ran or wrote something"
        lines = [l for l in out.getvalue().splitlines() if l.startswith("pending")]
        # smoke: 2 scenes x 2 compilers x (1 + 7 x 2) builds, 8 renders, 1 convergence
        assert len(lines) == 60 + 8 + 1, f"expected 69 pending cells, listed {len(lines)}"


def test_timeout_is_recorded_and_kept():
    with FakeEnv() as fx:
        os.environ["FAKE_SLOW_VARIANT"] = "ParallelFor"  # 0.5 s per build, 3 builds
        fx.scenes = fx.scenes[:1]
        argv = fx.args("--variants", "NoOpenMP", "ParallelFor", "--compilers", "gcc", "--threads", "2",
                       "--no-render", "--timeout-min", "0.8", "--timeout-max", "0.8")
        t0 = time.monotonic()
        assert run_sweep(argv) == 0, "a time-out is not a failure"
        assert time.monotonic() - t0 < 5, "the slow cell was stopped"
        path = os.path.join(fx.results, "fake-box", "cells", "build", "alpha", "gcc", "ParallelFor", "t002.json")
        rec = files.read_json(path)
        assert rec and rec["status"] == "timed_out", f"cell stored as timed out: {rec and rec.get('status')}"
        assert rec["partial_build_ms"] == [500.0], f"the completed warm-up build is kept: {rec['partial_build_ms']}"
        assert rec["build_ms_mean_lower_bound"] > 0, "lower bound recorded"
        n = len(fx.calls())
        assert run_sweep(argv) == 0 and len(fx.calls()) == n, "a timed-out cell is not rerun"
        assert run_sweep(argv + ["--retry-timeouts"]) == 0 and len(fx.calls()) == n + 1, "--retry-timeouts reruns it"


def test_interrupt_leaves_no_partial_cell():
    with FakeEnv() as fx:
        fx.scenes = fx.scenes[:1]
        # The slow cell's 3 builds take 3 x 100 x 0.02 s = 6 s: far longer than the signal
        # takes to arrive, even on a loaded machine.
        env = dict(os.environ, FAKE_SLOW_VARIANT="Tasks", FAKE_BUILD_S="0.02")
        argv = [sys.executable, os.path.join(ROOT, "scripts", "sweep.py")] + fx.args(
            "--variants", "NoOpenMP", "Tasks", "--compilers", "gcc", "--threads", "2", "--no-render")
        p = subprocess.Popen(argv, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        deadline = time.monotonic() + 20
        while time.monotonic() < deadline:  # wait until the slow Tasks cell is running
            calls = fx.calls()
            if any(c[0] == "Tasks" for c in calls):
                break
            time.sleep(0.05)
        time.sleep(0.2)
        p.send_signal(signal.SIGINT)
        _, err = p.communicate(timeout=20)
        assert p.returncode == 130, f"interrupted sweep exits 130, got {p.returncode}: {err[-500:]}"
        assert "resume" in err, "says how to resume"
        names = [os.path.relpath(c, fx.results) for c in fx.cells()]
        assert all("Tasks" not in n for n in names), f"no cell file for the interrupted cell: {names}"
        assert all(n.endswith(".json") for n in names), f"no temporary files: {names}"
        assert len(names) == 1, f"the finished NoOpenMP cell is kept: {names}"


def test_render_and_convergence_cells_keep_images():
    with FakeEnv() as fx:
        fx.scenes = fx.scenes[:1]
        argv = fx.args("--variants", "NoOpenMP", "Taskloop", "--compilers", "clang", "--threads", "1", "2")
        assert run_sweep(argv) == 0, "sweep with renders"
        mdir = os.path.join(fx.results, "fake-box")
        renders = resultslib.load(fx.results)["fake-box"].renders
        assert len(renders) == 2, f"one render cell per variant: {list(renders)}"
        conv = files.read_json(os.path.join(mdir, "cells", "convergence", "alpha", "clang", "NoOpenMP", "t001.json"))
        assert conv["status"] == "ok" and os.path.exists(os.path.join(mdir, conv["image"])), "reference image kept"
        assert conv["opencl"]["platform"] == "FakeCL", "OpenCL platform recorded"
        calls = [c for c in fx.calls() if c[2] == "render"]
        assert all("--threads" in c for c in calls), "render cells pass --threads"
        tl = [c for c in calls if c[0] == "Taskloop"][0]
        assert tl[tl.index("--threads") + 1] == "2", "the render sweep builds with the most threads"


def test_thread_ladder_and_machine_name():
    assert sweep.thread_ladder(2) == [1, 2], "2 CPUs"
    assert sweep.thread_ladder(8) == list(range(1, 9)), "8 CPUs: every count"
    lad = sweep.thread_ladder(56)
    assert lad[:8] == list(range(1, 9)) and lad[-1] == 56 and 20 in lad, f"56 CPUs: {lad}"
    assert sweep.parse_threads(["1-3", "8,16"]) == [1, 2, 3, 8, 16], "ranges"
    from sbvhlib import machine
    assert machine.cpu_slug("Intel(R) Xeon(R) w7-3465X") == "intel-xeon-w7-3465x", "xeon slug"
    assert machine.cpu_slug("Intel(R) Core(TM) i7-6700K CPU @ 4.00GHz") == "intel-core-i7-6700k", "i7 slug"
    assert machine.machine_name("My Box!") == "my-box", "explicit name is slugged"
    name = machine.machine_name()
    assert name.endswith(f"-{machine.cpu_count()}c"), f"default name ends with the CPU count: {name}"


def test_real_binaries_two_cells():
    scene = paths.GENERATED_SCENES / "spanning.glb"
    if real_binary() is None or not scene.exists():
        pytest.skip(f"no {paths.BUILD}/gcc binaries or generated scenes (make scenes)")
    d = tempfile.mkdtemp()
    try:
        argv = ["--scale", "smoke", "--results", d, "--machine", "real", "--build", str(paths.BUILD), "--scenes", "spanning", "--compilers", "gcc",
                "--variants", "NoOpenMP", "Tasks", "--threads", "2", "--no-render", "--no-progress", "--no-probe"]
        assert run_sweep(argv) == 0, "real sweep"
        mr = resultslib.load(d)["real"]
        assert len(mr.build_ms("spanning", "gcc", "Tasks", 2)) == 2, "two timed builds"
        c = mr.build_cell("spanning", "gcc", "Tasks", 2)
        assert c["openmp_runtime"]["name"] == "libgomp", f"runtime recorded: {c.get('openmp_runtime')}"
        assert c["report"]["tree_hash"] == mr.build_cell("spanning", "gcc", "NoOpenMP", 1)["report"]["tree_hash"], \
            "same tree"
    finally:
        shutil.rmtree(d)
