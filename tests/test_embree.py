"""The Embree row (tools/embree, README "The Embree row"). With the real sbvh-embree (skipped
where it is not built: libembree-dev not installed, or -DSBVH_WITH_EMBREE=OFF): its trees
pass our verifiers and reference every triangle, its SAH is near ours, its build report is
sbvh build's and the sweep, figures and report take it; its AO agrees with the CPU reference
on the same rays; bad scenes are errors that name the file. With fake binaries (always): the
sweep's Embree cells, kept apart from the verdicts, and the note when the driver is missing."""
from __future__ import annotations

import json
import math
import os
import re
import shutil
import struct
import subprocess

import numpy as np
import pytest

import figures
import report
import sweep
from conftest import ROOT, quiet, real_binary
from sbvhlib import meshconv, paths
from sbvhlib import results as resultslib

SCENE = paths.GENERATED_SCENES / "interior-10k.glb"


def embree_binary():
    for c in paths.COMPILERS:
        exe = paths.embree_binary(paths.BUILD, c)
        if os.access(exe, os.X_OK):
            return exe
    return None


@pytest.fixture
def embree():
    exe = embree_binary()
    if exe is None:
        pytest.skip(f"no sbvh-embree under {paths.BUILD}/<compiler>/tools/embree (Embree not installed, or "
                    f"-DSBVH_WITH_EMBREE=OFF): the Embree row is not built")
    if not SCENE.exists():
        pytest.skip("needs the generated scenes (make scenes)")
    return exe


def run(cmd, **kw):
    return subprocess.run([str(x) for x in cmd], capture_output=True, text=True, timeout=300, **kw)


def read_dump(path):
    """(triangle count, nodes as (count, a) pairs, references) of an SBVHDUMP (docs/tree-format.md)."""
    data = open(path, "rb").read()
    assert data[:8] == b"SBVHDUMP"
    _, t, n, r = struct.unpack_from("<4I", data, 8)
    nodes = np.frombuffer(data, dtype="<u4", count=9 * n, offset=24 + 36 * t).reshape(n, 9)
    refs = np.frombuffer(data, dtype="<u4", count=r, offset=24 + 36 * t + 36 * n)
    return t, nodes, refs


def test_build_is_verified_covers_every_triangle_and_reports_as_sbvh_build(embree, tmp_path):
    out, dump = tmp_path / "embree.json", tmp_path / "embree.dump"
    r = run([embree, "build", SCENE, "--threads", "2", "--warmup", "1", "--reps", "2", "--verify", "--json", out,
             "--dump", dump, "--quiet"])
    assert r.returncode == 0, r.stderr
    rep = json.loads(out.read_text())
    assert rep["verify"]["ok"], rep["verify"]["errors"]
    assert rep["variant"] == "Embree" and re.fullmatch(r"\d+\.\d+\.\d+", rep["runtime"]["version"])
    assert rep["embree"]["quality"] == "RTC_BUILD_QUALITY_HIGH" and rep["embree"]["spatial_splits"]
    assert rep["largest_leaf"] <= 8 and rep["references"] > rep["triangles"], "spatial splits duplicate references"
    assert len(rep["build_ms"]) == 2 and len(rep["rep_usage"]) == 3 and len(rep["convert_ms"]) == 2

    # Every triangle (all finite here) in some leaf, and the sbvh command's verifier agrees.
    t, nodes, refs = read_dump(dump)
    leaves = nodes[nodes[:, 8] > 0]
    held = np.concatenate([refs[a:a + c] for a, c in zip(leaves[:, 6], leaves[:, 8])])
    assert set(held.tolist()) == set(range(t)) and t == rep["triangles"]
    ours = real_binary()
    assert ours is not None, "sbvh-NoOpenMP is built wherever sbvh-embree is"
    v = run([ours, "verify", "--dump", dump])
    assert v.returncode == 0, v.stdout + v.stderr

    # The same report as sbvh build's: every field it has (the sweep and the report read them).
    base_json = tmp_path / "base.json"
    assert run([ours, "build", SCENE, "--json", base_json, "--verify", "--quiet"]).returncode == 0
    base = json.loads(base_json.read_text())
    assert set(base) <= set(rep), f"missing: {sorted(set(base) - set(rep))}"
    assert set(base["rep_usage"][0]) <= set(rep["rep_usage"][0])
    # Spatial-split SAH builders of one quality class: within 20% of ours either way (0.99 here).
    assert base["sah"] / 1.2 < rep["sah"] < base["sah"] * 1.2


def test_the_device_keeps_to_its_threads(embree, tmp_path):
    started = {}
    for t in (1, 2):
        out = tmp_path / f"t{t}.json"
        assert run([embree, "build", SCENE, "--threads", t, "--json", out, "--quiet"]).returncode == 0
        rep = json.loads(out.read_text())
        assert rep["runtime"]["threads"] == t and rep["threads"] == t
        started[t] = rep["embree_threads_started"]
    # "threads=1": no TBB worker; "threads=2": one at most (none on a 1-CPU machine).
    assert started[1] == 0 and 0 <= started[2] <= 1


def test_ao_agrees_with_the_cpu_reference_on_the_same_rays(embree, tmp_path):
    ours = real_binary()
    common = ["--size", "64x64", "--spp", "16", "--reps", "1", "--manifest", paths.MANIFEST, "--quiet"]
    e, c = tmp_path / "embree.json", tmp_path / "cpu.json"
    r = run([embree, "ao", SCENE, "--threads", "2", "--json", e] + common)
    assert r.returncode == 0, r.stderr
    assert run([ours, "render", SCENE, "--cpu", "--cpu-threads", "2", "--json", c] + common).returncode == 0
    a, b = json.loads(e.read_text()), json.loads(c.read_text())
    assert a["camera"] == b["camera"] and a["radius"] == b["radius"]
    assert a["primary_hits"] == b["primary_hits"] and a["rays"] == b["rays"]
    assert a["deterministic"] and a["rays_per_second"] > 0 and a["variant"] == "Embree"
    # The same rays from the same hits, so the means differ only where the two intersection tests
    # round differently (about 3e-4 here). The bound is 4 sigma of the difference of two
    # independent estimates (AO variance at most 1/4 per ray, 16 rays x 4096 pixels each):
    # Embree would pass even with its own random samples, never with other rays or geometry.
    tolerance = 4 * math.sqrt(2 * 0.25 / (16 * 64 * 64))
    assert abs(a["mean_value"] - b["mean_value"]) < tolerance, (a["mean_value"], b["mean_value"], tolerance)


@pytest.mark.parametrize("command", ["build", "ao"])
def test_bad_scenes_are_errors_that_name_the_file(embree, tmp_path, command):
    missing = tmp_path / "missing.glb"
    garbage = tmp_path / "garbage.glb"
    garbage.write_bytes(b"not a glTF file at all")
    # A NaN vertex: written finite (the writer refuses NaN), then its bits swapped in.
    nan = tmp_path / "nan.glb"
    marker = 12345.0
    meshconv.write_glb(str(nan), np.array([[0, 0, 0], [marker, 0, 0], [0, 1, 0]], dtype=np.float32),
                       np.array([[0, 1, 2]], dtype=np.uint32))
    data = nan.read_bytes()
    assert data.count(struct.pack("<f", marker)) == 1
    nan.write_bytes(data.replace(struct.pack("<f", marker), struct.pack("<f", float("nan"))))
    for scene in (missing, garbage, nan):
        out = tmp_path / f"{scene.stem}.json"
        r = run([embree, command, scene, "--json", out])
        assert r.returncode != 0, scene
        assert str(scene.name) in r.stderr, r.stderr
        assert not out.exists(), "no report for a scene that was not read"
    assert "not finite" in run([embree, command, nan]).stderr


def test_the_sweep_figures_and_report_take_the_embree_row(embree, tmp_path):
    argv = ["--preset", "smoke", "--results", str(tmp_path), "--machine", "real", "--build", str(paths.BUILD),
            "--scenes", "interior-10k", "--compilers", embree.parents[2].name, "--variants", "NoOpenMP", "Embree",
            "--threads", "1", "--kinds", "build", "--no-noise", "--no-progress"]
    with quiet():
        assert sweep.main(argv) == 0
    mr = resultslib.load(str(tmp_path))["real"]
    cell = next(iter(mr.baseline_builds.values()))
    assert cell["variant"] == "Embree" and len(resultslib.valid_samples(cell)) >= 2  # retried if disturbed
    assert "Embree" not in mr.variants() and all(k[2] != "Embree" for k in mr.builds)
    with quiet():
        assert figures.main(["--results", str(tmp_path)]) == 0
        assert report.main(["--results", str(tmp_path)]) == 0
    text = (tmp_path / "REPORT.md").read_text()
    assert re.search(r"\| interior-10k \| \w+ \| 1 \| \d+", text), "the Embree build row"
    assert (tmp_path / "figures" / "sah_vs_build_real.png").exists()


def test_configures_without_embree(tmp_path):
    """-DSBVH_WITH_EMBREE=OFF: the project configures, says so, and has no Embree target."""
    if shutil.which("cmake") is None:
        pytest.skip("no cmake")
    build = tmp_path / "build"
    r = run(["cmake", "-S", ROOT, "-B", build, "-DSBVH_WITH_EMBREE=OFF", "-DSBVH_BUILD_TESTS=OFF",
             "-DSBVH_VARIANTS=NoOpenMP", f"-DSBVH_VARIANT_ROOT={tmp_path / 'variants'}"])
    assert r.returncode == 0, r.stdout[-2000:] + r.stderr[-2000:]
    assert "Embree driver (tools/embree/sbvh-embree): not built (SBVH_WITH_EMBREE=OFF)" in r.stdout
    assert not (build / "tools" / "embree").exists()


# ---------------------------------------------------------------- fake binaries

def test_no_embree_row_without_the_driver(fake_env, capsys):
    assert sweep.main(fake_env.args("--embree", "--kinds", "build", "--no-noise", "--dry-run")) == 0
    out = capsys.readouterr()
    assert "no Embree row" in out.err and "sbvh-embree is not built" in out.err
    assert "Embree" not in out.out


def test_the_embree_row_with_a_fake_driver(fake_env):
    fake_env.add_embree()
    with quiet():
        assert sweep.main(fake_env.args("--variants", "NoOpenMP", "Tasks", "Embree", "--threads", "2",
                                        "--compilers", "clang", "--kinds", "build", "render")) == 0
    cells = [c.split("/cells/")[1] for c in fake_env.cells() if "/Embree/" in c]
    assert sorted(cells) == ["build/alpha/clang/Embree/t002.json", "build/beta/clang/Embree/t002.json",
                             "render/alpha/clang/Embree/t002.json"]
    calls = [c for c in fake_env.calls() if c[0] == "Embree"]
    assert {c[2] for c in calls} == {"build", "ao"} and not any("--locality" in c for c in calls)
    mr = resultslib.load(fake_env.results)["fake-box"]
    assert len(mr.baseline_builds) == 2 and len(mr.baseline_renders) == 1
    assert "Embree" not in mr.variants(), "no verdict, table or figure of the variants sees it"
    with quiet():
        assert figures.main(["--results", fake_env.results]) == 0
        report.make_report(fake_env.results, os.path.join(fake_env.results, "REPORT.md"))
    text = open(os.path.join(fake_env.results, "REPORT.md")).read()
    section = text.split("## Beside the paper: Embree")[1].split("\n## ")[0]
    assert "| alpha | clang | 2 |" in section and "Embree M rays/s" in section
    assert "Embree" not in text.split("## Beside the paper: Embree")[0].split("## Claims")[1]
