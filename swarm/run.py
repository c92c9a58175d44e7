"""One run of one controller in one scenario, in memory (no files).

``run(scenario, controller, seed)`` builds the world, hands the compiled
pipeline of ``swarm.step`` chunks of ``record_steps`` steps, and between
chunks labels the clusters, stores a record and checks the end condition:
the first record with all pucks in one cluster and none held (docs/models.md; in
Beckers mode the scoop pushes its pucks along the floor, so they count in the
clusters where they lie and need not be released first), a
reached goal (navigation), or the time limit (censored).
"""

from __future__ import annotations

import functools
import math
import sys
import time
from importlib.metadata import PackageNotFoundError, version
from typing import Any

import numba
import numpy as np

from swarm import registry
from swarm.batch import BatchStepper, batch_advance, is_batch
from swarm.controller import (
    CMD_SENSE,
    CMD_SIZE,
    OBS_SIZE,
    OPTIONAL_SENSES,
    SECTOR_CENTRES,
    SENSE_BIT_CONCENTRATION,
    check_senses,
    params_to_array,
)
from swarm.kernels.clusters import label_clusters
from swarm.kernels.fixed import check_fixed_point_range
from swarm.kernels.grid import make_csr_grid, make_puck_grid, puck_grid_build
from swarm.kernels.grip import EVENT_NAMES, N_EVENTS, grip_all
from swarm.kernels.recording import record_world
from swarm.kernels.sense import sector_boundaries, sector_geometry, sense_all
from swarm.params import MODE_BECKERS, WorldParams, steps_per, world_params
from swarm.record import RecordBuffer, RecordStore, RunResult
from swarm.scenario import Scenario, ScenarioError
from swarm.state import initial_state
from swarm.step import (
    FAULT_MESSAGES,
    FAULT_RAISED,
    REC_CLUSTERS,
    REC_HELD,
    REC_ROW,
    REC_ROWS,
    REC_SIZE,
    REC_STEP,
    STATUS_FAULT,
    STATUS_GOAL,
    STATUS_SIZE,
    Recorder,
    Scratch,
    build_robot_grid,
    compiled_run,
    entry_point,
    gathered,
    make_thread_scratch,
    move_all,
    python_advance,
    steps_to_record,
    track_all,
)

#: Run seeds are whole numbers in [0, 2**63) (the engine's int64 counters).
SEED_LIMIT = 2 ** 63


class ControllerError(RuntimeError):
    """A controller raised, or returned a non-finite or out-of-range command."""


@functools.lru_cache(maxsize=1)
def _versions() -> tuple[tuple[str, str], ...]:
    try:
        own = version("swarm-foraging")
    except PackageNotFoundError:  # pragma: no cover - running from a source tree
        own = "unknown"
    return (("swarm-foraging", own), ("numpy", np.__version__), ("numba", numba.__version__))


def versions() -> dict[str, str]:
    """Versions of this package, NumPy and numba (looked up once per process: the package
    metadata lookup costs about a millisecond, a large share of a short run)."""
    return dict(_versions())


def resolve_controller(controller: Any) -> Any:
    return registry.get(controller) if isinstance(controller, str) else controller


def senses_of(ctrl: Any) -> frozenset:
    """The optional senses a controller reads (all of them unless it declares fewer)."""
    return check_senses(ctrl.name, getattr(ctrl, "senses", OPTIONAL_SENSES))


def own_memory(memory: Any) -> np.ndarray:
    """The run's own C-contiguous float64 memory: ``init_memory``'s array itself when it
    is fresh (nothing else refers to it: no copy of a large swarm's state), else a copy."""
    fresh = (isinstance(memory, np.ndarray) and memory.dtype == np.float64
             and memory.flags.c_contiguous and memory.flags.writeable and memory.base is None
             and sys.getrefcount(memory) <= 2)   # held only by this call (and getrefcount)
    return memory if fresh else np.array(memory, dtype=np.float64, order="C")


def resolve_params(ctrl: Any, controller_params: Any) -> Any:
    if controller_params is None:
        return ctrl.make_params()
    if isinstance(controller_params, dict):
        return ctrl.make_params(**controller_params)
    ctrl.validate(controller_params)
    return controller_params


class World:
    """Every array of a running world, built once per run (the loop's arguments)."""

    def __init__(self, scenario: Scenario, seed: int,
                 senses: frozenset = OPTIONAL_SENSES) -> None:
        self.scenario = scenario
        self.seed = int(seed)
        self.wp: WorldParams = world_params(scenario, senses)
        wp = self.wp
        self.robots, self.pucks, self.obst = initial_state(scenario, wp, self.seed)
        n = self.robots.xy.shape[0]
        p = self.pucks.xy.shape[0]
        self.capacity = scenario.engine.puck_cell_capacity
        self.grid_growths = 0
        if int(wp.sense_mask) & SENSE_BIT_CONCENTRATION:
            check_fixed_point_range(p, wp.width, wp.height)
        # the grid concentration method scans cell-ordered positions: kept only if used
        self.keep_sorted = bool(int(wp.sense_mask) & SENSE_BIT_CONCENTRATION) and \
            wp.conc_range == math.inf and p >= wp.conc_grid_min_pucks
        self.pgrid = make_puck_grid(wp.width, wp.height, wp.cluster_dist, p, self.capacity,
                                    self.keep_sorted)
        self.rebuild_puck_grid()
        robot_cell = max(wp.ir_reach + wp.robot_radius, 2 * wp.robot_radius + 2 * wp.v_max * wp.dt)
        self.rgrid = make_csr_grid(wp.width, wp.height, robot_cell, n)
        self.cgrid = make_csr_grid(wp.width, wp.height, max(wp.cluster_dist, 1e-9), p)
        edges, lookup = sector_boundaries(SECTOR_CENTRES, wp.sector_half)
        self.scratch = Scratch(
            obs=np.zeros((n, OBS_SIZE)), cmd=np.zeros((n, CMD_SIZE)),
            sector_geom=sector_geometry(SECTOR_CENTRES, wp.sector_half),
            sector_edges=edges, sector_lookup=lookup, ws=np.zeros((5, 6)),
            cand=np.zeros(n, np.int64), near=np.zeros(max(p, 1), np.int32),
            settle=np.zeros(max(p, 1), np.int32),
            conc_dirs=np.zeros((len(edges), 3)),
            conc_spans=np.zeros((len(edges), 3), np.int64),
            conc_sums=np.zeros((5, 2), np.int64),
            events=np.zeros(N_EVENTS, np.int64),
            status=np.zeros(STATUS_SIZE, np.int64))
        self.scratch.cmd[:, CMD_SENSE] = wp.sense_mask   # step 0: every declared sense
        self.mask_ones = np.ones(n, np.int64)
        # cluster labelling's buffers: int32 (a puck index or count), half of int64
        self.parent = np.zeros(p, np.int32)
        self.labels = np.full(p, -1, np.int32)
        self.floor_all = np.full(p if self.wp.gripper_mode == MODE_BECKERS else 0, -1, np.int64)
        self.sizes = np.zeros(p, np.int32)
        self.centroids = np.zeros((p, 2))
        self.floor = np.zeros(p, np.int8)
        self._record = None   # record_world's compiled overload, looked up at the first record

    def sense(self, step: int = 0) -> np.ndarray:
        """The observation rows every robot would get now (a copy), for inspection: every
        declared sense is computed, whatever the last commands requested."""
        sc = self.scratch
        sc.cmd[:, CMD_SENSE] = self.wp.sense_mask
        build_robot_grid(self.robots, self.rgrid, self.mask_ones)
        sense_all(step, self.wp, sc.sector_geom, sc.sector_edges, sc.sector_lookup, self.robots,
                  self.pucks, self.obst, self.pgrid, self.rgrid, sc.obs, sc.ws, sc.near,
                  sc.conc_dirs, sc.conc_spans, sc.conc_sums, sc.cmd)
        return sc.obs.copy()

    def act(self, cmd: np.ndarray) -> None:
        """Apply commands ``(n, CMD_SIZE)`` for one control period (no decide): track them,
        then move and grip at each of its steps."""
        sc = self.scratch
        sc.cmd[:] = cmd
        track_all(self.wp, self.robots, sc.cmd)
        for k in range(int(self.wp.control_steps)):
            build_robot_grid(self.robots, self.rgrid, self.mask_ones)
            move_all(self.wp, self.robots, self.obst, self.rgrid, sc.cand, sc.events,
                     sc.status, k == 0)
            grip_all(self.wp, self.robots, self.pucks, self.obst, self.pgrid, sc.cmd,
                     sc.events, sc.near, sc.settle, k == 0)
            if self.pgrid.shape[2] != 0:
                self.rebuild_puck_grid()

    def rebuild_puck_grid(self) -> None:
        """Rebuild the puck grid, doubling its capacity until nothing overflows."""
        while True:
            g = self.pgrid
            if puck_grid_build(g.counts, g.items, g.slot, g.extra, g.shape, g.cell, g.row_prefix,
                               self.pucks.xy, self.pucks.holder):
                return
            self.capacity *= 2
            self.grid_growths += 1
            wp = self.wp
            self.pgrid = make_puck_grid(wp.width, wp.height, wp.cluster_dist,
                                        self.pucks.xy.shape[0], self.capacity, self.keep_sorted)

    def _label_holder(self) -> np.ndarray:
        """The holders the labelling sees. A lifted puck (Tsankova's gripper) is in no
        cluster; a puck in Beckers' scoop is pushed along the floor, so it counts where
        it lies."""
        return self.floor_all if self.wp.gripper_mode == MODE_BECKERS else self.pucks.holder

    def label(self) -> int:
        """Label the clusters (``labels``, ``sizes``, ``centroids``); returns their count."""
        c = self.cgrid
        return int(label_clusters(self.pucks.xy, self._label_holder(), self.wp.cluster_dist,
                                  c.start, c.items, c.cell_of, c.fill, c.shape, c.cell,
                                  self.parent, self.labels, self.sizes, self.centroids,
                                  self.floor))

    def recorder(self, store: RecordStore, state: np.ndarray) -> Recorder:
        """What the compiled run loop records into: ``store`` and the labelling's buffers."""
        return Recorder(store, self._label_holder(), self.cgrid, self.parent, self.labels,
                        self.sizes, self.centroids, self.floor, state)

    def record_into(self, buf: RecordBuffer, step: int) -> tuple[int, int]:
        """Label the clusters and write the world at ``step`` as the next record of
        ``buf`` (one compiled call); returns (clusters, pucks held)."""
        store, k = buf.next_slot()
        r = self.robots
        args = (store, k, step * self.wp.dt, r.xy, r.theta, r.holding, self.pucks,
                self._label_holder(), self.wp.cluster_dist, self.cgrid, self.parent,
                self.labels, self.sizes, self.centroids, self.floor)
        if self._record is None:   # the overload for these types, called directly after
            self._record = entry_point(record_world, args)
        n_clusters, n_held = self._record(*args)
        buf.commit()
        return int(n_clusters), int(n_held)


def run_threads(scenario: Scenario) -> int:
    """Threads a run uses: ``engine.threads``, at most the cores numba may use."""
    return max(1, min(scenario.engine.threads, numba.config.NUMBA_NUM_THREADS))


def check_memory(name: str, memory: np.ndarray, step: int, dt: float) -> None:
    """Raise ``ControllerError`` if a controller's memory holds a NaN or an infinity
    (checked at every record after the first step: a cheap scan that catches the fault
    within one interval; ``init_memory`` may use NaN as a "not yet set" mark)."""
    if np.isfinite(memory).all():
        return
    robot, slot = (int(v) for v in np.argwhere(~np.isfinite(memory))[0])
    raise ControllerError(f"controller {name!r}, robot {robot}: memory slot {slot} is "
                          f"{memory[robot, slot]} at the record of step {step} "
                          f"(t = {step * dt:.1f} s); controller memory must stay finite")


def run(scenario: Scenario | None = None, controller: Any = "random_walk", seed: int = 0,
        controller_params: Any = None) -> RunResult:
    """Simulate until the pucks form one cluster, the goal is reached, or time runs out.

    ``controller`` is a registered name or a controller object (compiled
    ``Controller``, ``PythonController`` or ``BatchController``); ``controller_params`` a dict of
    overrides or a ``Params`` instance. Raises ``ControllerError`` when the
    controller faults, with the controller, robot and step.
    """
    t0 = time.perf_counter()
    scenario = scenario or Scenario()
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) \
            or not 0 <= seed < SEED_LIMIT:
        raise ValueError(f"seed: {seed!r} is not a whole number in [0, 2**63)")
    ctrl = resolve_controller(controller)
    params = resolve_params(ctrl, controller_params)
    world = World(scenario, seed, senses_of(ctrl))
    wp = world.wp
    n = world.robots.xy.shape[0]
    try:
        memory = own_memory(ctrl.init_memory(params, n))
    except Exception as exc:  # noqa: BLE001 - the plugin's code, reported with its name
        raise ControllerError(f"controller {ctrl.name!r}: init_memory raised "
                              f"{type(exc).__name__}: {exc}") from exc
    if memory.ndim != 2 or memory.shape[0] != n:
        raise ControllerError(f"controller {ctrl.name!r}: init_memory returned shape "
                              f"{memory.shape}, expected ({n}, n_memory)")
    cparams = params_to_array(params)
    total_steps = steps_per(scenario.time.limit_s, wp.dt)
    record_steps = int(wp.record_steps)
    n_pucks = world.pucks.xy.shape[0]
    batch = is_batch(ctrl)
    threads = run_threads(scenario) if ctrl.compiled and not batch else 1
    tscratch = make_thread_scratch(threads, world.scratch) if threads > 1 else None
    compiled = ctrl.compiled and not batch
    loop = None   # the compiled run loop, made at its first call (it types the record store)
    stepper = BatchStepper(world) if batch else None
    if threads > 1:
        numba.set_num_threads(threads)

    # the start, one per record interval, and the last step (the limit, or a goal)
    buf = RecordBuffer(total_steps // record_steps + 2, world.robots.xy.shape[0],
                       world.pucks.xy.shape[0])
    step = 0
    finished = gathered(n_pucks, *world.record_into(buf, step), wp.gripper_mode)
    rec_state = np.zeros(REC_SIZE, np.int64)
    goal_reached = False
    while not finished and step < total_steps:
        status = world.scratch.status
        recorded = -1   # the step whose record the compiled loop wrote last
        if compiled:
            # one call runs record interval after record interval, writing the records
            # as they fall due, until the run ends or something needs Python
            store, row = buf.next_slot()
            rec_state[REC_ROW] = row
            rec_state[REC_ROWS] = store.time_s.shape[0]
            rec_state[REC_STEP] = -1
            rec = world.recorder(store, rec_state)
            if loop is None:
                loop = compiled_run(wp, world.robots, world.pucks, world.obst, world.pgrid,
                                    world.rgrid, world.scratch, tscratch, rec)
            try:
                done = loop(ctrl.decide, step, total_steps, record_steps, world.seed, wp,
                            world.robots, world.pucks, world.obst, world.pgrid, world.rgrid,
                            world.scratch, memory, cparams, world.mask_ones, tscratch, rec)
                raised = None
            except Exception as exc:  # noqa: BLE001 - raised inside the compiled decide
                robot, at = int(status[4]), int(status[5])
                who = f"robot {robot}" if robot >= 0 else \
                    "a robot (not placed with engine.threads > 1; rerun with 1 to place it)"
                raise ControllerError(
                    f"controller {ctrl.name!r}, {who}, step {at} "
                    f"(t = {at * wp.dt:.1f} s) {FAULT_MESSAGES[FAULT_RAISED]}: "
                    f"{type(exc).__name__}: {exc}") from exc
            buf.commit(int(rec_state[REC_ROW]) - row)
            recorded = int(rec_state[REC_STEP])
        else:
            chunk = steps_to_record(step, record_steps, total_steps)
            if stepper is not None:
                done, raised = batch_advance(ctrl, stepper, step, chunk, memory, cparams)
            else:
                done, raised = python_advance(ctrl.decide, step, chunk, world.seed, wp,
                                              world.robots, world.pucks, world.obst,
                                              world.pgrid, world.rgrid, world.scratch, memory,
                                              cparams, world.mask_ones)
        step += done
        if status[0] == STATUS_FAULT:
            robot, code, at = int(status[1]), int(status[2]), int(status[3])
            obs = world.scratch.obs[robot]
            if raised is None and not np.all(np.isfinite(obs)):
                bad = [int(k) for k in np.flatnonzero(~np.isfinite(obs))]
                raise ScenarioError(
                    f"the world became non-finite at step {at}: robot {robot}'s observation "
                    f"slots {bad} are not finite (a scenario or engine fault, not the "
                    f"controller's); check the scenario's values")
            detail = f": {raised!r}" if raised is not None else \
                f": {world.scratch.cmd[robot].tolist()}"
            who = f"robot {robot}" if robot >= 0 else "decide_batch (all robots)"
            raise ControllerError(
                f"controller {ctrl.name!r}, {who}, step {at} (t = {at * wp.dt:.1f} s) "
                f"{FAULT_MESSAGES[code]}{detail}") from raised
        if world.pgrid.shape[2] != 0:
            world.rebuild_puck_grid()
        if status[0] == STATUS_GOAL:
            goal_reached = True
            world.record_into(buf, step)
            break
        if step == recorded:
            n_clusters, n_held = int(rec_state[REC_CLUSTERS]), int(rec_state[REC_HELD])
        elif step % record_steps == 0 or step == total_steps:
            check_memory(ctrl.name, memory, step, wp.dt)
            n_clusters, n_held = world.record_into(buf, step)
        else:
            continue
        finished = gathered(n_pucks, n_clusters, n_held, wp.gripper_mode)
    forage = step * wp.dt if finished else math.nan
    return RunResult(
        scenario=scenario, controller=ctrl.name, controller_params=params._asdict(),
        seed=world.seed, n_steps=step, foraging_time_s=forage,
        censored=n_pucks > 0 and not finished, goal_reached=goal_reached,
        goal_time_s=step * wp.dt if goal_reached else math.nan,
        path_length=world.robots.path_length.copy(),
        min_clearance=world.robots.min_clearance.copy(),
        events=dict(zip(EVENT_NAMES, (int(e) for e in world.scratch.events), strict=True),
                    puck_grid_growths=world.grid_growths),
        records=buf.freeze(), wall_time_s=time.perf_counter() - t0, versions=versions())


def run_outcome(scenario: Scenario, controller: Any, seed: int,
                controller_params: Any = None) -> RunResult | Exception:
    """``run``'s result, or the exception it raised, returned rather than raised (for an
    isolated worker process, ``swarm.worker``: the caller re-raises it). Defined here so
    that loading it in a fresh worker imports the engine before the run's clock starts."""
    from swarm.worker import report_start

    try:
        ctrl = resolve_controller(controller)   # a plugin's import is loading, not the run
        report_start()
        return run(scenario, ctrl, seed=seed, controller_params=controller_params)
    except Exception as exc:  # noqa: BLE001 - re-raised by the caller
        exc.__traceback__ = None
        exc.__cause__ = None
        return exc


run_outcome.reports_start = True   # type: ignore[attr-defined] - see swarm.worker
