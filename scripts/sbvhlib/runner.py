"""Running sbvh (or any command) as a child with a time-out: in its own process group, so
that a time-out or Ctrl-C stops everything it started, with its output captured."""
from __future__ import annotations

import contextlib
import json
import os
import signal
import subprocess
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Sequence

from . import paths


@dataclass
class Finished:
    returncode: int | None   # None: stopped at the time-out
    stdout: str
    stderr: str
    seconds: float

    @property
    def timed_out(self) -> bool:
        return self.returncode is None

    @property
    def output(self) -> str:
        return self.stdout + self.stderr


def run(cmd: Sequence[str | os.PathLike], timeout: float | None = None, cwd: Path | str | None = None,
        env: dict[str, str] | None = None) -> Finished:
    """Run cmd in its own session; on a time-out (or any exception, KeyboardInterrupt
    included) kill its whole process group. Output goes through files, so a chatty child
    cannot block on a full pipe."""
    return run_together([cmd], timeout, cwd, env)[0]


def run_together(cmds: Sequence[Sequence[str | os.PathLike]], timeout: float | None = None,
                 cwd: Path | str | None = None, env: dict[str, str] | None = None) -> list[Finished]:
    """Start every command at once, each as run() starts one, and wait for all: for
    measurements of processes that share the machine. A time-out (or any exception) kills
    every group still running; a command stopped so has returncode None."""
    start = time.monotonic()
    with contextlib.ExitStack() as stack:
        files = [(stack.enter_context(tempfile.TemporaryFile()), stack.enter_context(tempfile.TemporaryFile()))
                 for _ in cmds]
        procs = [subprocess.Popen([str(c) for c in cmd], stdout=out, stderr=err, stdin=subprocess.DEVNULL,
                                  cwd=cwd or paths.ROOT, env=env, start_new_session=True)
                 for cmd, (out, err) in zip(cmds, files)]
        codes: list[int | None] = []
        seconds: list[float] = []
        try:
            for p in procs:
                left = None if timeout is None else max(0.0, timeout - (time.monotonic() - start))
                try:
                    codes.append(p.wait(timeout=left))
                except subprocess.TimeoutExpired:
                    _kill_group(p)
                    codes.append(None)
                seconds.append(time.monotonic() - start)
        finally:
            for p in procs:
                if p.poll() is None:
                    _kill_group(p)
        done = []
        for (out, err), rc, sec in zip(files, codes, seconds):
            out.seek(0)
            err.seek(0)
            done.append(Finished(rc, out.read().decode("utf-8", "replace"), err.read().decode("utf-8", "replace"), sec))
        return done


def _kill_group(p: subprocess.Popen) -> None:
    try:
        os.killpg(p.pid, signal.SIGKILL)
    except (ProcessLookupError, PermissionError):
        pass
    try:
        p.wait(timeout=10)
    except subprocess.TimeoutExpired:
        pass


@dataclass
class Report:
    """What one `sbvh ... --json` run gave: its JSON report, or why there is none."""
    finished: Finished
    report: dict[str, Any] | None

    @property
    def ok(self) -> bool:
        return self.finished.returncode == 0 and self.report is not None

    def error(self, tail: int = 2000) -> str:
        f = self.finished
        why = "timed out" if f.timed_out else f"exit {f.returncode}"
        return f"{why}: {f.output.strip()[-tail:]}"


def run_sbvh(exe: Path | str, args: Sequence[str | os.PathLike], timeout: float | None = None,
             env: dict[str, str] | None = None) -> Report:
    """`exe args... --json TMP`, returning the parsed report."""
    with tempfile.TemporaryDirectory(prefix="sbvh-run-") as tmp:
        out = Path(tmp) / "report.json"
        f = run([exe, *args, "--json", out], timeout=timeout, env=env)
        report = None
        if f.returncode == 0 and out.exists():
            try:
                report = json.loads(out.read_text(encoding="utf-8"))
            except ValueError:
                report = None
        return Report(f, report)
