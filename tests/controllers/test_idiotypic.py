"""The immune-network core against hand computation."""

import math

import numpy as np
import pytest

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
    M = rng.uniform(0, 1, (n, n))
    P = rng.uniform(0, 1, (n, n_ag))
    lay = net.layout(n, n_ag, 2, *net.capacity(M, P))
    row = np.zeros(lay.end + 1)
    net.write_network(row, lay, M, P, np.zeros(n), 0.2)
    row[lay.A:lay.A + n] = [0.1, -0.5, 1.0, 0.3]
    row[lay.a:lay.a + n] = 1.0 / (1.0 + np.exp(0.5 - row[lay.A:lay.A + n]))  # the invariant
    row[lay.gain:lay.gain + n] = [1.0, 0.5, -1.0, 1.0]
    g = np.array([1.0, 0.0, 1.0])
    row[lay.g:lay.g + n_ag] = g
    A0 = row[lay.A:lay.A + n].copy()
    np.testing.assert_array_equal(net.net_matrix(row, lay), M.T - M)
    np.testing.assert_array_equal(net.paratopes(row, lay), P)
    net.integrate(row, lay, 2.0, 3.0, 1.0, 0.1, 3, -1.0, 3.0)
    want = _euler_reference(A0, M, P, g, np.array([1.0, 0.5, -1.0, 1.0]), 2.0, 3.0, 1.0, 0.1, 3,
                            -1.0, 3.0)
    np.testing.assert_allclose(row[lay.A:lay.A + n], want, rtol=1e-12)
    np.testing.assert_allclose(row[lay.m:lay.m + n], P @ g, rtol=1e-12)
    np.testing.assert_allclose(row[lay.a:lay.a + n], 1 / (1 + np.exp(0.5 - want)), rtol=1e-12)


def test_winner_takes_highest_a_then_rank_and_idles_at_the_floor():
    lay = net.layout(3, 1, 0, 0, 0)
    row = np.zeros(lay.end)
    net.write_network(row, lay, np.zeros((3, 3)), np.zeros((3, 1)), np.array([0.0, 5.0, 1.0]),
                      -1.0)
    assert net.winner(row, lay, 2, -1.0) == 2       # all at the floor: idle
    row[lay.a:lay.a + 3] = [0.9, 0.5, 0.9]
    assert net.winner(row, lay, 1, -1.0) == 2       # tie 0/2: rank 1 > 0
    row[lay.a:lay.a + 3] = [0.95, 0.5, 0.9]
    assert net.winner(row, lay, 1, -1.0) == 0


def _dense_reference(A, a, K, P, g, gain, alpha, beta, k, dt, n_sub, lo, hi):
    """The dense kernel in plain Python: every network term and affinity summed over all
    j (or k) from 0.0 in ascending order, zeros included, a synchronous Euler sub-step at
    a time; the sub-steps end early only where they would change nothing."""
    n, n_ag = P.shape
    A, a = A.copy(), a.copy()
    m = [0.0] * n
    for i in range(n):
        for kk in range(n_ag):
            m[i] += P[i, kk] * g[kk]
    h = dt / n_sub
    for _ in range(n_sub):
        net_terms = [0.0] * n
        for i in range(n):
            for j in range(n):
                net_terms[i] += K[i, j] * a[j]
        new = [min(max(A[i] + h * (alpha * net_terms[i] + beta * gain[i] * m[i] - k) * a[i],
                       lo), hi) for i in range(n)]
        for i in range(n):
            if new[i] != A[i]:
                A[i] = new[i]
                a[i] = 1.0 / (1.0 + math.exp(0.5 - new[i]))
    return A, a, np.array(m)


def test_sparse_sums_give_the_dense_kernel_bit_for_bit():
    """The kernel keeps only the non-zero entries and sums a row again only after one of
    its a_j moved: over many steps of sparse random networks (some antibodies held at
    a bound, antigens changing) it must give exactly the dense sums' concentrations."""
    rng = np.random.default_rng(7)
    for trial in range(12):
        n, n_ag = int(rng.integers(2, 13)), int(rng.integers(1, 13))
        M = rng.uniform(0, 1.5, (n, n)) * (rng.uniform(size=(n, n)) < 0.25)
        P = rng.uniform(0, 1, (n, n_ag)) * (rng.uniform(size=(n, n_ag)) < 0.3)
        lo, hi = -1.0, 3.0
        n_terms, n_para = net.capacity(M, P)   # some layouts with room to spare
        lay = net.layout(n, n_ag, 3, n_terms + trial % 3, n_para + trial % 2)
        row = np.zeros(lay.end + 2)
        net.write_network(row, lay, M, P, np.zeros(n), lo)
        gain = rng.choice([1.0, 0.5, -0.8], n)
        row[lay.gain:lay.gain + n] = gain
        A = row[lay.A:lay.A + n].copy()
        a = row[lay.a:lay.a + n].copy()
        K = M.T - M
        for step in range(60):
            g = (rng.uniform(size=n_ag) < 0.4).astype(float)
            row[lay.g:lay.g + n_ag] = g
            net.integrate(row, lay, 20.0, 60.0, 40.0, 0.1, 4, lo, hi)
            A, a, m = _dense_reference(A, a, K, P, g, gain, 20.0, 60.0, 40.0, 0.1, 4, lo, hi)
            np.testing.assert_array_equal(row[lay.A:lay.A + n], A, err_msg=f"{trial} {step}")
            np.testing.assert_array_equal(row[lay.a:lay.a + n], a)
            np.testing.assert_array_equal(row[lay.m:lay.m + n], m)


def test_write_network_refuses_more_entries_than_the_layout_has_room_for():
    M = np.zeros((3, 3))
    M[0, 1] = 1.0                             # K = M^T - M: two non-zero terms
    lay = net.layout(3, 1, 0, 1, 3)
    with pytest.raises(ValueError, match="2 non-zero entries, room for 1"):
        net.write_network(np.zeros(lay.end), lay, M, np.ones((3, 1)), np.zeros(3), 0.0)


def test_the_pickup_networks_symmetric_suppression_cancels():
    """One matrix both suppresses and stimulates (K = M^T - M): the pick-up network's
    symmetric m_ij leaves it no network term at all, so p_suppress has no effect."""
    from controllers import immune
    M, P, _ = immune.build_pickup(immune.Params())
    assert net.capacity(M, P) == (0, 3)
