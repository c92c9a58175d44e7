"""The idiotypic immune network core (SPEC §2.3; lit: Farmer 1986, Ishiguro 1995, Watanabe 1999).

One network of ``n`` antibodies against an antigen of ``n_ag`` epitope entries
lives in a robot's memory row, at offsets given by a ``NetLayout``:

- ``A``    (n,)        concentrations A_i (the state)
- ``a``    (n,)        squashed concentrations a_i = 1 / (1 + exp(0.5 - A_i))
- ``M``    the designed stimulation/suppression matrix m_ij (n, n), stored as
           the rows of K = M^T - M (the net coefficient of a_j in antibody
           i's network term) in compressed form: n + 1 row starts, then
           (j, K_ij) pairs of the non-zero entries
- ``P``    the paratopes (n, n_ag), m_i = sum_k P_ik g_k is antibody i's affinity
           to the antigen g; stored sparse the same way
- ``gain`` (n,)        a multiplier of each antibody's antigen stimulation
                       (1 by default; the artificial amygdala scales the
                       goal-following ones)
- ``rank`` (n,)        tie-break priority: among equal a_i the higher rank acts
- ``g``    (n_ag,)     the current antigen, written by the controller each step
- ``m``    (n,)        the affinities of the last step (kept for inspection)
- ``acc``  (n,)        scratch: the concentrations at the end of a sub-step

The matrices are sparse (the navigator's 12 x 12 m_ij has 21 non-zero
entries), so the kernel loops over the stored entries only, row by row with
the sum in a register: a dense loop cost the heaviest controller half its
speed.

The dynamics (SPEC §2.3, Farmer's equation as used by Ishiguro et al.)::

    dA_i/dt = (alpha sum_j m_ji a_j - alpha sum_k m_ik a_k + beta gain_i m_i - k) a_i

so m_ij > 0 means "antibody i is suppressed by j's activity and stimulates
j". It is integrated with ``n_sub`` explicit Euler sub-steps per control step
and A_i is kept in [A_lo, A_hi]: without the floor a silent antibody's a_i
tends to 0 and it can never wake up (the factor a_i), without the ceiling an
antibody stimulated for a long time needs as long to be suppressed. The
antibody of highest a_i acts (``winner``).

Why the matrices sit in the memory row rather than in the flat params: the
params array holds only the named scalar ``Params`` fields; each controller
builds its matrices from a few named weights (``build_*`` in the controller
modules) when it initialises memory, so the kernel stays generic (one core
serves the 12-antibody navigator and the 3-antibody pick-up network) and
allocates nothing.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

#: a_i = 1 / (1 + exp(SQUASH_SHIFT - A_i)) [lit: Ishiguro et al. 1995].
SQUASH_SHIFT = 0.5


class NetLayout(NamedTuple):
    """Offsets of one network's arrays in a memory row (see the module docstring)."""

    n: int
    n_ag: int
    A: int
    a: int
    M: int
    P: int
    gain: int
    rank: int
    g: int
    m: int
    acc: int
    end: int


def layout(n: int, n_ag: int, start: int) -> NetLayout:
    """The layout of a network of ``n`` antibodies and ``n_ag`` epitopes from ``start``."""
    o = start
    offs = {}
    for name, size in (("A", n), ("a", n), ("M", n + 1 + 2 * n * n), ("P", 1 + 3 * n * n_ag),
                       ("gain", n), ("rank", n), ("g", n_ag), ("m", n), ("acc", n)):
        offs[name] = o
        o += size
    return NetLayout(n=n, n_ag=n_ag, end=o, **offs)


def write_network(row: np.ndarray, lay: NetLayout, M: np.ndarray, P: np.ndarray,
                  rank: np.ndarray, A0: float) -> None:
    """Initialise a network in a memory row: A = A0, a = squash(A0), gain = 1, g = m = 0."""
    n, n_ag = lay.n, lay.n_ag
    if M.shape != (n, n) or P.shape != (n, n_ag) or rank.shape != (n,):
        raise ValueError(f"network shapes: M {M.shape}, P {P.shape}, rank {rank.shape} for "
                         f"n={n}, n_ag={n_ag}")
    row[lay.A:lay.A + n] = A0
    row[lay.a:lay.a + n] = squash(A0)
    _write_rows(row, lay.M, M.T - M)
    _write_sparse(row, lay.P, P)
    row[lay.gain:lay.gain + n] = 1.0
    row[lay.rank:lay.rank + n] = rank
    row[lay.g:lay.g + n_ag] = 0.0
    row[lay.m:lay.m + n] = 0.0
    row[lay.acc:lay.acc + n] = 0.0


def _write_sparse(row: np.ndarray, off: int, X: np.ndarray) -> None:
    """Non-zero entries of X as a count then (i, j, x_ij) triples, row-major order."""
    ii, jj = np.nonzero(X)
    row[off] = len(ii)
    for e, (i, j) in enumerate(zip(ii, jj, strict=True)):
        row[off + 1 + 3 * e:off + 4 + 3 * e] = (i, j, X[i, j])


def _write_rows(row: np.ndarray, off: int, K: np.ndarray) -> None:
    """K's rows in compressed form at off: n + 1 row starts (absolute), then (j, K_ij)."""
    n = K.shape[0]
    pos = off + n + 1
    for i in range(n):
        row[off + i] = pos
        for j in np.nonzero(K[i])[0]:
            row[pos] = j
            row[pos + 1] = K[i, j]
            pos += 2
    row[off + n] = pos


def net_matrix(row: np.ndarray, off: int, n: int) -> np.ndarray:
    """The stored K = M^T - M back as a dense (n, n) array (for inspection and tests)."""
    K = np.zeros((n, n))
    for i in range(n):
        for b in range(int(row[off + i]), int(row[off + i + 1]), 2):
            K[i, int(row[b])] = row[b + 1]
    return K


def dense(row: np.ndarray, off: int, shape: tuple[int, int]) -> np.ndarray:
    """A stored sparse matrix back as a dense array (for inspection and tests)."""
    X = np.zeros(shape)
    for e in range(int(row[off])):
        i, j, x = row[off + 1 + 3 * e:off + 4 + 3 * e]
        X[int(i), int(j)] = x
    return X


@njit(cache=True, _nrt=False)
def squash(A):
    """a = 1 / (1 + exp(0.5 - A)), the squashed concentration [lit]."""
    return 1.0 / (1.0 + math.exp(SQUASH_SHIFT - A))


@njit(cache=True, _nrt=False)
def affinities(mem, n, oP, og, om):
    """m_i = sum_k P_ik g_k into mem[om:om + n] (P sparse at oP)."""
    for i in range(n):
        mem[om + i] = 0.0
    for e in range(int(mem[oP])):
        b = oP + 1 + 3 * e
        mem[om + int(mem[b])] += mem[b + 2] * mem[og + int(mem[b + 1])]


@njit(cache=True, _nrt=False)
def integrate(mem, n, oA, oa, oM, oP, ogain, og, om, oacc, alpha, beta, k, dt, n_sub,
              A_lo, A_hi):
    """Advance the concentrations by dt (s) in n_sub Euler sub-steps, then refresh a.

    The a_j of a sub-step are those at its start (a synchronous update), so the
    result does not depend on the antibody order. Invariant: mem[oa:] always holds
    squash(A), recomputed only for antibodies whose A moved (``write_network``
    sets it), which saves most of the exponentials.
    """
    affinities(mem, n, oP, og, om)
    h = dt / n_sub
    for _ in range(n_sub):
        for i in range(n):
            # alpha (sum_j m_ji a_j - sum_k m_ik a_k) = alpha sum_j K_ij a_j
            net = 0.0
            for b in range(int(mem[oM + i]), int(mem[oM + i + 1]), 2):
                net += mem[b + 1] * mem[oa + int(mem[b])]
            rate = alpha * net + beta * mem[ogain + i] * mem[om + i] - k
            mem[oacc + i] = min(max(mem[oA + i] + h * rate * mem[oa + i], A_lo), A_hi)
        moved = False
        for i in range(n):
            x = mem[oacc + i]
            if x != mem[oA + i]:  # a_i is kept equal to squash(A_i); most rest at a bound
                mem[oA + i] = x
                mem[oa + i] = squash(x)
                moved = True
        if not moved:
            break  # a fixed point (every A_i held at a bound): later sub-steps change nothing


@njit(cache=True, _nrt=False)
def winner(mem, n, oa, orank, idle, A_lo):
    """Index of the antibody of highest a_i; equal a_i go to the higher rank, then
    the lower index. When every antibody rests at the floor A_lo (nothing is
    stimulated) the ``idle`` antibody acts."""
    best = 0
    for i in range(1, n):
        ai = mem[oa + i]
        ab = mem[oa + best]
        if ai > ab or (ai == ab and mem[orank + i] > mem[orank + best]):
            best = i
    if mem[oa + best] <= squash(A_lo):
        return idle
    return best


@njit(cache=True, _nrt=False)
def one_hot(mem, og, n_bits, hot):
    """Write a one-hot string of n_bits at og (all zero when hot < 0): the goal epitope."""
    for b in range(n_bits):
        mem[og + b] = 1.0 if b == hot else 0.0
