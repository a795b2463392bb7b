"""What a result set rests on: its folder, the project commit(s) its builders were built at,
when its samples were taken, and whether the builder has changed since. REPORT.md's first
screen names it beside every verdict, so that a reader can tell an old measurement from a
current one without reading on."""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from . import paths
from .machine import BUILDER_SOURCES, command_output


@dataclass
class Basis:
    folder: str                 # results/<machine>/<preset>
    commits: list[str]          # the project commits its cells were measured at, in full
    dirty: bool                 # any cell measured from a tree with uncommitted changes
    first: str | None           # the first and last sample's date (YYYY-MM-DD)
    last: str | None
    builder_changes: int | None  # commits since that touch the builder's sources (None: git cannot tell)

    def short(self) -> str:
        """`results/m/p` at abc1234, 2026-12-01..2026-12-03: the words of a table cell."""
        at = ", ".join(c[:7] for c in self.commits) or "?"
        when = "" if not self.first else (f", {self.first}" if self.first == self.last else f", {self.first}..{self.last}")
        return f"`{self.folder}` at {at}{' (dirty)' if self.dirty else ''}{when}"

    def staleness(self) -> str | None:
        """A sentence where the builder has changed since the set was measured, else None."""
        if not self.builder_changes:
            return None
        n = self.builder_changes
        return (f"`{self.folder}` was measured at {', '.join(c[:7] for c in self.commits)}; {n} commit{'s' * (n != 1)} "
                f"since then change the builder's sources ({', '.join(BUILDER_SOURCES)}), so its times are of an older builder")


def builder_changes_since(commit: str, root: str | Path = paths.ROOT) -> int | None:
    """How many commits after `commit` up to HEAD touch the builder's sources; None where git
    or the commit is not at hand (a results folder copied from elsewhere)."""
    out = command_output(["git", "--no-optional-locks", "rev-list", "--count", f"{commit}..HEAD", "--", *BUILDER_SOURCES],
                         cwd=root)
    return int(out) if out and out.isdigit() else None


def basis(name: str, preset: str, cells: list[dict], root: str | Path = paths.ROOT) -> Basis:
    """The Basis of one machine's result set from its cells (each records `git` and its samples'
    `started`)."""
    gits = [c.get("git") or {} for c in cells]
    commits = sorted({g["commit"] for g in gits if g.get("commit")})
    days = sorted(s["started"][:10] for c in cells for s in c.get("samples", []) if s.get("started"))
    changes = [builder_changes_since(c, root) for c in commits]
    known = [n for n in changes if n is not None]
    return Basis(folder=f"results/{name}/{preset}", commits=commits, dirty=any(g.get("dirty") for g in gits),
                 first=days[0] if days else None, last=days[-1] if days else None,
                 builder_changes=min(known) if known and len(known) == len(changes) else None)
