"""Reading what sweep.py stored: RESULTS/<machine>/<preset>/{machine.json, rounds.json, cells/}.

A cell record holds its samples (one process each); what statistics use are the values of
its undisturbed samples (the median of each process's timed reps), or all of them when
fewer than three are undisturbed. Result sets of the first design (cells/ directly under the
machine folder, 5 reps of one process treated as 5 samples) are not read."""
from __future__ import annotations

import os
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

from .files import read_json
from .registry import BASELINES
from .registry import names as variant_names

# Which preset a report or a figure reads when a machine has several: the study first.
# The presets of the variants beyond the paper come last and are read only by name, for the
# report's own section and figures (sbvhlib/beyond.py): 'auto' never takes them, so a machine
# that has only these gives no verdict on the paper's claims.
BEYOND_PRESETS = ("beyond", "cutoff", "target")
APART_PRESETS = (*BEYOND_PRESETS, "large")  # never the study's set: beyond the paper, or the large scene
PRESET_ORDER = ["paper", "default", "manycore", "bench-variants", "bench", "smoke", "noise", *APART_PRESETS]
STUDY_PRESETS = ["paper", "default", "manycore", "smoke"]


def misses_per_ray(locality: dict, cache: str = "gpu", level: str = "l1") -> float | None:
    """One cache model's misses per ray at one level from a `locality` report (sbvh render
    --locality), or None when the report has no such model."""
    return ((locality.get("misses_per_ray") or {}).get(cache) or {}).get(level)


def valid_samples(record: dict) -> list[dict]:
    """The samples statistics use (the sweep's precision and the report alike): the
    undisturbed ones, or every finished one when fewer than 3 are undisturbed."""
    ok = [s for s in record.get("samples", []) if s.get("status") == "ok" and s.get("value") is not None]
    clean = [s for s in ok if not s.get("disturbed")]
    return clean if len(clean) >= 3 or len(clean) == len(ok) else ok


def tree_hashes(record: dict | None) -> set:
    """The tree_hash of every valid sample of a build cell (one, where the cell built one tree)."""
    return {(s.get("report") or {}).get("tree_hash") for s in valid_samples(record)} if record else set()


@dataclass
class Skipped:
    machine: str
    why: str


class MachineResults:
    def __init__(self, name, folder, preset, meta, cells, rounds=None):
        self.name = name
        self.folder = folder
        self.preset = preset
        self.meta = meta or {}
        # External baselines (Embree) stand apart: no verdict, table or figure of the variants
        # sees them; the report's and figures' own Embree parts read them from here.
        self.baseline_cells = [c for c in cells if c.get("variant") in BASELINES]
        self.baseline_builds = {}   # (scene, compiler, variant, threads) -> record
        self.baseline_renders = {}
        for c in self.baseline_cells:
            k = (c["scene"], c["compiler"], c["variant"], c["threads"])
            {"build": self.baseline_builds, "render": self.baseline_renders}.get(c["kind"], {})[k] = c
        cells = [c for c in cells if c.get("variant") not in BASELINES]
        self.cells = cells
        self.rounds = rounds or {}
        self.machine_sets: list[MachineResults] | None = None  # every_set's, once read
        self.builds = {}       # (scene, compiler, variant, threads) -> record
        self.renders = {}      # (scene, compiler, variant, threads) -> record
        self.relayouts = {}    # the same for renders of the tree renumbered depth-first
        self.convergence = {}  # (scene, compiler, variant, threads) -> record
        self.noise = []        # the noise floor's arms, by arm
        for c in cells:
            k = (c["scene"], c["compiler"], c["variant"], c["threads"])
            if c["kind"] == "build":
                self.builds[k] = c
            elif c["kind"] == "render":
                self.renders[k] = c
            elif c["kind"] == "relayout":
                self.relayouts[k] = c
            elif c["kind"] == "convergence":
                self.convergence[k] = c
            elif c["kind"] == "noise":
                self.noise.append(c)
        self.noise.sort(key=lambda c: c.get("arm") or 0)

    # what the machine is
    @property
    def cpus(self) -> int:
        cpu = self.meta.get("cpu", {})
        return cpu.get("usable_cpus") or cpu.get("logical_cpus") or 0

    @property
    def cpu_model(self) -> str:
        return self.meta.get("cpu_model", "unknown CPU")

    def label(self) -> str:
        return f"{self.name} ({self.cpu_model}, {self.cpus} CPUs)"

    @property
    def max_threads(self) -> int:
        ts = [k[3] for k, c in self.builds.items() if valid_samples(c)]
        return max(ts) if ts else 0

    # what was measured
    def scenes(self, kind: str = "build") -> list[str]:
        table = {"build": self.builds, "render": self.renders, "convergence": self.convergence}[kind]
        out = []
        for k in table:
            if k[0] not in out:
                out.append(k[0])
        return sorted(out, key=lambda s: -(self.triangles(s) or 0))

    def compilers(self) -> list[str]:
        return sorted({k[1] for k in self.builds}, key=lambda c: (c != "gcc", c))

    def variants(self) -> list[str]:
        present = {k[2] for k in self.builds} | {k[2] for k in self.renders}
        known = variant_names()
        return [v for v in known if v in present] + sorted(present - set(known))

    def threads(self, scene: str | None = None, compiler: str | None = None) -> list[int]:
        return sorted({k[3] for k in self.builds if (scene is None or k[0] == scene)
                       and (compiler is None or k[1] == compiler)})

    def triangles(self, scene: str) -> int | None:
        for table in (self.builds, self.renders, self.convergence):
            for k, c in table.items():
                if k[0] == scene and c.get("report"):
                    return c["report"].get("triangles")
        return None

    def build_cell(self, scene: str, compiler: str, variant: str, threads: int) -> dict | None:
        if variant == "NoOpenMP":
            threads = 1
        return self.builds.get((scene, compiler, variant, threads))

    def build_ms(self, scene: str, compiler: str, variant: str, threads: int) -> list[float]:
        """The cell's samples (ms per build, one per process), else []."""
        c = self.build_cell(scene, compiler, variant, threads)
        return [s["value"] for s in valid_samples(c)] if c else []

    def build_rounds(self, scene: str, compiler: str, variant: str, threads: int) -> list[tuple[int | None, float]]:
        """(round, value) of the cell's samples: for splitting a cell by round."""
        c = self.build_cell(scene, compiler, variant, threads)
        return [(s.get("round"), s["value"]) for s in valid_samples(c)] if c else []

    def pair_ms(self, scene: str, compiler: str, a: tuple[str, int], b: tuple[str, int]) -> tuple[list[float], list[float]]:
        """Two cells' samples, (variant, threads) each, from the rounds both were sampled in: a
        cell that stopped early covers fewer rounds than its partner, whose later rounds met
        other host spells. Records without rounds (none here now) are taken whole."""
        ra, rb = self.build_rounds(scene, compiler, *a), self.build_rounds(scene, compiler, *b)
        if any(r is None for r, _ in ra + rb):
            return [v for _, v in ra], [v for _, v in rb]
        common = {r for r, _ in ra} & {r for r, _ in rb}
        return [v for r, v in ra if r in common], [v for r, v in rb if r in common]

    def timed_out(self, scene: str, compiler: str, variant: str, threads: int) -> dict | None:
        c = self.build_cell(scene, compiler, variant, threads)
        return c if c is not None and c.get("status") == "timed_out" else None

    def precision(self, scene: str, compiler: str, variant: str, threads: int) -> dict:
        c = self.build_cell(scene, compiler, variant, threads)
        return (c or {}).get("precision") or {}

    def render_cell(self, scene: str, compiler: str, variant: str, relayout: bool = False) -> dict | None:
        """The render cell (relayout: the one whose tree was renumbered depth-first)."""
        for k, c in (self.relayouts if relayout else self.renders).items():
            if k[0] == scene and k[1] == compiler and k[2] == variant:
                return c
        return None

    def render_groups(self, scene: str, compiler: str, variant: str, relayout: bool = False) -> list[list[float]]:
        """Kernel ms of every timed rep, one list per fresh build (sample)."""
        c = self.render_cell(scene, compiler, variant, relayout)
        return [list(s["report"].get("kernel_ms", [])) for s in valid_samples(c)] if c else []

    def render_locality(self, scene: str, compiler: str, variant: str, relayout: bool = False) -> list[dict]:
        """The `locality` report of every fresh build (sample) that has one (sbvh render
        --locality): deterministic for its tree, so it varies only with the node order, and
        a disturbed sample's counts are as good as any."""
        c = self.render_cell(scene, compiler, variant, relayout)
        return [s["report"]["locality"] for s in (c or {}).get("samples", [])
                if s.get("status") == "ok" and (s.get("report") or {}).get("locality")]

    def render_compilers(self, scene: str) -> list[str]:
        return sorted({k[1] for k in self.renders if k[0] == scene}, key=lambda c: (c != "clang", c))

    def noise_arms(self) -> list[list[float]]:
        """The noise floor's arms: lists of sample values."""
        return [[s["value"] for s in valid_samples(c)] for c in self.noise]

    def samples(self) -> Iterator[tuple[dict, dict]]:
        """Every stored sample, with its cell."""
        for c in self.cells:
            for s in c.get("samples", []):
                yield c, s


def machine_folders(root: str | Path, sub: str) -> list[tuple[str, str]]:
    """(machine, RESULTS/<machine>/<sub>) for every machine folder of `root` that has `sub`,
    by name: where the analyses beside the sweep (model/, utilisation/, instructions/) keep
    their files."""
    if not os.path.isdir(root):
        return []
    return [(name, os.path.join(root, name, sub)) for name in sorted(os.listdir(root))
            if os.path.isdir(os.path.join(root, name, sub))]


def load(root: str | Path, preset: str = "auto", skipped: list[Skipped] | None = None) -> dict[str, MachineResults]:
    """{machine name: MachineResults} for every machine folder of `root` with a preset folder
    holding cells/. preset 'auto': the first of PRESET_ORDER that the machine has (the study
    before benchmarks), never one of APART_PRESETS; a preset name: only that one. Folders of
    the first design are listed in `skipped` (a list) when one is given."""
    out = {}
    if not os.path.isdir(root):
        return out
    for name in sorted(os.listdir(root)):
        folder = os.path.join(root, name)
        if not os.path.isdir(folder):
            continue
        if os.path.isdir(os.path.join(folder, "cells")) and skipped is not None:
            skipped.append(Skipped(name, "measured with the first design (one process per cell, its reps taken as "
                                         "samples): not used"))
        available = [p for p in PRESET_ORDER if os.path.isdir(os.path.join(folder, p, "cells"))]
        if preset == "auto":
            chosen = [p for p in available if p not in APART_PRESETS][:1]
        else:
            chosen = [preset] if preset in available else []
        if not chosen:
            continue
        out[name] = load_set(name, os.path.join(folder, chosen[0]))
    return out


def load_set(name: str, pdir: str | Path) -> MachineResults:
    """One result set, RESULTS/<machine>/<preset>, of the machine `name`."""
    pdir = str(pdir)
    cells = []
    for dirpath, _, files in os.walk(os.path.join(pdir, "cells")):
        for f in sorted(files):
            if f.endswith(".json") and not f.startswith("."):
                d = read_json(os.path.join(dirpath, f))
                if d and d.get("schema") == 2 and "kind" in d and "scene" in d:
                    cells.append(d)
    meta = read_json(os.path.join(pdir, "machine.json"))
    if meta is None and cells:
        meta = cells[0].get("machine")
    return MachineResults(name, pdir, os.path.basename(pdir), meta, cells, read_json(os.path.join(pdir, "rounds.json")))


def every_set(mr: MachineResults) -> list[MachineResults]:
    """Every result set of mr's machine (mr itself among them), the study's and those apart
    from it alike, in PRESET_ORDER: for the checks that any set can make (claim 9's trees, the
    pooled noise arms). Read once per mr: the report judges every claim again at other floors."""
    if mr.machine_sets is not None:
        return mr.machine_sets
    folder = os.path.dirname(mr.folder)
    out = []
    for p in PRESET_ORDER:
        if p == mr.preset:
            out.append(mr)
        elif os.path.isdir(os.path.join(folder, p, "cells")):
            out.append(load_set(mr.name, os.path.join(folder, p)))
    mr.machine_sets = out
    return out
