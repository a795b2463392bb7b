"""REPORT.md's "Work in instructions" section: the callgrind counts of scripts/instructions.py
(results/<machine>/instructions/) beside the CPU time of the same cells in one of the
machine's timing sets, so that a variant's extra CPU time reads as more instructions or as the
same instructions run slower."""
from __future__ import annotations

import os
from pathlib import Path

from . import provenance, registry, stats
from . import results as resultslib
from .files import read_json
from .markdown import table
from .paired import timed_reps

# The timing sets a cell's CPU time is taken from, in this order; the cell and the base must
# both be in the set, since sets differ in host speed (host_speed.py) and a ratio across two
# would measure the days, not the variants.
TIMING_PRESETS = ("target", "beyond", "default")
BASE = registry.BASE_VARIANT


def load(results_root: str | Path) -> dict[str, list[dict]]:
    """machine -> its counted cells."""
    out: dict[str, list[dict]] = {}
    for name, folder in resultslib.machine_folders(results_root, "instructions"):
        for f in sorted(os.listdir(folder)):
            d = read_json(os.path.join(folder, f)) if f.endswith(".json") and not f.startswith(".") else None
            if d and d.get("schema") == 1 and d.get("build"):
                out.setdefault(name, []).append(d)
    return out


def sample_cpu_ms(record: dict) -> list[float]:
    """Per valid sample, the median CPU time of its timed builds (rep_usage, warm-ups left out)."""
    out = []
    for s in resultslib.valid_samples(record):
        reps = [u["cpu_ms"] for u in timed_reps(s.get("report") or {})]
        if reps:
            out.append(stats.median(reps))
    return out


def commit_of(record: dict | None) -> str | None:
    return ((record or {}).get("git") or {}).get("commit")


def cpu_ratio(timing_sets: dict[str, resultslib.MachineResults], scene: str, compiler: str, variant: str, threads: int,
              counted: dict) -> tuple[str, str, float, tuple[float, tuple[float, float]]] | None:
    """(preset, commit, CPU ms median of the cell, Hodges-Lehmann ratio to the base at 1 thread
    with its 95% interval) from the first timing set holding both cells, timed from the same
    builder sources and on the same scene file as the count (`counted`, its record;
    provenance.measured_alike), else None."""
    for preset in TIMING_PRESETS:
        mr = timing_sets.get(preset)
        if mr is None:
            continue
        cell, base = mr.build_cell(scene, compiler, variant, threads), mr.build_cell(scene, compiler, BASE, 1)
        if not cell or not base:
            continue
        if not all(provenance.measured_alike(counted, c) for c in (cell, base)):
            continue
        x, y = sample_cpu_ms(cell), sample_cpu_ms(base)
        if x and y:
            return preset, (commit_of(cell) or "?")[:7], stats.median(x), stats.ratio(x, y)
    return None


def work(d: dict) -> int:
    """A cell's instructions but the OpenMP runtime's: the builder's own code and the C
    library it calls. Under valgrind the runtime's count is not the real run's (its waits
    spin there for up to KMP_BLOCKTIME, here they sleep at once), and it varies by run."""
    return d["build"] - d.get("by_role", {}).get("OpenMP runtime", 0)


def section(results_root: str | Path) -> list[str]:
    counted = load(results_root)
    if not counted:
        return []
    intro = [
        "Instructions one build executes, counted by callgrind (`python3 scripts/instructions.py --scene S "
        "--variants V ... --threads 1 2`, or `make instructions`; results/<machine>/instructions/): a process that "
        "builds once subtracted from one that builds twice, summed over their threads, so the scene loading, the "
        "report and the runtime's start-up drop out. A count does not depend on the host's load, so it is usable "
        "on a noisy host where a time is not.",
        "*Work*: every instruction but the OpenMP runtime's (the builder's own code and the C library it calls). "
        "It repeats to within 0.01% (the build's own usage readings differ by run).",
        "*OpenMP runtime*: its instructions with waiting threads put to sleep at once (OMP_WAIT_POLICY=passive, "
        "KMP_BLOCKTIME=0) while valgrind runs one thread at a time: its bookkeeping, and the spin in its locks, "
        "which follows valgrind's scheduling and varies by run, and a thread waiting at the end of a taskgroup, "
        "which keeps looking for a task to run instead of sleeping for as long as valgrind lets it run: so the "
        "column is not the real run's runtime cost and can be larger than it. The timed runs spin in a wait too, "
        "for a while (up to 200 ms, libomp's default KMP_BLOCKTIME), and count that as CPU time.",
        "*CPU per instruction*: the cell's CPU time over the base's (Hodges-Lehmann, 95% interval, from one timing "
        "set that holds both, named in the row), divided by their work ratio. Above 1: the same work ran slower "
        "(memory, caches, the other thread), or CPU went to waiting. A work ratio above 1 is more work.",
        "The counts and the times may come from different commits, both named; a time is used only where the "
        "builder's sources (base/, patches/, omp/, tools/, CMakeLists.txt) are the same at both (their recorded hash of "
        "the sources, else git from clean commits) and no recorded scene file's SHA-256 differs, else the row has "
        "none; likewise a count is set against the base's only where both were counted from the same sources and "
        "scene file."]
    lines = [" ".join(intro), ""]
    loaded = {p: resultslib.load(results_root, p) for p in TIMING_PRESETS}
    for machine, cells in counted.items():
        timing_sets = {p: sets[machine] for p, sets in loaded.items() if machine in sets and sets[machine].cells}
        groups: dict[tuple, list[dict]] = {}
        for d in cells:
            groups.setdefault((d["scene"], d["compiler"]), []).append(d)
        for (scene, compiler), group in sorted(groups.items()):
            base = next((d for d in group if d["variant"] == BASE), None)
            group.sort(key=lambda d: (d["variant"] != BASE, d["variant"], d["threads"]))
            rows = []
            for d in group:
                # Counts compare only when both builds came from the same builder sources and scene file.
                rel = work(d) / work(base) if base and provenance.measured_alike(d, base) else None
                timed = cpu_ratio(timing_sets, scene, compiler, d["variant"], d["threads"], d)
                if timed and d is base:
                    cpu, per = f"{timed[2]:.0f} ({timed[0]}, {timed[1]})", "1 (the base)"
                elif timed and rel:
                    preset, commit, cpu_ms, (est, (lo, hi)) = timed
                    cpu, per = f"{cpu_ms:.0f} ({preset}, {commit})", f"{est / rel:.3f} [{lo / rel:.3f}, {hi / rel:.3f}]"
                else:
                    cpu, per = "-", "-"
                git = d.get("git") or {}
                rows.append([d["variant"], d["threads"], f"{work(d) / 1e9:.4f}", f"{rel:.4f}" if rel else "-",
                             f"{d.get('by_role', {}).get('OpenMP runtime', 0) / 1e6:.1f}", cpu, per,
                             (git.get("commit") or "?")[:7] + ("+dirty" if git.get("dirty") else "")])
            lines += [f"{machine}, {scene}, {compiler}:", ""]
            lines += table(["variant", "threads", "work, G instructions", "work vs base",
                            "OpenMP runtime under valgrind, M", "CPU ms per build (set, commit)",
                            "CPU per instruction vs base", "counted at"], rows)
            lines += [""]
    return lines
