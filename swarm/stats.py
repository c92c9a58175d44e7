"""Statistics for replicate studies with right-censored foraging times.

A run that hits the time limit before the pucks form one cluster is
*censored*: its foraging time is only known to exceed the limit. Every run of
a study has the same limit (type-I censoring), which makes the honest
treatment simple:

- Order statistics (median, quartiles) treat a censored run as "longer than
  every completed run". With a common limit this equals the Kaplan-Meier
  estimate; a quantile that falls among the censored runs is reported as
  ``inf`` ("> limit"), never as the limit itself.
- The mean is the *restricted* mean, with censored runs counted at the limit:
  a lower bound of the true mean whenever a run is censored (said so in the
  summary). The mean and sd of completed runs only are reported beside it.
- Mann-Whitney U ranks censored runs as tied with each other and above every
  completed run, which is exactly what is known about them (valid because the
  limit is common). p-values come from ``scipy.stats.mannwhitneyu``.
- Confidence intervals for a median come from binomial order statistics
  (distribution-free), so a censored bound shows as ``inf``.

Multiple comparisons are corrected with Holm's step-down method.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np


class Describe(NamedTuple):
    """Summary of one sample of foraging times (s or min, the caller's unit)."""

    n: int                 # runs
    n_censored: int        # runs that reached the time limit first
    mean: float            # restricted mean (censored counted at the limit); lower bound
    sd: float              # sd of the same restricted values (ddof=1), nan if n < 2
    mean_completed: float  # mean of completed runs only, nan if none
    sd_completed: float    # sd of completed runs only (ddof=1), nan if fewer than 2
    median: float          # inf when at least half the runs are censored
    q1: float              # 25th percentile (inf if it lies among censored runs)
    q3: float              # 75th percentile
    iqr: float             # q3 - q1 (inf if q3 is)


def _as_arrays(values: Sequence[float], censored: Sequence[bool] | None
               ) -> tuple[np.ndarray, np.ndarray]:
    x = np.asarray(values, dtype=np.float64).reshape(-1)
    c = np.zeros(x.shape, dtype=bool) if censored is None else \
        np.asarray(censored, dtype=bool).reshape(-1)
    if c.shape != x.shape:
        raise ValueError(f"censored must have the same length as values: {c.shape} vs {x.shape}")
    if np.any(np.isnan(x[~c])):
        raise ValueError("a completed run has a NaN time; mark it censored or drop it")
    return x, c


def with_censoring(values: Sequence[float], censored: Sequence[bool] | None) -> np.ndarray:
    """Times with every censored run replaced by ``+inf`` (its order position)."""
    x, c = _as_arrays(values, censored)
    return np.where(c, np.inf, x)


def quantile(values: Sequence[float], censored: Sequence[bool] | None, q: float) -> float:
    """The ``q`` quantile (linear interpolation, numpy's default), censored runs as +inf.

    Returns ``inf`` when the interpolation touches a censored run, ``nan`` for
    an empty sample.
    """
    if not 0.0 <= q <= 1.0:
        raise ValueError(f"q must be in [0, 1], got {q}")
    x = np.sort(with_censoring(values, censored))
    if x.size == 0:
        return math.nan
    pos = q * (x.size - 1)
    lo, hi = int(math.floor(pos)), int(math.ceil(pos))
    if not (math.isfinite(x[lo]) and math.isfinite(x[hi])):
        return math.inf
    return float(x[lo] + (x[hi] - x[lo]) * (pos - lo))


def describe(values: Sequence[float], censored: Sequence[bool] | None = None,
             limit: float | None = None) -> Describe:
    """Mean ± sd, median, quartiles and censoring count of one sample.

    ``limit`` is the common time limit, used for the restricted mean (censored
    runs counted at it). Without a limit and with censored runs the restricted
    mean and sd are nan.
    """
    x, c = _as_arrays(values, censored)
    n, n_c = int(x.size), int(c.sum())
    done = x[~c]
    if n_c and limit is None:
        restricted = None
    else:
        restricted = np.where(c, limit if limit is not None else 0.0, x)
    mean = float(restricted.mean()) if restricted is not None and n else math.nan
    sd = float(restricted.std(ddof=1)) if restricted is not None and n > 1 else math.nan
    q1, med, q3 = (quantile(x, c, q) for q in (0.25, 0.5, 0.75))
    return Describe(
        n=n, n_censored=n_c, mean=mean, sd=sd,
        mean_completed=float(done.mean()) if done.size else math.nan,
        sd_completed=float(done.std(ddof=1)) if done.size > 1 else math.nan,
        median=med, q1=q1, q3=q3,
        iqr=(q3 - q1) if math.isfinite(q3) or math.isnan(q3) else math.inf,
    )


class Test(NamedTuple):
    """A two-sample comparison."""

    u: float        # Mann-Whitney U of the first sample
    p: float        # two-sided p-value
    effect: float   # common-language effect size P(X < Y) + P(X = Y)/2 = 1 - U/(n m)


def mann_whitney(x: Sequence[float], y: Sequence[float],
                 x_censored: Sequence[bool] | None = None,
                 y_censored: Sequence[bool] | None = None) -> Test:
    """Two-sided Mann-Whitney U test of two samples of times, censored runs ranked last.

    Censored runs (common limit) are all mapped to one value above every
    completed time, so they tie with each other and exceed the rest. scipy
    picks the exact distribution for small samples without ties, else the
    normal approximation with tie correction.
    """
    from scipy.stats import mannwhitneyu

    a, b = with_censoring(x, x_censored), with_censoring(y, y_censored)
    if a.size == 0 or b.size == 0:
        return Test(math.nan, math.nan, math.nan)
    finite = np.concatenate([a[np.isfinite(a)], b[np.isfinite(b)]])
    top = (finite.max() + 1.0) if finite.size else 1.0
    a, b = np.where(np.isinf(a), top, a), np.where(np.isinf(b), top, b)
    if np.all(a == a[0]) and np.all(b == a[0]):
        return Test(a.size * b.size / 2.0, 1.0, 0.5)
    res = mannwhitneyu(a, b, alternative="two-sided")
    u = float(res.statistic)
    return Test(u, float(res.pvalue), 1.0 - u / (a.size * b.size))


def holm(pvalues: Sequence[float]) -> np.ndarray:
    """Holm step-down adjusted p-values (same order as the input; nan stays nan).

    Sort the m valid p-values ascending; the k-th (0-based) is multiplied by
    (m - k), a running maximum keeps the adjusted values monotone, capped at 1.
    """
    p = np.asarray(pvalues, dtype=np.float64)
    out = np.full(p.shape, np.nan)
    valid = np.flatnonzero(~np.isnan(p))
    m = valid.size
    order = valid[np.argsort(p[valid], kind="stable")]
    running = 0.0
    for k, i in enumerate(order):
        running = max(running, min(1.0, (m - k) * p[i]))
        out[i] = running
    return out


def median_ci(values: Sequence[float], censored: Sequence[bool] | None = None,
              conf: float = 0.95) -> tuple[float, float]:
    """Distribution-free confidence interval of the median from order statistics.

    Picks the order statistics x_(l), x_(u) (1-based, u = n + 1 - l) with the
    largest l such that P(l <= B < u) >= conf for B ~ Binomial(n, 1/2).
    Censored runs sort last, so an upper bound among them is ``inf``. Returns
    (nan, nan) when the sample is too small for the requested confidence.
    """
    from scipy.stats import binom

    if not 0.0 < conf < 1.0:
        raise ValueError(f"conf must be in (0, 1), got {conf}")
    x = np.sort(with_censoring(values, censored))
    n = x.size
    best = None
    for lo in range(1, n // 2 + 1):
        hi = n + 1 - lo
        coverage = binom.cdf(hi - 1, n, 0.5) - binom.cdf(lo - 1, n, 0.5)
        if coverage >= conf:
            best = (lo, hi)
        else:
            break
    if best is None:
        return (math.nan, math.nan)
    return (float(x[best[0] - 1]), float(x[best[1] - 1]))


def speedup(baseline_median: float, median: float) -> float:
    """How many times faster than the baseline, as a ratio of medians.

    inf/inf (both medians censored) is nan; a censored method median against
    a finite baseline is 0 (at most baseline/limit, reported as "< ..." by callers).
    """
    if math.isnan(baseline_median) or math.isnan(median):
        return math.nan
    if math.isinf(median):
        return math.nan if math.isinf(baseline_median) else 0.0
    if median == 0.0:
        return math.inf
    return baseline_median / median


def fmt(x: float, digits: int = 1) -> str:
    """A number for a summary table: ``> limit`` style for inf, ``n/a`` for nan."""
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "n/a"
    if math.isinf(x):
        return "censored" if x > 0 else "-inf"
    return f"{x:.{digits}f}"


# ---- the three clustering phases (the chapter's Fig. 12) -------------------

class PhaseCriteria(NamedTuple):
    """Thresholds that turn "many small / a few grow fast / a few large compete" into numbers.

    A cluster is *large* when it holds at least ``large_fraction`` of the pucks;
    "a few" clusters means at most ``few`` clusters.
    """

    large_fraction: float = 0.2   # of all pucks [default]
    few: int = 5                  # clusters [default]


DEFAULT_PHASES = PhaseCriteria()


class Phases(NamedTuple):
    """Phase boundaries of one run, as record indices (-1 = never reached).

    I   records 0 .. ii-1: no large cluster yet (many small clusters)
    II  records ii .. iii-1: a large cluster exists while more than ``few`` clusters remain
    III records iii .. end-1: at most ``few`` clusters, at least two of them large
    end the first record with a single cluster
    """

    ii: int
    iii: int
    end: int
    complete: bool   # I, II and III each last at least one record, in order, before the end


def cluster_phases(sizes: Sequence[Sequence[int]], n_pucks: int,
                   n_held: Sequence[int] | None = None,
                   criteria: PhaseCriteria = DEFAULT_PHASES) -> Phases:
    """Find the three clustering phases in one run's records.

    sizes: for every record, the sizes of its clusters (any order); n_held:
    pucks held at every record (held pucks are in no cluster; the run ends at
    the first record with one cluster and none held, docs/models.md §0). A run shows the
    three phases when, in order, there are records with no large cluster (I),
    then records with a large cluster among more than ``few`` (II), then
    records with at most ``few`` clusters of which at least two are large
    (III), and then the end.
    """
    if n_pucks < 1:
        raise ValueError(f"n_pucks must be >= 1, got {n_pucks}")
    large = criteria.large_fraction * n_pucks
    ii = iii = end = -1
    for k, s in enumerate(sizes):
        held = 0 if n_held is None else int(n_held[k])
        if len(s) == 1 and held == 0:
            end = k
            break
        n_large = sum(1 for v in s if v >= large)
        if ii < 0 and n_large >= 1 and len(s) > criteria.few:
            ii = k
        if iii < 0 and ii >= 0 and len(s) <= criteria.few and n_large >= 2:
            iii = k
    complete = min(ii, iii, end) >= 0 and 0 < ii < iii < end
    return Phases(ii, iii, end, bool(complete))
