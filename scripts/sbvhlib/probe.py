"""The host-speed probe: a fixed piece of arithmetic, timed before and after every sample.

The disturbance rule (sbvhlib/disturbance.py) sees time taken away from this VM: steal, and
other processes' CPU. A host that runs the VM's CPUs slower takes nothing away, so it shows
in neither, yet it slows everything the VM runs, this loop too. On amd-epyc-2c 27 NoOpenMP
dragon builds without any steal took 3521 to 4611 ms, and a fixed C++ loop beside each
tracked them (Spearman 0.66; results/amd-epyc-2c/probe). The probe is recorded beside each
sample and summarised in the report; it does not decide which samples count."""
from __future__ import annotations

import contextlib
import time
from collections.abc import Iterator

# 14-30 ms in CPython on amd-epyc-2c (median 17): short beside a sample, long beside the clock.
ITERATIONS = 200_000


def host_probe_ms(iterations: int = ITERATIONS) -> float:
    """Wall ms of a fixed integer recurrence (a 64-bit LCG): the same work on every call."""
    start = time.perf_counter()
    x = 88172645463325252
    for _ in range(iterations):
        x = (x * 6364136223846793005 + 1442695040888963407) & 0xFFFFFFFFFFFFFFFF
    return (time.perf_counter() - start) * 1e3


@contextlib.contextmanager
def around() -> Iterator[list[float]]:
    """`with around() as probe_ms:` times the probe before and after the block into the list
    probe_ms ([before, after], ms), as every sample stores it."""
    probe_ms = [round(host_probe_ms(), 2)]
    yield probe_ms
    probe_ms.append(round(host_probe_ms(), 2))
