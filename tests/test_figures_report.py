"""Figures and REPORT.md (scripts/figures.py, report.py) from synthetic result sets of a
2-core and a 32-core machine, and the statistics behind the verdicts."""
import os
import shutil
import tempfile

import numpy as np

import figures
import report
import sweep
from conftest import quiet
from sbvhlib import files, stats
from sbvhlib import variants as registry

def synth_results(root, name, cpus, threads, seed=1, with_renders=True):
    """A result set as sweep.py writes it, from a model of the paper's claims."""
    rng = np.random.default_rng(seed)
    mdir = os.path.join(root, name)
    meta = {"name": name, "cpu_model": f"Synthetic {cpus}-core", "cpu": {"usable_cpus": cpus, "logical_cpus": cpus,
            "physical_cores": cpus}, "memory_bytes": 2 ** 34, "os": {"name": "TestOS", "kernel": "1", "arch": "x"},
            "compilers": {"gcc": {"cxx_version": "g++ 12"}, "clang": {"cxx_version": "clang 14"}},
            "git": {"commit": "f" * 40, "dirty": False}}
    files.write_json_atomic(os.path.join(mdir, "machine.json"), meta)

    def speed(v, c, t):
        if v == "NoOpenMP":
            return 1.0
        over = 0.96
        if t == 1:
            return over
        if v in ("Tasks", "Taskloop"):
            return over * min(t, 12) ** 0.8
        if v == "TaskingOnly":
            return over * min(t, 12) ** 0.6
        if v == "ParallelFor":
            return 1 / (3 * t) if c == "gcc" else over * min(t, 12) ** 0.78
        s = over * min(t, 3) ** 0.5
        return s * (1.05 if v == "NoTaskingFor" else 1.0) / (1 + 0.02 * max(0, t - 3))

    def write(kind, scene, c, v, t, report, run=None, status="ok", **extra):
        key = sweep.cell_key(kind, scene, c, v, t, run)
        rec = {"schema": 1, "key": key, "kind": kind, "scale": "default", "scene": scene, "compiler": c,
               "variant": v, "threads": t, "run": run, "status": status, "report": report, "machine": meta,
               "git": meta["git"], "started": "2024-01-01T00:00:00", "load_avg_1m_start": 0.1, "machine_busy": False,
               "openmp_runtime": {"name": "libgomp" if c == "gcc" else "libomp", "max_active_levels": 2}}
        rec.update(extra)
        files.write_json_atomic(os.path.join(mdir, "cells", key + ".json"), rec)

    for scene, tris, base in (("big", 500000, 4000.0), ("small", 50000, 400.0)):
        for c in ("gcc", "clang"):
            for v in registry.names():
                for t in ([1] if v == "NoOpenMP" else threads):
                    if c == "gcc" and v == "ParallelFor" and t == max(threads):
                        write("build", scene, c, v, t, None, status="timed_out", timeout_s=60.0,
                              partial_build_ms=[base * 3 * t], build_ms_mean_lower_bound=10000.0)
                        continue
                    ms = list(base / speed(v, c, t) * (1 + 0.01 * rng.standard_normal(5)))
                    order = "0" * 16 if (v == "NoOpenMP" or v.startswith("NoTasking") or t == 1) else f"{rng.integers(1 << 60):016x}"
                    write("build", scene, c, v, t, {"build_ms": ms, "build_ms_median": float(np.median(ms)),
                                                    "sah": 20.25, "tree_hash": "cafe", "tree_order_hash": order,
                                                    "triangles": tris})
    if with_renders:
        png = os.path.join(mdir, "renders", "big", "clang-NoOpenMP-t001-reference.png")
        os.makedirs(os.path.dirname(png))
        import matplotlib.pyplot as plt
        plt.imsave(png, rng.random((16, 16)), cmap="gray")
        for v in registry.names():
            for run in range(3):
                slow = v in ("Tasks", "Taskloop")
                k = list((10.6 if slow else 10.0) + (0.4 if slow else 0.05) * rng.standard_normal(5))
                write("render", "big", "clang", v, 1 if v == "NoOpenMP" else max(threads),
                      {"kernel_ms": k, "kernel_ms_median": float(np.median(k)), "triangles": 500000, "width": 64,
                       "height": 64, "spp": 16, "device": "SynthGPU", "platform": "SynthCL", "build": {"sah": 20.25}},
                      run=run, opencl={"device": "SynthGPU", "device_type": "gpu", "platform": "SynthCL"})
        write("convergence", "big", "clang", "NoOpenMP", 1,
              {"convergence": [{"spp": s, "kernel_ms_median": 2.0 * s, "rmse": 0.4 / s ** 0.5} for s in (1, 2, 4, 8, 16)],
               "reference": {"spp": 64}, "triangles": 500000, "width": 64, "height": 64, "device": "SynthGPU"},
              image=os.path.relpath(png, mdir))


def test_figures_and_report_from_synthetic_results():
    d = tempfile.mkdtemp()
    try:
        synth_results(d, "synth-2c", 2, [1, 2], seed=1, with_renders=False)
        synth_results(d, "synth-32c", 32, [1, 2, 3, 4, 6, 8, 12, 16, 24, 32], seed=2)
        with quiet():
            assert figures.main(["--results", d]) == 0, "figures.py exits 0"
        fig = os.path.join(d, "figures")
        for stem in ("fig5_renders_synth-32c", "fig6_build_time_gcc_synth-32c", "fig7_build_time_clang_synth-32c",
                     "fig6_build_time_gcc_synth-2c", "fig8_scaling_synth-32c_big", "fig9_render_time_synth-32c",
                     "error_vs_time_synth-32c", "sah_vs_build_synth-32c"):
            for ext in ("png", "svg"):
                p = os.path.join(fig, f"{stem}.{ext}")
                assert os.path.exists(p) and os.path.getsize(p) > 1000, f"missing or empty {stem}.{ext}"
        assert not any(f.startswith("fig8") and "synth-2c" in f for f in os.listdir(fig)), \
            "figure 8 is drawn for the machine with the most threads only"
        table = open(os.path.join(fig, "speedup.md")).read()
        assert "synth-32c" in table and "> " in table, "speedup table names machines and marks time-outs"
        assert open(os.path.join(fig, "speedup.csv")).read().count("\n") > 100, "speedup.csv rows"
        with quiet():
            assert report.main(["--results", d]) == 0, "report.py exits 0"
        text = open(os.path.join(d, "REPORT.md")).read()
        for n in range(1, 10):
            assert f"### {n}. " in text, f"claim {n} missing from the report"
        claims = report.make_report(d, os.path.join(d, "R2.md"))
        verdict = {cl.number: cl.overall()[0] for cl in claims}
        expect = {1: report.HOLDS, 2: report.HOLDS, 3: report.HOLDS, 5: report.HOLDS, 7: report.HOLDS,
                  8: report.HOLDS, 9: report.HOLDS}
        for n, v in expect.items():
            assert verdict[n] == v, f"claim {n}: expected {v}, got {verdict[n]}"
        assert verdict[4] in (report.HOLDS, report.PARTLY), f"claim 4: {verdict[4]}"
        assert verdict[6] in (report.HOLDS, report.PARTLY), f"claim 6: {verdict[6]}"
        # A 2-thread machine alone cannot test the claims that need more threads.
        shutil.rmtree(os.path.join(d, "synth-32c"))
        claims = report.make_report(d, os.path.join(d, "R3.md"))
        verdict = {cl.number: cl.overall()[0] for cl in claims}
        assert verdict[1] == report.UNTESTABLE and verdict[4] == report.UNTESTABLE, \
            f"claims 1 and 4 untestable on 2 threads: {verdict[1]}, {verdict[4]}"
        assert verdict[9] == report.HOLDS, "claim 9 holds on 2 threads"
        assert verdict[7] == report.HOLDS, f"claim 7 on 2 threads (the model: gcc regresses, clang does not): {verdict[7]}"
    finally:
        shutil.rmtree(d)


def test_stats():
    lo, hi = stats.median_ci([1, 2, 3, 4, 5])
    assert 1 <= lo <= 3 <= hi <= 5, f"median CI {lo} {hi}"
    r, (a, b) = stats.ratio_ci([10] * 5, [5] * 5)
    assert r == 2 and a == b == 2, "ratio of constants"
    _, p = stats.mann_whitney([1, 2, 3, 4, 5], [6, 7, 8, 9, 10], "less")
    assert p < 0.01, f"clear difference: p {p}"
    _, p = stats.mann_whitney([1, 3, 5, 7, 9], [2, 4, 6, 8, 10])
    assert p > 0.5, f"no difference: p {p}"
    assert abs(stats.min_p_two_sided(5, 5) - 2 / 252) < 1e-12, "min p for 5 and 5"
