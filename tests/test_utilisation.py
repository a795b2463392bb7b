"""scripts/utilisation.py: where the threads of a traced multi-thread build spent their time.
A hand-made trace of two builds on two threads with known busy, waiting and outside times; a
malformed trace; and a real 2-thread trace of a clang variant (skipped without the build)."""
import json
import subprocess
import sys

import pytest

import utilisation as ut  # scripts/ is on the path (conftest)
from sbvhlib import paths

HEADER = "# sbvh task trace v2\nthread,t_ns,event,a,b,c,d,site\n"
# Build 1: region 10 on thread 0 alone, [100, 200]; then the serial set-up of build 2, and
# region 11 on both threads, [1000, 2000]. Thread 0 runs its implicit task 3, then task 5, then
# waits at the closing barrier 1500-1900; thread 1 joins at 1050, waits in the barrier and
# runs task 6 from it (1200-1800).
TRACE = HEADER + """\
0,0,implicit,1,0,1,1,0
0,100,parallel_begin,1,10,2,0,0
0,100,implicit,1,10,2,1,0
0,200,implicit,2,10,2,1,0
0,200,parallel_end,10,1,0,0,0
0,1000,parallel_begin,1,11,2,0,0
0,1000,implicit,1,11,3,2,0
0,1050,create,3,5,4,0,0
0,1060,create,3,6,4,0,0
0,1100,schedule,3,2,5,0,0
0,1500,schedule,5,1,3,0,0
0,1500,sync_wait,9,1,11,3,0
0,1900,sync_wait,9,2,11,3,0
0,1950,implicit,2,11,3,2,0
0,2000,parallel_end,11,1,0,0,0
1,1050,implicit,1,11,4,2,0
1,1050,sync_wait,9,1,11,4,0
1,1200,schedule,4,2,6,0,0
1,1800,schedule,6,1,4,0,0
1,1900,sync_wait,9,2,11,4,0
1,1950,implicit,2,11,4,2,0
"""


def test_known_times_of_a_hand_made_trace(tmp_path):
    f = tmp_path / "t.csv"
    f.write_text(TRACE)
    u = ut.utilisation(f, builds=2, bins=2)
    assert u["window_ms"] == pytest.approx(1000 / 1e6), "the last build's region, after the longest gap"
    t0, t1 = u["threads"]["0"], u["threads"]["1"]
    assert t0["initial"] and not t1["initial"]
    # Thread 0: task 3 1000-1100, task 5 1100-1500, task 3 again 1900-1950, the initial task 1950-2000.
    assert t0["busy_ms"] * 1e6 == pytest.approx(600) and t0["waiting_ms"] == {"barrier": pytest.approx(400 / 1e6)}
    assert t0["outside_ms"] == 0
    # Thread 1: outside 1000-1050 and 1950-2000, waiting 1050-1200 and 1800-1900, busy otherwise.
    assert t1["busy_ms"] * 1e6 == pytest.approx(650) and t1["outside_ms"] * 1e6 == pytest.approx(100)
    assert t1["waiting_ms"]["barrier"] * 1e6 == pytest.approx(250)
    for x in (t0, t1):
        assert (x["busy_ms"] + x["outside_ms"] + sum(x["waiting_ms"].values())) * 1e6 == pytest.approx(1000)
    # Busy threads per half: (500 + 300) / 500 and (100 + 350) / 500.
    assert u["busy_threads_by_bin"] == [pytest.approx(1.6), pytest.approx(0.9)]
    assert u["busy_fraction"] == pytest.approx(1250 / 2000)
    # Read as one build, the window is both regions and the gap between them.
    one = ut.utilisation(f, builds=1, bins=2)
    assert one["window_ms"] * 1e6 == pytest.approx(1900)
    whole = ut.build_window(ut.read_trace(f), 2)
    assert whole == (1000, 2000, 0)


def test_a_bad_trace_is_a_clear_error(tmp_path):
    f = tmp_path / "bad.csv"
    f.write_text(HEADER + "0,10,implicit,1,0,1,1,0\n0,5,schedule,x,2,5,0,0\n")
    with pytest.raises(ut.TraceError, match=r"bad.csv:4: malformed record"):
        ut.utilisation(f)
    f.write_text(HEADER + "0,10,implicit,1,0,1,1,0\n0,5,schedule,1,2,5,0,0\n")
    with pytest.raises(ut.TraceError, match=r"bad.csv:4: time goes backwards"):
        ut.utilisation(f)
    f.write_text("thread,t_ns,event,a,b,c,d,site\n")
    with pytest.raises(ut.TraceError, match="not a task trace"):
        ut.utilisation(f)
    f.write_text(HEADER + "0,0,implicit,1,0,1,1,0\n")
    with pytest.raises(ut.TraceError, match="fewer top-level parallel regions"):
        ut.utilisation(f, builds=1)
    done = subprocess.run([sys.executable, str(paths.SCRIPTS / "utilisation.py"), str(tmp_path / "none.csv")],
                          capture_output=True, text=True)
    assert done.returncode != 0 and "none.csv" in done.stderr and "Traceback" not in done.stderr


def test_a_real_two_thread_trace_adds_up(tmp_path):
    tool = paths.BUILD / "clang" / "omp" / "libsbvh_task_trace.so"
    scene = paths.GENERATED_SCENES / "interior-10k.glb"
    exe = paths.sbvh_binary(paths.BUILD, "clang", "Tasks")
    if not (tool.exists() and scene.exists() and exe.exists()):
        pytest.skip("needs the clang build with the task-trace tool and the generated scenes (make; make scenes)")
    out = tmp_path / "u.json"
    done = subprocess.run([sys.executable, str(paths.SCRIPTS / "utilisation.py"), "--variant", "Tasks",
                           "--scene", str(scene), "--threads", "2", "--bins", "4", "--json", str(out)],
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    u = json.loads(out.read_text())
    assert set(u["threads"]) == {"0", "1"} and sum(x["initial"] for x in u["threads"].values()) == 1
    for x in u["threads"].values():
        total = x["busy_ms"] + x["outside_ms"] + sum(x["waiting_ms"].values())
        assert total == pytest.approx(u["window_ms"], rel=1e-9), "every ns of the window is placed once"
    assert 0 < u["busy_fraction"] <= 1 and len(u["busy_threads_by_bin"]) == 4
    assert all(0 <= x <= 2 + 1e-9 for x in u["busy_threads_by_bin"])
    assert u["window_ms"] <= u["run"]["build_ms"], "the window is part of the timed build"
    assert u["run"]["threads"] == 2 and u["run"]["tree_hash"] and "busy" in done.stdout


def test_the_report_shows_the_ranges_over_runs(tmp_path):
    """report.py's section from results/<machine>/utilisation/*.json: one row per machine, scene,
    compiler, variant and thread count, with the range over its runs."""
    from sbvhlib import report

    assert report.utilisation_section(str(tmp_path)) == [], "no utilisation folder: no section"
    folder = tmp_path / "m" / "utilisation"
    folder.mkdir(parents=True)
    # The hand-made trace with every time in ms instead of ns.
    f = tmp_path / "t.csv"
    f.write_text("".join(line if line.startswith("#") or line.startswith("thread") else
                         ",".join([x if i != 1 else str(int(x) * 1000000) for i, x in enumerate(line.split(","))])
                         for line in TRACE.splitlines(keepends=True)))
    for k, build_ms in enumerate((1050.0, 1070.0)):
        u = ut.utilisation(f, builds=2, bins=20)
        u["run"] = {"variant": "Tasks", "compiler": "clang", "threads": 2, "scene": "scenes/x/s.glb",
                    "build_ms": build_ms, "git": {"commit": "abcdef0123", "dirty": k == 1}}
        (folder / f"r{k}.json").write_text(json.dumps(u))
    (folder / "notes.txt").write_text("not a run")
    lines = report.utilisation_section(str(tmp_path))
    rows = [line for line in lines if line.startswith("| m |")]
    assert len(rows) == 1, lines
    cells = [c.strip() for c in rows[0].strip("|").split("|")]
    assert cells[:7] == ["m", "s", "clang", "Tasks", "2", "2", "1000"]
    assert cells[7] == "62.5%", "1250 of 2000 thread-ms busy"
    assert cells[8] == "barrier 250-400", "each thread's wait, the range over threads and runs"
    assert cells[9] == "1.00", "one thread busy over the first tenth: the other outside, then waiting"
    assert cells[10] == "50-70", "the timed build minus the window"
    assert cells[11] == "abcdef0, abcdef0+dirty", "a dirty tree is named as such"
