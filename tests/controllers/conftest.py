"""Hand-built observation rows for behaviour tests of the controllers."""

from __future__ import annotations

import math

import numpy as np
import pytest

from swarm.controller import (
    CMD_SENSE,
    CMD_SIZE,
    OBS_BLOCKED,
    OBS_CLUSTER_AHEAD,
    OBS_CONC,
    OBS_CONC_BEARING,
    OBS_CONC_DISTANCE,
    OBS_DT,
    OBS_GOAL_BEARING,
    OBS_GOAL_DISTANCE,
    OBS_HAS_GOAL,
    OBS_HOLDING,
    OBS_IR,
    OBS_OMEGA_MAX,
    OBS_PUCK_AHEAD,
    OBS_SECTOR_HALF,
    OBS_SIZE,
    OBS_THETA,
    OBS_V,
    OBS_V_MAX,
    OBS_X,
    OBS_Y,
    SECTOR_CENTRES,
    params_to_array,
    sense_mask,
)


def make_obs(ir=(0, 0, 0, 0, 0), conc=(0, 0, 0, 0, 0), holding=0, ahead=0, cluster=None,
             goal_bearing=None, theta=0.0, v=0.0, blocked=0, bearings=None, distance=0.5,
             xy=(0.0, 0.0)) -> np.ndarray:
    """An observation; the pucks of a sector with C_i > 0 lie ``distance`` m away at
    ``bearings[i]`` (default: the sector's centre)."""
    o = np.zeros(OBS_SIZE)
    o[OBS_IR:OBS_IR + 5] = ir
    o[OBS_CONC:OBS_CONC + 5] = conc
    b = SECTOR_CENTRES if bearings is None else bearings
    for i in range(5):
        if conc[i] > 0:
            o[OBS_CONC_BEARING + i] = b[i]
            o[OBS_CONC_DISTANCE + i] = distance
    o[OBS_X], o[OBS_Y] = xy
    o[OBS_HOLDING] = holding
    o[OBS_PUCK_AHEAD] = ahead
    o[OBS_CLUSTER_AHEAD] = ahead if cluster is None else cluster
    o[OBS_THETA] = theta
    o[OBS_V] = v
    o[OBS_BLOCKED] = blocked
    o[OBS_DT] = 0.1
    o[OBS_V_MAX] = 0.1
    o[OBS_OMEGA_MAX] = 2.0
    o[OBS_SECTOR_HALF] = math.radians(18.0)
    if goal_bearing is not None:
        o[OBS_HAS_GOAL] = 1.0
        o[OBS_GOAL_BEARING] = goal_bearing
        o[OBS_GOAL_DISTANCE] = 1.0
    return o


class Driver:
    """One robot's controller driven by hand-built observations."""

    def __init__(self, ctrl, **overrides) -> None:
        self.ctrl = ctrl
        self.params = ctrl.make_params(**overrides)
        self.p = params_to_array(self.params)
        self.memory = np.ascontiguousarray(ctrl.init_memory(self.params, 1)[0])
        self.out = np.zeros(CMD_SIZE)
        self.step = 0

    def feed(self, obs: np.ndarray, n: int = 1) -> np.ndarray:
        for _ in range(n):
            self.out[:] = np.nan                       # as the engine pre-fills it
            self.out[CMD_SENSE] = sense_mask(self.ctrl.senses)
            self.ctrl.decide(obs, self.memory, self.p, 5, 0, self.step, self.out)
            self.step += 1
        return self.out


@pytest.fixture
def driver():
    return Driver
