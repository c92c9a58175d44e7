"""The idiotypic immune network core (docs/models.md §3).

[lit: Farmer 1986, Ishiguro 1995, Watanabe 1999]

One network of ``n`` antibodies against an antigen of ``n_ag`` epitope entries
lives in a robot's memory row, at offsets given by a ``NetLayout``:

- ``A``    (n,)        concentrations A_i (the state)
- ``a``    (n,)        squashed concentrations a_i = 1 / (1 + exp(0.5 - A_i))
- ``M``    the designed stimulation/suppression matrix m_ij (n, n), stored as
           K^T where K = M^T - M (K_ij is the net coefficient of a_j in
           antibody i's network term): n rows of n, row j holding K_ij for
           every i
- ``P``    the paratopes (n, n_ag), m_i = sum_k P_ik g_k is antibody i's affinity
           to the antigen g; stored as P^T (n_ag rows of n)
- ``gain`` (n,)        a multiplier of each antibody's antigen stimulation
                       (1 by default; the artificial amygdala scales the
                       goal-following ones)
- ``rank`` (n,)        tie-break priority: among equal a_i the higher rank acts
- ``g``    (n_ag,)     the current antigen, written by the controller each step
- ``m``    (n,)        the affinities of the last step (kept for inspection)
- ``acc``  (n,)        scratch: the concentrations at the end of a sub-step
- ``net``  (n,)        the network terms sum_j K_ij a_j of the current a
- ``fresh`` (1,)       1 when ``net`` was summed from the current a: the
                       last sub-step moved no antibody, so the next one can
                       reuse it (``write_network`` clears it; so must any code
                       that writes ``a`` itself)

The matrices are stored transposed so that the kernel accumulates the terms of
all n antibodies at once, one column j at a time: a straight loop over n
contiguous entries that the compiler unrolls and vectorises. Every sum still
runs over j (or k) in ascending order, as a row-by-row loop would, so the
results do not depend on the layout.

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
    A: int
    a: int
    M: int
    P: int
    gain: int
    rank: int
    g: int
    m: int
    acc: int
    net: int
    fresh: int
    end: int


def layout(n: int, n_ag: int, start: int) -> NetLayout:
    """The layout of a network of ``n`` antibodies and ``n_ag`` epitopes from ``start``."""
    o = start
    offs = {}
    for name, size in (("A", n), ("a", n), ("M", n * n), ("P", n_ag * n), ("gain", n),
                       ("rank", n), ("g", n_ag), ("m", n), ("acc", n), ("net", n), ("fresh", 1)):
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
    row[lay.M:lay.M + n * n] = (M.T - M).T.ravel()   # K^T, row j = column j of K
    row[lay.P:lay.P + n_ag * n] = P.T.ravel()
    row[lay.gain:lay.gain + n] = 1.0
    row[lay.rank:lay.rank + n] = rank
    row[lay.g:lay.g + n_ag] = 0.0
    row[lay.m:lay.m + n] = 0.0
    row[lay.acc:lay.acc + n] = 0.0
    row[lay.net:lay.net + n] = 0.0
    row[lay.fresh] = 0.0


def net_matrix(row: np.ndarray, off: int, n: int) -> np.ndarray:
    """The stored K = M^T - M back as an (n, n) array (for inspection and tests)."""
    return row[off:off + n * n].reshape(n, n).T.copy()


def dense(row: np.ndarray, off: int, shape: tuple[int, int]) -> np.ndarray:
    """The stored paratopes P back as an (n, n_ag) array (for inspection and tests)."""
    n, n_ag = shape
    return row[off:off + n_ag * n].reshape(n_ag, n).T.copy()


@njit(cache=True, _nrt=False)
def squash(A):
    """a = 1 / (1 + exp(0.5 - A)), the squashed concentration [lit]."""
    return 1.0 / (1.0 + math.exp(SQUASH_SHIFT - A))


@njit(cache=True, _nrt=False)
def affinities(mem, n, n_ag, oP, og, om):
    """m_i = sum_k P_ik g_k into mem[om:om + n] (P^T at oP)."""
    for i in range(n):
        mem[om + i] = 0.0
    for k in range(n_ag):
        gk = mem[og + k]
        if gk != 0.0:
            row = oP + k * n
            for i in range(n):
                mem[om + i] += mem[row + i] * gk


@njit(cache=True, _nrt=False)
def integrate(mem, n, n_ag, oA, oa, oM, oP, ogain, og, om, oacc, onet, ofresh, alpha, beta,
              k, dt, n_sub, A_lo, A_hi):
    """Advance the concentrations by dt (s) in n_sub Euler sub-steps, then refresh a.

    The a_j of a sub-step are those at its start (a synchronous update), so the
    result does not depend on the antibody order. Invariant: mem[oa:] always holds
    squash(A), recomputed only for antibodies whose A moved (``write_network``
    sets it), which saves most of the exponentials; the network terms are summed
    again only after some a_j moved (``fresh``), which saves most of the sums.
    """
    affinities(mem, n, n_ag, oP, og, om)
    h = dt / n_sub
    for _ in range(n_sub):
        if mem[ofresh] == 0.0:
            # alpha (sum_j m_ji a_j - sum_k m_ik a_k) = alpha sum_j K_ij a_j, for all i
            for i in range(n):
                mem[onet + i] = 0.0
            for j in range(n):
                aj = mem[oa + j]
                row = oM + j * n
                for i in range(n):
                    mem[onet + i] += mem[row + i] * aj
            mem[ofresh] = 1.0
        for i in range(n):
            rate = alpha * mem[onet + i] + beta * mem[ogain + i] * mem[om + i] - k
            mem[oacc + i] = min(max(mem[oA + i] + h * rate * mem[oa + i], A_lo), A_hi)
        moved = False
        for i in range(n):
            x = mem[oacc + i]
            if x != mem[oA + i]:  # a_i is kept equal to squash(A_i); most rest at a bound
                mem[oA + i] = x
                mem[oa + i] = squash(x)
                moved = True
        if moved:
            mem[ofresh] = 0.0
        else:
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
