"""scripts/instructions.py and its reader sbvhlib/callgrind.py: a hand-written callgrind file of
known exclusive costs (compressed names, calls, subpositions, two threads), files it must refuse,
and the real tool on a small scene (skipped without valgrind or the clang build)."""
import contextlib
import io
import json
import shutil

import pytest

import instructions  # scripts/ is on the path (conftest)
from sbvhlib import callgrind, files, paths, work_counts

# main (in prog) costs 5 + 7 of its own and calls memset (in libc) once, whose inclusive cost
# 100 on the line after `calls=` is not main's; memset's own cost is 100; a second visit to
# main through its compressed name adds 3.
THREAD_1 = """\
# callgrind format
version: 1
creator: hand
positions: line
events: Ir
summary: 115

ob=(1) /bin/prog
fl=(1) prog.c
fn=(1) main
10 5
+2 7
cob=(2) /lib/libc.so.6
cfl=(2) memset.S
cfn=(2) memset
calls=1 0
* 100

ob=(2)
fl=(2)
fn=(2)
0 100

ob=(1)
fl=(1)
fn=(1)
-1 3
"""
# A second thread of the same run: its own name table, a worker in the runtime.
THREAD_2 = """\
events: Ir
totals: 40

ob=(1) /lib/libomp.so.5
fn=(1) __kmp_launch_thread
0 40
"""


def test_exclusive_costs_of_a_known_file(tmp_path):
    (tmp_path / "run-01").write_text(THREAD_1)
    costs = callgrind.exclusive_costs(tmp_path / "run-01")
    assert costs == {("/bin/prog", "main"): 15, ("/lib/libc.so.6", "memset"): 100}


def test_a_run_sums_its_thread_files(tmp_path):
    (tmp_path / "run-01").write_text(THREAD_1)
    (tmp_path / "run-02").write_text(THREAD_2)
    (tmp_path / "run").write_text("")      # callgrind leaves the bare name empty
    costs = callgrind.process_costs(tmp_path / "run")
    assert sum(costs.values()) == 155
    assert costs[("/lib/libomp.so.5", "__kmp_launch_thread")] == 40


@pytest.mark.parametrize("text, message", [
    ("fn=(1) f\n0 5\n", "before the 'events:' line"),
    ("events: Ir\nfn=(3)\n0 5\n", "used before it is defined"),
    ("events: Ir\nsummary: 9\nfn=(1) f\n0 5\n", "add up to 5 Ir, its total says 9"),
    ("events: Dr\nsummary: 1\n", "no Ir among the events"),
    ("not a callgrind file\n", "no 'events:' line"),
])
def test_files_it_refuses_name_the_file_and_line(tmp_path, text, message):
    f = tmp_path / "bad-01"
    f.write_text(text)
    with pytest.raises(callgrind.CallgrindError, match=message) as e:
        callgrind.exclusive_costs(f)
    assert str(f) in str(e.value)


def test_a_run_that_wrote_nothing(tmp_path):
    with pytest.raises(callgrind.CallgrindError, match="wrote no output file"):
        callgrind.process_costs(tmp_path / "run")


def test_roles_of_objects(tmp_path):
    exe = tmp_path / "sbvh-TaskingOnly"
    assert instructions.role(str(exe), exe) == "builder"
    assert instructions.role("/usr/lib/llvm-14/lib/libomp.so.5", exe) == "OpenMP runtime"
    assert instructions.role("/usr/lib/x86_64-linux-gnu/libgomp.so.1.0.0", exe) == "OpenMP runtime"
    assert instructions.role("/usr/lib/x86_64-linux-gnu/libc.so.6", exe) == "C library"
    assert instructions.role("/usr/lib/x86_64-linux-gnu/ld-linux-x86-64.so.2", exe) == "other"


def test_processes_that_built_different_trees_are_refused(tmp_path, monkeypatch):
    """A cell is the difference of two processes; if they report different trees (or one
    reports none) the difference is not one build, so the cell is refused, naming both."""
    from sbvhlib import runner
    finished = runner.Finished(returncode=0, stdout="", stderr="", seconds=1.0)
    monkeypatch.setattr(instructions.runner, "run_together", lambda cmds, **kw: [finished for _ in cmds])
    monkeypatch.setattr(instructions.callgrind, "process_costs", lambda out: {("sbvh", "build"): 10})
    for hashes, shown in ((["aaaa", "bbbb"], "aaaa and bbbb"), ([None, "bbbb"], "None and bbbb")):
        reports = iter([{"tree_hash": h} for h in hashes])
        monkeypatch.setattr(instructions, "read_json", lambda path: next(reports))
        with pytest.raises(RuntimeError, match=f"tree hashes {shown}"):
            instructions.count_build(tmp_path / "sbvh-X", tmp_path / "s.glb", 2, timeout=None)
    reports = iter([{"tree_hash": "aaaa"}, {"tree_hash": "aaaa"}])
    monkeypatch.setattr(instructions, "read_json", lambda path: next(reports))
    assert instructions.count_build(tmp_path / "sbvh-X", tmp_path / "s.glb", 2, timeout=None)["build"] == 0


needs_valgrind = pytest.mark.skipif(shutil.which("valgrind") is None, reason="valgrind is not installed")


@needs_valgrind
def test_counts_of_a_real_build(tmp_path):
    """The base and a tasking variant at 2 threads on a small scene: the same tree, the same
    work to within 1% (the tasks add bookkeeping, not builder work), the runtime's count only
    in the OpenMP build, a build's count the difference of the two processes, the base's work
    repeating, and the report section reading the cells back."""
    for v in ("NoOpenMP", "TaskingOnly"):
        if not paths.sbvh_binary(paths.BUILD, "clang", v).is_file():
            pytest.skip(f"no clang build of {v} (run `make build`)")
    if not (paths.GENERATED_SCENES / "hairball-10k.glb").is_file():
        pytest.skip("no generated scenes (run `make scenes`)")
    assert instructions.main(["--scene", "hairball-10k", "--variants", "NoOpenMP", "TaskingOnly", "--threads", "2",
                              "--results", str(tmp_path), "--machine", "m"]) == 0
    folder = tmp_path / "m" / "instructions"
    base = json.loads((folder / "hairball-10k-clang-NoOpenMP-t1.json").read_text())
    tasks = json.loads((folder / "hairball-10k-clang-TaskingOnly-t2.json").read_text())
    assert base["report"]["tree_hash"] == tasks["report"]["tree_hash"]
    for d in (base, tasks):
        assert d["build"] == d["processes"]["warmup_and_build"] - d["processes"]["one_build"]
        assert d["build"] == sum(d["by_role"].values())
        assert d["by_role"]["builder"] > 0.9 * d["build"]
    assert base["by_role"]["OpenMP runtime"] == 0 < tasks["by_role"]["OpenMP runtime"]
    assert abs(work_counts.work(tasks) / work_counts.work(base) - 1) < 0.01

    # A second run keeps what is there (resume); --force counts again, and the work repeats
    # to within 0.01% (the section's legend says so).
    cell = folder / "hairball-10k-clang-NoOpenMP-t1.json"
    before = cell.stat().st_mtime_ns
    run_base = ["--scene", "hairball-10k", "--variants", "NoOpenMP", "--results", str(tmp_path), "--machine", "m"]
    assert instructions.main(run_base) == 0
    assert cell.stat().st_mtime_ns == before
    assert instructions.main(run_base + ["--force"]) == 0
    again = json.loads(cell.read_text())
    assert cell.stat().st_mtime_ns != before
    assert abs(work_counts.work(again) / work_counts.work(base) - 1) < 1e-4
    text = "\n".join(work_counts.section(tmp_path))
    assert "m, hairball-10k, clang:" in text
    assert "| TaskingOnly | 2 |" in text and "| NoOpenMP | 1 | " in text


def test_a_stored_count_of_other_sources_or_another_scene_file_is_counted_again(tmp_path, monkeypatch):
    """A stored cell is kept (resume) only while it stands for the tree as it is: counted from
    other builder sources, or on another file of the scene, it is counted again; --force
    counts it again whatever it holds."""
    build, scene = tmp_path / "build", tmp_path / "s.glb"
    exe = paths.sbvh_binary(build, "clang", "NoOpenMP")
    exe.parent.mkdir(parents=True)
    exe.write_text("")
    scene.write_bytes(b"one scene")
    counted = []
    monkeypatch.setattr(instructions.shutil, "which", lambda name: "/usr/bin/" + name)
    monkeypatch.setattr(instructions.machinelib, "command_output", lambda *a, **kw: "valgrind-3.19.0")
    now = {"commit": "c" * 40, "dirty": False, "branch": "main", "sources": "1" * 16}
    monkeypatch.setattr(instructions.machinelib, "git_info", lambda: dict(now))
    monkeypatch.setattr(instructions, "count_build",
                        lambda *a: counted.append(a) or {"build": 7, "by_role": {"builder": 7, "OpenMP runtime": 0}})
    argv = ["--scene", str(scene), "--variants", "NoOpenMP", "--build", str(build), "--results", str(tmp_path / "r"),
            "--machine", "m"]
    cell = tmp_path / "r" / "m" / "instructions" / "s-clang-NoOpenMP-t1.json"

    def run(*extra):
        out = io.StringIO()
        with contextlib.redirect_stdout(out):
            assert instructions.main(argv + list(extra)) == 0
        return out.getvalue()
    run()
    assert len(counted) == 1 and json.loads(cell.read_text())["scene_sha256"] == files.sha256_of(scene)
    assert "kept" in run() and len(counted) == 1, "the same sources and scene: kept"
    now["sources"] = "2" * 16
    assert "again: measured from other builder sources (ccccccc)" in run() and len(counted) == 2
    scene.write_bytes(b"another scene")
    assert "again: measured on another file of the scene" in run() and len(counted) == 3
    assert "kept" in run() and len(counted) == 3
    run("--force")
    assert len(counted) == 4


def test_an_unknown_scene_is_refused(tmp_path):
    with pytest.raises(SystemExit, match="no-such-scene"):
        instructions.main(["--scene", "no-such-scene", "--results", str(tmp_path)])


def test_same_sources_asks_git_about_the_builder_paths_only(tmp_path):
    """Two commits that differ only outside the builder's sources have the same sources; one
    that changes base/ does not; a commit git does not have cannot be judged."""
    import subprocess

    from sbvhlib import machine

    def git(*args):
        return subprocess.run(["git", "-c", "user.name=t", "-c", "user.email=t@t", *args], cwd=tmp_path, check=True,
                              capture_output=True, text=True).stdout.strip()
    git("init", "-q")
    (tmp_path / "base").mkdir()
    (tmp_path / "base" / "a.cpp").write_text("1\n")
    (tmp_path / "README.md").write_text("x\n")
    git("add", "-A"), git("commit", "-qm", "one")
    first = git("rev-parse", "HEAD")
    (tmp_path / "README.md").write_text("y\n")
    git("commit", "-qam", "docs")
    docs = git("rev-parse", "HEAD")
    (tmp_path / "base" / "a.cpp").write_text("2\n")
    git("commit", "-qam", "code")
    code = git("rev-parse", "HEAD")
    assert machine.same_sources(first, docs, root=tmp_path) is True
    assert machine.same_sources(docs, code, root=tmp_path) is False
    assert machine.same_sources(first, "0" * 40, root=tmp_path) is None
    assert machine.same_sources(first, None, root=tmp_path) is None


def test_same_builder_prefers_the_sources_hash_and_never_guesses_for_a_dirty_tree(monkeypatch):
    """Two results with a `sources` hash each are judged by it alone, whatever their commits;
    without, a result from a dirty tree cannot be judged, and clean ones go to git."""
    from sbvhlib import machine
    asked = []
    monkeypatch.setattr(machine, "same_sources", lambda a, b: asked.append((a, b)) or a == b)
    assert machine.same_builder({"commit": "a", "sources": "s1"}, {"commit": "b", "sources": "s1"}) is True
    assert machine.same_builder({"commit": "a", "sources": "s1", "dirty": True}, {"commit": "a", "sources": "s2"}) is False
    assert not asked, "the hashes decide without git"
    assert machine.same_builder({"commit": "a", "dirty": True}, {"commit": "a"}) is None
    assert machine.same_builder({"commit": "a", "sources": "s1"}, {"commit": "a", "dirty": False}) is True
    assert machine.same_builder({"commit": "a"}, {"commit": "b"}) is False and asked[-1] == ("a", "b")


def test_a_time_from_other_builder_sources_is_not_paired_with_a_count(monkeypatch):
    """cpu_ratio skips a timing set whose cell or base was timed from other builder sources
    than the count, or on another scene file, and falls through to the next set that matches."""
    class Set:
        def __init__(self, commit):
            self.commit, self.scene_sha256 = commit, None

        def build_cell(self, scene, compiler, variant, threads):
            return {"git": {"commit": self.commit}, "variant": variant, "scene_sha256": self.scene_sha256}
    monkeypatch.setattr(work_counts, "sample_cpu_ms",
                        lambda cell: [200.0, 202.0, 204.0] if cell["variant"] != "NoOpenMP" else [100.0, 101.0, 102.0])
    monkeypatch.setattr(work_counts.provenance.machine, "same_sources", lambda a, b: a[:3] == b[:3])
    sets = {"target": Set("old1234"), "beyond": Set("new5678")}
    found = work_counts.cpu_ratio(sets, "s", "clang", "TaskingOnly", 2, counted={"git": {"commit": "new0000"}})
    assert found is not None and found[0] == "beyond" and found[1] == "new5678"
    assert 1.9 < found[3][0] < 2.1
    assert work_counts.cpu_ratio(sets, "s", "clang", "TaskingOnly", 2, counted={"git": {"commit": "xyz0000"}}) is None
    found = work_counts.cpu_ratio(sets, "s", "clang", "TaskingOnly", 2, counted={"git": {"commit": "old0000"}})
    assert found[0] == "target"
    # Counted on another file of the scene than the cells were timed on: not paired either.
    sets["beyond"].scene_sha256 = "b" * 64
    other = {"git": {"commit": "new0000"}, "scene_sha256": "c" * 64}
    assert work_counts.cpu_ratio(sets, "s", "clang", "TaskingOnly", 2, counted=other) is None
    assert work_counts.cpu_ratio(sets, "s", "clang", "TaskingOnly", 2, counted=dict(other, scene_sha256="b" * 64))


def test_counts_of_other_builder_sources_are_not_compared(tmp_path, monkeypatch):
    """A cell counted from other builder sources than the base's, or on another file of the
    scene, gets no work ratio (and so no CPU per instruction); one from the same sources does."""
    folder = tmp_path / "m" / "instructions"
    folder.mkdir(parents=True)

    def cell(variant, threads, commit, build, scene_sha256=None):
        d = {"schema": 1, "scene": "s", "compiler": "clang", "variant": variant, "threads": threads, "build": build,
             "by_role": {"builder": build, "OpenMP runtime": 0}, "git": {"commit": commit, "dirty": False}}
        if scene_sha256:
            d["scene_sha256"] = scene_sha256
        (folder / f"s-clang-{variant}-t{threads}.json").write_text(json.dumps(d))
    cell("NoOpenMP", 1, "aaa1111", 1000, "a" * 64)
    cell("TaskingOnly", 2, "aaa2222", 1010)  # counted before the scene's hash was stored
    cell("Tasks", 2, "bbb3333", 990, "a" * 64)
    cell("FutureLeafFirst", 2, "aaa4444", 1020, "b" * 64)  # the same sources, another file of the scene
    monkeypatch.setattr(work_counts.provenance.machine, "same_sources", lambda a, b: a[:3] == b[:3])
    rows = {line.split("|")[1].strip(): line for line in work_counts.section(tmp_path) if line.startswith("| ")}
    assert "| 1.0100 |" in rows["TaskingOnly"]
    assert "| 0.9900 |" not in rows["Tasks"] and "| - |" in rows["Tasks"]
    assert "| 1.0200 |" not in rows["FutureLeafFirst"] and "| - |" in rows["FutureLeafFirst"]
