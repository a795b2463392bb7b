"""Running the sanitized build (build/asan: clang, AddressSanitizer + UndefinedBehaviorSanitizer,
CMakeLists.txt's SBVH_SANITIZE_ADDRESS) and telling a sanitizer's report from a program's own
error: the memory check (scripts/memory_check.py) and the fuzz runner (scripts/fuzz.py) share
these."""
from __future__ import annotations

import os
import re

# Every report is fatal and exits with this status, which sbvh itself never uses; leaks are
# reported at exit. Symbolized stacks need llvm-symbolizer (Debian's clang brings it).
SANITIZER_EXIT = 86
SANITIZER_ENV = {
    "ASAN_OPTIONS": f"detect_leaks=1:exitcode={SANITIZER_EXIT}:abort_on_error=0:strict_string_checks=1"
                    ":detect_stack_use_after_return=1:check_initialization_order=1",
    "UBSAN_OPTIONS": f"print_stacktrace=1:halt_on_error=1:exitcode={SANITIZER_EXIT}",
    "LSAN_OPTIONS": f"exitcode={SANITIZER_EXIT}",
}
_REPORT = re.compile(r"ERROR: (AddressSanitizer|LeakSanitizer|UndefinedBehaviorSanitizer)|runtime error: ")


def environment() -> dict[str, str]:
    """This process's environment with the sanitizers' options set."""
    return {**os.environ, **SANITIZER_ENV}


def report_in(output: str) -> str | None:
    """The first lines of a sanitizer's report in a program's output, or None."""
    m = _REPORT.search(output)
    if m is None:
        return None
    start = output.rfind("\n", 0, m.start()) + 1
    return "\n".join(output[start:].splitlines()[:30])
