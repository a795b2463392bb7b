"""Figures and REPORT.md (scripts/figures.py, report.py) from synthetic result sets of a 2-core
and a 32-core machine (tests/synthetic.py), and the statistics behind the verdicts."""
import math
import os

import numpy as np
import pytest

import figures
import report
import synthetic
from conftest import quiet
from sbvhlib import figures as figlib
from sbvhlib import stats

THREADS_32 = [1, 2, 3, 4, 6, 8, 12, 16, 24, 32]


def test_every_variant_has_a_colour_of_its_own():
    """A figure tells the variants apart by colour first (a group shares a line style), so no
    two variants of the registry may share one: the palette must grow with the registry."""
    colours = list(figlib.COLORS.values())
    assert len(colours) == len(set(colours)), sorted(figlib.COLORS.items(), key=lambda kv: kv[1])


def test_figures_from_synthetic_results(tmp_path):
    d = str(tmp_path)
    synthetic.write(d, "synth-2c", 2, [1, 2], synthetic.Model(), with_renders=False)
    synthetic.write(d, "synth-32c", 32, THREADS_32, synthetic.Model(seed=2, timed_out=[("gcc", "ParallelFor", 32)]))
    with quiet():
        assert figures.main(["--results", d]) == 0
    fig = os.path.join(d, "figures")
    for stem in ("fig5_renders_synth-32c", "fig6_build_time_gcc_synth-32c", "fig7_build_time_clang_synth-32c",
                 "fig6_build_time_gcc_synth-2c", "fig8_scaling_synth-32c_big", "fig9_render_time_synth-32c",
                 "fig9b_locality_synth-32c", "error_vs_time_synth-32c", "time_to_image_synth-32c", "sah_vs_build_synth-32c"):
        for ext in ("png", "svg"):
            p = os.path.join(fig, f"{stem}.{ext}")
            assert os.path.exists(p) and os.path.getsize(p) > 1000, f"missing or empty {stem}.{ext}"
    assert not any(f.startswith("fig8") and "synth-2c" in f for f in os.listdir(fig)), \
        "figure 8 is drawn for the machine with the most threads only"
    svg = open(os.path.join(fig, "fig8_scaling_synth-32c_big.svg")).read()
    assert "timed out (at most)" in svg, "figure 8 shows the time-out as a bound"
    table = open(os.path.join(fig, "speedup.md")).read()
    assert "synth-32c" in table and "> " in table, "speedup table names machines and marks time-outs"
    assert open(os.path.join(fig, "speedup.csv")).read().count("\n") > 100
    with quiet():
        assert report.main(["--results", d]) == 0
    text = open(os.path.join(d, "REPORT.md")).read()
    for key in ("1", "2", "3", "4a", "4b", "5a", "5b", "5c", "6a", "6b", "6c", "7a", "7b", "8", "9"):
        assert f"### {key}. " in text, f"claim {key} missing from the report"
    assert "Noise floor" in text or "noise floor" in text
    assert "Null controls" in text and "Precision reached" in text


def test_median_interval_is_the_order_statistics_one():
    assert all(math.isnan(x) for x in stats.median_ci([1, 2, 3, 4, 5])), "5 samples cannot give 95%"
    assert stats.median_ci(range(1, 7)) == (1.0, 6.0)   # 96.9% coverage
    assert stats.median_ci(range(1, 21)) == (6.0, 15.0)  # the textbook pair for n = 20
    assert stats.relative_half_width([100.0] * 6) == 0.0


def test_ratio_and_its_tests():
    rng = np.random.default_rng(1)
    x = np.exp(rng.normal(0, 0.02, 10)) * 1.10
    y = np.exp(rng.normal(0, 0.02, 10))
    r, (lo, hi) = stats.ratio(x, y)
    assert 1.05 < lo < r < hi < 1.15 and abs(r - 1.10) < 0.03
    assert stats.shifted_p(x, y, 1.0, "greater") < 0.001
    assert stats.shifted_p(x, y, 1.2, "less") < 0.001
    assert stats.tost(x, y, 0.05) > 0.5, "10% apart is not the same within 5%"
    assert stats.tost(y * 1.005, y, 0.05) < 0.01, "0.5% apart is the same within 5%"
    r, (lo, hi) = stats.ratio([1, 2], [1, 2])
    assert lo == 0.0 and math.isinf(hi), "too few samples: no interval"


def test_paired_ratio_inverts_the_signed_rank_test():
    """stats.paired_ratio's interval ends are where scipy's exact Wilcoxon signed-rank test of
    the log ratios, shifted by the end, crosses 5%: just inside it is not rejected, just outside
    it is; and its estimate is the median of the Walsh averages."""
    from scipy.stats import wilcoxon
    rng = np.random.default_rng(7)
    x = 4000 * np.exp(rng.normal(0, 0.03, 14))
    y = 2000 * np.exp(rng.normal(0, 0.03, 14))
    r, (lo, hi) = stats.paired_ratio(x, y)
    d = np.log(x) - np.log(y)
    walsh = [(d[i] + d[j]) / 2 for i in range(14) for j in range(i, 14)]
    assert r == pytest.approx(math.exp(np.median(walsh)))
    for end in (lo, hi):
        for nudge, rejected in ((1e-6, False), (-1e-6, True)):
            shift = math.log(end) + (nudge if end == lo else -nudge)
            p = wilcoxon(d - shift, method="exact").pvalue
            assert (p <= 0.05) == rejected, (end, nudge, p)
    assert stats.paired_ratio([1, 2, 3, 4, 5], [1, 2, 3, 4, 5])[1] == (0.0, math.inf), "5 pairs cannot give 95%"
    with pytest.raises(ValueError):
        stats.paired_ratio([1, 2], [1])


def test_pairing_cancels_what_a_round_shares():
    """A host whose speed moves by 15% from round to round, the same for both samples of a
    round: the unpaired interval of x / y is wide, the paired one narrow, and both hold 2."""
    rng = np.random.default_rng(3)
    host = np.exp(rng.normal(0, 0.15, 20))
    x = 4000 * host * np.exp(rng.normal(0, 0.01, 20))
    y = 2000 * host * np.exp(rng.normal(0, 0.01, 20))
    _, (ulo, uhi) = stats.ratio(x, y)
    r, (plo, phi) = stats.paired_ratio(x, y)
    assert ulo < 2.0 < uhi and plo < 2.0 < phi and abs(r - 2.0) < 0.02
    assert (phi - plo) < (uhi - ulo) / 5, ((plo, phi), (ulo, uhi))


def test_holm():
    assert stats.holm([0.01, 0.04, 0.03]) == pytest.approx([0.03, 0.06, 0.06])
    assert math.isnan(stats.holm([0.01, float("nan")])[1])


def test_a_controls_power_is_its_tests_rejection_rate():
    import numpy as np
    rng = np.random.default_rng(3)
    x, y = np.exp(rng.normal(0, 0.03, 40)), np.exp(rng.normal(0, 0.03, 40))
    # No effect: the test rejects at about its level, never far above it.
    assert stats.power_of_shift(x, y, 0.0, 0.05) < 0.09
    # 3% with 3% noise and 40 a side is found nearly always; with 5 a side and 10% noise rarely.
    assert stats.power_of_shift(x, y, 0.03, 0.05) > 0.9
    wide = np.exp(rng.normal(0, 0.10, 5))
    assert stats.power_of_shift(wide, wide[::-1], 0.03, 0.05) < 0.2
    # The samples a 3% effect needs grow with the square of the spread: about 4x for 2x.
    n1 = stats.samples_for_power(x, y, 0.03, 0.05)
    n2 = stats.samples_for_power(x ** 2, y ** 2, 0.03, 0.05)
    assert 10 <= n1 <= 26 and 3.0 <= n2 / n1 <= 5.0, (n1, n2)  # about 2 (2.8 x 3% / 3%)^2 / 0.955 = 17
    assert stats.power_of_shift([1.0], y, 0.03, 0.05) != stats.power_of_shift([1.0], y, 0.03, 0.05)  # nan


def test_the_smallest_detectable_effect_shrinks_with_samples_and_needs_enough_of_them():
    import numpy as np
    rng = np.random.default_rng(5)
    few = [np.exp(rng.normal(0, 0.03, 3)) for _ in range(2)]
    six = [np.exp(rng.normal(0, 0.03, 6)) for _ in range(2)]
    many = [np.exp(rng.normal(0, 0.03, 40)) for _ in range(2)]
    assert stats.detectable_effect(*few, 0.05) is None  # 3 against 3 never reach p < 0.05 two-sided
    e6, e40 = stats.detectable_effect(*six, 0.05), stats.detectable_effect(*many, 0.05)
    assert e6 is not None and e40 is not None and e40 < e6, (e6, e40)
    assert 0.01 < e40 < 0.04, e40  # about 2.8 x 3% x sqrt(2 / 40 / 0.955) = 1.9%
    assert stats.power_of_shift(*many, e40, 0.05, b=400) >= 0.8


def test_hierarchical_ratio():
    slow = [list(10.5 + 0.05 * np.arange(5)) for _ in range(4)]
    fast = [list(10.0 + 0.05 * np.arange(5)) for _ in range(4)]
    r, (lo, hi) = stats.hierarchical_ratio(slow, fast)
    assert 1.04 < lo <= r <= hi < 1.06


def _loop_bootstrap(xg, yg, b, seed, f):
    """The two-level bootstrap written as the plain loop it vectorises (reference for the test)."""
    rng = np.random.default_rng(seed)

    def draw(groups):
        chosen = rng.integers(0, len(groups), size=len(groups))
        return np.concatenate([groups[i][rng.integers(0, len(groups[i]), size=len(groups[i]))] for i in chosen])

    rs = np.array([f(draw(xg)) / f(draw(yg)) for _ in range(b)])
    rs = rs[np.isfinite(rs)]
    return np.quantile(rs, 0.025), np.quantile(rs, 0.975)


def test_hierarchical_ratio_matches_the_plain_two_level_bootstrap():
    # Groups of unequal sizes (1 to 7 values) whose means differ, so that both levels matter.
    rng = np.random.default_rng(5)
    xg = [rng.normal(10.0 + rng.normal(0, 0.4), 0.2, size=k) for k in (1, 3, 7, 2, 5, 4)]
    yg = [rng.normal(9.0 + rng.normal(0, 0.4), 0.2, size=k) for k in (6, 1, 2, 5)]
    for stat, f in (("median", np.median), ("cv", lambda v: np.std(v, ddof=1) / np.mean(v) if len(v) > 1 else np.nan)):
        r, (lo, hi) = stats.hierarchical_ratio(xg, yg, b=20000, stat=stat)
        with np.errstate(divide="ignore", invalid="ignore"):
            ref_lo, ref_hi = _loop_bootstrap([np.asarray(g) for g in xg], [np.asarray(g) for g in yg], 20000, 1, f)
        assert lo <= r <= hi or stat == "cv"
        width = ref_hi - ref_lo
        assert abs(lo - ref_lo) < 0.05 * width and abs(hi - ref_hi) < 0.05 * width, (stat, lo, hi, ref_lo, ref_hi)


def test_every_figure_labels_its_axes_plainly_and_has_a_legend(tmp_path, monkeypatch):
    """Issue 41, item 6: every plotted panel of every figure has its axis labels, a title (its
    own or the figure's) and a legend; a log axis's tick labels are plain numbers (1, 2, 4, 8,
    0.5), never 6x10^0. Inspects the figures themselves, drawn, not only their files."""
    import re
    d = str(tmp_path)
    synthetic.write(d, "synth-32c", 32, THREADS_32, synthetic.Model(seed=2, timed_out=[("gcc", "ParallelFor", 32)]))
    seen = []
    real_save = figlib.save

    def inspect(fig, out_dir, name, written):
        fig.canvas.draw()
        seen.append(name)
        for ax in fig.axes:
            if not ax.get_visible() or not ax.axison or not (ax.lines or ax.collections or ax.patches):
                continue   # an image panel or an empty grid cell
            where = f"{name}, panel {ax.get_title()!r}"
            assert ax.get_xlabel(), f"{where}: no x label"
            assert ax.get_title() or (fig._suptitle and fig._suptitle.get_text()), f"{where}: no title"
            row_has_y = any(a.get_ylabel() for a in fig.axes if a.get_position().y0 == ax.get_position().y0)
            assert ax.get_ylabel() or row_has_y, f"{where}: no y label in its row"
            legend = ax.get_legend() or (fig.legends[0] if fig.legends else None)
            # A categorical axis (box plots per variant) names its series in its tick labels instead.
            names = [t.get_text() for t in ax.get_xticklabels() if t.get_text()]
            categorical = bool(names) and not any(re.fullmatch(r"[-0-9.,\u2212 ]+", t) for t in names)
            assert categorical or (legend is not None and legend.get_texts()), f"{where}: no legend"
            for axis, scale in ((ax.xaxis, ax.get_xscale()), (ax.yaxis, ax.get_yscale())):
                if scale != "log":
                    continue
                labels = [t.get_text() for t in axis.get_ticklabels(which="both") if t.get_visible() and t.get_text()]
                assert labels, f"{where}: a log axis without tick labels"
                bad = [t for t in labels if not re.fullmatch(r"-?[0-9]+(\.[0-9]+)?", t)]
                assert not bad, f"{where}: log tick labels {bad} are not plain numbers"
        real_save(fig, out_dir, name, written)

    monkeypatch.setattr(figlib, "save", inspect)
    with quiet():
        assert figures.main(["--results", d]) == 0
    assert any(n.startswith("fig7_build_time_clang") for n in seen) and len(seen) >= 8, seen


def test_a_panel_missing_points_says_why():
    """A scene's panel that lacks the 1-thread points the others have says so, and why where
    the preset leaves them out on large scenes; any other gap is named."""
    panels = {"dragon": {("Tasks", 2)}, "bunny": {("Tasks", 1), ("Tasks", 2)}}
    notes = figlib.missing_note(panels, "default")
    assert list(notes) == ["dragon"] and "1-thread" in notes["dragon"] and "500,000 triangles" in notes["dragon"]
    assert figlib.missing_note(panels, None) == {"dragon": "not measured on this scene: Tasks at 1"}
    assert figlib.missing_note({"a": {("Tasks", 2)}, "b": {("Tasks", 2)}}, "default") == {}
    assert figlib.plain_number(6.0) == "6" and figlib.plain_number(0.25) == "0.25" and figlib.plain_number(1e6) == "1000000"
