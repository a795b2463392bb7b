"""Running the fuzz targets (fuzz/, libFuzzer) of the sanitized build: every regression input
once, then each target for a while on its seed corpus, with what it tried and found; and the
loader's line coverage over the corpus it grew, from a coverage build of the loader's target.
scripts/fuzz.py is the command; `make fuzz` and `make test` (a few seconds a target) run it."""
from __future__ import annotations

import re
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

from . import paths, runner, sanitizers

FUZZ = paths.ROOT / "fuzz"
TARGETS = ("scene_loader", "builder", "framing")
# libFuzzer's -max_len a target: the loader's seeds are whole scenes of up to 100 KB; a soup
# of 4 KB holds 113 raw or 454 grid triangles, plenty for the builder's stiff cases and fast.
MAX_LEN = {"scene_loader": 100_000, "builder": 4096, "framing": 4096}
# The glTF words the loader reads or refuses, for mutations to splice in.
DICTIONARY = {"scene_loader": "gltf.dict"}   # in fuzz/
# Source files whose line coverage `make fuzz` reports for the loader's target.
LOADER_SOURCES = ("base/scene/gltf_loader.cpp",)


@dataclass
class TargetRun:
    target: str
    regressions: int = 0
    executions: int = 0
    seconds: float = 0.0
    corpus_files: int = 0
    findings: list[str] = field(default_factory=list)   # what failed, with where its input lies


def binary(build: Path, target: str) -> Path:
    return build / "fuzz" / f"fuzz_{target}"


def _executions(output: str) -> int:
    m = re.search(r"stat::number_of_executed_units:\s*(\d+)", output) or re.search(r"Done (\d+) runs", output)
    return int(m.group(1)) if m else 0


def replay(build: Path, target: str, run: TargetRun) -> None:
    """Each input of fuzz/regressions/<target>/ once: each was a finding, now fixed."""
    files = sorted(p for p in (FUZZ / "regressions" / target).glob("*") if p.is_file())
    run.regressions = len(files)
    if not files:
        return
    done = runner.run([binary(build, target), *files], timeout=600, env=sanitizers.environment())
    if done.returncode != 0:
        run.findings.append(f"a regression input fails again (exit {done.returncode}):\n"
                            f"{sanitizers.report_in(done.output) or done.output[-3000:]}")


def fuzz(build: Path, target: str, seconds: int, work: Path, findings: Path, run: TargetRun, seed: int = 0) -> None:
    """libFuzzer for `seconds` on the seed corpus, growing `work` (never fuzz/corpus itself);
    a crashing input is written under `findings`. seed 0: libFuzzer draws one; a fixed seed
    makes the same mutations in the same order (make test's smoke run: what it tries does not
    change from one CI run to the next but for where the time runs out)."""
    work.mkdir(parents=True, exist_ok=True)
    findings.mkdir(parents=True, exist_ok=True)
    dictionary = [f"-dict={FUZZ / DICTIONARY[target]}"] if target in DICTIONARY else []
    start = time.monotonic()
    done = runner.run([binary(build, target), f"-max_total_time={seconds}", "-print_final_stats=1",
                       f"-artifact_prefix={findings}/", "-timeout=30", "-rss_limit_mb=4096",
                       f"-max_len={MAX_LEN[target]}", f"-seed={seed}", *dictionary,
                       work, FUZZ / "corpus" / target], timeout=seconds + 300, env=sanitizers.environment())
    run.seconds = time.monotonic() - start
    run.executions = _executions(done.output)
    run.corpus_files = sum(1 for _ in work.iterdir())
    if done.returncode != 0:
        found = sorted(findings.glob("*"), key=lambda p: p.stat().st_mtime)
        where = paths.relative_to_root(found[-1]) if found else "(no input written)"
        run.findings.append(f"fuzzing found an input that fails (exit {done.returncode}), kept in {where}:\n"
                            f"{sanitizers.report_in(done.output) or done.output[-3000:]}")


def loader_coverage(coverage_build: Path, corpus: list[Path]) -> str:
    """Line coverage of LOADER_SOURCES when the loader's target reads `corpus` once, from the
    coverage build (SBVH_COVERAGE: clang's source-based coverage)."""
    exe = binary(coverage_build, "scene_loader")
    with tempfile.TemporaryDirectory(prefix="fuzz-cov-") as tmp:
        raw = Path(tmp) / "loader.profraw"
        done = runner.run([exe, "-runs=0", *corpus], timeout=900, env={**sanitizers.environment(),
                                                                      "LLVM_PROFILE_FILE": str(raw)})
        if done.returncode != 0 or not raw.is_file():
            return f"no coverage: {exe} exit {done.returncode}"
        data = Path(tmp) / "loader.profdata"
        merged = runner.run(["llvm-profdata-14", "merge", "-sparse", raw, "-o", data], timeout=300)
        if merged.returncode != 0:
            return "no coverage: llvm-profdata-14 merge failed: " + merged.output[-500:]
        report = runner.run(["llvm-cov-14", "report", exe, f"-instr-profile={data}",
                             *[paths.ROOT / s for s in LOADER_SOURCES]], timeout=300)
        return report.stdout.strip() if report.returncode == 0 else "no coverage: " + report.output[-500:]


def run_all(build: Path, targets: list[str], seconds: int, work_root: Path | None, findings_root: Path) -> list[TargetRun]:
    """Replay and fuzz each target. work_root None: a throw-away corpus (make test's smoke run)."""
    runs = []
    with tempfile.TemporaryDirectory(prefix="fuzz-") as tmp:
        for target in targets:
            run = TargetRun(target)
            replay(build, target, run)
            if seconds > 0:
                work = (work_root or Path(tmp)) / target
                fuzz(build, target, seconds, work, findings_root / target, run, seed=1 if work_root is None else 0)
            runs.append(run)
            print(f"{target}: {run.regressions} regression inputs replayed, {run.executions:,} inputs tried in "
                  f"{run.seconds:.0f} s, corpus {run.corpus_files} files, "
                  f"{len(run.findings)} finding{'s' if len(run.findings) != 1 else ''}", flush=True)
    return runs

