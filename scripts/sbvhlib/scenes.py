"""The scenes: scenes/manifest.json (generated and shared scenes, with cameras), the paper's
scenes of scenes/fetch.json, and the scene sets the checks run on."""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from . import paths
from .files import read_json


class ManifestError(Exception):
    pass


@dataclass(frozen=True)
class Scene:
    name: str
    path: Path | None              # absolute; None for a paper scene not fetched yet
    source: str                    # generated, shared, fetch, or file (a path given directly)
    triangles: int | None = None
    camera: dict | None = field(default=None, compare=False)  # {eye, target, up, fov_deg}; None: automatic
    in_manifest: bool = False      # sbvh render can take its camera with --manifest
    paper_name: str | None = None
    on_demand: bool = False        # generated only where named (scripts/scenes.py generate --only)

    @property
    def available(self) -> bool:
        return self.path is not None and self.path.is_file()

    def missing_hint(self) -> str:
        if self.on_demand:
            return f"run `python3 scripts/scenes.py generate --only {self.name}` (or `make large`)"
        return {"generated": "run `make scenes`", "shared": f"{paths.SHARED_SCENES} is absent on this machine",
                "fetch": "run `make fetch-scenes`"}.get(self.source, "file absent")


def load_manifest(path: Path | str = paths.MANIFEST) -> dict[str, Any]:
    data = read_json(path)
    if data is None:
        raise ManifestError(f"{path}: missing or not JSON")
    names = [s["name"] for s in data.get("scenes", [])]
    dupes = sorted({n for n in names if names.count(n) > 1})
    if dupes:
        raise ManifestError(f"{path}: scene names used twice: {', '.join(dupes)}")
    return data


def _manifest_path(relative: str) -> Path:
    """A manifest path: shared scenes are written as ../shared/scenes/...; they follow
    paths.SHARED_SCENES, so that $SBVH_SHARED_SCENES moves them."""
    prefix = "../shared/scenes/"
    if relative.startswith(prefix):
        return paths.SHARED_SCENES / relative[len(prefix):]
    return (paths.ROOT / relative).resolve()


def catalog(manifest: Path | str = paths.MANIFEST, fetch_config: Path | str = paths.FETCH_CONFIG) -> dict[str, Scene]:
    """name -> Scene for every scene the manifest or scenes/fetch.json names. Fetched scenes
    take their path and camera from fetch.json."""
    out: dict[str, Scene] = {}
    for s in load_manifest(manifest).get("scenes", []):
        out[s["name"]] = Scene(s["name"], _manifest_path(s["path"]) if s.get("path") else None, s.get("source", "file"),
                               s.get("triangles"), s.get("camera"), True, on_demand=bool(s.get("on_demand")))
    for s in (read_json(fetch_config) or {}).get("scenes", []):
        old = out.get(s["name"])
        out[s["name"]] = Scene(
            s["name"], (paths.ROOT / s["out"]).resolve() if s.get("out") else (old.path if old else None), "fetch",
            (old.triangles if old else None) or s.get("paper_triangles"), (old.camera if old else None) or s.get("camera"),
            bool(old and old.in_manifest), s.get("title"))
    return out


def resolve(names: list[str], known: dict[str, Scene] | None = None) -> tuple[list[Scene], list[tuple[str, str]]]:
    """Scenes by catalog name or file path; returns (available scenes, [(name, why skipped)])."""
    known = known if known is not None else catalog()
    found, skipped = [], []
    for n in names:
        if n in known:
            sc = known[n]
        elif Path(n).is_file():
            p = Path(n).resolve()
            same = [s for s in known.values() if s.path is not None and s.path == p]
            sc = same[0] if same else Scene(p.stem, p, "file")
        else:
            skipped.append((n, "not a scene of scenes/manifest.json or scenes/fetch.json, nor a file"))
            continue
        if not sc.available:
            skipped.append((n, sc.missing_hint()))
            continue
        found.append(sc)
    return found, skipped


# The checks' scenes: small generated ones that cover the stiff cases, then every shared scene.
CHECK_GENERATED = ("interior-10k", "hairball-10k", "spanning", "mixed_scales", "copies", "far_collapsed")


def check_scenes(known: dict[str, Scene] | None = None) -> tuple[list[Scene], list[Scene], str | None]:
    """(generated, shared, note): the check scenes, and a note when the shared ones are absent."""
    known = known if known is not None else catalog()
    generated = [known[n] for n in CHECK_GENERATED]
    shared = [s for s in known.values() if s.source == "shared"]
    if not paths.SHARED_SCENES.is_dir():
        return generated, [], f"{paths.SHARED_SCENES} absent: skipping the real scenes, checking generated ones only"
    return generated, [s for s in shared if s.available], None


def named_or_check_scenes(names: list[str] | None, known: dict[str, Scene] | None = None) -> list[Scene]:
    """The scenes `names` gives, else the check scenes (check_scenes): what the checks that take
    --scenes run on. Prints each name it skips and the note of absent shared scenes."""
    known = known if known is not None else catalog()
    if names:
        found, skipped = resolve(names, known)
        for n, why in skipped:
            print(f"skip scene {n}: {why}")
        return found
    generated, shared, note = check_scenes(known)
    if note:
        print(f"note: {note}")
    return generated + shared
