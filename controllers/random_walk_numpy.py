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
reordered product can differ in the last bit and the runs would then part.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from controllers import _motion as mo
from controllers import random_walk as rw
from controllers.api import (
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
)
from swarm.batch import BatchController
from swarm.kernels import rng

_PI = math.pi
_TWO_PI = 2.0 * math.pi
_D2R = math.pi / 180.0
_MEM_NEXT = rw.MEM_NEXT_WANDER


def wrap_angle(a: np.ndarray) -> np.ndarray:
    """``swarm.kernels.kinematics.wrap_angle`` element-wise: angles to (-pi, pi]."""
    inside = (a > -_PI) & (a <= _PI)
    if np.count_nonzero(inside) == inside.size:
        return a
    b = a - _TWO_PI * np.floor((a + _PI) / _TWO_PI)
    b = np.where(b <= -_PI, _PI, b)
    return np.where(inside, a, b)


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
        p = rw.P
        theta = obs[:, OBS_THETA]
        dt = float(obs[0, OBS_DT])
        wander_steps = max(1, round(params[p["wander_period_s"]] / dt))
        phase = memory[:, mo.MEM_PHASE]      # views: writes go to memory
        target = memory[:, mo.MEM_TARGET]
        # begin: a robot's first step cruises along its heading
        first = np.isnan(target)
        if np.count_nonzero(first):
            phase[first] = mo.PHASE_CRUISE
            target[first] = wrap_angle(theta[first])
            memory[first, _MEM_NEXT] = step + wander_steps
        ir = obs[:, OBS_IR:OBS_IR + 5]
        obstacle = np.add.reduce(ir, axis=1) > 0.0   # bits: exact in any order
        holding = obs[:, OBS_HOLDING]
        put_down = (obs[:, OBS_GRIP_EVENT] > 0.0) | (
            (obs[:, OBS_GRIP_MODE] == 0.0) & (holding > 0.0) & (obs[:, OBS_PUCK_AHEAD] > 0.0))
        cruising = phase == mo.PHASE_CRUISE
        avoid = ~put_down & obstacle & cruising
        wander = ~put_down & ~avoid & cruising & (step >= memory[:, _MEM_NEXT])
        grip = np.where(put_down, GRIP_DROP, GRIP_KEEP)
        drawn = (put_down | avoid | wander).nonzero()[0]
        if drawn.size:
            u = rng.uniform_array(seed, rw.STREAM, drawn[:, None], step, np.arange(5)[None, :])
            pd, av, wa = put_down[drawn], avoid[drawn], wander[drawn]
            self._put_down(memory, theta, dt, params, drawn[pd], u[pd])
            self._avoid(memory, theta, ir, params, drawn[av], u[av])
            r = drawn[wa]
            if r.size:   # rule 4: a random heading change every few seconds
                w = 2.0 * u[wa, 4] - 1.0
                phase[r] = mo.PHASE_CRUISE
                target[r] = wrap_angle(target[r] + w * params[p["wander_max_deg"]] * _D2R)
                memory[r, _MEM_NEXT] = step + wander_steps
        pick = (grip == GRIP_KEEP) & (holding == 0.0) & (phase == mo.PHASE_CRUISE)
        grip[pick] = GRIP_PICK   # rule 2 (not while backing away from a puck just put down)
        self._act(memory, obs, params, out)
        out[:, CMD_GRIP] = grip

    @staticmethod
    def _put_down(memory: np.ndarray, theta: np.ndarray, dt: float, params: np.ndarray,
                  r: np.ndarray, u: np.ndarray) -> None:
        """Rule 3 (and Beckers' release): put down, back off, turn by a random angle."""
        if not r.size:
            return
        p = rw.P
        lo = params[p["drop_turn_min_deg"]] * _D2R
        hi = params[p["drop_turn_max_deg"]] * _D2R
        side = np.where(u[:, 1] < 0.5, 1.0, -1.0)
        turn = lo + (hi - lo) * u[:, 0]
        memory[r, mo.MEM_PHASE] = mo.PHASE_BACKOFF
        memory[r, mo.MEM_LEFT] = max(0, round(params[p["backoff_s"]] / dt))
        memory[r, mo.MEM_AFTER] = wrap_angle(theta[r] + side * turn)

    @staticmethod
    def _avoid(memory: np.ndarray, theta: np.ndarray, ir: np.ndarray, params: np.ndarray,
               r: np.ndarray, u: np.ndarray) -> None:
        """Rule 1: turn away from the obstacle by a random angle (``mo.turn_away_target``)."""
        if not r.size:
            return
        p = rw.P
        lo = params[p["avoid_min_deg"]] * _D2R
        hi = params[p["avoid_max_deg"]] * _D2R
        left = ir[r, 0] + ir[r, 1]
        right = ir[r, 3] + ir[r, 4]
        sign = np.where(left > right, -1.0,
                        np.where(right > left, 1.0, np.where(u[:, 3] < 0.5, 1.0, -1.0)))
        memory[r, mo.MEM_PHASE] = mo.PHASE_TURN
        memory[r, mo.MEM_TARGET] = wrap_angle(theta[r] + sign * (lo + (hi - lo) * u[:, 2]))

    @staticmethod
    def _act(memory: np.ndarray, obs: np.ndarray, params: np.ndarray, out: np.ndarray) -> None:
        """``mo.act`` over all robots: the motion part of every command row."""
        p = rw.P
        phase = memory[:, mo.MEM_PHASE]
        target = memory[:, mo.MEM_TARGET]
        theta = obs[:, OBS_THETA]
        backing = phase == mo.PHASE_BACKOFF
        reversing = np.zeros_like(backing)
        if np.count_nonzero(backing):
            left = memory[:, mo.MEM_LEFT]
            reversing = backing & (left > 0)
            left[reversing] -= 1.0
            done = backing & ~reversing            # backed off: turn to the heading chosen
            phase[done] = mo.PHASE_TURN
            target[done] = wrap_angle(memory[done, mo.MEM_AFTER])
        turning = np.zeros_like(backing)
        turn = phase == mo.PHASE_TURN
        if np.count_nonzero(turn):
            err = wrap_angle(target - theta)
            turning = turn & (np.abs(err) > params[p["turn_tol_deg"]] * _D2R)
            phase[turn & ~turning] = mo.PHASE_CRUISE
        velocity = reversing | turning
        out[:, CMD_MODE] = np.where(velocity, MODE_VELOCITY, MODE_HEADING)
        out[:, CMD_HEADING] = target                     # CMD_V shares this slot
        out[:, CMD_SPEED] = params[p["cruise_speed"]]   # CMD_OMEGA shares this slot
        if np.count_nonzero(reversing):
            out[reversing, CMD_V] = -params[p["backoff_speed"]]
            out[reversing, CMD_OMEGA] = 0.0
        if np.count_nonzero(turning):
            w_max = obs[turning, OBS_OMEGA_MAX]
            rate = err[turning] / obs[turning, OBS_DT]
            out[turning, CMD_V] = 0.0
            out[turning, CMD_OMEGA] = np.minimum(np.maximum(rate, -w_max), w_max)


CONTROLLER = RandomWalkNumpy()
