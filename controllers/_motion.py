"""Shared motion primitives of the rule-based controllers: cruise, back off, turn.

A controller keeps a small phase machine in the first ``MOTION_MEMORY`` slots of
its memory row:

- ``PHASE_CRUISE``: track ``target`` heading at the cruise speed (MODE_HEADING)
- ``PHASE_BACKOFF``: reverse at ``backoff_speed`` for ``left`` steps, then turn
- ``PHASE_TURN``: turn on the spot (MODE_VELOCITY) until the heading is within
  ``turn_tol`` of ``target``, then cruise

Turning on the spot uses the velocity mode because the Kanayama law does not
turn a reference posture of zero speed.
"""

import math

from numba import njit

from controllers.api import (
    CMD_GRIP,
    CMD_HEADING,
    CMD_MODE,
    CMD_OMEGA,
    CMD_SPEED,
    CMD_V,
    MODE_HEADING,
    MODE_VELOCITY,
    OBS_DT,
    OBS_OMEGA_MAX,
    OBS_THETA,
)
from swarm.kernels.kinematics import clip, wrap_angle

MEM_PHASE = 0
MEM_LEFT = 1
MEM_TARGET = 2
MEM_AFTER = 3          # heading to turn to after backing off
MOTION_MEMORY = 4

PHASE_CRUISE = 0.0
PHASE_BACKOFF = 1.0
PHASE_TURN = 2.0


@njit(cache=True, _nrt=False)
def start_turn(memory, target):
    memory[MEM_PHASE] = PHASE_TURN
    memory[MEM_TARGET] = wrap_angle(target)


@njit(cache=True, _nrt=False)
def start_backoff(memory, steps, then_target):
    memory[MEM_PHASE] = PHASE_BACKOFF
    memory[MEM_LEFT] = steps
    memory[MEM_AFTER] = wrap_angle(then_target)


@njit(cache=True, _nrt=False)
def cruise(memory, target):
    memory[MEM_PHASE] = PHASE_CRUISE
    memory[MEM_TARGET] = wrap_angle(target)


@njit(cache=True, _nrt=False)
def act(memory, obs, cruise_speed, backoff_speed, turn_tol, out):
    """Write the motion part of ``out`` for the current phase (grip left as is)."""
    theta = obs[OBS_THETA]
    if memory[MEM_PHASE] == PHASE_BACKOFF:
        if memory[MEM_LEFT] > 0:
            memory[MEM_LEFT] -= 1
            out[CMD_MODE] = MODE_VELOCITY
            out[CMD_V] = -backoff_speed
            out[CMD_OMEGA] = 0.0
            return
        start_turn(memory, memory[MEM_AFTER])
    if memory[MEM_PHASE] == PHASE_TURN:
        err = wrap_angle(memory[MEM_TARGET] - theta)
        if abs(err) > turn_tol:
            w_max = obs[OBS_OMEGA_MAX]
            out[CMD_MODE] = MODE_VELOCITY
            out[CMD_V] = 0.0
            out[CMD_OMEGA] = clip(err / obs[OBS_DT], -w_max, w_max)
            return
        memory[MEM_PHASE] = PHASE_CRUISE
    out[CMD_MODE] = MODE_HEADING
    out[CMD_HEADING] = memory[MEM_TARGET]
    out[CMD_SPEED] = cruise_speed


@njit(cache=True, _nrt=False)
def turn_away_target(theta, ir, u_angle, u_sign, lo, hi):
    """Heading after turning away from the obstacles seen in the IR bits ir (5,).

    Left sectors (S1, S2) seen -> turn right, right (S4, S5) -> left, otherwise a
    random side; the angle is uniform in [lo, hi] from draw u_angle.
    """
    left = ir[0] + ir[1]
    right = ir[3] + ir[4]
    if left > right:
        sign = -1.0
    elif right > left:
        sign = 1.0
    else:
        sign = 1.0 if u_sign < 0.5 else -1.0
    return theta + sign * (lo + (hi - lo) * u_angle)


@njit(cache=True, _nrt=False)
def keep_grip(out, grip):
    out[CMD_GRIP] = grip


def steps_of(seconds: float, dt: float) -> int:
    return max(1, int(round(seconds / dt)))


def deg(x: float) -> float:
    return math.radians(x)
