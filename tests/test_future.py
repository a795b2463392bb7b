"""The variants beyond the paper (Group: future) as built: the task cut-off's parameter and
its extremes. check_variants.py checks every future variant's tree at its defaults; here the
cut-off is taken to both ends (every node a task; no task at all), and bad text for it must
be a clear error before any build."""
import json
import os
import subprocess

import pytest

from conftest import real_binary
from sbvhlib import scenes as scenelib
from sbvhlib import variants as registry


def scene(name):
    sc = scenelib.catalog().get(name)
    if sc is None or not sc.available:
        pytest.skip(f"{name} is not generated (make scenes)")
    return sc.path


def tunable_variants():
    return [v for v in registry.load()[1:] if v.group == "future" and v.tunable]


def tree_hash(exe, scene_path, tmp_path, env=None, threads=2):
    out = tmp_path / "r.json"
    p = subprocess.run([str(exe), "build", str(scene_path), "--threads", str(threads), "--verify", "--quiet",
                        "--json", str(out)], capture_output=True, text=True, timeout=300,
                       env=dict(os.environ, **(env or {})))
    assert p.returncode == 0, p.stderr
    return json.loads(out.read_text())["tree_hash"]


@pytest.mark.parametrize("compiler", ["gcc", "clang"])
@pytest.mark.parametrize("scene_name", ["interior-10k", "copies", "spanning"])
def test_cutoff_extremes_build_the_base_tree(compiler, scene_name, tmp_path):
    base = real_binary(compiler, "NoOpenMP")
    if base is None or not tunable_variants():
        pytest.skip("no build (make build)")
    path = scene(scene_name)
    want = tree_hash(base, path, tmp_path, threads=1)
    for v in tunable_variants():
        exe = real_binary(compiler, v.name)
        assert exe, f"{v.name} is in the registry but not built"
        for value in ("0", "1", "256", "4294967295"):
            assert tree_hash(exe, path, tmp_path, {v.tunable: value}) == want, f"{v.name}@{value}"


@pytest.mark.parametrize("bad", ["abc", "-5", "12x", "99999999999"])
def test_bad_cutoff_is_a_clear_error(bad, tmp_path):
    for v in tunable_variants():
        exe = real_binary("clang", v.name)
        if exe is None:
            pytest.skip("no clang build")
        out = tmp_path / "r.json"
        p = subprocess.run([str(exe), "build", str(scene("tiny")), "--quiet", "--json", str(out)],
                           capture_output=True, text=True, timeout=60, env=dict(os.environ, **{v.tunable: bad}))
        assert p.returncode != 0 and v.tunable in p.stderr and bad in p.stderr, p.stderr
        assert not out.exists(), "no partial output"
