"""The sweep proper: cells visited in rounds, each shuffled afresh, until every cell has its
samples or the budget is spent; with the estimates its progress shows."""
from __future__ import annotations

import argparse
import datetime
import os
import random
import sys
import time

from .. import host_speed
from ..files import read_json, sha256_now, write_json_atomic
from ..presets import pixels
from ..progress import bar as progress_bar
from ..stats import median
from .cells import BASE, RENDER_KINDS, RETRIES, Cell, SweepConfig
from .records import cell_path, load_record, needs_sample, valid_values
from .sample import base_ms, finish_record, locality_s, run_sample, sample_timeout


def est_sample_s(cfg: SweepConfig, cell: Cell, records: dict) -> float:
    """Rough seconds for one sample (only steers the progress bar and --dry-run)."""
    rec = records.get(cell.key)
    walls = [s["wall_s"] for s in (rec or {}).get("samples", []) if s.get("status") == "ok"]
    if walls:
        return median(walls)
    tri = cell.scene.triangles or 100000
    build = 9e-6 * tri * (1.0 if cell.threads == 1 else 0.7)
    if cell.kind in ("build", "noise"):
        return 0.1 + 4e-7 * tri + build * (cfg.warmup + cfg.reps)
    if cell.kind in RENDER_KINDS:
        r = cfg.render
        return 1.0 + build + pixels(r.size) * (r.spp + 1) * (r.reps + 1) / 4e6 + locality_s(r)
    cv = cfg.convergence
    return 2.0 + build + pixels(cv.size) * cv.ref_spp * 1.2 / 4e6


class Progress:
    """tqdm over the estimated seconds of a round's samples."""

    def __init__(self, enabled):
        self.enabled = enabled
        self.bar = None

    def start_round(self, index: int, total_s: float, n: int) -> None:
        self.close()
        if not self.enabled:
            return
        self.bar = progress_bar(max(total_s, 1e-3), f"round {index + 1}: 0/{n}", unit="s",
                                bar_format="{desc} {percentage:3.0f}%|{bar}| [{elapsed}<{remaining}]{postfix}")
        if self.bar is None:
            self.enabled = False
            print("note: tqdm is not installed (pip install -r scripts/requirements.txt): no progress bar",
                  file=sys.stderr)
            return
        self.n, self.done = n, 0

    def write(self, msg: str) -> None:
        if self.bar is not None:
            self.bar.write(msg, file=sys.stderr)
        else:
            print(msg, file=sys.stderr, flush=True)

    def step(self, est_s: float, label: str) -> None:
        if self.bar is None:
            print(label, file=sys.stderr, flush=True)
            return
        self.done += 1
        self.bar.set_description_str(f"round {label.split(' ', 1)[0]}", refresh=False)
        self.bar.set_postfix_str(label.split(" ", 1)[1] if " " in label else "", refresh=False)
        self.bar.update(est_s)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
            self.bar = None


# ---------------------------------------------------------------- rounds

def round_cells(cells: list[Cell], records: dict) -> list[Cell]:
    """The cells a new round visits: those that need samples, plus the base build of every
    scene x compiler that has one of them, while the base can take more samples."""
    want = [c for c in cells if needs_sample(records[c.key], c)]
    groups = {c.group for c in want if c.kind == "build"}
    for c in cells:
        if (c.kind == "build" and c.variant == BASE and c.group in groups and c not in want
                and records[c.key]["status"] == "ok" and len(valid_values(records[c.key])) < c.sampling.max_samples):
            want.append(c)
    return want


def shuffled(cells: list[Cell], seed: int, index: int, records: dict) -> list[Cell]:
    """The round's order: shuffled, except that a base build without a sample yet goes first,
    since its time sets the time-outs of the other cells of its scene x compiler."""
    order = sorted(cells, key=lambda c: c.key)
    random.Random(f"{seed}/{index}").shuffle(order)
    first = [c for c in order if c.kind == "build" and c.variant == BASE and not valid_values(records[c.key])]
    return first + [c for c in order if c not in first]


class _Sweep:
    """One run of the sweep: its records, the stored rounds (rounds.json) and what this run has
    done so far, shared by the steps below: which round to visit, a cell's samples, storing
    each, and the closing line."""

    def __init__(self, cfg: SweepConfig, cells: list[Cell], pdir: str, machine_meta: dict, args: argparse.Namespace):
        self.cfg, self.cells, self.pdir, self.machine_meta, self.args = cfg, cells, pdir, machine_meta, args
        self.by_key = {c.key: c for c in cells}
        self.records = {c.key: load_record(cfg, pdir, c, args.force, machine_meta["git"]) for c in cells}
        self.rounds_path = os.path.join(pdir, "rounds.json")
        state = read_json(self.rounds_path) if not args.force else None
        if not state or state.get("seed") != cfg.seed:
            state = {"seed": cfg.seed, "rounds": []}
        self.state = state
        self.progress = Progress(not args.no_progress)
        # The base against this machine's other result sets: a slowed host shows there, not in steal.
        self.speed_refs = host_speed.references(os.path.abspath(args.results), machine_meta["name"], cfg.preset)
        self.speed_warned: set[tuple[str, str]] = set()
        self.start = time.monotonic()
        self.samples_run = self.failed = self.timed_out = self.retried = 0
        self.stopped: str | None = None
        self.slowed: str | None = None
        self.round_stored = True

    def out_of_time(self) -> bool:
        return time.monotonic() - self.start > self.cfg.budget_s

    def limit_reached(self) -> str | None:
        """Why no further sample is taken in this run (the time budget, --max-cells), else None."""
        if self.out_of_time():
            return f"the time budget of {self.cfg.budget_s / 60:g} min is spent"
        if self.args.max_cells is not None and self.samples_run >= self.args.max_cells:
            return f"--max-cells {self.args.max_cells}"
        return None

    def next_round(self) -> tuple[dict, list[Cell]] | None:
        """The round to visit and its cells still to sample: the interrupted round resumed in
        its stored order, else a new one; None (and `stopped` says why) when every cell has
        its samples."""
        rounds = self.state["rounds"]
        if rounds and not rounds[-1].get("finished"):
            rnd = rounds[-1]  # resume the interrupted round in its stored order
            order = [self.by_key[k] for k in rnd["order"] if k in self.by_key]
            done_keys = {k for k in rnd["order"] if any(s.get("round") == rnd["index"]
                                                       for s in self.records.get(k, {}).get("samples", []))}
            self.round_stored = True
            return rnd, [c for c in order if c.key not in done_keys]
        todo = round_cells(self.cells, self.records)
        if not todo:
            self.stopped = "every cell has its samples"
            return None
        index = len(rounds)
        order = shuffled(todo, self.cfg.seed, index, self.records)
        rnd = {"index": index, "order": [c.key for c in order],
               "started": datetime.datetime.now().astimezone().isoformat(timespec="seconds")}
        rounds.append(rnd)
        # Stored with its first sample: a run that stops before one (a slowed host, an
        # interrupt) leaves the stored rounds as they were.
        self.round_stored = False
        return rnd, order

    def run_rounds(self) -> None:
        """Round after round until every cell has its samples or a limit stops the run."""
        while True:
            got = self.next_round()
            if got is None:
                return
            rnd, order = got
            self.progress.start_round(rnd["index"], sum(est_sample_s(self.cfg, c, self.records) for c in order),
                                      len(order))
            for cell in order:
                pos = rnd["order"].index(cell.key)
                why = self.limit_reached()
                if why:
                    self.stopped = why
                    break
                record = self.records[cell.key]
                if record["status"] in ("timed_out", "failed") and not needs_sample(record, cell):
                    continue
                self.take_samples(cell, record, rnd["index"], pos)
                if self.slowed:
                    break
                self.progress.step(est_sample_s(self.cfg, cell, self.records),
                                   f"{rnd['index'] + 1}: {pos + 1}/{len(rnd['order'])} {cell.key} {record['status']}")
            if self.stopped:
                return
            rnd["finished"] = datetime.datetime.now().astimezone().isoformat(timespec="seconds")
            write_json_atomic(self.rounds_path, self.state)

    def take_samples(self, cell: Cell, record: dict, round_index: int, pos: int) -> None:
        """One sample of the cell, taken again (up to RETRIES times, within the budget) while
        the machine disturbed it; each one stored as it is taken."""
        timeout = sample_timeout(self.cfg, cell, base_ms(self.records, cell.group))
        retry_of = None
        for attempt in range(1 + RETRIES):
            sample = run_sample(self.cfg, cell, record, self.pdir, round_index, pos, timeout, retry_of)
            if not self.host_speed_ok(cell, sample):
                return
            self.store(cell, record, sample)
            self.tell_outcome(cell, sample, timeout)
            if not sample.get("disturbed") or sample["status"] != "ok":
                break
            if self.out_of_time():  # a retry is a sample too
                break
            self.retried += attempt < RETRIES
            retry_of = len(record["samples"]) - 1

    def host_speed_ok(self, cell: Cell, sample: dict) -> bool:
        """A build sample against this machine's other result sets: False, with the run
        stopped and the sample not kept, where the host ran slowed (unless --slow-host-ok);
        a warning or note is shown once per scene x compiler."""
        if sample["status"] != "ok" or cell.kind != "build":
            return True
        key = (cell.scene.name, cell.compiler)
        ref = host_speed.reference_for(self.speed_refs, cell.scene.name, sample["report"], sha256_now(cell.scene.path))
        warning = host_speed.sample_warning(ref, sample["value"])
        note = host_speed.sample_note(ref, sample["value"])
        if warning and not self.args.slow_host_ok:
            self.progress.write(f"{warning} The sweep stops here and does not keep this sample: run it "
                                f"again on a steady host, or with --slow-host-ok to measure anyway.")
            self.stopped = self.slowed = "the host ran slowed (a base sample far off this machine's other sets)"
            return False
        if (warning or note) and key not in self.speed_warned:  # once per scene x compiler
            self.speed_warned.add(key)
            self.progress.write(warning or note)
        return True

    def store(self, cell: Cell, record: dict, sample: dict) -> None:
        """The sample into its cell's record, written at once with the machine (with this run's
        first sample) and the round (with the round's first)."""
        finish_record(record, cell, sample, self.machine_meta)
        if not self.samples_run:  # this run's machine, with its first sample
            write_json_atomic(os.path.join(self.pdir, "machine.json"), self.machine_meta)
        if not self.round_stored:
            write_json_atomic(self.rounds_path, self.state)
            self.round_stored = True
        write_json_atomic(cell_path(self.pdir, cell), record)
        self.samples_run += 1

    def tell_outcome(self, cell: Cell, sample: dict, timeout: float) -> None:
        """A timed-out or failed sample: counted for the closing line, and shown."""
        if sample["status"] == "timed_out":
            self.timed_out += 1
            self.progress.write(f"timed out after {timeout:g} s: {cell.key} (builds done: "
                                f"{', '.join(f'{x:.0f} ms' for x in sample['partial_build_ms']) or 'none'})")
        elif sample["status"] == "failed":
            self.failed += 1
            self.progress.write(f"FAILED {cell.key}: {(sample.get('error') or sample.get('stderr_tail', ''))[-400:]}")

    def finish(self) -> int:
        """rounds.json with why the run stopped, the closing line, and the exit status."""
        self.progress.close()
        state = self.state
        if not self.round_stored:
            state["rounds"].pop()
        state["stopped"] = self.stopped
        if self.samples_run or not self.args.force:  # a --force run that stored nothing leaves the old set whole
            write_json_atomic(self.rounds_path, state)
        reached = sum(1 for c in self.cells if self.records[c.key].get("precision", {}).get("reached"))
        print(f"took {self.samples_run} samples in {(time.monotonic() - self.start) / 60:.1f} min over "
              f"{len(state['rounds'])} rounds ({self.retried} retried as disturbed, {self.timed_out} timed out, "
              f"{self.failed} failed); stopped: {self.stopped}; {reached} of {len(self.cells)} cells reached their "
              f"precision", file=sys.stderr)
        print(f"results in {self.pdir}", file=sys.stderr)
        return 3 if self.slowed else 1 if self.failed else 0


def run_sweep(cfg: SweepConfig, cells: list[Cell], pdir: str, machine_meta: dict, args: argparse.Namespace) -> int:
    """The sweep over `cells` into `pdir`, resumable: an interrupt keeps every sample taken."""
    sweep = _Sweep(cfg, cells, pdir, machine_meta, args)
    try:
        sweep.run_rounds()
    except KeyboardInterrupt:
        sweep.progress.close()
        print(f"\ninterrupted: {sweep.samples_run} samples taken in this run are stored; run the same command again "
              f"to resume", file=sys.stderr)
        return 130
    return sweep.finish()
