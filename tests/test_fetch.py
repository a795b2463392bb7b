"""The paper's scenes: the OBJ/PLY to GLB converter, and a fetch that fails cleanly without
network, checks checksums and converts archives (scripts/fetch_scenes.py)."""
import contextlib
import io
import json
import os
import shutil
import subprocess
import tarfile
import tempfile
import zipfile

import numpy as np

import fetch_scenes
from conftest import quiet, real_binary
from sbvhlib import files, meshconv


def small_obj(path):
    with open(path, "w") as f:
        f.write("# quad and a triangle with negative indices\no quad\n"
                "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvn 0 0 1\n"
                "f 1/1/1 2/1/1 3/1/1 4/1/1\ng tri\nv 0 0 1\nv 1 0 1\nv 0 1 1\nf -3 -2 -1\n")


def test_mesh_conversion_obj_and_ply():
    d = tempfile.mkdtemp()
    try:
        obj = os.path.join(d, "m.obj")
        small_obj(obj)
        pos, tri, groups = meshconv.read_obj(obj)
        assert len(pos) == 7 and tri.tolist() == [[0, 1, 2], [0, 2, 3], [4, 5, 6]], f"obj: {tri.tolist()}"
        glb = os.path.join(d, "m.glb")
        meshconv.write_glb(glb, pos, tri)
        p2, t2 = meshconv.read_glb(glb)
        assert np.array_equal(p2, pos) and np.array_equal(t2, tri), "glb round trip"
        verts = [(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0)]
        ascii_ply = os.path.join(d, "a.ply")
        with open(ascii_ply, "w") as f:
            f.write("ply\nformat ascii 1.0\ncomment x\nelement vertex 4\nproperty float x\nproperty float y\n"
                    "property float z\nproperty float confidence\nelement face 1\nproperty list uchar int vertex_indices\n"
                    "end_header\n" + "".join(f"{x} {y} {z} 0.5\n" for x, y, z in verts) + "4 0 1 2 3\n")
        pos, tri, _ = meshconv.read_ply(ascii_ply)
        assert len(pos) == 4 and tri.tolist() == [[0, 1, 2], [0, 2, 3]], f"ascii ply: {tri.tolist()}"
        for order, bo in (("binary_little_endian", "<"), ("binary_big_endian", ">")):
            bin_ply = os.path.join(d, f"{order}.ply")
            with open(bin_ply, "wb") as f:
                f.write(f"ply\nformat {order} 1.0\nelement vertex 4\nproperty float x\nproperty float y\n"
                        f"property float z\nelement face 2\nproperty list uchar int vertex_indices\nend_header\n".encode())
                f.write(np.array(verts, dtype=bo + "f4").tobytes())
                for face in ((0, 1, 2), (0, 2, 3)):
                    f.write(np.array([3], dtype="u1").tobytes() + np.array(face, dtype=bo + "i4").tobytes())
            pos, tri, _ = meshconv.read_ply(bin_ply)
            assert np.allclose(pos, verts) and tri.tolist() == [[0, 1, 2], [0, 2, 3]], f"{order}: {tri.tolist()}"
        bad = os.path.join(d, "bad.obj")
        with open(bad, "w") as f:
            f.write("v 0 0 0\nf 1 2 3\n")
        try:
            meshconv.read_obj(bad)
        except meshconv.MeshError:
            pass
        else:
            raise AssertionError("face beyond the vertices must fail")
    finally:
        shutil.rmtree(d)


def snapshot(root):
    out = []
    for dp, dns, fs in os.walk(root):
        out += [os.path.relpath(os.path.join(dp, x), root) for x in dns + fs]
    return sorted(out)


def fetch_config(d, entries):
    cfg = os.path.join(d, "fetch.json")
    with open(cfg, "w") as f:
        json.dump({"scenes": entries}, f)
    return cfg


def test_fetch_fails_cleanly_without_network():
    d = tempfile.mkdtemp()
    try:
        out_root = os.path.join(d, "repo")
        os.makedirs(os.path.join(out_root, "scenes"))
        # Nothing listens on port 9 of the loopback address: the connection is refused at once.
        entries = [{"name": "a", "url": "http://127.0.0.1:9/a.zip", "archive": "zip", "member": ["*.obj"],
                    "format": "obj", "out": "scenes/fetched/a.glb"},
                   {"name": "b", "url": "http://127.0.0.1:9/b.tar.gz", "archive": "tar.gz", "member": ["*.ply"],
                    "format": "ply", "out": "scenes/fetched/b.glb"}]
        cfg = fetch_config(d, entries)
        before = snapshot(out_root)
        err = io.StringIO()
        with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(err):
            rc = fetch_scenes.main(["--config", cfg, "--out-root", out_root, "--timeout", "5"])
        assert rc == 1, f"exit status 1 when downloads fail, got {rc}"
        assert snapshot(out_root) == before, f"files changed: {sorted(set(snapshot(out_root)) - set(before))}"
        msg = err.getvalue()
        assert "a: FAILED" in msg and "b: FAILED" in msg and "Nothing was changed" in msg, f"message: {msg}"
        assert "--downloads" in msg, "says how to fetch by hand"
        # The real config too, as shipped (this machine has no internet; on one that has, skip).
        err = io.StringIO()
        with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(err):
            rc = fetch_scenes.main(["--out-root", out_root, "--timeout", "5", "--only", "crytek-sponza"])
        if rc == 0:
            print("  note: the network is reachable here; the real download was made in a temporary root")
        else:
            assert snapshot(out_root) == before, "a failed real fetch changed files"
    finally:
        shutil.rmtree(d)


def test_fetch_from_archives_checksum_and_conversion():
    d = tempfile.mkdtemp()
    try:
        out_root = os.path.join(d, "repo")
        os.makedirs(out_root)
        src = os.path.join(d, "src")
        os.makedirs(src)
        obj = os.path.join(src, "model.obj")
        small_obj(obj)
        zpath = os.path.join(src, "scene.zip")
        with zipfile.ZipFile(zpath, "w") as z:
            z.write(obj, "scene/model.obj")
            z.writestr("scene/readme.txt", "hello")
        ply = os.path.join(src, "m.ply")
        with open(ply, "w") as f:
            f.write("ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
                    "element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n")
        tpath = os.path.join(src, "scan.tar.gz")
        with tarfile.open(tpath, "w:gz") as t:
            t.add(ply, "scan/m.ply")
        good = fetch_scenes.sha256_of(zpath)
        entries = [{"name": "z", "url": "file://" + zpath, "archive": "zip", "sha256": good, "member": ["*.obj"],
                    "format": "obj", "out": "scenes/fetched/z.glb", "paper_triangles": 3},
                   {"name": "t", "url": "file://" + tpath, "archive": "tar.gz", "sha256": None, "member": ["scan/m.ply"],
                    "format": "ply", "out": "scenes/fetched/t.glb"}]
        with quiet():
            rc = fetch_scenes.main(["--config", fetch_config(d, entries), "--out-root", out_root])
        assert rc == 0, f"fetch from file:// archives, rc {rc}"
        pos, tri = meshconv.read_glb(os.path.join(out_root, "scenes", "fetched", "z.glb"))
        assert len(tri) == 3, f"zip OBJ converted: {len(tri)} triangles"
        pos, tri = meshconv.read_glb(os.path.join(out_root, "scenes", "fetched", "t.glb"))
        assert len(tri) == 1, "tar.gz PLY converted"
        stamp = files.read_json(os.path.join(out_root, "scenes", "fetched", "z.glb.json"))
        assert stamp["archive_sha256"] == good and stamp["converted"]["triangles"] == 3, f"stamp: {stamp}"
        exe = real_binary()
        if exe is not None:  # the project's own loader reads what the converter wrote
            rj = os.path.join(d, "r.json")
            subprocess.run([exe, "build", os.path.join(out_root, "scenes", "fetched", "z.glb"), "--quiet", "--json", rj],
                           check=True, capture_output=True)
            assert files.read_json(rj)["triangles"] == 3, "sbvh reads the converted GLB"
        # A wrong checksum fails and changes nothing.
        out2 = os.path.join(d, "repo2")
        os.makedirs(out2)
        entries[0]["sha256"] = "0" * 64
        err = io.StringIO()
        with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(err):
            rc = fetch_scenes.main(["--config", fetch_config(d, entries[:1]), "--out-root", out2])
        assert rc == 1 and "sha256" in err.getvalue(), f"checksum mismatch fails: {err.getvalue()}"
        assert snapshot(out2) == [], f"nothing written on a checksum mismatch: {snapshot(out2)}"
        # An archive put by hand in --downloads is used without any download.
        dl = os.path.join(d, "dl")
        os.makedirs(dl)
        shutil.copy(zpath, os.path.join(dl, "scene.zip"))
        entries[0].update(sha256=good, url="http://127.0.0.1:9/scene.zip")
        with quiet():
            rc = fetch_scenes.main(["--config", fetch_config(d, entries[:1]), "--out-root", out2, "--downloads", dl])
        assert rc == 0 and os.path.exists(os.path.join(out2, "scenes", "fetched", "z.glb")), "--downloads used"
    finally:
        shutil.rmtree(d)
