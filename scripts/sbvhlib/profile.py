"""Where the serial builder's time and instructions go, phase by phase (issue 40, `make profile`):
key computation, sorts, the object sweep, spatial binning and clipping, partitioning and
unsplitting, the recursion's own decisions, and setup, allocation and output.

The builder is compiled once more for this, with debug information (`-O3 -g`, which leaves the
code as it is: the profile checks that its build executes exactly as many instructions as the
timed binary's) and linked at a fixed address (-no-pie), so that every instruction address can
be turned into its chain of inlined functions and source lines by addr2line. An address is put
in the phase of the innermost frame of that chain that lies in base/sbvh/ (PHASE_RULES), so
code inlined from core/ or the standard library counts where it was called from.

Two measures, each over the whole of sbvh::build and nothing else of the process where it can
be told apart:
  instructions  callgrind, collecting only inside sbvh::build (--toggle-collect); a call from
                the builder into another library (memmove, malloc) counts, inclusively, at its
                call site. Exact, and the same for the same command whatever the load.
  time          perf's cpu-clock samples (this VM has no hardware counters) over a process of
                `--warmup W --reps R` builds: the builder's own samples by phase; samples in
                the C library and the kernel (page faults of first touch) cannot be split
                between the build and the scene's load, and stay rows of their own. A phase's
                share carries the sampling error of its count (binomial)."""
from __future__ import annotations

import collections
import os
import re
import shutil
import subprocess
import tempfile
from dataclasses import dataclass
from pathlib import Path

from scipy.stats import binomtest

from . import callgrind, paths, runner

# Phases in the order of a node's work; key -> what the table calls it.
PHASES: dict[str, str] = {
    "keys": "key computation (centroid sort keys)",
    "sort": "sorts (radix and comparison)",
    "object_sweep": "object split sweep (gather, suffix areas, SAH scan)",
    "spatial": "spatial binning and clipping",
    "partition": "partitioning and unsplitting",
    "recursion": "node decisions, leaves, node allocation",
    "setup": "setup, allocation and output (pool, compaction)",
    "builder_other": "other builder code",
}
# Rows beside the phases: time that cannot be given to one.
OTHER_ROWS: dict[str, str] = {
    "outside_build": "outside the build (scene load, report, hashes)",
    "c_library": "C library (memmove, malloc; build and load)",
    "kernel": "kernel (page faults of first touch; build and load)",
    "other_libraries": "other libraries (tinygltf, libstdc++)",
}

# (source file in base/sbvh, function name pattern, phase). The function is addr2line's name of
# an inlined frame or symbol, cut before its arguments (_plain_name: a lambda counts as the
# function it is in). find_object_split is split at its call of sort_keys
# (FIND_OBJECT_SPLIT_SORT_CALL): the key loop before it, the sweep after.
PHASE_RULES: list[tuple[str, str, str]] = [
    ("object_split.cpp", r"(order_key)$", "keys"),
    ("object_split.cpp", r"(radix_sort|radix_sort_bytes|sort_keys|digit)$", "sort"),
    ("object_split.cpp", r"(imbalance|better)$", "object_sweep"),
    ("object_split.cpp", r"find_object_split$", "find_object_split"),
    ("spatial_split.cpp", r".", "spatial"),
    ("reference.cpp", r"(chop_reference|chop_along(<\d>)?|slabs_holding)$", "spatial"),
    ("reference.cpp", r"(split_reference|grow_by_edge_point)$", "partition"),
    ("builder.cpp", r"(object_partition|spatial_partition|place_children)$", "partition"),
    ("builder.cpp", r"(Builder::build|make_leaf|may_become_leaf|allocate_nodes)$", "recursion"),
    ("builder.cpp", r"(Builder::Builder|Builder::run|capacity_for|sbvh::build|Builder::~Builder)$", "setup"),
]
FIND_OBJECT_SPLIT_SORT_CALL = re.compile(r"=\s*sort_keys\(")
# Code the builder calls out of line from no base/sbvh frame: std::sort's pieces on its sort
# keys; the tree's arrays assigned at the end (std::vector<sbvh::Node>) and the scratch sized.
OUT_OF_LINE_SORT = re.compile(r"^(void )?std::.*(sort|heap|insertion|introsort|move_median).*SortKey")
OUT_OF_LINE_SETUP = re.compile(r"^(void )?(std::vector<sbvh::(Node|Reference)|sbvh::AxisScratch::resize)")


@dataclass(frozen=True)
class Frame:
    function: str
    file: str
    line: int


def _plain_name(function: str) -> str:
    """addr2line's demangled name cut before its argument list (so a lambda's name is its
    enclosing function's), template arguments kept:
    'sbvh::(anonymous namespace)::Builder::build(sbvh::NodeTask)' -> 'sbvh::Builder::build'."""
    name = function.replace("(anonymous namespace)::", "")
    depth = 0
    for i, ch in enumerate(name):
        if ch == "<":
            depth += 1
        elif ch == ">":
            depth -= 1
        elif ch == "(" and depth == 0 and i > 0:
            return name[:i]
    return name


def in_builder_source(file: str) -> bool:
    """A file of base/sbvh (or a variant's patched copy of it): its folder is named sbvh."""
    return Path(file).parent.name == "sbvh"


def phase_of(frames: list[Frame], sort_call_line: int | None) -> str:
    """The phase of one instruction, from its inline chain (innermost first): the first frame in
    base/sbvh that a rule names ("builder_other" where a base/sbvh frame is there but no rule
    names one); an out-of-line std::sort piece on sort keys is a sort. "unattributed": no frame
    of base/sbvh at all (code outside the builder, or without debug information)."""
    seen_builder = False
    for f in frames:
        if not in_builder_source(f.file):
            continue
        seen_builder = True
        base = os.path.basename(f.file)
        name = _plain_name(f.function)
        for file, pattern, phase in PHASE_RULES:
            if base == file and re.search(pattern, name):
                if phase == "find_object_split":
                    if sort_call_line is None:
                        return "object_sweep"
                    if f.line < sort_call_line:
                        return "keys"
                    return "sort" if f.line == sort_call_line else "object_sweep"
                return phase
    if frames and OUT_OF_LINE_SORT.search(frames[-1].function):
        return "sort"
    if frames and OUT_OF_LINE_SETUP.search(frames[-1].function):
        return "setup"
    # A builder function's instructions that the line table gives no source line (prologues,
    # epilogues): by the function's name; find_object_split's go to its sweep, most of its lines.
    if frames and not seen_builder:
        name = _plain_name(frames[-1].function)
        for _file, pattern, phase in PHASE_RULES:
            if name.startswith("sbvh::") and re.search(pattern, name):
                return "object_sweep" if phase == "find_object_split" else phase
    return "builder_other" if seen_builder else "unattributed"


def sort_call_line(source: Path) -> int | None:
    """The line of find_object_split's sort_keys call in object_split.cpp."""
    for n, line in enumerate(source.read_text().splitlines(), 1):
        if FIND_OBJECT_SPLIT_SORT_CALL.search(line):
            return n
    return None


def symbolize(exe: Path, addresses: list[int]) -> dict[int, list[Frame]]:
    """Every address's inline chain, innermost first (addr2line -i), in one addr2line run."""
    if not addresses:
        return {}
    text = "\n".join(f"{a:#x}" for a in addresses) + "\n"
    done = subprocess.run(["addr2line", "-e", str(exe), "-a", "-f", "-i", "-C"], input=text,
                          capture_output=True, text=True, check=True)
    out: dict[int, list[Frame]] = {}
    current: list[Frame] | None = None
    lines = done.stdout.splitlines()
    i = 0
    while i < len(lines):
        line = lines[i]
        if re.fullmatch(r"0x[0-9a-f]+", line):
            current = out.setdefault(int(line, 16), [])
            i += 1
            continue
        function = line
        where = lines[i + 1] if i + 1 < len(lines) else "??:0"
        i += 2
        file, _, number = where.rpartition(":")
        m = re.match(r"\d+", number)
        if current is not None and function != "??":
            current.append(Frame(function, file, int(m.group()) if m else 0))
    return out


def builder_phases(exe: Path, by_address: collections.Counter) -> tuple[dict[str, float], collections.Counter]:
    """A count per address of the builder's binary, summed by phase (PHASES, and
    "unattributed"); beside it, the count of what no rule names (builder_other, unattributed)
    by function, so that the rules can be seen to leave little out."""
    chains = symbolize(exe, sorted(by_address))
    source = next((Path(f.file) for fr in chains.values() for f in fr
                   if in_builder_source(f.file) and f.file.endswith("object_split.cpp")), None)
    call = sort_call_line(source) if source and source.is_file() else None
    phases = {k: 0.0 for k in PHASES}
    phases["unattributed"] = 0.0
    left: collections.Counter = collections.Counter()
    for addr, n in by_address.items():
        frames = chains.get(addr, [])
        p = phase_of(frames, call)
        phases[p] += n
        if p in ("builder_other", "unattributed"):
            left[_plain_name(frames[-1].function) if frames else f"{addr:#x}"] += n
    return phases, left


# --- the profile build -------------------------------------------------------------------------

def profile_build(build: Path, compiler: str, jobs: int) -> Path:
    """build/profile-<compiler>: the base (NoOpenMP) with -O3 -g, linked -no-pie; its binary. DWARF 4:
    valgrind 3.19 cannot read clang 14's default DWARF 5."""
    out = build / f"profile-{compiler}"
    if not (out / "CMakeCache.txt").exists():
        cfg = ["cmake", "-S", str(paths.ROOT), "-B", str(out), "-DCMAKE_BUILD_TYPE=Release",
               f"-DCMAKE_CXX_COMPILER={paths.CXX[compiler]}", "-DCMAKE_CXX_FLAGS=-g -gdwarf-4",
               "-DCMAKE_EXE_LINKER_FLAGS=-no-pie", "-DSBVH_VARIANTS=NoOpenMP", "-DSBVH_BUILD_TESTS=OFF",
               "-DSBVH_WITH_EMBREE=OFF", "-DSBVH_WITH_IMAGES=OFF",
               f"-DSBVH_VARIANT_ROOT={(build / 'variants').resolve()}"]
        _check(runner.run(cfg), "cmake (profile build)")
    _check(runner.run(["cmake", "--build", str(out), "-j", str(jobs), "--target", "sbvh-NoOpenMP"]),
           f"building {out}")
    return out / "base" / "sbvh-NoOpenMP"


def _check(done: runner.Finished, what: str) -> None:
    if done.returncode != 0:
        raise RuntimeError(f"{what} failed ({done.returncode}): {done.output.strip()[-2000:]}")


# --- instructions: callgrind -------------------------------------------------------------------

BUILD_FUNCTION = "sbvh::build(std::vector*"   # --toggle-collect: sbvh::build(triangles, params, stats)


def callgrind_command(exe: Path, scene: Path, out: Path) -> list[str]:
    return ["valgrind", "--tool=callgrind", f"--callgrind-out-file={out}", f"--toggle-collect={BUILD_FUNCTION}",
            "--dump-instr=yes", "--dump-line=no", "--compress-pos=no", "--compress-strings=no",
            str(exe), "build", str(scene), "--warmup", "0", "--reps", "1", "--quiet"]


def count_instructions(exe: Path, scene: Path, timeout: float | None = None) -> callgrind.AddressCosts:
    return instruction_cells([(exe, scene)], timeout)[0]


# --- time: perf samples ------------------------------------------------------------------------

PERF_HZ = 1999


def perf_usable() -> str | None:
    """Why perf cannot sample here, or None."""
    if shutil.which("perf") is None:
        return "perf is not installed (Debian: linux-perf)"
    with tempfile.TemporaryDirectory(prefix="sbvh-perf-") as tmp:
        done = runner.run(["perf", "record", "-e", "cpu-clock", "-o", str(Path(tmp) / "p.data"), "--", "true"],
                          timeout=60)
        if done.returncode != 0:
            return f"perf record fails here: {done.output.strip()[-300:]}"
    return None


@dataclass
class Samples:
    hz: int
    builds: int
    own: collections.Counter        # the builder binary's samples, by address
    by_dso: collections.Counter     # every other object's samples


def sample_time(exe: Path, scene: Path, warmup: int, reps: int, timeout: float | None = None) -> Samples:
    with tempfile.TemporaryDirectory(prefix="sbvh-perf-") as tmp:
        data = Path(tmp) / "perf.data"
        done = runner.run(["perf", "record", "-e", "cpu-clock", "-F", str(PERF_HZ), "-o", str(data), "--",
                           str(exe), "build", str(scene), "--warmup", str(warmup), "--reps", str(reps), "--quiet"],
                          timeout=timeout, env=dict(os.environ, OMP_NUM_THREADS="1"))
        _check(done, f"perf record of {exe} on {scene}")
        script = subprocess.run(["perf", "script", "-i", str(data), "-F", "ip,dso"], capture_output=True,
                                text=True, check=True)
    own: collections.Counter = collections.Counter()
    by_dso: collections.Counter = collections.Counter()
    exe_names = {str(exe), os.path.realpath(exe)}
    for line in script.stdout.splitlines():
        m = re.match(r"\s*([0-9a-f]+)\s+\((.*)\)\s*$", line)
        if not m:
            continue
        ip, dso = int(m.group(1), 16), m.group(2)
        if dso in exe_names:
            own[ip] += 1
        else:
            by_dso[dso] += 1
    return Samples(PERF_HZ, warmup + reps, own, by_dso)


def dso_row(dso: str) -> str:
    name = os.path.basename(dso)
    if "kernel" in dso or name.startswith("[") or name.endswith(".ko"):
        return "kernel"
    if name.startswith(("libc.so", "libc-", "libm.so", "ld-linux")):
        return "c_library"
    return "other_libraries"


# --- the profile of one scene with one compiler ------------------------------------------------

def binomial_interval(k: float, n: float) -> tuple[float, float]:
    """Wilson's 95% interval of a share k / n (scipy's)."""
    if n <= 0:
        return (0.0, 0.0)
    ci = binomtest(int(round(k)), int(round(n))).proportion_ci(0.95, method="wilson")
    return (float(ci.low), float(ci.high))


def instruction_profile(exe: Path, counted: callgrind.AddressCosts) -> dict:
    """Instructions by phase. Everything callgrind counted is inside sbvh::build, so code of
    no base/sbvh frame (core/ or util/ called out of line) is "other builder code" here."""
    phases, left = builder_phases(exe, counted.own + counted.calls_out)
    phases["builder_other"] += phases.pop("unattributed")
    return {"total": counted.total, "by_phase": phases,
            "assigned": sum(phases.values()),  # equals total: every count is the binary's or a call of it
            "calls_out": sum(counted.calls_out.values()),
            "calls_out_top": [[o, f, n] for (o, f), n in counted.calls_out_by_callee.most_common(8)],
            "other_builder_code_top": [[f, n] for f, n in left.most_common(8)]}


def time_profile(exe: Path, sampled: Samples) -> dict:
    """Samples by phase, and the rows no phase can hold: the binary's code outside base/sbvh
    (the load, the report, the hashes), the C library, the kernel, other libraries."""
    phases, left = builder_phases(exe, sampled.own)
    rows = dict(phases)
    rows["outside_build"] = rows.pop("unattributed")
    for k in OTHER_ROWS:
        rows.setdefault(k, 0.0)
    for dso, n in sampled.by_dso.items():
        rows[dso_row(dso)] += n
    total = sum(rows.values())
    return {"hz": sampled.hz, "builds": sampled.builds, "samples": total,
            "by_row": rows,
            "ms_per_build": {k: 1000.0 * n / sampled.hz / sampled.builds for k, n in rows.items()},
            "share_ci95": {k: list(binomial_interval(n, total)) for k, n in rows.items()},
            "not_in_a_phase_top": [[f, n] for f, n in left.most_common(8)],
            "by_dso_top": [[os.path.basename(d), n] for d, n in sampled.by_dso.most_common(8)]}


# --- a profile run: cells of (scene, compiler), each kept in its own file ------------------------

SCHEMA = 1


def cell_file(folder: Path, scene: str, compiler: str) -> Path:
    return folder / f"{scene}-{compiler}.json"


def same_code_check(profile_exe: Path, timed_exe: Path, scene: Path, timeout: float | None) -> dict:
    """Whether the profile binary (-g, -no-pie) executes the timed binary's instructions: the
    two builds' callgrind counts on a small scene, which any change of code would move. The
    dynamic linker's lazy binding is left out: it depends on the link (a few instructions of
    symbol lookup), not on the builder's code."""
    def count(exe: Path) -> tuple[int, int]:
        c = count_instructions(exe, scene, timeout)
        linker = sum(n for (obj, _fn), n in c.calls_out_by_callee.items() if obj.startswith("ld-linux"))
        return c.total, c.total - linker
    (a_all, a), (b_all, b) = count(profile_exe), count(timed_exe)
    return {"scene": paths.relative_to_root(scene), "profile_binary": a, "timed_binary": b, "difference": a - b,
            "equal": a == b, "with_dynamic_linker": [a_all, b_all]}


def instruction_cells(cells: list[tuple], timeout: float | None) -> list[callgrind.AddressCosts]:
    """callgrind over each (exe, scene) pair, two at a time (valgrind runs on one core each and
    counts do not depend on the load)."""
    out: list[callgrind.AddressCosts] = []
    for i in range(0, len(cells), 2):
        pair = cells[i:i + 2]
        with tempfile.TemporaryDirectory(prefix="sbvh-profile-") as tmp:
            files = [Path(tmp) / f"{k}.cg" for k in range(len(pair))]
            done = runner.run_together([callgrind_command(exe, scene, f) for (exe, scene), f in zip(pair, files)],
                                       timeout=timeout, env=dict(os.environ, OMP_NUM_THREADS="1"))
            for ((exe, scene), f), d in zip(zip(pair, files), done):
                _check(d, f"callgrind of {exe} on {scene}")
                out.append(callgrind.address_costs(f, exe))
    return out


# --- the table (docs/profile.md) ---------------------------------------------------------------

def _pct(x: float, total: float) -> str:
    return f"{100.0 * x / total:.1f}" if total else "-"


def table(cells: list[dict]) -> str:
    """One table per scene: each phase's instructions and time, per compiler."""
    lines: list[str] = []
    scenes = sorted({c["scene"] for c in cells}, key=lambda s: [c["scene"] for c in cells].index(s))
    for scene in scenes:
        row = sorted((c for c in cells if c["scene"] == scene), key=lambda c: paths.COMPILERS.index(c["compiler"]))
        tri = row[0].get("triangles")
        lines += [f"### {scene} ({tri:,} triangles)" if tri else f"### {scene}", ""]
        head = ["phase"]
        for c in row:
            head += [f"{c['compiler']}: G instr.", "%", f"{c['compiler']}: ms/build (cpu-clock)", "% [95% CI]"]
        lines += ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
        keys = list(PHASES) + list(OTHER_ROWS)
        for k in keys:
            cols = [PHASES.get(k) or OTHER_ROWS[k]]
            for c in row:
                ins = c["instructions"]
                n = ins["by_phase"].get(k)
                cols += [f"{n / 1e9:.3f}" if n is not None else "", _pct(n, ins["total"]) if n is not None else ""]
                t = c.get("time") or {}
                if "by_row" in t and k in t["by_row"]:
                    lo, hi = t["share_ci95"][k]
                    cols += [f"{t['ms_per_build'][k]:.0f}",
                             f"{_pct(t['by_row'][k], t['samples'])} [{100 * lo:.1f}, {100 * hi:.1f}]"]
                else:
                    cols += ["", ""]
            lines.append("| " + " | ".join(cols) + " |")
        tot = ["total"]
        for c in row:
            ins, t = c["instructions"], c.get("time") or {}
            tot += [f"{ins['total'] / 1e9:.3f}", "100",
                    f"{sum(t['ms_per_build'].values()):.0f}" if "ms_per_build" in t else "", "100" if t else ""]
        lines += ["| " + " | ".join(tot) + " |", ""]
        for c in row:
            t = c.get("time") or {}
            same = c.get("same_code") or {}
            note = (f"- {c['compiler']}: {t.get('samples', 0):,.0f} samples at {t.get('hz')} Hz over "
                    f"{t.get('builds')} builds (a warm-up included) in one process"
                    if "samples" in t else f"- {c['compiler']}: no time profile ({t.get('skipped', 'not run')})")
            if same:
                d = same["profile_binary"] - same["timed_binary"]
                note += (f"; on {same['scene']} the profile binary executes {same['profile_binary']:,} instructions "
                         f"in sbvh::build, the timed binary {same['timed_binary']:,} ({d:+,}; the dynamic linker's "
                         "lazy binding left out)")
            lines.append(note + ".")
        if len(row) == 2:
            a, b = (c["instructions"]["total"] for c in row)
            lines.append(f"- {row[0]['compiler']} executes {a / b:.3f}x {row[1]['compiler']}'s instructions.")
        lines.append("")
    return "\n".join(lines)
