"""immune_amygdala: the immune navigator under an artificial amygdala (docs/models.md §4).

Everything of ``immune`` (both networks, the put-down manoeuvre), plus a
frustration level gamma_nav in [0, 1] (``controllers._amygdala``) updated
every step before the navigator is integrated:

    s = min(1, w_obstacle n_ir / 5 + w_blocked blocked
               + w_progress (1 - progress) [only while an obstacle is sensed])
    d gamma_nav / dt = gamma_rise s (1 - gamma_nav) - gamma_decay gamma_nav

with progress = v cos(goal bearing) / v_max, the speed toward the goal
(navigation) or toward the held foraging goal heading. gamma_nav multiplies
the antigen stimulation beta m_i of the goal-following antibodies A1-A5:
x1 below ``gamma_low``, x(1 - gamma) from it, x0 from ``gamma_mid``,
x(-gamma) from ``gamma_high`` (the goal repels), so in critical situations
the obstacle-avoiding antibodies win [seed]. Its slow decay (time constant
1 / gamma_decay) is the short memory of obstacles recently met [seed].
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from controllers import _amygdala as amy
from controllers import immune
from swarm.controller import (
    DECIDE_SIG,
    OBS_BLOCKED,
    OBS_DT,
    OBS_IR,
    OBS_V,
    OBS_V_MAX,
    SENSE_CONCENTRATION,
    Controller,
    field_index,
)


class AmygdalaFields(NamedTuple):
    gamma_rise: float = 0.3            # 1/s, gamma_nav rise rate at full stimulation [default]
    gamma_decay: float = 0.05          # 1/s, decay rate (memory time constant 20 s) [default]
    w_obstacle: float = 1.0            # stimulation per fraction of IR bits set [default]
    w_blocked: float = 0.5             # stimulation of a clipped move [default]
    w_progress: float = 0.0            # stimulation of no progress near an obstacle [default]
    gamma_low: float = 0.2             # goal stimulation x(1 - gamma) from here [default]
    gamma_mid: float = 0.5             # goal stimulation off from here [default]
    gamma_high: float = 0.8            # goal stimulation reversed from here [default]


Params = amy.extend_params("Params", immune.Params, AmygdalaFields)

_RISE = field_index(Params, "gamma_rise")
_DECAY = field_index(Params, "gamma_decay")
_W_OBS = field_index(Params, "w_obstacle")
_W_BLOCK = field_index(Params, "w_blocked")
_W_PROG = field_index(Params, "w_progress")
_LOW = field_index(Params, "gamma_low")
_MID = field_index(Params, "gamma_mid")
_HIGH = field_index(Params, "gamma_high")

MEM_GAMMA_NAV = immune.N_MEMORY
MEM_RELAX_NAV = immune.N_MEMORY + 1    # gamma_nav's kept exponential (amy.relax)
N_MEMORY = MEM_RELAX_NAV + amy.RELAX_MEMORY
_NAV_GAIN = immune.NAV.gain
_MEM_GOAL_SECTOR = immune.MEM_GOAL_SECTOR
_MEM_GOAL_BEARING = immune.MEM_GOAL_BEARING

AMYGDALA_LIMITS = {
    "gamma_rise": (immune._pos, "> 0 1/s"),
    "gamma_decay": (immune._pos, "> 0 1/s"),
    "w_obstacle": (immune._nonneg, ">= 0"),
    "w_blocked": (immune._nonneg, ">= 0"),
    "w_progress": (immune._nonneg, ">= 0"),
}


def validate(p: NamedTuple, controller: str = "immune_amygdala") -> None:
    immune.validate(p, controller)
    immune.check_fields(controller, p, AMYGDALA_LIMITS)
    if not 0.0 <= p.gamma_low <= p.gamma_mid <= p.gamma_high <= 1.0:
        raise ValueError(f"{controller}.gamma_low/gamma_mid/gamma_high = {p.gamma_low!r}/"
                         f"{p.gamma_mid!r}/{p.gamma_high!r}: must satisfy "
                         "0 <= gamma_low <= gamma_mid <= gamma_high <= 1")


def init_memory(params: NamedTuple, n_robots: int, n_memory: int = N_MEMORY) -> np.ndarray:
    """immune's state plus gamma_nav = 0 (calm)."""
    m = immune.init_memory(params, n_robots, n_memory)
    amy.init_relax(m, MEM_RELAX_NAV)
    return m


@njit(cache=True, _nrt=False, inline='always')
def nav_emotion(obs, memory, params):
    """Update gamma_nav and set the goal-following antibodies' gain (after nav_antigen)."""
    n_ir = 0.0
    for k in range(5):
        n_ir += obs[OBS_IR + k]
    v = obs[OBS_V]
    if memory[_MEM_GOAL_SECTOR] >= 0.0:
        v = v * math.cos(memory[_MEM_GOAL_BEARING])
    s = amy.nav_stimulation(n_ir, obs[OBS_BLOCKED], v / obs[OBS_V_MAX], params[_W_OBS],
                            params[_W_BLOCK], params[_W_PROG])
    g = amy.relax(memory[MEM_GAMMA_NAV], s, params[_RISE], params[_DECAY], obs[OBS_DT], memory,
                  MEM_RELAX_NAV)
    memory[MEM_GAMMA_NAV] = g
    gain = amy.goal_gain(g, params[_LOW], params[_MID], params[_HIGH])
    for i in range(5):
        memory[_NAV_GAIN + immune.AB_GO + i] = gain


@njit(DECIDE_SIG, cache=True, _nrt=False)
def decide(obs, memory, params, seed, robot, step, out):
    dt = obs[OBS_DT]
    immune.goal_sense(obs, memory, params, step)
    immune.nav_antigen(obs, memory)
    nav_emotion(obs, memory, params)
    w = immune.nav_select(memory, params, dt)
    immune.nav_act(w, obs, memory, params, seed, robot, step, out)
    immune.pick_antigen(obs, memory)
    pw = immune.pick_select(memory, params, dt)
    immune.finish(pw, obs, memory, params, seed, robot, step, out)
    immune.request_senses(memory, step, out)


CONTROLLER = Controller(
    name="immune_amygdala",
    description="immune navigator whose goal-following is scaled by amygdala frustration "
                "(docs/models.md §4)",
    Params=Params,
    init_memory=init_memory,
    decide=decide,
    validate=validate,
    senses=frozenset({SENSE_CONCENTRATION}),   # reads no cluster ahead
)
