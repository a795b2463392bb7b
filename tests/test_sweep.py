"""The measurement engine (scripts/sweep.py) against fake sbvh binaries (conftest.FakeEnv):
samples are processes taken in shuffled rounds with the base in each, disturbed samples are
measured again and left out, cells stop at their precision, an interrupted sweep resumes
without taking any sample twice, cell files are atomic, time-outs are kept as lower bounds;
and two real cells when build/gcc/base/sbvh-NoOpenMP exists."""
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
from sbvhlib import disturbance, files, paths, presets, provenance
from sbvhlib import machine as machinelib
from sbvhlib import results as resultslib
from sbvhlib import scenes as scenelib
from sbvhlib import sweep as sweeplib
from sbvhlib.sweep import cells as sweep_cells
from sbvhlib.sweep import sample as sweep_sample


def run_sweep(argv):
    with quiet():
        return sweep.main(argv)


def records(fx, preset="smoke"):
    return {os.path.relpath(p, os.path.join(fx.results, "fake-box", preset, "cells")): files.read_json(p)
            for p in fx.cells(preset)}


def test_atomic_write_keeps_old_file_on_failure(tmp_path):
    p = tmp_path / "sub" / "cell.json"
    files.write_json_atomic(p, {"a": 1})
    assert files.read_json(p) == {"a": 1}
    with pytest.raises(TypeError):
        files.write_json_atomic(p, {"a": object()})  # not serialisable: fails before anything is written
    assert files.read_json(p) == {"a": 1}, "old content kept after a failed write"
    assert os.listdir(p.parent) == ["cell.json"], f"temporary files left: {os.listdir(p.parent)}"


def test_samples_are_processes_in_shuffled_rounds_with_the_base_in_each(fake_env):
    fx = fake_env
    argv = fx.args("--variants", "NoOpenMP", "Tasks", "NoTaskingFor", "--no-render", "--no-noise")
    assert run_sweep(argv) == 0
    # 2 scenes x 2 compilers x (base + 2 variants x 2 thread counts) = 20 cells, 2 samples each
    recs = records(fx)
    assert len(recs) == 20 and all(len(r["samples"]) == 2 for r in recs.values()), {k: len(r["samples"]) for k, r in recs.items()}
    assert len(fx.calls()) == 40, "one process per sample"
    state = files.read_json(os.path.join(fx.results, "fake-box", "smoke", "rounds.json"))
    orders = [r["order"] for r in state["rounds"]]
    assert len(orders) == 2 and sorted(orders[0]) == sorted(orders[1]) and orders[0] != orders[1], \
        "each round visits every cell, in an order shuffled afresh"
    assert state["seed"] == 20261215 and state["stopped"] == "every cell has its samples"
    bases = [k for k in orders[0] if "/NoOpenMP/" in k]
    assert orders[0][:len(bases)] == bases and len(bases) == 4, \
        "in the first round the bases go first: their times set the others' time-outs"
    assert [k for k in orders[1] if "/NoOpenMP/" in k] != orders[1][:4], "later rounds are shuffled throughout"
    for r in recs.values():
        assert [s["round"] for s in r["samples"]] == [0, 1]
        s = r["samples"][0]
        for k in ("round", "position", "started", "command", "wall_s", "report", "value", "disturbed", "timeout_s"):
            assert k in s, f"sample lacks {k}"
        assert len(s["report"]["rep_usage"]) == 3, "warm-up + 2 timed reps, each with its usage"
        assert r["precision"]["n"] == 2 and r["machine"]["name"] == "fake-box"
    # Another seed, another order; the same seed, the same order.
    other = FakeEnv()
    with other:
        assert run_sweep(other.args("--variants", "NoOpenMP", "Tasks", "NoTaskingFor", "--no-render", "--no-noise",
                                    "--seed", "7")) == 0
        o2 = files.read_json(os.path.join(other.results, "fake-box", "smoke", "rounds.json"))
    assert [r["order"] for r in o2["rounds"]][0] != orders[0]


def test_resume_takes_no_sample_twice(fake_env):
    fx = fake_env
    argv = fx.args("--variants", "NoOpenMP", "Tasks", "NoTaskingFor", "--no-render", "--no-noise")
    assert run_sweep(argv + ["--max-cells", "7"]) == 0
    assert len(fx.calls()) == 7
    assert run_sweep(argv) == 0, "resumed run"
    assert len(fx.calls()) == 40, f"the resumed run takes the 33 missing samples, took {len(fx.calls()) - 7}"
    assert run_sweep(argv) == 0 and len(fx.calls()) == 40, "a third run takes nothing"
    keys = [(r["key"], s["round"]) for r in records(fx).values() for s in r["samples"]]
    assert len(keys) == len(set(keys)) == 40, "no cell sampled twice in one round"
    leftovers = [f for f in fx.cells() if not f.endswith(".json")]
    assert not leftovers, f"temporary files in cells/: {leftovers}"
    # Changed settings start the affected cells again.
    assert run_sweep(argv + ["--threads", "1"]) == 0


def test_disturbed_samples_are_measured_again_and_left_out(fake_env, monkeypatch):
    fx = fake_env
    monkeypatch.setenv("FAKE_STEAL_VARIANT", "Tasks")  # half of every rep stolen
    monkeypatch.setenv("FAKE_BUILD_S", "0.1")  # reps long enough to pass the jiffy floors
    fx.scenes = fx.scenes[:1]
    argv = fx.args("--variants", "NoOpenMP", "Tasks", "--compilers", "gcc", "--threads", "2", "--no-render",
                   "--no-noise")
    assert run_sweep(argv) == 0
    recs = records(fx)
    tasks = recs["build/alpha/gcc/Tasks/t002.json"]
    # Every sample of Tasks is disturbed: each round measures it 1 + RETRIES times.
    assert len(tasks["samples"]) == 2 * (1 + sweep_cells.RETRIES)
    assert all(s["disturbed"] and "steal" in s["disturbance"][0] for s in tasks["samples"])
    assert [s["retry_of"] is not None for s in tasks["samples"]] == [False, True, True] * 2
    assert tasks["precision"]["disturbed_samples"] == 6
    base = recs["build/alpha/gcc/NoOpenMP/t001.json"]
    assert len(base["samples"]) == 2 and not any(s["disturbed"] for s in base["samples"])
    assert resultslib.valid_samples(tasks) == [s for s in tasks["samples"] if s["status"] == "ok"], \
        "with fewer than 3 undisturbed samples, all are used (and the cell is marked)"


def test_rep_disturbance_thresholds():
    quiet_rep = {"wall_ms": 1000, "cpu_ms": 995, "steal_ms": 10, "foreign_cpu_ms": 20}
    assert disturbance.rep_disturbance(quiet_rep, 1) == []
    assert disturbance.rep_disturbance(dict(quiet_rep, steal_ms=80), 2)[0].startswith("steal")
    assert disturbance.rep_disturbance(dict(quiet_rep, foreign_cpu_ms=150), 2)[0].startswith("other processes")
    assert disturbance.rep_disturbance(dict(quiet_rep, cpu_ms=700), 1)[0].startswith("off the CPU")
    assert disturbance.rep_disturbance(dict(quiet_rep, cpu_ms=700), 2) == [], "off-CPU time only counts at 1 thread"
    assert disturbance.rep_disturbance({"wall_ms": 40, "cpu_ms": 40, "steal_ms": 10, "foreign_cpu_ms": 20}, 1) == [], \
        "below the jiffy floors nothing is called a disturbance"


def test_cells_stop_at_their_precision(fake_env, monkeypatch):
    fx = fake_env
    fx.scenes = fx.scenes[:1]
    base = ["--variants", "NoOpenMP", "Tasks", "--compilers", "gcc", "--threads", "2", "--no-render", "--no-noise",
            "--min-samples", "6", "--max-samples", "12"]
    # Steady times: +/-3% is reached with the 6 samples an interval needs, no more.
    assert run_sweep(fx.args(*base)) == 0
    recs = records(fx)
    assert all(len(r["samples"]) == 6 and r["precision"]["reached"] for r in recs.values()), \
        {k: (len(r["samples"]), r["precision"]) for k, r in recs.items()}
    # 40% jitter: the cells take samples up to their maximum and say what precision they reached.
    shutil.rmtree(os.path.join(fx.results, "fake-box"))
    monkeypatch.setenv("FAKE_JITTER", "0.4")
    assert run_sweep(fx.args(*base)) == 0
    recs = records(fx)
    assert all(len(r["samples"]) == 12 and not r["precision"]["reached"] for r in recs.values())
    assert all(r["precision"]["relative_half_width"] > 0.03 for r in recs.values())


def test_the_budget_stops_the_sweep_and_a_rerun_resumes(fake_env):
    fx = fake_env
    argv = fx.args("--variants", "NoOpenMP", "Tasks", "--no-render", "--no-noise")
    assert run_sweep(argv + ["--budget", "0"]) == 0
    assert len(fx.calls()) == 0, "no sample starts after the budget"
    assert run_sweep(argv) == 0 and len(fx.calls()) == 2 * 2 * 3 * 2


def test_dry_run_and_list_run_nothing(fake_env):
    fx = fake_env
    out = io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(io.StringIO()):
        assert sweep.main(fx.args("--dry-run", "--no-noise")) == 0
    assert not fx.calls() and not fx.cells(), "dry run ran or wrote something"
    lines = [ln for ln in out.getvalue().splitlines() if ln.startswith("pending")]
    # smoke: 2 scenes x 2 compilers x (1 + 7 x 2) builds, 8 renders, 5 relayout renders (the
    # base and the 4 variants whose recursion is parallel), 1 convergence
    assert len(lines) == 60 + 8 + 5 + 1, f"expected 74 pending cells, listed {len(lines)}"


def test_kinds_select_cells(fake_env):
    fx = fake_env
    out = io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(io.StringIO()):
        assert sweep.main(fx.args("--dry-run", "--kinds", "render", "relayout")) == 0
    lines = [ln for ln in out.getvalue().splitlines() if ln.startswith("pending")]
    assert len(lines) == 8 + 5 and all(" render/" in ln or " relayout/" in ln for ln in lines), lines


def test_timeout_is_recorded_as_a_lower_bound_and_kept(fake_env, monkeypatch):
    fx = fake_env
    monkeypatch.setenv("FAKE_SLOW_VARIANT", "ParallelFor")  # 0.5 s per build, 3 builds
    fx.scenes = fx.scenes[:1]
    argv = fx.args("--variants", "NoOpenMP", "ParallelFor", "--compilers", "gcc", "--threads", "2",
                   "--no-render", "--no-noise", "--timeout-min", "0.8", "--timeout-max", "0.8")
    t0 = time.monotonic()
    assert run_sweep(argv) == 0, "a time-out is not a failure"
    assert time.monotonic() - t0 < 8, "the slow cell was stopped"
    rec = files.read_json(os.path.join(fx.results, "fake-box", "smoke", "cells", "build", "alpha", "gcc", "ParallelFor",
                                       "t002.json"))
    assert rec["status"] == "timed_out"
    assert rec["partial_build_ms"] == [500.0], f"the completed warm-up build is kept: {rec['partial_build_ms']}"
    assert rec["build_ms_mean_lower_bound"] > 0
    timed_out = [s for s in rec["samples"] if s["status"] == "timed_out"]
    assert len(timed_out) == presets.Sampling(1, 1).timeouts == 3, "sampled until 3 samples timed out (claim 7a)"
    assert all(s["build_ms_mean_lower_bound"] > 0 for s in timed_out), "each sample keeps its own bound"
    n = len(fx.calls())
    assert run_sweep(argv) == 0 and len(fx.calls()) == n, "a cell with its time-outs is not measured again"
    assert run_sweep(argv + ["--retry-timeouts"]) == 0 and len(fx.calls()) == n + 1, "--retry-timeouts does"


def test_interrupt_leaves_no_partial_cell(fake_env):
    fx = fake_env
    fx.scenes = fx.scenes[:1]
    # The slow cell's 3 builds take 3 x 100 x 0.02 s = 6 s: far longer than the signal
    # takes to arrive, even on a loaded machine.
    env = dict(os.environ, FAKE_SLOW_VARIANT="Tasks", FAKE_BUILD_S="0.02")
    argv = [sys.executable, os.path.join(ROOT, "scripts", "sweep.py")] + fx.args(
        "--variants", "NoOpenMP", "Tasks", "--compilers", "gcc", "--threads", "2", "--no-render", "--no-noise")
    # SIGINT back to its default in the child: a shell's background job (`make test &`) ignores it,
    # and Python then leaves it ignored instead of raising KeyboardInterrupt.
    p = subprocess.Popen(argv, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                         preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    deadline = time.monotonic() + 20
    while time.monotonic() < deadline:  # wait until the slow Tasks cell is running
        if any(c[0] == "Tasks" for c in fx.calls()):
            break
        time.sleep(0.05)
    time.sleep(0.2)
    p.send_signal(signal.SIGINT)
    _, err = p.communicate(timeout=30)
    assert p.returncode == 130, f"interrupted sweep exits 130, got {p.returncode}: {err[-500:]}"
    assert "resume" in err, "says how to resume"
    recs = records(fx)
    assert all(n.endswith(".json") for n in recs), f"no temporary files: {list(recs)}"
    assert all(not r["samples"] or r["variant"] != "Tasks" for r in recs.values()), "no sample of the interrupted cell"


def test_render_convergence_and_noise_cells(fake_env):
    fx = fake_env
    fx.scenes = fx.scenes[:1]
    argv = fx.args("--variants", "NoOpenMP", "Taskloop", "--compilers", "clang", "--threads", "1", "2")
    assert run_sweep(argv) == 0
    mr = resultslib.load(fx.results)["fake-box"]
    assert mr.preset == "smoke"
    assert len(mr.renders) == 2, f"one render cell per variant: {list(mr.renders)}"
    assert all(len(g) == 2 for g in mr.render_groups("alpha", "clang", "Taskloop")), "a fresh build per sample, 2 reps"
    assert len(mr.relayouts) == 2, f"both variants are rendered relaid out too: {list(mr.relayouts)}"
    assert mr.render_locality("alpha", "clang", "Taskloop"), "render samples carry the locality replay"
    relaid = [c for c in fx.calls() if "--relayout" in c]
    assert relaid and all(c[c.index("--relayout") + 1] == "dfs" and "--locality" in c for c in relaid)
    assert all("--relayout" not in c for c in fx.calls() if c[2] == "render" and c not in relaid)
    conv = next(iter(mr.convergence.values()))
    assert conv["status"] == "ok" and os.path.exists(os.path.join(mr.folder, conv["image"])), "reference image kept"
    assert conv["opencl"]["platform"] == "FakeCL"
    assert "--background" in conv["samples"][0]["command"], "figure 5's reference is rendered on a grey background"
    calls = [c for c in fx.calls() if c[2] == "render"]
    tl = [c for c in calls if c[0] == "Taskloop"][0]
    assert tl[tl.index("--threads") + 1] == "2", "the render sweep builds with the most threads"
    if (paths.GENERATED_SCENES / "interior-10k.glb").exists():
        assert len(mr.noise_arms()) == 2 and all(len(a) == 2 for a in mr.noise_arms()), "two identical noise arms"


def test_the_budget_stops_the_retries_of_a_disturbed_sample(fake_env, monkeypatch):
    fx = fake_env
    monkeypatch.setenv("FAKE_STEAL_VARIANT", "Tasks")  # every sample disturbed: each would be retried
    monkeypatch.setenv("FAKE_BUILD_S", "0.1")
    fx.scenes = fx.scenes[:1]
    argv = fx.args("--variants", "Tasks", "--compilers", "gcc", "--threads", "2", "--no-render", "--no-noise",
                   "--budget", "0.05")
    assert run_sweep(argv) == 0
    rec = records(fx)["build/alpha/gcc/Tasks/t002.json"]
    assert len(rec["samples"]) == 1 and rec["samples"][0]["disturbed"], "a retry after the budget is a sample too"


MANYCORE_TASKING = ("TaskingOnly", "Tasks", "Taskloop")
MANYCORE_AXIS_ONLY = ("NoTaskingTasks", "NoTaskingTaskloop", "NoTaskingFor")


def test_manycore_preset_cells(fake_env):
    """A 16-core machine: dragon; the base at 1 thread, the tasking variants at 2-16 (claims 1, 2,
    4), the axis-only ones at 3 and 16 (claim 6 compares those), ParallelFor at 2, 8, 16 (7)."""
    fx = fake_env
    p = presets.PRESETS["manycore"]
    assert p.scenes == ("dragon",) and p.threads == (1, 2, 4, 8, 12, 16)
    args = sweep.parse_args(["--preset", "manycore", "--build", fx.build, "--scenes", fx.scenes[0]])
    cfg, scenes, _ = sweeplib.configure(args)
    cells = sweeplib.make_cells(cfg, scenes)
    got = sorted((c.kind, c.compiler, c.variant, c.threads) for c in cells)
    want = sorted([("build", c, "NoOpenMP", 1) for c in ("gcc", "clang")] +
                  [("build", c, v, t) for c in ("gcc", "clang") for v in MANYCORE_TASKING for t in (2, 4, 8, 12, 16)] +
                  [("build", c, v, t) for c in ("gcc", "clang") for v in MANYCORE_AXIS_ONLY for t in (3, 16)] +
                  [("build", c, "ParallelFor", t) for c in ("gcc", "clang") for t in (2, 8, 16)] +
                  [("noise", "clang", "NoOpenMP", 1)] * 2)  # its two identical arms
    assert got == want
    assert cfg.warmup == 0 and cfg.reps == 1 and cfg.render is None and cfg.noise == presets.PRESETS["manycore"].noise
    # --threads replaces every variant's thread counts, as it does elsewhere.
    cfg, scenes, _ = sweeplib.configure(sweep.parse_args(["--preset", "manycore", "--build", fx.build, "--scenes",
                                                       fx.scenes[0], "--threads", "1", "4"]))
    assert {c.threads for c in sweeplib.make_cells(cfg, scenes) if c.variant == "NoTaskingFor"} == {1, 4}


def test_target_preset_cells(fake_env):
    """Issue 12's targets: dragon, the base at 1 thread, the variants they compare at 2 only,
    clang, and Embree at 2 where its driver is built."""
    fx = fake_env
    cfg, scenes, _ = sweeplib.configure(sweep.parse_args(["--preset", "target", "--build", fx.build, "--scenes",
                                                       fx.scenes[0]]))
    got = sorted((c.compiler, c.variant, c.threads) for c in sweeplib.make_cells(cfg, scenes) if c.kind == "build")
    want = [("clang", "NoOpenMP", 1)] + [("clang", v, 2) for v in presets.PRESETS["target"].variants[1:]]
    if cfg.embree:
        want.append((cfg.embree, "Embree", 2))
    assert got == sorted(want)
    assert cfg.render is None and cfg.noise == presets.PRESETS["target"].noise and cfg.sampling.precision == 0.02


def test_every_preset_that_compares_has_noise_arms_sampled_for_power():
    # Issue 42: identical arms in every preset, 40 an arm where the budget allows (3% at 80%
    # power with the 3-4% spread of a sample here); `large` compares nothing, `smoke` is a test.
    for name, p in presets.PRESETS.items():
        if name == "large":
            assert p.noise is None
        elif name != "smoke":
            assert p.noise is not None and p.noise.arms == 2, name
            assert p.noise.sampling.min_samples >= 40 and p.noise.sampling == presets.NOISE_SAMPLES, name


def test_large_preset_cells_verify_their_builds(fake_env):
    """The paper's largest scene size (issue 43): the base, the fastest paper and future variants
    at 1 and 2 threads with both compilers, each build sample verified, renders with clang;
    its results never stand for the machine's study."""
    fx = fake_env
    cfg, scenes, _ = sweeplib.configure(sweep.parse_args(["--preset", "large", "--build", fx.build, "--scenes",
                                                       fx.scenes[0]]))
    cells = sweeplib.make_cells(cfg, scenes)
    got = sorted((c.kind, c.compiler, c.variant, c.threads) for c in cells)
    want = sorted([("build", c, "NoOpenMP", 1) for c in ("gcc", "clang")] +
                  [("build", c, v, t) for c in ("gcc", "clang") for v in ("TaskingOnly", "FutureNodeChunks")
                   for t in (1, 2)] +
                  [("render", "clang", "NoOpenMP", 1), ("render", "clang", "TaskingOnly", 2),
                   ("render", "clang", "FutureNodeChunks", 2)])
    assert got == want
    build = next(c for c in cells if c.kind == "build")
    cmd = sweep_sample.sample_command(cfg, build, "sbvh", "r.json", None)
    assert "--verify" in cmd and build.spec["verify"] is True
    render = next(c for c in cells if c.kind == "render")
    assert "--verify" not in sweep_sample.sample_command(cfg, render, "sbvh", "r.json", None)
    # Other presets' build commands and specs are as before (their result sets resume).
    cfg, scenes, _ = sweeplib.configure(sweep.parse_args(["--preset", "smoke", "--build", fx.build, "--scenes",
                                                       fx.scenes[0]]))
    build = next(c for c in sweeplib.make_cells(cfg, scenes) if c.kind == "build")
    assert "--verify" not in sweep_sample.sample_command(cfg, build, "sbvh", "r.json", None) and "verify" not in build.spec
    assert "large" in resultslib.APART_PRESETS


def test_manycore_results_are_the_study_of_their_machine(fake_env):
    fx = fake_env
    assert run_sweep(fx.args("--preset", "manycore", "--scenes", fx.scenes[0], "--max-cells", "3")) == 0
    calls = fx.calls()
    assert len(calls) == 3 and all(c[c.index("--warmup") + 1] == "0" for c in calls)
    mr = resultslib.load(fx.results)["fake-box"]
    assert mr.preset == "manycore", "figures and report read a machine that has only manycore results"


def test_manycore_preset_ends_within_9_minutes():
    p = presets.PRESETS["manycore"]
    # No sample starts after budget_s and none outlives its time-out (time-outs are clipped to
    # [timeout_min, timeout_max]); the rest is the sweep's start (machine probe) and its end.
    assert p.budget_s + max(p.timeout_min, p.timeout_max) + 15 <= 9 * 60
    # A timed-out gcc ParallelFor sample bounds the build below by timeout_factor x the base
    # (one timed build, no warm-up): at least claim 7a's 2x with 10% to spare for the base's spread.
    assert p.warmup + p.reps == 1 and p.timeout_factor >= 2.0 * 1.1
    cfg = sweeplib.configure(sweep.parse_args(["--preset", "manycore", "--scenes", __file__]))[0]
    scene = scenelib.Scene("dragon", None, "shared", 871414)
    for base in (None, 10.0, 4500.0, 1e6):
        for v in ("NoOpenMP", "ParallelFor"):
            cell = sweeplib.Cell("build", scene, "gcc", v, 16, p.sampling)
            assert sweeplib.sample_timeout(cfg, cell, base) <= p.timeout_max


def test_machine_of_a_copy_without_git_or_cmake_cache(fake_env, monkeypatch):
    """The portable bundle: its run.sh names the commit it was made from, and its binaries'
    compilers are not this machine's (the fake build has no CMake cache either)."""
    from sbvhlib import machine
    monkeypatch.setenv("SBVH_GIT_COMMIT", "0123abc")
    monkeypatch.setenv("SBVH_GIT_DIRTY", "1")
    monkeypatch.setenv("SBVH_GIT_SOURCES", "")
    assert machine.git_info() == {"commit": "0123abc", "dirty": True, "branch": None, "sources": None}
    monkeypatch.setenv("SBVH_GIT_SOURCES", "abc123")
    assert machine.git_info()["sources"] == "abc123"
    gcc = machine.compiler_versions(fake_env.build, ["gcc"])["gcc"]
    assert "cxx_version" not in gcc and gcc["sbvh_version"].startswith("sbvh NoOpenMP gcc"), gcc


def test_thread_ladder_and_machine_name():
    assert presets.thread_ladder(2) == [1, 2]
    assert presets.thread_ladder(8) == list(range(1, 9))
    lad = presets.thread_ladder(56)
    assert lad[:8] == list(range(1, 9)) and lad[-1] == 56 and 20 in lad, lad
    assert presets.parse_threads(["1-3", "8,16"]) == [1, 2, 3, 8, 16]
    from sbvhlib import machine
    assert machine.cpu_slug("Intel(R) Xeon(R) w7-3465X") == "intel-xeon-w7-3465x"
    assert machine.cpu_slug("Intel(R) Core(TM) i7-6700K CPU @ 4.00GHz") == "intel-core-i7-6700k"
    assert machine.machine_name("My Box!") == "my-box"
    assert machine.machine_name().endswith(f"-{machine.cpu_count()}c")


def test_real_binaries_two_cells():
    scene = paths.GENERATED_SCENES / "spanning.glb"
    if real_binary() is None or not scene.exists():
        pytest.skip(f"no {paths.BUILD}/gcc binaries or generated scenes (make scenes)")
    d = tempfile.mkdtemp()
    try:
        argv = ["--preset", "smoke", "--results", d, "--machine", "real", "--build", str(paths.BUILD), "--scenes",
                "spanning", "--compilers", "gcc", "--variants", "NoOpenMP", "Tasks", "--threads", "2", "--no-render",
                "--no-noise", "--no-progress"]
        assert run_sweep(argv) == 0, "real sweep"
        mr = resultslib.load(d)["real"]
        c = mr.build_cell("spanning", "gcc", "Tasks", 2)
        # The smoke preset wants two undisturbed samples; a disturbed one is measured again and
        # kept, and with fewer than 3 undisturbed the statistics use every finished sample.
        ok = [s for s in c["samples"] if s["status"] == "ok"]
        clean = [s for s in ok if not s.get("disturbed")]
        why = [s.get("disturbance") for s in ok if s.get("disturbed")]
        assert len(clean) == 2, f"two undisturbed samples, got {len(clean)} (disturbed: {why})"
        assert len(mr.build_ms("spanning", "gcc", "Tasks", 2)) == len(ok), why
        assert c["openmp_runtime"]["name"] == "libgomp"
        usage = c["samples"][0]["report"]["rep_usage"]
        assert len(usage) == 3 and all("cpu_ms" in u and "steal_ms" in u for u in usage)
        assert c["report"]["tree_hash"] == mr.build_cell("spanning", "gcc", "NoOpenMP", 1)["report"]["tree_hash"]
    finally:
        shutil.rmtree(d)


def test_every_sample_records_the_host_probe(fake_env):
    """Each sample carries the host-speed probe (sbvhlib/probe.py) timed before and after its
    process, and the report summarises it: its spread, and Spearman's rho of the samples'
    times (over their cells' medians) against it."""
    from sbvhlib import report
    fx = fake_env
    fx.scenes = fx.scenes[:1]
    argv = fx.args("--variants", "NoOpenMP", "--compilers", "gcc", "--threads", "1", "--no-render", "--no-noise")
    assert run_sweep(argv) == 0
    samples = [s for r in records(fx).values() for s in r["samples"]]
    assert samples and all(len(s["probe_ms"]) == 2 and min(s["probe_ms"]) > 0 for s in samples), samples
    # A result set whose times follow the probe exactly: rho 1; one without probes: no line.
    cell = {"samples": [{"status": "ok", "value": 100.0 + k, "probe_ms": [30.0 + k, 30.0 + k]} for k in range(12)]}
    text = "\n".join(report.probe_lines([cell]))
    assert "median 35.5 ms" in text and "Spearman's rho 1.00" in text and "12 samples" in text, text
    assert report.probe_lines([{"samples": [{"status": "ok", "value": 1.0}]}]) == []


def _scale_base(pdir, factor):
    """Multiply every base sample of a stored result set by factor (a faster or slower day)."""
    for dirpath, _, names in os.walk(os.path.join(pdir, "cells", "build")):
        for n in names:
            path = os.path.join(dirpath, n)
            rec = files.read_json(path)
            if rec["variant"] == "NoOpenMP":
                for s in rec["samples"]:
                    s["value"] *= factor
                files.write_json_atomic(path, rec)


def test_the_host_speed_line_names_the_scenes_it_could_not_compare(fake_env):
    """A scene that no other set of the machine holds is named as not compared, not left out
    silently, so that a reader does not take the line for a check of every scene."""
    fx = fake_env
    argv = fx.args("--variants", "NoOpenMP", "--compilers", "gcc", "--threads", "1", "--no-render", "--no-noise")
    assert run_sweep(argv) == 0
    smoke = os.path.join(fx.results, "fake-box", "smoke")
    other = os.path.join(fx.results, "fake-box", "bench")
    shutil.copytree(smoke, other)
    shutil.rmtree(os.path.join(other, "cells", "build", "beta"))
    from sbvhlib import host_speed
    (line,) = host_speed.report_lines(resultslib.load(fx.results, "smoke")["fake-box"])
    assert "alpha gcc 1.00x" in line and "not compared: beta gcc (no other set holds it)" in line, line
    assert "Within 1.5x" in line, line


def test_a_base_far_off_the_machines_other_result_sets_is_warned_of_and_reported(fake_env):
    fx = fake_env
    fx.scenes = fx.scenes[:1]
    argv = fx.args("--variants", "NoOpenMP", "Tasks", "--compilers", "gcc", "--threads", "2", "--no-render",
                   "--no-noise")
    assert run_sweep(argv) == 0
    smoke = os.path.join(fx.results, "fake-box", "smoke")
    other = os.path.join(fx.results, "fake-box", "bench")
    shutil.copytree(smoke, other)
    _scale_base(other, 1 / 3)  # the machine's other set: its base 3x faster than this one's
    # By default the sweep stops at the first such base sample and stores nothing: the set
    # measured before stays whole, rounds included.
    before = {f: files.read_json(f) for f in fx.cells() + [os.path.join(smoke, n) for n in ("rounds.json", "machine.json")]}
    calls = len(fx.calls())
    err = io.StringIO()
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(err):
        assert sweep.main(argv + ["--force"]) == 3
    assert len(fx.calls()) == calls + 1, "stopped after the one base sample"
    assert {f: files.read_json(f) for f in before} == before, "a stopped --force run changed the stored set"
    assert "--slow-host-ok" in err.getvalue() and "stopped: the host ran slowed" in err.getvalue(), err.getvalue()[-2000:]
    err = io.StringIO()
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(err):
        assert sweep.main(argv + ["--force", "--slow-host-ok"]) == 0
    warned = [line for line in err.getvalue().splitlines() if "host speed" in line]
    assert len(warned) == 1 and "NoOpenMP alpha gcc" in warned[0], err.getvalue()[-2000:]  # once, not per sample
    from sbvhlib import host_speed
    mr = resultslib.load(fx.results, "smoke")["fake-box"]
    (line,) = host_speed.report_lines(mr)
    assert "More than 1.5x off in 1 of 1" in line and "bench" in line, line
    # Against a set 1.2x off, nothing is flagged or warned of.
    _scale_base(other, 3 * 1.2)
    (line,) = host_speed.report_lines(mr)
    assert "Within 1.5x" in line, line
    err = io.StringIO()
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(err):
        assert sweep.main(argv + ["--force"]) == 0
    assert "host speed" not in err.getvalue()
    # Against a set 3x slower, this host is the faster one: not slowed, so the sweep notes it
    # once and measures on; the report still flags the set as not comparable with that one.
    _scale_base(other, 3 / 1.2)
    err = io.StringIO()
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(err):
        assert sweep.main(argv + ["--force"]) == 0
    noted = [line for line in err.getvalue().splitlines() if "host speed" in line]
    assert len(noted) == 1 and noted[0].startswith("note:") and "0.33x" in noted[0], err.getvalue()[-2000:]
    assert "the host ran slowed" not in err.getvalue()
    mr = resultslib.load(fx.results, "smoke")["fake-box"]
    assert mr.build_ms("alpha", "gcc", "NoOpenMP", 1), "the faster base samples were kept"
    (line,) = host_speed.report_lines(mr)
    assert "More than 1.5x off in 1 of 1" in line and "0.33x" in line, line
    _scale_base(other, 1.2 / 3)
    # A set measured on another file of the scene is no reference: neither the sweep nor the
    # report sets this one against it, however far off.
    _scale_base(other, 1 / 3.6)
    for dirpath, _, names in os.walk(os.path.join(other, "cells")):
        for n in names:
            rec = files.read_json(os.path.join(dirpath, n))
            files.write_json_atomic(os.path.join(dirpath, n), dict(rec, scene_sha256="0" * 64))
    err = io.StringIO()
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(err):
        assert sweep.main(argv + ["--force"]) == 0
    assert "host speed" not in err.getvalue()
    assert host_speed.report_lines(resultslib.load(fx.results, "smoke")["fake-box"]) == []


def _ab_compare(fx, *extra):
    """scripts/ab_compare.py on the fake base against itself, at 1 thread, on alpha: (exit, stderr)."""
    import ab_compare
    exe = os.path.join(fx.build, "gcc", "base", "sbvh-NoOpenMP")
    err = io.StringIO()
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(err):
        rc = ab_compare.main(["--a", exe, "--b", exe, "--scene", fx.scenes[0], "--warmup", "0", "--rounds", "2",
                              "--results", fx.results, "--machine", "fake-box", *extra])
    return rc, err.getvalue()


def test_ab_compare_and_ceiling_stop_where_the_base_says_the_host_is_slowed(fake_env):
    """The sweep's slowed-host rule holds in scripts/ab_compare.py and scripts/ceiling.py too:
    a base sample at 1 thread far off the machine's result sets on the same scene file stops
    the run with exit 3 before its round is stored; --slow-host-ok warns once and goes on; a
    set on another file of the scene is no reference."""
    import ceiling
    fx = fake_env
    fx.scenes = fx.scenes[:1]
    assert run_sweep(fx.args("--variants", "NoOpenMP", "--compilers", "gcc", "--threads", "1", "--no-render",
                             "--no-noise")) == 0
    smoke = os.path.join(fx.results, "fake-box", "smoke")
    _scale_base(smoke, 1 / 3)  # the machine's stored base: 3x faster than the fake builds now
    out = os.path.join(fx.dir, "ab.json")
    rc, err = _ab_compare(fx, "--out", out)
    assert rc == 3 and "host speed" in err and "--slow-host-ok" in err, err[-2000:]
    assert files.read_json(out) is None, "nothing stored from a stopped first round"
    rc, err = _ab_compare(fx, "--out", out, "--slow-host-ok")
    assert rc == 0 and err.count("warning: host speed") == 1, err[-2000:]
    speeds = [s["host_speed"] for r in files.read_json(out)["rounds"] for arm in r["samples"].values() for s in arm]
    assert len(speeds) >= 4 and all(2.5 < x < 3.5 for x in speeds), speeds
    # The ceiling judges the one alone, never the copies run together.
    cout = os.path.join(fx.dir, "ceiling.json")
    cargs = ["--exe", os.path.join(fx.build, "gcc", "base", "sbvh-NoOpenMP"), "--scene", fx.scenes[0], "--copies", "2",
             "--warmup", "0", "--rounds", "2", "--results", fx.results, "--machine", "fake-box", "--out", cout,
             "--allow-dirty"]
    with quiet():
        assert ceiling.main(cargs) == 3
    assert files.read_json(cout) is None
    with quiet():
        assert ceiling.main(cargs + ["--slow-host-ok"]) == 0
    rounds = files.read_json(cout)["rounds"]
    assert all(s["host_speed"] > 2.5 for r in rounds for s in r["samples"]["alone"])
    assert all("host_speed" not in s for r in rounds for s in r["samples"]["together"])
    # In line with the stored set: judged, and no warning.
    _scale_base(smoke, 3)
    rc, err = _ab_compare(fx, "--out", os.path.join(fx.dir, "ab2.json"))
    assert rc == 0 and "warning" not in err and "4 base samples at 1 thread" in err, err[-2000:]
    # Against a stored base 3x slower, the samples are the faster ones: kept, noted once.
    _scale_base(smoke, 3)
    out = os.path.join(fx.dir, "ab-fast.json")
    rc, err = _ab_compare(fx, "--out", out)
    assert rc == 0 and err.count("note: host speed") == 1 and "warning" not in err, err[-2000:]
    speeds = [s["host_speed"] for r in files.read_json(out)["rounds"] for arm in r["samples"].values() for s in arm]
    assert len(speeds) >= 4 and all(0.25 < x < 0.45 for x in speeds), speeds
    _scale_base(smoke, 1 / 3)
    # A set measured on another file of the scene is no reference, however far off.
    _scale_base(smoke, 1 / 3)
    for path in fx.cells():
        rec = files.read_json(path)
        files.write_json_atomic(path, dict(rec, scene_sha256="0" * 64))
    rc, err = _ab_compare(fx, "--out", os.path.join(fx.dir, "ab3.json"))
    assert rc == 0 and "host speed not checked" in err, err[-2000:]


def test_cells_measured_from_other_builder_sources_start_again(fake_env, monkeypatch):
    """A resumed sweep does not mix samples of two builders in one cell: a stored cell whose
    builder sources (git_info's `sources`) differ from the tree's starts again; an older
    record that names only its commit is judged by git where both trees were clean, and kept
    where nothing can tell."""
    fx = fake_env
    fx.scenes = fx.scenes[:1]
    argv = fx.args("--variants", "NoOpenMP", "Tasks", "--compilers", "gcc", "--threads", "2", "--no-render",
                   "--no-noise")
    assert run_sweep(argv) == 0
    first = len(fx.calls())
    assert first == 4 and all(r["git"].get("sources") for r in records(fx).values())
    assert run_sweep(argv) == 0 and len(fx.calls()) == first, "same sources: nothing to take again"

    def rewrite(change):
        for path in fx.cells():
            rec = files.read_json(path)
            change(rec["git"])
            files.write_json_atomic(path, rec)
    rewrite(lambda g: g.update(sources="0" * 16))
    err = io.StringIO()
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(err):
        assert sweep.main(argv) == 0
    assert len(fx.calls()) == 2 * first, "every cell measured again"
    assert "2 cell(s) start again" in err.getvalue() and "other builder sources" in err.getvalue(), err.getvalue()
    assert all(r["git"]["sources"] != "0" * 16 and len(r["samples"]) == 2 for r in records(fx).values())

    # Records from before `sources` existed: git's word on the two commits decides.
    rewrite(lambda g: (g.pop("sources"), g.update(commit="f" * 40, dirty=False)))
    now = {"commit": "e" * 40, "dirty": False, "sources": "1" * 16}
    old = {"commit": "f" * 40, "dirty": False}
    monkeypatch.setattr(provenance.machine, "same_sources", lambda a, b: None)
    assert provenance.measured_from_other_sources(old, now) is None, "git cannot tell: kept"
    monkeypatch.setattr(provenance.machine, "same_sources", lambda a, b: True)
    assert provenance.measured_from_other_sources(old, now) is None
    assert provenance.measured_from_other_sources(dict(old, dirty=True), now) is None
    monkeypatch.setattr(provenance.machine, "same_sources", lambda a, b: False)
    assert "fffffff" in provenance.measured_from_other_sources(old, now)
    assert provenance.measured_from_other_sources(dict(old, dirty=True), now) is None, "a dirty tree: git cannot tell"
    assert provenance.measured_from_other_sources({}, now) is None
    # This run's tree as clean and without `sources` too, whatever the checkout's state.
    monkeypatch.setattr(machinelib, "git_info", lambda root=None: {"commit": "e" * 40, "dirty": False,
                                                                          "branch": "main", "sources": None})
    assert run_sweep(argv) == 0 and len(fx.calls()) == 3 * first, "git said the sources differ"
    monkeypatch.setattr(provenance.machine, "same_sources", lambda a, b: None)
    assert run_sweep(argv) == 0 and len(fx.calls()) == 3 * first, "git cannot tell: the samples are kept"


def test_cells_measured_on_another_scene_file_start_again(fake_env):
    """A scene's name in the spec cannot tell a replaced file (a real scene fetched anew, a
    generated one made from other manifest parameters): each cell stores its scene file's
    SHA-256, and a resumed sweep starts a cell again where the file differs; a record from
    before the hash was stored is kept."""
    fx = fake_env
    fx.scenes = fx.scenes[:1]
    argv = fx.args("--variants", "NoOpenMP", "--compilers", "gcc", "--threads", "1", "--no-render", "--no-noise")
    assert run_sweep(argv) == 0
    first = len(fx.calls())
    sha = files.sha256_of(fx.scenes[0])
    assert first == 2 and [r.get("scene_sha256") for r in records(fx).values()] == [sha]
    assert run_sweep(argv) == 0 and len(fx.calls()) == first, "the same file: nothing to take again"

    with open(fx.scenes[0], "ab") as f:
        f.write(b" and one byte more")
    err = io.StringIO()
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(err):
        assert sweep.main(argv) == 0
    assert len(fx.calls()) == 2 * first, "the cell measured again"
    assert f"another file of the scene (SHA-256 {sha[:12]})" in err.getvalue(), err.getvalue()
    (rec,) = records(fx).values()
    assert rec["scene_sha256"] == files.sha256_of(fx.scenes[0]) != sha and len(rec["samples"]) == 2

    for path in fx.cells():  # a record from before the hash: kept
        old = files.read_json(path)
        old.pop("scene_sha256")
        files.write_json_atomic(path, old)
    with open(fx.scenes[0], "ab") as f:
        f.write(b"!")
    assert run_sweep(argv) == 0 and len(fx.calls()) == 2 * first
    assert provenance.measured_on_another_scene_file(None, sha) is None
    assert provenance.measured_on_another_scene_file(sha, None) is None, "a scene that cannot be read: nothing to judge"


def _builder_repo(tmp_path):
    """A git repository in tmp_path with one file under each of base/, patches/ and omp/ (not yet
    committed); returns a function that runs git there."""
    def git(*args):
        return subprocess.run(["git", "-c", "user.name=t", "-c", "user.email=t@t", *args], cwd=tmp_path, check=True,
                              capture_output=True, text=True).stdout.strip()
    git("init", "-q")
    for d in ("base", "patches", "omp"):
        (tmp_path / d).mkdir()
        (tmp_path / d / "a").write_text("1\n")
    return git


def test_sources_id_names_the_builder_sources_as_they_are(tmp_path):
    """sources_id changes with a committed or uncommitted change under base/ and with a new
    file there or under tools/, and not with a change elsewhere."""
    from sbvhlib import machine
    git = _builder_repo(tmp_path)
    (tmp_path / "CMakeLists.txt").write_text("x\n")
    (tmp_path / "README.md").write_text("x\n")
    git("add", "-A"), git("commit", "-qm", "one")
    ids = [machine.sources_id(tmp_path)]
    (tmp_path / "README.md").write_text("y\n")
    git("commit", "-qam", "docs")
    assert machine.sources_id(tmp_path) == ids[0], "a change outside the builder's sources"
    (tmp_path / "base" / "a").write_text("2\n")
    ids.append(machine.sources_id(tmp_path))
    git("commit", "-qam", "code")
    assert machine.sources_id(tmp_path) == ids[1], "the same sources, committed or not"
    (tmp_path / "omp" / "new.cpp").write_text("int x;\n")
    ids.append(machine.sources_id(tmp_path))
    (tmp_path / "tools" / "embree").mkdir(parents=True)  # the Embree row's driver is timed too
    (tmp_path / "tools" / "embree" / "bvh.cpp").write_text("int y;\n")
    ids.append(machine.sources_id(tmp_path))
    assert None not in ids and len(set(ids)) == 4, ids
    assert machine.sources_id(tmp_path / "base" / "missing") is None


def test_a_record_of_a_clean_commit_is_judged_by_that_commits_sources(tmp_path, monkeypatch):
    """A record that names only its clean commit (no `sources`), against a tree that names its
    sources but is dirty outside the builder (an uncommitted result file): sources_id_at()
    hashes the commit's files as sources_id() hashes a tree, so an older builder is told
    apart and the same builder kept, where before the dirt left it to 'nothing can tell'."""
    from sbvhlib import machine
    git = _builder_repo(tmp_path)
    (tmp_path / "base" / "b.bin").write_bytes(bytes(range(256)) * 3)  # any bytes, newlines too
    (tmp_path / "README.md").write_text("x\n")
    git("add", "-A"), git("commit", "-qm", "one")
    one = git("rev-parse", "HEAD")
    assert machine.sources_id_at(one, root=tmp_path) == machine.sources_id(tmp_path)
    (tmp_path / "base" / "a").write_text("2\n")
    git("commit", "-qam", "code")
    two = git("rev-parse", "HEAD")
    assert machine.sources_id_at(two, root=tmp_path) == machine.sources_id(tmp_path) != \
        machine.sources_id_at(one, root=tmp_path)
    assert machine.sources_id_at("0" * 40, root=tmp_path) is None
    (tmp_path / "README.md").write_text("y\n")  # dirty, but not under the builder's sources
    now = {"commit": two, "dirty": True, "sources": machine.sources_id(tmp_path)}
    at = machine.sources_id_at
    monkeypatch.setattr(machine, "sources_id_at", lambda c: at(c, root=tmp_path))
    assert machine.same_builder({"commit": one, "dirty": False}, now) is False
    assert machine.same_builder(now, {"commit": two, "dirty": False}) is True
    assert "other builder sources" in provenance.measured_from_other_sources({"commit": one, "dirty": False}, now)
    assert provenance.measured_from_other_sources({"commit": two, "dirty": False}, now) is None
    assert machine.same_builder({"commit": one, "dirty": True}, now) is None, "a dirty old tree: nothing to hash"


def test_renders_give_pocl_a_fixed_thread_count():
    scene = scenelib.Scene("dragon", None, "shared", 871414)
    render = sweeplib.Cell("render", scene, "clang", "Tasks", 2, presets.Sampling(6, 6))
    build = sweeplib.Cell("build", scene, "clang", "Tasks", 2, presets.Sampling(6, 6))
    env = sweep_sample.render_env(render)
    n = str(machinelib.cpu_count())
    assert env["POCL_MAX_PTHREAD_COUNT"] == env["POCL_CPU_MAX_CU_COUNT"] == n and "PATH" in env
    assert sweep_sample.render_env(build) is None  # builds run in the sweep's own environment

