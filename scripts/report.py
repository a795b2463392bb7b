#!/usr/bin/env python3
"""RESULTS/REPORT.md from the stored sweep results alone: for each claim of the paper a
verdict (holds / partly holds / does not hold / cannot be tested on this machine, and why),
the numbers behind it, and how sure we are (95% percentile-bootstrap intervals of medians
and of ratios of medians; Mann-Whitney U rank tests where the paper says two variants
differ or are equal).

Usage: report.py [--results results] [--out results/REPORT.md] [--scale auto|all|smoke|default|paper]"""
import argparse
import datetime
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from sbvhlib import results as resultslib  # noqa: E402
from sbvhlib import stats  # noqa: E402
from sbvhlib import variants as registry  # noqa: E402
from sbvhlib.files import write_text_atomic  # noqa: E402
from sbvhlib.paths import ROOT  # noqa: E402

NOTASKING = registry.group("axis-only")  # the variants that parallelise only the axis searches

ALPHA = 0.05
HOLDS, PARTLY, FAILS, UNTESTABLE = "holds", "partly holds", "does not hold", "cannot be tested on this machine"
UNTESTABLE_DATA = "cannot be tested with these data"


def fmt_ratio(r, ci):
    return f"{r:.2f}x [{ci[0]:.2f}, {ci[1]:.2f}]"


def fmt_p(p):
    if p != p:  # nan
        return "n/a"
    return f"{p:.3f}" if p >= 0.001 else f"{p:.1e}"


def fmt_ms(x):
    return f"{x:.0f}" if x >= 100 else (f"{x:.1f}" if x >= 1 else f"{x:.3f}")


def share_verdict(good, total, what):
    """holds when at least 2/3 of the comparisons go the paper's way, does not hold at most 1/3."""
    if total == 0:
        return UNTESTABLE_DATA, f"no comparison possible ({what})"
    f = good / total
    v = HOLDS if f >= 2 / 3 else (FAILS if f <= 1 / 3 else PARTLY)
    return v, f"{good} of {total} {what}"


class Claim:
    def __init__(self, number, title, paper):
        self.number, self.title, self.paper = number, title, paper
        self.per_machine = []  # (machine, verdict, why, lines)

    def add(self, mr, verdict, why, lines):
        self.per_machine.append((mr, verdict, why, lines))

    def overall(self):
        testable = [(mr, v, w) for mr, v, w, _ in self.per_machine if v not in (UNTESTABLE, UNTESTABLE_DATA)]
        if not testable:
            if not self.per_machine:
                return UNTESTABLE, "no results"
            mr, v, w, _ = max(self.per_machine, key=lambda x: x[0].max_threads)
            return v, w
        verdicts = {v for _, v, _ in testable}
        mr, v, w = max(testable, key=lambda x: x[0].max_threads)
        if len(verdicts) == 1:
            return v, w + (f" (on {mr.name})" if len(self.per_machine) > 1 else "")
        return v, f"on {mr.name}, the machine with the most threads that can test it: {w}; other machines differ"


def base_and(mr, scene, c, v, t):
    return mr.build_ms(scene, c, "NoOpenMP", 1), mr.build_ms(scene, c, v, t)


def table(header, rows):
    out = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    out += ["| " + " | ".join(str(x) for x in r) + " |" for r in rows]
    return out


def too_few(n1, n2):
    return stats.min_p_two_sided(n1, n2) > ALPHA


def untested(x, y):
    return f"n/a (n = {len(x)} and {len(y)}: p >= {stats.min_p_two_sided(len(x), len(y)):.2f} whatever the data)"


# ---------------------------------------------------------------- the claims

def claim1(mr):
    """tasking speeds the build up 3-5x on 8 threads"""
    rows, good, total = [], 0, 0
    t8 = 8 if mr.max_threads >= 8 else None
    tshow = t8 or mr.max_threads
    for scene in mr.scenes():
        for c in mr.compilers():
            best = None
            for v in ("TaskingOnly", "Tasks", "Taskloop"):
                base, b = base_and(mr, scene, c, v, tshow)
                if base and b:
                    r, ci = stats.ratio_ci(base, b)
                    if best is None or r > best[1]:
                        best = (v, r, ci)
            if best:
                rows.append([scene, c, tshow, best[0], fmt_ratio(best[1], best[2])])
                if t8:
                    total += 1
                    good += best[1] >= 3.0
    lines = table(["scene", "compiler", "threads", "fastest tasking variant", "speedup over NoOpenMP [95% CI]"], rows)
    if not t8:
        return UNTESTABLE, (f"needs 8 threads, this machine has {mr.cpus} CPUs (result sets up to {mr.max_threads} "
                            f"threads); at {tshow} threads the speedups are in the table"), lines
    v, why = share_verdict(good, total, "scene x compiler reach 3x at 8 threads")
    return v, why, lines


def claim2(mr):
    """per-axis tasks add to TaskingOnly (at the paper's 8 threads, or the most this machine has)"""
    t = min(8, mr.max_threads)
    if t < 2:
        return UNTESTABLE, "needs 2 or more threads", []
    rows, good, total, few = [], 0, 0, 0
    for scene in mr.scenes():
        for c in mr.compilers():
            ref = mr.build_ms(scene, c, "TaskingOnly", t)
            for v in ("Tasks", "Taskloop"):
                b = mr.build_ms(scene, c, v, t)
                if not ref or not b:
                    continue
                r, ci = stats.ratio_ci(ref, b)
                _, p = stats.mann_whitney(b, ref, "less")
                if too_few(len(b), len(ref)):
                    few += 1
                    rows.append([scene, c, t, v, fmt_ratio(r, ci), untested(b, ref), "not tested"])
                    continue
                total += 1
                good += p < ALPHA and r > 1
                rows.append([scene, c, t, v, fmt_ratio(r, ci), fmt_p(p), "faster" if p < ALPHA and r > 1 else
                             ("slower" if r < 1 and stats.mann_whitney(b, ref, "greater")[1] < ALPHA else "no difference")])
    lines = table(["scene", "compiler", "threads", "variant", "TaskingOnly time / variant time [95% CI]",
                   "p (variant faster, Mann-Whitney)", "result"], rows)
    if total == 0:
        return UNTESTABLE_DATA, f"too few repetitions for a rank test ({few} comparisons skipped)", lines
    v, why = share_verdict(good, total, f"comparisons at {t} threads show the axis tasks faster than TaskingOnly "
                                        f"(p < {ALPHA})")
    if t < 8:
        why += f"; the paper's gain is at up to 8 threads, this machine reaches {t}"
    return v, why, lines


def claim3(mr):
    """Tasks and Taskloop perform the same (and NoTaskingTasks and NoTaskingTaskloop)"""
    rows, same, total, few = [], 0, 0, 0
    for scene in mr.scenes():
        for c in mr.compilers():
            for t in mr.threads(scene, c):
                if t < 2:
                    continue
                for a, b in (("Tasks", "Taskloop"), ("NoTaskingTasks", "NoTaskingTaskloop")):
                    xa, xb = mr.build_ms(scene, c, a, t), mr.build_ms(scene, c, b, t)
                    if not xa or not xb:
                        continue
                    r, ci = stats.ratio_ci(xa, xb)
                    if too_few(len(xa), len(xb)):
                        few += 1
                        rows.append([scene, c, t, f"{a} / {b}", fmt_ratio(r, ci), untested(xa, xb), "not tested"])
                        continue
                    _, p = stats.mann_whitney(xa, xb)
                    total += 1
                    same += p >= ALPHA
                    eq = "within 10%" if 0.9 <= ci[0] and ci[1] <= 1.1 else ""
                    rows.append([scene, c, t, f"{a} / {b}", fmt_ratio(r, ci), fmt_p(p),
                                 ("same (p >= 0.05)" if p >= ALPHA else "differ") + (f", {eq}" if eq else "")])
    lines = table(["scene", "compiler", "threads", "pair", "time ratio [95% CI]", "p (two-sided Mann-Whitney)",
                   "result"], rows)
    if total == 0:
        return (UNTESTABLE if mr.max_threads < 2 else UNTESTABLE_DATA,
                "needs 2 or more threads and at least 4 repetitions per cell" + (f" ({few} skipped)" if few else ""),
                lines)
    v, why = share_verdict(same, total, "pairs show no significant difference")
    return v, why + " (a rank test with 5 repetitions finds only large differences: see the ratio intervals)", lines


def claim4(mr):
    """scaling is logarithmic and stops near 10-20 threads on a many-core machine"""
    if mr.max_threads < 4:
        return (UNTESTABLE, f"needs a result set with many threads (at least 4 for the shape, 20 or more for where "
                            f"it stops); this one goes to {mr.max_threads}", [])
    scene = mr.scenes()[0]
    rows, verdicts = [], []
    for c in mr.compilers():
        base = mr.build_ms(scene, c, "NoOpenMP", 1)
        if not base:
            continue
        for v in ("TaskingOnly", "Tasks", "Taskloop"):
            best = [(t, stats.median(base) / stats.median(mr.build_ms(scene, c, v, t)))
                    for t in mr.threads(scene, c) if mr.build_ms(scene, c, v, t)]
            if len(best) < 3:
                continue
            ts, ss = zip(*best)
            a, b, r2 = stats.log_fit(ts, ss)
            smax = max(ss)
            t90 = min(t for t, s in best if s >= 0.9 * smax)
            rows.append([scene, c, v, " ".join(f"{t}:{s:.2f}" for t, s in best), f"{a:.2f} + {b:.2f} ln t",
                         f"{r2:.3f}", t90])
            log_ok = r2 >= 0.9
            if mr.max_threads >= 20:
                verdicts.append(log_ok and 8 <= t90 <= 24)
            else:
                verdicts.append(log_ok)
    lines = table(["scene", "compiler", "variant", "threads:speedup", "log fit", "R^2", "90% of the top speedup at"],
                  rows)
    if not verdicts:
        return UNTESTABLE_DATA, "no NoOpenMP baseline", lines
    v, why = share_verdict(sum(verdicts), len(verdicts), "variant x compiler fit speedup = a + b ln(threads) with R^2 >= 0.9"
                           + (" and reach 90% of their top speedup between 8 and 24 threads"
                              if mr.max_threads >= 20 else ""))
    if mr.max_threads < 20:
        v = PARTLY if v == HOLDS else v
        why += f"; where scaling stops (10-20 threads) cannot be seen with {mr.max_threads} threads"
    return v, why, lines


def order_hashes(mr):
    """variant -> (distinct node orders, builds compared, builds whose order differs from
    NoOpenMP's), over the build cells at 2+ threads and the render runs (fresh builds)."""
    serial = {}
    for (s, c, v, t), cell in mr.builds.items():
        if v == "NoOpenMP" and cell.get("status") == "ok":
            serial[s] = cell["report"].get("tree_order_hash")
    out = {}
    for (s, c, v, t), cell in mr.builds.items():
        if cell.get("status") != "ok" or t < 2 or v == "NoOpenMP":
            continue
        h = cell["report"].get("tree_order_hash")
        if h is None or serial.get(s) is None:
            continue
        d = out.setdefault(v, {"builds": 0, "differ": 0, "render_runs": 0, "render_orders": {}})
        d["builds"] += 1
        d["differ"] += h != serial[s]
    for (s, c, v, t), cells in mr.renders.items():
        for cell in cells:
            if cell.get("status") != "ok":
                continue
            rep = cell["report"]
            h = rep.get("tree_order_hash") or (rep.get("build") or {}).get("tree_order_hash")
            if h is None:
                continue
            d = out.setdefault(v, {"builds": 0, "differ": 0, "render_runs": 0, "render_orders": {}})
            d["render_runs"] += 1
            d["render_orders"].setdefault((s, c), set()).add(h)
    return out


def claim5(mr):
    """Tasks/Taskloop make node order nondeterministic, and render time slightly worse and more variable"""
    lines, parts = [], []
    orders = order_hashes(mr)
    if orders:
        rows = []
        for v, d in sorted(orders.items(), key=lambda kv: mr.variants().index(kv[0]) if kv[0] in mr.variants() else 99):
            ro = d["render_orders"]
            rows.append([v, f"{d['differ']} of {d['builds']}",
                         ", ".join(f"{s}/{c}: {len(h)}" for (s, c), h in ro.items()) or "not recorded"])
        lines += ["Node order (tree_order_hash) against NoOpenMP's, build cells at 2+ threads; distinct orders "
                  "among the render sweep's fresh builds:", ""]
        lines += table(["variant", "builds whose node order differs from NoOpenMP", "distinct orders in render runs"],
                       rows) + [""]
        tl = [orders[v]["differ"] > 0 for v in ("Tasks", "Taskloop") if v in orders]
        det = [orders[v]["differ"] == 0 for v in NOTASKING if v in orders]
        if tl:
            parts.append(all(tl))
            lines.append(f"Tasks/Taskloop change the node order: {'yes' if all(tl) else 'no'}; the NoTasking* "
                         f"variants keep the serial order: {'yes' if det and all(det) else 'no'}.")
            lines.append("")
    if not any(d["render_runs"] for d in orders.values()):
        lines.append("The render reports carry no tree_order_hash, so whether each fresh build rendered had its own "
                     "node order is inferred from the build cells only.")
        lines.append("")
    # render times
    rows, worse, more_var, total = [], 0, 0, 0
    device = None
    for scene in mr.scenes("render"):
        for c in mr.render_compilers(scene):
            ref_all, ref_runs, runs0 = mr.render_samples(scene, c, "NoOpenMP")
            if not ref_all:
                continue
            device = device or runs0[0].get("opencl", {}).get("device")
            for v in ("Tasks", "Taskloop"):
                allk, per_run, runs = mr.render_samples(scene, c, v)
                if not allk:
                    continue
                r, ci = stats.ratio_ci(allk, ref_all)
                _, p = stats.mann_whitney(allk, ref_all, "greater")
                cv_v, cv_r = stats.cv(allk), stats.cv(ref_all)
                if too_few(len(allk), len(ref_all)):
                    rows.append([scene, c, v, len(runs), fmt_ratio(r, ci), untested(allk, ref_all),
                                 f"{cv_v * 100:.1f}% / {cv_r * 100:.1f}%"])
                    continue
                total += 1
                w = p < ALPHA and r > 1
                mv = cv_v > cv_r
                worse += w
                more_var += mv
                rows.append([scene, c, v, len(runs), fmt_ratio(r, ci), fmt_p(p), f"{cv_v * 100:.1f}% / {cv_r * 100:.1f}%"])
    if rows:
        lines += [f"Render kernel time with each variant's tree against NoOpenMP's (all reps of all fresh builds; "
                  f"OpenCL device: {device}):", ""]
        lines += table(["scene", "trees by", "variant", "fresh builds", "time ratio to NoOpenMP [95% CI]",
                        "p (slower, Mann-Whitney)", "variation (CV) variant / NoOpenMP"], rows)
    if total == 0:
        why_r = ("too few render repetitions for a rank test" if rows else
                 "no render results (no OpenCL device, or renders not run)")
        if not parts:
            return UNTESTABLE_DATA, f"no multi-thread build cells; render time: {why_r}", lines
        return (PARTLY if all(parts) else FAILS,
                "node order: " + ("changes with Tasks/Taskloop" if all(parts) else "does not change") +
                f"; render time cannot be tested: {why_r}", lines)
    order_txt = ("node order changes with Tasks/Taskloop" if parts and all(parts) else
                 "node order does not change" if parts else "node order not measured")
    slower_txt = f"render time significantly higher in {worse} of {total}, more variable in {more_var} of {total}"
    ok = (not parts or all(parts)) and worse >= 2 * total / 3 and more_var >= 2 * total / 3
    some = (parts and all(parts)) or worse or more_var
    v = HOLDS if ok else (PARTLY if some else FAILS)
    why = f"{order_txt}; {slower_txt}"
    if device and "gpu" not in str(runs0[0].get("opencl", {}).get("device_type", "")).lower():
        why += f" (rendered on a CPU OpenCL device, {device}, not the paper's GPU: its caches differ)"
    return v, why, lines


def claim6(mr):
    """NoTasking* give a moderate gain, NoTaskingFor best, and do not scale past 3 threads"""
    if mr.max_threads < 2:
        return UNTESTABLE, "needs 2 or more threads", []
    rows, gain, best_for, total, few = [], 0, 0, 0, 0
    tq = min(3, mr.max_threads)
    for scene in mr.scenes():
        for c in mr.compilers():
            base = mr.build_ms(scene, c, "NoOpenMP", 1)
            meds = {}
            for v in NOTASKING:
                b = mr.build_ms(scene, c, v, tq)
                if not base or not b:
                    continue
                r, ci = stats.ratio_ci(base, b)
                _, p = stats.mann_whitney(b, base, "less")
                meds[v] = stats.median(b)
                if too_few(len(b), len(base)):
                    few += 1
                    rows.append([scene, c, tq, v, fmt_ratio(r, ci), untested(b, base)])
                    continue
                total += 1
                gain += p < ALPHA and r > 1
                rows.append([scene, c, tq, v, fmt_ratio(r, ci), fmt_p(p)])
            if len(meds) == len(NOTASKING):
                best_for += min(meds, key=meds.get) == "NoTaskingFor"
    lines = table(["scene", "compiler", "threads", "variant", "speedup over NoOpenMP [95% CI]", "p (faster)"], rows)
    if total == 0:
        return UNTESTABLE_DATA, f"too few repetitions for a rank test ({few} skipped)", lines
    ncases = total // len(NOTASKING) if total >= len(NOTASKING) else total
    part_a = gain >= 2 * total / 3
    part_b = best_for >= 2 * max(ncases, 1) / 3
    why = (f"faster than NoOpenMP at {tq} threads in {gain} of {total}; NoTaskingFor the fastest of the three in "
           f"{best_for} of {ncases} scene x compiler")
    stops = None
    if mr.max_threads >= 4:
        flat, n = 0, 0
        for scene in mr.scenes():
            for c in mr.compilers():
                for v in NOTASKING:
                    b3, bm = mr.build_ms(scene, c, v, 3), mr.build_ms(scene, c, v, mr.max_threads)
                    if b3 and bm:
                        n += 1
                        flat += stats.median(bm) >= 0.95 * stats.median(b3)
        stops = flat >= 2 * n / 3 if n else None
        why += f"; no faster at {mr.max_threads} than at 3 threads in {flat} of {n}"
    else:
        why += f"; whether they stop scaling past 3 threads cannot be tested with {mr.max_threads} threads"
    parts = [part_a, part_b] + ([stops] if stops is not None else [])
    v = HOLDS if all(parts) else (FAILS if not any(parts) else PARTLY)
    if stops is None and v == HOLDS:
        v = PARTLY
    return v, why, lines


def claim7(mr):
    """nested ParallelFor regresses badly with gcc but not with clang"""
    if mr.max_threads < 2:
        return UNTESTABLE, "needs 2 or more threads (the nested region has one thread otherwise)", []
    rows, gcc_bad, gcc_n, clang_ok, clang_n = [], 0, 0, 0, 0
    for scene in mr.scenes():
        for c in mr.compilers():
            base = mr.build_ms(scene, c, "NoOpenMP", 1)
            for t in mr.threads(scene, c):
                if t < 2 or not base:
                    continue
                b = mr.build_ms(scene, c, "ParallelFor", t)
                tasks = mr.build_ms(scene, c, "Tasks", t)
                to = mr.timed_out(scene, c, "ParallelFor", t)
                if b:
                    slow, (lo, hi) = stats.ratio_ci(b, base)
                    txt = fmt_ratio(slow, (lo, hi))
                elif to:
                    part = to.get("partial_build_ms") or []
                    bound = max(stats.median(part) if part else 0, to.get("build_ms_mean_lower_bound") or 0)
                    slow = bound / stats.median(base)
                    txt = f"> {slow:.1f}x (timed out after {to['timeout_s']:.0f} s)"
                else:
                    continue
                vs_tasks = fmt_ratio(*stats.ratio_ci(b, tasks)) if b and tasks else "-"
                rows.append([scene, c, t, txt, vs_tasks])
                if c == "gcc":
                    gcc_n += 1
                    gcc_bad += slow >= 2.0
                elif c == "clang":
                    clang_n += 1
                    r_tasks = stats.median(b) / stats.median(tasks) if b and tasks else float("inf")
                    clang_ok += r_tasks <= 1.25
    lines = table(["scene", "compiler", "threads", "ParallelFor time / NoOpenMP time [95% CI]",
                   "ParallelFor / Tasks"], rows)
    if gcc_n == 0 and clang_n == 0:
        return UNTESTABLE_DATA, "no ParallelFor cells at 2+ threads", lines
    a = gcc_bad >= 2 * gcc_n / 3 if gcc_n else None
    b = clang_ok >= 2 * clang_n / 3 if clang_n else None
    why = (f"gcc: at least 2x slower than NoOpenMP in {gcc_bad} of {gcc_n}; clang: within 25% of Tasks in "
           f"{clang_ok} of {clang_n}")
    parts = [x for x in (a, b) if x is not None]
    v = HOLDS if parts and all(parts) and len(parts) == 2 else (FAILS if not any(parts) else PARTLY)
    return v, why, lines


def claim8(mr):
    """every OpenMP variant costs a little at 1 thread"""
    rows, slower, total, few, ratios = [], 0, 0, 0, []
    for scene in mr.scenes():
        for c in mr.compilers():
            base = mr.build_ms(scene, c, "NoOpenMP", 1)
            for v in mr.variants():
                if v == "NoOpenMP":
                    continue
                b = mr.build_ms(scene, c, v, 1)
                if not base or not b:
                    continue
                r, ci = stats.ratio_ci(b, base)
                if too_few(len(b), len(base)):
                    few += 1
                    rows.append([scene, c, v, fmt_ratio(r, ci), untested(b, base)])
                    continue
                _, p = stats.mann_whitney(b, base, "greater")
                total += 1
                slower += p < ALPHA and r > 1
                ratios.append(r)
                rows.append([scene, c, v, fmt_ratio(r, ci), fmt_p(p)])
    lines = table(["scene", "compiler", "variant", "1-thread time / NoOpenMP time [95% CI]", "p (slower)"], rows)
    if total == 0:
        return UNTESTABLE_DATA, f"too few repetitions for a rank test ({few} skipped)", lines
    v, why = share_verdict(slower, total, "variant x compiler x scene are significantly slower than NoOpenMP at 1 thread")
    med = stats.median(ratios)
    why += f"; median cost {100 * (med - 1):+.1f}%"
    if v == HOLDS and med > 1.25:
        v, why = PARTLY, why + " (more than 'a little')"
    return v, why, lines


def claim9(mr):
    """the tree's quality is not reduced: SAH and tree_hash equal"""
    rows, bad = [], 0
    for scene in mr.scenes() + [s for s in mr.scenes("render") if s not in mr.scenes()]:
        hashes, sahs, n = set(), [], 0
        for (s, c, v, t), cell in mr.builds.items():
            if s == scene and cell.get("status") == "ok":
                n += 1
                hashes.add(cell["report"].get("tree_hash"))
                sahs.append(cell["report"]["sah"])
        for (s, c, v, t), cells in mr.renders.items():
            for cell in cells:
                if s == scene and cell.get("status") == "ok":
                    b = cell["report"].get("build") or {}
                    if "sah" in b:
                        n += 1
                        sahs.append(b["sah"])
                    if cell["report"].get("tree_hash"):
                        hashes.add(cell["report"]["tree_hash"])
        if not sahs:
            continue
        spread = (max(sahs) - min(sahs)) / max(abs(min(sahs)), 1e-300)
        ok = len(hashes) <= 1 and spread <= 1e-9
        bad += not ok
        rows.append([scene, n, len(hashes), f"{min(sahs):.6f}", f"{spread:.1e}", "equal" if ok else "DIFFER"])
    lines = table(["scene", "trees (cells)", "distinct tree_hash", "SAH", "relative SAH spread", "result"], rows)
    if not rows:
        return UNTESTABLE_DATA, "no finished cells", lines
    return (HOLDS if bad == 0 else FAILS,
            f"{len(rows) - bad} of {len(rows)} scenes: one tree structure and one SAH over every variant, compiler and "
            f"thread count", lines)


CLAIMS = [
    (1, "Tasking speeds the build up 3-5x on 8 threads",
     "\"Up to 5 times faster than the single thread result on our 8-core setup\" (section 5)", claim1),
    (2, "Per-axis tasks add to TaskingOnly",
     "\"the additional task parallelization of the object and spatial axis searches ... is able to provide some "
     "additional benefits\" (section 5)", claim2),
    (3, "Tasks and Taskloop perform the same",
     "\"only a non-significant difference between using plain tasks (Tasks and NoTaskingTasks) or using the taskloop "
     "directive (Taskloop and NoTaskingTaskloop)\" (section 5)", claim3),
    (4, "Scaling is logarithmic and stops near 10-20 threads on a many-core machine",
     "\"the scaling is logarithmic ... on a heavily multi-threaded machine scaling almost completely stops between 10 "
     "and 20 threads\" (section 6, figure 8)", claim4),
    (5, "Tasks/Taskloop make node order nondeterministic and render time slightly worse and more variable",
     "\"particularly noticeable for the Tasks and Taskloop variants ... a minor increase in the average and variation "
     "of the rendering time\" (section 6, figure 9)", claim5),
    (6, "NoTasking* give a moderate gain, NoTaskingFor best, and do not scale past 3 threads",
     "\"a moderate gain from only parallelizing the object and spatial split axis searches, with a minor lead for the "
     "NoTaskingFor variant ... none of these approaches scale beyond three threads\" (section 6)", claim6),
    (7, "Nested ParallelFor regresses badly with gcc but not with clang",
     "\"when using the clang compiler, it works well to create nested parallel regions ... the gcc implementations "
     "experience dramatic regressions by several times the baseline\" (section 6, figures 6 and 7)", claim7),
    (8, "Every OpenMP variant costs a little at 1 thread",
     "\"If the code is serialized, i.e., only a single thread is being used, effectively all variants have a small "
     "but noteworthy penalty\" (section 6)", claim8),
    (9, "The tree's quality is not reduced",
     "Parallelism only reorders nodes (section 6): the same tree, so the same SAH, from every variant", claim9),
]


# ---------------------------------------------------------------- the report

def machine_section(mr):
    m = mr.meta
    cpu = m.get("cpu", {})
    lines = [f"### {mr.name}", ""]
    mem = m.get("memory_bytes")
    lines.append(f"- CPU: {m.get('cpu_model', '?')}; {cpu.get('physical_cores', '?')} cores, "
                 f"{cpu.get('logical_cpus', '?')} hardware threads, {cpu.get('usable_cpus', '?')} usable"
                 + (f"; hypervisor {cpu['hypervisor']}" if cpu.get("hypervisor") else ""))
    lines.append(f"- memory: {mem / 2**30:.1f} GiB" if mem else "- memory: unknown")
    osd = m.get("os", {})
    lines.append(f"- OS: {osd.get('name', '?')}, kernel {osd.get('kernel', '?')} ({osd.get('arch', '?')})")
    for c, info in sorted((m.get("compilers") or {}).items()):
        lines.append(f"- {c}: {info.get('cxx_version') or info.get('sbvh_version') or '?'}")
    runtimes = {}
    for cell in mr.cells:
        rt = cell.get("openmp_runtime")
        if rt and rt.get("name") not in (None, "none"):
            runtimes.setdefault(cell["compiler"], rt)
    for c, rt in sorted(runtimes.items()):
        lines.append(f"- OpenMP ({c}): {rt.get('name')} `{rt.get('library')}`, OpenMP {rt.get('openmp_version')}, "
                     f"max_active_levels {rt.get('max_active_levels')}, proc_bind {rt.get('proc_bind')}, "
                     f"wait_policy {rt.get('wait_policy')}, OMP_NUM_THREADS {rt.get('OMP_NUM_THREADS')}, "
                     f"OMP_PLACES {rt.get('OMP_PLACES')}")
    ocl = next((c.get("opencl") for c in mr.cells if c.get("opencl")), None)
    if ocl:
        lines.append(f"- OpenCL: {ocl.get('platform')} / {ocl.get('device')} ({ocl.get('device_type')}), driver "
                     f"{ocl.get('driver')}")
    commits = sorted({(c.get("git") or {}).get("commit") or "?" for c in mr.cells})
    dirty = any((c.get("git") or {}).get("dirty") for c in mr.cells)
    lines.append(f"- project commit(s): {', '.join(x[:12] for x in commits)}"
                 + (" (with uncommitted changes)" if dirty else ""))
    dates = sorted(c.get("started", "") for c in mr.cells if c.get("started"))
    if dates:
        lines.append(f"- measured: {dates[0]} to {dates[-1]}")
    scales = sorted({c.get("scale", "?") for c in mr.cells})
    n = {k: sum(1 for c in mr.cells if c.get("status") == k) for k in ("ok", "timed_out", "failed")}
    lines.append(f"- cells: {len(mr.cells)} (scale {', '.join(scales)}): {n['ok']} finished, {n['timed_out']} timed "
                 f"out, {n['failed']} failed")
    busy = [c for c in mr.cells if c.get("machine_busy")]
    loads = [c["load_avg_1m_start"] for c in mr.cells if c.get("load_avg_1m_start") is not None]
    if loads:
        lines.append(f"- 1-minute load average at the start of a cell: {min(loads):.2f} to {max(loads):.2f}; "
                     f"{len(busy)} cells started while other programs kept the machine busy"
                     + (" (their timings are less trustworthy)" if busy else ""))
    to = [c["key"] for c in mr.cells if c.get("status") == "timed_out"]
    if to:
        lines.append(f"- timed out: {', '.join('`' + k + '`' for k in to)}")
    fl = [c["key"] for c in mr.cells if c.get("status") == "failed"]
    if fl:
        lines.append(f"- failed: {', '.join('`' + k + '`' for k in fl[:20])}{' ...' if len(fl) > 20 else ''}")
    scenes = mr.scenes()
    if scenes:
        lines.append("- scenes: " + ", ".join(f"{s} ({mr.triangles(s) or 0:,} triangles)" for s in scenes))
    lines.append("")
    return lines


def figure_links(results_root, out_path):
    fig_dir = os.path.join(results_root, "figures")
    if not os.path.isdir(fig_dir):
        return ["(no figures yet: run `make figures`)", ""]
    rel = os.path.relpath(fig_dir, os.path.dirname(os.path.abspath(out_path)))
    names = sorted(f for f in os.listdir(fig_dir) if f.endswith(".png") or f == "speedup.md")
    return [f"- [{f}]({rel}/{f})" for f in names] + [""]


def make_report(results_root, out_path, scale="auto"):
    machines = {k: v for k, v in resultslib.load(results_root, scale).items() if v.cells}
    lines = ["# Reproduction report: Parallel Axis Split Tasks for Bounding Volume Construction with OpenMP", ""]
    lines.append(f"Generated by `scripts/report.py` on "
                 f"{datetime.datetime.now().astimezone().isoformat(timespec='seconds')} from "
                 f"`{os.path.relpath(results_root, ROOT) if results_root.startswith(str(ROOT)) else results_root}` alone; "
                 f"rerun `make figures` and this script after a sweep to update it.")
    lines.append("")
    if not machines:
        lines += ["No results yet: run `make reproduce` (or `python3 scripts/sweep.py`).", ""]
        write_text_atomic(out_path, "\n".join(lines))
        return None
    claims = []
    for number, title, paper, fn in CLAIMS:
        cl = Claim(number, title, paper)
        for mr in machines.values():
            try:
                v, why, body = fn(mr)
            except Exception as e:  # a claim that cannot be computed must not hide the others
                v, why, body = UNTESTABLE_DATA, f"could not be evaluated: {type(e).__name__}: {e}", []
            cl.add(mr, v, why, body)
        claims.append(cl)

    lines += ["## Verdicts", ""]
    lines += table(["#", "claim of the paper", "verdict", "why"],
                   [[cl.number, cl.title, f"**{cl.overall()[0]}**", cl.overall()[1]] for cl in claims])
    lines += ["", "Verdicts: *holds* when at least two thirds of the comparisons go the paper's way with p < 0.05 "
              "(or, for an equality, p >= 0.05), *does not hold* when at most a third do, *partly holds* in between "
              "or when only part of the claim can be tested; *cannot be tested on this machine* when it needs more "
              "threads (or an OpenCL device) than any result set has.", ""]
    lines += ["## Machines", ""]
    for mr in machines.values():
        lines += machine_section(mr)
    lines += ["## Figures", ""] + figure_links(results_root, out_path)
    lines += ["## Claims", ""]
    for cl in claims:
        v, why = cl.overall()
        lines += [f"### {cl.number}. {cl.title}", "", f"Paper: {cl.paper}.", "", f"**Verdict: {v}** ({why}).", ""]
        for mr, mv, mwhy, body in cl.per_machine:
            if len(cl.per_machine) > 1:
                lines += [f"On {mr.label()}: **{mv}** ({mwhy}).", ""]
            if body:
                lines += body + [""]
    lines += ["## Method", "",
              "- Every cell is one process: `sbvh-<Variant> build` with a warm-up build and the timed builds "
              "after it (scene loading excluded), or `sbvh-<Variant> render` with a fresh build and timed renders "
              "(OpenCL kernel time from profiling events).",
              "- Intervals are 95% percentile-bootstrap intervals (4000 resamples, fixed seed) of the median, or of "
              "the ratio of two medians with both samples resampled. With 5 repetitions they are coarse.",
              "- Rank tests are Mann-Whitney U (scipy.stats.mannwhitneyu), one-sided where the paper says one "
              "variant is faster or slower, two-sided where it says two perform the same. With n repetitions per "
              "cell the smallest possible two-sided p is 2 / C(2n, n) (0.008 for n = 5, 0.33 for n = 2): cells with "
              "fewer than 4 repetitions are not tested.",
              "- A cell that timed out counts with a lower bound of its time (the mean of its builds is above "
              "time-out / number of builds; completed builds are kept), never as a measurement.",
              "- 'Busy' cells started while the 1-minute load average was above half the CPUs and a short probe "
              "saw other programs using the CPUs.", ""]
    write_text_atomic(out_path, "\n".join(lines) + "\n")
    return claims


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--results", default=str(ROOT / "results"))
    ap.add_argument("--out", help="default: RESULTS/REPORT.md")
    ap.add_argument("--scale", default="auto")
    args = ap.parse_args(argv)
    results_root = os.path.abspath(args.results)
    out = args.out or os.path.join(results_root, "REPORT.md")
    claims = make_report(results_root, out, args.scale)
    if claims is None:
        print(f"report.py: no results under {results_root}; wrote an empty {out}", file=sys.stderr)
        return 1
    for cl in claims:
        v, why = cl.overall()
        print(f"claim {cl.number}: {v}: {cl.title}")
    print(f"wrote {out}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
