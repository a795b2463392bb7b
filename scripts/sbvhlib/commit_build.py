"""One variant's sbvh binary as some commit built it, for measuring that commit side by side
with another (scripts/ab_compare.py --a-commit/--b-commit; issue 12's rule that a reshaped
base keeps its 1-thread time within 2% of the commit before it).

The commit's tracked files are exported (`git archive`: nothing of the working tree, so a
dirty checkout cannot leak into it) and configured as the Makefile configures the normal
build, in Release, but with only the one variant and no tests or Embree driver:
BUILD/commits/<sha12>/<compiler>/. A binary already there is reused, since its sources are
the commit's; remove the folder to build it again. Both arms of a comparison are best built
so: the paths a binary embeds (its OpenCL kernels' folder, its libraries' rpath) shift its
read-only data and with it the code's addresses, and code layout alone can move a program's
time (Mytkowicz et al., ASPLOS 2009). Those of build/commits/<sha12>/ have the same length for
every commit; those of build/<compiler>/ or of a scratch folder do not."""
from __future__ import annotations

import os
import shutil
import subprocess
import tarfile
import tempfile
from collections.abc import Callable
from pathlib import Path

from . import paths
from .registry import BASE_VARIANT


class BuildError(Exception):
    pass


def resolve(rev: str) -> str:
    """The full commit SHA that `rev` names in this repository."""
    done = subprocess.run(["git", "-C", str(paths.ROOT), "rev-parse", "--verify", "--quiet", f"{rev}^{{commit}}"],
                          capture_output=True, text=True)
    if done.returncode != 0:
        raise BuildError(f"no commit {rev!r} in {paths.ROOT}")
    return done.stdout.strip()


def folder(sha: str, compiler: str, build: Path | str | None = None) -> Path:
    return Path(build or paths.BUILD) / "commits" / sha[:12] / compiler


def _executables(out: Path, name: str) -> list[Path]:
    return sorted(p for p in out.glob(f"**/{name}") if p.is_file() and os.access(p, os.X_OK)) if out.exists() else []


def binary(rev: str, compiler: str = "clang", variant: str = BASE_VARIANT, build: Path | str | None = None,
           jobs: int = 2, progress: Callable[[str], None] = print) -> Path:
    """The sbvh-<variant> binary of commit `rev` built with `compiler`, building it first where
    it is not there yet."""
    if compiler not in paths.CXX:
        raise BuildError(f"unknown compiler {compiler!r} (one of {', '.join(paths.CXX)})")
    sha = resolve(rev)
    out = folder(sha, compiler, build)
    name = f"sbvh-{variant}"
    found = _executables(out, name)
    if found:
        return found[0]
    src = out.parent / "src"
    if not (src / "CMakeLists.txt").exists():
        progress(f"exporting {sha[:12]} to {src}")
        shutil.rmtree(src, ignore_errors=True)
        with tempfile.TemporaryDirectory(prefix="sbvh-export-") as tmp:
            tar = Path(tmp) / "src.tar"
            subprocess.run(["git", "-C", str(paths.ROOT), "archive", "--format=tar", "-o", str(tar), sha], check=True)
            part = Path(tmp) / "src"
            with tarfile.open(tar) as t:
                t.extractall(part, filter="data")
            src.parent.mkdir(parents=True, exist_ok=True)
            shutil.move(str(part), str(src))  # whole or not at all: a half export is never taken for one
    progress(f"building {name} of {sha[:12]} with {compiler} in {out}")
    steps = [["cmake", "-S", str(src), "-B", str(out), "-DCMAKE_BUILD_TYPE=Release",
              f"-DCMAKE_CXX_COMPILER={paths.CXX[compiler]}",
              f"-DSBVH_VARIANTS={variant}", "-DSBVH_BUILD_TESTS=OFF", "-DSBVH_WITH_EMBREE=OFF",
              f"-DSBVH_VARIANT_ROOT={out / 'variants'}"],
             ["cmake", "--build", str(out), "-j", str(jobs), "--target", name]]
    for cmd in steps:
        done = subprocess.run(cmd, capture_output=True, text=True)
        if done.returncode != 0:
            raise BuildError(f"{' '.join(cmd[:2])} for {name} of {sha[:12]} failed ({done.returncode}):\n"
                             f"{(done.stdout + done.stderr)[-2000:]}")
    found = _executables(out, name)
    if not found:
        raise BuildError(f"building {sha[:12]} made no {name} under {out}")
    return found[0]
