"""Two arms measured in interleaved rounds, as the sweep measures cells (scripts/ab_compare.py,
scripts/ceiling.py): each round takes one sample of each arm, in an order drawn afresh from a
seeded generator, and measures a disturbed sample again, at most RETRIES times a round. The
rounds live in a state dict (`state["rounds"]`) that the caller writes after every round, so an
interrupted run resumes with the same orders. A sample that says the host runs slowed
(host_speed.Guard) stops the run before its round is stored, as it stops the sweep."""
from __future__ import annotations

import json
import random
import sys
from typing import Callable

from .files import read_json
from .host_speed import Slowed
from .provenance import measured_on_another_scene_file

RETRIES = 2


def timed_reps(report: dict) -> list[dict]:
    """An `sbvh build --json` report's timed reps, warm-ups left out."""
    return [r for r in report.get("rep_usage", []) if not r.get("warmup")]


def resume_or_start(out: str, fresh: dict, keys: tuple[str, ...], tool: str, defaults: dict | None = None) -> dict:
    """The stored state at `out` to resume, or `fresh` where there is none; refused where any
    of `keys` (what decides what a sample measures: binaries, scene, settings) differs from
    fresh, or the scene file's SHA-256 does (where both name one), so that no run mixes the
    rounds of two measurements. `defaults`: what a key meant in a file written before it was
    recorded."""
    state = read_json(out)
    if state is None:
        return fresh
    again = "give another --out (or --label), or remove it to start again"
    for key in keys:
        held = state.get(key, (defaults or {}).get(key))
        if held != fresh[key]:
            raise SystemExit(f"{tool}: {out} holds rounds measured with {key}={held!r}, not "
                             f"{fresh[key]!r}; {again}")
    why = measured_on_another_scene_file(state.get("scene_sha256"), fresh.get("scene_sha256"))
    if why:
        raise SystemExit(f"{tool}: {out} holds rounds {why}; {again}")
    return state


def usage_totals(timed: list[dict]) -> dict:
    """CPU, steal and other processes' CPU (ms) summed over a sample's timed reps."""
    return {k: sum(r.get(k) or 0 for r in timed) for k in ("cpu_ms", "steal_ms", "foreign_cpu_ms")}


def run_rounds(state: dict, arms: tuple[str, str], sample: Callable[[str], dict], rounds: int, seed: int,
               after_round: Callable[[dict], None]) -> None:
    """Rounds until state holds `rounds` of them; sample(arm) returns a dict with at least
    `value` and `disturbed`; after_round(state) runs after each (to judge and write it)."""
    rng = random.Random(seed)
    for _ in state["rounds"]:  # the same order of arms on resuming
        rng.random()
    while len(state["rounds"]) < rounds:
        order = list(arms) if rng.random() < 0.5 else list(reversed(arms))
        samples: dict[str, list[dict]] = {}
        for arm in order:
            for attempt in range(RETRIES + 1):
                s = sample(arm)
                s["attempt"] = attempt
                samples.setdefault(arm, []).append(s)
                if not s["disturbed"]:
                    break
        state["rounds"].append({"order": order, "samples": samples})
        after_round(state)


def valid_values(state: dict, arm: str) -> list[float]:
    """The values of an arm's undisturbed samples, over every round."""
    return [s["value"] for r in state["rounds"] for s in r["samples"][arm] if not s["disturbed"]]


def paired_values(state: dict, arms: tuple[str, str]) -> tuple[list[float], list[float]]:
    """Each round's undisturbed value of either arm (the last, where a disturbed sample was
    measured again), for the rounds that have one of both: pairs in round order."""
    x, y = [], []
    for r in state["rounds"]:
        got = [[s["value"] for s in r["samples"][arm] if not s["disturbed"]] for arm in arms]
        if got[0] and got[1]:
            x.append(got[0][-1])
            y.append(got[1][-1])
    return x, y


def measure(state: dict, arms: tuple[str, str], sample: Callable[[str], dict], rounds: int, seed: int,
            after_round: Callable[[dict], None], tool: str, summary: tuple[str, ...], differs: str) -> int:
    """run_rounds, then the tool's summary (state's `summary` keys as JSON on stdout) and its
    exit status: 3 where a sample found the host slowed (host_speed.Slowed; the round it was
    in is not kept, so the same command resumes there), 1 where the arms' trees differ
    (state["same_tree"] false; `differs` says so), else 0."""
    try:
        run_rounds(state, arms, sample, rounds, seed, after_round)
    except Slowed as slowed:
        print(f"{slowed} {tool} stops here and does not keep this round ({len(state['rounds'])} stored): run the "
              f"same command again on a steady host to resume, or with --slow-host-ok to measure anyway.",
              file=sys.stderr)
        return 3
    judged = [s["host_speed"] for r in state["rounds"] for arm in r["samples"].values() for s in arm
              if s.get("host_speed") is not None]
    if judged:
        print(f"{tool}: host speed: {len(judged)} base samples at 1 thread at {min(judged):.2f}-{max(judged):.2f}x "
              f"their median in this machine's other result sets", file=sys.stderr)
    else:
        print(f"{tool}: host speed not checked: no sample was the base at 1 thread on a scene file that this "
              f"machine's other result sets hold (sbvhlib/host_speed.py); compare the samples' probe_ms", file=sys.stderr)
    print(json.dumps({k: state[k] for k in summary}, indent=1))
    if not state["same_tree"]:
        print(f"{tool}: {differs}", file=sys.stderr)
        return 1
    return 0
