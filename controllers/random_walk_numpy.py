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
        # few, whole-array operations: at a few hundred robots each NumPy call costs
        # about as much as its arithmetic, so the rare branches work on index arrays
        c = _constants(params, float(obs[0, OBS_DT]), float(obs[0, OBS_OMEGA_MAX]))
        theta = obs[:, OBS_THETA]
        phase = memory[:, mo.MEM_PHASE]      # views: writes go to memory
        target = memory[:, mo.MEM_TARGET]
        if np.isnan(np.add.reduce(target)):  # begin (a NaN target): cruise along the heading
            first = np.isnan(target)
            phase[first] = mo.PHASE_CRUISE
            target[first] = wrap_angles(theta[first])
            memory[first, _MEM_NEXT] = step + c.wander_steps
        cruising = phase == mo.PHASE_CRUISE
        # any IR bit set; one matrix-vector product (a reduction along the short, strided
        # axis costs five times as much at 1,000 robots): sums of 0/1 bits are exact
        obstacle = obs[:, OBS_IR:OBS_IR + 5] @ _ONES5 > 0.0
        holding = obs[:, OBS_HOLDING] > 0.0
        put_down = obs[:, OBS_GRIP_EVENT] > 0.0                     # mo.should_put_down
        if obs[0, OBS_GRIP_MODE] == 0.0:   # the gripper mode is the world's, one for all
            put_down |= holding & (obs[:, OBS_PUCK_AHEAD] > 0.0)
        event = cruising & (obstacle | (memory[:, _MEM_NEXT] <= step))  # rule 1 or rule 4
        event |= put_down                                               # rule 3 before them
        drawn = event.nonzero()[0]
        dropping = self._rules(memory, obs, c, seed, step, drawn, put_down[drawn],
                               obstacle[drawn]) if drawn.size else drawn
        # rule 2: ready to scoop while cruising with an empty gripper (rule 3's robots
        # now back off, so they keep; then they drop): True and False are GRIP_PICK, GRIP_KEEP
        out[:, CMD_GRIP] = np.greater(phase == mo.PHASE_CRUISE, holding)
        if dropping.size:
            out[dropping, CMD_GRIP] = GRIP_DROP
        self._act(memory, theta, c, out)

    @staticmethod
    def _rules(memory: np.ndarray, obs: np.ndarray, c: Any, seed: int, step: int,
               drawn: np.ndarray, put_down: np.ndarray, obstacle: np.ndarray) -> np.ndarray:
        """Rules 3, 1 and 4 for the robots ``drawn`` (those that draw random numbers now),
        in random_walk's priority: put down > turn away > wander. Returns the robots
        that put down."""
        u = rng.uniform_array(seed, rw.STREAM, drawn[:, None], step, _DRAWS)
        theta = obs[drawn, OBS_THETA]
        dropping = drawn[put_down]
        if dropping.size:   # rule 3 (and Beckers' release): put down, back off, random turn
            uk = u[put_down]
            side = np.where(uk[:, 1] < 0.5, 1.0, -1.0)
            turn = c.drop_lo + (c.drop_hi - c.drop_lo) * uk[:, 0]
            memory[dropping, mo.MEM_PHASE] = mo.PHASE_BACKOFF
            memory[dropping, mo.MEM_LEFT] = c.backoff_steps
            memory[dropping, mo.MEM_AFTER] = wrap_angles(theta[put_down] + side * turn)
            rest = ~put_down
        else:
            rest = np.ones_like(put_down)
        k = rest & obstacle
        r = drawn[k]
        if r.size:   # rule 1: turn away by a random angle (mo.turn_away_target)
            uk = u[k]
            ir = obs[r, OBS_IR:OBS_IR + 5]
            left = ir[:, 0] + ir[:, 1]
            right = ir[:, 3] + ir[:, 4]
            sign = np.where(uk[:, 3] < 0.5, 1.0, -1.0)
            sign[left > right] = -1.0
            sign[right > left] = 1.0
            memory[r, mo.MEM_PHASE] = mo.PHASE_TURN
            memory[r, mo.MEM_TARGET] = wrap_angles(
                theta[k] + sign * (c.avoid_lo + (c.avoid_hi - c.avoid_lo) * uk[:, 2]))
        k = rest > obstacle
        r = drawn[k]
        if r.size:   # rule 4: a random heading change every few seconds
            w = 2.0 * u[k, 4] - 1.0
            memory[r, mo.MEM_TARGET] = wrap_angles(memory[r, mo.MEM_TARGET] + w * c.wander_max
                                                   * _D2R)
            memory[r, _MEM_NEXT] = step + c.wander_steps
        return dropping

    @staticmethod
    def _act(memory: np.ndarray, theta: np.ndarray, c: Any, out: np.ndarray) -> None:
        """``mo.act`` over all robots: the phase changes first, then every command row
        (heading mode), then the rows that reverse or turn on the spot."""
        phase = memory[:, mo.MEM_PHASE]
        target = memory[:, mo.MEM_TARGET]
        rev = spin = None
        back = (phase == mo.PHASE_BACKOFF).nonzero()[0]
        if back.size:
            left = memory[back, mo.MEM_LEFT]
            going = left > 0.0
            rev = back[going]
            memory[rev, mo.MEM_LEFT] = left[going] - 1.0
            done = back[~going]                      # backed off: turn to the heading chosen
            if done.size:
                phase[done] = mo.PHASE_TURN
                target[done] = memory[done, mo.MEM_AFTER]   # stored wrapped
        turn = (phase == mo.PHASE_TURN).nonzero()[0]
        if turn.size:
            err = wrap_angles(target[turn] - theta[turn])
            turning = np.abs(err) > c.turn_tol
            phase[turn[~turning]] = mo.PHASE_CRUISE  # within tolerance: cruise on
            spin = turn[turning]
        out[:, CMD_MODE] = MODE_HEADING
        out[:, CMD_HEADING] = target
        out[:, CMD_SPEED] = c.cruise_speed
        if rev is not None and rev.size:   # mode, v, omega in one write (CMD_V, CMD_OMEGA
            out[rev[:, None], _VELOCITY_SLOTS] = c.reverse_row   # share the heading's slots)
        if spin is not None and spin.size:
            out[spin[:, None], _MODE_V_SLOTS] = _SPIN_MODE_V
            out[spin, CMD_OMEGA] = np.minimum(np.maximum(err[turning] / c.dt, -c.omega_max),
                                              c.omega_max)


_DRAWS = np.arange(5)[None, :]   # random_walk's draws 0-4 at one step
assert (GRIP_KEEP, GRIP_PICK) == (0.0, 1.0)   # rule 2's grip written as a boolean
_ONES5 = np.ones(5)
_VELOCITY_SLOTS = np.array([CMD_MODE, CMD_V, CMD_OMEGA])
_MODE_V_SLOTS = _VELOCITY_SLOTS[:2]
_SPIN_MODE_V = np.array([MODE_VELOCITY, 0.0])   # turning on the spot: mode, v


class _Constants(NamedTuple):
    dt: float
    wander_steps: int
    backoff_steps: int
    wander_max: float
    drop_lo: float
    drop_hi: float
    avoid_lo: float
    avoid_hi: float
    cruise_speed: float
    backoff_speed: float
    turn_tol: float
    omega_max: float
    reverse_row: np.ndarray   # a backing-off robot's mode, v, omega


_CACHE: dict = {}


def _constants(params: np.ndarray, dt: float, omega_max: float) -> _Constants:
    """The scalars decide_batch needs, computed as random_walk computes them (cached per
    parameter values and world)."""
    key = (params.tobytes(), dt, omega_max)
    c = _CACHE.get(key)
    if c is None:
        p = {name: params[i] for name, i in rw.P.items()}
        c = _Constants(
            dt=dt, wander_steps=max(1, round(p["wander_period_s"] / dt)),
            backoff_steps=max(0, round(p["backoff_s"] / dt)),
            wander_max=p["wander_max_deg"],
            drop_lo=p["drop_turn_min_deg"] * _D2R, drop_hi=p["drop_turn_max_deg"] * _D2R,
            avoid_lo=p["avoid_min_deg"] * _D2R, avoid_hi=p["avoid_max_deg"] * _D2R,
            cruise_speed=p["cruise_speed"], backoff_speed=p["backoff_speed"],
            turn_tol=p["turn_tol_deg"] * _D2R, omega_max=omega_max,
            reverse_row=np.array([MODE_VELOCITY, -p["backoff_speed"], 0.0]))
        if len(_CACHE) > 32:
            _CACHE.clear()
        _CACHE[key] = c
    return c


CONTROLLER = RandomWalkNumpy()
