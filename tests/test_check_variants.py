"""scripts/check_variants.py must fail on each fault it exists to find, planted in one variant
of a fake build (conftest.FakeEnv): a build that fails or does not verify, a different tree,
a serial-recursion variant whose node order moved, a different rendered image; and pass a
fake build without faults."""
import io
import contextlib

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
