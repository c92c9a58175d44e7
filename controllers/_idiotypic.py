"""The idiotypic immune network core (docs/models.md §3).

[lit: Farmer 1986, Ishiguro 1995, Watanabe 1999]

One network of ``n`` antibodies against an antigen of ``n_ag`` epitope entries
lives in a robot's memory row, at offsets given by a ``NetLayout``:

- ``A``    (n,)        concentrations A_i (the state)
- ``a``    (n,)        squashed concentrations a_i = 1 / (1 + exp(0.5 - A_i))
- ``row``, ``col`` the network matrix K = M^T - M of the designed
           stimulation/suppression matrix m_ij (K_ij is the net coefficient of
           a_j in antibody i's network term), sparse by rows: ``row`` (n + 1)
           where each row's non-zero terms start in ``col`` (2 ``n_terms``): for
           each term where a_j is in the memory row, columns ascending, and
           ``n_terms`` entries later its K_ij
- ``dep_start``, ``dep`` the same pattern by columns: ``dep_start`` (n + 1)
           where each column j's entries start in ``dep`` (``n_terms``): where
           the ``stale`` flag of each row i with a non-zero K_ij is
- ``p_start``, ``p_to`` the paratopes P (n, n_ag), m_i = sum_k P_ik g_k being
           antibody i's affinity to the antigen g, sparse by epitopes:
           ``p_start`` (n_ag + 1) where each epitope's non-zero entries start in
           ``p_to`` (2 ``n_para``): where m_i is, antibodies ascending, and
           ``n_para`` entries later its P_ik
- ``gain`` (n,)        a multiplier of each antibody's antigen stimulation
                       (1 by default; the artificial amygdala scales the
                       goal-following ones)
- ``rank`` (n,)        tie-break priority: among equal a_i the higher rank acts
- ``g``    (n_ag,)     the current antigen, written by the controller each step
- ``m``    (n,)        the affinities of the last step (kept for inspection)
- ``acc``  (n,)        scratch: the concentrations at the end of a sub-step
- ``net``  (n,)        the network terms sum_j K_ij a_j
- ``floor`` (2,)       A_lo as last given to ``winner`` and squash(A_lo), so that
                       the floor's exponential is taken once, not every step
- ``stale`` (n,)       1 where ``net`` must be summed again: some a_j of its row
                       moved since it was summed (``write_network`` sets every
                       row stale; so must any code that writes ``a`` itself)

Why sparse: the designed networks are. The navigator's K has 42 non-zero terms of
144 and its P 12 of 144 (the pick-up network's K has none: its suppression is
symmetric, and K = M^T - M cancels it), and in a step most antibodies rest at a
bound, so only the rows of the antibodies that moved are summed again. Every sum
still runs over j (or k) in ascending order from 0.0, as the dense sums do; a term
left out is an exact 0.0 (a_j and g_k are finite), and adding it changes no partial
sum (none is -0.0), so the results are those of the dense sums, bit for bit (tested
against them). The patterns' positions are whole floats, as the memory row is a float
array, read as unsigned integers (``_at``): a signed index would cost a test for a
negative index on every term.

The dynamics (docs/models.md §3, Farmer's equation as used by Ishiguro et al.)::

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
    n_terms: int
    n_para: int
    A: int
    a: int
    row: int
    col: int
    dep_start: int
    dep: int
    p_start: int
    p_to: int
    gain: int
    rank: int
    g: int
    m: int
    acc: int
    net: int
    floor: int
    stale: int
    end: int


def capacity(M: np.ndarray, P: np.ndarray) -> tuple[int, int]:
    """(n_terms, n_para): the non-zero entries of K = M^T - M and of P, the room a
    ``layout`` needs for these matrices (or any with zeros where they have them)."""
    return int(np.count_nonzero(M.T - M)), int(np.count_nonzero(P))


def layout(n: int, n_ag: int, start: int, n_terms: int, n_para: int) -> NetLayout:
    """The layout of a network of ``n`` antibodies, ``n_ag`` epitopes, room for
    ``n_terms`` non-zero network terms and ``n_para`` paratope entries, from ``start``."""
    o = start
    offs = {}
    for name, size in (("A", n), ("a", n), ("row", n + 1), ("col", 2 * n_terms),
                       ("dep_start", n + 1), ("dep", n_terms), ("p_start", n_ag + 1),
                       ("p_to", 2 * n_para), ("gain", n), ("rank", n), ("g", n_ag),
                       ("m", n), ("acc", n), ("net", n), ("floor", 2), ("stale", n)):
        offs[name] = o
        o += size
    return NetLayout(n=n, n_ag=n_ag, n_terms=n_terms, n_para=n_para, end=o, **offs)


def _pattern(row: np.ndarray, start: int, entries: int, room: int, X: np.ndarray,
             target: int, with_values: bool, what: str) -> None:
    """X's non-zero entries, row by row, columns ascending, into a start block and an
    entry block: each entry the position of its column's element of the ``target``
    block, and ``room`` entries later its value when ``with_values``."""
    rows, cols = np.nonzero(X)            # row-major: rows, then columns, ascending
    if rows.size > room:
        raise ValueError(f"network {what}: {rows.size} non-zero entries, room for {room}")
    row[start:start + X.shape[0] + 1] = entries + np.searchsorted(rows,
                                                                   np.arange(X.shape[0] + 1))
    row[entries:entries + rows.size] = target + cols
    if with_values:
        row[entries + room:entries + room + rows.size] = X[rows, cols]


def write_network(row: np.ndarray, lay: NetLayout, M: np.ndarray, P: np.ndarray,
                  rank: np.ndarray, A0: float) -> None:
    """Initialise a network in a memory row: A = A0, a = squash(A0), gain = 1, g = m = 0."""
    n, n_ag = lay.n, lay.n_ag
    if M.shape != (n, n) or P.shape != (n, n_ag) or rank.shape != (n,):
        raise ValueError(f"network shapes: M {M.shape}, P {P.shape}, rank {rank.shape} for "
                         f"n={n}, n_ag={n_ag}")
    K = M.T - M
    row[lay.A:lay.A + n] = A0
    row[lay.a:lay.a + n] = squash(A0)
    _pattern(row, lay.row, lay.col, lay.n_terms, K, lay.a, True, "K = M^T - M")
    _pattern(row, lay.dep_start, lay.dep, lay.n_terms, K.T, lay.stale, False, "K = M^T - M")
    _pattern(row, lay.p_start, lay.p_to, lay.n_para, P.T, lay.m, True, "P")
    row[lay.gain:lay.gain + n] = 1.0
    row[lay.rank:lay.rank + n] = rank
    row[lay.g:lay.g + n_ag] = 0.0
    row[lay.m:lay.m + n] = 0.0
    row[lay.acc:lay.acc + n] = 0.0
    row[lay.net:lay.net + n] = 0.0
    row[lay.floor:lay.floor + 2] = A0, squash(A0)
    row[lay.stale:lay.stale + n] = 1.0


def _dense(row: np.ndarray, start: int, room: int, target: int,
           shape: tuple[int, int]) -> np.ndarray:
    X = np.zeros(shape)
    for i in range(shape[0]):
        for e in range(int(row[start + i]), int(row[start + i + 1])):
            X[i, int(row[e]) - target] = row[e + room]
    return X


def net_matrix(row: np.ndarray, lay: NetLayout) -> np.ndarray:
    """The stored K = M^T - M back as an (n, n) array (for inspection and tests)."""
    return _dense(row, lay.row, lay.n_terms, lay.a, (lay.n, lay.n))


def paratopes(row: np.ndarray, lay: NetLayout) -> np.ndarray:
    """The stored paratopes P back as an (n, n_ag) array (for inspection and tests)."""
    return _dense(row, lay.p_start, lay.n_para, lay.m, (lay.n_ag, lay.n)).T.copy()


@njit(cache=True, _nrt=False, inline='always')
def _at(x):
    """A position stored in the memory row as an unsigned index (no negative-index test)."""
    return np.uintp(np.intp(x))


_ONE = np.uintp(1)


@njit(cache=True, _nrt=False, inline='always')
def squash(A):
    """a = 1 / (1 + exp(0.5 - A)), the squashed concentration [lit]."""
    return 1.0 / (1.0 + math.exp(SQUASH_SHIFT - A))


@njit(cache=True, _nrt=False, inline='always')
def affinities(mem, lay):
    """m_i = sum_k P_ik g_k into the ``m`` block, over the non-zero g_k and P_ik."""
    for i in range(lay.n):
        mem[lay.m + i] = 0.0
    for k in range(lay.n_ag):
        gk = mem[lay.g + k]
        if gk != 0.0:
            e, end = _at(mem[lay.p_start + k]), _at(mem[lay.p_start + k + 1])
            while e < end:
                mem[_at(mem[e])] += mem[e + np.uintp(lay.n_para)] * gk
                e += _ONE


@njit(cache=True, _nrt=False, inline='always')
def integrate(mem, lay, alpha, beta, k, dt, n_sub, A_lo, A_hi):
    """Advance the concentrations by dt (s) in n_sub Euler sub-steps, then refresh a.

    The a_j of a sub-step are those at its start (a synchronous update: every
    network term is summed before any A_i moves), so the result does not depend on
    the antibody order. Invariant: the ``a`` block always holds squash(A),
    recomputed only for antibodies whose A moved (``write_network`` sets it), which
    saves most of the exponentials; a network term is summed again only after an
    a_j of its row moved (``stale``), which saves most of the sums; the sub-steps
    end at a fixed point (every A_i held at a bound), after which they would change
    nothing.
    """
    affinities(mem, lay)
    h = dt / n_sub
    for _ in range(n_sub):
        for i in range(lay.n):
            if mem[lay.stale + i] != 0.0:
                # alpha (sum_j m_ji a_j - sum_k m_ik a_k) = alpha sum_j K_ij a_j
                s = 0.0
                e, end = _at(mem[lay.row + i]), _at(mem[lay.row + i + 1])
                while e < end:
                    s += mem[e + np.uintp(lay.n_terms)] * mem[_at(mem[e])]
                    e += _ONE
                mem[lay.net + i] = s
                mem[lay.stale + i] = 0.0
        for i in range(lay.n):
            rate = alpha * mem[lay.net + i] + beta * mem[lay.gain + i] * mem[lay.m + i] - k
            x = mem[lay.A + i] + h * rate * mem[lay.a + i]
            x = A_lo if A_lo > x else x      # min(max(x, A_lo), A_hi), as numba's are
            mem[lay.acc + i] = A_hi if A_hi < x else x
        moved = False
        for i in range(lay.n):
            x = mem[lay.acc + i]
            if x != mem[lay.A + i]:  # a_i is kept equal to squash(A_i); most rest at a bound
                mem[lay.A + i] = x
                mem[lay.a + i] = squash(x)
                e, end = _at(mem[lay.dep_start + i]), _at(mem[lay.dep_start + i + 1])
                while e < end:
                    mem[_at(mem[e])] = 1.0
                    e += _ONE
                moved = True
        if not moved:
            break  # a fixed point (every A_i held at a bound): later sub-steps change nothing


@njit(cache=True, _nrt=False, inline='always')
def winner(mem, lay, idle, A_lo):
    """Index of the antibody of highest a_i; equal a_i go to the higher rank, then
    the lower index. When every antibody rests at the floor A_lo (nothing is
    stimulated) the ``idle`` antibody acts."""
    oa, orank = lay.a, lay.rank
    best = 0
    for i in range(1, lay.n):
        ai = mem[oa + i]
        ab = mem[oa + best]
        if ai > ab or (ai == ab and mem[orank + i] > mem[orank + best]):
            best = i
    if mem[lay.floor] != A_lo:
        mem[lay.floor] = A_lo
        mem[lay.floor + 1] = squash(A_lo)
    if mem[oa + best] <= mem[lay.floor + 1]:
        return idle
    return best


@njit(cache=True, _nrt=False, inline='always')
def one_hot(mem, og, n_bits, hot):
    """Write a one-hot string of n_bits at og (all zero when hot < 0): the goal epitope."""
    for b in range(n_bits):
        mem[og + b] = 1.0 if b == hot else 0.0
