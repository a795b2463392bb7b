"""When the machine disturbed a timed rep: the one rule the sweep, the paired tools
(ab_compare.py, ceiling.py) and the model's traced builds judge their samples by."""
from __future__ import annotations

# A rep is disturbed when the hypervisor stole more than STEAL of its wall time (summed over
# the machine's CPUs), other processes used more than FOREIGN of one CPU over it, or, in a
# 1-thread cell, its wall time exceeds its CPU time by more than OFF_CPU; each with a floor
# of a few jiffies, /proc/stat's resolution (10 ms per CPU).
DISTURBED = {"steal": 0.05, "steal_floor_ms": 20.0, "foreign": 0.10, "foreign_floor_ms": 30.0,
             "off_cpu": 0.10, "off_cpu_floor_ms": 20.0}


def rep_disturbance(rep: dict, threads: int) -> list[str]:
    """Why the machine disturbed one timed rep (empty: it did not)."""
    why = []
    wall = rep.get("wall_ms") or 0.0
    steal, foreign = rep.get("steal_ms"), rep.get("foreign_cpu_ms")
    if steal is not None and steal > max(DISTURBED["steal"] * wall, DISTURBED["steal_floor_ms"]):
        why.append(f"steal {steal:.0f} ms")
    if foreign is not None and foreign > max(DISTURBED["foreign"] * wall, DISTURBED["foreign_floor_ms"]):
        why.append(f"other processes {foreign:.0f} ms of CPU")
    cpu = rep.get("cpu_ms")
    if threads == 1 and cpu is not None and wall - cpu > max(DISTURBED["off_cpu"] * wall, DISTURBED["off_cpu_floor_ms"]):
        why.append(f"off the CPU {wall - cpu:.0f} ms")
    return why
