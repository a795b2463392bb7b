"""The fuzz runner and the sanitizers' report reader (scripts/sbvhlib/fuzzing.py, sanitizers.py):
a planted report is seen and an ordinary error is not; a regression input that fails again, or
a fuzz run that finds something, is a finding naming where its input lies; the seed corpus
reader (fuzz/fuzz_corpus.py) reads the GLB the project writes. The real targets run in
`make fuzz-smoke` (and where build/asan has them, here on their regression inputs)."""
from __future__ import annotations

import os
import stat
import struct
import subprocess
from pathlib import Path

import pytest

from sbvhlib import fuzz_corpus, fuzzing, paths, sanitizers

ASAN = """=================================================================
==123==ERROR: AddressSanitizer: heap-buffer-overflow on address 0x602000000011
READ of size 1 at 0x602000000011 thread T0
    #0 0x55 in scene::Loader::view(int) gltf_loader.cpp:250
"""
UBSAN = "base/sbvh/builder.cpp:80:12: runtime error: signed integer overflow: 2147483647 + 1\n"
LSAN = "==9==ERROR: LeakSanitizer: detected memory leaks\n\nDirect leak of 24 byte(s)\n"


@pytest.mark.parametrize("output", [ASAN, UBSAN, LSAN])
def test_a_sanitizer_report_is_seen(output):
    found = sanitizers.report_in("sbvh: loading x.glb\n" + output)
    assert found is not None and found.splitlines()[0].strip() in output


def test_an_ordinary_error_is_no_report():
    assert sanitizers.report_in("x.glb: accessor 3 runs past the end of bufferView 1 (12 bytes)\n") is None


def fake_target(folder: Path, body: str) -> Path:
    exe = folder / "fuzz" / "fuzz_builder"
    exe.parent.mkdir(parents=True, exist_ok=True)
    exe.write_text("#!/usr/bin/env python3\nimport sys, pathlib\n" + body)
    exe.chmod(exe.stat().st_mode | stat.S_IEXEC)
    return exe


def test_a_regression_input_that_fails_again_is_a_finding(tmp_path, monkeypatch):
    fuzz_dir = tmp_path / "fuzzsrc"
    (fuzz_dir / "regressions" / "builder").mkdir(parents=True)
    (fuzz_dir / "regressions" / "builder" / "fixed").write_bytes(b"ok")
    (fuzz_dir / "regressions" / "builder" / "broken").write_bytes(b"bad")
    monkeypatch.setattr(fuzzing, "FUZZ", fuzz_dir)
    fake_target(tmp_path, "bad = [a for a in sys.argv[1:] if pathlib.Path(a).read_bytes() == b'bad']\n"
                          "if bad: print(UBSAN); sys.exit(86)\n".replace("UBSAN", repr(UBSAN)))
    run = fuzzing.TargetRun("builder")
    fuzzing.replay(tmp_path, "builder", run)
    assert run.regressions == 2
    assert len(run.findings) == 1 and "runtime error" in run.findings[0]

    (fuzz_dir / "regressions" / "builder" / "broken").write_bytes(b"ok now")
    run = fuzzing.TargetRun("builder")
    fuzzing.replay(tmp_path, "builder", run)
    assert run.findings == []


def test_a_fuzz_run_that_crashes_names_the_input_it_kept(tmp_path, monkeypatch):
    fuzz_dir = tmp_path / "fuzzsrc"
    (fuzz_dir / "corpus" / "builder").mkdir(parents=True)
    monkeypatch.setattr(fuzzing, "FUZZ", fuzz_dir)
    fake_target(tmp_path, "prefix = [a for a in sys.argv if a.startswith('-artifact_prefix=')][0].split('=', 1)[1]\n"
                          "pathlib.Path(prefix + 'crash-abc').write_bytes(b'x')\n"
                          "print('stat::number_of_executed_units: 1234'); print(ASAN); sys.exit(1)\n"
                          .replace("ASAN", repr(ASAN)))
    run = fuzzing.TargetRun("builder")
    fuzzing.fuzz(tmp_path, "builder", 1, tmp_path / "work", tmp_path / "findings", run)
    assert run.executions == 1234
    assert len(run.findings) == 1
    assert "crash-abc" in run.findings[0] and "AddressSanitizer" in run.findings[0]


def test_the_corpus_reader_reads_the_glb_the_project_writes(tmp_path):
    exe = paths.sbvh_binary(paths.BUILD, "gcc", "NoOpenMP")
    if not os.access(exe, os.X_OK):
        pytest.skip(f"{exe} not built")
    out = tmp_path / "single.glb"
    subprocess.run([exe, "generate", "single", "--out", out], check=True, capture_output=True)
    triangles = fuzz_corpus.glb_triangles(out)
    assert len(triangles) == 1 and all(len(t) == 9 for t in triangles)
    soup = fuzz_corpus.RAW_HEADER + struct.pack("<9f", *triangles[0])
    assert soup[0] & 1 and len(soup) == 6 + 36   # fuzz_input.h: raw mode, then 9 floats
