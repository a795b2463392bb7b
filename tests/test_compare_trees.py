"""scripts/compare_trees.py on the real base binary: the same binary twice builds the same trees;
an arm that builds another tree (a wrapper that changes the traversal cost) is found, with the
keys that differ; an arm that fails is an error, not a difference."""
import contextlib
import io
import os
import stat

import pytest

import compare_trees
from conftest import real_binary
from sbvhlib import scenes

SCENE = "interior-10k"


def run_compare(a, b, *extra):
    out = io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(io.StringIO()):
        rc = compare_trees.main(["--a", str(a), "--b", str(b), "--scenes", SCENE, "--jobs", "2", *extra])
    return rc, out.getvalue()


@pytest.fixture
def base():
    exe = real_binary("clang") or real_binary("gcc")
    if exe is None:
        pytest.skip("no NoOpenMP build (make build)")
    found, _ = scenes.resolve([SCENE])
    if not found or not found[0].available:
        pytest.skip(f"{SCENE} not generated (make scenes)")
    return exe


def wrapper(tmp_path, body: str):
    path = tmp_path / "sbvh-wrapped"
    path.write_text("#!/bin/sh\n" + body + "\n")
    path.chmod(path.stat().st_mode | stat.S_IXUSR)
    return path


def test_the_same_binary_builds_the_same_trees(base):
    rc, out = run_compare(base, base, "--params", "default")
    assert rc == 0, out
    assert "the same trees" in out and "0 failed" in out


def test_another_tree_is_found_with_what_differs(base, tmp_path):
    other = wrapper(tmp_path, f'exec {base} "$@" --traversal-cost 1.5')
    rc, out = run_compare(base, other, "--params", "all")
    assert rc == 1, out
    assert "FAIL" in out and "tree_hash:" in out and "sah:" in out
    assert out.count("--bins 8: tree_hash") == 1  # every parameter set is compared, each once


def test_a_failing_arm_is_an_error(base, tmp_path):
    broken = wrapper(tmp_path, "echo planted failure >&2; exit 3")
    rc, out = run_compare(base, broken, "--params", "default")
    assert rc == 2, out
    assert "arm b failed" in out and "planted failure" in out


def test_both_arms_must_be_of_one_kind():
    with pytest.raises(SystemExit):
        compare_trees.main(["--a", os.devnull, "--b-commit", "HEAD"])
