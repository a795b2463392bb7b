"""Is the host as fast as when this machine's other result sets were measured?

A host that runs the VM's CPUs slower takes no time away from it, so neither steal nor other
processes' CPU shows it (sbvhlib/disturbance.py). On intel-xeon-2c on 2026-12-20 every cell of
a target run took 2.0-3.7x as long as two days before, with a median steal of 10 ms a rep
(results/intel-xeon-2c/slow-host-target). What every result set of a machine has in common is
the base built at 1 thread, so its median in one set is set against its medians in the
machine's other sets, scene by scene and compiler by compiler. Across the sets of normal days
these differed by up to 1.34x (amd-epyc-2c, hairball-200k clang: 2243 ms in `beyond` at
3a142d5, 1670 ms in `target` at bf7f776) and by 1.11x on intel-xeon-2c; the slowed run was
2.7-3.6x off. A set more than SLOWER_BY off either way is flagged by the report for good. The
sweep stops at the first base sample more than SLOWER_BY slower (sweep.py --slow-host-ok: a
warning only); one that much faster is noted once and kept, since a host cannot run faster by
being slowed: the other sets were then the slowed ones (amd-epyc-2c on 2026-12-21: hairball-200k
clang 1421-1462 ms against `beyond`'s 2243 ms, 0.63-0.65x, which stopped every run until this
rule became one-sided). The base's code may have changed between the sets' commits as well, so
a flag says what differs, not why.

The scene's name and triangle count alone do not tell two files apart (a real scene replaced, a
generated one made anew), so a set that names another file of the scene (its SHA-256) is no
reference for it. The same rule guards scripts/ab_compare.py and scripts/ceiling.py wherever one
of their arms is the base at 1 thread (Guard)."""
from __future__ import annotations

import os
import sys
from dataclasses import dataclass

from . import results as resultslib
from . import stats
from .provenance import measured_on_another_scene_file
from .registry import BASE_VARIANT

SLOWER_BY = 1.5


@dataclass
class Reference:
    """The base's median at 1 thread for one scene x compiler in each other result set."""
    scene: str
    compiler: str
    sets: list          # [(preset, median ms, commit, scene SHA-256 or None)]

    @property
    def median(self) -> float:
        return stats.median([m for _, m, _, _ in self.sets])

    def ratio(self, ms: float) -> float:
        return ms / self.median

    def describe(self) -> str:
        return ", ".join(f"{p} {m:.0f}" for p, m, _, _ in self.sets)

    def commits(self) -> list[str]:
        return sorted({c for _, _, c, _ in self.sets})

    def on_file(self, scene_sha256: str | None) -> Reference | None:
        """The sets measured on this file of the scene (or on one whose hash was not stored);
        None where no set is left."""
        kept = [s for s in self.sets if measured_on_another_scene_file(s[3], scene_sha256) is None]
        return Reference(self.scene, self.compiler, kept) if kept else None


def _base_medians(mr: resultslib.MachineResults) -> dict:
    """(scene, compiler, triangles) -> (median ms, commit, scene SHA-256) of the base at 1
    thread in one set."""
    out = {}
    for scene in mr.scenes():
        for c in mr.compilers():
            ms = mr.build_ms(scene, c, BASE_VARIANT, 1)
            if ms:
                cell = mr.build_cell(scene, c, BASE_VARIANT, 1)
                commit = ((cell.get("git") or {}).get("commit") or "?")[:7]
                out[(scene, c, mr.triangles(scene))] = (stats.median(ms), commit, cell.get("scene_sha256"))
    return out


def references(results_root: str, machine: str, except_preset: str | None = None) -> dict:
    """(scene, compiler, triangles) -> Reference over the machine's result sets other than
    except_preset (only those that results.load reads: the preset folders)."""
    refs = {}
    for preset in resultslib.PRESET_ORDER:
        if preset == except_preset:
            continue
        mr = resultslib.load(results_root, preset).get(machine)
        if mr is None:
            continue
        for key, (m, commit, sha) in _base_medians(mr).items():
            refs.setdefault(key, Reference(key[0], key[1], [])).sets.append((preset, m, commit, sha))
    return refs


def off(ratio: float) -> bool:
    return slowed(ratio) or faster(ratio)


def slowed(ratio: float) -> bool:
    return ratio > SLOWER_BY


def faster(ratio: float) -> bool:
    return ratio < 1 / SLOWER_BY


def _sample_took(ref: Reference, ms: float) -> str:
    """What sample_warning() and sample_note() say of the sample."""
    return (f"{BASE_VARIANT} {ref.scene} {ref.compiler} at 1 thread took {ms:.0f} ms, {ref.ratio(ms):.2f}x its "
            f"median in this machine's other result sets ({ref.describe()} ms)")


def report_lines(mr: resultslib.MachineResults) -> list[str]:
    """The report's line for one result set: its base against the machine's other sets (those
    beside it: mr.folder is RESULTS/<machine>/<preset>)."""
    refs = references(os.path.dirname(os.path.dirname(mr.folder)), mr.name, mr.preset)
    parts, flagged, alone = [], [], []
    for key, (m, commit, sha) in sorted(_base_medians(mr).items(), key=lambda kv: (kv[0][0], kv[0][1])):
        ref = refs[key].on_file(sha) if key in refs else None
        if ref is None:
            why = "no other set holds it" if key not in refs else "the others measured another file of it"
            alone.append(f"{key[0]} {key[1]} ({why})")
            continue
        r = ref.ratio(m)
        parts.append(f"{key[0]} {key[1]} {r:.2f}x ({m:.0f} ms; {ref.describe()})")
        if off(r):
            flagged.append((key, r, commit, ref.commits()))
    if not parts:
        return []
    line = (f"- host speed: the base at 1 thread here against this machine's other result sets (each set's median, "
            f"ms): {'; '.join(parts)}")
    if alone:  # said, so that a reader does not take the missing scenes for checked ones
        line += f"; not compared: {', '.join(alone)}"
    if not flagged:
        return [line + f". Within {SLOWER_BY:g}x of their median everywhere."]
    worst = max(flagged, key=lambda f: max(f[1], 1 / f[1]))
    return [line + f". **More than {SLOWER_BY:g}x off in {len(flagged)} of {len(parts)}** (at worst {worst[0][0]} "
                   f"{worst[0][1]}, {worst[1]:.2f}x): the host ran at another speed than for the other sets (steal "
                   f"does not show a slowed host), or the base changed between commit {worst[2]} and "
                   f"{', '.join(worst[3])}. This set's times do not compare with theirs."]


def sample_warning(ref: Reference | None, ms: float) -> str | None:
    """The sweep's warning for one base sample at 1 thread that says the host runs slowed (it
    stops the sweep), or None."""
    if ref is None or ms is None or not slowed(ref.ratio(ms)):
        return None
    return (f"warning: host speed: {_sample_took(ref, ms)}. The host may be running slowed, which steal does "
            f"not show: check `python3 -c \"import sys; sys.path.insert(0, 'scripts'); from sbvhlib import probe; "
            f"print(probe.host_probe_ms())\"` and compare before trusting these numbers.")


def sample_note(ref: Reference | None, ms: float) -> str | None:
    """The note for one base sample at 1 thread far faster than the machine's other sets (kept:
    those sets were the slower ones, or the base got faster), or None."""
    if ref is None or ms is None or not faster(ref.ratio(ms)):
        return None
    return (f"note: host speed: {_sample_took(ref, ms)}: faster, so not slowed, and measuring goes on; the "
            f"report flags this set's times as not comparable with theirs.")


def reference_for(refs: dict, scene: str, report: dict, scene_sha256: str | None) -> Reference | None:
    """What one `sbvh build --json` report of `scene` (the name the result sets file it under)
    is judged by: the reference (references()) on the same scene file, where the report is the
    base's at 1 thread; None otherwise."""
    if report.get("variant") != BASE_VARIANT or report.get("threads") != 1:
        return None
    compiler = (report.get("compiler") or "").split(" ")[0]  # "clang 14.0.6 ": the family names the build
    ref = refs.get((scene, compiler, report.get("triangles")))
    return ref.on_file(scene_sha256) if ref else None


class Slowed(Exception):
    """A base sample far off this machine's other result sets (sample_warning's text)."""


class Guard:
    """The sweep's slowed-host rule for a tool that measures in rounds (scripts/ab_compare.py,
    scripts/ceiling.py): each base report at 1 thread is set against this machine's other
    result sets on the same scene file. judge() raises Slowed where it is far slower, unless
    go_on, which warns once instead; one far faster is noted once and kept."""

    def __init__(self, results_root: str, machine: str, scene: str, scene_sha256: str | None, go_on: bool = False):
        self.refs = references(results_root, machine)
        self.scene, self.scene_sha256, self.go_on, self.warned = scene, scene_sha256, go_on, False

    def judge(self, report: dict) -> dict:
        """The fields a sample stores: host_speed, its time over the reference's median (None
        where nothing judges it: not the base at 1 thread, or no set on this scene file)."""
        ref = reference_for(self.refs, self.scene, report, self.scene_sha256)
        ms = report.get("build_ms_median")
        if ref is None or ms is None:
            return {"host_speed": None}
        warning = sample_warning(ref, ms)
        if warning and not self.go_on:
            raise Slowed(warning)
        said = warning or sample_note(ref, ms)
        if said and not self.warned:
            print(said, file=sys.stderr, flush=True)
            self.warned = True
        return {"host_speed": round(ref.ratio(ms), 3)}
