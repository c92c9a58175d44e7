"""random_walk: fixed-priority stigmergic rules, no concentration sensing (docs/models.md §1).

Rules, highest priority first [seed; lit: Beckers et al. 1994; Tsankova &
Georgieva 2004]:

1. an obstacle in a sector -> turn away by a random angle;
2. empty gripper -> keep the gripper ready to scoop (the world scoops a puck
   only when it fits the U) while cruising forward: not during the on-the-spot
   turns of rules 1 and 3, where the sweeping gripper would take pucks out of
   the cluster just fed (docs/models.md §1);
3. holding and a puck ahead -> put it down, back off, turn by a random angle
   in Beckers mode (``obs[OBS_GRIP_MODE] == 1``) the scoop collects and
   releases by itself, and its grip event triggers the same back-off;
4. otherwise go straight, changing heading by a random angle every
   ``wander_period_s`` seconds.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from controllers import _motion as mo
from swarm.controller import (
    DECIDE_SIG,
    GRIP_DROP,
    GRIP_KEEP,
    GRIP_PICK,
    OBS_DT,
    OBS_HOLDING,
    OBS_IR,
    OBS_THETA,
    Controller,
    field_index,
)
from swarm.kernels import rng

STREAM = rng.STREAM_CONTROLLER + 1


class Params(NamedTuple):
    cruise_speed: float = 0.1          # m/s, reference speed when going straight [default]
    wander_period_s: float = 5.0       # s between random heading changes [default]
    wander_max_deg: float = 45.0       # deg, max random heading change [default]
    avoid_min_deg: float = 60.0        # deg, turn-away angle range from an obstacle [default]
    avoid_max_deg: float = 150.0       # deg [default]
    backoff_s: float = 1.0             # s of reversing after a drop [default]
    backoff_speed: float = 0.05        # m/s [default]
    drop_turn_min_deg: float = 90.0    # deg, random turn after backing off [default]
    drop_turn_max_deg: float = 180.0   # deg [default]
    turn_tol_deg: float = 1.0          # deg, an on-the-spot turn ends within this [default]


P = {name: field_index(Params, name) for name in Params._fields}
_CRUISE = P["cruise_speed"]
_WANDER_PERIOD = P["wander_period_s"]
_WANDER_MAX = P["wander_max_deg"]
_AVOID_MIN = P["avoid_min_deg"]
_AVOID_MAX = P["avoid_max_deg"]
_BACKOFF_S = P["backoff_s"]
_BACKOFF_SPEED = P["backoff_speed"]
_DROP_MIN = P["drop_turn_min_deg"]
_DROP_MAX = P["drop_turn_max_deg"]
_TURN_TOL = P["turn_tol_deg"]

MEM_NEXT_WANDER = mo.MOTION_MEMORY     # step of the next random heading change
N_MEMORY = mo.MOTION_MEMORY + 1
_D2R = math.pi / 180.0


def validate(p: Params) -> None:
    mo.validate_rule_params("random_walk", p)


def init_memory(params: Params, n_robots: int) -> np.ndarray:
    return mo.init_rule_memory(n_robots, N_MEMORY)


@njit(DECIDE_SIG, cache=True, _nrt=False)
def decide(obs, memory, params, seed, robot, step, out):
    theta = obs[OBS_THETA]
    dt = obs[OBS_DT]
    mo.begin(memory, theta, step, max(1, round(params[_WANDER_PERIOD] / dt)), MEM_NEXT_WANDER)
    ir = obs[OBS_IR:OBS_IR + 5]
    obstacle = ir[0] + ir[1] + ir[2] + ir[3] + ir[4] > 0.0
    grip = GRIP_KEEP
    if mo.should_put_down(obs):
        # rule 3 (and Beckers' release): put down, back off, random turn
        grip = GRIP_DROP
        mo.drop_back_off(memory, theta, dt, rng.uniform(seed, STREAM, robot, step, 0),
                         rng.uniform(seed, STREAM, robot, step, 1), params[_BACKOFF_S],
                         params[_DROP_MIN] * _D2R, params[_DROP_MAX] * _D2R)
    elif obstacle and memory[mo.MEM_PHASE] == mo.PHASE_CRUISE:
        # rule 1: turn away by a random angle
        target = mo.turn_away_target(theta, ir, rng.uniform(seed, STREAM, robot, step, 2),
                                     rng.uniform(seed, STREAM, robot, step, 3),
                                     params[_AVOID_MIN] * _D2R, params[_AVOID_MAX] * _D2R)
        mo.start_turn(memory, target)
    elif memory[mo.MEM_PHASE] == mo.PHASE_CRUISE and step >= memory[MEM_NEXT_WANDER]:
        # rule 4: a random heading change every few seconds
        u = 2.0 * rng.uniform(seed, STREAM, robot, step, 4) - 1.0
        mo.cruise(memory, memory[mo.MEM_TARGET] + u * params[_WANDER_MAX] * _D2R)
        memory[MEM_NEXT_WANDER] = step + max(1, round(params[_WANDER_PERIOD] / dt))
    if grip == GRIP_KEEP and obs[OBS_HOLDING] == 0.0 and memory[mo.MEM_PHASE] == mo.PHASE_CRUISE:
        grip = GRIP_PICK  # rule 2 (not while backing away from a puck just put down)
    mo.act(memory, obs, params[_CRUISE], params[_BACKOFF_SPEED], params[_TURN_TOL] * _D2R, out)
    mo.keep_grip(out, grip)


CONTROLLER = Controller(
    name="random_walk",
    description="fixed-priority stigmergic rules with random walks, no concentration sensing",
    Params=Params,
    init_memory=init_memory,
    decide=decide,
    validate=validate,
    senses=frozenset(),   # no concentration sensing (docs/models.md §1), no cluster ahead
)
