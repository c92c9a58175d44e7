"""One simulation step as a pipeline of named stages, and the compiled loop.

::

    STAGES = ("sense", "decide", "track", "move", "grip")
    for each step:
        sense   robot grid rebuilt; IR bits, C_i, puck ahead ...  kernels/sense.py
        decide  cmd[i] pre-filled with NaN, then controller.decide(obs[i],
                memory[i], ...) -> cmd[i], checked (a slot left NaN is a fault);
                cmd[i, CMD_SENSE] (pre-filled with the declared senses) says
                which optional senses robot i needs at the next step
        track   MODE_HEADING: Kanayama law -> (v, omega); MODE_VELOCITY: as given;
                both clipped to v_max, omega_max                   kernels/kinematics.py
        move    exact arc, clipped against walls/obstacles/robots kernels/collide.py
        grip    swept scoop along the move / put down / Beckers release;
                held pucks follow                                  kernels/grip.py
        step += 1; stop early on a controller fault, a reached goal, or a
                   full puck-grid cell (the caller grows the grid and goes on)
    record      every `record_steps` steps, by the caller           swarm/run.py

``advance`` runs the whole pipeline in machine code. It takes the
controller's ``decide`` as a first-class function of the fixed signature
``swarm.controller.DECIDE_SIG`` and is compiled eagerly for exactly one
signature, so one cached machine-code loop serves every compiled controller.
``python_advance`` is the same pipeline driven from Python, for
controllers written in Python; both call the same stage kernels.

Every robot is processed in index order in every stage; no stage reads a value
another stage writes in the same step except through this order.
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple

import numba
import numpy as np
from numba import njit, prange, types
from numba.core.dispatcher import Dispatcher

from swarm.controller import (
    CMD_GRIP,
    CMD_HEADING,
    CMD_MODE,
    CMD_OMEGA,
    CMD_SENSE,
    CMD_SIZE,
    CMD_SPEED,
    CMD_V,
    DECIDE_SIG,
    GRIP_DROP,
    GRIP_KEEP,
    GRIP_PICK,
    MODE_HEADING,
    MODE_VELOCITY,
    SENSE_ALL,
)
from swarm.kernels.collide import clip_move, static_clearance
from swarm.kernels.grid import CsrGrid, PuckGrid, cell_range, csr_build
from swarm.kernels.grip import EVENT_CLIPPED, grip_all
from swarm.kernels.inlining import inlined
from swarm.kernels.kinematics import clip, kanayama_cs
from swarm.kernels.recording import record_world
from swarm.kernels.sense import sense_all, sense_all_threads
from swarm.params import MODE_BECKERS, WorldParams
from swarm.state import Obstacles, Pucks, Robots

STAGES = ("sense", "decide", "track", "move", "grip")

# status codes returned by the loop (status[0]); details in status[1:]
STATUS_OK = 0
STATUS_GOAL = 1        # status[1] = robot that reached the goal
STATUS_FAULT = 2       # status[1] = robot, status[2] = fault code, status[3] = step
# status[4], status[5]: the robot and step whose decide runs now (set before each call),
# so an exception raised inside a compiled decide can still be placed
STATUS_SIZE = 6

FAULT_NONFINITE = 1
FAULT_MODE = 2
FAULT_GRIP = 3
FAULT_SPEED = 4
FAULT_OMEGA = 5
FAULT_RAISED = 6       # decide raised an exception (compiled: reported by swarm.run)
FAULT_SENSE = 7
FAULT_UNWRITTEN = 8    # every command slot still holds the NaN the engine pre-filled
FAULT_MESSAGES = {
    FAULT_NONFINITE: "returned a non-finite command",
    FAULT_MODE: "returned a mode that is neither MODE_HEADING (0) nor MODE_VELOCITY (1)",
    FAULT_GRIP: "returned a grip command that is not GRIP_KEEP (0), GRIP_PICK (1) or GRIP_DROP (2)",
    FAULT_SPEED: "returned a speed outside the valid range",
    FAULT_OMEGA: "returned an angular velocity outside [-omega_max, omega_max]",
    FAULT_RAISED: "raised an exception",
    FAULT_SENSE: f"returned a sense request that is not a whole number in [0, {SENSE_ALL}] "
                 "(a mask of swarm.controller.SENSE_BITS)",
    FAULT_UNWRITTEN: "wrote no command (out is left as the engine pre-filled it, NaN; decide "
                     "must fill out in place, not return a new array)",
}

_TOL = 1.0 + 1e-9


class Scratch(NamedTuple):
    """Per-run buffers the loop writes; allocated once by ``swarm.run``."""

    obs: np.ndarray          # (n, OBS_SIZE)
    cmd: np.ndarray          # (n, CMD_SIZE)
    sector_geom: np.ndarray  # (5, 6) relative sector vectors
    sector_edges: np.ndarray  # (B, 2) distinct relative sector edges
    sector_lookup: np.ndarray  # (B + 1,) int64 edge count -> sector
    ws: np.ndarray           # (5, 6) sector vectors of the current robot
    cand: np.ndarray         # (n,) int64 candidate robots of a move
    near: np.ndarray         # (p,) int32 candidate pucks of a query
    settle: np.ndarray       # (p,) int32 pucks waiting to settle (grip)
    conc_dirs: np.ndarray    # (B, 3) sector edges in the world frame (concentration)
    conc_spans: np.ndarray   # (B, 3) int64 per edge: a row's cells it crosses, or its pucks' sums
    conc_sums: np.ndarray    # (5, 2) int64 fixed-point puck coordinate sums per sector
    events: np.ndarray       # (N_EVENTS,) int64 cumulative counters
    status: np.ndarray       # (STATUS_SIZE,) int64


@njit(cache=True, _nrt=False)
def prefill_command(out, sense_mask):
    """A command row as ``decide`` receives it: NaN in every slot (one it leaves unwritten
    is caught by ``check_command``) and every declared sense requested (unless cleared).
    Over the constant ``CMD_SIZE``, which every command row has (``Scratch.cmd``), so the
    compiler unrolls it."""
    for k in range(CMD_SIZE):
        out[k] = math.nan
    out[CMD_SENSE] = sense_mask


@njit(cache=True, _nrt=False)
def check_command(out, v_max, omega_max):
    """Fault code of a command (0 if valid)."""
    unwritten = True
    finite = True
    for k in range(CMD_SIZE):   # every command row is CMD_SIZE long (Scratch.cmd)
        if k != CMD_SENSE and not math.isnan(out[k]):
            unwritten = False
        if not math.isfinite(out[k]):
            finite = False
    if unwritten:
        return FAULT_UNWRITTEN
    if not finite:
        return FAULT_NONFINITE
    m = out[CMD_MODE]
    if m != MODE_HEADING and m != MODE_VELOCITY:
        return FAULT_MODE
    g = out[CMD_GRIP]
    if g != GRIP_KEEP and g != GRIP_PICK and g != GRIP_DROP:
        return FAULT_GRIP
    r = out[CMD_SENSE]
    if r < 0.0 or r > SENSE_ALL or r != math.floor(r):
        return FAULT_SENSE
    if m == MODE_HEADING:
        if out[CMD_SPEED] < 0.0 or out[CMD_SPEED] > v_max * _TOL:
            return FAULT_SPEED
    else:
        if abs(out[CMD_V]) > v_max * _TOL:
            return FAULT_SPEED
        if abs(out[CMD_OMEGA]) > omega_max * _TOL:
            return FAULT_OMEGA
    return 0


@njit(cache=True, _nrt=False, inline='always')
def track_all(wp, robots, cmd):
    """The 'track' stage: commands to applied (v, omega), clipped to the limits.

    MODE_HEADING tracks a reference posture moving at v_r along the commanded
    heading (Kanayama 1990, omega_r = 0). The reference is re-anchored at the
    robot when the commanded heading changes or when it leads by more than
    ``max_lead`` (the robot was blocked), then advances by v_r dt.
    """
    for i in range(robots.xy.shape[0]):
        _track_robot_inlined(i, wp, robots, cmd)


@njit(cache=True, _nrt=False, parallel=True)
def track_all_threads(wp, robots, cmd):
    """``track_all`` over robots in parallel: robot i writes only its own rows."""
    for i in prange(robots.xy.shape[0]):
        track_robot(np.int64(i), wp, robots, cmd)


@njit(cache=True, _nrt=False)
def track_robot(i, wp, robots, cmd):
    """Robot i's applied (v, omega) from its command (the body of ``track_all``)."""
    xy = robots.xy
    cs = robots.cs
    ref_xy = robots.ref_xy
    ref_theta = robots.ref_theta
    ref_cs = robots.ref_cs
    ref_valid = robots.ref_valid
    x = xy[i, 0]
    y = xy[i, 1]
    if cmd[i, CMD_MODE] == MODE_VELOCITY:
        v = cmd[i, CMD_V]
        w = cmd[i, CMD_OMEGA]
        ref_valid[i] = 0
    else:
        th_d = cmd[i, CMD_HEADING]
        v_r = cmd[i, CMD_SPEED]
        lx = ref_xy[i, 0] - x
        ly = ref_xy[i, 1] - y
        lead2 = lx * lx + ly * ly
        if ref_valid[i] == 0 or ref_theta[i] != th_d or lead2 > wp.max_lead * wp.max_lead:
            ref_xy[i, 0] = x
            ref_xy[i, 1] = y
            if ref_valid[i] == 0 or ref_theta[i] != th_d:
                ref_theta[i] = th_d
                ref_cs[i, 0] = math.cos(th_d)   # cached: the heading changes rarely
                ref_cs[i, 1] = math.sin(th_d)
            ref_valid[i] = 1
        cr = ref_cs[i, 0]
        sr = ref_cs[i, 1]
        v, w = kanayama_cs(x, y, cs[i, 0], cs[i, 1], ref_xy[i, 0], ref_xy[i, 1], cr, sr,
                           v_r, 0.0, wp.k_x, wp.k_y, wp.k_theta)
        ref_xy[i, 0] += v_r * wp.control_dt * cr
        ref_xy[i, 1] += v_r * wp.control_dt * sr
    robots.v[i] = clip(v, -wp.v_max, wp.v_max)
    robots.omega[i] = clip(w, -wp.omega_max, wp.omega_max)


# the serial stage's form (the threaded stage calls track_robot itself)
_track_robot_inlined = inlined(track_robot)


_clip_move_inlined = inlined(clip_move)


@njit(cache=True, _nrt=False)
def move_robot(i, wp, robots, obst, cand, n_cand, fresh):
    """Robot i's move against the walls, the obstacles and the candidate robots
    ``cand[:n_cand]`` at their current poses (the body of ``move_all``); returns 1 if
    the move was clipped, else 0."""
    R = wp.robot_radius
    xy = robots.xy
    cs = robots.cs
    x = xy[i, 0]
    y = xy[i, 1]
    x1, y1, th1, frac = _clip_move_inlined(i, x, y, robots.theta[i], cs[i, 0], cs[i, 1],
                                           robots.v[i], robots.omega[i], wp.dt, R, wp.width,
                                           wp.height, obst.circles, obst.rects, xy, cand,
                                           n_cand)
    robots.start_xy[i, 0] = x
    robots.start_xy[i, 1] = y
    robots.start_cs[i, 0] = cs[i, 0]
    robots.start_cs[i, 1] = cs[i, 1]
    robots.move_time[i] = frac * wp.dt
    blocked = 1 if frac < 1.0 else 0
    if fresh:
        robots.period_xy[i, 0] = x
        robots.period_xy[i, 1] = y
        robots.period_cs[i, 0] = cs[i, 0]
        robots.period_cs[i, 1] = cs[i, 1]
        robots.period_move_time[i] = 0.0
        robots.blocked[i] = blocked
    elif blocked:
        robots.blocked[i] = 1
    robots.period_move_time[i] += frac * wp.dt
    robots.path_length[i] += math.sqrt((x1 - x) * (x1 - x) + (y1 - y) * (y1 - y))
    xy[i, 0] = x1
    xy[i, 1] = y1
    robots.theta[i] = th1
    cs[i, 0] = math.cos(th1)
    cs[i, 1] = math.sin(th1)
    clear = static_clearance(x1, y1, wp.width, wp.height, obst.circles, obst.rects) - R
    if clear < robots.min_clearance[i]:
        robots.min_clearance[i] = clear
    return blocked


@njit(cache=True, _nrt=False)
def move_reach(wp):
    """Distance between two robots' starts below which their moves of one step can
    touch: each travels at most v_max dt along its arc."""
    return 2.0 * wp.robot_radius + 2.0 * wp.v_max * wp.dt


@njit(cache=True, _nrt=False)
def robot_candidates(x, y, reach, rgrid, cand):
    """The robots of the grid cells within ``reach`` of (x, y) into ``cand``; their count."""
    start = rgrid.start
    items = rgrid.items
    nx = rgrid.shape[0]
    n_cand = 0
    cx0, cx1, cy0, cy1 = cell_range(x, y, reach, rgrid.cell, nx, rgrid.shape[1])
    for cy in range(cy0, cy1 + 1):
        for cx in range(cx0, cx1 + 1):
            c = cy * nx + cx
            for a in range(start[c], start[c + 1]):
                cand[n_cand] = items[a]
                n_cand += 1
    return n_cand


@njit(cache=True, _nrt=False)
def reaches_goal(wp, x, y):
    """A robot at (x, y) is in the scenario's goal disc (if it has one)."""
    return wp.has_goal != 0.0 and \
        (x - wp.goal_x) ** 2 + (y - wp.goal_y) ** 2 <= wp.goal_radius ** 2


_move_robot_inlined = inlined(move_robot)
_robot_candidates_inlined = inlined(robot_candidates)
_reaches_goal_inlined = inlined(reaches_goal)


@njit(cache=True, _nrt=False, inline='always')
def move_all(wp, robots, obst, rgrid, cand, events, status, fresh):
    """The 'move' stage: exact arcs, clipped before any overlap, robot after robot in
    index order (each against the others' current poses); path statistics and the
    start pose and translating time of each move (for the swept gripper) and of the
    control period so far (for the swept puck-ahead sense). ``fresh``: the first step of
    a control period (``blocked`` then restarts; it says whether any move of the period
    was clipped). The first robot to end a move in the goal is reported."""
    reach = move_reach(wp)
    xy = robots.xy
    for i in range(xy.shape[0]):
        n_cand = _robot_candidates_inlined(xy[i, 0], xy[i, 1], reach, rgrid, cand)
        events[EVENT_CLIPPED] += _move_robot_inlined(i, wp, robots, obst, cand, n_cand,
                                                     fresh)
        if _reaches_goal_inlined(wp, xy[i, 0], xy[i, 1]) and status[0] == STATUS_OK:
            status[0] = STATUS_GOAL
            status[1] = i


@njit(cache=True, _nrt=False)
def crowded(i, xy, reach, rgrid):
    """Another robot's centre lies within ``reach`` of robot i's (so their moves of this
    step may depend on their order)."""
    x = xy[i, 0]
    y = xy[i, 1]
    start = rgrid.start
    items = rgrid.items
    nx = rgrid.shape[0]
    lim2 = reach * reach
    cx0, cx1, cy0, cy1 = cell_range(x, y, reach, rgrid.cell, nx, rgrid.shape[1])
    for cy in range(cy0, cy1 + 1):
        for cx in range(cx0, cx1 + 1):
            c = cy * nx + cx
            for a in range(start[c], start[c + 1]):
                j = items[a]
                if j != i and (x - xy[j, 0]) ** 2 + (y - xy[j, 1]) ** 2 <= lim2:
                    return True
    return False


@njit(cache=True, _nrt=False, parallel=True)
def move_all_threads(wp, robots, obst, rgrid, cand, is_crowded, clipped, events, status,
                     fresh):
    """``move_all`` with the robots that no other robot can touch in this step moved in
    parallel, the others after them in index order.

    A robot with no other robot's centre within ``move_reach`` of its own has no
    candidate its move could touch, and none whose move could touch it, wherever the
    others are in their own moves: it moves on walls and obstacles alone, and so do
    they on it. The crowded robots then move in index order against each other's current
    poses, as in ``move_all``; the ones moved before are out of their reach. So every
    pose equals the one-thread stage's bit for bit, and so does the first robot found in
    the goal (each robot's end pose is tested in index order, as there). The flags are
    found first, in a loop that only reads the poses; ``clipped`` holds each robot's
    clipped flag of this move.
    """
    reach = move_reach(wp)
    xy = robots.xy
    n = xy.shape[0]
    for i in prange(n):
        is_crowded[i] = crowded(np.int64(i), xy, reach, rgrid)
    for i in prange(n):
        if is_crowded[i] == 0:
            clipped[i] = move_robot(np.int64(i), wp, robots, obst, cand, 0, fresh)
    for i in range(n):
        if is_crowded[i] != 0:
            n_cand = robot_candidates(xy[i, 0], xy[i, 1], reach, rgrid, cand)
            clipped[i] = move_robot(i, wp, robots, obst, cand, n_cand, fresh)
        events[EVENT_CLIPPED] += clipped[i]
        if reaches_goal(wp, xy[i, 0], xy[i, 1]) and status[0] == STATUS_OK:
            status[0] = STATUS_GOAL
            status[1] = i


@njit(cache=True, _nrt=False, inline='always')
def build_robot_grid(robots, rgrid, mask_ones):
    csr_build(rgrid.start, rgrid.items, rgrid.cell_of, rgrid.fill, rgrid.shape, rgrid.cell,
              robots.xy, mask_ones)


def _advance_py(decide, step0, n_steps, seed, wp, robots, pucks, obst, pgrid, rgrid, scratch,
                memory, cparams, mask_ones):
    """Run up to n_steps steps of the pipeline; returns the steps done.

    The one definition of the step: compiled by ``compiled_advance`` for
    compiled controllers, run as Python by ``python_advance``.
    """
    obs = scratch.obs
    cmd = scratch.cmd
    status = scratch.status
    n = robots.xy.shape[0]
    done = 0
    per = int(wp.control_steps)
    phase = step0 % per      # steps into the control period and the period's index,
    period = step0 // per    # counted on instead of divided out at every step
    for s in range(n_steps):
        step = step0 + s
        tick = phase == 0
        build_robot_grid(robots, rgrid, mask_ones)
        if tick:
            sense_all(step, wp, scratch.sector_geom, scratch.sector_edges,
                      scratch.sector_lookup, robots, pucks, obst, pgrid, rgrid, obs, scratch.ws,
                      scratch.near, scratch.conc_dirs, scratch.conc_spans, scratch.conc_sums,
                      cmd)
            for i in range(n):
                prefill_command(cmd[i], wp.sense_mask)
                status[4] = i
                status[5] = step
                decide(obs[i], memory[i], cparams, seed, i, period, cmd[i])
                f = check_command(cmd[i], wp.v_max, wp.omega_max)
                if f != 0:
                    status[0] = STATUS_FAULT
                    status[1] = i
                    status[2] = f
                    status[3] = step
                    return done
            track_all(wp, robots, cmd)
        move_all(wp, robots, obst, rgrid, scratch.cand, scratch.events, status, tick)
        grip_all(wp, robots, pucks, obst, pgrid, cmd, scratch.events, scratch.near,
                 scratch.settle, tick)
        done += 1
        phase += 1
        if phase == per:
            phase = 0
            period += 1
        if status[0] != STATUS_OK or pgrid.shape[2] != 0:
            return done  # a fault, a reached goal, or a full grid cell to be grown
    return done


class ThreadScratch(NamedTuple):
    """Per-thread buffers of the threaded loop (leading axis: one row per thread), and per
    robot a fault code and the threaded move's two flags; allocated once by ``swarm.run``
    when ``engine.threads`` > 1."""

    ws: np.ndarray           # (T, 5, 6)
    near: np.ndarray         # (T, p) int32
    conc_dirs: np.ndarray    # (T, B, 3)
    conc_spans: np.ndarray   # (T, B, 3) int64
    conc_sums: np.ndarray    # (T, 5, 2) int64
    faults: np.ndarray       # (n,) int64, fault code of each robot's last command
    crowded: np.ndarray      # (n,) int64, another robot within reach of its move
    clipped: np.ndarray      # (n,) int64, its move was clipped


def make_thread_scratch(threads: int, scratch: Scratch) -> ThreadScratch:
    """Buffers for ``threads`` threads, shaped like the one-thread ``scratch``."""
    def rows(a: np.ndarray) -> np.ndarray:
        return np.zeros((threads,) + a.shape, a.dtype)
    return ThreadScratch(rows(scratch.ws), rows(scratch.near), rows(scratch.conc_dirs),
                         rows(scratch.conc_spans), rows(scratch.conc_sums),
                         *(np.zeros(scratch.obs.shape[0], np.int64) for _ in range(3)))


@njit(cache=True, _nrt=False, parallel=True)
def decide_all_threads(decide, step, seed, wp, obs, memory, cparams, cmd, faults):
    """The 'decide' stage over robots in parallel: robot i's command row, pre-filled as in
    the one-thread loop, then ``decide`` and the check; its fault code into faults[i]."""
    for i in prange(obs.shape[0]):
        prefill_command(cmd[i], wp.sense_mask)
        decide(obs[i], memory[i], cparams, seed, np.int64(i), step, cmd[i])
        faults[i] = check_command(cmd[i], wp.v_max, wp.omega_max)


def _advance_threads_py(decide, step0, n_steps, seed, wp, robots, pucks, obst, pgrid, rgrid,
                        scratch, memory, cparams, mask_ones, tscratch):
    """``_advance_py`` with the per-robot stages (sense, decide and its check, track) run
    over robots in parallel, and the moves of robots that no other robot can touch in
    the step (``move_all_threads``); the other moves and the grip stay in index order.

    Every parallel stage reads the world and writes only robot i's own rows (and its
    thread's scratch), so a run equals the one-thread run bit for bit. A fault is that
    of the lowest robot, as in index order; the robots after it have decided too, but
    the run stops there all the same. An exception raised inside a threaded ``decide``
    cannot be placed (status[4] = -1).
    """
    obs = scratch.obs
    cmd = scratch.cmd
    status = scratch.status
    faults = tscratch.faults
    n = robots.xy.shape[0]
    done = 0
    per = int(wp.control_steps)
    phase = step0 % per      # steps into the control period and the period's index,
    period = step0 // per    # counted on instead of divided out at every step
    for s in range(n_steps):
        step = step0 + s
        tick = phase == 0
        build_robot_grid(robots, rgrid, mask_ones)
        if tick:
            sense_all_threads(step, wp, scratch.sector_geom, scratch.sector_edges,
                              scratch.sector_lookup, robots, pucks, obst, pgrid, rgrid, obs,
                              tscratch.ws, tscratch.near, tscratch.conc_dirs,
                              tscratch.conc_spans, tscratch.conc_sums, cmd)
            status[4] = -1
            status[5] = step
            decide_all_threads(decide, period, seed, wp, obs, memory, cparams, cmd,
                               faults)
            for i in range(n):
                if faults[i] != 0:
                    status[0] = STATUS_FAULT
                    status[1] = i
                    status[2] = faults[i]
                    status[3] = step
                    return done
            track_all_threads(wp, robots, cmd)
        move_all_threads(wp, robots, obst, rgrid, scratch.cand, tscratch.crowded,
                         tscratch.clipped, scratch.events, status, tick)
        grip_all(wp, robots, pucks, obst, pgrid, cmd, scratch.events, scratch.near,
                 scratch.settle, tick)
        done += 1
        phase += 1
        if phase == per:
            phase = 0
            period += 1
        if status[0] != STATUS_OK or pgrid.shape[2] != 0:
            return done
    return done


# the compiled run loop's record state (``Recorder.state``, int64)
REC_ROW = 0        # the next row of ``store`` to write
REC_ROWS = 1       # rows in ``store``
REC_STEP = 2       # the step of the last record the loop wrote (-1: none)
REC_CLUSTERS = 3   # its cluster count
REC_HELD = 4       # its pucks held
REC_SIZE = 5


@njit(cache=True, _nrt=False)
def gathered(n_pucks, n_clusters, n_held, gripper_mode):
    """The end test of a run: its pucks form one cluster and none is lifted (a puck in
    Beckers' scoop is pushed along the floor, so holding it does not count)."""
    return n_pucks > 0 and n_clusters == 1 and (n_held == 0 or gripper_mode == MODE_BECKERS)


@njit(cache=True, _nrt=False)
def steps_to_record(step, record_steps, total_steps):
    """Steps from ``step`` to the next record: the next multiple of ``record_steps``, or
    the limit if that comes first."""
    return min((step // record_steps + 1) * record_steps, total_steps) - step


class Recorder(NamedTuple):
    """What the compiled run loop records into (``swarm.record.RecordStore`` rows) and the
    labelling's buffers; ``state`` (REC_SIZE,) int64 carries the rows and the last
    record's outcome."""

    store: Any               # swarm.record.RecordStore
    label_holder: np.ndarray  # (p,) holders the labelling sees
    cgrid: CsrGrid           # the labelling's cell list
    parent: np.ndarray       # (p,) int32
    labels: np.ndarray       # (p,) int32
    sizes: np.ndarray        # (p,) int32
    centroids: np.ndarray    # (p, 2)
    floor: np.ndarray        # (p,) int8
    state: np.ndarray        # (REC_SIZE,) int64


@njit(cache=True, _nrt=False)
def _record_due(step, total_steps, record_steps, wp, robots, pucks, pgrid, status, memory, rec):
    """After a chunk of the run loop: write the record due at ``step``, if any; whether
    the loop goes on. It stops after a fault, a reached goal, a full puck-grid cell, the
    run's end (``gathered``), and before a record it leaves to the caller: one over
    non-finite controller memory (the caller names robot and slot) or into a full
    ``store``."""
    if status[0] != STATUS_OK:
        return False
    st = rec.state
    if step % record_steps == 0 or step == total_steps:
        for i in range(memory.shape[0]):
            for j in range(memory.shape[1]):
                if not math.isfinite(memory[i, j]):
                    return False
        if st[REC_ROW] == st[REC_ROWS]:
            return False
        n_clusters, n_held = record_world(
            rec.store, st[REC_ROW], step * wp.dt, robots.xy, robots.theta, robots.holding,
            pucks, rec.label_holder, wp.cluster_dist, rec.cgrid, rec.parent, rec.labels,
            rec.sizes, rec.centroids, rec.floor)
        st[REC_ROW] += 1
        st[REC_STEP] = step
        st[REC_CLUSTERS] = n_clusters
        st[REC_HELD] = n_held
        if gathered(pucks.xy.shape[0], n_clusters, n_held, wp.gripper_mode):
            return False
    return pgrid.shape[2] == 0


_advance = njit(cache=True, _nrt=False)(_advance_py)
_advance_threads = njit(cache=True, _nrt=False)(_advance_threads_py)


def _run_py(decide, step0, total_steps, record_steps, seed, wp, robots, pucks, obst, pgrid,
            rgrid, scratch, memory, cparams, mask_ones, tscratch, rec):
    """``_advance_py`` (``_advance_threads_py`` with ``tscratch``; None: one thread) record
    interval after record interval up to ``total_steps``, each record written as it
    falls due (``_record_due``): one call for a whole run unless it stops. Returns the
    steps done."""
    step = step0
    while step < total_steps:
        chunk = steps_to_record(step, record_steps, total_steps)
        if tscratch is None:   # resolved when compiled: the argument's type is None
            step += _advance(decide, step, chunk, seed, wp, robots, pucks, obst, pgrid,
                             rgrid, scratch, memory, cparams, mask_ones)
        else:
            step += _advance_threads(decide, step, chunk, seed, wp, robots, pucks, obst,
                                     pgrid, rgrid, scratch, memory, cparams, mask_ones,
                                     tscratch)
        if not _record_due(step, total_steps, record_steps, wp, robots, pucks, pgrid,
                           scratch.status, memory, rec):
            break
    return step - step0


def _fingerprint(x: Any) -> Any:
    """What numba's type of ``x`` depends on (arrays: dtype, ndim, layout and flags;
    tuples: their class and items), at a fraction of the cost of ``numba.typeof``."""
    if isinstance(x, np.ndarray):
        f = x.flags
        return (x.dtype.str, x.ndim, f.c_contiguous, f.f_contiguous, f.writeable, f.aligned)
    if isinstance(x, tuple):
        return (type(x), *(_fingerprint(v) for v in x))
    return type(x)


def _loop_signature(wp: WorldParams, robots: Robots, pucks: Pucks, obst: Obstacles,
                    pgrid: PuckGrid, rgrid: CsrGrid, scratch: Scratch) -> types.Signature:
    ty = numba.typeof
    return types.int64(types.FunctionType(DECIDE_SIG), types.int64, types.int64, types.int64,
                       ty(wp), ty(robots), ty(pucks), ty(obst), ty(pgrid), ty(rgrid),
                       ty(scratch), types.float64[:, ::1], types.float64[::1],
                       types.int64[::1])


class _Addresses(NamedTuple):
    """What numba's first-class function unboxing reads from a compile result."""

    fndesc: Any
    library: Any


class _FixedAddress(NamedTuple):
    address: int

    def get_pointer_to_function(self, name: str) -> int:
        return self.address


class BoundDecide:
    """A compiled ``decide`` as the loop's first-class function argument, its two machine
    addresses (the C wrapper and the native entry, which propagates exceptions) looked up
    once.

    Passed the dispatcher itself, numba looks both up through Python at every call of
    the loop (hashing the signature's types twice): about 250 us per call (a call of one
    step: about 300 us before, 30 us now). numba's
    unboxing asks an argument for ``__wrapper_address__()`` and, if it is a
    ``Dispatcher``, for ``get_compile_result(sig)`` (for the native entry); this object
    answers both from the addresses of the dispatcher's own ``DECIDE_SIG`` overload, so
    the loop calls exactly the code it would call with the dispatcher (tested).
    """

    def __init__(self, dispatcher: Any) -> None:
        if not isinstance(dispatcher, Dispatcher):
            raise TypeError(f"decide: {dispatcher!r} is not a compiled (numba) function; a "
                            "compiled controller's decide is @njit(DECIDE_SIG)")
        cres = dispatcher.get_compile_result(DECIDE_SIG)
        self.dispatcher = dispatcher   # keeps the machine code alive
        lib = cres.library
        self._c_addr = lib.get_pointer_to_function(cres.fndesc.llvm_cfunc_wrapper_name)
        self._jit = _Addresses(cres.fndesc, _FixedAddress(
            lib.get_pointer_to_function(cres.fndesc.llvm_func_name)))

    @property
    def __class__(self):  # noqa: D105 - numba takes the native entry only from a Dispatcher
        return Dispatcher

    def __wrapper_address__(self) -> int:
        return self._c_addr

    def get_compile_result(self, sig: Any) -> _Addresses:
        return self._jit


class CompiledLoop:
    """The compiled loop of one argument signature, called like ``_advance_py``.

    Calls the machine code's entry point directly (the signature is fixed, so numba's
    type dispatch per call is skipped) with ``decide`` as a ``BoundDecide`` (made once
    per dispatcher).
    """

    def __init__(self, dispatcher: Any, sig: types.Signature) -> None:
        self.dispatcher = dispatcher
        self.entry = dispatcher.overloads[sig.args].entry_point
        self._bound: dict[int, BoundDecide] = {}

    def bind(self, decide: Any) -> BoundDecide:
        b = self._bound.get(id(decide))
        if b is None or b.dispatcher is not decide:
            b = self._bound[id(decide)] = BoundDecide(decide)
        return b

    def __call__(self, decide: Any, *args: Any) -> int:
        return self.entry(self.bind(decide), *args)


_compiled: dict = {}


def compiled_advance(wp, robots, pucks, obst, pgrid, rgrid, scratch,
                     tscratch: ThreadScratch | None = None) -> CompiledLoop:
    """The machine-code loop for these argument types (compiled once, cached on disk).

    With ``tscratch`` the threaded loop (``_advance_threads_py``), which takes it as
    one more argument after ``mask_ones``.
    """
    # looked up by the arguments' fingerprint: typing the structs with numba.typeof at
    # every run cost about a millisecond
    key = _fingerprint((wp, robots, pucks, obst, pgrid, rgrid, scratch, tscratch))
    fn = _compiled.get(key)
    if fn is None:
        sig = _loop_signature(wp, robots, pucks, obst, pgrid, rgrid, scratch)
        py = _advance_py
        if tscratch is not None:
            sig = types.int64(*sig.args, numba.typeof(tscratch))
            py = _advance_threads_py
        fn = _compiled[key] = CompiledLoop(njit(sig, cache=True, _nrt=False)(py), sig)
    return fn


def compiled_run(wp, robots, pucks, obst, pgrid, rgrid, scratch, tscratch: ThreadScratch | None,
                 rec: Recorder) -> CompiledLoop:
    """The machine-code run loop (``_run_py``) for these argument types, called like it
    (compiled once, cached on disk)."""
    key = ("run", _fingerprint((wp, robots, pucks, obst, pgrid, rgrid, scratch, tscratch, rec)))
    fn = _compiled.get(key)
    if fn is None:
        base = _loop_signature(wp, robots, pucks, obst, pgrid, rgrid, scratch).args
        sig = types.int64(base[0], types.int64, types.int64, types.int64, *base[3:],
                          numba.typeof(tscratch), numba.typeof(rec))
        fn = _compiled[key] = CompiledLoop(njit(sig, cache=True, _nrt=False)(_run_py), sig)
    return fn


_ENTRIES: dict = {}


def entry_point(dispatcher: Any, args: tuple) -> Any:
    """The compiled overload of ``dispatcher`` for ``args``' types, to call directly (no
    per-call type resolution); compiled or loaded from the cache on first use, then
    looked up by the arguments' fingerprint (typing the structs costs about a
    millisecond)."""
    key = (dispatcher, _fingerprint(args))
    fn = _ENTRIES.get(key)
    if fn is None:
        fn = _ENTRIES[key] = dispatcher.compile(tuple(numba.typeof(a) for a in args))
    return fn


def python_advance(decide, step0, n_steps, seed, wp, robots, pucks, obst, pgrid, rgrid,
                   scratch, memory, cparams, mask_ones):
    """The same pipeline driven from Python (for Python controllers): same kernels, order.

    Returns (steps done, exception raised by ``decide`` or None). A raising
    ``decide`` ends the loop with ``FAULT_RAISED``.
    """
    raised: list = []

    def guarded(obs, mem, p, sd, robot, step, out):
        try:
            decide(obs, mem, p, sd, robot, step, out)
        except Exception as exc:  # noqa: BLE001 - reported as a fault with context
            raised.append(exc)
            out[:] = np.nan

    done = _advance_py(guarded, step0, n_steps, seed, wp, robots, pucks, obst, pgrid, rgrid,
                       scratch, memory, cparams, mask_ones)
    if raised:
        scratch.status[2] = FAULT_RAISED
        return done, raised[0]
    return done, None
