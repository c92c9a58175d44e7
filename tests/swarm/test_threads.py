"""engine.threads: the per-robot stages in parallel give runs bit-identical to one thread,
on every executor; faults are placed as with one thread; the field is validated."""

import hashlib
import os
from pathlib import Path
from typing import NamedTuple

import numba
import numpy as np
import pytest
from numba import njit

import swarm
from controllers.api import DECIDE_SIG, Controller
from swarm.kernels.fixed import FIX_SCALE
from swarm.kernels.grid import puck_grid_sort, puck_grid_sort_threads
from swarm.kernels.grip import EVENT_CLIPPED
from swarm.parallel import map_tasks
from swarm.record import ARRAY_FIELDS
from swarm.step import STATUS_GOAL, build_robot_grid, move_all, move_all_threads, move_reach
from tests.swarm.worlds import world

ROOT = Path(__file__).resolve().parents[2]
# 8 robots among 36 pucks in a 1 m arena: contacts, piles and pick-ups within 2 minutes;
# the concentration grid method and its cell-ordered copy forced on (from 0 pucks)
SMALL = swarm.apply_overrides(swarm.canonical_scenario(), [
    "arena.width=1.0", "arena.height=1.0", "robots.count=8", "pucks.grid_rows=6",
    "pucks.grid_cols=6", "time.limit_s=120", "time.record_every_s=10",
    "engine.conc_grid_min_pucks=0"])
CONTROLLERS = ("random_walk", "immune_amygdala_advisor")


def run_digest(task: tuple) -> str:
    """(threads, controller, seed) -> sha256 of the run (module-level: workers import it)."""
    threads, ctrl, seed = task
    res = swarm.run(swarm.apply_overrides(SMALL, [f"engine.threads={threads}"]), ctrl,
                    seed=seed)
    h = hashlib.sha256()
    for f in ARRAY_FIELDS:
        h.update(np.ascontiguousarray(getattr(res.records, f)).tobytes())
    h.update(repr(sorted(res.events.items())).encode())
    h.update(res.path_length.tobytes() + res.min_clearance.tobytes())
    return h.hexdigest()


@pytest.fixture
def importable(monkeypatch):
    """Worker processes import this module by name."""
    monkeypatch.setenv("PYTHONPATH", os.pathsep.join([str(ROOT),
                                                      os.environ.get("PYTHONPATH", "")]))


@pytest.mark.parametrize("executor", ["serial", "process", "dask"])
def test_two_threads_give_the_one_thread_runs_on_every_executor(executor, importable):
    tasks = [(t, c, 5) for c in CONTROLLERS for t in (1, 2)]
    out = {o.index: o for o in map_tasks(run_digest, tasks, executor=executor, workers=2)}
    assert all(o.ok for o in out.values()), [o.error for o in out.values() if not o.ok]
    digests = [out[i].value for i in range(len(tasks))]
    assert digests[0] == digests[1] and digests[2] == digests[3]
    assert digests[0] != digests[2]   # the controllers differ: identity is not trivial


def test_the_threaded_run_moves_pucks_and_reads_concentration():
    # the identity above covers the senses and the grip only if they were exercised
    res = swarm.run(swarm.apply_overrides(SMALL, ["engine.threads=2"]),
                    "immune_amygdala_advisor", seed=5)
    assert res.events["pickups"] > 0 and res.events["drops"] > 0
    w = swarm.World(SMALL, 5)
    assert w.keep_sorted   # the grid concentration method's cell-ordered copy is in use


@njit(DECIDE_SIG, cache=True)
def _nan_late(obs, memory, params, seed, robot, step, out):
    out[0] = 0.0
    out[1] = 0.0
    out[2] = 0.05
    out[3] = 0.0
    if (robot == 3 or robot == 6) and step == 9:
        out[2] = np.nan


class _NoParams(NamedTuple):
    pass


NAN_LATE = Controller("nan_late", "test", _NoParams, lambda p, n: np.zeros((n, 1)), _nan_late)


def test_a_fault_names_the_lowest_robot_as_with_one_thread():
    # robots 3 and 6 fault at the same step: the threaded decide runs both, the report
    # names robot 3, as the index-ordered loop (which stops at robot 3) does
    for threads in (1, 2):
        with pytest.raises(swarm.ControllerError, match=r"'nan_late', robot 3, step 9 "):
            swarm.run(swarm.apply_overrides(SMALL, [f"engine.threads={threads}"]), NAN_LATE,
                      seed=1)


@pytest.mark.parametrize("value", ["0", "-1", "1000"])
def test_threads_out_of_range_is_refused_naming_the_field(value):
    with pytest.raises(swarm.ScenarioError, match="threads"):
        swarm.apply_overrides(SMALL, [f"engine.threads={value}"])


# ---- the threaded move ---------------------------------------------------------------

THREADS = min(2, numba.config.NUMBA_NUM_THREADS)   # numba refuses more than it started


def _move_both_ways(w, threads: int = THREADS):
    """The robots' arrays, events and status after one move stage with one thread and
    with ``threads``, from the same start, and the threaded stage's crowded flags."""
    out = []
    for fn in ("serial", "threaded"):
        rb = w.robots._replace(**{f: getattr(w.robots, f).copy()
                                   for f in w.robots._fields})
        sc = w.scratch._replace(events=w.scratch.events.copy(),
                                status=w.scratch.status.copy())
        build_robot_grid(rb, w.rgrid, w.mask_ones)
        flags = np.full(len(rb.xy), -1, np.int64)
        if fn == "serial":
            move_all(w.wp, rb, w.obst, w.rgrid, sc.cand, sc.events, sc.status, True)
        else:
            numba.set_num_threads(threads)
            try:
                move_all_threads(w.wp, rb, w.obst, w.rgrid, sc.cand, flags,
                                 np.zeros_like(flags), sc.events, sc.status, True)
            finally:
                numba.set_num_threads(1)
        out.append((rb, sc.events, sc.status, flags))
    return out


def test_the_threaded_move_keeps_the_order_where_robots_can_touch():
    # v_max dt = 1 cm: two robots whose moves can touch are within 2R + 2 cm of each other
    w0 = world([(0.5, 0.5, 0.0)])
    reach = move_reach(w0.wp)
    step = w0.wp.v_max * w0.wp.dt
    R = w0.wp.robot_radius
    d_in, d_out = reach - 1e-4, reach + 1e-4
    poses = [(0.3, 0.3, 0.0), (0.3 + d_in, 0.3, np.pi),        # head-on, within reach
             (0.3, 0.8, 0.0), (0.3 + d_out, 0.8, np.pi),       # head-on, just beyond it
             (1.5 - R - 0.002, 1.2, 0.0),                      # alone, 2 mm from a wall
             (0.9, 0.5, 0.0), (0.9 + 2 * R + 0.005, 0.5, 0.0)]  # a queue: 6 ahead of 5
    w = world(poses)
    w.robots.v[:] = w.wp.v_max
    w.robots.omega[:] = 0.0
    (s_rb, s_ev, s_st, _), (t_rb, t_ev, t_st, flags) = _move_both_ways(w)
    assert flags.tolist() == [1, 1, 0, 0, 0, 1, 1]
    for f in s_rb._fields:
        assert np.array_equal(getattr(s_rb, f), getattr(t_rb, f)), f
    assert np.array_equal(s_ev, t_ev) and np.array_equal(s_st, t_st)
    # by hand: robot 0 moves first and freely, robot 1 stops short of it; 2 and 3 both
    # move fully (they end 2R + 0.1 mm apart); 4 stops at the wall; 5 moves first and
    # stops 5 mm on, against 6's start, then 6 moves on freely
    assert t_rb.blocked.tolist() == [0, 1, 0, 0, 1, 1, 0]
    assert t_rb.xy[0, 0] == pytest.approx(0.3 + step, abs=1e-12)
    assert t_rb.xy[1, 0] - t_rb.xy[0, 0] == pytest.approx(2 * R, abs=1e-6)
    assert t_rb.xy[3, 0] - t_rb.xy[2, 0] == pytest.approx(d_out - 2 * step, abs=1e-12)
    assert t_rb.xy[4, 0] == pytest.approx(1.5 - R, abs=1e-6)
    assert t_rb.xy[5, 0] == pytest.approx(0.905, abs=1e-6)
    assert t_rb.xy[6, 0] == pytest.approx(0.9 + 2 * R + 0.005 + step, abs=1e-12)
    assert t_ev[EVENT_CLIPPED] == 3


def test_the_threaded_move_matches_one_thread_in_a_crowd():
    # 40 robots at random in 0.8 m x 0.8 m (a third of them within reach of another),
    # random commands: every array equal to the index-ordered stage's
    rng = np.random.default_rng(7)
    n = 40
    pts = []
    while len(pts) < n:
        p = rng.uniform(0.1, 0.9, 2)
        if all(np.hypot(*(p - q)) >= 0.0721 for q in pts):
            pts.append(p)
    w = world([(x, y, a) for (x, y), a in zip(pts, rng.uniform(-np.pi, np.pi, n),
                                              strict=True)])
    w.robots.v[:] = rng.uniform(-1, 1, n) * w.wp.v_max
    w.robots.omega[:] = rng.uniform(-1, 1, n) * w.wp.omega_max
    (s_rb, s_ev, s_st, _), (t_rb, t_ev, t_st, flags) = _move_both_ways(w)
    assert 0 < flags.sum() < n and s_ev[EVENT_CLIPPED] > 0
    for f in s_rb._fields:
        assert np.array_equal(getattr(s_rb, f), getattr(t_rb, f)), f
    assert np.array_equal(s_ev, t_ev)


def test_the_threaded_move_reports_the_lowest_robot_in_the_goal():
    # robots 1 and 3 both end the move in the goal disc, robot 3 alone and moved in
    # parallel, robot 1 crowded: robot 1 is reported, as in index order
    # (all facing east, 1 cm per step; the goal's edge 11.5 cm from its centre)
    poses = [(0.5, 0.5, 0.0), (0.58, 0.5, 0.0), (1.2, 1.2, 0.0), (0.7, 0.6, 0.0)]
    w = world(poses, goal={"x": 0.7, "y": 0.5, "radius": 0.115})
    w.robots.v[:] = w.wp.v_max
    (_, _, s_st, _), (_, _, t_st, flags) = _move_both_ways(w)
    assert flags.tolist() == [1, 1, 0, 0]
    assert s_st[0] == t_st[0] == STATUS_GOAL and s_st[1] == t_st[1] == 1


def test_the_threaded_puck_sort_equals_the_one_thread_sort():
    # 400 pucks at random in the lower 0.4 m of a 1 m arena and a few in the top row of
    # cells: most rows empty, rows of many cells, cells of several pucks
    rng = np.random.default_rng(3)
    pucks = [tuple(p) for p in rng.uniform((0.02, 0.02), (0.98, 0.4), (400, 2))]
    pucks += [(0.1, 0.98), (0.5, 0.98), (0.51, 0.98)]
    w = world([(0.5, 0.6, 0.0)], pucks, arena={"width": 1.0, "height": 1.0},
              engine={"conc_grid_min_pucks": 0})
    g = w.pgrid
    assert w.keep_sorted and g.sorted_cum.shape[0] == len(pucks) + 1
    out = []
    for fn in (puck_grid_sort, puck_grid_sort_threads):
        parts = [a.copy() for a in (g.sorted_xy, g.sorted_base, g.sorted_at, g.sorted_cum)]
        parts[2][0] = -1                                   # not sorted yet
        numba.set_num_threads(THREADS)
        try:
            fn(g.counts, g.items, g.shape, g.row_prefix, w.pucks.xy, *parts)
        finally:
            numba.set_num_threads(1)
        out.append(parts)
    for a, b in zip(*out, strict=True):
        assert np.array_equal(a, b)
    # and the sums are those of the pucks in cell order (an independent count)
    xy, base, _, cum = out[1]
    assert np.array_equal(np.sort(xy, axis=0), np.sort(w.pucks.xy, axis=0))
    fx = (xy * FIX_SCALE).astype(np.int64)
    assert np.array_equal(cum[1:], np.cumsum(fx, axis=0)) and base[-1] == len(pucks)
