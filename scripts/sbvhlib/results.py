"""Reading what sweep.py stored: RESULTS/<machine>/machine.json and cells/**/*.json."""
import os

from .files import read_json
from .variants import names as variant_names


class MachineResults:
    def __init__(self, name, folder, meta, cells):
        self.name = name
        self.folder = folder
        self.meta = meta or {}
        self.cells = cells
        self.builds = {}    # (scene, compiler, variant, threads) -> cell
        self.renders = {}   # (scene, compiler, variant, threads) -> [cells]
        self.convergence = {}  # (scene, compiler, variant, threads) -> cell
        for c in cells:
            k = (c["scene"], c["compiler"], c["variant"], c["threads"])
            if c["kind"] == "build":
                self.builds[k] = c
            elif c["kind"] == "render":
                self.renders.setdefault(k, []).append(c)
            elif c["kind"] == "convergence":
                self.convergence[k] = c

    # what the machine is
    @property
    def cpus(self):
        cpu = self.meta.get("cpu", {})
        return cpu.get("usable_cpus") or cpu.get("logical_cpus") or 0

    @property
    def cpu_model(self):
        return self.meta.get("cpu_model", "unknown CPU")

    def label(self):
        return f"{self.name} ({self.cpu_model}, {self.cpus} CPUs)"

    @property
    def max_threads(self):
        ts = [k[3] for k, c in self.builds.items() if c.get("status") == "ok"]
        return max(ts) if ts else 0

    # what was measured
    def scenes(self, kind="build"):
        table = {"build": self.builds, "render": self.renders, "convergence": self.convergence}[kind]
        out = []
        for k in table:
            if k[0] not in out:
                out.append(k[0])
        return sorted(out, key=lambda s: -(self.triangles(s) or 0))

    def compilers(self):
        return sorted({k[1] for k in self.builds}, key=lambda c: (c != "gcc", c))

    def variants(self):
        present = {k[2] for k in self.builds} | {k[2] for k in self.renders}
        known = variant_names()
        return [v for v in known if v in present] + sorted(present - set(known))

    def threads(self, scene=None, compiler=None):
        return sorted({k[3] for k in self.builds if (scene is None or k[0] == scene)
                       and (compiler is None or k[1] == compiler)})

    def triangles(self, scene):
        for table in (self.builds, self.convergence):
            for k, c in table.items():
                if k[0] == scene and c.get("status") == "ok":
                    return c["report"].get("triangles")
        for k, cs in self.renders.items():
            for c in cs:
                if k[0] == scene and c.get("status") == "ok":
                    return c["report"].get("triangles")
        return None

    def build_cell(self, scene, compiler, variant, threads):
        if variant == "NoOpenMP":
            threads = 1
        return self.builds.get((scene, compiler, variant, threads))

    def build_ms(self, scene, compiler, variant, threads):
        """Timed builds of a finished cell, else []."""
        c = self.build_cell(scene, compiler, variant, threads)
        if c is None or c.get("status") != "ok":
            return []
        return list(c["report"]["build_ms"])

    def timed_out(self, scene, compiler, variant, threads):
        c = self.build_cell(scene, compiler, variant, threads)
        return c if c is not None and c.get("status") == "timed_out" else None

    def render_samples(self, scene, compiler, variant):
        """All timed kernel ms of all fresh-build runs, and the per-run medians."""
        runs = []
        for k, cs in self.renders.items():
            if k[0] == scene and k[1] == compiler and k[2] == variant:
                runs += [c for c in cs if c.get("status") == "ok"]
        runs.sort(key=lambda c: c.get("run") or 0)
        allk = [x for c in runs for x in c["report"].get("kernel_ms", [])]
        meds = [c["report"].get("kernel_ms_median") for c in runs]
        return allk, meds, runs

    def render_compilers(self, scene):
        return sorted({k[1] for k in self.renders if k[0] == scene}, key=lambda c: (c != "clang", c))


SCALES = ["smoke", "default", "paper"]


def load(root, scale="auto"):
    """{machine name: MachineResults} for every folder of `root` holding cells/.
    scale 'auto': a machine's smoke cells are left out when it also has cells of a larger
    scale (a smoke run is a test of the tools, not a measurement); 'all' keeps every cell;
    a scale name keeps only that scale's cells."""
    out = {}
    if not os.path.isdir(root):
        return out
    for name in sorted(os.listdir(root)):
        folder = os.path.join(root, name)
        cells_dir = os.path.join(folder, "cells")
        if not os.path.isdir(cells_dir):
            continue
        cells = []
        for dirpath, _, files in os.walk(cells_dir):
            for f in sorted(files):
                if f.endswith(".json") and not f.startswith("."):
                    d = read_json(os.path.join(dirpath, f))
                    if d and "kind" in d and "scene" in d:
                        cells.append(d)
        if scale == "auto":
            if any(c.get("scale") != "smoke" for c in cells):
                cells = [c for c in cells if c.get("scale") != "smoke"]
        elif scale != "all":
            cells = [c for c in cells if c.get("scale") == scale]
        meta = read_json(os.path.join(folder, "machine.json"))
        if meta is None and cells:
            meta = cells[0].get("machine")
        out[name] = MachineResults(name, folder, meta, cells)
    return out
