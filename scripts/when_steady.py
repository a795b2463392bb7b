#!/usr/bin/env python3
"""Start a timing command only while the host runs at its fast speed, and see it through.

On a shared VM whose host changes speed (amd-epyc-2c switches between two speeds within
seconds, its probe reading about 20 ms or about 40 ms), a run started in a slow spell is
stopped by the slowed-host rule (sbvhlib/host_speed.py: exit 3, resumable) or measures a
slowed hour. This waits until --in-a-row host probes in a row (each the median of 5 calls of
sbvhlib/probe.host_probe_ms) read under --below ms, then runs the command; where it exits 3 it
waits again and runs the same command again, which resumes it (the sweep, ab_compare.py and
ceiling.py all resume). It does not start while the tree has uncommitted changes, untracked
files included (every result records `dirty`, the sweep will not mix a dirty builder's samples
with a clean one's, and --commit-results would commit a stray file under results/), or while a
process matching --not-while runs (instruction counts under valgrind take a core).

--commit-results commits what the run wrote under results/ after every run, so that the next
run (the resumed one, or the next command) again starts from a clean tree; its message names
the command, the clock times and how the run ended. --deadline (UTC, ISO 8601) starts no run
after it and interrupts the running one with SIGINT, which the sweep and the paired tools
take as "stop after this sample, keep what is measured"; a SIGINT to this process is passed
on to the running command the same way. Both hold where it was started as a background job
(`nohup ... &`), whose SIGINT a shell ignores.

Usage: when_steady.py [--below 25] [--in-a-row 2] [--deadline 2026-12-21T23:00]
                      [--commit-results] [--label NAME] -- COMMAND [ARG ...]
Exit: the command's status; 5 where the tree is dirty; 0 at the deadline before a start."""
from __future__ import annotations

import argparse
import datetime
import os
import shlex
import signal
import statistics
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path

from sbvhlib import machine, paths, probe

RESUMABLE = 3          # the slowed-host rule's exit status: the same command resumes the run
DIRTY = 5
INTERRUPTED = 130      # what the run reports when the deadline interrupted it


def utcnow() -> datetime.datetime:
    return datetime.datetime.now(datetime.timezone.utc)


def log(*words: object) -> None:
    print(utcnow().strftime("%H:%M:%S"), *words, flush=True)


def probe_median(calls: int = 5) -> float:
    return statistics.median(probe.host_probe_ms() for _ in range(calls))


def git(repo: str | Path, *args: str) -> subprocess.CompletedProcess:
    return subprocess.run(["git", "-C", str(repo), *args], capture_output=True, text=True)


def busy(pattern: str) -> bool:
    """A process other than this one matches pattern (pgrep -f)."""
    if not pattern:
        return False
    got = subprocess.run(["pgrep", "-f", pattern], capture_output=True, text=True).stdout.split()
    return any(int(pid) != os.getpid() for pid in got)


def wait_until_steady(below: float, in_a_row: int, deadline: datetime.datetime | None,
                      read: Callable[[], float] = probe_median, sleep: Callable[[float], None] = time.sleep) -> bool:
    """True once in_a_row readings in a row lie under `below` ms; False at the deadline."""
    good = 0
    while good < in_a_row:
        if deadline and utcnow() > deadline:
            return False
        ms = read()
        good = good + 1 if ms < below else 0
        log(f"probe {ms:.1f} ms", f"({good}/{in_a_row} under {below:g})" if good else "waiting")
        if good < in_a_row:
            sleep(10 if good else 30)
    return True


def run_once(command: list[str], repo: str | Path, deadline: datetime.datetime | None, poll: float = 1.0) -> int:
    """The command in its own process group; SIGINT to the group at the deadline, or when
    this process gets one (the command, in its own session, gets no terminal's Ctrl-C)."""
    proc = subprocess.Popen(command, cwd=str(repo), start_new_session=True)
    interrupted = False
    while proc.poll() is None:
        try:
            if deadline and not interrupted and utcnow() > deadline:
                log("deadline: SIGINT to the run")
                os.killpg(proc.pid, signal.SIGINT)
                interrupted = True
            time.sleep(poll)
        except KeyboardInterrupt:
            log("SIGINT: passed to the run, which stops after its sample")
            os.killpg(proc.pid, signal.SIGINT)
            interrupted = True
    return INTERRUPTED if interrupted else proc.returncode


ENDED = {0: "done", RESUMABLE: "stopped by the slowed-host rule, resumable",
         INTERRUPTED: "interrupted at the deadline, resumable"}


def commit_results(repo: str | Path, label: str, command: list[str], started: datetime.datetime,
                   ended: datetime.datetime, rc: int, below: float, in_a_row: int) -> bool:
    """Commit results/ as one commit; True where there was something to commit."""
    git(repo, "add", "-A", "results")
    if git(repo, "diff", "--cached", "--quiet").returncode == 0:
        log("nothing under results/ to commit")
        return False
    head = git(repo, "rev-parse", "--short", "HEAD").stdout.strip()
    state = ENDED.get(rc, f"exit {rc}")
    message = (f"Results: {label}, one run from clean {head} ({started:%Y-%m-%d %H:%M}-{ended:%H:%M} UTC, {state})\n\n"
               f"Command: {shlex.join(command)}\n"
               f"Started by scripts/when_steady.py after {in_a_row} host probes in a row under {below:g} ms.")
    done = git(repo, "commit", "-q", "-m", message)
    if done.returncode != 0:
        raise SystemExit(f"when_steady.py: git commit failed: {done.stderr.strip()}")
    log("committed", git(repo, "rev-parse", "--short", "HEAD").stdout.strip())
    return True


def main(argv: list[str] | None = None, read: Callable[[], float] = probe_median,
         sleep: Callable[[float], None] = time.sleep) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--below", type=float, default=25.0, help="ms a probe median must stay under (default 25)")
    ap.add_argument("--in-a-row", type=int, default=2, help="probe medians in a row under --below (default 2)")
    ap.add_argument("--deadline", type=datetime.datetime.fromisoformat, help="UTC: no start after it, SIGINT at it")
    ap.add_argument("--not-while", default="valgrind|scripts/instructions.py",
                    help="no start while a process matches this pgrep -f pattern ('' for none)")
    ap.add_argument("--commit-results", action="store_true", help="commit results/ after every run")
    ap.add_argument("--label", help="what the commit message calls the run (default: the command)")
    ap.add_argument("--repo", default=str(paths.ROOT), help=argparse.SUPPRESS)
    ap.add_argument("command", nargs=argparse.REMAINDER)
    args = ap.parse_args(argv)
    command = args.command[1:] if args.command[:1] == ["--"] else args.command
    if not command:
        ap.error("no command (give it after --)")
    deadline = args.deadline
    if deadline and deadline.tzinfo is None:
        deadline = deadline.replace(tzinfo=datetime.timezone.utc)
    label = args.label or shlex.join(command)
    while True:
        if not wait_until_steady(args.below, args.in_a_row, deadline, read, sleep):
            log("deadline: not starting")
            return 0
        if busy(args.not_while):
            log(f"a process matches {args.not_while!r}: not starting")
            sleep(30)
            continue
        if machine.tree_dirty(args.repo, untracked=True):
            print(f"when_steady.py: {args.repo} has uncommitted changes: a result measured from it would be "
                  f"recorded dirty; commit first", file=sys.stderr)
            return DIRTY
        started = utcnow()
        log("start:", shlex.join(command))
        rc = run_once(command, args.repo, deadline)
        log("exit", rc)
        if args.commit_results:
            commit_results(args.repo, label, command, started, utcnow(), rc, args.below, args.in_a_row)
        if rc != RESUMABLE:
            return rc
        if machine.tree_dirty(args.repo, untracked=True):
            log("stopped by the slowed-host rule; its results are not committed (--commit-results would), "
                "so it is not resumed")
            return rc


if __name__ == "__main__":
    # A shell starts a background job (`nohup ... &`) with SIGINT ignored, and an ignored
    # signal stays ignored across exec: this process would not stop at a SIGINT, and the
    # command, a Python program like the sweep, would never raise KeyboardInterrupt at the
    # deadline's. A handled signal is reset to its default in the command at exec.
    signal.signal(signal.SIGINT, signal.default_int_handler)
    sys.exit(main())
