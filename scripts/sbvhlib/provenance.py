"""Whether new measurements may join stored ones: a stored sweep cell or instruction count is
taken again, not resumed or kept, where it was measured from other builder sources or on
another file of its scene, so that no result mixes two builders or two scenes under one name."""
from __future__ import annotations

from pathlib import Path

from . import machine
from .files import sha256_now


def measured_from_other_sources(old_git: dict | None, now_git: dict) -> str | None:
    """Why stored samples (their git_info() record) must not be mixed with new ones: other
    builder sources (machine.same_builder). None where the sources are the same, or where
    nothing can tell (then they are kept)."""
    commit = (old_git or {}).get("commit")
    if not commit or machine.same_builder(old_git, now_git) is not False:  # no commit: nothing to judge by
        return None
    dirty = " with uncommitted changes" if old_git.get("dirty") else ""
    return f"measured from other builder sources ({commit[:7]}{dirty})"


def measured_on_another_scene_file(old_sha256: str | None, now_sha256: str | None) -> str | None:
    """Why stored samples must not be mixed with new ones: another file of the scene (a real
    scene replaced, a generated one made from other parameters), which the scene's name cannot
    tell. None where the files are the same, or where either hash is unknown (a record from
    before the hash was stored is kept)."""
    if old_sha256 and now_sha256 and old_sha256 != now_sha256:
        return f"measured on another file of the scene (SHA-256 {old_sha256[:12]})"
    return None


def measured_alike(a: dict, b: dict) -> bool:
    """Whether two stored results (sweep cells, counts: records with `git` and `scene_sha256`)
    may be set against each other: known to come from the same builder sources
    (machine.same_builder), and not naming two different scene files."""
    return (bool(machine.same_builder(a.get("git"), b.get("git")))
            and measured_on_another_scene_file(a.get("scene_sha256"), b.get("scene_sha256")) is None)


def measured_apart(old: dict, now_git: dict, scene_path: Path | str) -> str | None:
    """Why a stored result (with its `git` and `scene_sha256`) cannot take new samples or stand
    for the tree as it is now; None where it can."""
    return (measured_from_other_sources(old.get("git"), now_git)
            or measured_on_another_scene_file(old.get("scene_sha256"), sha256_now(scene_path)))
