"""The portable flavour (README "Carrying the binaries"), on the two variants `make
portable-check` builds: no OpenImageIO among its libraries, a DT_RPATH to the bundle's lib/,
the same trees as the normal build, renders timed without an image file, image files and a
missing OpenCL platform as clear errors. And, when `make bundle` has made one, the bundle:
every library its binaries load comes from its lib/, it fits 64 MiB, and run.sh lists the
sweep's cells or says what Python lacks."""
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from conftest import real_binary
from sbvhlib import paths, registry
from sbvhlib import scenes as scenelib

PORTABLE = Path(os.environ.get("SBVH_PORTABLE_BUILD", paths.BUILD / "portable-check"))
BUNDLE = Path(os.environ.get("SBVH_BUNDLE", paths.BUILD / "bundle"))
RPATH = "$ORIGIN/../../../lib"


def portable(variant):
    exe = PORTABLE / "base" / f"sbvh-{variant}"
    if not os.access(exe, os.X_OK):
        pytest.skip(f"{exe} is absent: `make portable-check` builds it (make test does)")
    return exe


def small_scene():
    sc = scenelib.catalog().get("interior-10k")
    if sc is None or not sc.available:
        pytest.skip("interior-10k is not generated (make scenes)")
    return sc.path


def run(cmd, **kw):
    return subprocess.run([str(c) for c in cmd], capture_output=True, text=True, timeout=120, **kw)


def build_report(exe, scene, tmp_path, threads=1):
    out = tmp_path / f"{exe.parent.parent.name}-{exe.name}-t{threads}.json"
    p = run([exe, "build", scene, "--threads", threads, "--json", out])
    assert p.returncode == 0, p.stderr
    return json.loads(out.read_text())


@pytest.mark.parametrize("variant", ["NoOpenMP", "TaskingOnly"])
def test_links_no_openimageio_and_finds_the_bundle_lib_first(variant):
    exe = portable(variant)
    ldd = run(["ldd", exe]).stdout
    assert "not found" not in ldd, ldd
    assert "libOpenImageIO" not in ldd, f"the portable flavour links OpenImageIO:\n{ldd}"
    assert "libOpenCL.so.1" in ldd, "the portable flavour keeps OpenCL (its loader is carried)"
    dynamic = run(["readelf", "-d", exe]).stdout
    assert f"(RPATH)              Library rpath: [{RPATH}]" in dynamic, dynamic
    assert "(RUNPATH)" not in dynamic, "RUNPATH would not serve the libraries' own dependencies"


def test_builds_the_same_trees_as_the_normal_build(tmp_path):
    base, tasking = portable("NoOpenMP"), portable("TaskingOnly")
    normal = real_binary("clang", "NoOpenMP")
    if normal is None:
        pytest.skip("the normal clang build is absent (make build)")
    scene = small_scene()
    want = build_report(normal, scene, tmp_path)
    got = build_report(base, scene, tmp_path)
    for key in ("tree_hash", "tree_order_hash", "sah", "nodes", "references"):
        assert got[key] == want[key], f"portable NoOpenMP {key} {got[key]} != normal {want[key]}"
    par = build_report(tasking, scene, tmp_path, threads=2)
    assert par["tree_hash"] == want["tree_hash"] and par["threads"] == 2


def test_renders_are_timed_without_an_image_and_image_files_are_refused(tmp_path):
    exe, scene = portable("NoOpenMP"), small_scene()
    small = ["--size", "16x12", "--spp", "2", "--reps", "2", "--cpu"]
    report = tmp_path / "render.json"
    p = run([exe, "render", scene, *small, "--json", report, "--quiet"])
    assert p.returncode == 0, p.stderr
    r = json.loads(report.read_text())
    assert len(r["kernel_ms"]) == 2 and r["rays"] > 16 * 12 and "image" not in r
    for extra, what in ((["--out", tmp_path / "x.png"], f"--out {tmp_path / 'x.png'} cannot be written"),
                        (["--convergence", "--ref-spp", "32"], "--convergence keeps its reference")):
        p = run([exe, "render", scene, *small, *extra])
        assert p.returncode != 0 and f"render: built without OpenImageIO: {what}" in p.stderr, p.stderr
        assert "triangles" not in p.stdout, "refused before any work"
    assert not (tmp_path / "x.png").exists()


@pytest.mark.parametrize("compiler", ["gcc", "clang"])
def test_the_normal_build_loads_openimageio_only_for_image_files(compiler, tmp_path):
    """The normal build's binaries do not link OpenImageIO (its plugin is loaded on the first
    image read or write): an image file is still written, and a plugin that cannot be loaded
    is a clear error, before any work, naming the plugin and the file, with no file left."""
    exe = real_binary(compiler, "NoOpenMP")
    if exe is None:
        pytest.skip(f"the normal {compiler} build is absent (make build)")
    ldd = run(["ldd", exe]).stdout
    assert "libOpenImageIO" not in ldd, f"the normal build links OpenImageIO at start:\n{ldd}"
    scene = small_scene()
    small = ["--size", "16x12", "--spp", "2", "--reps", "1", "--cpu", "--quiet"]
    p = run([exe, "render", scene, *small, "--out", tmp_path / "a.exr"])
    assert p.returncode == 0 and (tmp_path / "a.exr").stat().st_size > 0, p.stderr
    missing = tmp_path / "no-plugin.so"
    p = run([exe, "render", scene, *small, "--out", tmp_path / "b.png"],
            env=dict(os.environ, SBVH_IMAGE_PLUGIN=str(missing)))
    assert p.returncode != 0 and f"cannot load the OpenImageIO plugin {missing}" in p.stderr, p.stderr
    assert f"--out {tmp_path / 'b.png'} cannot be written" in p.stderr and not (tmp_path / "b.png").exists()


def test_without_an_opencl_platform_only_cpu_renders_run(tmp_path):
    exe, scene = portable("NoOpenMP"), small_scene()
    env = dict(os.environ, OCL_ICD_VENDORS=str(tmp_path))  # an empty vendor folder: no ICD, no platform
    args = [exe, "render", scene, "--size", "8x8", "--spp", "1", "--reps", "1", "--quiet"]
    p = run(args, env=env)
    assert p.returncode != 0 and "OpenCL: no platform or device found" in p.stderr, p.stderr
    p = run(args + ["--cpu"], env=env)
    assert p.returncode == 0, p.stderr


def bundle():
    if not (BUNDLE / "run.sh").is_file():
        pytest.skip(f"{BUNDLE} is absent: `make bundle` makes it")
    return BUNDLE


def test_the_bundle_carries_every_library_and_fits_the_transfer():
    b = bundle()
    total = sum(p.stat().st_size for p in b.rglob("*") if p.is_file() and not p.is_symlink())
    assert total <= 64 * 2**20, f"{total / 2**20:.1f} MiB"
    meta = json.loads((b / "bundle.json").read_text())
    for lib in ("libgomp.so.1", "libomp.so.5", "libstdc++.so.6", "libgcc_s.so.1", "libOpenCL.so.1"):
        assert lib in meta["libraries"] and (b / "lib" / lib).is_file(), lib
    exes = sorted(b.glob("bin/*/base/sbvh-*"))
    assert len(exes) == len(meta["compilers"]) * len(registry.names())
    lib = str((b / "lib").resolve())
    for exe in exes:
        for line in run(["ldd", exe]).stdout.splitlines():
            if "=>" not in line or "linux-vdso" in line:
                continue
            name, where = line.split("=>")[0].strip(), line.split("=>")[1].split("(")[0].strip()
            if name.split(".so")[0] in ("libc", "libm", "libdl", "libpthread", "librt"):
                continue
            assert os.path.realpath(where).startswith(lib + os.sep), f"{exe}: {name} from {where}, not lib/"
        for kernel_file in ("ao.cl", "ao_common.h"):
            assert (exe.parent / "kernels" / kernel_file).is_file(), kernel_file


def test_run_sh_lists_the_cells_or_says_what_python_lacks(tmp_path):
    b = bundle()
    p = run([b / "run.sh", "--list", "--machine", "bundle-test"], env=dict(os.environ, RESULTS=str(tmp_path)))
    assert p.returncode == 0, p.stderr
    assert "preset=manycore" in p.stderr and "pending" in p.stdout, p.stderr
    assert not any(tmp_path.iterdir()), "--list writes nothing"
    venv = tmp_path / "bare"  # a Python without numpy and scipy
    if run([sys.executable, "-m", "venv", "--without-pip", venv]).returncode != 0:
        pytest.skip("python3 -m venv is not available here")
    p = run([b / "run.sh", "--list"], env=dict(os.environ, PYTHON=str(venv / "bin" / "python3")))
    assert p.returncode == 2 and "without numpy and scipy" in p.stderr, p.stderr
