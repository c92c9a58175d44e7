"""concentration: random_walk's rules plus steering by the detectors (docs/models.md §2).

Rules, highest priority first [seed: Tsankova et al. 2005, as quoted in the
chapter; docs/models.md §2]:

1. an obstacle in a sector -> turn away by a random angle (as random_walk);
2. empty gripper and a puck in it -> scoop (``GRIP_PICK`` whenever empty; the
   world scoops only a puck that fits the U);
3. holding and a puck ahead -> put it down, back off, turn by a random angle;
4. otherwise steer by the detectors: holding -> head for the sector of maximum
   C_i (drop where pucks are dense), empty -> head for the sector of minimum
   non-zero C_i (pick up where they are sparse). The commanded heading is the
   chosen sector's centre, fixed as a world heading when chosen and kept for
   ``steer_period_s`` before the detectors are read again (re-reading every
   step makes the robot chase the sector boundaries round in circles: turning
   toward the sparsest sector brings a sparser one in at the edge). Equal
   readings go to the sector closest to straight ahead (S3, S2, S4, S1, S5).
   With ``steer_to_pucks`` = 1 the goal is instead the centroid of the chosen
   sector's pucks (``OBS_CONC_BEARING``, ``OBS_CONC_DISTANCE``), a world point
   the heading re-aims at every step until within ``goal_reach_m`` of it.
5. no puck in any sector (all C_i = 0) -> random_walk's rule 4 (straight, a
   random heading change every ``wander_period_s``).

Memory: the shared motion phase machine (``controllers._motion``), the step
of the next random heading change and of the next reading of the detectors,
and the goal point of ``steer_to_pucks``.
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
    OBS_CONC,
    OBS_CONC_BEARING,
    OBS_CONC_DISTANCE,
    OBS_DT,
    OBS_HOLDING,
    OBS_IR,
    OBS_THETA,
    OBS_X,
    OBS_Y,
    SENSE_CONCENTRATION,
    Controller,
    field_index,
)
from swarm.kernels import rng

STREAM = rng.STREAM_CONTROLLER + 2


class Params(NamedTuple):
    cruise_speed: float = 0.1          # m/s, reference speed when going straight [default]
    wander_period_s: float = 5.0       # s between random heading changes, no puck seen [default]
    wander_max_deg: float = 45.0       # deg, max random heading change [default]
    avoid_min_deg: float = 60.0        # deg, turn-away angle range from an obstacle [default]
    avoid_max_deg: float = 150.0       # deg [default]
    backoff_s: float = 1.0             # s of reversing after a drop [default]
    backoff_speed: float = 0.05        # m/s [default]
    drop_turn_min_deg: float = 90.0    # deg, random turn after backing off [default]
    drop_turn_max_deg: float = 180.0   # deg [default]
    turn_tol_deg: float = 1.0          # deg, an on-the-spot turn ends within this [default]
    steer_period_s: float = 3.0        # s a chosen sector heading is kept [default]
    steer_to_pucks: float = 0.0        # 1: head for the chosen sector's pucks; 0: its centre
    #                                    [default]
    goal_reach_m: float = 0.05         # m from the pucks' centroid at which the robot stops
    #                                    re-aiming at it and keeps its heading [default]


_CRUISE = field_index(Params, "cruise_speed")
_WANDER_PERIOD = field_index(Params, "wander_period_s")
_WANDER_MAX = field_index(Params, "wander_max_deg")
_AVOID_MIN = field_index(Params, "avoid_min_deg")
_AVOID_MAX = field_index(Params, "avoid_max_deg")
_BACKOFF_S = field_index(Params, "backoff_s")
_BACKOFF_SPEED = field_index(Params, "backoff_speed")
_DROP_MIN = field_index(Params, "drop_turn_min_deg")
_DROP_MAX = field_index(Params, "drop_turn_max_deg")
_TURN_TOL = field_index(Params, "turn_tol_deg")
_STEER_PERIOD = field_index(Params, "steer_period_s")
_TO_PUCKS = field_index(Params, "steer_to_pucks")
_REACH = field_index(Params, "goal_reach_m")

MEM_NEXT_WANDER = mo.MOTION_MEMORY     # step of the next random heading change
MEM_NEXT_STEER = mo.MOTION_MEMORY + 1  # step from which the detectors are read again
MEM_GOAL_X = mo.MOTION_MEMORY + 2      # world point of the pucks steered to (steer_to_pucks)
MEM_GOAL_Y = mo.MOTION_MEMORY + 3
MEM_HAS_GOAL = mo.MOTION_MEMORY + 4    # 1 while the cruise heading re-aims at that point
N_MEMORY = mo.MOTION_MEMORY + 5
_D2R = math.pi / 180.0
_SECTOR_STEP = mo.SECTOR_STEP


def validate(p: Params) -> None:
    mo.validate_rule_params("concentration", p)
    if not p.goal_reach_m >= 0:
        raise ValueError(f"concentration.goal_reach_m = {p.goal_reach_m!r}: must be >= 0 m")
    if not p.steer_period_s > 0:
        raise ValueError(f"concentration.steer_period_s = {p.steer_period_s!r}: must be > 0 s")
    if p.steer_to_pucks not in (0.0, 1.0):
        raise ValueError(f"concentration.steer_to_pucks = {p.steer_to_pucks!r}: must be 0 (the "
                         "chosen sector's centre) or 1 (the bearing of its pucks)")


def init_memory(params: Params, n_robots: int) -> np.ndarray:
    return mo.init_rule_memory(n_robots, N_MEMORY)


@njit(DECIDE_SIG, cache=True, _nrt=False)
def decide(obs, memory, params, seed, robot, step, out):
    theta = obs[OBS_THETA]
    dt = obs[OBS_DT]
    mo.begin(memory, theta, step, max(1, round(params[_WANDER_PERIOD] / dt)), MEM_NEXT_WANDER)
    ir = obs[OBS_IR:OBS_IR + 5]
    obstacle = ir[0] + ir[1] + ir[2] + ir[3] + ir[4] > 0.0
    holding = obs[OBS_HOLDING] > 0.0
    grip = GRIP_KEEP
    if mo.should_put_down(obs):
        # rule 3 (and Beckers' release): put down, back off, random turn
        grip = GRIP_DROP
        memory[MEM_NEXT_STEER] = 0.0  # read the detectors again after the turn
        memory[MEM_HAS_GOAL] = 0.0
        mo.drop_back_off(memory, theta, dt, rng.uniform(seed, STREAM, robot, step, 0),
                         rng.uniform(seed, STREAM, robot, step, 1), params[_BACKOFF_S],
                         params[_DROP_MIN] * _D2R, params[_DROP_MAX] * _D2R)
    elif obstacle and memory[mo.MEM_PHASE] == mo.PHASE_CRUISE:
        # rule 1: turn away by a random angle
        target = mo.turn_away_target(theta, ir, rng.uniform(seed, STREAM, robot, step, 2),
                                     rng.uniform(seed, STREAM, robot, step, 3),
                                     params[_AVOID_MIN] * _D2R, params[_AVOID_MAX] * _D2R)
        mo.start_turn(memory, target)
        memory[MEM_HAS_GOAL] = 0.0
    elif memory[mo.MEM_PHASE] == mo.PHASE_CRUISE and step >= memory[MEM_NEXT_STEER]:
        if holding:
            s = mo.sector_of_max(obs, OBS_CONC)
        else:
            s = mo.sector_of_min_nonzero(obs, OBS_CONC)
        memory[MEM_HAS_GOAL] = 0.0
        if s >= 0:
            # rule 4: head for the chosen sector: its centre, or its pucks' centroid (a point
            # the heading re-aims at every step, below)
            if params[_TO_PUCKS] != 0.0:
                b = obs[OBS_CONC_BEARING + s]
                gx, gy = mo.goal_point(obs[OBS_X], obs[OBS_Y], theta, b,
                                       obs[OBS_CONC_DISTANCE + s])
                memory[MEM_GOAL_X] = gx
                memory[MEM_GOAL_Y] = gy
                memory[MEM_HAS_GOAL] = 1.0
            else:
                b = mo.sector_centre(s, _SECTOR_STEP)
            mo.cruise(memory, theta + b)
            memory[MEM_NEXT_STEER] = step + max(1, round(params[_STEER_PERIOD] / dt))
            memory[MEM_NEXT_WANDER] = step + max(1, round(params[_WANDER_PERIOD] / dt))
        elif step >= memory[MEM_NEXT_WANDER]:
            # rule 5: nothing seen, random heading change every few seconds
            u = 2.0 * rng.uniform(seed, STREAM, robot, step, 4) - 1.0
            mo.cruise(memory, memory[mo.MEM_TARGET] + u * params[_WANDER_MAX] * _D2R)
            memory[MEM_NEXT_WANDER] = step + max(1, round(params[_WANDER_PERIOD] / dt))
    elif memory[mo.MEM_PHASE] == mo.PHASE_CRUISE and memory[MEM_HAS_GOAL] != 0.0:
        mo.cruise(memory, mo.pursue(memory[MEM_GOAL_X], memory[MEM_GOAL_Y], obs[OBS_X],
                                    obs[OBS_Y], params[_REACH], memory[mo.MEM_TARGET]))
    if grip == GRIP_KEEP and not holding and memory[mo.MEM_PHASE] == mo.PHASE_CRUISE:
        grip = GRIP_PICK  # rule 2 (not while backing away from a puck just put down)
    mo.act(memory, obs, params[_CRUISE], params[_BACKOFF_SPEED], params[_TURN_TOL] * _D2R, out)
    mo.keep_grip(out, grip)
    # the detectors are read again once MEM_NEXT_STEER is reached (at once after a drop), by
    # a cruising robot only: one still backing off or turning reads nothing at the next step
    cruising = memory[mo.MEM_PHASE] == mo.PHASE_CRUISE
    mo.request_concentration(out, step, memory[MEM_NEXT_STEER] if cruising else math.inf)


CONTROLLER = Controller(
    name="concentration",
    description="random_walk's rules plus steering to min/max puck concentration "
                "(docs/models.md §2)",
    Params=Params,
    init_memory=init_memory,
    decide=decide,
    validate=validate,
    senses=frozenset({SENSE_CONCENTRATION}),   # reads no cluster ahead
)
