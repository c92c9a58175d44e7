"""Batch Python controllers: one Python call per step for all robots, compiled stages around it.

A batch controller's ``decide_batch(obs, memory, params, seed, step, out)`` reads
every robot's observation row ``obs (n, OBS_SIZE)`` and writes every command row
``out (n, CMD_SIZE)`` in place, with NumPy or any array library, once per control
period (``step`` counts control periods). The rest stays compiled and runs in two
calls per control period of one step (one more call per further step)::

    prepare_step(step)    robot grid; sense_all; cmd rows pre-filled (NaN, senses)
    decide_batch(...)     Python: memory and cmd of every robot
    finish_step(step)     check_all (first faulting robot and its code); track_all,
                          move_all, grip_all; prepare_step(step + 1) when it opens
                          the next control period

Both calls go through the compiled overload's entry point, bound once per world
(``BatchStepper``): the dispatcher's type resolution of the world's structs costs
tens of microseconds per call, the entry point a few. The stages and their order
are those of ``swarm.step``, so a batch controller and a compiled one that make
the same decisions give identical runs (``random_walk_numpy``, tested).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numba import njit, types

from swarm.controller import (
    OPTIONAL_SENSES,
    BatchController,
    is_batch,
)
from swarm.kernels.grip import grip_all
from swarm.kernels.sense import sense_all
from swarm.step import (
    FAULT_RAISED,
    STATUS_FAULT,
    STATUS_OK,
    build_robot_grid,
    check_command,
    entry_point,
    move_all,
    prefill_command,
    track_all,
)

# ---- the compiled stages -------------------------------------------------------------

@njit(cache=True, _nrt=False)
def check_all(cmd, v_max, omega_max):
    """(robot, fault code) of the first robot in index order whose command row is
    invalid (``check_command``), or (-1, 0) when every row is valid."""
    for i in range(cmd.shape[0]):
        f = check_command(cmd[i], v_max, omega_max)
        if f != 0:
            return i, f
    return -1, 0


@njit(cache=True, _nrt=False)
def prepare_step(step, wp, robots, pucks, obst, pgrid, rgrid, scratch, mask_ones):
    """The 'sense' stage of ``step`` for every robot, then every command row pre-filled
    as ``swarm.step`` does before each ``decide``: NaN, and the declared senses."""
    cmd = scratch.cmd
    build_robot_grid(robots, rgrid, mask_ones)
    sense_all(step, wp, scratch.sector_geom, scratch.sector_edges, scratch.sector_lookup,
              robots, pucks, obst, pgrid, rgrid, scratch.obs, scratch.ws, scratch.near,
              scratch.conc_dirs, scratch.conc_spans, scratch.conc_sums, cmd)
    for i in range(cmd.shape[0]):
        prefill_command(cmd[i], wp.sense_mask)


@njit(cache=True, _nrt=False)
def finish_step(step, sense_next, wp, robots, pucks, obst, pgrid, rgrid, scratch, mask_ones):
    """Step ``step``: at the first step of a control period, check the commands and
    track them; then move and grip. 1 when the step was taken, 0 on a fault
    (``status`` names robot, code and step). With ``sense_next``, when the next step
    opens a control period and nothing stops the run (a fault, a reached goal, a full
    puck-grid cell), its sense stage follows in the same call."""
    status = scratch.status
    cmd = scratch.cmd
    per = int(wp.control_steps)
    tick = step % per == 0
    if tick:
        robot, fault = check_all(cmd, wp.v_max, wp.omega_max)
        if fault != 0:
            status[0] = STATUS_FAULT
            status[1] = robot
            status[2] = fault
            status[3] = step
            return 0
        track_all(wp, robots, cmd)
    else:
        build_robot_grid(robots, rgrid, mask_ones)   # prepare_step built it at the tick
    move_all(wp, robots, obst, rgrid, scratch.cand, scratch.events, status, tick)
    grip_all(wp, robots, pucks, obst, pgrid, cmd, scratch.events, scratch.near,
             scratch.settle, tick)
    if sense_next and (step + 1) % per == 0 and status[0] == STATUS_OK and \
            pgrid.shape[2] == 0:
        prepare_step(step + 1, wp, robots, pucks, obst, pgrid, rgrid, scratch, mask_ones)
    return 1


class BatchStepper:
    """The compiled stages of one world, bound to its arrays: ``prepare(step)`` and
    ``finish(step, sense_next)`` cost one entry-point call each."""

    def __init__(self, world: Any) -> None:
        self.world = world
        self._bound_grid = None
        self._bind()

    def _bind(self) -> None:
        w = self.world
        self._tail = (w.wp, w.robots, w.pucks, w.obst, w.pgrid, w.rgrid, w.scratch, w.mask_ones)
        self._prepare = entry_point(prepare_step, (0, *self._tail))
        self._finish = entry_point(finish_step, (0, True, *self._tail))
        self._bound_grid = w.pgrid

    def _current(self) -> tuple:
        if self.world.pgrid is not self._bound_grid:   # grown: new arrays, same types
            self._tail = (self._tail[0], self._tail[1], self._tail[2], self._tail[3],
                          self.world.pgrid, *self._tail[5:])
            self._bound_grid = self.world.pgrid
        return self._tail

    def prepare(self, step: int) -> None:
        self._prepare(step, *self._current())

    def finish(self, step: int, sense_next: bool) -> int:
        return self._finish(step, sense_next, *self._current())


def batch_advance(ctrl: Any, stepper: BatchStepper, step0: int, n_steps: int, memory: np.ndarray,
                  cparams: np.ndarray) -> tuple[int, BaseException | None]:
    """Up to ``n_steps`` steps of a batch controller from ``step0``, as
    ``swarm.step.python_advance`` does for a per-robot one: (steps done, the exception
    ``decide_batch`` raised or None). Stops after a fault, a reached goal or a full
    puck-grid cell (``status``; the caller grows the grid and goes on)."""
    world = stepper.world
    sc = world.scratch
    status = sc.status
    obs, cmd, seed = sc.obs, sc.cmd, world.seed
    decide = ctrl.decide_batch
    per = int(world.wp.control_steps)
    done = 0
    if step0 % per == 0:
        stepper.prepare(step0)
    for s in range(n_steps):
        step = step0 + s
        if step % per == 0:
            try:
                decide(obs, memory, cparams, seed, step // per, cmd)
            except Exception as exc:  # noqa: BLE001 - reported as a fault with its step
                status[0] = STATUS_FAULT
                status[1] = -1
                status[2] = FAULT_RAISED
                status[3] = step
                return done, exc
        done += stepper.finish(step, s + 1 < n_steps)
        if status[0] != STATUS_OK or world.pgrid.shape[2] != 0:
            break
    return done, None


# ---- any controller as a batch controller ----------------------------------------------

ROWS_SIG = types.void(types.float64[:, ::1], types.float64[:, ::1], types.float64[::1],
                      types.int64, types.int64, types.float64[:, ::1], types.int64)

_ROWS: dict = {}


def rows_loop(decide: Any) -> Any:
    """The compiled loop ``rows(obs, memory, params, seed, step, out, skip)`` that calls the
    compiled ``decide`` for every robot in index order but ``skip`` (-1: none): the entry
    point of its ``ROWS_SIG`` overload, compiled once per ``decide`` and process (about
    0.2 s). ``decide`` is a constant of the loop, called directly: passed as an argument
    (a first-class function), numba's unboxing of it costs about 3 us a call, more than
    the decisions of 100 robots. Not cached on disk: the key of a closure's cache entry
    holds its captured dispatcher, which differs in every process."""
    hit = _ROWS.get(decide)
    if hit is None:
        def rows(obs, memory, params, seed, step, out, skip):  # noqa: ANN001, ANN202
            for i in range(obs.shape[0]):
                if i != skip:
                    decide(obs[i], memory[i], params, seed, i, step, out[i])

        loop = njit(ROWS_SIG, _nrt=False)(rows)
        hit = _ROWS[decide] = (loop, loop.overloads[ROWS_SIG.args].entry_point)
    return hit[1]


class RowsAsBatch(BatchController):
    """A per-robot controller (compiled or Python) seen as a batch controller: its
    ``decide`` for every robot in index order, in one compiled call when it is compiled.
    ``skip`` names a robot whose row it leaves alone (an environment's learning robot)."""

    def __init__(self, ctrl: Any, skip: int = -1) -> None:
        self.ctrl = ctrl
        self.skip = int(skip)
        self.name = ctrl.name
        self.description = ctrl.description
        self.Params = ctrl.Params
        self.senses = getattr(ctrl, "senses", OPTIONAL_SENSES)
        self._rows = rows_loop(ctrl.decide) if getattr(ctrl, "compiled", False) else None

    def init_memory(self, params: Any, n_robots: int) -> np.ndarray:
        return self.ctrl.init_memory(params, n_robots)

    def validate(self, params: Any) -> None:
        self.ctrl.validate(params)

    def decide_batch(self, obs: np.ndarray, memory: np.ndarray, params: np.ndarray,
                     seed: int, step: int, out: np.ndarray) -> None:
        if self._rows is not None:
            self._rows(obs, memory, params, seed, step, out, self.skip)
            return
        for i in range(obs.shape[0]):
            if i != self.skip:
                self.ctrl.decide(obs[i], memory[i], params, seed, i, step, out[i])


def as_batch(ctrl: Any, skip: int = -1) -> Any:
    """``ctrl`` itself when it is a batch controller, else ``RowsAsBatch(ctrl, skip)``
    (a batch controller's ``skip`` row is restored after its call by the caller)."""
    return ctrl if is_batch(ctrl) else RowsAsBatch(ctrl, skip)

