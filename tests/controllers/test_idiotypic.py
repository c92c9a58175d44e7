"""The immune-network core against hand computation."""

import math

import numpy as np

from controllers import _idiotypic as net


def test_squash_is_the_shifted_logistic():
    for A in (-3.0, 0.0, 0.5, 2.0):
        assert net.squash(A) == 1.0 / (1.0 + math.exp(0.5 - A))
    assert net.squash(0.5) == 0.5


def _euler_reference(A, M, P, g, gain, alpha, beta, k, dt, n_sub, lo, hi):
    """Farmer's equation written out with numpy, one synchronous Euler sub-step at a time."""
    A = A.copy()
    m = P @ g
    for _ in range(n_sub):
        a = 1.0 / (1.0 + np.exp(0.5 - A))
        rate = alpha * (M.T @ a - M @ a) + beta * gain * m - k
        A = np.clip(A + dt / n_sub * rate * a, lo, hi)
    return A


def test_integrate_matches_the_written_out_equation():
    rng = np.random.default_rng(3)
    n, n_ag = 4, 3
    lay = net.layout(n, n_ag, 2)
    row = np.zeros(lay.end + 1)
    M = rng.uniform(0, 1, (n, n))
    P = rng.uniform(0, 1, (n, n_ag))
    net.write_network(row, lay, M, P, np.zeros(n), 0.2)
    row[lay.A:lay.A + n] = [0.1, -0.5, 1.0, 0.3]
    row[lay.a:lay.a + n] = 1.0 / (1.0 + np.exp(0.5 - row[lay.A:lay.A + n]))  # the invariant
    row[lay.gain:lay.gain + n] = [1.0, 0.5, -1.0, 1.0]
    g = np.array([1.0, 0.0, 1.0])
    row[lay.g:lay.g + n_ag] = g
    A0 = row[lay.A:lay.A + n].copy()
    np.testing.assert_allclose(net.net_matrix(row, lay.M, n), M.T - M, rtol=0, atol=1e-15)
    np.testing.assert_array_equal(net.dense(row, lay.P, (n, n_ag)), P)
    net.integrate(row, n, n_ag, lay.A, lay.a, lay.M, lay.P, lay.gain, lay.g, lay.m, lay.acc,
                  lay.net, lay.fresh, 2.0, 3.0, 1.0, 0.1, 3, -1.0, 3.0)
    want = _euler_reference(A0, M, P, g, np.array([1.0, 0.5, -1.0, 1.0]), 2.0, 3.0, 1.0, 0.1, 3,
                            -1.0, 3.0)
    np.testing.assert_allclose(row[lay.A:lay.A + n], want, rtol=1e-12)
    np.testing.assert_allclose(row[lay.m:lay.m + n], P @ g, rtol=1e-12)
    np.testing.assert_allclose(row[lay.a:lay.a + n], 1 / (1 + np.exp(0.5 - want)), rtol=1e-12)


def test_winner_takes_highest_a_then_rank_and_idles_at_the_floor():
    lay = net.layout(3, 1, 0)
    row = np.zeros(lay.end)
    net.write_network(row, lay, np.zeros((3, 3)), np.zeros((3, 1)), np.array([0.0, 5.0, 1.0]),
                      -1.0)
    assert net.winner(row, 3, lay.a, lay.rank, 2, -1.0) == 2       # all at the floor: idle
    row[lay.a:lay.a + 3] = [0.9, 0.5, 0.9]
    assert net.winner(row, 3, lay.a, lay.rank, 1, -1.0) == 2       # tie 0/2: rank 1 > 0
    row[lay.a:lay.a + 3] = [0.95, 0.5, 0.9]
    assert net.winner(row, 3, lay.a, lay.rank, 1, -1.0) == 0
