#!/usr/bin/env python3
"""The portable bundle (README "Carrying the binaries"): the sbvh binaries of the portable
flavour (`make portable`), the shared libraries they need, the sweep and the real scenes of
its preset, in one folder that runs on a machine where nothing can be installed.

  run.sh                             the sweep (preset manycore); checks Python first
  bin/<compiler>/base/sbvh-<V>       stripped; DT_RPATH $ORIGIN/../../../lib (the Makefile's PORTABLE_CMAKE)
  bin/<compiler>/base/kernels/       the OpenCL kernel (ao.cl and the ao_common.h it includes), where
                                     the renderer looks beside the binary
  lib/                               every library ldd finds except glibc's own
  repo/                              what sweep.py reads: scripts/, patches/, scenes/*.json
  shared/scenes/                     the preset's shared scenes, where repo/ expects ../shared/scenes
  bundle.json                        the commit, the compilers, the libraries, the sizes

Usage: bundle.py --build build --compilers gcc clang --out build/bundle [--preset manycore] [--max-mib 64]
(64 MiB: what a device machine's transfer takes). It reads the preset from sweep.py, so it
needs what the sweep needs (numpy, scipy)."""
from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

from sbvhlib import machine, paths, registry
from sbvhlib import scenes as scenelib
from sbvhlib.presets import PRESETS

# glibc's libraries: every Linux has them, matched to its own loader, so they stay behind.
GLIBC = re.compile(r"^(linux-vdso|ld-linux[-\w.]*|lib(c|m|dl|pthread|rt|resolv|util|mvec))\.so")
REPO_PARTS = ("scripts", "patches", "scenes/manifest.json", "scenes/fetch.json")

RUN_SH = r"""#!/bin/sh
# The many-core sweep from this bundle (made by `make bundle` at commit {commit}{dirty_note}):
# README "Carrying the binaries". Arguments go to scripts/sweep.py (e.g. --list, --budget 300,
# --machine NAME); the results land in $RESULTS (default: results/ beside this script).
set -eu
here=$(cd "$(dirname "$0")" && pwd)
py=${{PYTHON:-python3}}
# The sweep's statistics need numpy and scipy: say what is missing before anything runs.
if ! command -v "$py" >/dev/null 2>&1; then
  echo "run.sh: no $py here: the sweep needs Python 3.8 or later with numpy and scipy (set PYTHON=)" >&2
  exit 2
fi
"$py" -c '
import importlib.util, sys
missing = [m for m in ("numpy", "scipy") if importlib.util.find_spec(m) is None]
old = sys.version_info < (3, 8)
if missing or old:
    sys.exit("run.sh: " + sys.executable + " is Python " + sys.version.split()[0] +
             (" (3.8 or later needed)" if old else "") +
             (" without " + " and ".join(missing) + " (the statistics of each cell)" if missing else "") +
             ": install or carry them (wheels), or set PYTHON= to another interpreter")
' || exit 2
# Each binary must start: its libraries come from lib/ through its rpath, glibc from here.
for exe in "$here"/bin/*/base/sbvh-*; do
  if ! "$exe" --version >/dev/null 2>&1; then
    echo "run.sh: $exe does not start on this machine:" >&2
    "$exe" --version >&2 || true
    exit 2
  fi
done
export SBVH_GIT_COMMIT={commit} SBVH_GIT_DIRTY={dirty} SBVH_GIT_SOURCES={sources}
cd "$here/repo"
exec "$py" scripts/sweep.py --preset {preset} --build "$here/bin" --results "${{RESULTS:-$here/results}}" --no-images "$@"
"""


def run(cmd: list[str | Path]) -> str:
    return subprocess.run([str(c) for c in cmd], check=True, capture_output=True, text=True).stdout


def libraries(exe: Path) -> dict[str, Path]:
    """soname -> file of every library ldd resolves for `exe`, except glibc's."""
    out = {}
    for line in run(["ldd", exe]).splitlines():
        line = line.strip()
        if "not found" in line:
            sys.exit(f"bundle.py: {exe}: {line}")
        m = re.match(r"(\S+) => (\S+) \(", line)
        if m and not GLIBC.match(m.group(1)):
            out[m.group(1)] = Path(m.group(2))
    return out


def folder_bytes(root: Path) -> int:
    return sum(p.stat().st_size for p in root.rglob("*") if p.is_file() and not p.is_symlink())


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    """The command line (the module docstring's usage)."""
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--build", default=str(paths.BUILD), help="holds portable-<compiler>/ (make portable)")
    ap.add_argument("--compilers", nargs="+", default=list(paths.COMPILERS), choices=paths.COMPILERS)
    ap.add_argument("--out", required=True)
    ap.add_argument("--preset", default="manycore", help="the sweep preset run.sh runs (its shared scenes are carried)")
    ap.add_argument("--max-mib", type=float, default=64.0)
    return ap.parse_args(argv)


def clear_out(out: Path) -> None:
    """`out` removed for a fresh bundle, but never a folder that is not a bundle, nor one
    that holds a sweep's results."""
    if out.exists():
        if any(out.iterdir()) and not (out / "bundle.json").is_file():
            sys.exit(f"bundle.py: {out} is not a bundle: not replacing it")
        if (out / "results").exists():
            sys.exit(f"bundle.py: {out}/results holds a sweep's results: move them out first")
        shutil.rmtree(out)


def copy_binaries(build: Path, compilers: list[str], out: Path) -> tuple[dict[str, Path], dict[str, str]]:
    """Each compiler's portable binaries, stripped, into bin/<compiler>/base/ with the OpenCL
    kernel beside them; stops on a binary that is missing or not of the portable flavour.
    Returns the libraries they need (soname -> file) and each compiler's `--version`."""
    libs: dict[str, Path] = {}
    versions = {}
    for c in compilers:
        src = build / f"portable-{c}" / "base"
        dst = out / "bin" / c / "base"
        (dst / "kernels").mkdir(parents=True)
        for kernel_file in sorted((paths.BASE / "render" / "kernels").iterdir()):
            shutil.copy2(kernel_file, dst / "kernels" / kernel_file.name)
        for v in registry.names():
            exe = src / f"sbvh-{v}"
            if not os.access(exe, os.X_OK):
                sys.exit(f"bundle.py: {exe} is missing (run `make portable`)")
            rpath = run(["readelf", "-d", exe])
            if "(RPATH)" not in rpath or "$ORIGIN/../../../lib" not in rpath:
                sys.exit(f"bundle.py: {exe} has no DT_RPATH $ORIGIN/../../../lib: not the portable flavour")
            libs.update(libraries(exe))
            run(["strip", "-o", dst / exe.name, exe])
        versions[c] = run([dst / "sbvh-NoOpenMP", "--version"]).strip()
    return libs, versions


def copy_libraries(libs: dict[str, Path], out: Path) -> None:
    """The binaries' libraries into lib/, each under the name the loader asks for; never
    OpenImageIO, which the portable flavour leaves out."""
    if any(name.startswith("libOpenImageIO") for name in libs):
        sys.exit("bundle.py: the binaries link OpenImageIO: configure with SBVH_WITH_IMAGES=OFF (make portable)")
    (out / "lib").mkdir()
    for name, path in sorted(libs.items()):
        shutil.copy2(path, out / "lib" / name)  # the file itself, under the name the loader asks for


def copy_repo(out: Path) -> None:
    """What sweep.py reads (REPO_PARTS) into repo/."""
    repo = out / "repo"
    for part in REPO_PARTS:
        src = paths.ROOT / part
        if src.is_dir():
            shutil.copytree(src, repo / part, ignore=shutil.ignore_patterns("__pycache__", "*.pyc"))
        elif src.is_file():
            (repo / part).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(src, repo / part)


def copy_scenes(preset: str, out: Path) -> list[str]:
    """The preset's shared scenes into shared/scenes/ (generated ones can be made there:
    scripts/scenes.py); stops where one is absent. Returns the names carried."""
    catalog = scenelib.catalog()
    carried = []
    for name in PRESETS[preset].scenes:
        sc = catalog.get(name)
        if sc is None or sc.source != "shared":
            continue
        if not sc.available:
            sys.exit(f"bundle.py: scene {name} ({sc.path}) is absent: the {preset} preset measures it "
                     f"(make SHARED_SCENES=... points elsewhere)")
        (out / "shared" / "scenes").mkdir(parents=True, exist_ok=True)
        shutil.copy2(sc.path, out / "shared" / "scenes" / sc.path.name)
        carried.append(name)
    return carried


def write_run_sh(out: Path, preset: str, git: dict) -> None:
    """run.sh, with the commit the bundle was made at and the preset it runs."""
    run_sh = out / "run.sh"
    run_sh.write_text(RUN_SH.format(commit=git["commit"] or "unknown", dirty="1" if git["dirty"] else "0",
                                    sources=git.get("sources") or "",
                                    dirty_note=", with uncommitted changes" if git["dirty"] else "",
                                    preset=preset), encoding="utf-8")
    run_sh.chmod(0o755)


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    out = Path(args.out)
    clear_out(out)
    libs, versions = copy_binaries(Path(args.build), args.compilers, out)
    copy_libraries(libs, out)
    copy_repo(out)
    carried = copy_scenes(args.preset, out)
    git = machine.git_info()
    write_run_sh(out, args.preset, git)

    sizes = {part: folder_bytes(out / part) for part in ("bin", "lib", "repo", "shared") if (out / part).exists()}
    meta = {"git": git, "preset": args.preset, "compilers": versions, "libraries": sorted(libs),
            "scenes": carried, "bytes": sizes}
    (out / "bundle.json").write_text(json.dumps(meta, indent=1) + "\n", encoding="utf-8")
    total = folder_bytes(out)
    mib = total / 2**20
    print(f"bundle {out}: {mib:.1f} MiB ({', '.join(f'{k} {v / 2**20:.1f}' for k, v in sizes.items())}); "
          f"libraries {', '.join(sorted(libs))}; scenes {', '.join(carried) or 'none'}")
    if mib > args.max_mib:
        sys.exit(f"bundle.py: {mib:.1f} MiB is over the {args.max_mib:g} MiB limit")
    return 0

if __name__ == "__main__":
    sys.exit(main())
