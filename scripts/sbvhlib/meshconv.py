"""Triangle soups from OBJ and PLY, written as geometry-only GLB (glTF 2.0 binary: one
mesh, one primitive, float32 POSITION and uint32 indices), which the project's loader reads.

Only what ambient occlusion needs is kept: positions and triangles. Polygons are split as
fans; OBJ's negative (relative) indices and v/vt/vn references are understood; PLY may be
ascii or binary, either byte order."""
from __future__ import annotations

import array
import json
import math
import os
import struct
import sys
from collections.abc import Callable, Iterable
from pathlib import Path

import numpy as np


class MeshError(Exception):
    pass


# ---------------------------------------------------------------- OBJ

def _finite_xyz(words, where):
    """Three finite floats from the words of a vertex line or record."""
    try:
        xyz = tuple(float(w) for w in words)
    except ValueError:
        raise MeshError(f"{where}: a coordinate is not a number: {b' '.join(words).decode(errors='replace')!r}") from None
    if not all(math.isfinite(c) for c in xyz):
        raise MeshError(f"{where}: a coordinate is not finite: {xyz}")
    return xyz


def _fan(refs, where):
    """The triangles of a polygon's vertex indices, as a fan; a polygon needs 3 or more."""
    if len(refs) < 3:
        raise MeshError(f"{where}: a face needs at least 3 vertices, this one has {len(refs)}")
    return [t for k in range(1, len(refs) - 1) for t in (refs[0], refs[k], refs[k + 1])]


def read_obj(path: str | Path, progress: Callable[[int, int], None] | None = None) -> tuple[np.ndarray, np.ndarray, int]:
    """(positions float32 (n, 3), indices uint32 (m, 3), number of objects/groups). A line that
    cannot be read is a MeshError that names the file and the line."""
    verts = array.array("f")
    idx = array.array("I")
    nverts = 0
    groups = 0
    size = os.path.getsize(path)
    done = 0
    next_report = 64 << 20
    with open(path, "rb") as f:
        for lineno, line in enumerate(f, 1):
            done += len(line)
            if progress and done >= next_report:
                progress(done, size)
                next_report += 64 << 20
            where = f"{path}:{lineno}"
            if line.startswith(b"v "):
                parts = line.split()
                if len(parts) < 4:
                    raise MeshError(f"{where}: vertex with fewer than 3 coordinates")
                verts.extend(_finite_xyz(parts[1:4], where))
                nverts += 1
            elif line.startswith(b"f "):
                refs = []
                for p in line.split()[1:]:
                    s = p.split(b"/", 1)[0]
                    try:
                        i = int(s)
                    except ValueError:
                        raise MeshError(f"{where}: face refers to {s.decode(errors='replace')!r}, not a vertex "
                                        f"number") from None
                    i = nverts + i if i < 0 else i - 1
                    if i < 0 or i >= nverts:
                        raise MeshError(f"{where}: face refers to vertex {s.decode()} of {nverts}")
                    refs.append(i)
                idx.extend(_fan(refs, where))
            elif line.startswith((b"o ", b"g ")):
                groups += 1
    pos = np.frombuffer(verts, dtype=np.float32).reshape(-1, 3)
    tri = np.frombuffer(idx, dtype=np.uint32).reshape(-1, 3)
    return pos, tri, groups


# ---------------------------------------------------------------- PLY

PLY_TYPES = {"char": "i1", "int8": "i1", "uchar": "u1", "uint8": "u1", "short": "i2", "int16": "i2",
             "ushort": "u2", "uint16": "u2", "int": "i4", "int32": "i4", "uint": "u4", "uint32": "u4",
             "float": "f4", "float32": "f4", "double": "f8", "float64": "f8"}
PLY_INDEX_TYPES = {"i1", "u1", "i2", "u2", "i4", "u4"}


def _ply_type(word, where):
    t = PLY_TYPES.get(word.decode(errors="replace"))
    if t is None:
        raise MeshError(f"{where}: unknown PLY property type {word.decode(errors='replace')!r}")
    return t


def _ply_header(f, path):
    """(format, elements, lines the header took); each element {name, count, props}."""
    if f.readline().strip() != b"ply":
        raise MeshError(f"{path}:1: not a PLY file (no 'ply' line)")
    fmt = None
    elements = []
    lineno = 1
    while True:
        line = f.readline()
        lineno += 1
        where = f"{path}:{lineno}"
        if not line:
            raise MeshError(f"{where}: PLY header without end_header")
        w = line.split()
        if not w or w[0] in (b"comment", b"obj_info"):
            continue
        if w[0] == b"format" and len(w) >= 2:
            fmt = w[1].decode(errors="replace")
        elif w[0] == b"element" and len(w) == 3:
            try:
                count = int(w[2])
            except ValueError:
                count = -1
            if count < 0:
                raise MeshError(f"{where}: element {w[1].decode(errors='replace')!r} has no count")
            elements.append({"name": w[1].decode(errors="replace"), "count": count, "props": [], "line": lineno})
        elif w[0] == b"property" and elements and (len(w) == 5 if w[1:2] == [b"list"] else len(w) == 3):
            if w[1] == b"list":
                ct, it = _ply_type(w[2], where), _ply_type(w[3], where)
                if ct not in PLY_INDEX_TYPES or it not in PLY_INDEX_TYPES:
                    raise MeshError(f"{where}: a list's count and items must be integers")
                elements[-1]["props"].append(("list", w[4].decode(errors="replace"), ct, it))
            else:
                elements[-1]["props"].append(("scalar", w[2].decode(errors="replace"), _ply_type(w[1], where)))
        elif w[0] == b"end_header":
            break
        else:
            raise MeshError(f"{where}: not a PLY header line: {line.strip().decode(errors='replace')!r}")
    if fmt not in ("ascii", "binary_little_endian", "binary_big_endian"):
        raise MeshError(f"{path}: unknown PLY format {fmt}")
    for el in elements:
        names = [p[1] for p in el["props"]]
        if len(set(names)) != len(names):
            raise MeshError(f"{path}:{el['line']}: element {el['name']!r} names a property twice")
        if el["name"] == "vertex" and not {"x", "y", "z"} <= {p[1] for p in el["props"] if p[0] == "scalar"}:
            raise MeshError(f"{path}:{el['line']}: the vertex element lacks an x, y or z property")
        if el["name"] == "face" and [p[0] for p in el["props"]].count("list") != 1:
            raise MeshError(f"{path}:{el['line']}: the face element needs one list property (its vertex indices)")
    return fmt, elements, lineno


def _ply_ascii(f, path, elements, lineno):
    pos = tri = None
    for el in elements:
        props = el["props"]
        names = [p[1] for p in props]
        rows_pos, out = [], array.array("I")
        for _ in range(el["count"]):
            line = f.readline()
            lineno += 1
            where = f"{path}:{lineno}"
            if not line:
                raise MeshError(f"{where}: the file ends inside element {el['name']!r} ({el['count']} records)")
            words, k, rec = line.split(), 0, {}
            try:
                for p in props:   # scalars take one word, a list its count and then that many
                    if p[0] == "scalar":
                        rec[p[1]] = words[k]
                        k += 1
                    else:
                        n = int(words[k])
                        rec[p[1]] = [int(x) for x in words[k + 1:k + 1 + n]]
                        if n < 0 or len(rec[p[1]]) != n:
                            raise IndexError
                        k += 1 + n
            except (IndexError, ValueError):
                raise MeshError(f"{where}: a {el['name']} record that does not match the header: "
                                f"{line.strip().decode(errors='replace')!r}") from None
            if el["name"] == "vertex":
                rows_pos.append(_finite_xyz([rec["x"], rec["y"], rec["z"]], where))
            elif el["name"] == "face":
                refs = next(rec[nm] for nm, p in zip(names, props) if p[0] == "list")
                if any(r < 0 for r in refs):
                    raise MeshError(f"{where}: a face refers to a negative vertex index")
                out.extend(_fan(refs, where))
        if el["name"] == "vertex":
            pos = np.array(rows_pos, dtype=np.float32).reshape(-1, 3)
        elif el["name"] == "face":
            tri = np.frombuffer(out, dtype=np.uint32).reshape(-1, 3)
    return pos, tri


def _read_exactly(f, n, path, what):
    """n bytes, or a MeshError where the file has fewer left (checked first, so that a count in a
    broken header never asks for more memory than the file holds)."""
    left = os.fstat(f.fileno()).st_size - f.tell()
    if n > left:
        raise MeshError(f"{path}: the file ends inside {what} ({left} of {n} bytes)")
    return f.read(n)


def _ply_binary(f, path, elements, bo):
    pos = tri = None
    for el in elements:
        if all(p[0] == "scalar" for p in el["props"]):
            dt = np.dtype([(p[1], bo + p[2]) for p in el["props"]])
            raw = np.frombuffer(_read_exactly(f, dt.itemsize * el["count"], path, f"element {el['name']!r}"),
                                dtype=dt, count=el["count"])
            if el["name"] == "vertex":
                pos = np.stack([raw["x"], raw["y"], raw["z"]], axis=1).astype(np.float32)
                bad = np.flatnonzero(~np.isfinite(pos).all(axis=1))
                if len(bad):
                    raise MeshError(f"{path}: vertex {int(bad[0])} has a coordinate that is not finite")
            continue
        if el["name"] != "face" or len(el["props"]) != 1:
            raise MeshError(f"{path}:{el['line']}: PLY element {el['name']} with list properties is not supported")
        _, _, ct, it = el["props"][0]
        cdt, idt = np.dtype(bo + ct), np.dtype(bo + it)
        # Fast path: every face a triangle.
        rec = np.dtype([("n", cdt), ("i", idt, 3)])
        start = f.tell()
        left = os.fstat(f.fileno()).st_size - start
        raw = f.read(rec.itemsize * el["count"]) if rec.itemsize * el["count"] <= left else b""
        if raw and len(raw) == rec.itemsize * el["count"]:
            faces = np.frombuffer(raw, dtype=rec)
            if np.all(faces["n"] == 3) and not (faces["i"] < 0).any():
                tri = faces["i"].astype(np.uint32)
                continue
        f.seek(start)
        out = array.array("I")
        for k in range(el["count"]):
            what = f"face {k}"
            n = int(np.frombuffer(_read_exactly(f, cdt.itemsize, path, what), dtype=cdt)[0])
            refs = np.frombuffer(_read_exactly(f, idt.itemsize * n, path, what), dtype=idt).astype(np.int64)
            if (refs < 0).any():
                raise MeshError(f"{path}: {what} refers to a negative vertex index")
            out.extend(_fan([int(r) for r in refs], f"{path}: {what}"))
        tri = np.frombuffer(out, dtype=np.uint32).reshape(-1, 3)
    return pos, tri


def read_ply(path: str | Path) -> tuple[np.ndarray, np.ndarray, int]:
    """(positions, indices, 1) of an ascii or binary PLY. What cannot be read is a MeshError that
    names the file and, in the header and ascii bodies, the line (in binary bodies the record)."""
    with open(path, "rb") as f:
        fmt, elements, lineno = _ply_header(f, path)
        if fmt == "ascii":
            pos, tri = _ply_ascii(f, path, elements, lineno)
        else:
            pos, tri = _ply_binary(f, path, elements, "<" if fmt == "binary_little_endian" else ">")
    if pos is None or tri is None:
        raise MeshError(f"{path}: PLY without vertex or face element")
    if len(tri) and int(tri.max()) >= len(pos):
        raise MeshError(f"{path}: face index {int(tri.max())} beyond {len(pos)} vertices")
    return pos, tri, 1


# ---------------------------------------------------------------- GLB

def write_glb(path: str | Path, pos: np.ndarray, tri: np.ndarray, generator: str = "sbvh fetch_scenes.py") -> int:
    pos = np.ascontiguousarray(pos, dtype=np.float32).reshape(-1, 3)
    tri = np.ascontiguousarray(tri, dtype=np.uint32).reshape(-1, 3)
    if len(pos) == 0 or len(tri) == 0:
        raise MeshError("no triangles to write")
    if not np.all(np.isfinite(pos)):
        raise MeshError("non-finite vertex positions")
    pos_bytes, idx_bytes = pos.tobytes(), tri.tobytes()
    pad = (-len(pos_bytes)) % 4
    binary = pos_bytes + b"\0" * pad + idx_bytes
    binary += b"\0" * ((-len(binary)) % 4)
    gltf = {
        "asset": {"version": "2.0", "generator": generator},
        "scene": 0, "scenes": [{"nodes": [0]}], "nodes": [{"mesh": 0}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1, "mode": 4}]}],
        "buffers": [{"byteLength": len(binary)}],
        "bufferViews": [
            {"buffer": 0, "byteOffset": 0, "byteLength": len(pos_bytes), "target": 34962},
            {"buffer": 0, "byteOffset": len(pos_bytes) + pad, "byteLength": len(idx_bytes), "target": 34963},
        ],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": len(pos), "type": "VEC3",
             "min": [float(x) for x in pos.min(axis=0)], "max": [float(x) for x in pos.max(axis=0)]},
            {"bufferView": 1, "componentType": 5125, "count": int(tri.size), "type": "SCALAR"},
        ],
    }
    js = json.dumps(gltf, separators=(",", ":")).encode()
    js += b" " * ((-len(js)) % 4)
    total = 12 + 8 + len(js) + 8 + len(binary)
    with open(path, "wb") as f:
        f.write(struct.pack("<III", 0x46546C67, 2, total))
        f.write(struct.pack("<II", len(js), 0x4E4F534A))
        f.write(js)
        f.write(struct.pack("<II", len(binary), 0x004E4942))
        f.write(binary)
    return total


def read_glb(path: str | Path) -> tuple[np.ndarray, np.ndarray]:
    """(positions, indices) of a GLB written by write_glb or scene/glb_writer.cpp (for tests,
    checks and the fuzz seeds): one indexed primitive, 32-bit indices."""
    with open(path, "rb") as f:
        data = f.read()
    magic, version, total = struct.unpack_from("<III", data, 0)
    if magic != 0x46546C67 or version != 2 or total != len(data):
        raise MeshError("not a glTF 2 binary")
    jlen, _ = struct.unpack_from("<II", data, 12)
    gltf = json.loads(data[20:20 + jlen])
    blen, _ = struct.unpack_from("<II", data, 20 + jlen)
    binary = data[28 + jlen:28 + jlen + blen]
    prim = gltf["meshes"][0]["primitives"][0]
    pa, ia = gltf["accessors"][prim["attributes"]["POSITION"]], gltf["accessors"][prim["indices"]]
    pv, iv = gltf["bufferViews"][pa["bufferView"]], gltf["bufferViews"][ia["bufferView"]]
    # byteOffset may be left out where it is 0 (glTF's default), as tinygltf's writer does.
    pos = np.frombuffer(binary, dtype=np.float32, count=pa["count"] * 3,
                        offset=pv.get("byteOffset", 0) + pa.get("byteOffset", 0)).reshape(-1, 3)
    idx = np.frombuffer(binary, dtype=np.uint32, count=ia["count"],
                        offset=iv.get("byteOffset", 0) + ia.get("byteOffset", 0)).reshape(-1, 3)
    return pos, idx


def convert(path: str | Path, fmt: str | None = None,
            progress: Callable[[int, int], None] | None = None) -> tuple[np.ndarray, np.ndarray, int]:
    """(positions, indices, groups) of a mesh file by its format or extension."""
    fmt = (fmt or os.path.splitext(path)[1].lstrip(".")).lower()
    if fmt == "obj":
        return read_obj(path, progress)
    if fmt == "ply":
        return read_ply(path)
    if fmt in ("glb", "gltf"):
        raise MeshError("already glTF: use it as it is")
    raise MeshError(f"no converter for .{fmt} here")


def merge(parts: Iterable[tuple[np.ndarray, np.ndarray, int]]) -> tuple[np.ndarray, np.ndarray, int]:
    pos, tri, groups, base = [], [], 0, 0
    for p, t, g in parts:
        pos.append(p)
        tri.append(t.astype(np.uint64) + base)
        base += len(p)
        groups += g
    if base >= 2 ** 32:
        raise MeshError("more than 2^32 vertices")
    return np.concatenate(pos), np.concatenate(tri).astype(np.uint32), groups


if __name__ == "__main__":
    src, dst = sys.argv[1], sys.argv[2]
    p, t, _ = convert(src)
    write_glb(dst, p, t)
    print(f"wrote {len(t)} triangles to {dst}")
