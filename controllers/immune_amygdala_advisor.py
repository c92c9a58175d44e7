"""immune_amygdala_advisor: immune_amygdala plus an emotional put-down advisor (docs/models.md §5).

A second frustration level gamma_pick (the same model, ``controllers._amygdala``)
rises while the robot carries a puck and decays once it has none::

    d gamma_pick / dt = pick_rise c (1 - gamma_pick) - pick_decay (1 - c) gamma_pick

with c = 1 while carrying, else 0 (so it climbs toward 1 while carrying)

When the robot carries a puck and meets a puck ahead, the advisor reads the
local cluster size ahead (``obs[OBS_CLUSTER_AHEAD]``: floor pucks within one
cluster gap of the puck ahead, docs/models.md §5 [default]): at a large cluster (at
least ``large_cluster`` pucks) or once gamma_pick >= ``pick_high`` it lets the
plain pick-up network put the puck down; at a smaller cluster it makes the
robot keep it, by presenting the pick-up network the antigen "nothing to do"
(the ignore epitope) instead of "two pucks" [seed: keep at small, put down at
large; default: put down anyway once frustration is high]. The plain network
sees only the two-puck threshold [seed].
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

from controllers import _amygdala as amy
from controllers import immune
from controllers import immune_amygdala as ia
from swarm.controller import (
    DECIDE_SIG,
    OBS_CLUSTER_AHEAD,
    OBS_DT,
    OBS_HOLDING,
    OBS_PUCK_AHEAD,
    SENSE_CLUSTER_AHEAD,
    SENSE_CONCENTRATION,
    Controller,
    field_index,
)


class AdvisorFields(NamedTuple):
    pick_rise: float = 0.02            # 1/s, gamma_pick rise while carrying (50 s) [default]
    pick_decay: float = 1.0            # 1/s, gamma_pick decay with an empty gripper [default]
    pick_high: float = 0.8             # gamma_pick from which the puck is put down anyway [default]
    large_cluster: float = 3.0         # pucks near the puck ahead: a large cluster [default]


Params = amy.extend_params("Params", ia.Params, AdvisorFields)

_P_RISE = field_index(Params, "pick_rise")
_P_DECAY = field_index(Params, "pick_decay")
_P_HIGH = field_index(Params, "pick_high")
_LARGE = field_index(Params, "large_cluster")

MEM_GAMMA_PICK = ia.N_MEMORY
MEM_ADVICE = ia.N_MEMORY + 1
MEM_RELAX_PICK = ia.N_MEMORY + 2      # gamma_pick's kept exponential (amy.relax)
N_MEMORY = MEM_RELAX_PICK + amy.RELAX_MEMORY
_PK_G = immune.PICK.g

ADVISOR_LIMITS = {
    "pick_rise": (immune._pos, "> 0 1/s"),
    "pick_decay": (immune._pos, "> 0 1/s"),
    "pick_high": (immune._in(0.0, 1.0), "in (0, 1]"),
    "large_cluster": (immune._in(0.0, 1e9), ">= 1 puck"),
}


def validate(p: NamedTuple, controller: str = "immune_amygdala_advisor") -> None:
    ia.validate(p, controller)
    immune.check_fields(controller, p, ADVISOR_LIMITS)
    if p.large_cluster < 1:
        raise ValueError(f"{controller}.large_cluster = {p.large_cluster!r}: must be >= 1 puck")


def init_memory(params: NamedTuple, n_robots: int) -> np.ndarray:
    """immune_amygdala's state plus gamma_pick = 0 and no advice."""
    m = ia.init_memory(params, n_robots, N_MEMORY)
    amy.init_relax(m, MEM_RELAX_PICK)
    return m


@njit(cache=True, _nrt=False, inline='always')
def pick_emotion(obs, memory, params):
    """Update gamma_pick; with a puck held and one ahead, let the advisor rewrite the
    pick-up antigen (after pick_antigen). Returns the advice."""
    holding = obs[OBS_HOLDING] > 0.0
    c = 1.0 if holding else 0.0
    # decay only with an empty gripper: carrying, gamma_pick climbs toward 1
    g = amy.relax(memory[MEM_GAMMA_PICK], c, params[_P_RISE], params[_P_DECAY] * (1.0 - c),
                  obs[OBS_DT], memory, MEM_RELAX_PICK)
    memory[MEM_GAMMA_PICK] = g
    advice = amy.ADVICE_NONE
    if holding and obs[OBS_PUCK_AHEAD] > 0.0:
        advice = amy.advise(g, obs[OBS_CLUSTER_AHEAD], params[_LARGE], params[_P_HIGH])
        if advice == amy.ADVICE_KEEP:
            memory[_PK_G + immune.AB_DROP] = 0.0
            memory[_PK_G + immune.AB_IGNORE] = 1.0
    memory[MEM_ADVICE] = advice
    return advice


@njit(DECIDE_SIG, cache=True, _nrt=False)
def decide(obs, memory, params, seed, robot, step, out):
    dt = obs[OBS_DT]
    immune.goal_sense(obs, memory, params, step)
    immune.nav_antigen(obs, memory)
    ia.nav_emotion(obs, memory, params)
    w = immune.nav_select(memory, params, dt)
    immune.nav_act(w, obs, memory, params, seed, robot, step, out)
    immune.pick_antigen(obs, memory)
    pick_emotion(obs, memory, params)
    pw = immune.pick_select(memory, params, dt)
    immune.finish(pw, obs, memory, params, seed, robot, step, out)
    immune.request_senses(memory, step, out)


CONTROLLER = Controller(
    name="immune_amygdala_advisor",
    description="immune_amygdala plus an emotional advisor keeping or dropping pucks by "
                "cluster size (docs/models.md §5)",
    Params=Params,
    init_memory=init_memory,
    decide=decide,
    validate=validate,
    senses=frozenset({SENSE_CONCENTRATION, SENSE_CLUSTER_AHEAD}),   # the advisor reads both
)
