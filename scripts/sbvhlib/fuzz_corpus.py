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
import struct

from . import paths

MAX_SCENE_BYTES = 100_000
MAX_TRIANGLES = 300
# fuzz_input.h's header: raw floats, scale and offset unused, 32 bins, leaves 1..8, slack 0.5
# and alpha 1e-5 (the BuildParams defaults).
RAW_HEADER = bytes([1, 0, 0, 30, 7, 2])


def glb_chunks(data: bytes) -> tuple[dict, bytes]:
    magic, version, length = struct.unpack_from("<III", data, 0)
    if magic != 0x46546C67 or version != 2:
        raise ValueError("not a GLB version 2")
    offset, doc, binary = 12, None, b""
    while offset < length:
        size, kind = struct.unpack_from("<II", data, offset)
        body = data[offset + 8:offset + 8 + size]
        if kind == 0x4E4F534A:
            doc = json.loads(body)
        elif kind == 0x004E4942:
            binary = body
        offset += 8 + size
    return doc, binary


def glb_triangles(data: bytes) -> list[tuple[float, ...]]:
    """Triangles of a GLB as scene/glb_writer.cpp writes it: one mesh, one indexed primitive."""
    doc, binary = glb_chunks(data)
    prim = doc["meshes"][0]["primitives"][0]

    def accessor(i: int, fmt: str, width: int):
        a = doc["accessors"][i]
        view = doc["bufferViews"][a["bufferView"]]
        start = view.get("byteOffset", 0) + a.get("byteOffset", 0)
        return struct.unpack_from(f"<{a['count'] * width}{fmt}", binary, start)

    xyz = accessor(prim["attributes"]["POSITION"], "f", 3)
    kinds = {5121: "B", 5123: "H", 5125: "I"}
    index = accessor(prim["indices"], kinds[doc["accessors"][prim["indices"]]["componentType"]], 1)
    return [tuple(c for v in index[t:t + 3] for c in xyz[3 * v:3 * v + 3]) for t in range(0, len(index) - 2, 3)]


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
        triangles = glb_triangles(data)[:MAX_TRIANGLES]
        soups[f"{f.stem}.soup"] = RAW_HEADER + b"".join(struct.pack("<9f", *t) for t in triangles)
    refill(corpus / "scene_loader", loader)
    refill(corpus / "builder", soups)
    refill(corpus / "framing", soups)
