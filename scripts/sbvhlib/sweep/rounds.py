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


def run_sweep(cfg: SweepConfig, cells: list[Cell], pdir: str, machine_meta: dict, args: argparse.Namespace) -> int:
    by_key = {c.key: c for c in cells}
    records = {c.key: load_record(cfg, pdir, c, args.force, machine_meta["git"]) for c in cells}
    rounds_path = os.path.join(pdir, "rounds.json")
    state = read_json(rounds_path) if not args.force else None
    if not state or state.get("seed") != cfg.seed:
        state = {"seed": cfg.seed, "rounds": []}
    progress = Progress(not args.no_progress)
    # The base against this machine's other result sets: a slowed host shows there, not in steal.
    speed_refs = host_speed.references(os.path.abspath(args.results), machine_meta["name"], cfg.preset)
    speed_warned = set()
    start = time.monotonic()
    samples_run = failed = timed_out = retried = 0
    stopped = slowed = None
    round_stored = True
    try:
        while True:
            rounds = state["rounds"]
            if rounds and not rounds[-1].get("finished"):
                rnd = rounds[-1]  # resume the interrupted round in its stored order
                order = [by_key[k] for k in rnd["order"] if k in by_key]
                done_keys = {k for k in rnd["order"] if any(s.get("round") == rnd["index"]
                                                           for s in records.get(k, {}).get("samples", []))}
                order = [c for c in order if c.key not in done_keys]
                round_stored = True
            else:
                todo = round_cells(cells, records)
                if not todo:
                    stopped = "every cell has its samples"
                    break
                index = len(rounds)
                order = shuffled(todo, cfg.seed, index, records)
                rnd = {"index": index, "order": [c.key for c in order],
                       "started": datetime.datetime.now().astimezone().isoformat(timespec="seconds")}
                rounds.append(rnd)
                # Stored with its first sample: a run that stops before one (a slowed host, an
                # interrupt) leaves the stored rounds as they were.
                round_stored = False
            progress.start_round(rnd["index"], sum(est_sample_s(cfg, c, records) for c in order), len(order))
            for cell in order:
                pos = rnd["order"].index(cell.key)
                if time.monotonic() - start > cfg.budget_s:
                    stopped = f"the time budget of {cfg.budget_s / 60:g} min is spent"
                    break
                if args.max_cells is not None and samples_run >= args.max_cells:
                    stopped = f"--max-cells {args.max_cells}"
                    break
                record = records[cell.key]
                if record["status"] in ("timed_out", "failed"):
                    continue
                timeout = sample_timeout(cfg, cell, base_ms(records, cell.group))
                retry_of = None
                for attempt in range(1 + RETRIES):
                    sample = run_sample(cfg, cell, record, pdir, rnd["index"], pos, timeout, retry_of)
                    warning = note = None
                    if sample["status"] == "ok" and cell.kind == "build":
                        key = (cell.scene.name, cell.compiler)
                        ref = host_speed.reference_for(speed_refs, cell.scene.name, sample["report"],
                                                       sha256_now(cell.scene.path))
                        warning = host_speed.sample_warning(ref, sample["value"])
                        note = host_speed.sample_note(ref, sample["value"])
                    if warning and not args.slow_host_ok:
                        progress.write(f"{warning} The sweep stops here and does not keep this sample: run it "
                                       f"again on a steady host, or with --slow-host-ok to measure anyway.")
                        stopped = slowed = "the host ran slowed (a base sample far off this machine's other sets)"
                        break
                    if (warning or note) and key not in speed_warned:  # once per scene x compiler
                        speed_warned.add(key)
                        progress.write(warning or note)
                    finish_record(record, cell, sample, machine_meta)
                    if not samples_run:  # this run's machine, with its first sample
                        write_json_atomic(os.path.join(pdir, "machine.json"), machine_meta)
                    if not round_stored:
                        write_json_atomic(rounds_path, state)
                        round_stored = True
                    write_json_atomic(cell_path(pdir, cell), record)
                    samples_run += 1
                    if sample["status"] == "timed_out":
                        timed_out += 1
                        progress.write(f"timed out after {timeout:g} s: {cell.key} (builds done: "
                                       f"{', '.join(f'{x:.0f} ms' for x in sample['partial_build_ms']) or 'none'})")
                    elif sample["status"] == "failed":
                        failed += 1
                        progress.write(f"FAILED {cell.key}: {(sample.get('error') or sample.get('stderr_tail', ''))[-400:]}")
                    if not sample.get("disturbed") or sample["status"] != "ok":
                        break
                    if time.monotonic() - start > cfg.budget_s:  # a retry is a sample too
                        break
                    retried += attempt < RETRIES
                    retry_of = len(record["samples"]) - 1
                if slowed:
                    break
                progress.step(est_sample_s(cfg, cell, records),
                              f"{rnd['index'] + 1}: {pos + 1}/{len(rnd['order'])} {cell.key} {record['status']}")
            if stopped:
                break
            rnd["finished"] = datetime.datetime.now().astimezone().isoformat(timespec="seconds")
            write_json_atomic(rounds_path, state)
    except KeyboardInterrupt:
        progress.close()
        print(f"\ninterrupted: {samples_run} samples taken in this run are stored; run the same command again "
              f"to resume", file=sys.stderr)
        return 130
    progress.close()
    if not round_stored:
        state["rounds"].pop()
    state["stopped"] = stopped
    if samples_run or not args.force:  # a --force run that stored nothing leaves the old set whole
        write_json_atomic(rounds_path, state)
    reached = sum(1 for c in cells if records[c.key].get("precision", {}).get("reached"))
    print(f"took {samples_run} samples in {(time.monotonic() - start) / 60:.1f} min over {len(state['rounds'])} "
          f"rounds ({retried} retried as disturbed, {timed_out} timed out, {failed} failed); stopped: {stopped}; "
          f"{reached} of {len(cells)} cells reached their precision", file=sys.stderr)
    print(f"results in {pdir}", file=sys.stderr)
    return 3 if slowed else 1 if failed else 0
