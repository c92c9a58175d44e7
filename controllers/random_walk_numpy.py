"""random_walk_numpy: random_walk's rules over all robots at once, in NumPy (a batch controller).

The same four rules, parameters, memory layout and random draws (stream 101,
draws 0-4) as ``controllers/random_walk.py``, written as array operations over
the robots instead of a compiled ``decide`` per robot: its runs are identical
to random_walk's, bit for bit (tested through run digests). It is the worked
example of a batch controller (docs/plugins.md) and the benchmark of the batch
path (benchmarks/bench_python.py).

Every robot's rules are independent of the others', so the per-robot branches
become boolean masks; each float expression keeps random_walk's order of
operations (``u * wander_max * D2R`` is ``(u * wander_max) * D2R``), because a
reordered product can differ in the last bit and the runs would then part. The
random draws and the angle wrap are the engine's array helpers
(``rng.uniform_array``, ``kinematics.wrap_angles``): the compiled functions' bits,
one call each.
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple

import numpy as np

from controllers import _motion as mo
from controllers import random_walk as rw
from swarm.controller import (
    CMD_GRIP,
    CMD_HEADING,
    CMD_MODE,
    CMD_OMEGA,
    CMD_SPEED,
    CMD_V,
    GRIP_DROP,
    GRIP_KEEP,
    GRIP_PICK,
    MODE_HEADING,
    MODE_VELOCITY,
    OBS_DT,
    OBS_GRIP_EVENT,
    OBS_GRIP_MODE,
    OBS_HOLDING,
    OBS_IR,
    OBS_OMEGA_MAX,
    OBS_PUCK_AHEAD,
    OBS_THETA,
    BatchController,
)
from swarm.kernels import rng
from swarm.kernels.kinematics import wrap_angles

_D2R = math.pi / 180.0
_MEM_NEXT = rw.MEM_NEXT_WANDER


class RandomWalkNumpy(BatchController):
    name = "random_walk_numpy"
    description = "random_walk's rules over all robots at once in NumPy (a batch controller)"
    Params = rw.Params
    senses = frozenset()   # as random_walk: no concentration sensing

    def validate(self, params: Any) -> None:
        rw.validate(params)

    def init_memory(self, params: Any, n_robots: int) -> np.ndarray:
        return rw.init_memory(params, n_robots)

    def decide_batch(self, obs: np.ndarray, memory: np.ndarray, params: np.ndarray,
                     seed: int, step: int, out: np.ndarray) -> None:
        c = _constants(params, float(obs[0, OBS_DT]), float(obs[0, OBS_OMEGA_MAX]))
        # the transposes' rows are the columns, as views: o[OBS_THETA] is every robot's
        # heading, and a row of a transpose is cheaper to take and index than a column
        o, m, cmd = obs.T, memory.T, out.T
        theta, phase, target = o[OBS_THETA], m[mo.MEM_PHASE], m[mo.MEM_TARGET]
        if math.isnan(target.dot(target)):   # begin (a NaN target): cruise along the heading
            first = np.isnan(target)
            phase[first] = mo.PHASE_CRUISE
            target[first] = wrap_angles(theta[first])
            m[_MEM_NEXT][first] = step + c.wander_steps
        cruising = phase == _CRUISE
        # per robot, the IR bits seen and the left bits minus the right ones (S1, S2 left;
        # S4, S5 right), both in one product (sums of 0/1 bits are exact)
        seen, left_minus_right = _IR_SUMS @ o[OBS_IR:OBS_IR + 5]
        obstacle = seen > _ZERO
        # rule 3's trigger (mo.should_put_down): a grip event, or holding with a puck ahead
        # where the gripper obeys commands (the gripper mode is the world's, one for all);
        # the readings are counts >= 0, so a sum and a product are the "or" and the "and"
        trigger = o[OBS_GRIP_EVENT]
        if obs[0, OBS_GRIP_MODE] == 0.0:
            trigger = trigger + o[OBS_HOLDING] * o[OBS_PUCK_AHEAD]
        put_down = trigger > _ZERO
        # random_walk's priority: put down (any phase) > turn away > wander (cruising);
        # each rule's robots as indices, with the draws it takes (a > b is a and not b)
        free = cruising > put_down                      # cruising, not putting down
        on = free > obstacle                            # cruising after rules 3 and 1
        dropping = put_down.nonzero()[0]
        if dropping.size:   # rule 3 (and Beckers' release): put down, back off, random turn
            u = rng.uniform_array(seed, rw.STREAM, dropping[:, None], step, _DROP_DRAWS).T
            side = np.where(u[1] < _HALF, 1.0, -1.0)
            turn = c.drop_lo + c.drop_span * u[0]
            phase[dropping] = mo.PHASE_BACKOFF
            m[mo.MEM_LEFT][dropping] = c.backoff_steps
            m[mo.MEM_AFTER][dropping] = wrap_angles(theta[dropping] + side * turn)
        r = (obstacle & free).nonzero()[0]
        if r.size:   # rule 1: turn away by a random angle (mo.turn_away_target)
            u = rng.uniform_array(seed, rw.STREAM, r[:, None], step, _AVOID_DRAWS).T
            # away from the side with more bits set, else to a random side: left - right
            # is an integer, so half a unit towards the random side decides only the ties
            sign = np.sign((u[1] < _HALF) - (left_minus_right[r] + _HALF))
            phase[r] = mo.PHASE_TURN
            target[r] = wrap_angles(theta[r] + sign * (c.avoid_lo + c.avoid_span * u[0]))
        r = ((m[_MEM_NEXT] <= step) & on).nonzero()[0]
        if r.size:   # rule 4: a random heading change every few seconds
            w = _TWO * rng.uniform_array(seed, rw.STREAM, r, step, _WANDER_DRAW) - _ONE
            target[r] = wrap_angles(target[r] + w * c.wander_max * _D2R_ARRAY)
            m[_MEM_NEXT][r] = step + c.wander_steps
        # rule 2: ready to scoop while cruising with an empty gripper (rule 3's robots now
        # back off, so they keep; then they drop): "on and 1 > holding" for a count, and
        # True and False are GRIP_PICK, GRIP_KEEP
        grip = cmd[CMD_GRIP]
        grip[:] = on > o[OBS_HOLDING]
        if dropping.size:
            grip[dropping] = GRIP_DROP
        self._act(m, theta, c, cmd)

    @staticmethod
    def _act(m: np.ndarray, theta: np.ndarray, c: Any, cmd: np.ndarray) -> None:
        """``mo.act`` over all robots (``m`` and ``cmd`` transposed): whole-array steps,
        each robot's phase deciding which values it takes."""
        phase, left, target = m[mo.MEM_PHASE], m[mo.MEM_LEFT], m[mo.MEM_TARGET]
        backing = phase == _BACKOFF
        reversing = backing & (left > _ZERO)
        rev = reversing.nonzero()[0]
        left -= reversing                              # one step less (True is 1.0)
        done = (backing ^ reversing).nonzero()[0]     # backed off: turn to the heading chosen
        if done.size:
            phase[done] = mo.PHASE_TURN
            target[done] = m[mo.MEM_AFTER][done]       # stored wrapped
        err = wrap_angles(target - theta)
        turning = phase == _TURN
        spinning = turning & (np.abs(err) > c.turn_tol)
        np.copyto(phase, mo.PHASE_CRUISE, where=turning ^ spinning)  # within tolerance
        spin = spinning.nonzero()[0]
        # heading mode (target, cruise speed) but for the reversing and spinning robots:
        # velocity mode (v, omega) in the same two slots
        mode, heading_or_v, speed_or_omega = cmd[CMD_MODE], cmd[CMD_HEADING], cmd[CMD_SPEED]
        mode.fill(MODE_HEADING)
        heading_or_v[:] = target
        speed_or_omega.fill(c.cruise_speed)
        if rev.size:
            mode[rev] = MODE_VELOCITY
            heading_or_v[rev] = c.reverse_v
            speed_or_omega[rev] = 0.0
        if spin.size:
            mode[spin] = MODE_VELOCITY
            heading_or_v[spin] = 0.0
            speed_or_omega[spin] = np.minimum(np.maximum(err[spin] / c.dt, c.omega_min),
                                              c.omega_max)


# random_walk's draws at one step: 0-1 rule 3's, 2-3 rule 1's, 4 rule 4's
_DROP_DRAWS, _AVOID_DRAWS, _WANDER_DRAW = np.array([[0, 1]]), np.array([[2, 3]]), np.array(4)
assert (GRIP_KEEP, GRIP_PICK) == (0.0, 1.0)   # rule 2's grip written as a boolean
assert (CMD_V, CMD_OMEGA) == (CMD_HEADING, CMD_SPEED) == (1, 2)
_IR_SUMS = np.array([[1.0, 1.0, 1.0, 1.0, 1.0],     # bits seen
                     [1.0, 1.0, 0.0, -1.0, -1.0]])  # S1, S2 left; S4, S5 right
# constants as 0-d arrays: NumPy converts a Python float operand on every call
_ZERO, _HALF, _ONE, _TWO, _D2R_ARRAY, _CRUISE, _BACKOFF, _TURN = (np.array(x) for x in (
    0.0, 0.5, 1.0, 2.0, _D2R, mo.PHASE_CRUISE, mo.PHASE_BACKOFF, mo.PHASE_TURN))


class _Constants(NamedTuple):
    """The scalars of decide_batch: step counts as ints, the rest as 0-d float64 arrays
    (the same values; NumPy converts a Python float operand on every call, ~0.3 us)."""

    wander_steps: int
    backoff_steps: int
    dt: np.ndarray
    wander_max: np.ndarray
    drop_lo: np.ndarray
    drop_span: np.ndarray      # drop_hi - drop_lo, as random_walk computes it
    avoid_lo: np.ndarray
    avoid_span: np.ndarray
    cruise_speed: np.ndarray
    reverse_v: np.ndarray      # -backoff_speed
    turn_tol: np.ndarray
    omega_max: np.ndarray
    omega_min: np.ndarray      # -omega_max


_CACHE: dict = {}


def _constants(params: np.ndarray, dt: float, omega_max: float) -> _Constants:
    """The scalars decide_batch needs, computed as random_walk computes them (cached per
    parameter values and world)."""
    key = (params.tobytes(), dt, omega_max)
    c = _CACHE.get(key)
    if c is None:
        p = {name: float(params[i]) for name, i in rw.P.items()}
        drop_lo, drop_hi = p["drop_turn_min_deg"] * _D2R, p["drop_turn_max_deg"] * _D2R
        avoid_lo, avoid_hi = p["avoid_min_deg"] * _D2R, p["avoid_max_deg"] * _D2R
        c = _Constants(
            wander_steps=max(1, round(p["wander_period_s"] / dt)),
            backoff_steps=max(0, round(p["backoff_s"] / dt)),
            **{name: np.array(x) for name, x in (
                ("dt", dt), ("wander_max", p["wander_max_deg"]),
                ("drop_lo", drop_lo), ("drop_span", drop_hi - drop_lo),
                ("avoid_lo", avoid_lo), ("avoid_span", avoid_hi - avoid_lo),
                ("cruise_speed", p["cruise_speed"]), ("reverse_v", -p["backoff_speed"]),
                ("turn_tol", p["turn_tol_deg"] * _D2R), ("omega_max", omega_max),
                ("omega_min", -omega_max))})
        if len(_CACHE) > 32:
            _CACHE.clear()
        _CACHE[key] = c
    return c


CONTROLLER = RandomWalkNumpy()
