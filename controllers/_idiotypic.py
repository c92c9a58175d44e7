"""The idiotypic immune network core (SPEC §2.3; lit: Farmer 1986, Ishiguro 1995, Watanabe 1999).

One network of ``n`` antibodies against an antigen of ``n_ag`` epitope entries
lives in a robot's memory row, at offsets given by a ``NetLayout``:

- ``A``    (n,)        concentrations A_i (the state)
- ``a``    (n,)        squashed concentrations a_i = 1 / (1 + exp(0.5 - A_i))
- ``M``    (n, n)      the designed stimulation/suppression matrix m_ij, row-major
- ``P``    (n, n_ag)   paratopes: m_i = sum_k P_ik g_k is antibody i's affinity
                       to the antigen g
- ``gain`` (n,)        a multiplier of each antibody's antigen stimulation
                       (1 by default; the artificial amygdala scales the
                       goal-following ones)
- ``rank`` (n,)        tie-break priority: among equal a_i the higher rank acts
- ``g``    (n_ag,)     the current antigen, written by the controller each step
- ``m``    (n,)        the affinities of the last step (kept for inspection)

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
    end: int


def layout(n: int, n_ag: int, start: int) -> NetLayout:
    """The layout of a network of ``n`` antibodies and ``n_ag`` epitopes from ``start``."""
    o = start
    offs = {}
    for name, size in (("A", n), ("a", n), ("M", n * n), ("P", n * n_ag), ("gain", n),
                       ("rank", n), ("g", n_ag), ("m", n)):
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
    row[lay.M:lay.M + n * n] = M.ravel()
    row[lay.P:lay.P + n * n_ag] = P.ravel()
    row[lay.gain:lay.gain + n] = 1.0
    row[lay.rank:lay.rank + n] = rank
    row[lay.g:lay.g + n_ag] = 0.0
    row[lay.m:lay.m + n] = 0.0


@njit(cache=True, _nrt=False)
def squash(A):
    """a = 1 / (1 + exp(0.5 - A)), the squashed concentration [lit]."""
    return 1.0 / (1.0 + math.exp(SQUASH_SHIFT - A))


@njit(cache=True, _nrt=False)
def affinities(mem, n, n_ag, oP, og, om):
    """m_i = sum_k P_ik g_k into mem[om:om + n]."""
    for i in range(n):
        s = 0.0
        for k in range(n_ag):
            s += mem[oP + i * n_ag + k] * mem[og + k]
        mem[om + i] = s


@njit(cache=True, _nrt=False)
def integrate(mem, n, n_ag, oA, oa, oM, oP, ogain, og, om, alpha, beta, k, dt, n_sub,
              A_lo, A_hi):
    """Advance the concentrations by dt (s) in n_sub Euler sub-steps, then refresh a.

    The a_j of a sub-step are those at its start (a synchronous update), so the
    result does not depend on the antibody order.
    """
    affinities(mem, n, n_ag, oP, og, om)
    h = dt / n_sub
    for _ in range(n_sub):
        for i in range(n):
            mem[oa + i] = squash(mem[oA + i])
        for i in range(n):
            stim = 0.0
            supp = 0.0
            for j in range(n):
                stim += mem[oM + j * n + i] * mem[oa + j]
                supp += mem[oM + i * n + j] * mem[oa + j]
            rate = alpha * (stim - supp) + beta * mem[ogain + i] * mem[om + i] - k
            x = mem[oA + i] + h * rate * mem[oa + i]
            mem[oA + i] = min(max(x, A_lo), A_hi)
    for i in range(n):
        mem[oa + i] = squash(mem[oA + i])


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
