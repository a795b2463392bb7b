"""The OBJ and PLY readers of the scene converter (sbvhlib/meshconv.py, used by
fetch_scenes.py) on files from strangers: what they read back from a well-formed file is its
mesh exactly, and a broken file, however it is broken, gives a MeshError that names the file
(and the line, where the format has lines), never another exception and never a mesh with a
non-finite vertex or an index beyond its vertices. Hypothesis generates the meshes and the
damage (issue 43, item 3)."""
from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from sbvhlib import meshconv

FORMATS = ("obj", "ply-ascii", "ply-binary_little_endian", "ply-binary_big_endian")


@st.composite
def meshes(draw):
    """(positions (n, 3), polygons): 3-8 vertices, 1-5 polygons of 3-5 of them."""
    n = draw(st.integers(3, 8))
    coord = st.floats(-1e6, 1e6, allow_nan=False, allow_infinity=False, width=32)
    pos = np.array(draw(st.lists(st.tuples(coord, coord, coord), min_size=n, max_size=n)), dtype=np.float32)
    polys = draw(st.lists(st.lists(st.integers(0, n - 1), min_size=3, max_size=5), min_size=1, max_size=5))
    return pos, polys


def serialise(fmt: str, pos, polys) -> bytes:
    if fmt == "obj":
        lines = ["o mesh"] + [f"v {x!r} {y!r} {z!r}" for x, y, z in pos.tolist()]
        lines += ["f " + " ".join(str(i + 1) for i in p) for p in polys]
        return ("\n".join(lines) + "\n").encode()
    order = fmt.split("-", 1)[1]
    head = (f"ply\nformat {order} 1.0\ncomment made by a test\nelement vertex {len(pos)}\nproperty float x\n"
            f"property float y\nproperty float z\nelement face {len(polys)}\nproperty list uchar int vertex_indices\n"
            "end_header\n").encode()
    if order == "ascii":
        body = "".join(f"{x!r} {y!r} {z!r}\n" for x, y, z in pos.tolist())
        body += "".join(f"{len(p)} " + " ".join(map(str, p)) + "\n" for p in polys)
        return head + body.encode()
    bo = "<" if order == "binary_little_endian" else ">"
    body = pos.astype(bo + "f4").tobytes()
    for p in polys:
        body += np.array([len(p)], dtype="u1").tobytes() + np.array(p, dtype=bo + "i4").tobytes()
    return head + body


def fans(polys):
    return [[p[0], p[k], p[k + 1]] for p in polys for k in range(1, len(p) - 1)]


def read(path, fmt):
    return meshconv.read_obj(str(path)) if fmt == "obj" else meshconv.read_ply(str(path))


@pytest.mark.parametrize("fmt", FORMATS)
@settings(max_examples=60, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(mesh=meshes())
def test_a_well_formed_file_reads_back_as_its_mesh(tmp_path, fmt, mesh):
    pos, polys = mesh
    path = tmp_path / f"m.{fmt.split('-')[0]}"
    path.write_bytes(serialise(fmt, pos, polys))
    got_pos, got_tri, _ = read(path, fmt)
    assert np.array_equal(got_pos, pos) and got_tri.tolist() == fans(polys)


JUNK = [b"x", b"nan", b"inf", b"-inf", b"-1", b"0", b"999999", b"1e999", b"3.5.6", b"", b"-", b"2147483648"]


@st.composite
def damage(draw, data: bytes) -> bytes:
    """One of: cut the file short, put junk in place of a word, drop or repeat a line, flip a byte."""
    kind = draw(st.sampled_from(["truncate", "word", "drop", "repeat", "flip"]))
    if kind == "truncate":
        return data[:draw(st.integers(0, max(0, len(data) - 1)))]
    if kind == "flip":
        at = draw(st.integers(0, len(data) - 1))
        return data[:at] + bytes([data[at] ^ (1 << draw(st.integers(0, 7)))]) + data[at + 1:]
    lines = data.split(b"\n")
    at = draw(st.integers(0, len(lines) - 1))
    if kind == "drop":
        return b"\n".join(lines[:at] + lines[at + 1:])
    if kind == "repeat":
        return b"\n".join(lines[:at + 1] + lines[at:])
    words = lines[at].split(b" ")
    w = draw(st.integers(0, len(words) - 1))
    words[w] = draw(st.sampled_from(JUNK))
    return b"\n".join(lines[:at] + [b" ".join(words)] + lines[at + 1:])


@pytest.mark.parametrize("fmt", FORMATS)
@settings(max_examples=300, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.data())
def test_a_broken_file_is_a_clear_error_or_a_sound_mesh(tmp_path, fmt, data):
    pos, polys = data.draw(meshes())
    path = tmp_path / f"broken.{fmt.split('-')[0]}"
    path.write_bytes(data.draw(damage(serialise(fmt, pos, polys))))
    try:
        got_pos, got_tri, _ = read(path, fmt)
    except meshconv.MeshError as e:
        assert str(e).startswith(str(path)), f"the error does not name the file first: {e}"
        return
    assert got_pos.dtype == np.float32 and got_pos.ndim == 2 and got_pos.shape[1] == 3
    assert np.isfinite(got_pos).all(), "a non-finite vertex was read as a mesh"
    assert got_tri.dtype == np.uint32 and (got_tri.size == 0 or int(got_tri.max()) < len(got_pos))


@pytest.mark.parametrize("text, where, words", [
    (b"v 0 0 0\nv 1 0 0\nv a 1 0\nf 1 2 3\n", ":3:", "not a number"),
    (b"v 0 0 0\nv 1 0 0\nv nan 1 0\nf 1 2 3\n", ":3:", "not finite"),
    (b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2\n", ":4:", "at least 3 vertices"),
    (b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 x\n", ":4:", "not a vertex number"),
    (b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n", ":4:", "vertex 4 of 3"),
])
def test_each_bad_obj_line_is_named(tmp_path, text, where, words):
    path = tmp_path / "bad.obj"
    path.write_bytes(text)
    with pytest.raises(meshconv.MeshError, match=words) as e:
        meshconv.read_obj(str(path))
    assert str(e.value).startswith(f"{path}{where}"), e.value


HEAD = b"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"


@pytest.mark.parametrize("text, where, words", [
    (HEAD + b"element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1\n3 0 1 2\n",
     ":12:", "does not match the header"),
    (HEAD + b"element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1\n",
     ":13:", "does not match the header"),
    (HEAD + b"element face 1\nproperty list uchar float vertex_indices\nend_header\n", ":8:", "must be integers"),
    (HEAD + b"element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n", ":11:", "ends inside"),
    (HEAD + b"element face x\nend_header\n", ":7:", "has no count"),
    (HEAD + b"property quad w\nend_header\n", ":7:", "unknown PLY property type"),
    (b"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nend_header\n", ":3:", "lacks an x, y or z"),
    (HEAD + b"element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 inf\n", ":11:", "not finite"),
    (HEAD + b"property float x\nend_header\n", ":3:", "names a property twice"),
])
def test_each_bad_ply_line_is_named(tmp_path, text, where, words):
    path = tmp_path / "bad.ply"
    path.write_bytes(text)
    with pytest.raises(meshconv.MeshError, match=words) as e:
        meshconv.read_ply(str(path))
    assert str(e.value).startswith(f"{path}{where}"), e.value


def test_a_header_count_beyond_the_file_is_an_error_not_an_allocation(tmp_path):
    path = tmp_path / "huge.ply"
    path.write_bytes(b"ply\nformat binary_little_endian 1.0\nelement vertex 4000000000000\nproperty float x\n"
                     b"property float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\n"
                     b"end_header\n" + b"\0" * 64)
    with pytest.raises(meshconv.MeshError, match="ends inside element 'vertex'"):
        meshconv.read_ply(str(path))
