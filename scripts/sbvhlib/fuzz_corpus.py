"""The fuzz targets' seed corpus (fuzz/corpus/<target>/), from the generated scenes and the scene
loader tests' good and bad files, so that fuzzing starts from inputs that reach deep
(scripts/fuzz_corpus.py is the command):

- scene_loader: the GLB and glTF files the loader tests write (build/<c>/tests/tmp/scene_loader,
  after `ctest -R SceneLoader`), a glTF's external .bin embedded as a data: URI (the fuzz target
  reads no files), and the generated scenes; each of at most 100 KB.
- builder, framing: the triangles of each of those generated scenes (the first 300; the stiff
  property of a scene is its scale, offset or shape, which they keep), in fuzz/fuzz_input.h's
  raw layout: a 6-byte header (mode 1: raw floats; the default parameters) and 9 floats a
  triangle."""
from __future__ import annotations

import base64
import json
import pathlib

import numpy as np

from . import meshconv, paths

MAX_SCENE_BYTES = 100_000
MAX_TRIANGLES = 300
# fuzz_input.h's header: raw floats, scale and offset unused, 32 bins, leaves 1..8, slack 0.5
# and alpha 1e-5 (the BuildParams defaults).
RAW_HEADER = bytes([1, 0, 0, 30, 7, 2])


def glb_triangles(path: pathlib.Path) -> np.ndarray:
    """The triangles of a generated scene's GLB, 9 floats a row (meshconv.read_glb reads it)."""
    pos, idx = meshconv.read_glb(path)
    return pos[idx].reshape(-1, 9)


def embedded_gltf(path: pathlib.Path) -> bytes:
    """A .gltf with its external buffers as data: URIs; one whose buffer is missing stays as it is."""
    doc = json.loads(path.read_text())
    for buf in doc.get("buffers", []):
        uri = buf.get("uri", "")
        if uri and not uri.startswith("data:") and (path.parent / uri).exists():
            blob = (path.parent / uri).read_bytes()
            buf["uri"] = "data:application/octet-stream;base64," + base64.b64encode(blob).decode()
    return json.dumps(doc, separators=(",", ":")).encode()


def refill(folder: pathlib.Path, files: dict[str, bytes]) -> None:
    folder.mkdir(parents=True, exist_ok=True)
    for old in folder.iterdir():
        old.unlink()
    for name, data in sorted(files.items()):
        (folder / name).write_bytes(data)
    print(f"{paths.relative_to_root(folder)}: {len(files)} files, {sum(map(len, files.values())):,} bytes")


def write(scenes: pathlib.Path, loader_files: pathlib.Path, corpus: pathlib.Path = paths.ROOT / "fuzz" / "corpus") -> None:
    """Rewrite corpus/<target>/ for every target from the two folders."""
    loader, soups = {}, {}
    for f in sorted(loader_files.iterdir()):
        if f.stat().st_size > MAX_SCENE_BYTES:   # the 4 MB node chain of the stack test
            continue
        if f.suffix == ".glb":
            loader[f.name] = f.read_bytes()
        elif f.suffix == ".gltf":
            loader[f.name] = embedded_gltf(f)
    for f in sorted(scenes.glob("*.glb")):
        data = f.read_bytes()
        if len(data) > MAX_SCENE_BYTES:
            continue
        loader[f"scene-{f.name}"] = data
        soups[f"{f.stem}.soup"] = RAW_HEADER + glb_triangles(f)[:MAX_TRIANGLES].astype("<f4").tobytes()
    refill(corpus / "scene_loader", loader)
    refill(corpus / "builder", soups)
    refill(corpus / "framing", soups)
