"""One traced or untraced build process as the scaling model takes it (a warm-up and one timed
build, judged by the sweep's disturbance rule): scripts/predict.py traces its graphs with it,
scripts/utilisation.py its thread timelines."""
from __future__ import annotations

import os
from pathlib import Path

from . import paths, runner
from .disturbance import rep_disturbance

TIMEOUT_S = 300.0


def trace_tool(build: Path) -> Path:
    p = Path(build) / "clang" / "omp" / "libsbvh_task_trace.so"
    if not p.exists():
        raise SystemExit(f"traced_build: no task-trace tool at {p} (it is built with clang where omp-tools.h exists)")
    return p


def build_once(build: Path, compiler: str, variant: str, scene: Path, threads: int, trace: Path | None = None,
               timeout: float = TIMEOUT_S, one_worker: bool = False) -> dict | None:
    """A process with a warm-up build and one timed build. None when it timed out. With
    one_worker, the build is told `threads` (the chunk plan of a --parallel-top variant) but every
    team has one thread (OMP_THREAD_LIMIT=1): the graph of `threads`, run serially."""
    exe = paths.sbvh_binary(build, compiler, variant)
    env = dict(os.environ)
    if trace is not None:
        env.update(OMP_TOOL_LIBRARIES=str(trace_tool(build)), SBVH_TASK_TRACE=str(trace))
    if one_worker:
        env.update(OMP_THREAD_LIMIT="1", KMP_WARNINGS="0")  # libomp warns of every team it cuts
    rep = runner.run_sbvh(exe, ["build", str(scene), "--threads", str(threads), "--warmup", "1", "--reps", "1"],
                          timeout=timeout, env=env)
    if rep.finished.timed_out:
        return None
    if not rep.ok:
        raise SystemExit(f"traced_build: {exe.name} build {scene} --threads {threads}: {rep.error()}")
    usage = (rep.report.get("rep_usage") or [{}])[-1]
    return {"ms": rep.report["build_ms_median"], "steal_ms": usage.get("steal_ms"),
            "foreign_cpu_ms": usage.get("foreign_cpu_ms"), "tree_hash": rep.report.get("tree_hash"),
            "triangles": rep.report.get("triangles"),
            "disturbed": rep_disturbance(usage, 1 if one_worker else threads)}
