"""scripts/check_variants.py must fail on each fault it exists to find, planted in one variant
of a fake build (conftest.FakeEnv): a build that fails or does not verify, a different tree,
a serial-recursion variant whose node order moved, a different rendered image; and pass a
fake build without faults."""
import contextlib
import io

import pytest

import check_variants


def run_check(fx, *extra):
    out = io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(io.StringIO()):
        rc = check_variants.main(["--build", fx.build, "--scenes", *fx.scenes, "--render-scene", fx.scenes[0],
                                  "--threads", "1", "2", "--jobs", "2", *extra])
    return rc, out.getvalue()


def test_a_build_without_faults_passes(fake_env):
    rc, out = run_check(fake_env)
    assert rc == 0, out
    assert "one tree abcd" in out and "one image feed" in out and "0 failed" in out


@pytest.mark.parametrize("fault, variant, expect", [
    ("FAKE_OTHER_TREE", "Taskloop", "different trees"),
    ("FAKE_SCRAMBLED_ORDER", "NoTaskingTasks", "serial-recursion variants store the base's node order"),
    ("FAKE_BAD_VERIFY", "ParallelFor", "verifier: node 3: planted"),
    ("FAKE_OTHER_IMAGE", "TaskingOnly", "different images"),
    ("FAKE_CRASH", "NoTaskingFor", "planted crash"),
])
def test_each_planted_fault_fails_the_check(fake_env, monkeypatch, fault, variant, expect):
    monkeypatch.setenv(fault, variant)
    rc, out = run_check(fake_env)
    assert rc == 1, out
    assert expect in out, out


def test_a_tasking_variant_may_change_the_order(fake_env, monkeypatch):
    monkeypatch.setenv("FAKE_SCRAMBLED_ORDER", "Tasks")
    rc, out = run_check(fake_env, "--no-render")
    assert rc == 0, out


def test_large_scenes_take_every_variant_with_one_compiler_and_the_base_with_all():
    """The matrix by scene size: a small scene gets every variant x compiler x thread count,
    all verified; the smallest medium one every variant x compiler at its thread count, the
    other medium ones and a large one every variant with the large compilers only and the base
    with every compiler, the base verified once, with the large compiler; the largest scenes
    come first."""
    from pathlib import Path

    from sbvhlib import registry, scenes
    small = scenes.Scene("small", Path("/s.glb"), "generated", 1_000)
    medium = scenes.Scene("medium", Path("/m.glb"), "shared", check_variants.MEDIUM)
    medium2 = scenes.Scene("medium2", Path("/m2.glb"), "shared", check_variants.MEDIUM + 1)
    large = scenes.Scene("large", Path("/l.glb"), "shared", check_variants.LARGE)
    chosen = list(registry.by_name())
    cells = check_variants.build_cells([small, medium2, medium, large], ["gcc", "clang"], chosen, [1, 2, 4], [2], [2],
                                       ["clang"])
    by = {}
    for c in cells:
        by.setdefault(c.scene.name, []).append(c)
    assert len(by["small"]) == 2 * len(chosen) * 3 and all(c.verify for c in by["small"])
    assert len(by["medium"]) == 2 * len(chosen) and {c.threads for c in by["medium"]} == {2}
    assert [(c.compiler, c.variant) for c in by["medium"] if c.verify] == [("clang", "NoOpenMP")]
    assert {(c.compiler, c.variant) for c in by["medium2"] if c.compiler == "gcc"} == {("gcc", "NoOpenMP")}
    assert {c.variant for c in by["medium2"] if c.compiler == "clang"} == set(chosen)
    assert [c.compiler for c in by["medium2"] if c.verify] == ["clang"]
    assert {(c.compiler, c.variant) for c in by["large"] if c.compiler == "gcc"} == {("gcc", "NoOpenMP")}
    assert {c.variant for c in by["large"] if c.compiler == "clang"} == set(chosen)
    assert [(c.compiler, c.variant) for c in by["large"] if c.verify] == [("clang", "NoOpenMP")]
    assert [c.scene.name for c in cells[:len(by["large"])]] == ["large"] * len(by["large"]), "largest first"
