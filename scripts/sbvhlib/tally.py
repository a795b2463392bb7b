"""Pass/fail bookkeeping for the checks: one line per case ('ok', 'FAIL', 'skip' or '??' for
inconclusive), then the summary line 'N passed, N failed[, N skipped]' and the exit status."""
from __future__ import annotations

from dataclasses import dataclass, field


@dataclass
class Tally:
    passed: int = 0
    failed: int = 0
    skipped: int = 0
    inconclusive: int = 0
    failures: list[str] = field(default_factory=list)
    quiet_ok: bool = False  # print failures only

    def ok(self, label: str, detail: str = "") -> None:
        self.passed += 1
        if not self.quiet_ok:
            print(f"ok   {label}" + (f": {detail}" if detail else ""), flush=True)

    def fail(self, label: str, detail: str = "") -> None:
        self.failed += 1
        self.failures.append(label)
        print(f"FAIL {label}" + (f": {detail}" if detail else ""), flush=True)

    def skip(self, label: str, why: str) -> None:
        self.skipped += 1
        print(f"skip {label}: {why}", flush=True)

    def unsure(self, label: str, why: str) -> None:
        self.inconclusive += 1
        print(f"??   {label}: {why}", flush=True)

    def record(self, label: str, problems: list[str]) -> bool:
        """ok when `problems` is empty, else FAIL with one problem per line."""
        if problems:
            self.fail(label, "".join("\n     " + p for p in problems))
            return False
        self.ok(label)
        return True

    def check(self, condition: bool, label: str, detail: str = "") -> bool:
        (self.ok if condition else self.fail)(label, detail)
        return condition

    def summary(self) -> str:
        s = f"{self.passed} passed, {self.failed} failed"
        if self.skipped:
            s += f", {self.skipped} skipped"
        if self.inconclusive:
            s += f", {self.inconclusive} inconclusive"
        return s

    def finish(self) -> int:
        print(self.summary(), flush=True)
        return 1 if self.failed else 0
