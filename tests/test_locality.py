"""The locality replay through the real binaries (skipped where they are not built): its counts
are a function of the tree and the rays alone, so the gcc and the clang build of the base,
which build the same tree, report identical locality numbers, run after run; and the stiff
generated scenes render framed or fail with a message that names the scene."""
import json
import subprocess

import pytest

from conftest import real_binary
from sbvhlib import paths

SCENE = paths.GENERATED_SCENES / "interior-10k.glb"


def render(exe, scene, tmp_path, name, *extra):
    out = tmp_path / f"{name}.json"
    done = subprocess.run([str(exe), "render", str(scene), "--cpu", "--size", "48x32", "--spp", "4", "--reps", "1",
                           "--quiet", "--json", str(out), *extra], capture_output=True, text=True, timeout=300)
    return done, (json.loads(out.read_text()) if out.exists() else None)


def counts(report):
    loc = dict(report["locality"])
    loc.pop("ms", None)  # the replay's own run time is the only thing allowed to differ
    return loc


def test_locality_is_identical_across_runs_and_compilers(tmp_path):
    gcc, clang = real_binary("gcc"), real_binary("clang")
    if gcc is None or clang is None or not SCENE.exists():
        pytest.skip("needs both compilers' sbvh-NoOpenMP and the generated scenes (make; make scenes)")
    reports = []
    for i, exe in enumerate((gcc, gcc, clang)):
        done, rep = render(exe, SCENE, tmp_path, f"r{i}", "--locality")
        assert done.returncode == 0, done.stderr
        reports.append(rep)
    assert len({r["tree_order_hash"] for r in reports}) == 1, "the base builds one tree with both compilers"
    assert counts(reports[0]) == counts(reports[1]) == counts(reports[2])
    assert reports[0]["locality"]["misses_per_ray"]["gpu"]["l1"] > 0


@pytest.mark.parametrize("kind", ["huge", "tiny", "far"])
def test_stiff_scenes_are_framed(tmp_path, kind):
    exe, scene = real_binary("gcc"), paths.GENERATED_SCENES / f"{kind}.glb"
    if exe is None or not scene.exists():
        pytest.skip("needs sbvh-NoOpenMP and the generated scenes (make; make scenes)")
    done, rep = render(exe, scene, tmp_path, kind)
    assert done.returncode == 0, done.stderr
    assert rep["primary_hits"] > 0, f"{kind}: the automatic camera sees the scene"
    assert all(isinstance(x, float) for x in rep["camera"]["eye"]), rep["camera"]


def test_a_scene_collapsed_to_a_point_is_an_error_naming_it(tmp_path):
    exe = real_binary("gcc")
    if exe is None:
        pytest.skip("needs sbvh-NoOpenMP (make)")
    import numpy as np

    from sbvhlib import meshconv
    scene = tmp_path / "point.glb"
    meshconv.write_glb(scene, np.full((3, 3), 1e7, dtype=np.float32), np.array([[0, 1, 2]], dtype=np.uint32))
    done, rep = render(exe, scene, tmp_path, "point")
    assert done.returncode != 0 and rep is None, "no report for a scene that cannot be framed"
    assert "point.glb" in done.stderr and "one point" in done.stderr and "1e+07" in done.stderr, done.stderr
    # With a camera and a radius it renders, and says that nothing was hit.
    done, rep = render(exe, scene, tmp_path, "point-cam", "--camera", "0,0,0,1,0,0,45", "--radius", "1")
    assert done.returncode == 0, done.stderr
    assert rep["primary_hits"] == 0 and rep["warnings"] and "warning" in done.stderr
