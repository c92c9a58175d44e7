"""Statistics with censored times: checked against hand computations, brute force and scipy."""

import itertools
import math

import numpy as np
import pytest
from scipy.stats import mannwhitneyu

from swarm import stats


def test_quantiles_of_uncensored_samples_match_numpy():
    x = [5.0, 1.0, 4.0, 2.0, 8.0, 3.5]
    for q in (0.0, 0.25, 0.5, 0.75, 1.0):
        assert stats.quantile(x, None, q) == pytest.approx(np.quantile(x, q))


def test_median_is_censored_once_half_the_runs_are():
    # 4 runs, 2 censored: sorted = [1, 2, inf, inf]; the median interpolates 2 and inf
    assert math.isinf(stats.quantile([1, 2, 99, 99], [0, 0, 1, 1], 0.5))
    # 5 runs, 2 censored: sorted = [1, 2, 3, inf, inf]; the median is 3, not affected
    assert stats.quantile([3, 1, 2, 99, 99], [0, 0, 0, 1, 1], 0.5) == 3.0


def test_describe_counts_censored_runs_at_the_limit_for_the_restricted_mean():
    d = stats.describe([10.0, 20.0, math.nan], [False, False, True], limit=60.0)
    assert d.n == 3 and d.n_censored == 1
    assert d.mean == pytest.approx((10 + 20 + 60) / 3)
    assert d.sd == pytest.approx(np.std([10, 20, 60], ddof=1))
    assert d.mean_completed == pytest.approx(15.0)
    assert d.sd_completed == pytest.approx(np.std([10, 20], ddof=1))
    assert d.median == 20.0
    assert d.q1 == pytest.approx(15.0)
    assert math.isinf(d.q3) and math.isinf(d.iqr)


def test_describe_refuses_nan_for_a_completed_run():
    with pytest.raises(ValueError, match="NaN"):
        stats.describe([1.0, math.nan], [False, False])


def test_mann_whitney_u_matches_a_hand_count():
    # U of x = number of (x_i, y_j) pairs with x_i > y_j (+ half ties)
    x, y = [1.0, 2.0, 6.0], [3.0, 4.0, 5.0, 7.0]
    hand = sum((a > b) + 0.5 * (a == b) for a in x for b in y)
    t = stats.mann_whitney(x, y)
    assert t.u == hand == 3.0
    assert t.effect == pytest.approx(1 - 3.0 / 12)


def test_mann_whitney_exact_p_matches_a_permutation_enumeration():
    x, y = [1.1, 2.3, 2.9, 7.0], [3.3, 4.8, 5.2, 6.1, 8.4]
    pooled = x + y
    u_obs = stats.mann_whitney(x, y).u
    mean_u = len(x) * len(y) / 2
    count = total = 0
    for pick in itertools.combinations(range(len(pooled)), len(x)):
        a = [pooled[i] for i in pick]
        b = [pooled[i] for i in range(len(pooled)) if i not in pick]
        u = sum(ai > bi for ai in a for bi in b)
        count += abs(u - mean_u) >= abs(u_obs - mean_u) - 1e-12
        total += 1
    assert stats.mann_whitney(x, y).p == pytest.approx(count / total)


def test_mann_whitney_agrees_with_scipy_on_uncensored_data():
    x = [12.0, 15.5, 9.1, 30.2, 22.0, 18.3, 11.1]
    y = [25.0, 31.1, 28.7, 19.9, 40.2, 35.5]
    ref = mannwhitneyu(x, y, alternative="two-sided")
    t = stats.mann_whitney(x, y)
    assert t.u == ref.statistic and t.p == pytest.approx(ref.pvalue)


def test_censored_runs_rank_tied_above_every_completed_run():
    x, xc = [10.0, 20.0, 0.0], [False, False, True]
    y, yc = [15.0, 0.0, 0.0], [False, True, True]
    # what is known: censored > 1000 (the limit), tied among themselves
    ref = mannwhitneyu([10, 20, 1e9], [15, 1e9, 1e9], alternative="two-sided")
    t = stats.mann_whitney(x, y, xc, yc)
    assert t.u == ref.statistic and t.p == pytest.approx(ref.pvalue)


def test_holm_matches_a_hand_computation():
    p = [0.01, 0.04, 0.03, 0.005]
    # sorted 0.005*4=0.02, 0.01*3=0.03, 0.03*2=0.06, 0.04*1=0.04 -> running max 0.06
    np.testing.assert_allclose(stats.holm(p), [0.03, 0.06, 0.06, 0.02])
    np.testing.assert_allclose(stats.holm([0.5, 0.9]), [1.0, 1.0])
    out = stats.holm([0.01, math.nan])
    assert out[0] == pytest.approx(0.01) and math.isnan(out[1])


def test_median_ci_uses_binomial_order_statistics():
    x = [float(v) for v in range(1, 11)]  # n = 10
    # P(2 <= B <= 8) = 1 - 2 * 11/1024 >= 0.95; with l = 3: 1 - 2 * 56/1024 < 0.95
    assert stats.median_ci(x, None, 0.95) == (2.0, 9.0)
    lo, hi = stats.median_ci(x, [False] * 8 + [True] * 2, 0.95)
    assert lo == 2.0 and math.isinf(hi)
    assert all(math.isnan(v) for v in stats.median_ci([1.0, 2.0], None, 0.95))


def test_speedup_is_a_ratio_of_medians():
    assert stats.speedup(60.0, 20.0) == 3.0
    assert math.isnan(stats.speedup(math.inf, math.inf))
    assert math.isinf(stats.speedup(math.inf, 10.0))


def test_phases_found_in_order_on_a_hand_made_run():
    # 10 pucks; large = 2 pucks or more (20 %), few = at most 5 clusters
    sizes = [[1] * 10,                      # I
             [1] * 10,                      # I
             [2] + [1] * 8,                 # II: a large cluster among 9
             [3, 2] + [1] * 5,              # II: 7 clusters
             [4, 3, 1, 1, 1],               # III: 5 clusters, two large
             [6, 4],                        # III
             [10]]                          # end
    ph = stats.cluster_phases(sizes, 10)
    assert (ph.ii, ph.iii, ph.end, ph.complete) == (2, 4, 6, True)


def test_a_run_that_jumps_to_one_cluster_does_not_show_the_phases():
    sizes = [[1] * 10, [2] + [1] * 8, [10]]  # no phase III
    ph = stats.cluster_phases(sizes, 10)
    assert ph.end == 2 and ph.iii == -1 and not ph.complete


def test_a_held_puck_delays_the_end():
    sizes = [[1] * 4, [2, 1, 1], [2, 2], [3], [4]]
    assert stats.cluster_phases(sizes, 4, n_held=[0, 0, 0, 1, 0]).end == 4
