"""The memory check (scripts/memory_check.py): the sanitized build's C++ tests under ctest (but
those on the real scenes), then
its sbvh command on the stiff and small generated scenes: build with --verify, render on the
CPU reference and through OpenCL. A failing test, a failing command or any sanitizer report
fails the check."""
from __future__ import annotations

import os
import time
from pathlib import Path

from . import paths, runner, sanitizers
from . import scenes as scenelib

# The tests on real scenes (dragon and the other shared ones: 150 s of the 265 s under the
# sanitizers here, and OpenCL on bunny) and on generated scenes of 100k triangles or more
# (56 s) are left to the optimized builds: the memory check runs on small scenes.
SKIPPED_TESTS = r"^Real/|GeneratedScene\.BuildsAndVerifies/.*, [0-9][0-9][0-9][0-9][0-9][0-9]+\)$|OnBunny$"
RENDER = ["--size", "24x16", "--spp", "4", "--reps", "1", "--quiet"]


def commands(sbvh: Path, scene: Path) -> list[tuple[str, list[str]]]:
    """What runs on one scene: (label, argv)."""
    return [("build --verify", [str(sbvh), "build", "--verify", "--quiet", str(scene)]),
            ("render --cpu", [str(sbvh), "render", "--cpu", "--cpu-threads", "1", *RENDER, str(scene)]),
            ("render (OpenCL)", [str(sbvh), "render", *RENDER, str(scene)])]


def small_generated_scenes(max_triangles: int) -> list[scenelib.Scene]:
    return [s for s in scenelib.catalog().values()
            if s.source == "generated" and s.available and (s.triangles or 0) <= max_triangles]


def run(build: str | Path, max_triangles: int, jobs: int) -> int:
    build = Path(build)
    sbvh = build / "base" / "sbvh-NoOpenMP"
    if not sbvh.is_file():
        print(f"memory_check.py: {sbvh} is missing: run `make memory-check`, which builds it")
        return 2
    env = sanitizers.environment()
    failures: list[str] = []

    start = time.monotonic()
    done = runner.run(["ctest", "--test-dir", str(build), "--output-on-failure", "-j", str(jobs or os.cpu_count() or 1),
                       "--exclude-regex", SKIPPED_TESTS], env=env)
    tail = "\n".join(done.output.splitlines()[-12:])
    print(f"== ctest under ASan + UBSan ({time.monotonic() - start:.0f} s)\n{tail}")
    if done.returncode != 0:
        failures.append("ctest under ASan + UBSan failed:\n" + (sanitizers.report_in(done.output) or tail))

    scenes = small_generated_scenes(max_triangles)
    if not scenes:
        failures.append(f"no generated scenes of at most {max_triangles} triangles: run `make scenes`")
    start = time.monotonic()
    ran = 0
    for scene in scenes:
        for label, argv in commands(sbvh, scene.path):
            done = runner.run(argv, timeout=600, env=env)
            ran += 1
            report = sanitizers.report_in(done.output)
            if report or done.returncode != 0:
                failures.append(f"{label} {paths.relative_to_root(scene.path)}: exit {done.returncode}\n"
                                f"{report or done.output[-2000:]}")
    print(f"== sbvh-NoOpenMP under ASan + UBSan: {ran} commands on {len(scenes)} generated scenes "
          f"({time.monotonic() - start:.0f} s)")

    for f in failures:
        print("FAILED:", f)
    print("memory check:", "FAILED" if failures else "no sanitizer reports, every test and command passed")
    return 1 if failures else 0
