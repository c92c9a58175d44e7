"""World state as a struct of arrays: one row per robot or puck.

``Robots`` and ``Pucks`` are ``NamedTuple``s of numpy arrays (numba passes them
to kernels as tuples of arrays). Fields are never rebound; arrays are updated in
place, each by the one stage that owns it (see ``swarm.step``). Cold metadata
(names, scenario text) stays on the Python side in ``swarm.run``.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from swarm.kernels import rng
from swarm.kernels.collide import obstacle_clearance
from swarm.kernels.place import disc_cells, first_overlap, place_discs
from swarm.params import WorldParams
from swarm.scenario import Scenario, ScenarioError, puck_layout_points


class Robots(NamedTuple):
    xy: np.ndarray            # (n, 2) m                         owner: move
    theta: np.ndarray         # (n,) rad, in (-pi, pi]           owner: move
    cs: np.ndarray            # (n, 2) cos, sin of theta (cache)  owner: move
    v: np.ndarray             # (n,) m/s applied                 owner: track
    omega: np.ndarray         # (n,) rad/s applied               owner: track
    holding: np.ndarray       # (n,) int64 pucks held            owner: grip
    held: np.ndarray          # (n, capacity) int64 puck ids, -1 owner: grip
    blocked: np.ndarray       # (n,) int64, a move of the control period clipped  owner: move
    grip_event: np.ndarray    # (n,) int64, scoop released in the control period  owner: grip
    ref_xy: np.ndarray        # (n, 2) m, Kanayama reference     owner: track
    ref_theta: np.ndarray     # (n,) rad                         owner: track
    ref_cs: np.ndarray        # (n, 2) cos, sin of ref_theta      owner: track
    ref_valid: np.ndarray     # (n,) int64                       owner: track
    path_length: np.ndarray   # (n,) m travelled                 owner: move
    min_clearance: np.ndarray  # (n,) m to walls/obstacles        owner: move
    # the last move, for the swept gripper and puck-ahead tests: its start pose and the
    # time it translated along its arc (dt, or less when clipped; 0 before the first)
    start_xy: np.ndarray      # (n, 2) m                         owner: move
    start_cs: np.ndarray      # (n, 2) cos, sin of the start heading owner: move
    move_time: np.ndarray     # (n,) s                           owner: move
    # the same over the control period so far (one move when it is one step), for the
    # swept puck-ahead sense: its start pose and the time translated along its arc
    period_xy: np.ndarray     # (n, 2) m                         owner: move
    period_cs: np.ndarray     # (n, 2) cos, sin                  owner: move
    period_move_time: np.ndarray  # (n,) s                       owner: move


class Pucks(NamedTuple):
    xy: np.ndarray            # (p, 2) m, Fortran order          owner: grip
    level: np.ndarray         # (p,) int64 stack level, 0 floor  owner: grip
    holder: np.ndarray        # (p,) int64 robot or -1           owner: grip


class Obstacles(NamedTuple):
    circles: np.ndarray       # (k, 3): cx, cy, r
    rects: np.ndarray         # (k, 5): cx, cy, half_w, half_h, angle (rad)


def make_obstacles(s: Scenario) -> Obstacles:
    circles = [(o.x, o.y, o.radius) for o in s.obstacles if o.kind == "circle"]
    rects = [(o.x, o.y, o.width / 2, o.height / 2, math.radians(o.angle_deg))
             for o in s.obstacles if o.kind == "rect"]
    return Obstacles(np.array(circles, np.float64).reshape(-1, 3),
                     np.array(rects, np.float64).reshape(-1, 5))


def _start_poses(s: Scenario, wp: WorldParams, obst: Obstacles, seed: int) -> np.ndarray:
    """Random non-overlapping start poses (docs/models.md), or the scenario's own."""
    n = s.robots.count
    R = wp.robot_radius
    cells = disc_cells(n)
    if s.robots.start_poses is not None:
        poses = np.array(s.robots.start_poses, np.float64).reshape(n, 3)
        i = first_overlap(poses, R, wp.width, wp.height, obst.circles, obst.rects, cells)
        if i >= 0:
            raise ScenarioError(f"robots.start_poses[{i}]: robot {i} at "
                                f"({poses[i, 0]}, {poses[i, 1]}) overlaps a wall, an "
                                "obstacle or an earlier robot")
        return poses
    poses = np.zeros((n, 3))
    i = place_discs(seed, rng.STREAM_START_POSE, True, R, wp.width, wp.height, obst.circles,
                    obst.rects, s.robots.placement_tries, poses, cells)
    if i >= 0:
        raise ScenarioError(
            f"robots.count: could not place robot {i + 1} of {n} without overlap after "
            f"robots.placement_tries = {s.robots.placement_tries} tries in the "
            f"{wp.width} x {wp.height} m arena; lower robots.count or enlarge the arena")
    return poses


def _random_pucks(s: Scenario, obst: Obstacles, seed: int) -> np.ndarray:
    n = s.pucks.count
    pts = np.zeros((n, 2))
    k = place_discs(seed, rng.STREAM_PUCK_LAYOUT, False, s.pucks.radius, s.arena.width,
                    s.arena.height, obst.circles, obst.rects, s.pucks.placement_tries, pts,
                    disc_cells(n))
    if k >= 0:
        raise ScenarioError(f"pucks.count: could not place puck {k + 1} of "
                            f"{n} without overlap after pucks.placement_tries = "
                            f"{s.pucks.placement_tries} tries; lower pucks.count")
    return pts


def initial_state(s: Scenario, wp: WorldParams, seed: int) -> tuple[Robots, Pucks, Obstacles]:
    """The world at step 0 for a scenario and a run seed."""
    obst = make_obstacles(s)
    pts = puck_layout_points(s)
    if pts is None:
        puck_xy = _random_pucks(s, obst, seed)
    else:
        puck_xy = pts
        if len(obst.circles) or len(obst.rects):
            for k, (x, y) in enumerate(puck_xy):
                if obstacle_clearance(x, y, obst.circles, obst.rects) < s.pucks.radius:
                    raise ScenarioError(f"pucks: puck {k} at ({x:.4g}, {y:.4g}) lies inside "
                                        "a static obstacle")
    p = puck_xy.shape[0]
    # Fortran order: x and y columns each contiguous, for the SIMD sensor loops
    pucks = Pucks(np.asfortranarray(puck_xy), np.zeros(p, np.int64),
                  np.full(p, -1, np.int64))
    poses = _start_poses(s, wp, obst, seed)
    n = s.robots.count
    cap = int(wp.capacity)
    robots = Robots(
        # np.array copies: a (1, 2) slice is already contiguous, and ascontiguousarray
        # would hand back views that alias each other (found with one robot)
        xy=np.array(poses[:, :2], order="C"), theta=np.array(poses[:, 2]),
        cs=_unit_rows(poses[:, 2]),
        v=np.zeros(n), omega=np.zeros(n), holding=np.zeros(n, np.int64),
        held=np.full((n, cap), -1, np.int64), blocked=np.zeros(n, np.int64),
        grip_event=np.zeros(n, np.int64), ref_xy=np.array(poses[:, :2], order="C"),
        ref_theta=np.zeros(n), ref_cs=np.zeros((n, 2)), ref_valid=np.zeros(n, np.int64),
        path_length=np.zeros(n), min_clearance=np.full(n, np.inf),
        start_xy=np.array(poses[:, :2], order="C"), start_cs=_unit_rows(poses[:, 2]),
        move_time=np.zeros(n), period_xy=np.array(poses[:, :2], order="C"),
        period_cs=_unit_rows(poses[:, 2]), period_move_time=np.zeros(n))
    return robots, pucks, obst


def _unit_rows(theta: np.ndarray) -> np.ndarray:
    """(n, 2) rows cos, sin of theta, C-contiguous (a fresh array each call)."""
    return np.ascontiguousarray(np.stack([np.cos(theta), np.sin(theta)], axis=1))
