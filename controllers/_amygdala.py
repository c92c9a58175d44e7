"""The artificial amygdala: frustration dynamics and thresholds (docs/models.md §4-5).

One first-order model of a frustration level gamma in [0, 1] driven by a
stimulation s in [0, 1] [default; seed: "a frustration signal ... rises ...
and decays otherwise"]::

    d gamma / dt = rise * s * (1 - gamma) - decay * gamma

integrated exactly over a step with s held constant (the level relaxes to
gamma_inf = rise s / (rise s + decay) at rate rise s + decay), so gamma never
leaves [0, 1] whatever dt. Both emotional controllers use it twice at most:

- gamma_nav (navigation, §2.4): s from obstacle stimulation (IR bits, a
  clipped move) and lack of progress toward the goal while an obstacle is
  sensed (``nav_stimulation``); it scales the goal-following antibodies'
  antigen stimulation (``goal_gain``): x1 below ``low``, x(1 - gamma) from
  ``low``, x0 from ``mid``, x(-gamma) -- reversed, the goal repels -- from
  ``high`` [seed: weakened / stopped / reversed; thresholds default].
- gamma_pick (the advisor, §2.5): s = 1 while carrying a puck, 0 otherwise;
  ``advise`` turns it and the local cluster size ahead into keep / put down.

Slow decay makes gamma a short memory of the obstacles recently met [seed].
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple

import numpy as np
from numba import njit

ADVICE_NONE = 0      # the plain pick-up network decides
ADVICE_KEEP = 1      # keep the puck (small cluster ahead, frustration below high)
ADVICE_DROP = 2      # put it down (large cluster ahead, or frustration high)


def extend_params(name: str, base: type, extra: type) -> type:
    """A ``NamedTuple`` with ``base``'s fields then ``extra``'s, defaults kept.

    The emotional controllers extend ``immune.Params`` this way, so the flat
    parameter array starts with the immune layout and one set of field indices
    serves the shared immune kernels.
    """
    fields = [(f, base.__annotations__.get(f, float)) for f in base._fields] + \
             [(f, extra.__annotations__.get(f, float)) for f in extra._fields]
    clash = set(base._fields) & set(extra._fields)
    if clash:
        raise ValueError(f"extend_params: fields {sorted(clash)} defined twice")
    cls: Any = NamedTuple(name, fields)
    defaults = {**base._field_defaults, **extra._field_defaults}
    cls.__new__.__defaults__ = tuple(defaults[f] for f in cls._fields)
    cls._field_defaults = defaults
    return cls


#: memory entries a ``relax`` keeps: the last exponent and its exponential
RELAX_MEMORY = 2


def init_relax(memory: np.ndarray, slot: int) -> None:
    """A valid kept pair for ``relax`` in every robot's row: exp(0) = 1."""
    memory[:, slot] = 0.0
    memory[:, slot + 1] = 1.0


@njit(cache=True, _nrt=False, inline='always')
def relax(gamma, s, rise, decay, dt, memory, slot):
    """gamma after dt of d gamma/dt = rise s (1 - gamma) - decay gamma, s constant.

    The step's factor exp(-(rise s + decay) dt) is kept at memory[slot:slot + 2] with
    its exponent and taken again only when the exponent changes: s is mostly 0 or 1
    and the exponent the same from step to step, so most steps skip the ``exp``; the
    result is the same number either way."""
    lam = rise * s + decay
    if lam <= 0.0:
        return gamma
    g_inf = rise * s / lam
    x = -lam * dt
    if memory[slot] != x:
        memory[slot] = x
        memory[slot + 1] = math.exp(x)
    g = g_inf + (gamma - g_inf) * memory[slot + 1]
    return min(max(g, 0.0), 1.0)


@njit(cache=True, _nrt=False, inline='always')
def nav_stimulation(n_ir, blocked, progress, w_obstacle, w_blocked, w_progress):
    """Stimulation of gamma_nav in [0, 1].

    n_ir: IR bits set (0..5); blocked: 1 if the last move was clipped;
    progress: speed toward the goal / v_max (clipped to [0, 1] here). Lack of
    progress counts only while an obstacle is sensed or the robot is blocked,
    so a robot wandering in the open calms down even when it is not heading
    for the goal (otherwise a switched-off goal could never switch back on).
    """
    p = min(max(progress, 0.0), 1.0)
    near = n_ir > 0.0 or blocked > 0.0
    s = w_obstacle * n_ir / 5.0 + w_blocked * blocked
    if near:
        s += w_progress * (1.0 - p)
    return min(max(s, 0.0), 1.0)


@njit(cache=True, _nrt=False, inline='always')
def goal_gain(gamma, low, mid, high):
    """Multiplier of the goal-following antibodies' stimulation (docs/models.md §4)."""
    if gamma < low:
        return 1.0
    if gamma < mid:
        return 1.0 - gamma
    if gamma < high:
        return 0.0
    return -gamma


@njit(cache=True, _nrt=False, inline='always')
def advise(gamma_pick, cluster_ahead, large_cluster, high):
    """The emotional advisor on put-down (docs/models.md §5), for a robot carrying a puck
    with a puck ahead: put down at a large cluster (>= large_cluster pucks near
    the puck ahead) or once frustration reaches ``high``; keep it otherwise."""
    if cluster_ahead >= large_cluster or gamma_pick >= high:
        return ADVICE_DROP
    return ADVICE_KEEP
