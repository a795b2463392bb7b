"""Code-layout guards on the built x86-64 binaries: a hot function's speed must not depend on how
deep the stack happens to be when it is called.

chop_reference (base/sbvh/reference.cpp) keeps a box of doubles on the stack and the compilers
move it in 16-byte pairs. A pair at 8 mod 16 straddles two cache lines in one stack depth of
four, and which depth a call gets depends on the variant's OpenMP call chain: with hi[] at 8 mod
16, clang's Taskloop built hairball-200k 1.24x slower than Tasks at 2 threads, for the same calls
(f81259a). Aligned moves (movaps, movapd) cannot straddle a line, so the guard is that no
unaligned 16-byte move touches the stack there. Its body is chop_along<axis>, which gcc keeps
out of line and clang inlines, so the guard reads every function of that family."""
from __future__ import annotations

import platform
import re
import shutil
import subprocess

import pytest

from conftest import real_binary
from sbvhlib import registry

# Each hot function with the functions it is built from, by demangled name up to the arguments.
HOT_FUNCTIONS = {"sbvh::chop_reference": re.compile(
    r"^(?:void )?sbvh::(?:chop_reference|\(anonymous namespace\)::chop_along<\d>)\(")}
COMPILERS = ["gcc", "clang"]

# An unaligned 16- or 32-byte move, either way, with a stack address (rsp or rbp based).
_STACK = r"(?:-?0x[0-9a-f]+)?\(%r[sb]p(?:,[^)]*)?\)"
UNALIGNED_STACK_MOVE = re.compile(
    rf"\b(?:v?movup[sd]|v?movdqu(?:8|16|32|64)?)\s+(?:%[xyz]mm\d+,\s*{_STACK}|{_STACK},\s*%[xyz]mm\d+)")

pytestmark = pytest.mark.skipif(platform.machine() not in ("x86_64", "AMD64") or not shutil.which("objdump")
                                or not shutil.which("nm"), reason="needs x86-64 and binutils (objdump, nm)")


def function_code(exe, name: str, pattern: re.Pattern) -> list[str]:
    """The disassembled instructions of every function of `exe` whose demangled name matches
    `pattern` (raises if there is none)."""
    symbols = subprocess.run(["nm", "--defined-only", str(exe)], capture_output=True, text=True, check=True).stdout
    names = subprocess.run(["c++filt"], input=symbols, capture_output=True, text=True, check=True).stdout
    mangled = [raw.split()[-1] for raw, plain in zip(symbols.splitlines(), names.splitlines())
               if pattern.match(plain.split(" ", 2)[-1])]
    if not mangled:
        raise LookupError(f"{exe}: no function {name}")
    lines = []
    for symbol in mangled:
        out = subprocess.run(["objdump", "-d", "--no-show-raw-insn", f"--disassemble={symbol}", str(exe)],
                             capture_output=True, text=True, check=True).stdout
        lines += [line for line in out.splitlines() if re.match(r"\s+[0-9a-f]+:\s", line)]
    return lines


def unaligned_stack_moves(exe, name: str, pattern: re.Pattern) -> list[str]:
    return [line.strip() for line in function_code(exe, name, pattern) if UNALIGNED_STACK_MOVE.search(line)]


def test_the_pattern_finds_the_store_that_split_a_cache_line():
    # The instruction clang emitted before f81259a, and the aligned ones it emits since.
    assert UNALIGNED_STACK_MOVE.search("   85574:\tmovupd %xmm0,0x28(%rsp)")
    assert UNALIGNED_STACK_MOVE.search("   85574:\tmovups 0x28(%rsp),%xmm3")
    assert UNALIGNED_STACK_MOVE.search("   85574:\tvmovupd %ymm1,-0x48(%rbp)")
    assert not UNALIGNED_STACK_MOVE.search("   85574:\tmovapd %xmm0,0x30(%rsp)")
    assert not UNALIGNED_STACK_MOVE.search("   853d2:\tmovups 0x56ca7(%rip),%xmm0")
    assert not UNALIGNED_STACK_MOVE.search("   853f8:\tmovups %xmm0,(%rdi)")


@pytest.mark.parametrize("compiler", COMPILERS)
def test_hot_functions_move_nothing_unaligned_on_the_stack(compiler):
    binaries = [(v, real_binary(compiler, v)) for v in registry.names()]
    binaries = [(v, exe) for v, exe in binaries if exe]
    if not binaries:
        pytest.skip(f"no {compiler} build (make build)")
    found = {}
    for variant, exe in binaries:
        for function, pattern in HOT_FUNCTIONS.items():
            moves = unaligned_stack_moves(exe, function, pattern)
            if moves:
                found[f"{variant} {function}"] = moves
    assert not found, f"{compiler}: unaligned 16-byte stack moves in hot code (see this file's docstring): {found}"


@pytest.mark.parametrize("compiler", ["gcc", "clang"])
def test_timed_binaries_carry_no_internal_checks(compiler):
    """SBVH_DCHECK is compiled only into the test builds (base/util/check.h): no variant's timed
    binary may reach util::check_failed, which every check that is compiled in calls."""
    if not shutil.which("nm"):
        pytest.skip("no nm")
    built = [v for v in registry.names() if real_binary(compiler, v)]
    if not built:
        pytest.skip(f"no {compiler} build")
    for v in built:
        p = subprocess.run(["nm", "-C", str(real_binary(compiler, v))], capture_output=True, text=True, check=True)
        assert "util::check_failed" not in p.stdout, f"{compiler} sbvh-{v} has internal checks compiled in"
