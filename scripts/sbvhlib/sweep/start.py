"""From parsed options (scripts/sweep.py's) to a sweep run, resumed, listed or estimated."""
from __future__ import annotations

import argparse
import os
import sys

from .. import machine as machinelib
from ..disturbance import DISTURBED
from ..files import read_json, write_json_atomic
from .cells import make_cells
from .config import configure
from .records import cell_path, load_record, needs_sample, precision_of, valid_values
from .rounds import est_sample_s, run_sweep


def run(args: argparse.Namespace) -> int:
    """The sweep that `args` (scripts/sweep.py's parse_args) asks for; its exit status."""
    cfg, scenes, skipped = configure(args)
    for name, why in skipped:
        print(f"skip scene {name}: {why}", file=sys.stderr)
    if not scenes:
        print("sweep.py: no scene to sweep" + (" (paper preset: run `make fetch-scenes` first)"
                                               if args.preset == "paper" else ""), file=sys.stderr)
        return 2
    meta = machinelib.collect(cfg.build, cfg.compilers, args.machine)
    pdir = os.path.join(os.path.abspath(args.results), meta["name"], cfg.preset)
    cells = [c for c in make_cells(cfg, scenes) if not args.kinds or c.kind in args.kinds]
    if args.retry_timeouts:
        for c in cells:
            rec = read_json(cell_path(pdir, c))
            if rec and rec.get("status") == "timed_out":
                rec.update(status="ok" if valid_values(rec) else "pending")
                write_json_atomic(cell_path(pdir, c), rec)
    restarted = {}
    records = {c.key: load_record(cfg, pdir, c, args.force, meta["git"], restarted) for c in cells}
    for why, keys in restarted.items():
        print(f"note: {len(keys)} cell(s) start again, their stored samples {why} and not mixed with new ones: "
              f"{', '.join(keys[:4])}{' ...' if len(keys) > 4 else ''}", file=sys.stderr)
    pending = [c for c in cells if needs_sample(records[c.key], c)]
    est_min = sum(est_sample_s(cfg, c, records) * max(1, c.sampling.min_samples - len(valid_values(records[c.key])))
                  for c in pending) / 60
    print(f"sweep preset={cfg.preset} machine={meta['name']} ({meta['cpu_model']}, {meta['cpu']['usable_cpus']} CPUs) "
          f"-> {pdir}\n  scenes {', '.join(s.name for s in scenes)}; compilers {' '.join(cfg.compilers)}; threads "
          f"{' '.join(map(str, cfg.threads))}; {cfg.warmup} warm-up + {cfg.reps} timed build(s) per sample\n"
          f"  {len(cells)} cells, {len(pending)} need samples; build cells get {cfg.sampling.min_samples}-"
          f"{cfg.sampling.max_samples} samples (to +/-{cfg.sampling.precision * 100:g}%); estimate of the minimum "
          f"{est_min:.1f} min; budget {cfg.budget_s / 60:g} min", file=sys.stderr)
    if args.list or args.dry_run:
        for c in cells:
            r = records[c.key]
            p = precision_of(r, c.sampling.precision)
            state = r["status"] if r["samples"] else "pending"
            print(f"{state:9s} {c.key} samples {p['n']}/{c.sampling.min_samples}-{c.sampling.max_samples}"
                  f"  ~{est_sample_s(cfg, c, records):.1f} s each")
        return 0
    ncpu = meta["cpu"]["usable_cpus"] or 1
    load1 = machinelib.load_average()
    if load1 is not None and load1 > 0.5 * ncpu:
        print(f"warning: 1-minute load average {load1:.2f} is above half of the {ncpu} CPUs: another program "
              f"may be running; disturbed samples will be measured again", file=sys.stderr)
    meta["disturbance_thresholds"] = DISTURBED
    return run_sweep(cfg, cells, pdir, meta, args)

