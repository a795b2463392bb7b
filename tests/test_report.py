"""REPORT.md's verdicts against synthetic result sets whose truth is known (tests/synthetic.py):
every claim true, every claim false, the true model under 25% noise, a failing null control,
and a 2-thread machine alone. The report must give each claim the verdict its model implies,
never the opposite one, and say "cannot be tested" where the threads are missing."""
import pytest

import synthetic
from sbvhlib import files, report

THREADS_32 = [1, 2, 3, 4, 6, 8, 12, 16, 24, 32]
ALL = ["1", "2", "3", "4a", "4b", "5a", "5b", "5c", "5d", "5e", "6a", "6b", "6c", "7a", "7b", "8", "9"]
NEED_MANY = ["1", "2", "4a", "4b", "6c"]  # need more than 2 threads


def verdicts(tmp_path, sets):
    root = tmp_path / "results"
    for name, cpus, threads, model in sets:
        synthetic.write(str(root), name, cpus, threads, model)
    judged = report.make_report(str(root), str(tmp_path / "REPORT.md"))
    return {j.key: j.overall()[0] for j in judged}, (tmp_path / "REPORT.md").read_text()


def test_every_claim_holds_where_the_model_makes_it_true(tmp_path):
    v, _ = verdicts(tmp_path, [("synth-32c", 32, THREADS_32, synthetic.Model(holds=True))])
    assert v == {k: report.HOLDS for k in ALL}, v


def test_every_claim_fails_where_the_model_makes_it_false(tmp_path):
    v, _ = verdicts(tmp_path, [("synth-32c", 32, THREADS_32, synthetic.Model(holds=False))])
    assert v == {k: report.FAILS for k in ALL}, v


def test_two_threads_cannot_test_the_scaling_claims(tmp_path):
    v, text = verdicts(tmp_path, [("synth-2c", 2, [1, 2], synthetic.Model(holds=True))])
    for k in NEED_MANY:
        assert v[k] == report.UNTESTABLE, (k, v[k])
    for k in set(ALL) - set(NEED_MANY):
        assert v[k] == report.HOLDS, (k, v[k])
    assert "Context" in text  # the 2-thread numbers are shown for what cannot be judged
    # Every render comparison says what it could find (5 fresh builds a side here), every
    # control its power.
    assert "80% power for" in text.split("### 5b.")[1].split("### 5c.")[0]
    assert "power for 3% at" in text and "power" in text.split("- noise floor:")[1].split("\n")[0]


def test_the_machine_with_the_most_threads_decides(tmp_path):
    v, _ = verdicts(tmp_path, [("synth-2c", 2, [1, 2], synthetic.Model(holds=True)),
                               ("synth-32c", 32, THREADS_32, synthetic.Model(holds=True, seed=2))])
    assert v == {k: report.HOLDS for k in ALL}, v


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_25_percent_noise_never_gives_the_opposite_verdict(tmp_path, seed):
    model = synthetic.Model(holds=True, noise=0.25, samples=6, render_builds=3, seed=seed)
    v, text = verdicts(tmp_path, [("synth-32c", 32, THREADS_32, model)])
    assert report.FAILS not in set(v.values()), v
    # The small effects cannot be seen through 25% noise with 6 samples: inconclusive, not "holds".
    for k in ("3", "8", "6b"):
        assert v[k] == report.INCONCLUSIVE, (k, v[k])
    assert "inconclusive" in text


def test_a_failing_null_control_makes_its_verdicts_inconclusive(tmp_path):
    model = synthetic.Model(holds=True, drift_base=0.30, render_control_off=0.20)
    v, text = verdicts(tmp_path, [("synth-2c", 2, [1, 2], model)])
    assert "FAILED" in text and "null control" in text
    for k in ("3", "6a", "7a", "8", "5b", "5c", "5e"):
        assert v[k] == report.INCONCLUSIVE, (k, v[k])
    for k in ("9", "5a", "5d"):  # deterministic: no control needed
        assert v[k] == report.HOLDS, (k, v[k])


def test_locality_without_relayout_data_is_inconclusive(tmp_path):
    root = tmp_path / "results"
    pdir = synthetic.write(str(root), "synth-2c", 2, [1, 2], synthetic.Model(holds=True))
    import shutil
    shutil.rmtree(f"{pdir}/cells/relayout")
    judged = report.make_report(str(root), str(tmp_path / "REPORT.md"))
    v = {j.key: j.overall()[0] for j in judged}
    assert v["5e"] == report.INCONCLUSIVE and v["5d"] == report.HOLDS, v
    assert "no relayout renders" in (tmp_path / "REPORT.md").read_text()


def test_a_timed_out_regression_counts_as_a_lower_bound(tmp_path):
    model = synthetic.Model(holds=True, timed_out=[("gcc", "ParallelFor", 2)])
    v, text = verdicts(tmp_path, [("synth-2c", 2, [1, 2], model)])
    assert v["7a"] == report.HOLDS, v["7a"]
    assert "a lower bound, the smallest of 3 samples" in text


def test_one_timed_out_sample_does_not_decide_a_regression(tmp_path):
    # A single time-out could be a stall of the host: 7a wants 3 samples of a cell.
    model = synthetic.Model(holds=True, timed_out=[("gcc", "ParallelFor", 2)], timeouts=1)
    v, text = verdicts(tmp_path, [("synth-2c", 2, [1, 2], model)])
    assert v["7a"] == report.INCONCLUSIVE, v["7a"]
    assert "fewer than 3 samples" in text


def _one_variant_set(tmp_path, variant_of=lambda i: "NoOpenMP"):
    from sbvhlib import results as resultslib
    cells = [{"kind": "build", "scene": "s", "compiler": "gcc", "variant": variant_of(i), "threads": 1 + i,
              "samples": [{"status": "ok", "value": 10.0, "report": {"sah": 20.0, "tree_hash": "cafe"}}] * 3}
             for i in range(2)]
    return resultslib.MachineResults("m", str(tmp_path / "m" / "bench"), "bench", {}, cells)


def test_claim_9_needs_a_scene_built_by_more_than_one_variant(tmp_path):
    from sbvhlib.report.claims import claim9
    from sbvhlib.report.controls import Context
    alone = claim9(Context(_one_variant_set(tmp_path)))[0]
    assert alone.verdict == report.UNTESTABLE and "not compared (only NoOpenMP)" in "\n".join(alone.lines)
    two = claim9(Context(_one_variant_set(tmp_path, lambda i: ["NoOpenMP", "Tasks"][i])))[0]
    assert two.verdict == report.HOLDS, two.why


def test_locality_judges_tasks_against_taskingonly_as_well(tmp_path):
    # Tasks' extra misses over the base's order that TaskingOnly's order has as well are not
    # what the claim singles out: the comparison against TaskingOnly contradicts it.
    from sbvhlib import results as resultslib
    from sbvhlib.report.claims import locality_part

    def cell(v, misses):
        loc = {"node_fetches_per_ray": 30.0, "layout": {}, "misses_per_ray": {"gpu": {"l1": misses}}}
        return {"kind": "render", "scene": "s", "compiler": "clang", "variant": v, "threads": 1 if v == "NoOpenMP" else 2,
                "samples": [{"status": "ok", "value": 1.0, "report": {"kernel_ms": [1.0], "locality": loc}}] * 3}

    mr = resultslib.MachineResults("m", str(tmp_path), "default", {},
                                   [cell("NoOpenMP", 3.0), cell("TaskingOnly", 3.3), cell("Tasks", 3.3),
                                    cell("Taskloop", 3.3)])
    part = locality_part(mr)
    text = "\n".join(part.lines)
    assert "Tasks / NoOpenMP" in text and "Tasks / TaskingOnly" in text
    assert part.verdict == report.FAILS, part.why


def test_a_machine_with_only_the_beyond_presets_gives_no_paper_verdict(tmp_path):
    # Its cells are read by "Beyond the paper" alone: 'auto' must not take them for the study.
    from sbvhlib import results as resultslib
    for machine, preset in (("study-2c", "default"), ("beyond-2c", "beyond"), ("cutoff-2c", "cutoff"),
                            ("large-2c", "large")):
        (tmp_path / machine / preset / "cells").mkdir(parents=True)
    assert sorted(resultslib.load(str(tmp_path))) == ["study-2c"]
    assert sorted(resultslib.load(str(tmp_path), "beyond")) == ["beyond-2c"]
    assert sorted(resultslib.load(str(tmp_path), "large")) == ["large-2c"]


def test_the_large_section_tabulates_what_each_build_held_and_a_failed_verify(tmp_path):
    from sbvhlib import files
    from sbvhlib.report import large
    assert large.section(str(tmp_path)) == []
    git = {"commit": "a" * 40, "dirty": False}
    pdir = tmp_path / "big-2c" / "large"
    files.write_json_atomic(str(pdir / "machine.json"), {"cpu_model": "Test CPU", "cpu": {"usable_cpus": 2}})

    def cell(kind, variant, threads, report, status="ok"):
        key = f"{kind}/interior-12.8m/gcc/{variant}/t{threads:03d}"
        samples = [{"status": "ok", "value": report["build_ms_median"], "report": report}] if status == "ok" else []
        files.write_json_atomic(str(pdir / "cells" / (key + ".json")),
                                {"schema": 2, "key": key, "kind": kind, "scene": "interior-12.8m", "compiler": "gcc",
                                 "variant": variant, "threads": threads, "status": status, "samples": samples,
                                 "git": git})

    mem = {"peak_resident_bytes": 5 * 2 ** 30, "build_bytes_bound": 6 * 2 ** 30, "limit_bytes": 20 * 2 ** 30}
    cell("build", "NoOpenMP", 1, {"build_ms_median": 91000.0, "references": 14000000,
                                  "verify": {"ok": True, "rays_checked": 15, "points_checked": 192000000},
                                  "duplication_percent": 9.4, "slack_used_percent": 18.8, "slack_fallbacks": 0,
                                  "memory": mem, "tree_hash": "cafe"})
    cell("build", "TaskingOnly", 2, {"build_ms_median": 50000.0, "verify": {"ok": False}, "references": 1,
                                     "memory": mem, "tree_hash": "beef"})
    cell("build", "FutureNodeChunks", 2, {}, status="timed_out")
    text = "\n".join(large.section(str(tmp_path)))
    assert "Test CPU" in text and "aaaaaaaaaaaa" in text
    rows = {line.split(" | ")[0].strip("| "): line for line in text.splitlines() if line.startswith("| ")}
    assert ("| 91.0 | ok (15 rays, 192M points) | 14,000,000 (+9.4%) | 18.8% | 0 | 5.00 | 6.00 | 20.00 | cafe |"
            in rows["NoOpenMP"])
    assert "FAILED" in rows["TaskingOnly"] and "timed_out" in rows["FutureNodeChunks"]


def test_the_first_screen_names_what_each_verdict_rests_on(tmp_path, monkeypatch):
    """Issue 41, item 4: beside every verdict, the result set, project commit and dates it comes
    from (the machine that decides it); then plain sentences counting how the claims fell and
    saying which result set was measured with an older builder than today's."""
    from sbvhlib import result_basis
    monkeypatch.setattr(result_basis, "builder_changes_since", lambda commit, root=None: 3)
    v, text = verdicts(tmp_path, [("synth-2c", 2, [1, 2], synthetic.Model(holds=True)),
                                  ("synth-32c", 32, THREADS_32, synthetic.Model(holds=True, seed=2))])
    head = text.split("## Predicted")[0].split("## Sensitivity")[0]
    rows = [r for r in head.splitlines() if r.startswith("| ") and not r.startswith("| #")]
    assert len(rows) == len(ALL), rows
    for r in rows:  # every claim decided by the 32-thread set, which can test all of them
        assert "`results/synth-32c/default` at fffffff" in r and "(on synth" not in r, r
    assert "rests on" in head.splitlines()[[i for i, r in enumerate(head.splitlines()) if r.startswith("| #")][0]]
    assert f"Of the paper's {len(ALL)} claims and parts of claims: *holds* {len(ALL)} (" in head
    assert "3 commits since then change the builder's sources (base, patches" in head and "`results/synth-2c/default`" in head
    # A 2-thread set alone: its scaling claims wait for a many-core machine, and say so.
    monkeypatch.setattr(result_basis, "builder_changes_since", lambda commit, root=None: 0)
    _, text = verdicts(tmp_path / "two", [("synth-2c", 2, [1, 2], synthetic.Model(holds=True))])
    head = text.split("## Sensitivity")[0]
    assert "go to 2 threads" in head and "older builder" not in head
    assert f"*cannot be tested on this machine* {len(NEED_MANY)} (" in head


def test_a_result_set_knows_whether_the_builder_changed_since():
    from sbvhlib import result_basis
    assert result_basis.builder_changes_since("HEAD") == 0
    assert result_basis.builder_changes_since("f" * 40) is None   # not in this repository
    b = result_basis.basis("m", "default", [{"git": {"commit": "a" * 40, "dirty": True},
                                             "samples": [{"started": "2026-12-02T10:00:00+00:00"},
                                                         {"started": "2026-12-01T09:00:00+00:00"}]}])
    assert b.short() == "`results/m/default` at aaaaaaa (dirty), 2026-12-01..2026-12-02" and b.staleness() is None


# ---------------------------------------------------------------- how one claim is decided

def _claim(ratios, samples=8, seed=0):
    """One greater-than claim (num/den > 1.05) over len(ratios) comparisons, each of
    lognormal samples with 3% noise whose true ratio is given, decided as the report does."""
    import numpy as np
    rng = np.random.default_rng(seed)
    cases = []
    for i, r in enumerate(ratios):
        den = np.exp(rng.normal(0.0, 0.03, samples))
        num = r * np.exp(rng.normal(0.0, 0.03, samples))
        cases.append(report.greater_than(num, den, 1.05, 1.05, f"case {i}", ("s", "c")))
    report.decide(cases, set())
    return report.verdict_of(cases, "")[0]


def test_a_claim_true_in_many_comparisons_holds():
    # 24 comparisons each far beyond the threshold, 5 samples a side (what a short sweep
    # gives): each one alone shows it (p = 1/252 when the samples separate), so the claim must
    # hold, however many scenes test it. Holm over the 24 would ask p < 0.05/24 of one of
    # them, which 5 against 5 can never give.
    assert _claim([1.30] * 24, samples=5) == report.HOLDS


def test_holds_keeps_its_error_at_five_percent_when_one_comparison_sits_on_the_threshold():
    # The least favourable truth for "holds": one comparison exactly at the threshold, the
    # others far beyond it. The claim is then false, and "holds" must come at most 5% of the
    # time (the intersection-union test's level), here within binomial noise of 400 trials.
    wrong = sum(_claim([1.05] + [1.30] * 5, seed=s) == report.HOLDS for s in range(400))
    assert wrong <= 0.05 * 400 + 3 * (0.05 * 0.95 * 400) ** 0.5, wrong


def test_one_contradiction_among_many_is_corrected_for_the_others():
    # True ratio exactly at the threshold in all 12 comparisons: the claim is not contradicted
    # (nothing lies below 1.05), so "does not hold" must stay rare: Holm over the 12 keeps the
    # family-wise error at 5%. Uncorrected, about 1 - 0.95^12 = 46% of the trials would fail it.
    wrong = sum(_claim([1.05] * 12, seed=s) == report.FAILS for s in range(300))
    assert wrong <= 0.05 * 300 + 3 * (0.05 * 0.95 * 300) ** 0.5, wrong


def test_the_noise_floor_is_the_identical_arms_bias_only_where_one_shows(tmp_path):
    """Issue 42, item 2: two identical arms whose interval includes 1 give a floor of 0 (their
    spread is sampling error, already in every comparison's interval); arms that differ beyond
    doubt give a floor of their bias. The sensitivity table judges every claim again at 0, 1, 2
    and 5%, and a floor of 5% turns the small effects a 2%-noise set shows inconclusive."""
    from sbvhlib import results as resultslib
    model = synthetic.Model(holds=True, noise=0.02, samples=12, seed=4)
    root = tmp_path / "results"
    synthetic.write(str(root), "synth-2c", 2, [1, 2], model)
    mr = resultslib.load(str(root))["synth-2c"]
    ctx = report.Context(mr)
    report.measure_noise(ctx)
    assert ctx.floor == 0.0 and "no bias shows" in ctx.floor_text, ctx.floor_text
    mr.noise[1]["samples"] = [dict(s, value=1.2 * s["value"]) for s in mr.noise[1]["samples"]]
    ctx = report.Context(mr)
    report.measure_noise(ctx)
    assert 0.15 < ctx.floor < 0.25 and "excludes 1" in ctx.floor_text, ctx.floor_text
    judged = report.make_report(str(root), str(tmp_path / "REPORT.md"))
    text = (tmp_path / "REPORT.md").read_text()
    table_rows = text.split("## Sensitivity of the verdicts to the noise floor")[1].split("## Machines")[0]
    rows = [r for r in table_rows.splitlines() if r.startswith("| ") and not r.startswith("| #")]
    assert len(rows) == len(judged) and "floor 5%" in table_rows
    at0 = {r.split("|")[1].strip(): r.split("|")[3].strip() for r in rows}
    at5 = {r.split("|")[1].strip(): r.split("|")[-2].strip() for r in rows}
    assert at0["8"] == report.HOLDS and at5["8"] == f"**{report.INCONCLUSIVE}**", (at0["8"], at5["8"])


def test_two_cells_are_compared_only_over_the_rounds_both_were_sampled_in(tmp_path):
    # A cell that reached its precision after 6 rounds is compared with its partner's first 6,
    # not with the 10 that met later host spells too.
    from sbvhlib import results as resultslib

    def cell(v, t, rounds, ms):
        return {"kind": "build", "scene": "s", "compiler": "gcc", "variant": v, "threads": t,
                "samples": [{"status": "ok", "round": r, "value": ms + r, "report": {}} for r in rounds]}

    mr = resultslib.MachineResults("m", str(tmp_path), "default", {},
                                   [cell("NoOpenMP", 1, range(10), 100.0), cell("Tasks", 2, [0, 1, 2, 3, 5, 7], 50.0)])
    base, tasks = mr.pair_ms("s", "gcc", ("NoOpenMP", 1), ("Tasks", 2))
    assert base == [100.0, 101.0, 102.0, 103.0, 105.0, 107.0] and tasks == [50.0, 51.0, 52.0, 53.0, 55.0, 57.0]
    assert len(mr.build_ms("s", "gcc", "NoOpenMP", 1)) == 10


def test_the_noise_arms_of_a_machines_result_sets_pool(tmp_path):
    # Two sets of one machine, each with a 3% bias between its arms at 1% noise, one of them
    # measured 40% slower overall: both sets' arms pool, each over its own joint median, and the
    # floor is the bias.
    import numpy as np

    from sbvhlib import results as resultslib
    from sbvhlib.report.controls import pooled_arms
    rng = np.random.default_rng(11)

    def noise_set(preset, speed):
        cells = [{"kind": "noise", "scene": "s", "compiler": "gcc", "variant": "NoOpenMP", "threads": 1, "arm": arm,
                  "samples": [{"status": "ok", "round": r, "value": speed * (1.03 if arm else 1.0) *
                               float(np.exp(rng.normal(0, 0.01))), "report": {}} for r in range(8)]}
                 for arm in (0, 1)]
        (tmp_path / "m" / preset / "cells").mkdir(parents=True)
        for c in cells:
            files.write_json_atomic(str(tmp_path / "m" / preset / "cells" / f"arm{c['arm']}.json"),
                                    dict(c, schema=2, key=f"noise/s/gcc/NoOpenMP/t001/arm{c['arm']}"))
        return resultslib.load_set("m", str(tmp_path / "m" / preset))

    default = noise_set("default", 1.0)
    noise_set("noise", 1.4)
    (x0, x1, sets), = pooled_arms(default).values()
    assert len(x0) == len(x1) == 16 and sets == ["default (8 and 8)", "noise (8 and 8)"]
    ctx = report.Context(default)
    report.measure_noise(ctx)
    assert 0.02 < ctx.floor < 0.04, ctx.floor_text
