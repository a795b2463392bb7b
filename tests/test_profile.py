"""make profile's pieces (sbvhlib/profile.py): an instruction's phase from its inline chain,
callgrind's files read without compression, and the count of a real build inside sbvh::build
alone, every instruction of it either the binary's own or a call out of it."""
import shutil
import subprocess
import tempfile
import textwrap
from pathlib import Path

import pytest

from conftest import real_binary
from sbvhlib import callgrind, paths
from sbvhlib import profile as prof

B = "/src/base/sbvh/"
SORT_LINE = 80


def frames(*chain):
    return [prof.Frame(f, file, line) for f, file, line in chain]


@pytest.mark.parametrize("chain,phase", [
    # Bounds::grow inlined into find_object_split: before its sort_keys call, the key loop;
    # after it, the sweep; the call line itself, the sort.
    ((("sbvh::Bounds::grow(sbvh::Bounds const&)", "/src/base/core/bounds.h", 30),
      ("sbvh::find_object_split(sbvh::Reference const*, unsigned int, int)", B + "object_split.cpp", 75)), "keys"),
    ((("sbvh::Bounds::grow(sbvh::Bounds const&)", "/src/base/core/bounds.h", 30),
      ("sbvh::find_object_split(sbvh::Reference const*, unsigned int, int)", B + "object_split.cpp", 95)),
     "object_sweep"),
    ((("sbvh::find_object_split(sbvh::Reference const*)", B + "object_split.cpp", SORT_LINE),), "sort"),
    ((("sbvh::(anonymous namespace)::radix_sort(sbvh::SortKey*, sbvh::SortKey*, unsigned int)",
       B + "object_split.cpp", 40),), "sort"),
    ((("sbvh::(anonymous namespace)::order_key(float)", B + "object_split.cpp", 12),
      ("sbvh::find_object_split(sbvh::Reference const*)", B + "object_split.cpp", 76)), "keys"),
    # grow_by_edge_point has no rule: the frame outside it decides.
    ((("sbvh::(anonymous namespace)::grow_by_edge_point(glm::vec3&)", B + "reference.cpp", 14),
      ("sbvh::split_reference(sbvh::Triangle const&)", B + "reference.cpp", 40),
      ("sbvh::(anonymous namespace)::Builder::spatial_partition(sbvh::NodeTask const&)", B + "builder.cpp", 160)),
     "partition"),
    ((("void sbvh::(anonymous namespace)::chop_along<1>(sbvh::Triangle const&)", B + "reference.cpp", 120),),
     "spatial"),
    ((("sbvh::(anonymous namespace)::bin_of(float, float, double, int)", B + "spatial_split.cpp", 27),), "spatial"),
    ((("sbvh::(anonymous namespace)::Builder::make_leaf(sbvh::(anonymous namespace)::NodeTask const&)",
       B + "builder.cpp", 100),), "recursion"),
    ((("sbvh::(anonymous namespace)::Builder::Builder(std::vector<sbvh::Triangle> const&)", B + "builder.cpp", 70),),
     "setup"),
    ((("sbvh::(anonymous namespace)::Builder::run(sbvh::BuildStats*)", B + "builder.cpp", 260),), "setup"),
    # std::sort's out-of-line pieces on sort keys: no base/sbvh frame, still the sort.
    ((("void std::__introsort_loop<sbvh::SortKey*, long, cmp>(sbvh::SortKey*, sbvh::SortKey*, long, cmp)",
       "/usr/include/c++/12/bits/stl_algo.h", 1900),), "sort"),
    ((("scene::load_gltf(std::string const&)", "/src/base/scene/gltf_loader.cpp", 10),), "unattributed"),
    ((("sbvh::(anonymous namespace)::Builder::unknown_helper()", B + "builder.cpp", 10),), "builder_other"),
    ((), "unattributed"),
])
def test_an_instruction_counts_in_the_phase_of_its_innermost_builder_frame(chain, phase):
    assert prof.phase_of(frames(*chain), SORT_LINE) == phase


def test_a_repository_folder_named_sbvh_is_not_the_builder():
    assert not prof.in_builder_source("/home/u/sbvh/base/core/bounds.h")
    assert prof.in_builder_source("/home/u/sbvh/base/sbvh/builder.cpp")
    assert prof.in_builder_source("/b/variants/TaskingOnly/base/sbvh/builder.cpp")


def test_the_sort_call_is_found_in_the_base_source():
    line = prof.sort_call_line(paths.ROOT / "base" / "sbvh" / "object_split.cpp")
    assert line is not None
    text = (paths.ROOT / "base" / "sbvh" / "object_split.cpp").read_text().splitlines()[line - 1]
    assert "sort_keys(" in text


def test_callgrind_files_are_read_own_costs_and_calls_out(tmp_path):
    exe = tmp_path / "sbvh"
    cg = tmp_path / "cg.out"
    cg.write_text(textwrap.dedent(f"""\
        version: 1
        positions: instr
        events: Ir
        ob={exe}
        fl=/src/base/sbvh/builder.cpp
        fn=sbvh::build(std::vector<sbvh::Triangle>)
        0x401000 10
        0x401004 5
        cob=/lib/x86_64-linux-gnu/libc.so.6
        cfn=memmove
        calls=3 0x7000
        0x401008 300
        cfn=sbvh::find_object_split
        calls=1 0x402000
        0x40100c 50
        fn=sbvh::find_object_split
        0x402000 50
        ob=/lib/x86_64-linux-gnu/libc.so.6
        fn=memmove
        0x7000 300
        summary: 365
        """))
    got = callgrind.address_costs(cg, exe)
    assert got.total == 365
    assert dict(got.own) == {0x401000: 10, 0x401004: 5, 0x402000: 50}, "a call within the binary is not counted twice"
    assert dict(got.calls_out) == {0x401008: 300}, "a call out counts at its call site, the callee's own costs not again"
    assert sum(got.own.values()) + sum(got.calls_out.values()) == got.total
    assert got.calls_out_by_callee[("libc.so.6", "memmove")] == 300


def test_a_real_build_is_counted_inside_sbvh_build_alone():
    if shutil.which("valgrind") is None:
        pytest.skip("valgrind is not installed (make deps)")
    exe = real_binary("clang", "NoOpenMP")
    scene = paths.GENERATED_SCENES / "tiny.glb"
    if exe is None or not scene.exists():
        pytest.skip("needs the clang build and the generated scenes (make build scenes)")
    a = prof.count_instructions(exe, scene, timeout=600)
    b = prof.count_instructions(exe, scene, timeout=600)
    assert a.total > 0 and a.total == b.total, "a count is repeatable"
    assert sum(a.own.values()) + sum(a.calls_out.values()) == a.total, "every instruction is the binary's or a call out"
    # The whole process (loading, report, hashes) executes more than the build.
    assert a.total < whole_process(exe, scene)


def whole_process(exe, scene):
    """callgrind's count of the whole `sbvh build` process."""
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "cg"
        subprocess.run(["valgrind", "--tool=callgrind", f"--callgrind-out-file={out}", str(exe), "build", str(scene),
                        "--quiet"], check=True, capture_output=True)
        return sum(callgrind.exclusive_costs(out).values())


@pytest.mark.parametrize("function,phase", [
    ("sbvh::chop_reference(sbvh::Triangle const&, sbvh::Bounds const&, int, float const*, int, int, sbvh::Bounds*)",
     "spatial"),
    ("sbvh::find_object_split(sbvh::Reference const*, unsigned int, int, sbvh::SortKey*)", "object_sweep"),
    ("void std::vector<sbvh::Node, std::allocator<sbvh::Node> >::_M_assign_aux<sbvh::Node*>(sbvh::Node*)", "setup"),
    ("scene::load(std::string const&)", "unattributed"),
])
def test_a_builder_function_without_a_source_line_goes_by_its_name(function, phase):
    assert prof.phase_of(frames((function, "??", 0)), SORT_LINE) == phase


def fake_cell(compiler, total, spatial_share):
    phases = {k: 0.0 for k in prof.PHASES}
    phases["spatial"] = total * spatial_share
    phases["sort"] = total - phases["spatial"]
    rows = {k: 0.0 for k in list(prof.PHASES) + list(prof.OTHER_ROWS)}
    rows["spatial"], rows["kernel"] = 300.0, 100.0
    return {"schema": prof.SCHEMA, "scene": "dragon", "triangles": 871414, "compiler": compiler,
            "instructions": {"total": total, "by_phase": phases},
            "time": {"hz": 1999, "builds": 4, "samples": 400.0, "by_row": rows,
                     "ms_per_build": {k: 1000 * n / 1999 / 4 for k, n in rows.items()},
                     "share_ci95": {k: list(prof.binomial_interval(n, 400)) for k, n in rows.items()}},
            "same_code": {"scene": "scenes/generated/interior-10k.glb", "profile_binary": 5, "timed_binary": 5}}


def test_the_table_gives_each_phase_per_compiler_and_their_ratio():
    text = prof.table([fake_cell("clang", 30e9, 0.5), fake_cell("gcc", 36e9, 0.25)])
    assert text.startswith("### dragon (871,414 triangles)")
    spatial = next(line for line in text.splitlines() if line.startswith("| spatial binning"))
    # gcc's columns come first (paths.COMPILERS), then clang's.
    assert "| 9.000 | 25.0 | 38 | 75.0 [" in spatial and "| 15.000 | 50.0 | 38 | 75.0 [" in spatial
    assert "gcc executes 1.200x clang's instructions" in text
    assert "(+0; the dynamic linker's lazy binding left out)" in text


def test_a_share_s_interval_is_wilson_s():
    lo, hi = prof.binomial_interval(300, 400)
    assert lo < 0.75 < hi and hi - lo == pytest.approx(0.0847, abs=0.002)
    assert prof.binomial_interval(0, 0) == (0.0, 0.0)


def test_bad_arguments_are_clear_errors(tmp_path):
    import build_profile
    with pytest.raises(SystemExit, match="none of the scenes is available: no-such-scene"):
        build_profile.main(["--scenes", "no-such-scene", "--results", str(tmp_path)])
    with pytest.raises(SystemExit):
        build_profile.main(["--reps", "0"])
    assert not any(tmp_path.iterdir()), "nothing written"
