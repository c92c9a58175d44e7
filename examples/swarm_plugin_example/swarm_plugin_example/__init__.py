"""bouncer: a minimal compiled controller registered through the ``swarm.controllers``
entry point (the example of docs/plugins.md).

Rules: an obstacle in any IR sector -> turn on the spot by a random angle in
[turn_min_deg, turn_max_deg] to the free side; holding a puck with a puck
ahead -> put it down; otherwise drive straight at ``speed`` and scoop any puck
that fits the gripper.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from swarm.controller import (
    CMD_GRIP,
    CMD_HEADING,
    CMD_MODE,
    CMD_OMEGA,
    CMD_SPEED,
    CMD_V,
    DECIDE_SIG,
    GRIP_DROP,
    GRIP_PICK,
    MODE_HEADING,
    MODE_VELOCITY,
    OBS_DT,
    OBS_HOLDING,
    OBS_IR,
    OBS_OMEGA_MAX,
    OBS_PUCK_AHEAD,
    OBS_THETA,
    Controller,
    field_index,
)
from swarm.kernels import rng
from swarm.kernels.kinematics import wrap_angle

STREAM = rng.STREAM_PLUGIN + 7   # plugins draw from streams >= 200


class Params(NamedTuple):
    speed: float = 0.08            # m/s, straight-line speed
    turn_min_deg: float = 45.0     # deg, smallest turn away from an obstacle
    turn_max_deg: float = 135.0    # deg, largest turn


_SPEED = field_index(Params, "speed")
_TMIN = field_index(Params, "turn_min_deg")
_TMAX = field_index(Params, "turn_max_deg")

MEM_TURNING = 0     # 1 while turning on the spot
MEM_TARGET = 1      # world heading to turn to / keep
N_MEMORY = 2


def validate(p: Params) -> None:
    if not p.speed > 0:
        raise ValueError(f"bouncer.speed = {p.speed!r}: must be > 0 m/s")
    if not 0 <= p.turn_min_deg <= p.turn_max_deg <= 180:
        raise ValueError(f"bouncer.turn_min_deg = {p.turn_min_deg!r}: must satisfy "
                         "0 <= turn_min_deg <= turn_max_deg <= 180")


def init_memory(params: Params, n_robots: int) -> np.ndarray:
    m = np.zeros((n_robots, N_MEMORY))
    m[:, MEM_TARGET] = np.nan
    return m


@njit(DECIDE_SIG, cache=True, _nrt=False)
def decide(obs, memory, params, seed, robot, step, out):
    theta = obs[OBS_THETA]
    if math.isnan(memory[MEM_TARGET]):
        memory[MEM_TARGET] = theta
    left = obs[OBS_IR] + obs[OBS_IR + 1]
    right = obs[OBS_IR + 3] + obs[OBS_IR + 4]
    seen = left + right + obs[OBS_IR + 2] > 0.0
    if seen and memory[MEM_TURNING] == 0.0:
        u = rng.uniform(seed, STREAM, robot, step, 0)
        side = -1.0 if left > right else 1.0
        angle = (params[_TMIN] + (params[_TMAX] - params[_TMIN]) * u) * math.pi / 180.0
        memory[MEM_TARGET] = wrap_angle(theta + side * angle)
        memory[MEM_TURNING] = 1.0
    out[CMD_GRIP] = GRIP_PICK
    if obs[OBS_HOLDING] > 0.0 and obs[OBS_PUCK_AHEAD] > 0.0:
        out[CMD_GRIP] = GRIP_DROP
    if memory[MEM_TURNING] != 0.0:
        err = wrap_angle(memory[MEM_TARGET] - theta)
        if abs(err) > 0.02:
            w = obs[OBS_OMEGA_MAX]
            out[CMD_MODE] = MODE_VELOCITY
            out[CMD_V] = 0.0
            out[CMD_OMEGA] = min(max(err / obs[OBS_DT], -w), w)
            return
        memory[MEM_TURNING] = 0.0
    out[CMD_MODE] = MODE_HEADING
    out[CMD_HEADING] = memory[MEM_TARGET]
    out[CMD_SPEED] = params[_SPEED]


CONTROLLER = Controller(
    name="bouncer",
    description="example plugin: straight lines, random turns at obstacles (docs/plugins.md)",
    Params=Params,
    init_memory=init_memory,
    decide=decide,
    validate=validate,
    senses=frozenset(),   # reads no optional sense (detectors, cluster ahead): skipped
)
