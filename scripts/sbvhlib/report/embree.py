"""Beside the paper: Embree's builder timed like a variant, with no verdict."""
from __future__ import annotations

from typing import TYPE_CHECKING

from .. import results as resultslib
from .. import stats
from ..markdown import table
from .rules import BASE, fmt_ratio

if TYPE_CHECKING:
    from ..results import MachineResults


def embree_section(machines: dict[str, MachineResults]) -> list[str]:
    """Embree beside the variants (README "The Embree row"): read from the results' baseline
    cells, which no verdict above sees."""
    lines = ["Embree 3 (`tools/embree/sbvh-embree`) is the row a user would pick instead of the project: `rtcBuildBVH` "
             "with its high-quality (spatial split) settings, binary, max leaf 8, our SAH costs and reference slack, "
             "timed like a variant's build and its binary tree costed with our SAH formula; and Embree's own CPU ambient "
             "occlusion on the renderer's rays. It is no variant of the paper and enters no verdict. Not like for like: "
             "Embree's time leaves out converting its nodes into our tree (our builder's includes making its tree and "
             "its statistics), Embree splits with its own binned heuristics and leaf rules and caps its threads at the "
             "machine's; its AO traverses its own wide BVH with SIMD on the CPU, a ceiling for rays/s and no measure of "
             "our trees.", ""]
    with_row = [mr for mr in machines.values() if mr.baseline_cells]
    if not with_row:
        return lines + ["No Embree row in these results: the sweep ran without `--embree` (the bench-variants preset has "
                        "it), or `tools/embree/sbvh-embree` was not built (libembree-dev not installed).", ""]
    for mr in with_row:
        lines += [f"On {mr.label()}:", ""]
        rows = []
        for (scene, c, v, t), cell in sorted(mr.baseline_builds.items(), key=lambda kv: (-(mr.triangles(kv[0][0]) or 0),
                                                                                        kv[0][1:])):
            e = [x["value"] for x in resultslib.valid_samples(cell)]
            if not e or not cell.get("report"):
                rows.append([scene, c, t, cell.get("status", "?")] + [""] * 6)
                continue
            rep = cell["report"]
            lo, hi = stats.median_ci(e)
            base_cell = mr.build_cell(scene, c, BASE, 1)
            ours = (base_cell or {}).get("report") or {}
            times = {name: mr.build_ms(scene, c, name, 1 if name == BASE else t) for name in mr.variants()}
            times = {k: b for k, b in times.items() if b}
            fastest = min(times, key=lambda k: stats.median(times[k])) if times else None
            vs = fmt_ratio(*stats.ratio(times[fastest], e)) if fastest else "n/a"
            sah_ratio = f"{rep['sah'] / ours['sah']:.3f}" if ours.get("sah") else "n/a"
            rows.append([scene, c, t, f"{stats.median(e):.0f}" + ("" if lo != lo else f" [{lo:.0f}, {hi:.0f}]"),
                         f"{fastest} {stats.median(times[fastest]):.0f}" if fastest else "n/a", vs,
                         f"{rep['sah']:.4f}", f"{ours['sah']:.4f}" if ours.get("sah") else "n/a", sah_ratio,
                         f"{rep.get('duplication_percent', 0):.1f}% / {ours.get('duplication_percent', 0):.1f}%"])
        lines += ["Builds (ms: median [95% interval] of processes; the fastest variant is the fastest at the same thread "
                  "count, NoOpenMP at 1; SAH with Ct = Ci = 1, ours from NoOpenMP, the same for every variant):", ""]
        lines += table(["scene", "compiler", "threads", "Embree ms", "fastest variant ms", "its time / Embree's",
                        "Embree SAH", "our SAH", "SAH Embree / ours", "duplicates Embree / ours"], rows) + [""]
        rrows = []
        for (scene, c, v, t), cell in sorted(mr.baseline_renders.items()):
            reps = [x["report"] for x in resultslib.valid_samples(cell)]
            ours_cell = next((mr.render_cell(scene, rc, BASE) for rc in mr.render_compilers(scene)), None)
            ours = [x["report"] for x in resultslib.valid_samples(ours_cell)] if ours_cell else []
            e_all = [r["rays_per_second"] for r in reps if r.get("rays_per_second")]
            o_all = [r["rays_per_second"] for r in ours if r.get("rays_per_second")]
            if not e_all:
                rrows.append([scene, t, cell.get("status", "?"), "", "", "", ""])
                continue
            e_rps = stats.median(e_all)
            o_rps = stats.median(o_all) if o_all else None
            dev = (ours[0].get("device") or ours[0].get("renderer")) if ours else None
            rrows.append([scene, t, f"{e_rps / 1e6:.2f}", f"{o_rps / 1e6:.2f} ({dev})" if o_rps else "n/a",
                          f"{e_rps / o_rps:.2f}" if o_rps else "n/a", f"{reps[-1].get('mean_value', float('nan')):.4f}",
                          f"{ours[-1].get('mean_value', float('nan')):.4f}" if ours else "n/a"])
        if rrows:
            lines += ["Ambient occlusion on the same rays (M rays/s: median of processes; Embree on the host clock with "
                      "its CPU threads, the OpenCL renderer's kernel time on NoOpenMP's tree; the mean AO agrees where "
                      "the two trace the same rays):", ""]
            lines += table(["scene", "Embree threads", "Embree M rays/s", "OpenCL M rays/s (device)", "Embree / OpenCL",
                            "Embree mean AO", "OpenCL mean AO"], rrows) + [""]
    return lines
