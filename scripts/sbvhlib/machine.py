"""What machine a result came from: CPU, cores, memory, OS, compilers, git commit.

machine_name() is the folder under results/: `--machine`/$SBVH_MACHINE when given, else a
slug of the CPU model and the number of CPUs this process may run on (`amd-epyc-2c`,
`intel-xeon-w7-3465x-56c`), so result sets of different machines sit side by side."""
from __future__ import annotations

import datetime
import functools
import hashlib
import os
import platform
import re
import shutil
import subprocess
from collections.abc import Sequence
from pathlib import Path

from .files import slug
from .paths import CXX, ROOT, embree_binary, sbvh_binary


def command_output(cmd: Sequence[str], cwd: str | Path | None = None, timeout: float = 10) -> str | None:
    """A command's stripped standard output, or None where it cannot run, fails or times out."""
    try:
        p = subprocess.run(cmd, cwd=cwd, capture_output=True, text=True, timeout=timeout)
    except (OSError, subprocess.SubprocessError):
        return None
    return p.stdout.strip() if p.returncode == 0 else None


def cpu_count() -> int:
    """CPUs this process may use (what `nproc` prints; respects affinity and cpusets)."""
    try:
        return len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        return os.cpu_count() or 1


def cpu_model() -> str:
    try:
        with open("/proc/cpuinfo", encoding="utf-8", errors="replace") as f:
            for line in f:
                if line.lower().startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    out = command_output(["sysctl", "-n", "machdep.cpu.brand_string"])
    return out or platform.processor() or platform.machine() or "unknown-cpu"


def cpu_topology() -> dict:
    """physical cores, sockets and threads per core from lscpu where it exists."""
    info = {}
    out = command_output(["lscpu"])
    if out:
        for line in out.splitlines():
            if ":" not in line:
                continue
            k, v = (x.strip() for x in line.split(":", 1))
            info[k] = v
    def num(key):
        try:
            return int(info[key])
        except (KeyError, ValueError):
            return None
    sockets, cores, tpc = num("Socket(s)"), num("Core(s) per socket"), num("Thread(s) per core")
    return {
        "sockets": sockets,
        "physical_cores": sockets * cores if sockets and cores else None,
        "threads_per_core": tpc,
        "logical_cpus": os.cpu_count(),
        "usable_cpus": cpu_count(),
        "numa_nodes": num("NUMA node(s)"),
        "l3_cache": info.get("L3 cache"),
        "hypervisor": info.get("Hypervisor vendor"),
        "max_mhz": info.get("CPU max MHz"),
    }


def memory_bytes() -> int | None:
    try:
        with open("/proc/meminfo", encoding="utf-8") as f:
            for line in f:
                if line.startswith("MemTotal:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:
        return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (ValueError, OSError, AttributeError):
        return None


def os_description() -> dict[str, str]:
    pretty = None
    try:
        with open("/etc/os-release", encoding="utf-8") as f:
            for line in f:
                if line.startswith("PRETTY_NAME="):
                    pretty = line.split("=", 1)[1].strip().strip('"')
    except OSError:
        pass
    return {"name": pretty or platform.platform(), "kernel": platform.release(), "arch": platform.machine()}


def cpu_slug(model: str) -> str:
    m = re.sub(r"\((r|tm)\)", " ", model, flags=re.I)
    m = re.sub(r"@.*$", " ", m)
    m = re.sub(r"\b(cpu|processor|with radeon.*|\d+-core)\b", " ", m, flags=re.I)
    return slug(m)[:40].strip("-")


def machine_name(explicit: str | None = None) -> str:
    name = explicit or os.environ.get("SBVH_MACHINE")
    if name:
        return slug(name)
    return f"{cpu_slug(cpu_model())}-{cpu_count()}c"


def git_info(root: str | Path = ROOT) -> dict:
    """The commit, whether the tree has uncommitted changes, and `sources`: sources_id(), the
    name of the builder's sources as they are (None where git cannot tell)."""
    # A copy without its repository (the portable bundle's run.sh) names the commit it came from.
    if os.environ.get("SBVH_GIT_COMMIT"):
        return {"commit": os.environ["SBVH_GIT_COMMIT"], "dirty": os.environ.get("SBVH_GIT_DIRTY") == "1",
                "branch": None, "sources": os.environ.get("SBVH_GIT_SOURCES") or None}
    commit = command_output(_GIT + ["rev-parse", "HEAD"], cwd=root)
    return {"commit": commit, "dirty": tree_dirty(root),
            "branch": command_output(_GIT + ["rev-parse", "--abbrev-ref", "HEAD"], cwd=root),
            "sources": sources_id(root)}


# --no-optional-locks: reading the state must not even refresh the index.
_GIT = ["git", "--no-optional-locks"]


def tree_dirty(root: str | Path = ROOT, untracked: bool = False) -> bool | None:
    """Whether the tree has uncommitted changes; None where git cannot tell. Every result
    records it without untracked files (untracked=False); when_steady.py, which commits
    results/ after a run, counts them too."""
    status = command_output(_GIT + ["status", "--porcelain", f"--untracked-files={'all' if untracked else 'no'}"],
                            cwd=root)
    return bool(status) if status is not None else None


# What a build's instructions and times depend on: the builder, its patches, the OpenMP glue
# and the compiler flags; and tools/, the Embree row's driver, whose cells the sweep times
# beside the variants' (a change there restarts every cell: rare, and never a mixed cell).
BUILDER_SOURCES = ("base", "patches", "omp", "tools", "CMakeLists.txt")


@functools.lru_cache(maxsize=None)
def same_sources(commit_a: str | None, commit_b: str | None, paths: tuple[str, ...] = BUILDER_SOURCES,
                 root: str | Path = ROOT) -> bool | None:
    """True when `paths` are the same at both commits, False when they differ, None when git
    cannot tell (a commit it does not have, or no repository)."""
    if not commit_a or not commit_b:
        return None
    if commit_a == commit_b:
        return True
    out = command_output(["git", "--no-optional-locks", "diff", "--name-only", commit_a, commit_b, "--", *paths],
                         cwd=root)
    return None if out is None else out == ""


def same_builder(git_a: dict | None, git_b: dict | None) -> bool | None:
    """Whether two results (their git_info() records) were measured from the same builder
    sources: by their `sources` where both name them; where one names them and the other only
    a clean commit, by that commit's sources_id_at() (so a tree dirty outside the builder, an
    uncommitted result file, is still told apart from an older builder); else by git from
    their commits where both trees were clean. None where nothing can tell."""
    git_a, git_b = git_a or {}, git_b or {}
    if git_a.get("sources") and git_b.get("sources"):
        return git_a["sources"] == git_b["sources"]
    for named, clean in ((git_a, git_b), (git_b, git_a)):
        if named.get("sources") and clean.get("commit") and clean.get("dirty") is False:
            at = sources_id_at(clean["commit"])
            if at is not None:
                return named["sources"] == at
    if git_a.get("dirty") or git_b.get("dirty"):
        return None
    return same_sources(git_a.get("commit"), git_b.get("commit"))


@functools.lru_cache(maxsize=None)
def sources_id_at(commit: str, root: str | Path = ROOT, paths: tuple[str, ...] = BUILDER_SOURCES) -> str | None:
    """sources_id() of a commit's files as git stores them: what a clean tree at that commit
    hashed to, unless files git did not track lay under `paths` then. None where git cannot
    tell (a commit it does not have, or no repository)."""
    listed = command_output(["git", "--no-optional-locks", "ls-tree", "-r", "-z", commit, "--", *paths], cwd=root)
    if listed is None:
        return None
    blobs = {}  # path -> blob id; submodules (commit entries) have no file to hash
    for entry in filter(None, listed.split("\0")):
        meta, name = entry.split("\t", 1)
        _, kind, oid = meta.split()
        if kind == "blob":
            blobs[name] = oid
    try:
        p = subprocess.run(["git", "--no-optional-locks", "cat-file", "--batch"], cwd=root, capture_output=True,
                           input="".join(f"{blobs[n]}\n" for n in sorted(blobs)).encode(), timeout=60)
    except (OSError, subprocess.SubprocessError):
        return None
    if p.returncode != 0:
        return None
    out, at, files = p.stdout, 0, []
    for name in sorted(blobs):  # each answer: "<oid> blob <size>\n<data>\n"
        eol = out.index(b"\n", at)
        size = int(out[at:eol].split()[2])
        files.append((name, out[eol + 1:eol + 1 + size]))
        at = eol + 1 + size + 1
    return _files_id(files)


def _files_id(files):
    """The name sources_id() and sources_id_at() give (path, content) pairs, in path order."""
    h = hashlib.sha1()
    for name, data in files:
        h.update(f"{name}\0{len(data)}\0".encode() + data)
    return h.hexdigest()[:16]


def sources_id(root: str | Path = ROOT, paths: tuple[str, ...] = BUILDER_SOURCES) -> str | None:
    """A name for the builder's sources as they are in the working tree: a hash of the path and
    content of every file git tracks or would track under `paths`, uncommitted changes and
    new files included. The same files give the same name, whatever the commit. None where
    git cannot tell."""
    listed = command_output(["git", "--no-optional-locks", "ls-files", "--cached", "--others", "--exclude-standard",
                             "-z", "--", *paths], cwd=root)
    if listed is None:
        return None
    files = []
    for name in sorted(set(filter(None, listed.split("\0")))):
        path = os.path.join(root, name)
        if not os.path.isfile(path):  # deleted in the working tree
            continue
        with open(path, "rb") as f:
            files.append((name, f.read()))
    return _files_id(files)


def compiler_versions(build_dir: str | Path, compilers: Sequence[str]) -> dict[str, dict]:
    """For each compiler: the sbvh binary's own --version line (variant, compiler, runtime)
    and the first line of `CXX --version` for the compiler CMake was configured with. A build
    folder without a CMake cache (a portable bundle) was built elsewhere: this machine's
    compilers say nothing about it, and the --version line names the one that built it."""
    out = {}
    for c in compilers:
        entry = {}
        exe = str(sbvh_binary(build_dir, c, "NoOpenMP"))
        if os.access(exe, os.X_OK):
            entry["sbvh_version"] = command_output([exe, "--version"])
        embree = str(embree_binary(build_dir, c))
        if os.access(embree, os.X_OK):  # the Embree row's driver, where it is built
            entry["embree_version"] = command_output([embree, "--version"])
        cxx = None
        cache = os.path.join(build_dir, c, "CMakeCache.txt")
        try:
            with open(cache, encoding="utf-8", errors="replace") as f:
                for line in f:
                    if line.startswith("CMAKE_CXX_COMPILER:"):
                        cxx = line.split("=", 1)[1].strip()
        except OSError:
            out[c] = entry
            continue
        cxx = cxx or CXX.get(c, c)
        entry["cxx"] = cxx
        if shutil.which(cxx):
            v = command_output([cxx, "--version"])
            entry["cxx_version"] = v.splitlines()[0] if v else None
        out[c] = entry
    return out


def load_average() -> float | None:
    try:
        return os.getloadavg()[0]
    except (OSError, AttributeError):
        return None


def opencl_devices() -> list[str] | None:
    out = command_output(["clinfo", "-l"])
    return out.splitlines() if out else None


def collect(build_dir: str | Path = "build", compilers: Sequence[str] = ("gcc", "clang"),
            name: str | None = None) -> dict:
    model = cpu_model()
    return {
        "name": machine_name(name),
        "hostname": platform.node(),
        "cpu_model": model,
        "cpu": cpu_topology(),
        "memory_bytes": memory_bytes(),
        "os": os_description(),
        "python": platform.python_version(),
        "compilers": compiler_versions(build_dir, compilers),
        "opencl_devices": opencl_devices(),
        "git": git_info(),
        "collected": datetime.datetime.now().astimezone().isoformat(timespec="seconds"),
    }
