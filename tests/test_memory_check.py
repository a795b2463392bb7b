"""The memory check of sbvh build and render (base/app/memory_check.h): a scene whose load and
build would not fit in the memory limit is refused before anything is built or written, by an
error that names the file and what it needs; a build within it reports its peak memory beside
the check's bound, and the bound holds."""
from __future__ import annotations

import base64
import json
import struct
import subprocess

import pytest

from conftest import real_binary
from sbvhlib import paths

SCENE = paths.GENERATED_SCENES / "interior-10k.glb"


def binary():
    exe = real_binary("gcc")
    if exe is None or not SCENE.exists():
        pytest.skip("needs sbvh-NoOpenMP and the generated scenes (make; make scenes)")
    return exe


def run(exe, *args):
    return subprocess.run([str(exe), *map(str, args)], capture_output=True, text=True, timeout=300)


def test_a_build_within_the_limit_reports_its_memory_and_the_bound_holds(tmp_path):
    exe = binary()
    out = tmp_path / "build.json"
    done = run(exe, "build", SCENE, "--json", out, "--quiet")
    assert done.returncode == 0, done.stderr
    mem = json.loads(out.read_text())["memory"]
    assert mem["limit_source"] == "MemAvailable" and mem["limit_bytes"] > 0, mem
    assert mem["soup_bytes"] == 36 * 10000
    grown = mem["peak_resident_bytes"] - mem["resident_before_build_bytes"]
    # The builder's arrays are left untouched where unused (most of the node room), so what
    # the build touched lies below the bound; it must not exceed it.
    assert 0 < grown <= mem["build_bytes_bound"], mem


def test_the_check_refuses_one_byte_short_of_what_it_needs(tmp_path):
    exe = binary()
    out = tmp_path / "build.json"
    assert run(exe, "build", SCENE, "--json", out, "--quiet").returncode == 0
    mem = json.loads(out.read_text())["memory"]
    need = mem["soup_bytes"] + mem["build_bytes_bound"]
    out.unlink()
    done = run(exe, "build", SCENE, "--memory-limit", need, "--json", out, "--quiet")
    assert done.returncode == 0, done.stderr
    assert json.loads(out.read_text())["memory"]["limit_source"] == "--memory-limit"
    out.unlink()
    done = run(exe, "build", SCENE, "--memory-limit", need - 1, "--json", out, "--quiet")
    assert done.returncode == 1 and not out.exists(), done.stderr
    for part in (str(SCENE), "10000 triangles", "more than the limit", "--memory-limit"):
        assert part in done.stderr, (part, done.stderr)


def test_render_refuses_before_it_writes_anything(tmp_path):
    exe = binary()
    out, image = tmp_path / "render.json", tmp_path / "image.png"
    done = run(exe, "render", SCENE, "--cpu", "--size", "8x8", "--spp", "1", "--reps", "1", "--memory-limit", "1M",
               "--json", out, "--out", image, "--quiet")
    assert done.returncode == 1, done.stderr
    assert not out.exists() and not image.exists()
    assert str(SCENE) in done.stderr and "need up to" in done.stderr, done.stderr


def test_a_small_file_that_draws_a_mesh_from_many_nodes_is_refused_as_it_loads(tmp_path):
    """100 triangles drawn by 400 nodes: 40,000 triangles (1.4 MB of soup) from a file of 4 KB;
    with a limit of 1 MB (29,127 triangles of soup) the loader stops at the node that passes it."""
    exe = binary()
    floats = [c for i in range(100) for c in (i, 0, 0, i + 1, 0, 0, i, 1, 0)]
    data = struct.pack(f"<{len(floats)}f", *floats)
    doc = {"asset": {"version": "2.0"},
           "buffers": [{"byteLength": len(data),
                        "uri": "data:application/octet-stream;base64," + base64.b64encode(data).decode()}],
           "bufferViews": [{"buffer": 0, "byteLength": len(data)}],
           "accessors": [{"bufferView": 0, "componentType": 5126, "count": 300, "type": "VEC3",
                          "min": [0, 0, 0], "max": [100, 1, 0]}],
           "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}],
           "nodes": [{"mesh": 0, "translation": [0, 0, float(k)]} for k in range(400)],
           "scenes": [{"nodes": list(range(400))}], "scene": 0}
    scene = tmp_path / "many-nodes.gltf"
    scene.write_text(json.dumps(doc))
    out = tmp_path / "build.json"
    done = run(exe, "build", scene, "--memory-limit", "1M", "--json", out, "--quiet")
    assert done.returncode == 1 and not out.exists(), done.stderr
    for part in ("many-nodes.gltf", "node 291", "29200 triangles", "more than 29127", "memory limit"):
        assert part in done.stderr, (part, done.stderr)
    # Within the limit the same file loads all 40,000.
    done = run(exe, "build", scene, "--memory-limit", "1G", "--json", out, "--quiet")
    assert done.returncode == 0, done.stderr
    assert json.loads(out.read_text())["triangles"] == 40000


@pytest.mark.parametrize("bad", ["12Q", "-1", "lots", "1.5G"])
def test_a_limit_that_is_no_size_is_an_error(bad):
    exe = binary()
    done = run(exe, "build", SCENE, "--memory-limit", bad, "--quiet")
    assert done.returncode != 0 and "--memory-limit" in done.stderr, done.stderr
