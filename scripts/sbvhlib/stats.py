"""Statistics for the sweep, the figures and the report.

Every comparison is of samples that are whole processes (one sample = the median of one
process's timed reps), so samples are independent. Times are compared as ratios: the
Hodges-Lehmann estimate of the ratio (the median of all pairwise ratios x_i / y_j, i.e. of
pairwise differences of log times) with the distribution-free interval that inverts the
Mann-Whitney test; tests of a stated effect shift the logs by it. The median of one cell
gets the distribution-free order-statistic interval (binomial), which needs at least 6
samples for 95%. Equivalence is two one-sided tests (TOST) against a margin; the tests
that could contradict one claim are Holm-corrected (report.decide says why those that support
it are not). Render times are resampled hierarchically (fresh builds, then reps within a
build)."""
from __future__ import annotations

import math
from functools import lru_cache
from typing import Sequence

import numpy as np

B = 20000  # bootstrap resamples: enough that the seed moves an interval's ends far less than its width
SEED = 20240607  # fixed: the report is the same every time it is made from the same data
NAN = float("nan")


def median(x: Sequence[float]) -> float:
    return float(np.median(np.asarray(x, dtype=float))) if len(x) else NAN


# ---------------------------------------------------------------- one sample

def median_ci(x: Sequence[float], level: float = 0.95) -> tuple[float, float]:
    """Distribution-free interval of the median from order statistics: the widest symmetric
    pair (x_(k), x_(n+1-k)) whose binomial coverage is at least `level`. (nan, nan) when
    there are too few samples for the level (fewer than 6 for 95%)."""
    from scipy.stats import binom
    xs = np.sort(np.asarray(x, dtype=float))
    n = len(xs)
    if n == 0:
        return (NAN, NAN)
    best = None
    for k in range(1, n // 2 + 1):
        coverage = 1.0 - 2.0 * binom.cdf(k - 1, n, 0.5)
        if coverage >= level:
            best = k
        else:
            break
    if best is None:
        return (NAN, NAN)
    return (float(xs[best - 1]), float(xs[n - best]))


def relative_half_width(x: Sequence[float], level: float = 0.95) -> float:
    """How precise a cell's median is: the larger distance from the median to an end of its
    interval, as a fraction of the median (inf when the interval does not exist yet)."""
    lo, hi = median_ci(x, level)
    m = median(x)
    if not (lo == lo and hi == hi) or not m:
        return math.inf
    return max(hi - m, m - lo) / abs(m)


def cv(x: Sequence[float]) -> float:
    """Coefficient of variation (sample standard deviation / mean)."""
    x = np.asarray(x, dtype=float)
    if len(x) < 2 or x.mean() == 0:
        return NAN
    return float(x.std(ddof=1) / x.mean())


# ---------------------------------------------------------------- two samples

@lru_cache(maxsize=256)
def _u_cdf(m: int, n: int) -> np.ndarray:
    """P(U <= u) for u = 0..m*n under H0, exact (counts of rank sums by recurrence)."""
    # f[i][j] is the distribution of U for sizes (i, j); built up one observation at a time.
    f = {(0, j): np.array([1.0]) for j in range(n + 1)}
    for i in range(1, m + 1):
        f[(i, 0)] = np.array([1.0])
        for j in range(1, n + 1):
            a = np.concatenate([np.zeros(j), f[(i - 1, j)]])  # the new x is above the j y's
            b = f[(i, j - 1)]
            size = max(len(a), len(b))
            f[(i, j)] = np.pad(a, (0, size - len(a))) + np.pad(b, (0, size - len(b)))
    counts = f[(m, n)]
    return np.cumsum(counts) / counts.sum()


def _rank_k(m: int, n: int, alpha_tail: float) -> int:
    """The number k of the smallest pairwise differences left out on each side of a
    two-sided (1 - 2 * alpha_tail) interval: the largest k with P(U < k) <= alpha_tail."""
    if m * n <= 2500:
        cdf = _u_cdf(m, n)
        k = 0
        while k < len(cdf) and cdf[k] <= alpha_tail:
            k += 1
        return k
    from scipy.stats import norm
    mu, sd = m * n / 2.0, math.sqrt(m * n * (m + n + 1) / 12.0)
    return max(0, int(math.floor(mu + norm.ppf(alpha_tail) * sd)))


def ratio(x: Sequence[float], y: Sequence[float], level: float = 0.95) -> tuple[float, tuple[float, float]]:
    """Hodges-Lehmann ratio x / y (positive data) and its distribution-free interval; the
    interval is (0, inf) when the samples are too few for the level."""
    lx, ly = np.log(np.asarray(x, dtype=float)), np.log(np.asarray(y, dtype=float))
    m, n = len(lx), len(ly)
    if m == 0 or n == 0:
        return (NAN, (NAN, NAN))
    d = np.sort((lx[:, None] - ly[None, :]).ravel())
    est = float(np.exp(np.median(d)))
    k = _rank_k(m, n, (1.0 - level) / 2.0)
    if k == 0:
        return (est, (0.0, math.inf))
    return (est, (float(np.exp(d[k - 1])), float(np.exp(d[len(d) - k]))))


@lru_cache(maxsize=64)
def _signed_rank_cdf(n: int) -> np.ndarray:
    """P(T <= t) for t = 0..n(n+1)/2 of Wilcoxon's signed-rank statistic under H0, exact:
    the counts of subsets of the ranks 1..n by their sum, built up one rank at a time."""
    counts = np.array([1.0])
    for rank in range(1, n + 1):
        counts = np.pad(counts, (0, rank)) + np.pad(counts, (rank, 0))
    return np.cumsum(counts) / counts.sum()


def paired_ratio(x: Sequence[float], y: Sequence[float], level: float = 0.95) -> tuple[float, tuple[float, float]]:
    """Ratio x / y of paired positive samples (x[i] and y[i] measured together, e.g. in one
    round of the sweep): the Hodges-Lehmann estimate of the pairs' log ratios (the median of
    their Walsh averages) with the distribution-free interval that inverts Wilcoxon's
    signed-rank test. It assumes the pairs independent and each log ratio symmetric about the
    one true ratio; what the pair shares (the host's speed in its minute) cancels. (0, inf)
    when the pairs are too few for the level (fewer than 6 for 95%)."""
    lx, ly = np.log(np.asarray(x, dtype=float)), np.log(np.asarray(y, dtype=float))
    if len(lx) != len(ly):
        raise ValueError(f"paired_ratio: {len(lx)} against {len(ly)} values")
    n = len(lx)
    if n == 0:
        return (NAN, (NAN, NAN))
    d = lx - ly
    i, j = np.triu_indices(n)
    walsh = np.sort((d[i] + d[j]) / 2.0)
    est = float(np.exp(np.median(walsh)))
    cdf = _signed_rank_cdf(n) if n <= 300 else None
    alpha_tail = (1.0 - level) / 2.0
    if cdf is not None:
        k = int(np.searchsorted(cdf, alpha_tail, side="right"))   # the largest k with P(T < k) <= alpha_tail
    else:
        from scipy.stats import norm
        mu, sd = n * (n + 1) / 4.0, math.sqrt(n * (n + 1) * (2 * n + 1) / 24.0)
        k = max(0, int(math.floor(mu + norm.ppf(alpha_tail) * sd)))
    if k == 0:
        return (est, (0.0, math.inf))
    return (est, (float(np.exp(walsh[k - 1])), float(np.exp(walsh[len(walsh) - k]))))


def shifted_p(x: Sequence[float], y: Sequence[float], factor: float, alternative: str) -> float:
    """p of the Mann-Whitney test that x / y is `alternative` ('greater' or 'less') than
    `factor`: the logs of x are shifted by log(factor) before ranking."""
    from scipy.stats import mannwhitneyu
    lx = np.log(np.asarray(x, dtype=float)) - math.log(factor)
    ly = np.log(np.asarray(y, dtype=float))
    if len(lx) == 0 or len(ly) == 0:
        return NAN
    if np.all(lx == lx[0]) and np.all(ly == lx[0]):
        return 1.0
    return float(mannwhitneyu(lx, ly, alternative=alternative).pvalue)


def tost(x: Sequence[float], y: Sequence[float], margin: float) -> float:
    """p of the two one-sided tests that x / y lies within [1 - margin, 1 + margin]: small
    when the data show the two the same within the margin."""
    return max(shifted_p(x, y, 1.0 - margin, "greater"), shifted_p(x, y, 1.0 + margin, "less"))


def holm(pvalues: Sequence[float]) -> list[float]:
    """Holm's step-down adjustment (family-wise error), in the input's order; nan stays nan."""
    idx = [i for i, p in enumerate(pvalues) if p == p]
    order = sorted(idx, key=lambda i: pvalues[i])
    out = [NAN] * len(pvalues)
    running = 0.0
    for rank, i in enumerate(order):
        running = max(running, min(1.0, (len(order) - rank) * pvalues[i]))
        out[i] = running
    return out


def min_p_two_sided(n1: int, n2: int) -> float:
    """The smallest two-sided p an exact Mann-Whitney test can give with these sizes."""
    if n1 == 0 or n2 == 0:
        return 1.0
    return min(1.0, 2.0 / math.comb(n1 + n2, n1))


POWER_B = 2000  # resamples of a power estimate: +/-1 point of power at 80%
POWER_LIMIT = 200  # samples_for_power looks no further than this many an arm


def _log_residuals(x: Sequence[float], y: Sequence[float]) -> np.ndarray:
    lx, ly = np.log(np.asarray(x, dtype=float)), np.log(np.asarray(y, dtype=float))
    return np.concatenate([lx - np.median(lx), ly - np.median(ly)])


def _resampled_power(res: np.ndarray, m: int, n: int, effect: float, alpha: float, b: int, seed: int) -> float:
    """The share of b draws of m and n values from the residuals `res`, the first shifted by
    log(1 + effect), that the exact two-sided Mann-Whitney test at alpha rejects (its rejection
    region from the U distribution)."""
    rng = np.random.default_rng(seed)
    xs = rng.choice(res, size=(b, m)) + math.log1p(effect)
    ys = rng.choice(res, size=(b, n))
    gt = (xs[:, :, None] > ys[:, None, :]).sum(axis=(1, 2))
    u = gt + 0.5 * (xs[:, :, None] == ys[:, None, :]).sum(axis=(1, 2))
    k = _rank_k(m, n, alpha / 2.0)  # reject where U < k or U > m n - k
    return float(np.mean((u < k) | (u > m * n - k))) if k > 0 else 0.0


def power_of_shift(x: Sequence[float], y: Sequence[float], effect: float, alpha: float,
                   b: int = POWER_B, seed: int = SEED) -> float:
    """The power of a two-sided Mann-Whitney test at `alpha`, with these two samples' sizes and
    spread, to find a ratio of 1 + effect: the samples' log residuals (each about its own
    median) drawn again with replacement, one arm shifted by log(1 + effect), and the share of
    the resamples the exact test rejects. nan where either sample has fewer than 2 values."""
    if len(x) < 2 or len(y) < 2:
        return NAN
    return _resampled_power(_log_residuals(x, y), len(x), len(y), effect, alpha, b, seed)


def samples_for_power(x: Sequence[float], y: Sequence[float], effect: float, alpha: float,
                      power: float = 0.8, b: int = 400, seed: int = SEED) -> int | None:
    return _samples_for_power(tuple(map(float, x)), tuple(map(float, y)), effect, alpha, power, b, seed)


@lru_cache(maxsize=1024)  # the report judges every claim again at other floors, on the same controls
def _samples_for_power(x: tuple, y: tuple, effect: float, alpha: float, power: float, b: int,
                       seed: int) -> int | None:
    """The fewest samples per arm at which the same resampling (power_of_shift, from these
    samples' residuals) reaches `power`: found by doubling, then bisection. None where the
    spread is unknown (fewer than 2 samples an arm) or more than POWER_LIMIT would be needed."""
    if len(x) < 2 or len(y) < 2:
        return None
    res = _log_residuals(x, y)

    def enough(n: int) -> bool:
        return _resampled_power(res, n, n, effect, alpha, b, seed) >= power

    lo, hi = 2, 3
    while not enough(hi):
        if hi >= POWER_LIMIT:
            return None
        lo, hi = hi, min(2 * hi, POWER_LIMIT)
    while hi - lo > 1:
        mid = (lo + hi) // 2
        lo, hi = (lo, mid) if enough(mid) else (mid, hi)
    return hi


def detectable_effect(x: Sequence[float], y: Sequence[float], alpha: float, power: float = 0.8,
                      b: int = 400, seed: int = SEED) -> float | None:
    """The smallest ratio - 1 that a two-sided Mann-Whitney test at alpha would find with
    `power`, at these two samples' sizes and spread (power_of_shift's resampling), to 0.1%;
    None where no effect up to 100% would be (too few samples for the level ever to be
    reached) or either sample has fewer than 2 values."""
    if len(x) < 2 or len(y) < 2:
        return None
    res = _log_residuals(x, y)
    m, n = len(x), len(y)
    if _resampled_power(res, m, n, 1.0, alpha, b, seed) < power:
        return None
    lo, hi = 0.0, 1.0
    while hi - lo > 0.001:
        mid = (lo + hi) / 2
        lo, hi = (lo, mid) if _resampled_power(res, m, n, mid, alpha, b, seed) >= power else (mid, hi)
    return hi


# ---------------------------------------------------------------- grouped samples (renders)

def hierarchical_ratio(x_groups: Sequence[Sequence[float]], y_groups: Sequence[Sequence[float]],
                       level: float = 0.95, b: int = B, seed: int = SEED,
                       stat: str = "median") -> tuple[float, tuple[float, float]]:
    """stat(x) / stat(y) for samples in groups (a render cell's fresh builds, each with its
    reps), with a two-level percentile bootstrap: groups resampled with replacement, then
    the values within each chosen group. stat: 'median' or 'cv'."""
    point, (ci,) = hierarchical_intervals(x_groups, y_groups, (level,), b, seed, stat)
    return point, ci


def hierarchical_intervals(x_groups: Sequence[Sequence[float]], y_groups: Sequence[Sequence[float]],
                           levels: Sequence[float], b: int = B, seed: int = SEED,
                           stat: str = "median") -> tuple[float, list[tuple[float, float]]]:
    """hierarchical_ratio's estimate with an interval at each of several levels, all from the
    same resamples."""
    xg = [np.asarray(g, dtype=float) for g in x_groups if len(g)]
    yg = [np.asarray(g, dtype=float) for g in y_groups if len(g)]
    if not xg or not yg:
        return (NAN, [(NAN, NAN) for _ in levels])
    f = np.median if stat == "median" else cv
    point = float(f(np.concatenate(xg)) / f(np.concatenate(yg)))
    rng = np.random.default_rng(seed)
    with np.errstate(divide="ignore", invalid="ignore"):  # a resample of one value has no CV
        rs = _group_stat(_two_level_resamples(xg, b, rng), stat) / _group_stat(_two_level_resamples(yg, b, rng), stat)
    rs = rs[np.isfinite(rs)]
    return (point, [(float(np.quantile(rs, (1 - lv) / 2)), float(np.quantile(rs, 1 - (1 - lv) / 2)))
                    for lv in levels])


def _two_level_resamples(groups: list[np.ndarray], b: int, rng: np.random.Generator) -> np.ndarray:
    """b resamples as the rows of one array: each picks len(groups) groups with replacement,
    then, in each picked group, as many of its values with replacement. Rows hold the picked
    values and NaN where a picked group is shorter than the longest (the statistics skip NaN)."""
    sizes = np.array([len(g) for g in groups])
    padded = np.full((len(groups), sizes.max()), np.nan)
    for i, g in enumerate(groups):
        padded[i, :len(g)] = g
    chosen = rng.integers(0, len(groups), size=(b, len(groups)))             # b x G groups
    n = sizes[chosen][:, :, None]                                              # their sizes
    slot = np.arange(sizes.max())[None, None, :]
    pick = np.minimum((rng.random((b, len(groups), sizes.max())) * n).astype(int), n - 1)
    values = np.where(slot < n, padded[chosen[:, :, None], pick], np.nan)
    return values.reshape(b, -1)


def _group_stat(rows: np.ndarray, stat: str) -> np.ndarray:
    """The median, or the coefficient of variation (cv() by rows), of each row, NaN skipped;
    called under the caller's errstate."""
    if stat == "median":
        return np.nanmedian(rows, axis=1)
    counts = np.sum(np.isfinite(rows), axis=1)
    spread = np.nanstd(rows, axis=1, ddof=1) / np.nanmean(rows, axis=1)
    return np.where(counts > 1, spread, np.nan)


def log_fit(threads: Sequence[float], speedup: Sequence[float]) -> tuple[float, float, float]:
    """Least-squares fit speedup = a + b ln(threads); returns (a, b, r2)."""
    t = np.log(np.asarray(threads, dtype=float))
    s = np.asarray(speedup, dtype=float)
    if len(t) < 2:
        return (NAN, NAN, NAN)
    A = np.vstack([np.ones_like(t), t]).T
    coef, *_ = np.linalg.lstsq(A, s, rcond=None)
    pred = A @ coef
    ss_res = float(((s - pred) ** 2).sum())
    ss_tot = float(((s - s.mean()) ** 2).sum())
    return (float(coef[0]), float(coef[1]), 1 - ss_res / ss_tot if ss_tot > 0 else NAN)
