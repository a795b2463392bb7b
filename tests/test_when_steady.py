"""scripts/when_steady.py: a timing command starts only after enough fast host probes in a row,
from a clean tree; a run stopped by the slowed-host rule (exit 3) is run again after the host
is fast again; --commit-results leaves the tree clean after every run; the deadline interrupts."""
from __future__ import annotations

import datetime
import os
import signal
import subprocess
import sys
import time

import pytest

import when_steady
from conftest import quiet
from sbvhlib import paths


def _repo(tmp_path):
    repo = tmp_path / "repo"
    (repo / "results").mkdir(parents=True)
    (repo / "results" / "keep.txt").write_text("x\n")
    for args in (["init", "-q"], ["config", "user.name", "t"], ["config", "user.email", "t@t"], ["add", "-A"],
                 ["commit", "-qm", "start"]):
        subprocess.run(["git", "-C", str(repo), *args], check=True)
    return repo


def _readings(values):
    it = iter(values)
    return lambda: next(it)


def _script(repo, body):
    """A command that counts its runs in runs.txt (outside results/) and does body."""
    path = repo.parent / "cmd.py"
    path.write_text(f"import pathlib, sys\nn = pathlib.Path({str(repo.parent / 'runs.txt')!r})\n"
                    f"k = int(n.read_text()) + 1 if n.exists() else 1\nn.write_text(str(k))\n{body}\n")
    return [sys.executable, str(path)]


def test_it_waits_for_fast_probes_in_a_row_then_runs_once(tmp_path):
    repo = _repo(tmp_path)
    sleeps = []
    cmd = _script(repo, "sys.exit(0)")
    with quiet():
        rc = when_steady.main(["--repo", str(repo), "--not-while", "", "--", *cmd],
                              read=_readings([30.0, 20.0, 31.0, 20.0, 21.0]), sleep=sleeps.append)
    assert rc == 0 and (tmp_path / "runs.txt").read_text() == "1"
    # A slow reading starts the count again: five readings were taken, the last two in a row fast.
    assert sleeps == [30, 10, 30, 10]


def test_a_slowed_host_stop_is_run_again_and_each_run_committed(tmp_path):
    """Exit 3 the first time (with a partial result), 0 the second: two runs, two commits
    whose messages name the command and how each run ended, and a clean tree at the end."""
    repo = _repo(tmp_path)
    cmd = _script(repo, f"p = pathlib.Path({str(repo / 'results' / 'r.json')!r})\n"
                        "p.write_text(p.read_text() + 'x' if p.exists() else 'x')\nsys.exit(3 if k == 1 else 0)")
    with quiet():
        rc = when_steady.main(["--repo", str(repo), "--not-while", "", "--commit-results", "--label", "the run",
                               "--", *cmd], read=_readings([20.0] * 4), sleep=lambda s: None)
    assert rc == 0 and (tmp_path / "runs.txt").read_text() == "2"
    log = subprocess.run(["git", "-C", str(repo), "log", "--format=%B%x00"], capture_output=True, text=True).stdout
    messages = [m.strip() for m in log.split("\0") if m.strip()]
    assert len(messages) == 3, messages
    assert messages[1].startswith("Results: the run, one run from clean ") and "slowed-host rule, resumable" in messages[1]
    assert messages[0].startswith("Results: the run, ") and ", done)" in messages[0]
    assert "Command: " in messages[0] and "cmd.py" in messages[0] and "under 25 ms" in messages[0]
    assert (repo / "results" / "r.json").read_text() == "xx"
    assert not subprocess.run(["git", "-C", str(repo), "status", "--porcelain"], capture_output=True,
                              text=True).stdout.strip()


def test_a_slowed_host_stop_without_commits_is_not_resumed_from_a_dirty_tree(tmp_path):
    repo = _repo(tmp_path)
    cmd = _script(repo, f"pathlib.Path({str(repo / 'results' / 'r.json')!r}).write_text('x')\nsys.exit(3)")
    with quiet():
        rc = when_steady.main(["--repo", str(repo), "--not-while", "", "--", *cmd],
                              read=_readings([20.0] * 4), sleep=lambda s: None)
    assert rc == 3 and (tmp_path / "runs.txt").read_text() == "1"


def test_a_dirty_tree_starts_nothing(tmp_path, capsys):
    repo = _repo(tmp_path)
    (repo / "results" / "keep.txt").write_text("changed\n")
    cmd = _script(repo, "sys.exit(0)")
    rc = when_steady.main(["--repo", str(repo), "--not-while", "", "--", *cmd],
                          read=_readings([20.0] * 2), sleep=lambda s: None)
    assert rc == when_steady.DIRTY and not (tmp_path / "runs.txt").exists()
    assert "uncommitted changes" in capsys.readouterr().err


def test_the_deadline_interrupts_the_run_and_stops_the_wait(tmp_path):
    repo = _repo(tmp_path)
    # The command takes SIGINT as the sweep does: it stops and says so by its status.
    cmd = _script(repo, "import signal, time\nsignal.signal(signal.SIGINT, lambda *a: sys.exit(130))\ntime.sleep(30)")
    soon = (datetime.datetime.now(datetime.timezone.utc) + datetime.timedelta(seconds=1.5)).replace(tzinfo=None)
    with quiet():
        rc = when_steady.main(["--repo", str(repo), "--not-while", "", "--deadline", soon.isoformat(), "--", *cmd],
                              read=_readings([20.0] * 2), sleep=lambda s: None)
    assert rc == when_steady.INTERRUPTED and (tmp_path / "runs.txt").read_text() == "1"
    past = (datetime.datetime.now(datetime.timezone.utc) - datetime.timedelta(seconds=1)).isoformat()
    with quiet():
        rc = when_steady.main(["--repo", str(repo), "--not-while", "", "--deadline", past, "--", *cmd],
                              read=_readings([]), sleep=lambda s: None)
    assert rc == 0 and (tmp_path / "runs.txt").read_text() == "1"


def test_a_sigint_reaches_the_command_even_from_a_background_job(tmp_path):
    """Started as `nohup when_steady.py ... &` is, with SIGINT ignored (which exec keeps): a
    SIGINT to when_steady is still passed to the command, and the command, a Python program
    like the sweep, still gets it as KeyboardInterrupt, stops and says so."""
    repo = _repo(tmp_path)
    marker = tmp_path / "state.txt"
    cmd = _script(repo, f"import time\nm = pathlib.Path({str(marker)!r})\nm.write_text('started')\n"
                        "try:\n    time.sleep(20)\nexcept KeyboardInterrupt:\n"
                        "    m.write_text('interrupted')\n    sys.exit(130)")
    proc = subprocess.Popen([sys.executable, str(paths.SCRIPTS / "when_steady.py"), "--repo", str(repo),
                             "--not-while", "", "--below", "1e9", "--in-a-row", "1", "--", *cmd],
                            stdout=subprocess.DEVNULL, start_new_session=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_IGN))
    try:
        for _ in range(300):
            if marker.exists():
                break
            time.sleep(0.05)
        assert marker.exists(), "the command did not start"
        proc.send_signal(signal.SIGINT)
        assert proc.wait(timeout=15) == when_steady.INTERRUPTED
        assert marker.read_text() == "interrupted"
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)


def test_no_command_is_an_error():
    with quiet(), pytest.raises(SystemExit) as e:
        when_steady.main(["--below", "25"])
    assert e.value.code == 2
