"""The variant registry and `variants.py check` / `refresh`: the checker must reject what the
project forbids in a patch or a series (in a patch of the paper's series a removed line or an
added line that is not an OpenMP directive; a missing DEP-3 header, a file outside base/sbvh,
a series without its header, a series that does not apply, a future patch placed at an offset,
two series that make one patched tree, a base that names a future patch or declares what only
a future patch uses) and pass the untouched patches/; refresh must re-anchor every patch after
an edit of the base so that the check passes again with the same changes."""
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from conftest import ROOT
from sbvhlib import paths, registry

VARIANTS_PY = [sys.executable, os.path.join(ROOT, "scripts", "variants.py")]


def run(cmd, patches, builder=None):
    env = dict(os.environ, SBVH_PATCHES=str(patches))
    if builder:
        env["SBVH_BUILDER"] = str(builder)
    p = subprocess.run(VARIANTS_PY + [cmd], env=env, capture_output=True, text=True)
    return p.returncode, p.stdout + p.stderr


@pytest.fixture
def patches(tmp_path):
    d = tmp_path / "patches"
    shutil.copytree(paths.PATCHES, d)
    return d


def mutate(path: Path, old: str, new: str):
    text = path.read_text()
    assert old in text, f"{old!r} not in {path.name}: the test case is stale"
    path.write_text(text.replace(old, new, 1))


def test_pristine_patches_pass(patches):
    rc, out = run("check", patches)
    assert rc == 0, out
    assert "0 failed" in out


FAULTS = {
    "removed line": ("recursive-tasks.patch", "+    #pragma omp task\n     build(left);",
                     "+    #pragma omp task\n-    build(left);", "removes a line"),
    "non-OpenMP addition": ("critical-node-allocation.patch", "+    #pragma omp critical",
                            "+    std::lock_guard<std::mutex> lock(m);", "not an OpenMP directive"),
    "missing header field": ("axis-tasks.patch", "Forwarded: not-needed\n", "", "header lacks Forwarded:"),
    "file outside base/sbvh": ("axis-tasks.patch", "--- a/base/sbvh/builder.cpp\n+++ b/base/sbvh/builder.cpp",
                               "--- a/base/core/tree.cpp\n+++ b/base/core/tree.cpp", "touches a file outside base/sbvh/"),
    "does not apply": ("axis-taskloop.patch", " ObjectSplit object[3];", " ObjectSplit objekt[3];", "failed"),
    "series without its header": ("series.Tasks", "# Group: tasking\n", "", "the header lacks # Group:"),
    "series with an unknown group": ("series.Tasks", "# Group: tasking", "# Group: tasky", "is not one of"),
}


@pytest.mark.parametrize("case", FAULTS)
def test_check_rejects(case, patches):
    name, old, new, expect = FAULTS[case]
    mutate(patches / name, old, new)
    rc, out = run("check", patches)
    assert rc != 0 and expect in out, out


def test_patch_in_no_series_is_reported(patches):
    shutil.copy(patches / "axis-tasks.patch", patches / "orphan.patch")
    rc, out = run("check", patches)
    assert rc != 0 and "orphan.patch: in no series" in out, out


def test_registry_order_groups_and_names():
    vs = registry.load()
    assert vs[0].name == registry.BASE_VARIANT and vs[0].is_base and not vs[0].uses_openmp
    assert [v.order for v in vs] == sorted(v.order for v in vs)
    names = [v.name for v in vs]
    assert len(names) == len(set(names))
    for v in vs[1:]:
        assert v.series.name == f"series.{v.name}" and v.patches and v.summary
        assert all((paths.PATCHES / p).exists() for p in v.patches)
    # The base and the axis-only variants keep the base's node order; the tasking ones do not.
    assert all(v.deterministic_order != v.parallel_recursion for v in vs)


def test_new_series_is_a_new_variant(patches):
    (patches / "series.Extra").write_text("# Summary: a test\n# Group: future\n# Paper: no\n# Order: 99\n"
                                          "root-parallel-region.patch\n")
    vs = registry.load(patches)
    assert vs[-1].name == "Extra" and vs[-1].group == "future" and vs[-1].parallel_recursion
    rc, out = run("check", patches)
    assert rc == 0 and "series.Extra (1 patches)" in out, out


def test_refresh_re_anchors_patches_after_a_base_edit(tmp_path, patches):
    """An edit of builder.cpp that shifts and rewrites the lines around every patched place
    breaks the check; refresh rewrites the patches, the check passes again, and each variant
    adds exactly the pragmas it added before, in the same places."""
    builder = tmp_path / "sbvh"
    shutil.copytree(paths.BUILDER, builder)

    def added_pragmas(patches_dir, builder_dir):
        out = {}
        for v in registry.load(patches_dir)[1:]:
            work = tmp_path / f"apply-{v.name}"
            shutil.rmtree(work, ignore_errors=True)
            registry.copy_builder(work, builder_dir)
            r = registry.quilt_push(work, v, patches_dir)
            assert r.returncode == 0, r.stdout + r.stderr
            lines = (work / "base" / "sbvh" / "builder.cpp").read_text().splitlines()
            # each pragma with the next line, which says where it went
            out[v.name] = [(ln.strip(), lines[i + 1].strip()) for i, ln in enumerate(lines) if "#pragma omp" in ln]
        return out

    before = added_pragmas(patches, builder)
    src = builder / "builder.cpp"
    text = src.read_text()
    for marker in ("// PATCHES:", "    // PATCHES:", "        // PATCHES:"):
        text = text.replace(marker, marker.replace("PATCHES:", "Where the OpenMP patches go. PATCHES:"))
    text = text.replace("namespace sbvh {\n", "namespace sbvh {\n// An edit of the base: one more line.\n", 1)
    src.write_text(text)

    rc, out = run("check", patches, builder)
    assert rc != 0, "the edit should break the patches' context: the test no longer tests refresh\n" + out
    rc, out = run("refresh", patches, builder)
    assert rc == 0, out
    assert "0 failed" in out
    assert added_pragmas(patches, builder) == before
    for p in sorted(patches.glob("*.patch")):
        header = (paths.PATCHES / p.name).read_text().partition("\n---\n")[0]
        assert p.read_text().startswith(header + "\n---\n"), f"{p.name}: header not kept"
    # Refreshing again changes nothing.
    rc, out = run("refresh", patches, builder)
    assert rc == 0 and out.count("up to date") == len(list(patches.glob("*.patch"))), out


def test_future_patches_may_carry_code_and_the_papers_may_not(patches):
    """A future patch adds code (future-serial-bottom's plain recursion), which the check
    allows; the same line in a patch of the paper's series is rejected, and so is a
    future-*.patch in a series of the paper."""
    rc, out = run("check", patches)
    assert rc == 0 and "ok   future-serial-bottom.patch" in out, out
    body = (patches / "future-serial-bottom.patch").read_text()
    assert "+    if (n < serial_bottom_) {" in body, "the test case is stale"
    mutate(patches / "recursive-tasks.patch", "+    #pragma omp task\n     build(left);",
           "+    #pragma omp task\n+    if (n < 2) return;\n     build(left);")
    rc, out = run("check", patches)
    assert rc != 0 and "adds a line that is not an OpenMP directive: +    if (n < 2) return;" in out, out
    shutil.copy(paths.PATCHES / "recursive-tasks.patch", patches / "recursive-tasks.patch")
    (patches / "series.Tasks").write_text((patches / "series.Tasks").read_text() + "future-leaf-first.patch\n")
    rc, out = run("check", patches)
    assert rc != 0 and "a future-*.patch is in a series of the paper" in out, out


def test_a_future_patch_at_an_offset_is_rejected(tmp_path, patches):
    """Each future patch must apply exactly where its hunks say, on the patches below it: one
    more line at the top of the base moves every hunk, which GNU patch and quilt accept with
    an offset. The paper's patches may move (their context lines follow the base); a future
    one may not."""
    builder = tmp_path / "sbvh"
    shutil.copytree(paths.BUILDER, builder)
    mutate(builder / "builder.cpp", "namespace sbvh {\n", "namespace sbvh {\n// One more line.\n")
    rc, out = run("check", patches, builder)
    assert rc != 0 and "future-parallel-top.patch does not apply exactly on" in out and "offset 1 line" in out, out
    assert "ok   series.Tasks" in out, out


def test_two_series_of_one_tree_are_rejected(patches):
    """A variant is a set of patches, never a setting: a series that makes the same patched
    base/sbvh as another is rejected, naming the other."""
    (patches / "series.FutureTwin").write_text((patches / "series.FutureParallelTop").read_text())
    rc, out = run("check", patches)
    assert rc != 0 and "makes the same patched base/sbvh as FutureParallelTop" in out, out


def test_the_base_holds_nothing_beyond_the_paper(tmp_path, patches):
    """The base names no future patch or variant, and declares nothing that only a future
    patch uses: a hook for a future patch put into base/sbvh is rejected, by name."""
    builder = tmp_path / "sbvh"
    shutil.copytree(paths.BUILDER, builder)
    rc, out = run("check", patches, builder)
    assert rc == 0, out
    src = builder / "builder.cpp"
    text = src.read_text()
    mutate(src, "void Builder::make_leaf(", "// For future-node-chunks.\nvoid Builder::make_leaf(")
    rc, out = run("check", patches, builder)
    assert rc != 0 and "builder.cpp names future-node-chunks, which is beyond the paper" in out, out
    src.write_text(text)
    # A helper the base declares and never calls, which a future patch would call: the
    # patch's hunks still apply (the helper sits before the first of them in the file).
    mutate(src, "enum class NodeKind", "inline uint32_t spare_hook(uint32_t n) { return n; }\n\nenum class NodeKind")
    mutate(patches / "future-serial-bottom.patch", "+    if (n < serial_bottom_) {",
           "+    if (spare_hook(n) < serial_bottom_) {")
    rc, out = run("check", patches, builder)
    assert "base/sbvh declares spare_hook but only future-serial-bottom.patch uses it" in out, out
    assert rc != 0


def test_tuned_specs():
    """"V@VALUE" runs V's binary with its Tunable's option set to VALUE; a value needs a
    Tunable, and the value must be a non-negative integer."""
    vs = registry.by_name()
    tunable = [v for v in vs.values() if v.tunable]
    assert tunable, "no variant declares a Tunable: FutureTaskCutoff should"
    v = vs["FutureTaskCutoff"]
    assert v.tunable == "task-cutoff"
    assert registry.parse_spec(f"{v.name}@512") == (v.name, 512)
    assert registry.spec_args(f"{v.name}@512", vs) == ["--task-cutoff", "512"]
    assert registry.spec_args(v.name, vs) == []
    assert paths.sbvh_binary("b", "gcc", f"{v.name}@512") == paths.sbvh_binary("b", "gcc", v.name)
    for bad in (f"{v.name}@-1", f"{v.name}@x", f"{v.name}@", "TaskingOnly@8", "Nope@8"):
        with pytest.raises(registry.RegistryError):
            registry.spec_args(bad, vs)


def test_tunable_must_name_an_option(patches):
    series = patches / "series.FutureTaskCutoff"
    mutate(series, "# Tunable: task-cutoff", "# Tunable: SBVH_TASK_CUTOFF")
    with pytest.raises(registry.RegistryError, match="is not an option name"):
        registry.load(patches)


def test_a_series_header_has_no_settings(patches):
    """A setting in a series header would make a variant of a setting: an unknown field, the
    old "# Setting:" among them, is a registry error naming the line."""
    series = patches / "series.FutureNodeChunks"
    mutate(series, "# Tunable: node-chunk", "# Tunable: node-chunk\n# Setting: serial-bottom=4096")
    with pytest.raises(registry.RegistryError, match=r"series.FutureNodeChunks:\d+: '# Setting:' is not a field"):
        registry.load(patches)


def test_cmake_table_gives_each_variant_its_folder_runtime_and_group(tmp_path):
    p = subprocess.run(VARIANTS_PY + ["cmake", "--out", str(tmp_path)], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    table = {e.split("|")[0]: e.split("|") for e in p.stdout.strip().split(";")}
    assert set(table) == set(registry.names())
    assert table["NoOpenMP"][1:] == [str(paths.BUILDER), "serial", "serial"]
    assert table["FutureNodeChunks"][2:] == ["openmp", "future"]
    assert (Path(table["FutureNodeChunks"][1]) / "chunks.h").exists()


@pytest.mark.parametrize("doc", ["README.md", "docs/variants.md"])
def test_variant_tables_name_every_variant(doc):
    """The README's and docs/variants.md's tables of variants follow the registry: a row for
    every variant and none for a variant that does not exist."""
    rows = {line.split("|")[1].strip() for line in (Path(ROOT) / doc).read_text().splitlines()
            if line.startswith("| ") and line.count("|") >= 4}
    known = set(registry.names())
    listed = {r for r in rows if re.fullmatch(r"(Future|NoTasking)[A-Za-z]+", r)}
    assert known <= rows, f"{doc} has no row for {sorted(known - rows)}"
    assert listed <= known, f"{doc} lists unknown variants {sorted(listed - known)}"
