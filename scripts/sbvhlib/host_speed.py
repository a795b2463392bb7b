"""Is the host as fast as when this machine's other result sets were measured?

A host that runs the VM's CPUs slower takes no time away from it, so neither steal nor other
processes' CPU shows it (sweep.rep_disturbance). On intel-xeon-2c on 2026-12-20 every cell of
a target run took 2.0-3.7x as long as two days before, with a median steal of 10 ms a rep
(results/intel-xeon-2c/slow-host-target). What every result set of a machine has in common is
the base built at 1 thread, so its median in one set is set against its medians in the
machine's other sets, scene by scene and compiler by compiler. Across the sets of normal days
these differed by up to 1.34x (amd-epyc-2c, hairball-200k clang: 2243 ms in `beyond` at
3a142d5, 1670 ms in `target` at bf7f776) and by 1.11x on intel-xeon-2c; the slowed run was
2.7-3.6x off. A set more than SLOWER_BY off is flagged by the report for good, and the sweep
stops at the first base sample that shows it (sweep.py --slow-host-ok: a warning only). The
base's code may have changed between the sets' commits as well, so a flag says what differs,
not why."""
from __future__ import annotations

import os
from dataclasses import dataclass

from . import results as resultslib
from . import stats
from .variants import BASE_VARIANT

SLOWER_BY = 1.5


@dataclass
class Reference:
    """The base's median at 1 thread for one scene x compiler in each other result set."""
    scene: str
    compiler: str
    sets: list          # [(preset, median ms, commit)]

    @property
    def median(self) -> float:
        return stats.median([m for _, m, _ in self.sets])

    def ratio(self, ms: float) -> float:
        return ms / self.median

    def describe(self) -> str:
        return ", ".join(f"{p} {m:.0f}" for p, m, _ in self.sets)


def _base_medians(mr: resultslib.MachineResults) -> dict:
    """(scene, compiler, triangles) -> (median ms, commit) of the base at 1 thread in one set."""
    out = {}
    for scene in mr.scenes():
        for c in mr.compilers():
            ms = mr.build_ms(scene, c, BASE_VARIANT, 1)
            if ms:
                cell = mr.build_cell(scene, c, BASE_VARIANT, 1)
                out[(scene, c, mr.triangles(scene))] = (stats.median(ms), ((cell.get("git") or {}).get("commit") or "?")[:7])
    return out


def references(results_root: str, machine: str, except_preset: str) -> dict:
    """(scene, compiler, triangles) -> Reference over the machine's result sets other than
    except_preset (only those that results.load reads: the preset folders)."""
    refs = {}
    for preset in resultslib.PRESET_ORDER:
        if preset == except_preset:
            continue
        mr = resultslib.load(results_root, preset).get(machine)
        if mr is None:
            continue
        for key, (m, commit) in _base_medians(mr).items():
            refs.setdefault(key, Reference(key[0], key[1], [])).sets.append((preset, m, commit))
    return refs


def off(ratio: float) -> bool:
    return ratio > SLOWER_BY or ratio < 1 / SLOWER_BY


def report_lines(mr: resultslib.MachineResults) -> list[str]:
    """The report's line for one result set: its base against the machine's other sets (those
    beside it: mr.folder is RESULTS/<machine>/<preset>)."""
    refs = references(os.path.dirname(os.path.dirname(mr.folder)), mr.name, mr.preset)
    parts, flagged = [], []
    for key, (m, commit) in sorted(_base_medians(mr).items(), key=lambda kv: (kv[0][0], kv[0][1])):
        ref = refs.get(key)
        if ref is None:
            continue
        r = ref.ratio(m)
        parts.append(f"{key[0]} {key[1]} {r:.2f}x ({m:.0f} ms; {ref.describe()})")
        if off(r):
            flagged.append((key, r, commit, sorted({c for _, _, c in ref.sets})))
    if not parts:
        return []
    line = (f"- host speed: the base at 1 thread here against this machine's other result sets (each set's median, "
            f"ms): {'; '.join(parts)}")
    if not flagged:
        return [line + f". Within {SLOWER_BY:g}x of their median everywhere."]
    worst = max(flagged, key=lambda f: max(f[1], 1 / f[1]))
    return [line + f". **More than {SLOWER_BY:g}x off in {len(flagged)} of {len(parts)}** (at worst {worst[0][0]} "
                   f"{worst[0][1]}, {worst[1]:.2f}x): the host ran at another speed than for the other sets (steal "
                   f"does not show a slowed host), or the base changed between commit {worst[2]} and "
                   f"{', '.join(worst[3])}. This set's times do not compare with theirs."]


def sample_warning(ref: Reference | None, ms: float) -> str | None:
    """The sweep's warning for one base sample at 1 thread, or None when it is in line."""
    if ref is None or ms is None or not off(ref.ratio(ms)):
        return None
    return (f"warning: host speed: {BASE_VARIANT} {ref.scene} {ref.compiler} at 1 thread took {ms:.0f} ms, "
            f"{ref.ratio(ms):.2f}x its median in this machine's other result sets ({ref.describe()} ms). The host "
            f"may be running slowed, which steal does not show: check `python3 -c \"import sys; "
            f"sys.path.insert(0, 'scripts'); from sbvhlib import probe; print(probe.host_probe_ms())\"` and compare "
            f"before trusting these numbers.")
