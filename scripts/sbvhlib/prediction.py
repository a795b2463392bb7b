"""The scaling model's pipeline (scripts/predict.py is its command; its docstring says what
each mode does): trace each variant's task graph, calibrate the costs, replay the graphs on
simulated workers, and put the sweep's measurements beside the predictions."""
from __future__ import annotations

import argparse
import json
import math
import os
import random
import sys
import tempfile
from collections.abc import Callable, Iterable
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import TypeVar

from . import machine as machinelib
from . import model as modellib
from . import paths, registry, runner
from . import results as resultslib
from . import scenes as scenelib
from .files import read_json, write_json_atomic
from .presets import parse_threads as sweep_threads
from .stats import median, median_ci
from .traced_build import TIMEOUT_S, build_once

BASE = registry.BASE_VARIANT
CALIBRATION_SCENE = "interior-100k"
DEFAULT_SCENES = ("dragon", "hairball-200k", "interior-100k")
THREADS = (1, 2, 3, 4, 6, 8, 12, 16, 20, 24, 32, 48, 64, 96, 128)
SCHEMA = 1
# The calibration's grids (ns). Spawn and steal are fitted together over the variants with tasks:
# the recursion's variants steal rarely at 2 threads (a dozen times a build: each worker keeps
# to its own subtree), the axis-only ones once a node (the other thread takes one of the node's
# three axis tasks), so between them both costs show. Fork is fitted on NoTaskingFor's
# work-sharing regions, nested fork on ParallelFor's regions inside tasks.
GRID_SPAWN = (0, 100, 200, 300, 400, 500, 650, 800, 1000, 1250, 1500, 2000, 2500, 3000, 4000, 6000, 8000)
GRID_STEAL = (0, 1000, 2000, 3000, 5000, 7500, 10000, 15000, 20000, 30000, 50000)
GRID_FORK = (0,) + tuple(round(1e3 * 1.25 ** k) for k in range(42))  # 1 us .. 10 ms, steps of 25%
# The untraced builds measured beside the traces of a predicted scene (compiler, threads), and
# those left out: gcc's nested ParallelFor takes tens of seconds a build here.
COMPANIONS = (("clang", 1), ("clang", 2), ("gcc", 2))
SLOW = {("gcc", "ParallelFor", 2)}
GCC_PARALLEL_FOR_TIMEOUT_S = 150.0  # its nested teams take about 27 s a build on interior-100k here

Item = TypeVar("Item")
Value = TypeVar("Value")


def openmp_variants() -> list[str]:
    return [v for v in registry.names() if v != BASE]


def model_exe(build: Path) -> Path:
    for c in ("clang", "gcc"):
        p = Path(build) / c / "model" / "sbvh-model"
        if p.exists():
            return p
    raise SystemExit(f"predict.py: no sbvh-model under {build}/<compiler>/model (run `make`)")


def model_dir(machine: str) -> Path:
    return paths.RESULTS / machine / modellib.FOLDER


def build_sample(build: Path, compiler: str, variant: str, scene: Path, threads: int, trace: Path | None = None,
                 timeout: float = TIMEOUT_S, one_worker: bool = False) -> dict | None:
    """One sample as the sweep takes it, measured once more if the machine disturbed it (steal,
    other processes' CPU; the sweep's rule): the clean one is kept, or the second. None when it
    timed out."""
    s = build_once(build, compiler, variant, scene, threads, trace, timeout, one_worker)
    if s is not None and s["disturbed"]:
        again = build_once(build, compiler, variant, scene, threads, trace, timeout, one_worker)
        if again is not None:
            again["retry_of"] = s["disturbed"]
            s = again
    return s


# How a team's fork/join cost grows with its threads: libomp's tree barrier (log2 P), libgomp's
# central barrier with its threads started one by one (P - 1). Equal at 2 threads, where the
# cost is calibrated; beyond, an assumption (model/simulate.h).
FORK_LAW = {"clang": "log2", "gcc": "linear"}


def run_model(build: Path, trace: Path, delta: float, threads: Iterable[int], costs: dict | None = None,
              grid: dict | None = None, work_scale: float = 1.0, compiler: str = "clang") -> dict:
    costs = costs or {}
    cmd = [model_exe(build), trace, "--builds", "2", "--event-overhead", f"{delta:.3f}",
           "--threads", ",".join(str(t) for t in threads), "--work-scale", repr(float(work_scale)),
           "--fork-law", FORK_LAW[compiler]]
    for key, opt in (("spawn_ns", "--spawn"), ("steal_ns", "--steal"), ("fork_ns", "--fork"),
                     ("nested_fork_ns", "--nested-fork")):
        values = (grid or {}).get(key) or [costs.get(key, 0.0)]
        cmd += [opt, ",".join(f"{v:.1f}" for v in values)]
    with tempfile.TemporaryDirectory(prefix="sbvh-model-") as tmp:
        out = Path(tmp) / "model.json"
        f = runner.run([*cmd, "--json", out], timeout=1800)
        if f.returncode != 0:
            raise SystemExit(f"predict.py: sbvh-model {trace}: {f.output.strip()[-2000:]}")
        return json.loads(out.read_text())


def analyses(fn: Callable[[Item], Value], items: Iterable[Item]) -> list[Value]:
    """fn over items on every CPU: the model's runs read finished traces and time nothing, so
    they run side by side, after the measurements (which run alone)."""
    with ThreadPoolExecutor(max_workers=max(1, machinelib.cpu_count())) as pool:
        return list(pool.map(fn, items))


def with_setup(m: dict, setup_ms: float) -> dict[str, float]:
    """A graph's work, span and parallelism with the serial set-up outside its parallel
    regions (not traced, so as measured) in both."""
    work, span = m["work_ms"] + setup_ms, m["span_ms"] + setup_ms
    return {"work_ms": work, "span_ms": span, "parallelism": work / span}


def predicted_ms(m: dict, setup_ms: float) -> dict[str, float]:
    """The build's time at each thread count: its serial set-up outside the parallel regions
    (not traced, so as measured) plus the simulated regions."""
    return {p: setup_ms + ms for p, ms in m["region_ms"].items()}


def matched_scale(traced_ms: float, counted: dict, untraced_ms: float | None) -> float:
    """The factor on a graph's own work (after the calibrated cost per event is taken out)
    that makes its 1-thread total, the serial set-up plus the simulated region, equal the
    untraced 1-thread build measured beside it. The tool's cost varies with the scene and the
    variant (dragon's Tasks paid 150 ns an event, TaskingOnly 58, interior-100k 64), so one
    calibrated cost left some graphs 30% too heavy. 1 with no untraced build. The 1-thread
    time is then matched, not predicted."""
    region = counted["region_ms"]["1"]
    setup = traced_ms - counted["window_ms"]
    if not untraced_ms or untraced_ms != untraced_ms or region <= 0 or untraced_ms <= setup:
        return 1.0
    return (untraced_ms - setup) / region


def log_error(pred: float, meas: float) -> float:
    return math.log(pred / meas) ** 2


# ---------------------------------------------------------------- calibration

def calibrate(build: Path, scene: Path, samples: int, seed: int, variants: list[str],
              progress: Callable[[str], None] = print) -> dict:
    """The costs the model replays with, fitted on `scene`: the trace tool's cost per event,
    each variant's graph matched to its untraced 1-thread build, then the spawn, steal, fork
    and nested fork costs per compiler (calibration.json)."""
    jobs = [("traced", "clang", v, 1) for v in variants]
    jobs += [("plain", c, v, t) for c in ("clang", "gcc") for v in variants for t in (1, 2)]
    jobs += [("plain", c, BASE, 1) for c in ("clang", "gcc")]
    if samples < 1:
        raise SystemExit("predict.py: --samples must be at least 1")
    tmp = Path(tempfile.mkdtemp(prefix="sbvh-calibration-", dir=paths.BUILD if paths.BUILD.exists() else None))
    try:
        data, timed_out = _calibration_rounds(build, scene, samples, seed, jobs, tmp, progress)
        traced = [s for (kind, *_), xs in data.items() if kind == "traced" for s in xs]
        progress(f"  reading {len(traced)} traces")
        for s, m in zip(traced, analyses(lambda x: run_model(build, Path(x["trace"]), 0.0, [1]), traced)):
            s.update(events=m["events"], window_ms=m["window_ms"])
        med = {j: median([s["ms"] for s in v]) if v else None for j, v in data.items()}
        per_variant, delta = _event_overhead(data, med, variants)
        graphs = _calibration_graphs(build, data, med, variants, delta)

        fitted = {}
        for c in ("clang", "gcc"):
            scale = {v: (med[("plain", c, v, 1)] / med[("plain", "clang", v, 1)]) if med[("plain", c, v, 1)] else 1.0
                     for v in variants}
            fitted[c] = fit_costs(build, graphs, delta, scale, {v: med[("plain", c, v, 2)] for v in variants},
                                  progress, c)
            fitted[c]["work_scale"] = scale
        return {
            "schema": SCHEMA, "scene": scene.stem, "samples": samples, "seed": seed,
            "event_overhead_ns": delta, "trace_overhead": per_variant,
            "match_scale": {v: g["match"] for v, g in graphs.items()},
            "costs": {c: {k: fitted[c][k] for k in ("spawn_ns", "steal_ns", "fork_ns", "nested_fork_ns")}
                      for c in fitted},
            "fork_law": FORK_LAW,
            "work_scale": {c: fitted[c]["work_scale"] for c in fitted},
            "fit": {c: fitted[c]["fit"] for c in fitted},
            "measured_ms": {f"{c} {v} {t}": {"median": med[(kind, c, v, t)], "samples": [s["ms"] for s in data[(kind, c, v, t)]]}
                            for (kind, c, v, t) in jobs if kind == "plain"},
            "sample_log": {f"{kind} {c} {v} {t}": [{k: x.get(k) for k in ("ms", "steal_ms", "foreign_cpu_ms", "disturbed",
                                                                        "retry_of")} for x in xs]
                        for (kind, c, v, t), xs in data.items()},
            "timed_out": sorted(f"{c} {v} {t} thr." for (_, c, v, t) in timed_out),
        }
    finally:
        for f in tmp.glob("*"):
            f.unlink()
        tmp.rmdir()


def _calibration_rounds(build: Path, scene: Path, samples: int, seed: int, jobs: list[tuple], tmp: Path,
                        progress: Callable[[str], None]) -> tuple[dict[tuple, list], set[tuple]]:
    """The calibration's measurements: every job (kind, compiler, variant, threads) once a
    round, in an order shuffled afresh each round; the traced ones write their traces into
    `tmp`. Returns each job's samples and the jobs that timed out (not measured again)."""
    rng = random.Random(seed)
    data: dict[tuple, list] = {j: [] for j in jobs}
    timed_out: set[tuple] = set()
    n = 0
    for r in range(samples):
        # gcc's ParallelFor at 2 threads takes tens of seconds a build here: measured once.
        order = [j for j in jobs if j not in timed_out and not (r > 0 and j[1:] == ("gcc", "ParallelFor", 2))]
        rng.shuffle(order)
        for j in order:
            kind, c, v, t = j
            n += 1
            progress(f"  calibration round {r + 1}/{samples}: {kind} {c} {v} {t} thr. ({n})")
            trace = tmp / f"{v}-{r}.csv" if kind == "traced" else None
            limit = GCC_PARALLEL_FOR_TIMEOUT_S if (c, v, t) == ("gcc", "ParallelFor", 2) else TIMEOUT_S
            s = build_sample(build, c, v, scene, t, trace, timeout=limit)
            if s is None:
                timed_out.add(j)
                continue
            if trace is not None:
                s["trace"] = str(trace)
            data[j].append(s)
    return data, timed_out


def _event_overhead(data: dict[tuple, list], med: dict[tuple, float | None],
                    variants: list[str]) -> tuple[dict[str, dict], float]:
    """The tool's cost per event: traced minus untraced, against events, through the origin.
    Returns each variant's own figures and the fitted cost (ns per event)."""
    per_variant, num, den = {}, 0.0, 0.0
    for v in variants:
        tr, pl = data[("traced", "clang", v, 1)], med[("plain", "clang", v, 1)]
        events = median([s["events"] for s in tr])
        d_ns = (median([s["ms"] for s in tr]) - pl) * 1e6
        per_variant[v] = {"traced_ms": median([s["ms"] for s in tr]), "untraced_ms": pl, "events": events,
                          "ns_per_event": d_ns / events if events else None}
        num += d_ns * events
        den += events * events
    return per_variant, max(0.0, num / den) if den else 0.0


def _calibration_graphs(build: Path, data: dict[tuple, list], med: dict[tuple, float | None], variants: list[str],
                        delta: float) -> dict[str, dict]:
    """Each variant's graph from its median traced sample: its trace, its serial set-up, and
    the factor that matches it to the untraced 1-thread build (matched_scale)."""
    graphs = {}
    for v in variants:
        tr = sorted(data[("traced", "clang", v, 1)], key=lambda s: s["ms"])
        pick = tr[len(tr) // 2]
        graphs[v] = {"trace": Path(pick["trace"]), "setup_ms": pick["ms"] - pick["window_ms"]}
    counted = analyses(lambda v: run_model(build, graphs[v]["trace"], delta, [1]), variants)
    for v, m in zip(variants, counted):
        graphs[v]["match"] = matched_scale(graphs[v]["setup_ms"] + m["window_ms"], m, med[("plain", "clang", v, 1)])
    return graphs


def fit_costs(build: Path, graphs: dict[str, dict], delta: float, scale: dict[str, float],
              measured2: dict[str, float | None], progress: Callable[[str], None], compiler: str) -> dict:
    """The grid point with the least squared log error at 2 threads: spawn and steal over the
    variants with tasks and no fork, then fork over NoTaskingFor, then the nested fork over
    ParallelFor, each with the earlier ones fixed."""
    def grid_errors(variants, grid, fixed, per_key):
        total: dict[tuple, float] = {}
        todo = [v for v in variants if v in graphs and measured2.get(v)]
        progress(f"  fitting {compiler} {', '.join(grid)} on {', '.join(todo) or 'nothing'}")
        runs = analyses(lambda v: run_model(build, graphs[v]["trace"], delta, [2], costs=fixed, grid=grid,
                                            work_scale=scale[v] * graphs[v].get("match", 1.0), compiler=compiler),
                        todo)
        for v, m in zip(todo, runs):
            setup = graphs[v]["setup_ms"] * scale[v]
            for row in m.get("grid") or [dict(m["costs"], region_ms=m["region_ms"])]:
                key = tuple(row[k] for k in ("spawn_ns", "steal_ns", "fork_ns", "nested_fork_ns"))
                total[key] = total.get(key, 0.0) + log_error(setup + row["region_ms"]["2"], measured2[v])
                per_key.setdefault(key, {})[v] = {"predicted_ms": setup + row["region_ms"]["2"],
                                                  "measured_ms": measured2[v]}
        return total

    costs = {"spawn_ns": 0.0, "steal_ns": 0.0, "fork_ns": 0.0, "nested_fork_ns": 0.0}
    fit = {}
    steps = [(["TaskingOnly", "Tasks", "Taskloop", "NoTaskingTasks", "NoTaskingTaskloop"],
              {"spawn_ns": GRID_SPAWN, "steal_ns": GRID_STEAL}),
             (["NoTaskingFor"], {"fork_ns": GRID_FORK}),
             (["ParallelFor"], {"nested_fork_ns": GRID_FORK})]
    for variants, grid in steps:
        per_key: dict[tuple, dict] = {}
        errors = grid_errors(variants, grid, costs, per_key)
        if not errors:
            fit[",".join(grid)] = {"variants": variants, "note": "no measurement to fit on"}
            continue
        best = min(errors, key=errors.get)
        costs.update(zip(("spawn_ns", "steal_ns", "fork_ns", "nested_fork_ns"), best))
        fit[",".join(grid)] = {"variants": [v for v in variants if measured2.get(v)], "at_2_threads": per_key[best],
                               "rms_log_error": math.sqrt(errors[best] / max(1, len(variants))),
                               "at_edge": any(costs[k] in (min(g), max(g)) and costs[k] != 0 for k, g in grid.items())}
    return dict(costs, fit=fit)


# ---------------------------------------------------------------- prediction

def measured(mr: resultslib.MachineResults | None, scene: str, compiler: str, variant: str,
             tree_hash: str | None = None) -> dict:
    """Thread count -> median ms (and its 95% interval) of the sweep's samples; with tree_hash,
    only of cells that built that tree (a sweep of an older base measured another one)."""
    out = {}
    if mr is None:
        return out
    for t in mr.threads(scene, compiler):
        x = mr.build_ms(scene, compiler, variant, t)
        if tree_hash is not None and x and resultslib.tree_hashes(mr.build_cell(scene, compiler, variant, t)) != {tree_hash}:
            continue
        if x and (variant != BASE or t == 1):
            lo, hi = median_ci(x)
            out[str(t)] = {"median": median(x), "ci": [lo, hi], "samples": len(x)}
    return out


def predict_scene(build: Path, scene: Path, variants: list[str], threads: list[int], cal: dict,
                  mr: resultslib.MachineResults | None, trace_samples: int = 3, seed: int = 1,
                  progress: Callable[[str], None] = print) -> dict:
    """Each variant's predicted times on `scene` at `threads` from its traced clang graph,
    with the calibration `cal`, beside the untraced builds measured with the traces and the
    sweep's medians (attach_sweep)."""
    delta = cal["event_overhead_ns"]
    out = {"schema": SCHEMA, "scene": scene.stem, "scene_file": paths.relative_to_root(scene),
           "calibration_scene": cal["scene"], "is_calibration_scene": scene.stem == cal["scene"],
           "event_overhead_ns": delta, "costs": cal["costs"], "threads": threads, "variants": {}}
    with tempfile.TemporaryDirectory(prefix="sbvh-predict-", dir=paths.BUILD if paths.BUILD.exists() else None) as tmp:
        traced, companion, graphs = _scene_rounds(build, scene, variants, threads, Path(tmp), trace_samples, seed,
                                                  progress)
        out["triangles"] = next(iter(traced.values()))[0].get("triangles")
        sample = _median_traced(traced)
        out["base_companion_ms"] = {c: {"median": median([x for x in companion[(c, BASE, 1)] if x is not None]),
                                        "samples": len(companion[(c, BASE, 1)])} for c in ("clang", "gcc")}
        # Each graph matched to the untraced clang build at 1 thread measured beside it.
        counted = dict(zip(variants, analyses(lambda v: run_model(build, sample[v]["trace"], delta, [1]), variants)))
        ok1 = {v: [x for x in companion.get(("clang", v, 1), []) if x is not None] for v in variants}
        untraced1 = {v: median(ok1[v]) if ok1[v] else None for v in variants}
        match = {v: matched_scale(sample[v]["ms"], counted[v], untraced1[v]) for v in variants}
        pairs = [(v, c) for v in variants for c in ("clang", "gcc")]
        progress(f"  simulating {len(pairs)} variant x compiler graphs at {len(threads)} thread counts")
        runs = dict(zip(pairs, analyses(
            lambda vc: run_model(build, sample[vc[0]]["trace"], delta, threads, costs=cal["costs"][vc[1]],
                                 work_scale=cal["work_scale"][vc[1]].get(vc[0], 1.0) * match[vc[0]],
                                 compiler=vc[1]), pairs)))
        graph_entries = per_threads_graphs(build, graphs, sample, counted, match, delta, cal, runs, progress)
        for v in variants:
            out["variants"][v] = _variant_entry(v, sample[v], traced[v], match[v], untraced1[v], cal, runs, companion,
                                                graph_entries.get(v))
    return attach_sweep(out, mr)


def _scene_rounds(build: Path, scene: Path, variants: list[str], threads: list[int], tmp: Path, trace_samples: int,
                  seed: int, progress: Callable[[str], None]) -> tuple[dict[str, list], dict[tuple, list], dict[tuple, dict]]:
    """predict_scene's measurements, traces into `tmp`. Returns each variant's traced 1-thread
    samples, the companion builds' ms ((compiler, variant, threads) -> ms or None where one timed
    out) and the graphs of P threads ((variant, P) -> its traced sample)."""
    # Each variant traced `trace_samples` times, its graph the trace of the median build (a
    # single 1-thread build here varies by 10% and more); interleaved with them in shuffled
    # rounds, untraced companion builds at 1 and 2 threads: the same machine at the same
    # time, so their difference from the prediction is the model's error alone (the sweep's
    # medians, measured another day, also carry the machine's drift).
    rng = random.Random(seed)
    traced: dict[str, list] = {v: [] for v in variants}
    companion: dict[tuple, list] = {}
    jobs = [("traced", "clang", v, 1) for v in variants]
    jobs += [("plain", c, v, t) for v in variants for c, t in COMPANIONS if (c, v, t) not in SLOW]
    jobs += [("plain", c, BASE, 1) for c in ("clang", "gcc")]  # the base of the speedups
    # A variant whose chunks follow the thread count has a graph per thread count P >= 2:
    # one worker told P (build_once's one_worker), traced once for each P, spread over the
    # rounds. Its 1-thread graph stays the one of its untraced 1-thread build.
    reg = registry.by_name()
    graph_jobs = [("graph", "clang", v, t) for v in variants if reg[v].graph_depends_on_threads
                  for t in threads if t >= 2]
    graphs: dict[tuple, dict] = {}
    for r in range(trace_samples):
        order = jobs + graph_jobs[r::trace_samples]
        rng.shuffle(order)
        for n, (kind, c, v, t) in enumerate(order):
            progress(f"  {scene.stem} round {r + 1}/{trace_samples}: {kind} {c} {v} {t} thr. ({n + 1}/{len(order)})")
            if kind == "plain":
                s = build_sample(build, c, v, scene, t)
                companion.setdefault((c, v, t), []).append(s["ms"] if s else None)
                continue
            if kind == "graph":
                f = tmp / f"{v}-graph{t}.csv"
                s = build_sample(build, "clang", v, scene, t, f, one_worker=True)
                if s is None:
                    raise SystemExit(f"predict.py: the traced {v} build of {scene} as one worker told {t} threads timed out")
                s["trace"] = f
                graphs[(v, t)] = s
                continue
            s = build_sample(build, "clang", v, scene, 1, tmp / f"{v}-{r}.csv")
            if s is None:
                raise SystemExit(f"predict.py: the traced {v} build of {scene} timed out")
            s["trace"] = tmp / f"{v}-{r}.csv"
            traced[v].append(s)
    return traced, companion, graphs


def _median_traced(traced: dict[str, list]) -> dict[str, dict]:
    """Each variant's traced sample of median time, whose graph is replayed; the other
    samples' traces are deleted."""
    sample = {}
    for v, xs in traced.items():
        xs.sort(key=lambda x: x["ms"])
        sample[v] = xs[len(xs) // 2]
        for x in xs:
            if x is not sample[v]:
                x["trace"].unlink()
    return sample


def _variant_entry(v: str, s: dict, traced: list[dict], match: float, untraced1: float | None, cal: dict, runs: dict,
                   companion: dict[tuple, list], graph_entry: dict | None) -> dict:
    """One variant's prediction: its traced graph, per compiler its work, span and predicted
    times with the companion builds beside them, and (clang's, at the top level too) the
    graph's counts and its graphs of P threads."""
    entry = {"traced_ms": s["ms"], "traced_samples_ms": [x["ms"] for x in traced],
             "match_scale": match, "matched_to_ms": untraced1 if match != 1.0 else None,
             "tree_hash": s["tree_hash"], "disturbed": s["disturbed"], "retry_of": s.get("retry_of"),
             "by_compiler": {}}
    for c in ("clang", "gcc"):
        scale = cal["work_scale"][c].get(v, 1.0)
        m = runs[(v, c)]
        setup = (s["ms"] - m["window_ms"]) * scale
        pred = predicted_ms(m, setup)
        entry["by_compiler"][c] = {
            "work_scale": scale, "setup_ms": setup,
            **with_setup(m, setup),
            "burdened_span_ms": m["burdened_span_ms"] + setup,
            "burdened_parallelism": (m["work_ms"] + setup) / (m["burdened_span_ms"] + setup),
            "span_by_depth_ms": m["span_by_depth_ms"], "predicted_ms": pred,
            "companion": {str(t): {"median": median([x for x in xs if x is not None]),
                                   "ci": list(median_ci([x for x in xs if x is not None])),
                                   "samples": len([x for x in xs if x is not None])}
                          for (cc, vv, t), xs in companion.items()
                          if cc == c and vv == v and any(x is not None for x in xs)}}
        if c == "clang":
            entry.update({k: m[k] for k in ("tasks", "forks", "events", "window_ms", "task_sites",
                                            "critical_tasks")})
            if graph_entry is not None:
                entry["graph_by_threads"] = {t: dict(g, **with_setup(g, setup)) for t, g in graph_entry.items()}
    entry.update({k: entry["by_compiler"]["clang"][k] for k in
                  ("work_ms", "span_ms", "parallelism", "burdened_span_ms", "burdened_parallelism",
                   "span_by_depth_ms", "setup_ms", "predicted_ms")})
    return entry


def per_threads_graphs(build: Path, graphs: dict, sample: dict, counted: dict, match: dict, delta: float,
                       cal: dict, runs: dict, progress: Callable[[str], None] = print) -> dict:
    """The graphs of P threads (predict_scene's "graph" builds) replayed at P: their times
    replace the 1-thread graph's in `runs` at those P. Each is one traced build, which varies
    by more than its chunks cost at one worker, so its work is scaled to equal the variant's
    matched 1-thread graph's (the chunks' own cost is taken as nil). Returns variant -> P ->
    what its clang graph is (its tasks, its region's work and span, its traced build)."""
    keys = sorted(graphs)
    if not keys:
        return {}
    for (v, t), s in graphs.items():
        if s["tree_hash"] != sample[v]["tree_hash"]:
            raise SystemExit(f"predict.py: {v} told {t} threads built tree {s['tree_hash']}, "
                             f"not its 1-thread tree {sample[v]['tree_hash']}")
    alone = dict(zip(keys, analyses(lambda k: run_model(build, graphs[k]["trace"], delta, [1]), keys)))
    scale = {k: match[k[0]] * counted[k[0]]["region_ms"]["1"] / alone[k]["region_ms"]["1"] for k in keys}
    todo = [(v, t, c) for v, t in keys for c in ("clang", "gcc")]
    progress(f"  simulating {len(todo)} graphs of P threads, each at its P")
    replayed = dict(zip(todo, analyses(
        lambda k: run_model(build, graphs[k[:2]]["trace"], delta, [k[1]], costs=cal["costs"][k[2]],
                            work_scale=cal["work_scale"][k[2]].get(k[0], 1.0) * scale[k[:2]], compiler=k[2]), todo)))
    out: dict[str, dict] = {}
    for (v, t, c), m in replayed.items():
        runs[(v, c)]["region_ms"][str(t)] = m["region_ms"][str(t)]
        runs[(v, c)]["steals"][str(t)] = m["steals"][str(t)]
        if c == "clang":
            s = graphs[(v, t)]
            out.setdefault(v, {})[str(t)] = {
                "traced_ms": s["ms"], "disturbed": s["disturbed"], "retry_of": s.get("retry_of"),
                "work_scale": scale[(v, t)], "raw_work_ratio": alone[(v, t)]["region_ms"]["1"] / counted[v]["region_ms"]["1"],
                "tasks": m["tasks"], "work_ms": m["work_ms"], "span_ms": m["span_ms"]}
    return out


def attach_sweep(pred: dict, mr: resultslib.MachineResults | None) -> dict:
    """Puts the sweep's medians of this machine beside a prediction (`measured`, `measured_ms`
    per compiler, `base_measured_ms`), only of cells that built the traced tree: at prediction
    time, and again by --remeasure after a later sweep. The prediction itself is not touched."""
    scene = pred["scene"]
    for v, entry in pred["variants"].items():
        for c, ce in entry["by_compiler"].items():
            ce["measured"] = measured(mr, scene, c, v, entry.get("tree_hash"))
            ce["measured_ms"] = {t: x["median"] for t, x in ce["measured"].items()}
        entry["measured_ms"] = entry["by_compiler"]["clang"]["measured_ms"]
    # The base's sweep time, where the sweep built the traced builds' tree (every variant builds
    # the base's tree, so any traced one names it).
    tree = next((e["tree_hash"] for e in pred["variants"].values() if e.get("tree_hash")), None)
    pred["base_measured_ms"] = {c: measured(mr, scene, c, BASE, tree).get("1") for c in ("clang", "gcc")}
    return pred


def remeasure(files: list[Path], mr: resultslib.MachineResults | None, progress: Callable[[str], None] = print) -> int:
    """--remeasure: the sweep's current medians put beside stored predictions."""
    for f in files:
        pred = read_json(f)
        if not pred or pred.get("schema") != SCHEMA or not pred.get("variants"):
            raise SystemExit(f"predict.py: --remeasure {f}: not a prediction of schema {SCHEMA}")
        attach_sweep(pred, mr)
        judged = sum(bool(ce["measured"]) for e in pred["variants"].values() for ce in e["by_compiler"].values())
        cells = sum(len(e["by_compiler"]) for e in pred["variants"].values())
        write_json_atomic(f, pred)
        progress(f"predict.py: {f}: the sweep's medians put beside {judged} of {cells} variant x compiler "
                 "predictions (the others' cells are missing or built another tree)")
    return 0


def scene_path(name_or_file: str) -> Path:
    p = Path(name_or_file)
    if p.suffix == ".glb":
        if not p.exists():
            raise SystemExit(f"predict.py: no scene file {p}")
        return p.resolve()
    found, skipped = scenelib.resolve([name_or_file])
    if not found:
        raise SystemExit(f"predict.py: scene {name_or_file}: {skipped[0][1] if skipped else 'unknown'}")
    return Path(found[0].path)


def parse_threads(text: str) -> list[int]:
    try:
        return sweep_threads([text])  # the sweep's reading of thread lists
    except (ValueError, SystemExit):
        raise SystemExit(f"predict.py: --threads {text}: a comma-separated list of positive integers")


def run(args: argparse.Namespace) -> int:
    """What scripts/predict.py's parsed `args` ask for: --remeasure, --calibrate, --all or one
    --scene; its exit status."""
    build = Path(args.build).resolve()
    meta = machinelib.collect(str(build), ("clang", "gcc"), args.machine)
    machine = meta["name"]
    mdir = model_dir(machine)
    known = set(openmp_variants())
    variants = args.variants or openmp_variants()
    for v in variants:
        if v not in known:
            raise SystemExit(f"predict.py: --variants {v}: not an OpenMP variant of the registry ({', '.join(sorted(known))})")
    threads = parse_threads(args.threads)
    if args.trace_samples < 1 or args.samples < 1:
        raise SystemExit("predict.py: --samples and --trace-samples must be at least 1")
    mr = resultslib.load(os.path.abspath(args.results)).get(machine)
    info = {"machine": machine, "git": meta["git"], "cpu_model": meta["cpu_model"], "collected": meta["collected"]}
    progress = lambda msg: print(msg, file=sys.stderr, flush=True)  # noqa: E731
    if args.remeasure is not None:
        files = [Path(f) for f in args.remeasure or modellib.scene_files(mdir)]
        if not files:
            progress(f"predict.py --remeasure: no predictions in {mdir} (make predict): nothing to do")
        return remeasure(files, mr, progress)

    if args.calibrate or args.all:
        scene = scene_path(args.scene or CALIBRATION_SCENE) if args.calibrate else scene_path(CALIBRATION_SCENE)
        progress(f"predict.py: calibrating on {scene.name} ({args.samples} rounds)")
        # The costs are fitted on the paper's variants; the ones beyond it are only predicted.
        future = set(registry.group("future"))
        cal = calibrate(build, scene, args.samples, args.seed, [v for v in variants if v not in future], progress)
        cal["machine"] = info
        out = Path(args.json) if args.json and args.calibrate else mdir / "calibration.json"
        write_json_atomic(out, cal)
        progress(f"wrote {out}: {cal['event_overhead_ns']:.0f} ns per traced event; costs {cal['costs']}")
        if args.calibrate:
            return 0
    cal_path = Path(args.calibration) if args.calibration else mdir / "calibration.json"
    cal = read_json(cal_path)
    if not cal or cal.get("schema") != SCHEMA:
        raise SystemExit(f"predict.py: no calibration at {cal_path} (run `predict.py --calibrate` or `make predict`)")
    if args.all:
        names = [s.name for s in scenelib.resolve(list(DEFAULT_SCENES))[0]]
        missing = [s for s in DEFAULT_SCENES if s not in names]
        for s in missing:
            progress(f"predict.py: scene {s} is not here (skipped): `make fetch-scenes` or ../shared/scenes")
        todo = [(scene_path(n), mdir / f"{n}.json") for n in names]
    else:
        if not args.scene:
            raise SystemExit("predict.py: --scene FILE (or --calibrate, --all)")
        scene = scene_path(args.scene)
        todo = [(scene, Path(args.json) if args.json else mdir / f"{scene.stem}.json")]
    for scene, out in todo:
        progress(f"predict.py: {scene.name}: {len(variants)} variants, threads {threads[0]}..{threads[-1]}")
        res = predict_scene(build, scene, variants, threads, cal, mr, args.trace_samples, args.seed, progress)
        res["machine"] = info
        res["calibration_file"] = paths.relative_to_root(cal_path)
        write_json_atomic(out, res)
        progress(f"wrote {out}")
    return 0

