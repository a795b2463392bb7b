"""Instruction counts from callgrind's output files (valgrind --tool=callgrind), read without
callgrind_annotate: the exclusive Ir of every (object, function), summed over the per-thread
files that --separate-threads=yes writes.

Instructions are counted, not timed, so the same binary on the same input gives the same count
whatever else the machine is doing; that is what makes them usable on a shared, noisy host to
tell "more work" from "the same work, slower" (scripts/instructions.py).

The format (valgrind's docs, "Callgrind Format Specification"): `ob=`, `fl=`/`fi=`/`fe=` and
`fn=` set the current object, file and function, with names compressed as "(id) name" the first
time and "(id)" after; `cob=`/`cfi=`/`cfn=` name a callee; `calls=` is followed by one cost line
holding the call's inclusive cost, which is not the caller's own; every other cost line is
"position events..." and belongs to the current function."""
from __future__ import annotations

import collections
import os
import re
from dataclasses import dataclass
from pathlib import Path
from typing import TextIO

_NAME = re.compile(r"^\((\d+)\)(?: (.*))?$")


class CallgrindError(Exception):
    pass


def _resolve(table: dict[str, str], value: str, path: Path, n: int) -> str:
    m = _NAME.match(value)
    if not m:
        return value                  # uncompressed name
    ident, name = m.groups()
    if name is not None:
        table[ident] = name
        return name
    if ident not in table:
        raise CallgrindError(f"{path}:{n}: name ({ident}) used before it is defined")
    return table[ident]


def _open(path: Path) -> TextIO:
    """One callgrind output file to read, or CallgrindError naming it."""
    try:
        return open(path, encoding="utf-8", errors="replace")
    except OSError as e:
        raise CallgrindError(f"{path}: cannot open ({e.strerror})")


def exclusive_costs(path: Path | str, event: str = "Ir") -> collections.Counter:
    """(object, function) -> exclusive count of `event` in one callgrind output file."""
    path = Path(path)
    objects: dict[str, str] = {}
    functions: dict[str, str] = {}
    costs: collections.Counter = collections.Counter()
    positions, column = 1, None       # "positions: line" is the default
    ob = fn = "???"
    after_calls = False
    totals = None                     # the file's own total, checked against the sum below
    with _open(path) as f:
        for n, line in enumerate(f, 1):
            line = line.rstrip("\n")
            if not line or line.startswith("#"):
                continue
            c = line[0]
            if c.isdigit() or c in "+-*":
                if column is None:
                    raise CallgrindError(f"{path}:{n}: a cost line before the 'events:' line")
                if after_calls:       # the call's inclusive cost, not this function's own
                    after_calls = False
                    continue
                fields = line.split()
                if len(fields) > column:
                    costs[(ob, fn)] += int(fields[column])
                continue
            key, _, value = line.partition("=")
            if key == "ob":
                ob = _resolve(objects, value, path, n)
            elif key == "fn":
                fn = _resolve(functions, value, path, n)
            elif key == "cob":
                _resolve(objects, value, path, n)
            elif key == "cfn":
                _resolve(functions, value, path, n)
            elif key == "calls":
                after_calls = True
            elif line.startswith("events:"):
                names = line.split(":", 1)[1].split()
                if event not in names:
                    raise CallgrindError(f"{path}:{n}: no {event} among the events ({' '.join(names)})")
                column = positions + names.index(event)
            elif line.startswith(("summary:", "totals:")):
                if column is None:
                    raise CallgrindError(f"{path}:{n}: a total before the 'events:' line")
                fields = line.split(":", 1)[1].split()
                totals = int(fields[column - positions]) if len(fields) > column - positions else 0
            elif line.startswith("positions:"):
                positions = len(line.split(":", 1)[1].split())
                if column is not None:
                    raise CallgrindError(f"{path}:{n}: 'positions:' after 'events:'")
    if column is None:
        raise CallgrindError(f"{path}: not a callgrind output file (no 'events:' line)")
    if totals is not None and totals != sum(costs.values()):
        raise CallgrindError(f"{path}: its cost lines add up to {sum(costs.values())} {event}, "
                             f"its total says {totals} (a format this reader does not know)")
    return costs


def process_costs(out_file: Path | str, event: str = "Ir") -> collections.Counter:
    """(object, function) -> exclusive count summed over every thread of one run whose
    --callgrind-out-file was `out_file` (with --separate-threads=yes callgrind writes
    `out_file-01`, `out_file-02`, ..., and may leave `out_file` itself empty)."""
    out_file = Path(out_file)
    parts = sorted(out_file.parent.glob(out_file.name + "-*"))
    if out_file.exists() and out_file.stat().st_size:
        parts.append(out_file)
    if not parts:
        raise CallgrindError(f"{out_file}: callgrind wrote no output file")
    total: collections.Counter = collections.Counter()
    for p in parts:
        total.update(exclusive_costs(p, event))
    return total


@dataclass
class AddressCosts:
    """Ir by instruction address in one binary, from a file written with --dump-instr=yes,
    --dump-line=no and --compress-pos=no (positions are offsets in their object)."""
    total: int                                   # the file's total
    own: collections.Counter                     # the binary's own instructions, by address
    calls_out: collections.Counter               # its calls into other objects, inclusive, by call site
    calls_out_by_callee: collections.Counter     # the same, by (object file name, function) called


def address_costs(path: Path | str, binary: Path | str) -> AddressCosts:
    """`binary`'s instructions by address. A call from it into another object counts at its
    call site, inclusively, unless that callee calls back into the binary (libc's start-up,
    whose arc holds everything collected): those are the stack above the collected code."""
    path = Path(path)
    objects: dict[str, str] = {}
    functions: dict[str, str] = {}
    own: collections.Counter = collections.Counter()
    arcs: list[tuple[int, tuple[str, str], int]] = []
    callees: dict[tuple[str, str], set] = collections.defaultdict(set)  # another object's calls
    calls_binary: set = set()
    ob = fn = cob = cfn = ""
    in_call = False
    total = None
    names = {str(binary), os.path.realpath(binary)}
    with _open(path) as f:
        for n, line in enumerate(f, 1):
            key, _, value = line.rstrip("\n").partition("=")
            if key == "ob":
                ob = _resolve(objects, value, path, n)
            elif key == "cob":
                cob = _resolve(objects, value, path, n)
            elif key == "cfn":
                cfn = _resolve(functions, value, path, n)
            elif key == "fn":
                fn, cob = _resolve(functions, value, path, n), ""
            elif key == "calls":
                in_call = True
            elif line.startswith(("summary:", "totals:")):
                total = int(line.split()[1])
            elif line[:1].isdigit():
                parts = line.split()
                if len(parts) < 2:
                    continue
                addr, cost = int(parts[0], 0), int(parts[1])
                in_binary = ob in names
                if in_call:
                    callee = (cob or ob, cfn)
                    if in_binary and callee[0] not in names:
                        arcs.append((addr, callee, cost))
                    elif not in_binary:
                        if callee[0] in names:
                            calls_binary.add((ob, fn))
                        else:
                            callees[(ob, fn)].add(callee)
                    in_call, cob = False, ""
                elif in_binary:
                    own[addr] += cost
    if total is None:
        raise CallgrindError(f"{path}: no summary line (callgrind did not finish?)")
    # Every other object's function that calls into the binary, directly or through others.
    back = set(calls_binary)
    grew = True
    while grew:
        grew = False
        for caller, called in callees.items():
            if caller not in back and called & back:
                back.add(caller)
                grew = True
    calls_out: collections.Counter = collections.Counter()
    by_callee: collections.Counter = collections.Counter()
    for addr, callee, cost in arcs:
        if callee not in back:
            calls_out[addr] += cost
            by_callee[(os.path.basename(callee[0]), callee[1])] += cost
    return AddressCosts(total, own, calls_out, by_callee)
