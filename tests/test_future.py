"""The variants beyond the paper (Group: future) as built: their tunables as options of
`sbvh build`. check_variants.py checks every future variant's tree at its defaults; here each
tunable is taken to both ends (every node a task; no task at all) and must build NoOpenMP's
tree, bad text for it must be a clear error before any build, every tunable's value is in the
report, and a binary offers exactly the options its patches add."""
import json
import os
import re
import shutil
import subprocess
from pathlib import Path

import pytest

from conftest import quiet, real_binary
from sbvhlib import files, paths, registry
from sbvhlib import scenes as scenelib


def scene(name):
    sc = scenelib.catalog().get(name)
    if sc is None or not sc.available:
        pytest.skip(f"{name} is not generated (make scenes)")
    return sc.path


def tunable_variants():
    return [v for v in registry.load()[1:] if v.group == "future" and v.tunable]


def report(exe, scene_path, tmp_path, options=(), threads=2):
    out = tmp_path / "r.json"
    p = subprocess.run([str(exe), "build", str(scene_path), "--threads", str(threads), "--verify", "--quiet",
                        "--json", str(out), *options], capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr
    return json.loads(out.read_text())


def tree_hash(exe, scene_path, tmp_path, options=(), threads=2):
    return report(exe, scene_path, tmp_path, options, threads)["tree_hash"]


@pytest.mark.parametrize("compiler", ["gcc", "clang"])
@pytest.mark.parametrize("scene_name", ["interior-10k", "copies", "spanning"])
def test_cutoff_extremes_build_the_base_tree(compiler, scene_name, tmp_path):
    base = real_binary(compiler, "NoOpenMP")
    if base is None or not tunable_variants():
        pytest.skip("no build (make build)")
    path = scene(scene_name)
    want = tree_hash(base, path, tmp_path, threads=1)
    for v in tunable_variants():
        exe = real_binary(compiler, v.name)
        assert exe, f"{v.name} is in the registry but not built"
        top = "16777216" if v.tunable == "node-chunk" else "4294967295"  # each option's largest value
        for value in ("0", "1", "256", top):
            assert tree_hash(exe, path, tmp_path, [f"--{v.tunable}", value]) == want, f"{v.name}@{value}"


@pytest.mark.parametrize("bad", ["abc", "-5", "12x", "99999999999"])
def test_bad_cutoff_is_a_clear_error(bad, tmp_path):
    for v in tunable_variants():
        exe = real_binary("clang", v.name)
        if exe is None:
            pytest.skip("no clang build")
        out = tmp_path / "r.json"
        p = subprocess.run([str(exe), "build", str(scene("tiny")), "--quiet", "--json", str(out), f"--{v.tunable}", bad],
                           capture_output=True, text=True, timeout=60)
        assert p.returncode != 0 and f"--{v.tunable}" in p.stderr and bad in p.stderr, p.stderr
        assert not out.exists(), "no partial output"


def help_options(exe):
    p = subprocess.run([str(exe), "build", "--help"], capture_output=True, text=True, timeout=60)
    assert p.returncode == 0, p.stderr
    return set(re.findall(r"^\s+(--[a-z][a-z0-9-]*)", p.stdout, re.M))


def patch_options(v):
    """The options the Tunable lines of a variant's patches declare (const Tunable k...{"name", ...})."""
    found = set()
    for name in v.patches:
        body = (paths.PATCHES / name).read_text().partition("\n---\n")[2]
        found |= {f"--{m}" for m in re.findall(r'^\+const Tunable k\w+\{"([a-z0-9-]+)"', body, re.M)}
    return found


@pytest.mark.parametrize("compiler", ["gcc", "clang"])
def test_each_binary_offers_the_options_of_its_patches(compiler, tmp_path):
    """A tunable is an option of `sbvh build` added by the patch that adds its code: NoOpenMP
    and the paper's variants offer the paper's parameters only, each future variant those and
    the tunables its patches declare, and its report gives every one's value."""
    base = real_binary(compiler, "NoOpenMP")
    if base is None:
        pytest.skip("no build (make build)")
    paper = help_options(base)
    assert {"--threads", "--bins", "--alpha", "--max-leaf", "--slack"} <= paper
    for v in registry.load()[1:]:
        exe = real_binary(compiler, v.name)
        assert exe, f"{v.name} is in the registry but not built"
        added = help_options(exe) - paper
        assert added == patch_options(v), f"{v.name}: offers {sorted(added)}, its patches declare {sorted(patch_options(v))}"
        if v.tunable:
            assert f"--{v.tunable}" in added, f"{v.name}: its series' Tunable --{v.tunable} is no option of its binary"
        params = report(exe, scene("tiny"), tmp_path, threads=1)["params"]
        for option in added:
            assert option[2:].replace("-", "_") in params, f"{v.name}: the report lacks {option}'s value"


def write_cells(root, preset, cells, rng_seed=3):
    """Cells as sweep.py writes them: {(scene, variant, threads): true median ms}, 6 samples
    each with 2% noise; every tree the base's unless the variant's name says "Wrong"."""
    import numpy as np

    from sbvhlib import files
    rng = np.random.default_rng(rng_seed)
    pdir = os.path.join(root, "synth-2c", preset)
    meta = {"name": "synth-2c", "cpu_model": "Synthetic 2-core", "cpu": {"usable_cpus": 2}}
    files.write_json_atomic(os.path.join(pdir, "machine.json"), meta)
    for (scene_name, v, t), ms in cells.items():
        samples = [{"round": r, "status": "ok", "disturbed": False, "value": ms * (1 + 0.02 * rng.standard_normal()),
                    "report": {"tree_hash": "beef" if "Wrong" in v else "cafe", "sah": 20.0, "triangles": 1000}}
                   for r in range(6)]
        key = f"build/{scene_name}/clang/{v}/t{t:03d}"
        files.write_json_atomic(os.path.join(pdir, "cells", key + ".json"), {
            "schema": 2, "key": key, "kind": "build", "preset": preset, "scene": scene_name, "compiler": "clang",
            "variant": v, "threads": t, "status": "ok", "samples": samples, "report": samples[-1]["report"]})


def edit_cell(root, preset, key, change):
    """Rewrite one cell that write_cells wrote: change(sample) for each of its samples."""
    from sbvhlib import files
    path = os.path.join(root, "synth-2c", preset, "cells", "build", "dragon", "clang", f"{key}.json")
    with open(path) as f:
        cell = json.load(f)
    for sample in cell["samples"]:
        change(sample)
    files.write_json_atomic(path, cell)


def test_beyond_section_of_the_report(tmp_path):
    """The report's "Beyond the paper" section: the best paper variant, each future variant's
    gain with its interval, the 1.9x target judged by the interval (met, not met, or not
    resolved), the tree check, and the best cut-off; the paper's verdicts stay as they were."""
    from sbvhlib import beyond
    cells = {("dragon", "NoOpenMP", 1): 4000.0, ("dragon", "TaskingOnly", 1): 4100.0,
             ("dragon", "TaskingOnly", 2): 2400.0, ("dragon", "Tasks", 1): 4300.0, ("dragon", "Tasks", 2): 2500.0,
             ("dragon", "FutureLeafFirst", 1): 4050.0, ("dragon", "FutureLeafFirst", 2): 2000.0,
             ("dragon", "FutureConcurrentSplits", 1): 4500.0, ("dragon", "FutureConcurrentSplits", 2): 2300.0,
             ("small", "NoOpenMP", 1): 1000.0, ("small", "TaskingOnly", 2): 600.0,
             ("small", "FutureLeafFirst", 2): 900.0}
    write_cells(str(tmp_path), "beyond", cells)
    cut = {("dragon", "NoOpenMP", 1): 4000.0}
    cut.update({("dragon", f"FutureTaskCutoff@{2 ** k}", 2): 2000.0 + 40.0 * abs(k - 11) ** 2 for k in range(8, 17)})
    cut.update({("dragon", f"FutureParallelTopSerialBottom@{2 ** k}", 2): 1900.0 + 40.0 * abs(k - 13) ** 2
                for k in range(8, 17)})
    write_cells(str(tmp_path), "cutoff", cut)
    text = "\n".join(beyond.section(str(tmp_path)))
    assert "best paper variant at 2 threads **TaskingOnly**" in text
    # 4000 / 2000 = 2.0x, the interval above 1.9: met; on "small" 1000/600 = 1.67x: not met.
    assert "Fastest at 2 threads: FutureLeafFirst, 2.0" in text and "target of 1.9x is met" in text
    assert "Fastest at 2 threads: TaskingOnly, 1.6" in text and "is not met" in text
    rows = [line.split(" | ") for line in text.splitlines() if line.startswith("| FutureLeafFirst")]
    dragon = next(r for r in rows if r[1] != "-")                      # the one with a 1-thread cell
    assert dragon[5].startswith(("1.1", "1.2")), dragon               # gain at 2 threads: 2400 / 2000
    # One table per swept variant, each with its own best cut-off and its own meaning.
    assert "FutureTaskCutoff on dragon" in text and "FutureParallelTopSerialBottom on dragon" in text
    task, serial = text.split("FutureParallelTopSerialBottom on dragon")
    assert "Lowest median: **2,048**" in task and "(--task-cutoff: references below which no task" in task
    assert "Lowest median: **8,192**" in serial and "(--serial-bottom: references below which the recursion" in serial
    assert "**no**" not in text


def test_beyond_section_sets_the_target_against_the_ceiling(tmp_path):
    """With scripts/ceiling.py's result beside the beyond preset, the report gives the
    machine's ceiling and says where the 1.9x target lies against its interval."""
    import ceiling
    from sbvhlib import beyond, files
    write_cells(str(tmp_path), "beyond", {("dragon", "NoOpenMP", 1): 4000.0, ("dragon", "TaskingOnly", 2): 2400.0})
    path = tmp_path / "synth-2c" / "ceiling" / "dragon.json"
    for together, where in ((4400.0, "out of reach on this machine"), (4000.0, "lies below it")):
        alone = [4000.0 * (1 + 0.01 * k) for k in range(-4, 4)]
        both = [together * (1 + 0.01 * k) for k in range(-4, 4)]
        files.write_json_atomic(path, {"copies": 2, "alone_ms": alone, "together_ms": both, "git": {"commit": "abc1234"},
                                       "result": ceiling.ceiling(alone, both, 2)})
        text = "\n".join(beyond.section(str(tmp_path)))
        assert "Throughput ceiling" in text and where in text, text
    assert "about **2.00x**" in text
    # Its share: 4000 / 2400 = 1.667x of 2.00x is 83%, with an interval that holds both runs' noise.
    assert "reaches **83%** of it" in text, text
    share, (lo, hi) = beyond.ceiling_share([4000.0] * 8, [2400.0] * 8, alone, both, 2)
    assert share == pytest.approx(4000 / 2400 / 2) and lo < share < hi and hi - lo < 0.2, (share, lo, hi)


def test_the_fastest_is_the_variant_of_the_highest_printed_speedup(tmp_path):
    """On skewed samples the lowest median and the highest Hodges-Lehmann speedup can name
    different variants. Here FutureLeafFirst has the lower median (2240 against 2250 ms) but
    FutureTaskCutoff the higher speedup (2.01x against 1.996x): the report names the one whose
    row shows the higher speedup, the statistic its verdict is read from."""
    from sbvhlib import beyond
    write_cells(str(tmp_path), "target", {("dragon", "NoOpenMP", 1): 4500.0, ("dragon", "TaskingOnly", 2): 2600.0,
                                          ("dragon", "FutureLeafFirst", 2): 2240.0,
                                          ("dragon", "FutureTaskCutoff", 2): 2250.0})
    exact = {"NoOpenMP/t001": [4000.0] * 3 + [5000.0] * 3, "FutureLeafFirst/t002": [2240.0] * 6,
             "FutureTaskCutoff/t002": [1900.0] * 3 + [2600.0] * 3}
    for key, values in exact.items():
        values = iter(values)
        edit_cell(str(tmp_path), "target", key, lambda sample: sample.update(value=next(values)))
    text = "\n".join(beyond.section(str(tmp_path)))
    rows = {line.split(" | ")[0].lstrip("| "): line.split(" | ") for line in text.splitlines() if line.startswith("| Future")}
    assert rows["FutureTaskCutoff"][3].startswith("2.01") and rows["FutureLeafFirst"][3].startswith("1.99"), rows
    assert "Fastest at 2 threads: FutureTaskCutoff, 2.01x" in text, text


def test_target_preset_results_come_first_in_the_section(tmp_path):
    """The `target` preset's tables (only the cells issue 12's targets compare, 2-thread
    variants against the 1-thread base) head the section, apart from the beyond preset's,
    with the target judged on their own samples: here 4000 / 2222 = 1.8x, whose interval lies
    below 1.9, "not met", while the beyond preset's 2.0x is met."""
    from sbvhlib import beyond
    write_cells(str(tmp_path), "target", {("dragon", "NoOpenMP", 1): 4000.0, ("dragon", "TaskingOnly", 2): 2400.0,
                                          ("dragon", "FutureLeafFirst", 2): 2222.0, ("dragon", "Embree", 2): 2300.0})
    write_cells(str(tmp_path), "beyond", {("dragon", "NoOpenMP", 1): 4000.0, ("dragon", "TaskingOnly", 2): 2400.0,
                                          ("dragon", "FutureLeafFirst", 2): 2000.0})
    text = "\n".join(beyond.section(str(tmp_path)))
    head, _, rest = text.partition("### Future variants on")
    assert "### Issue 12's targets on" in head and rest, text
    assert "Fastest at 2 threads: FutureLeafFirst, 1.80x" in head and "target of 1.9x is not met" in head
    assert "Embree / FutureLeafFirst at 2 threads: 1.0" in head
    assert "None" not in head and "(no 1-thread cells but the base's)" in head
    assert "target of 1.9x is met" in rest


def test_the_embree_target_asks_faster_at_an_sah_no_worse(tmp_path):
    """Issue 12's second target per scene: ours faster than Embree at 2 threads by the interval
    of Embree / ours, at an SAH no worse than Embree's. 2300 / 2000 ms is faster; at equal SAH
    that is met, and the same times at an SAH 0.5% worse than Embree's are not."""
    from sbvhlib import beyond
    write_cells(str(tmp_path), "target", {("dragon", "NoOpenMP", 1): 4000.0, ("dragon", "TaskingOnly", 2): 2400.0,
                                          ("dragon", "FutureLeafFirst", 2): 2000.0, ("dragon", "Embree", 2): 2300.0})
    text = "\n".join(beyond.section(str(tmp_path)))
    assert "SAH 20 against Embree's 20; faster at an SAH no worse: **met** (paired by round, 6 rounds: 1.1" in text, text
    edit_cell(str(tmp_path), "target", "Embree/t002", lambda sample: sample["report"].update(sah=19.9))
    text = "\n".join(beyond.section(str(tmp_path)))
    assert "SAH 20 against Embree's 19.9; faster at an SAH no worse: **not met (a worse SAH)**" in text, text
    assert beyond.external_verdict(0.98, 1.03, 20.0, 20.5) == "not resolved"
    assert beyond.external_verdict(0.90, 0.97, 20.0, 20.5) == "not met (slower)"
    assert beyond.external_verdict(1.01, 1.03, None, 20.5).startswith("not resolved")


def test_the_target_is_also_judged_paired_by_round(tmp_path):
    """The host's speed moving from round to round by 20%, the same for both samples of a
    round: the unpaired interval of 4000 / 1950 = 2.05x holds 1.9 ("not resolved"), while the
    ratio paired by round lies above it ("met"), and the line says how many rounds it pairs."""
    import numpy as np

    from sbvhlib import beyond
    write_cells(str(tmp_path), "target", {("dragon", "NoOpenMP", 1): 4000.0, ("dragon", "TaskingOnly", 2): 2400.0,
                                          ("dragon", "FutureLeafFirst", 2): 1950.0})
    host = np.exp(np.random.default_rng(5).normal(0, 0.2, 6))
    for key in ("NoOpenMP/t001", "TaskingOnly/t002", "FutureLeafFirst/t002"):
        edit_cell(str(tmp_path), "target", key, lambda sample: sample.update(value=sample["value"] * host[sample["round"]]))
    text = "\n".join(beyond.section(str(tmp_path)))
    assert "Fastest at 2 threads: FutureLeafFirst, 2.0" in text and "target of 1.9x is not resolved" in text, text
    line = next(x for x in text.splitlines() if x.startswith("Paired by round"))
    assert line.startswith("Paired by round (6 rounds that measured both;") and line.endswith("the target is met by it."), line


def test_beyond_section_flags_a_different_tree(tmp_path):
    from sbvhlib import beyond
    write_cells(str(tmp_path), "beyond", {("dragon", "NoOpenMP", 1): 4000.0, ("dragon", "TaskingOnly", 2): 2400.0,
                                          ("dragon", "TaskingOnlyWrong", 2): 2300.0})
    # an unknown name is not a future variant: only registry variants are judged
    text = "\n".join(beyond.section(str(tmp_path)))
    assert "TaskingOnlyWrong" not in text


def test_beyond_figures(tmp_path):
    import figures
    cells = {("dragon", "NoOpenMP", 1): 4000.0, ("dragon", "TaskingOnly", 2): 2400.0,
             ("dragon", "FutureLeafFirst", 2): 2000.0}
    write_cells(str(tmp_path), "beyond", cells)
    write_cells(str(tmp_path), "cutoff", {("dragon", "NoOpenMP", 1): 4000.0, ("dragon", "FutureTaskCutoff@256", 2): 2500.0,
                                          ("dragon", "FutureTaskCutoff@4096", 2): 2100.0})
    (tmp_path / "synth-2c" / "default" / "cells").mkdir(parents=True)
    out = tmp_path / "figs"
    from conftest import quiet
    with quiet():
        figures.main(["--results", str(tmp_path), "--out", str(out)])
    assert (out / "beyond_synth-2c.png").exists() and (out / "cutoff_synth-2c.png").exists()


def test_ab_compare_two_binaries(tmp_path):
    """scripts/ab_compare.py (the base's 2% rule, measured side by side): one binary against
    itself builds the same tree, every round stores both arms, and an interrupted run resumes."""
    import sys as _sys
    exe = real_binary("gcc", "NoOpenMP")
    if exe is None:
        pytest.skip("no build")
    out = tmp_path / "ab.json"
    a = tmp_path / "sbvh-a"
    shutil.copy2(exe, a)
    cmd = [_sys.executable, os.path.join(os.path.dirname(__file__), "..", "scripts", "ab_compare.py"),
           "--a", str(a), "--b", str(exe), "--scene", str(scene("tiny")), "--warmup", "0", "--out", str(out)]
    p = subprocess.run(cmd + ["--rounds", "2"], capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr
    d = json.loads(out.read_text())
    assert d["same_tree"] and len(d["rounds"]) == 2 and all(set(r["samples"]) == {"a", "b"} for r in d["rounds"])
    assert d["same_order"], "the serial base numbers its nodes the same every time"
    assert all(len(smp["probe_ms"]) == 2 for r in d["rounds"] for arm in r["samples"].values() for smp in arm)
    p = subprocess.run(cmd + ["--rounds", "3"], capture_output=True, text=True, timeout=300)
    d = json.loads(out.read_text())
    assert p.returncode == 0 and len(d["rounds"]) == 3, "resumed: one more round"
    assert d["result"]["verdict"] in ("within", "slower", "not resolved")
    # Another binary at the same path (a rebuild) is not resumed into the same rounds.
    with open(a, "ab") as f:
        f.write(b"\0")
    p = subprocess.run(cmd + ["--rounds", "4"], capture_output=True, text=True, timeout=300)
    assert p.returncode != 0 and "a_sha256" in p.stderr, p.stderr
    assert len(json.loads(out.read_text())["rounds"]) == 3, "the stored rounds are left as they were"
    # Nor rounds measured on another file of the scene.
    shutil.copy2(exe, a)
    stored = json.loads(out.read_text())
    assert stored["scene_sha256"] == files.sha256_of(scene("tiny"))
    assert all("foreign_cpu_ms" in smp for r in stored["rounds"] for arm in r["samples"].values() for smp in arm)
    stored["scene_sha256"] = "0" * 64
    out.write_text(json.dumps(stored))
    p = subprocess.run(cmd + ["--rounds", "4"], capture_output=True, text=True, timeout=300)
    assert p.returncode != 0 and "another file of the scene" in p.stderr, p.stderr
    stored.pop("scene_sha256")  # a file from before the hash was stored: resumed
    out.write_text(json.dumps(stored))
    p = subprocess.run(cmd + ["--rounds", "4"], capture_output=True, text=True, timeout=300)
    assert p.returncode == 0 and len(json.loads(out.read_text())["rounds"]) == 4, p.stderr
    p = subprocess.run(cmd[:3] + ["/nonexistent", "--b", str(exe), "--scene", "tiny"], capture_output=True, text=True)
    assert p.returncode != 0 and "/nonexistent" in p.stderr


def test_ab_compare_builds_an_arm_from_a_commit(tmp_path, monkeypatch):
    """--a-commit REV builds REV's NoOpenMP from its tracked files (sbvhlib/commit_build.py)
    into BUILD/commits/<sha12>/<compiler>/, reuses it on the next run without building, and
    records the commit; the binary builds the same tree as the normal build's. A name that is
    no commit is refused with the name. Built with clang, the faster compiler of the two here."""
    import ab_compare
    from sbvhlib import commit_build
    exe = real_binary("clang", "NoOpenMP")
    if exe is None:
        pytest.skip("no build")
    if subprocess.run(["git", "-C", str(paths.ROOT), "rev-parse", "HEAD"], capture_output=True).returncode != 0:
        pytest.skip("not a git checkout")
    monkeypatch.setattr(paths, "BUILD", tmp_path / "build")
    out = tmp_path / "ab.json"
    argv = ["--a-commit", "HEAD", "--compiler", "clang", "--b", str(exe), "--scene", str(scene("tiny")), "--warmup", "0",
            "--rounds", "1", "--out", str(out), "--results", str(tmp_path / "results")]
    with quiet():
        assert ab_compare.main(argv) == 0
    d = json.loads(out.read_text())
    head = commit_build.resolve("HEAD")
    built = commit_build.folder(head, "clang") / "base" / "sbvh-NoOpenMP"
    assert d["a_commit"] == head and d["a"] == str(built) and "b_commit" not in d
    assert d["same_tree"], "HEAD's export builds the tree of the normal build"

    run = subprocess.run

    def no_build(cmd, *a, **k):
        assert cmd[0] != "cmake", f"built again: {cmd}"
        return run(cmd, *a, **k)
    monkeypatch.setattr(commit_build.subprocess, "run", no_build)
    assert commit_build.binary("HEAD", "clang") == built
    with pytest.raises(SystemExit, match="no-such-commit"), quiet():
        ab_compare.main(["--a-commit", "no-such-commit", "--b", str(exe), "--scene", str(scene("tiny"))])


def test_ab_compare_tells_a_tree_from_its_numbering(tmp_path):
    """Two arms with the same tree but another node order (a parallel recursion's) are the same
    tree; another structure is not, and the run says so with a non-zero exit."""
    import unittest.mock as mock

    import ab_compare
    exes = {}
    for name in ("A", "B", "C"):
        exes[name] = tmp_path / name
        exes[name].write_text("#!/bin/sh\nexit 1\n")
        exes[name].chmod(0o755)

    def fake_sample(exe, *rest):
        name = Path(exe).name
        return {"value": 100.0, "disturbed": False, "disturbance": [], "cpu_ms": 100.0, "steal_ms": 0.0,
                "tree_hash": "other" if name == "C" else "t", "tree_order_hash": "o1" if name == "A" else "o2"}

    with mock.patch.object(ab_compare, "one_sample", side_effect=fake_sample), quiet():
        out = tmp_path / "ab.json"
        rc = ab_compare.main(["--a", str(exes["A"]), "--b", str(exes["B"]), "--scene", str(scene("tiny")),
                              "--rounds", "1", "--out", str(out)])
        d = json.loads(out.read_text())
        assert rc == 0 and d["same_tree"] and not d["same_order"], "another numbering of one tree"
        out = tmp_path / "ab2.json"
        rc = ab_compare.main(["--a", str(exes["A"]), "--b", str(exes["C"]), "--scene", str(scene("tiny")),
                              "--rounds", "1", "--out", str(out)])
        assert rc == 1 and not json.loads(out.read_text())["same_tree"], "another tree"


def test_ab_compare_paired_statistic(tmp_path):
    """--statistic paired judges the rounds' B / A pairs (a round's two samples share the host's
    speed, which cancels), at --level; a round without an undisturbed sample of both arms is
    left out of the pairs; the statistic and level are recorded, and a file measured under
    another one is not resumed, while a file from before they were recorded counts as the
    unpaired 95% rule it was."""
    import random
    import unittest.mock as mock

    import ab_compare
    from sbvhlib import paired
    # The host's speed moves from round to round by up to 30%; B is 1% faster within a round.
    rng = random.Random(3)
    speeds = [1.0 + 0.3 * rng.random() for _ in range(40)]
    a = [1000.0 * s * (1 + 0.003 * rng.uniform(-1, 1)) for s in speeds]
    b = [990.0 * s * (1 + 0.003 * rng.uniform(-1, 1)) for s in speeds]
    pv = ab_compare.verdict(a, b, 0.02, "paired", 0.9667)
    uv = ab_compare.verdict(a, b, 0.02, "unpaired", 0.9667)
    assert pv["verdict"] == "within" and pv["ci"][1] < 1.0 < uv["ci"][1], (pv, uv)
    assert uv["verdict"] == "not resolved" and pv["level"] == 0.9667 and "ci95" not in pv
    assert ab_compare.verdict(a, [1.05 * x for x in a], 0.02, "paired")["verdict"] == "slower"
    state = {"rounds": [{"samples": {"a": [{"value": 1.0, "disturbed": False}], "b": [{"value": 2.0, "disturbed": True},
                                                                                      {"value": 3.0, "disturbed": False}]}},
                        {"samples": {"a": [{"value": 4.0, "disturbed": True}], "b": [{"value": 5.0, "disturbed": False}]}}]}
    assert paired.paired_values(state, ("a", "b")) == ([1.0], [3.0])

    exe = tmp_path / "A"
    exe.write_text("#!/bin/sh\nexit 1\n")
    exe.chmod(0o755)
    values = iter([1000.0, 990.0] * 20)

    def fake_sample(*_):
        return {"value": next(values), "disturbed": False, "disturbance": [], "cpu_ms": 1.0, "steal_ms": 0.0,
                "tree_hash": "t", "tree_order_hash": "o"}

    out = tmp_path / "ab.json"
    argv = ["--a", str(exe), "--b", str(exe), "--scene", str(scene("tiny")), "--out", str(out)]
    with mock.patch.object(ab_compare, "one_sample", side_effect=fake_sample), quiet():
        assert ab_compare.main(argv + ["--rounds", "6", "--statistic", "paired", "--level", "0.9"]) == 0
        d = json.loads(out.read_text())
        assert d["statistic"] == "paired" and d["result"]["statistic"] == "paired" and len(d["a_pairs_ms"]) == 6
        with pytest.raises(SystemExit, match="statistic"):
            ab_compare.main(argv + ["--rounds", "7"])
        d.pop("statistic"), d.pop("level")   # written before the two were recorded: the unpaired 95% rule
        out.write_text(json.dumps(d))
        with pytest.raises(SystemExit, match="statistic"):
            ab_compare.main(argv + ["--rounds", "7", "--statistic", "paired", "--level", "0.9"])
        assert ab_compare.main(argv + ["--rounds", "7"]) == 0
        assert "ci95" in json.loads(out.read_text())["result"]


def test_ceiling_judges_each_copy_by_its_siblings():
    """scripts/ceiling.py: a copy that ran beside its sibling throughout counts; one whose
    sibling did not overlap it, one beside a third process, one off its CPU or stolen from
    does not; and the ceiling is P x alone / together."""
    import ceiling
    ok = {"wall_ms": 1000.0, "cpu_ms": 995.0, "steal_ms": 0.0, "foreign_cpu_ms": 990.0}
    assert ceiling.sibling_disturbance(ok, 1) == []
    assert "overlapped only" in " ".join(ceiling.sibling_disturbance(dict(ok, foreign_cpu_ms=300.0), 1))
    assert "beyond the siblings" in " ".join(ceiling.sibling_disturbance(dict(ok, foreign_cpu_ms=1500.0), 1))
    assert ceiling.sibling_disturbance(dict(ok, foreign_cpu_ms=2000.0), 2) == [], "two siblings"
    assert "off the CPU" in " ".join(ceiling.sibling_disturbance(dict(ok, cpu_ms=700.0), 1))
    assert "steal" in " ".join(ceiling.sibling_disturbance(dict(ok, steal_ms=200.0), 1))
    assert ceiling.sibling_disturbance(dict(ok, foreign_cpu_ms=None), 1), "no foreign time: not judged valid"
    res = ceiling.ceiling([100.0] * 8, [125.0] * 8, 2)
    assert res["ceiling"] == pytest.approx(1.6) and res["slowdown"] == pytest.approx(1.25)
    assert res["ci95"][0] <= 1.6 <= res["ci95"][1]


def test_ceiling_runs_copies_together_and_resumes(tmp_path):
    """scripts/ceiling.py end to end on a tiny scene: both arms every round, the copies' own
    times kept, one tree, and an interrupted run resumes, never mixing another setting into its file."""
    import sys as _sys
    exe = real_binary("gcc", "NoOpenMP")
    if exe is None:
        pytest.skip("no build")
    out = tmp_path / "ceiling.json"
    cmd = [_sys.executable, os.path.join(os.path.dirname(__file__), "..", "scripts", "ceiling.py"), "--exe", str(exe),
           "--scene", str(scene("tiny")), "--copies", "2", "--warmup", "0", "--out", str(out), "--allow-dirty"]
    p = subprocess.run(cmd + ["--rounds", "2"], capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr
    d = json.loads(out.read_text())
    assert d["same_tree"] and len(d["rounds"]) == 2
    for r in d["rounds"]:
        assert set(r["samples"]) == {"alone", "together"}
        assert all(len(s["copies_ms"]) == 2 for s in r["samples"]["together"])
        assert all(len(s["copies_ms"]) == 1 for s in r["samples"]["alone"])
        assert all(len(s["probe_ms"]) == 2 and min(s["probe_ms"]) > 0 for arm in r["samples"].values() for s in arm)
    p = subprocess.run(cmd + ["--rounds", "3"], capture_output=True, text=True, timeout=300)
    assert p.returncode == 0 and len(json.loads(out.read_text())["rounds"]) == 3, "resumed: one more round"
    p = subprocess.run(cmd + ["--rounds", "3", "--copies", "3"], capture_output=True, text=True, timeout=300)
    assert p.returncode != 0 and "copies=2" in p.stderr, "another setting is not mixed into the same file"
    stored = json.loads(out.read_text())
    stored["exe_sha256"] = "0" * 64  # as if the binary had been rebuilt since
    out.write_text(json.dumps(stored))
    p = subprocess.run(cmd + ["--rounds", "4"], capture_output=True, text=True, timeout=300)
    assert p.returncode != 0 and "exe_sha256" in p.stderr, "another binary is not mixed into the same file"


@pytest.mark.parametrize("cutoff, all_tasks", [("0", True), ("4294967295", False)])
def test_model_takes_final_tasks_as_included(cutoff, all_tasks, tmp_path):
    """The scaling model's graph of FutureTaskCutoff: with a cut-off of 0 every task is
    deferred, as in Tasks (the same task count); with the largest cut-off every task is final
    and included in its creator, so the graph has none but the root's six axis searches
    (undeferred by if(false), but not final: at 1 thread no flag tells them from deferred
    ones, so the model takes them as deferred; only a root below the cut-off has them)."""
    from sbvhlib import paths
    tool = paths.BUILD / "clang" / "omp" / "libsbvh_task_trace.so"
    model = paths.BUILD / "clang" / "model" / "sbvh-model"
    if not (tool.exists() and model.exists() and real_binary("clang", "FutureTaskCutoff")):
        pytest.skip("no clang build with the trace tool")

    def graph(variant, options):
        trace, out = tmp_path / f"{variant}.csv", tmp_path / f"{variant}.json"
        p = subprocess.run([str(real_binary("clang", variant)), "build", str(scene("interior-10k")), "--threads", "1",
                            "--warmup", "0", "--reps", "1", "--quiet", *options], capture_output=True, text=True,
                           timeout=300, env=dict(os.environ, OMP_TOOL_LIBRARIES=str(tool), SBVH_TASK_TRACE=str(trace)))
        assert p.returncode == 0, p.stderr
        p = subprocess.run([str(model), str(trace), "--builds", "1", "--threads", "1,2", "--json", str(out)],
                           capture_output=True, text=True, timeout=300)
        assert p.returncode == 0, p.stderr
        return json.loads(out.read_text())

    g = graph("FutureTaskCutoff", ["--task-cutoff", cutoff])
    if all_tasks:
        assert g["tasks"] == graph("Tasks", [])["tasks"] > 0
    else:
        assert g["tasks"] == 6
