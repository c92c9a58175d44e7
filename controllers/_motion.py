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

import numpy as np
from numba import njit

from swarm.controller import (
    CMD_GRIP,
    CMD_HEADING,
    CMD_MODE,
    CMD_OMEGA,
    CMD_SENSE,
    CMD_SPEED,
    CMD_V,
    MODE_HEADING,
    MODE_VELOCITY,
    OBS_DT,
    OBS_GRIP_EVENT,
    OBS_GRIP_MODE,
    OBS_HOLDING,
    OBS_OMEGA_MAX,
    OBS_PUCK_AHEAD,
    OBS_THETA,
    SECTOR_CENTRES,
    SENSE_BIT_CONCENTRATION,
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

#: Angle between neighbouring sector centres (rad), 36 deg (docs/models.md §0); a layout constant.
SECTOR_STEP = SECTOR_CENTRES[1] - SECTOR_CENTRES[2]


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


@njit(cache=True, _nrt=False)
def any_obstacle(obs_ir0, obs_ir1, obs_ir2, obs_ir3, obs_ir4):
    return obs_ir0 + obs_ir1 + obs_ir2 + obs_ir3 + obs_ir4 > 0.0


def init_rule_memory(n_robots: int, n_memory: int) -> np.ndarray:
    """Memory rows of a rule-based controller; a NaN target makes the first step adopt
    the robot's heading (``begin``)."""
    m = np.zeros((n_robots, n_memory))
    m[:, MEM_TARGET] = np.nan
    return m


@njit(cache=True, _nrt=False)
def begin(memory, theta, step, wander_steps, mem_next_wander):
    """On a robot's first step: cruise along its heading, schedule the first wander."""
    if math.isnan(memory[MEM_TARGET]):
        cruise(memory, theta)
        memory[mem_next_wander] = step + wander_steps


@njit(cache=True, _nrt=False)
def request_concentration(out, step, next_read):
    """Ask for the concentration detectors at the next step only if it reads them: a
    controller that reads them from step ``next_read`` on (``out[CMD_SENSE]``; the other
    senses' bits are left as they are)."""
    mask = int(out[CMD_SENSE]) & ~SENSE_BIT_CONCENTRATION
    if step + 1 >= next_read:
        mask |= SENSE_BIT_CONCENTRATION
    out[CMD_SENSE] = mask


@njit(cache=True, _nrt=False)
def should_put_down(obs):
    """Rule 3's trigger: holding with a puck ahead (Tsankova's gripper), or the scoop
    has just left its pucks by itself (Beckers mode, where grip commands are ignored
    and a puck ahead is what the scoop should collect, not a reason to back off)."""
    if obs[OBS_GRIP_EVENT] > 0.0:
        return True
    return obs[OBS_GRIP_MODE] == 0.0 and obs[OBS_HOLDING] > 0.0 and obs[OBS_PUCK_AHEAD] > 0.0


@njit(cache=True, _nrt=False)
def drop_back_off(memory, theta, dt, u_angle, u_sign, backoff_s, turn_min, turn_max):
    """Rule 'put down, back off, turn by a random angle' (docs/models.md §1), shared by
    every controller: reverse for ``backoff_s`` then turn by an angle uniform in
    [turn_min, turn_max] rad to a random side (draws u_angle, u_sign)."""
    s = 1.0 if u_sign < 0.5 else -1.0
    turn = turn_min + (turn_max - turn_min) * u_angle
    start_backoff(memory, max(0, round(backoff_s / dt)), theta + s * turn)


@njit(cache=True, _nrt=False)
def sector_by_preference(k):
    """The k-th sector in the tie-break order S3, S2, S4, S1, S5 (0-based indices):
    among equal readings the one closest to straight ahead wins, left before right."""
    if k == 0:
        return 2
    if k == 1:
        return 1
    if k == 2:
        return 3
    if k == 3:
        return 0
    return 4


@njit(cache=True, _nrt=False)
def sector_of_max(obs, first):
    """Sector (0..4) of the largest of obs[first:first + 5]; -1 when all are zero.
    Ties go to the sector closest to straight ahead (``sector_by_preference``)."""
    best = -1
    best_v = 0.0
    for k in range(5):
        s = sector_by_preference(k)
        v = obs[first + s]
        if v > best_v:
            best = s
            best_v = v
    return best


@njit(cache=True, _nrt=False)
def sector_of_min_nonzero(obs, first):
    """Sector (0..4) of the smallest non-zero of obs[first:first + 5]; -1 when all
    are zero. Ties as in ``sector_of_max``."""
    best = -1
    best_v = math.inf
    for k in range(5):
        s = sector_by_preference(k)
        v = obs[first + s]
        if v > 0.0 and v < best_v:
            best = s
            best_v = v
    return best


@njit(cache=True, _nrt=False)
def sector_centre(s, sector_step):
    """Centre bearing (rad, relative to the heading) of sector s (0 = S1, leftmost):
    +2, +1, 0, -1, -2 sector steps (docs/models.md §0: 36 deg)."""
    return (2 - s) * sector_step


@njit(cache=True, _nrt=False)
def sector_of_bearing(bearing, sector_step):
    """Sector (0..4) whose centre is closest to a relative bearing (rad); bearings
    beyond the outer sectors map to S1 (left) or S5 (right)."""
    k = round(bearing / sector_step)
    if k > 2:
        k = 2
    if k < -2:
        k = -2
    return int(2 - k)


@njit(cache=True, _nrt=False)
def goal_point(x, y, theta, bearing, distance):
    """World point (m) at ``distance`` and ``bearing`` (relative to the heading theta) from
    (x, y): where a sector's pucks' centroid lies (``OBS_CONC_BEARING``, ``OBS_CONC_DISTANCE``)."""
    a = theta + bearing
    return x + distance * math.cos(a), y + distance * math.sin(a)


@njit(cache=True, _nrt=False)
def pursue(gx, gy, x, y, reach, heading):
    """World heading from (x, y) toward the goal point (gx, gy); within ``reach`` m of it,
    ``heading`` is kept (passing over the point must not turn the robot round)."""
    dx = gx - x
    dy = gy - y
    if dx * dx + dy * dy > reach * reach:
        return math.atan2(dy, dx)
    return heading


def validate_rule_params(controller: str, p) -> None:  # noqa: ANN001
    """Range checks of the rule parameters random_walk and concentration share."""
    checks = [
        ("cruise_speed", p.cruise_speed > 0, "> 0 (m/s; at most the robot's v_max)"),
        ("wander_period_s", p.wander_period_s > 0, "> 0 s"),
        ("wander_max_deg", 0 <= p.wander_max_deg <= 180, "in [0, 180] deg"),
        ("avoid_min_deg", 0 <= p.avoid_min_deg <= p.avoid_max_deg <= 180,
         "0 <= avoid_min_deg <= avoid_max_deg <= 180 deg"),
        ("backoff_s", p.backoff_s >= 0, ">= 0 s"),
        ("backoff_speed", p.backoff_speed >= 0, ">= 0 m/s (at most v_max)"),
        ("drop_turn_min_deg", 0 <= p.drop_turn_min_deg <= p.drop_turn_max_deg <= 180,
         "0 <= drop_turn_min_deg <= drop_turn_max_deg <= 180 deg"),
        ("turn_tol_deg", 0 < p.turn_tol_deg <= 45, "in (0, 45] deg"),
    ]
    for name, ok, rng_text in checks:
        if not ok:
            raise ValueError(f"{controller}.{name} = {getattr(p, name)!r}: must be {rng_text}")
