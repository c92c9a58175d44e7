"""The engine's step written in plain NumPy: the baseline of the scale benchmark.

This is what a careful NumPy programmer would write for the same model
(docs/models.md, the stage order of ``swarm.step``): every stage is vectorised over
robots and pucks with whole-array operations, and only the parts whose result
depends on index order (robots that may touch each other while moving, robots
that scoop or put down a puck) fall back to a Python loop over just those
robots. No numba is used for the step itself; the controller's ``decide`` is
the same compiled function the engine calls, called once per robot from
Python (the baseline measures the step, not a re-implemented controller).

Stages, per step::

    sense  IR bits (walls, other robots), concentration counts C_i and the
           bearing and distance of their pucks' centroids (whole arena), puck ahead,
           cluster ahead, pose/velocity/time fields
    decide ctrl.decide(obs[i], memory[i], params, seed, i, step, cmd[i])
    track  Kanayama law (MODE_HEADING) or (v, omega) as given, clipped
    move   exact arc; clipped by bisection before any overlap with a wall or
           a robot (robots in index order against the others' current poses)
    grip   swept scoop (forward only, first puck to enter the mouth, covered pucks
           stay), put down at the gripper point of the pose before the move, with
           stacking (refused through a wall), settling piles, Beckers release in
           the scoop where the gripper was as the extra puck came in (on that puck
           at a wall); held pucks follow (one control period per step)

Scope: walls and robots only (static obstacles raise ``NotImplementedError``).
The floating-point formulas are the engine's, term for term, so observations
agree exactly on the worlds of ``tests/benchmarks/test_numpy_baseline.py``.

Cost: O(n_robots * n_pucks) per step for the whole-arena detectors and
O(n_robots^2) for the neighbour tests (computed in row blocks to bound memory);
this is the baseline's honest cost, not the engine's.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from swarm.controller import (
    CMD_GRIP,
    CMD_HEADING,
    CMD_MODE,
    CMD_OMEGA,
    CMD_SENSE,
    CMD_SIZE,
    CMD_SPEED,
    CMD_V,
    GRIP_DROP,
    GRIP_KEEP,
    GRIP_PICK,
    MODE_HEADING,
    MODE_VELOCITY,
    OBS_BLOCKED,
    OBS_CLUSTER_AHEAD,
    OBS_CONC,
    OBS_CONC_BEARING,
    OBS_CONC_DISTANCE,
    OBS_DT,
    OBS_GOAL_BEARING,
    OBS_GOAL_DISTANCE,
    OBS_GRIP_EVENT,
    OBS_GRIP_MODE,
    OBS_HAS_GOAL,
    OBS_HOLDING,
    OBS_IR,
    OBS_OMEGA,
    OBS_OMEGA_MAX,
    OBS_PUCK_AHEAD,
    OBS_SECTOR_HALF,
    OBS_SIZE,
    OBS_THETA,
    OBS_TIME,
    OBS_V,
    OBS_V_MAX,
    OBS_X,
    OBS_Y,
    OPTIONAL_SENSES,
    SECTOR_CENTRES,
    SENSE_BIT_CLUSTER_AHEAD,
    SENSE_BIT_CONCENTRATION,
    params_to_array,
)
from swarm.kernels.fixed import FIX_SCALE, FIX_UNIT
from swarm.params import MODE_BECKERS, world_params
from swarm.scenario import Scenario
from swarm.state import initial_state

N_SECTORS = 5
CLIP_ITERS = 16        # bisection halvings, as swarm.kernels.collide.CLIP_ITERS
OVERLAP_EPS = 1e-12    # m, contact allowed, interpenetration not (as the engine)
BLOCK_ELEMENTS = 1 << 21  # robot x puck (or robot x robot) elements per block: ~16 MB float64
_TOL = 1.0 + 1e-9      # command range tolerance, as swarm.step

EVENT_NAMES = ("pickups", "drops", "clipped_moves", "releases", "drops_refused")
SERIES_Z = 1e-4        # |omega t / 2| below which tan(z) / z is a series (as the engine)
ZONE_EPS = 1e-12       # m, a path point on a puck-ahead zone edge counts (as the engine)


# ---- sector tables (the baseline's own, from the sector centres and half-width) ------

def sector_geometry(centres_rad: tuple[float, ...], half_rad: float) -> np.ndarray:
    """(5, 6): cos/sin of each sector's clockwise edge, counter-clockwise edge, mid."""
    rows = []
    for c in centres_rad:
        lo, hi = c - half_rad, c + half_rad
        rows.append((math.cos(lo), math.sin(lo), math.cos(hi), math.sin(hi), math.cos(c),
                     math.sin(c)))
    return np.array(rows, np.float64)


def sector_boundaries(centres_rad: tuple[float, ...], half_rad: float
                      ) -> tuple[np.ndarray, np.ndarray]:
    """Distinct edges (B, 2), clockwise first, and lookup (B + 1,): a direction strictly
    counter-clockwise of m edges lies in sector lookup[m] (-1: none); a direction on a
    shared edge belongs to the clockwise sector."""
    angles = sorted({round(c + d * half_rad, 12) for c in centres_rad for d in (-1.0, 1.0)})
    edges = np.array([(math.cos(a), math.sin(a)) for a in angles], np.float64)
    lookup = np.full(len(angles) + 1, -1, np.int64)
    for k, c in enumerate(centres_rad):
        lookup[angles.index(round(c - half_rad, 12)) + 1] = k
    return edges, lookup


# ---- a world point seen from a moving robot (the engine's rational form in sigma) ----

def sigma_of_time(omega: float, t: float) -> float:
    z = 0.5 * omega * t
    if abs(z) < SERIES_Z:
        return t * (1.0 + z * z / 3.0)
    return 2.0 * math.tan(z) / omega


def path_point(x0: float, y0: float, v: float, omega: float, sigma: float
               ) -> tuple[float, float]:
    h = 0.5 * omega * sigma
    h2 = h * h
    den = 1.0 + h2
    return ((x0 * (1.0 - h2) + y0 * omega * sigma - v * sigma) / den,
            (-x0 * omega * sigma + y0 * (1.0 - h2) + v * h * sigma) / den)


def path_line_roots(x0: float, y0: float, v: float, omega: float, nx: float, ny: float,
                    c: float) -> list[float]:
    """sigma at which the path of robot-frame (x0, y0) meets nx x + ny y = c."""
    a2 = -(nx * x0 + ny * y0 + c) * omega * omega * 0.25 + ny * v * omega * 0.5
    a1 = nx * (y0 * omega - v) - ny * x0 * omega
    a0 = nx * x0 + ny * y0 - c
    if a2 == 0.0:
        return [] if a1 == 0.0 else [-a0 / a1]
    disc = a1 * a1 - 4.0 * a2 * a0
    if disc < 0.0:
        return []
    sq = math.sqrt(disc)
    q = -0.5 * (a1 + (sq if a1 >= 0.0 else -sq))
    return [0.0] if q == 0.0 else [q / a2, a0 / q]


def in_zone(x: float, y: float, near_x: float, far_x: float, tan_a: float, eps: float) -> bool:
    return near_x - eps <= x <= far_x + eps and abs(y) <= x * tan_a + eps


def path_meets_zone(x0: float, y0: float, v: float, omega: float, sigma_end: float,
                    near_x: float, far_x: float, tan_a: float) -> bool:
    if in_zone(x0, y0, near_x, far_x, tan_a, 0.0):
        return True
    lines = ((1.0, 0.0, near_x), (1.0, 0.0, far_x), (tan_a, -1.0, 0.0), (tan_a, 1.0, 0.0))
    for nx, ny, c in lines:
        for sg in path_line_roots(x0, y0, v, omega, nx, ny, c):
            if 0.0 <= sg <= sigma_end and in_zone(*path_point(x0, y0, v, omega, sg), near_x,
                                                  far_x, tan_a, ZONE_EPS):
                return True
    return False


# ---- elementwise geometry (the engine's formulas, vectorised) -----------------

def wrap_angle(a: np.ndarray) -> np.ndarray:
    """Angles wrapped to (-pi, pi]."""
    a = np.asarray(a, np.float64)
    inside = (a > -math.pi) & (a <= math.pi)
    b = a - 2.0 * math.pi * np.floor((a + math.pi) / (2.0 * math.pi))
    b = np.where(b <= -math.pi, math.pi, b)
    return np.where(inside, a, b)


def arc_displacement(ct, st, v, omega, dt):  # noqa: ANN001, ANN201 - arrays or scalars
    """(dx, dy) along exact arcs; a series near omega = 0 (as the engine)."""
    phi = omega * dt
    small = np.abs(phi) < 1e-6
    with np.errstate(divide="ignore", invalid="ignore"):
        s = np.where(small, dt * (1.0 - phi * phi / 6.0), np.sin(phi) / omega)
        c = np.where(small, dt * (phi / 2.0 - phi * phi * phi / 24.0),
                     (1.0 - np.cos(phi)) / omega)
    return v * (ct * s - st * c), v * (st * s + ct * c)


def wall_clearance(x, y, width: float, height: float):  # noqa: ANN001, ANN201
    return np.minimum(np.minimum(x, width - x), np.minimum(y, height - y))


def _in_wedge(dx, dy, lx, ly, hx, hy, mx, my):  # noqa: ANN001, ANN202
    return (lx * dy - ly * dx >= 0.0) & (hx * dy - hy * dx <= 0.0) & (mx * dx + my * dy >= 0.0)


def _seg_point_dist2(ax, ay, bx, by, px, py):  # noqa: ANN001, ANN202
    ex = bx - ax
    ey = by - ay
    L2 = ex * ex + ey * ey
    with np.errstate(divide="ignore", invalid="ignore"):
        t = ((px - ax) * ex + (py - ay) * ey) / L2
    t = np.where(L2 > 0.0, np.where(t < 0.0, 0.0, np.where(t > 1.0, 1.0, t)), 0.0)
    qx = ax + t * ex - px
    qy = ay + t * ey - py
    return qx * qx + qy * qy


def sector_hits_disc(ox, oy, reach, lx, ly, hx, hy, mx, my, cx, cy, cr):  # noqa: ANN001, ANN201
    """Sector (apex o, radius reach, edges l/h, mid m) and disc (c, cr) share a point."""
    dx = cx - ox
    dy = cy - oy
    d2 = dx * dx + dy * dy
    inside = d2 <= cr * cr
    inw = _in_wedge(dx, dy, lx, ly, hx, hy, mx, my)
    lim = reach + cr
    r2 = cr * cr
    seg = (_seg_point_dist2(ox, oy, ox + reach * lx, oy + reach * ly, cx, cy) <= r2) | \
        (_seg_point_dist2(ox, oy, ox + reach * hx, oy + reach * hy, cx, cy) <= r2)
    return inside | np.where(inw, d2 <= lim * lim, seg)


def _support(ox, oy, reach, lx, ly, hx, hy, mx, my, nx: float, ny: float):  # noqa: ANN001, ANN202
    """max over the sector of p . n: its extent along the unit vector n."""
    best = ox * nx + oy * ny
    a = (ox + reach * lx) * nx + (oy + reach * ly) * ny
    b = (ox + reach * hx) * nx + (oy + reach * hy) * ny
    best = np.where(a > best, a, best)
    best = np.where(b > best, b, best)
    c = (ox + reach * nx) * nx + (oy + reach * ny) * ny
    return np.where(_in_wedge(nx, ny, lx, ly, hx, hy, mx, my) & (c > best), c, best)


def sector_hits_walls(ox, oy, reach, lx, ly, hx, hy, mx, my, width, height):  # noqa: ANN001, ANN201
    """The sector reaches past a wall of [0, width] x [0, height]."""
    args = (ox, oy, reach, lx, ly, hx, hy, mx, my)
    return (((ox + reach >= width) & (_support(*args, 1.0, 0.0) >= width))
            | ((ox - reach <= 0.0) & (_support(*args, -1.0, 0.0) >= 0.0))
            | ((oy + reach >= height) & (_support(*args, 0.0, 1.0) >= height))
            | ((oy - reach <= 0.0) & (_support(*args, 0.0, -1.0) >= 0.0)))


def _blocks(n_rows: int, n_cols: int) -> list[slice]:
    rows = max(1, BLOCK_ELEMENTS // max(1, n_cols))
    return [slice(a, min(n_rows, a + rows)) for a in range(0, n_rows, rows)]


# ---- the world ----------------------------------------------------------------

class NumpyWorld:
    """The state of one run as plain arrays, stepped by NumPy stages.

    Built from the same ``Scenario`` and seed as ``swarm.World`` (the start
    state comes from ``swarm.state.initial_state``), so both start identical.
    """

    def __init__(self, scenario: Scenario, seed: int,
                 senses: frozenset = OPTIONAL_SENSES) -> None:
        if scenario.obstacles:
            raise NotImplementedError("numpy_baseline models walls and robots only; "
                                      "the scenario has static obstacles")
        self.scenario = scenario
        self.seed = int(seed)
        self.wp = wp = world_params(scenario, senses)
        self.conc = bool(int(wp.sense_mask) & SENSE_BIT_CONCENTRATION)
        self.cluster = bool(int(wp.sense_mask) & SENSE_BIT_CLUSTER_AHEAD)
        if self.conc and scenario.sensors.concentration_range is not None:
            raise NotImplementedError("numpy_baseline models whole-arena concentration "
                                      "detectors only; sensors.concentration_range is set")
        robots, pucks, _ = initial_state(scenario, wp, self.seed)
        self.xy = np.array(robots.xy, np.float64)
        self.theta = np.array(robots.theta, np.float64)
        self.cs = np.array(robots.cs, np.float64)
        self.v = np.zeros(len(self.theta))
        self.omega = np.zeros(len(self.theta))
        self.holding = np.zeros(len(self.theta), np.int64)
        self.held = np.full((len(self.theta), int(wp.capacity)), -1, np.int64)
        self.blocked = np.zeros(len(self.theta), np.int64)
        self.grip_event = np.zeros(len(self.theta), np.int64)
        self.ref_xy = self.xy.copy()
        self.ref_theta = np.zeros(len(self.theta))
        self.ref_valid = np.zeros(len(self.theta), np.int64)
        self.path_length = np.zeros(len(self.theta))
        self.min_clearance = np.full(len(self.theta), np.inf)
        self.start_xy = self.xy.copy()           # the last move: start pose, translating time
        self.start_cs = self.cs.copy()
        self.move_time = np.zeros(len(self.theta))
        self.puck_xy = np.array(pucks.xy, np.float64)   # C order: one row per puck
        self.puck_level = np.array(pucks.level, np.int64)
        self.puck_holder = np.array(pucks.holder, np.int64)
        self.sector_geom = sector_geometry(SECTOR_CENTRES, wp.sector_half)
        self.edges, self.lookup = sector_boundaries(SECTOR_CENTRES, wp.sector_half)
        self.events = np.zeros(len(EVENT_NAMES), np.int64)
        self.goal_reached = -1

    @property
    def n_robots(self) -> int:
        return self.xy.shape[0]

    # ---- sense ----------------------------------------------------------------

    def _world_sectors(self) -> tuple[np.ndarray, ...]:
        """(lx, ly, hx, hy, mx, my), each (n, 5): sector vectors rotated by the headings."""
        c = self.cs[:, 0:1]
        s = self.cs[:, 1:2]
        g = self.sector_geom
        out = []
        for e in range(3):
            rx = g[None, :, 2 * e]
            ry = g[None, :, 2 * e + 1]
            out += [c * rx - s * ry, s * rx + c * ry]
        return tuple(out)

    def _ir_bits(self, ws: tuple[np.ndarray, ...]) -> np.ndarray:
        wp = self.wp
        n = self.n_robots
        reach, R = wp.ir_reach, wp.robot_radius
        x = self.xy[:, 0]
        y = self.xy[:, 1]
        bits = np.zeros((n, N_SECTORS), bool)
        near = np.flatnonzero(wall_clearance(x, y, wp.width, wp.height) <= reach)
        if near.size:
            ox = x[near, None]
            oy = y[near, None]
            bits[near] = sector_hits_walls(ox, oy, reach, *(w[near] for w in ws),
                                           wp.width, wp.height)
        lim = reach + R
        for rows in _blocks(n, n):
            dx = x[None, :] - x[rows, None]
            dy = y[None, :] - y[rows, None]
            close = dx * dx + dy * dy <= lim * lim
            close[np.arange(close.shape[0]), np.arange(n)[rows]] = False
            ii, jj = np.nonzero(close)
            if ii.size == 0:
                continue
            ii = ii + rows.start
            hit = sector_hits_disc(x[ii, None], y[ii, None], reach,
                                   *(w[ii] for w in ws), x[jj, None], y[jj, None], R)
            np.logical_or.at(bits, ii, hit)
        return bits

    def _concentration(self, obs: np.ndarray) -> None:
        """Floor pucks per sector, whole arena, normalised (docs/models.md), and the bearing
        and distance of each sector's centroid from int64 fixed-point coordinate sums (as the
        engine)."""
        n = self.n_robots
        x = self.xy[:, 0]
        y = self.xy[:, 1]
        c = self.cs[:, 0]
        s = self.cs[:, 1]
        floor = self.puck_holder < 0
        px = self.puck_xy[floor, 0]
        py = self.puck_xy[floor, 1]
        qx = (px * FIX_SCALE).astype(np.int64)   # truncated, as swarm.kernels.fixed.fixed
        qy = (py * FIX_SCALE).astype(np.int64)
        e = self.edges
        lookup = self.lookup
        tiled = e.shape[0] == 6 and lookup[0] == -1 and lookup[6] == -1
        counts = np.zeros((n, N_SECTORS))
        sum_x = np.zeros((n, N_SECTORS), np.int64)
        sum_y = np.zeros((n, N_SECTORS), np.int64)
        for rows in _blocks(n, px.size):
            dx = px[None, :] - x[rows, None]
            dy = py[None, :] - y[rows, None]
            cb = c[rows, None]
            sb = s[rows, None]
            fx = cb * dx + sb * dy
            fy = -sb * dx + cb * dy
            front = (fx > 0.0) | ((fx == 0.0) & (fy > 0.0))
            if tiled:  # the engine's fast path: four inner edges, sector lookup[m + 1]
                m = sum((e[k, 0] * fy - e[k, 1] * fx > 0.0).astype(np.int64)
                        for k in range(1, 5)) + 1
            else:
                m = sum((e[k, 0] * fy - e[k, 1] * fx > 0.0).astype(np.int64)
                        for k in range(e.shape[0]))
            sector = np.where(front, lookup[m], -1)
            nb = sector.shape[0]
            code = np.where(sector >= 0, sector, N_SECTORS) + (N_SECTORS + 1) * \
                np.arange(nb)[:, None]
            counts[rows] = np.bincount(code.ravel(), minlength=nb * (N_SECTORS + 1)) \
                .reshape(nb, N_SECTORS + 1)[:, :N_SECTORS]
            for k in range(N_SECTORS):   # integer sums: exact, as the engine's
                mine = sector == k
                sum_x[rows, k] = np.where(mine, qx[None, :], 0).sum(axis=1)
                sum_y[rows, k] = np.where(mine, qy[None, :], 0).sum(axis=1)
        with np.errstate(invalid="ignore", divide="ignore"):
            dx = (sum_x / counts) * FIX_UNIT - x[:, None]
            dy = (sum_y / counts) * FIX_UNIT - y[:, None]
        bearing = np.arctan2(-s[:, None] * dx + c[:, None] * dy, c[:, None] * dx + s[:, None] * dy)
        obs[:, OBS_CONC_BEARING:OBS_CONC_BEARING + N_SECTORS] = np.where(counts > 0.0, bearing,
                                                                         0.0)
        obs[:, OBS_CONC_DISTANCE:OBS_CONC_DISTANCE + N_SECTORS] = np.where(
            counts > 0.0, np.sqrt(dx * dx + dy * dy), 0.0)
        total = counts[:, 0] + counts[:, 1] + counts[:, 2] + counts[:, 3] + counts[:, 4]
        with np.errstate(invalid="ignore", divide="ignore"):
            obs[:, OBS_CONC:OBS_CONC + N_SECTORS] = np.where(total[:, None] > 0.0,
                                                             counts / total[:, None], counts)

    def _ahead(self, obs: np.ndarray) -> None:
        """Puck-ahead count and the cluster size around the nearest puck ahead.

        The zone (robot frame): ``R + r <= x <= R + r + ahead_reach``,
        ``|y| <= x tan(angle)``; a puck is ahead when it lies in it now or the
        zone passed over it during the translating part of the last move.
        """
        wp = self.wp
        n = self.n_robots
        near_x = wp.gripper_offset
        far_x = wp.gripper_offset + wp.ahead_reach
        tan_a = wp.ahead_tan
        floor = np.flatnonzero(self.puck_holder < 0)
        px = self.puck_xy[floor, 0]
        py = self.puck_xy[floor, 1]
        count = np.zeros(n)
        nearest = np.full(n, -1, np.int64)
        x = self.xy[:, 0]
        y = self.xy[:, 1]
        T = self.move_time
        sweep = (T > 0.0) & ((self.v != 0.0) | (self.omega != 0.0))
        sigma_end = np.array([sigma_of_time(float(w), float(tt)) if sw else 0.0
                              for w, tt, sw in zip(self.omega, T, sweep, strict=True)])
        for rows in _blocks(n, px.size):
            c = self.cs[rows, 0:1]
            s = self.cs[rows, 1:2]
            dx = px[None, :] - x[rows, None]
            dy = py[None, :] - y[rows, None]
            xr = c * dx + s * dy
            yr = -s * dx + c * dy
            ok = (near_x <= xr) & (xr <= far_x) & (np.abs(yr) <= xr * tan_a)
            # the last move's path, for robots that moved: the engine's cheap box test,
            # then its exact edge test for the pairs that pass it
            sc = self.start_cs[rows, 0:1]
            ss = self.start_cs[rows, 1:2]
            ex = px[None, :] - self.start_xy[rows, 0:1]
            ey = py[None, :] - self.start_xy[rows, 1:2]
            x0 = sc * ex + ss * ey
            y0 = -ss * ex + sc * ey
            v = self.v[rows, None]
            w = self.omega[rows, None]
            sg = sigma_end[rows, None]
            h = 0.5 * w * sg
            h2 = h * h
            den = 1.0 + h2
            x1 = (x0 * (1.0 - h2) + y0 * w * sg - v * sg) / den
            y1 = (-x0 * w * sg + y0 * (1.0 - h2) + v * h * sg) / den
            av = np.abs(v)
            Tr = T[rows, None]
            lp = Tr * (av + np.abs(w) * (np.abs(x0) + np.abs(y0) + av * Tr))
            pad = 0.5 * (np.abs(x1 - x0) + np.abs(y1 - y0))
            box = ~((x0 < near_x - lp) | (x0 > far_x + lp) | (np.abs(y0) > far_x * tan_a + lp)) \
                & (np.minimum(x0, x1) - pad <= far_x) & (np.maximum(x0, x1) + pad >= near_x) \
                & (np.minimum(y0, y1) - pad <= far_x * tan_a) \
                & (np.maximum(y0, y1) + pad >= -far_x * tan_a)
            for a, k in zip(*np.nonzero(~ok & sweep[rows, None] & box), strict=True):
                i = rows.start + int(a)
                ok[a, k] = path_meets_zone(float(x0[a, k]), float(y0[a, k]), float(self.v[i]),
                                           float(self.omega[i]), float(sigma_end[i]), near_x,
                                           far_x, tan_a)
            d = np.sqrt(dx * dx + dy * dy)
            count[rows] = ok.sum(axis=1)
            if px.size:
                best = np.where(ok, d, np.inf).argmin(axis=1)  # first minimum: lowest index
                nearest[rows] = np.where(ok.any(axis=1), floor[best], -1)
        obs[:, OBS_PUCK_AHEAD] = count
        has = np.flatnonzero(nearest >= 0) if self.cluster else np.zeros(0, np.int64)
        cluster = np.zeros(n)
        d2 = wp.cluster_dist * wp.cluster_dist
        for rows in _blocks(has.size, px.size):
            q = nearest[has[rows]]
            dx = px[None, :] - self.puck_xy[q, 0:1]
            dy = py[None, :] - self.puck_xy[q, 1:2]
            cluster[has[rows]] = (dx * dx + dy * dy <= d2).sum(axis=1)
        obs[:, OBS_CLUSTER_AHEAD] = cluster

    def sense(self, step: int = 0) -> np.ndarray:
        """One observation row per robot, ``(n, OBS_SIZE)`` (the 'sense' stage)."""
        wp = self.wp
        n = self.n_robots
        obs = np.zeros((n, OBS_SIZE))
        ws = self._world_sectors()
        obs[:, OBS_IR:OBS_IR + N_SECTORS] = self._ir_bits(ws)
        if self.conc:   # as the engine: only for controllers that read it
            self._concentration(obs)
        self._ahead(obs)
        obs[:, OBS_HOLDING] = self.holding
        obs[:, OBS_X] = self.xy[:, 0]
        obs[:, OBS_Y] = self.xy[:, 1]
        obs[:, OBS_THETA] = self.theta
        obs[:, OBS_V] = self.v
        obs[:, OBS_OMEGA] = self.omega
        obs[:, OBS_TIME] = step * wp.dt
        obs[:, OBS_BLOCKED] = self.blocked
        obs[:, OBS_GRIP_EVENT] = self.grip_event
        obs[:, OBS_DT] = wp.dt
        obs[:, OBS_V_MAX] = wp.v_max
        obs[:, OBS_OMEGA_MAX] = wp.omega_max
        obs[:, OBS_SECTOR_HALF] = wp.sector_half
        obs[:, OBS_GRIP_MODE] = wp.gripper_mode
        if wp.has_goal != 0.0:
            gx = wp.goal_x - self.xy[:, 0]
            gy = wp.goal_y - self.xy[:, 1]
            obs[:, OBS_HAS_GOAL] = 1.0
            obs[:, OBS_GOAL_BEARING] = wrap_angle(np.arctan2(gy, gx) - self.theta)
            obs[:, OBS_GOAL_DISTANCE] = np.sqrt(gx * gx + gy * gy)
        return obs

    # ---- track ----------------------------------------------------------------

    def track(self, cmd: np.ndarray) -> None:
        """Commands to applied (v, omega): Kanayama for MODE_HEADING, clipped."""
        wp = self.wp
        x = self.xy[:, 0]
        y = self.xy[:, 1]
        vel = cmd[:, CMD_MODE] == MODE_VELOCITY
        hd = ~vel
        th_d = cmd[:, CMD_HEADING]
        v_r = cmd[:, CMD_SPEED]
        lx = self.ref_xy[:, 0] - x
        ly = self.ref_xy[:, 1] - y
        lead2 = lx * lx + ly * ly
        anchor = hd & ((self.ref_valid == 0) | (self.ref_theta != th_d)
                       | (lead2 > wp.max_lead * wp.max_lead))
        self.ref_xy[anchor] = self.xy[anchor]
        self.ref_theta[anchor] = th_d[anchor]
        self.ref_valid[:] = np.where(vel, 0, 1)
        cr = np.cos(th_d)
        sr = np.sin(th_d)
        ct = self.cs[:, 0]
        st = self.cs[:, 1]
        dx = self.ref_xy[:, 0] - x
        dy = self.ref_xy[:, 1] - y
        x_e = ct * dx + st * dy
        y_e = -st * dx + ct * dy
        cos_e = cr * ct + sr * st
        sin_e = sr * ct - cr * st
        v = np.where(vel, cmd[:, CMD_V], v_r * cos_e + wp.k_x * x_e)
        w = np.where(vel, cmd[:, CMD_OMEGA], 0.0 + v_r * (wp.k_y * y_e + wp.k_theta * sin_e))
        self.ref_xy[hd, 0] += v_r[hd] * wp.dt * cr[hd]
        self.ref_xy[hd, 1] += v_r[hd] * wp.dt * sr[hd]
        self.v[:] = np.clip(v, -wp.v_max, wp.v_max)
        self.omega[:] = np.clip(w, -wp.omega_max, wp.omega_max)

    # ---- move -----------------------------------------------------------------

    def _free_scalar(self, i: int, x: float, y: float, others: np.ndarray) -> bool:
        wp = self.wp
        R = wp.robot_radius
        if min(min(x, wp.width - x), min(y, wp.height - y)) < R - OVERLAP_EPS:
            return False
        if others.size:
            dx = x - self.xy[others, 0]
            dy = y - self.xy[others, 1]
            lim = 2.0 * R - OVERLAP_EPS
            if np.any(dx * dx + dy * dy < lim * lim):
                return False
        return True

    def _move_one(self, i: int, others: np.ndarray) -> tuple[float, float, float]:
        """Robot i's clipped arc against walls and the current poses of ``others``."""
        wp = self.wp
        x, y = float(self.xy[i, 0]), float(self.xy[i, 1])
        ct, st = float(self.cs[i, 0]), float(self.cs[i, 1])
        v, w = float(self.v[i]), float(self.omega[i])
        dx, dy = (float(a) for a in arc_displacement(ct, st, v, w, wp.dt))
        if self._free_scalar(i, x + dx, y + dy, others):
            return x + dx, y + dy, 1.0
        lo, hi = 0.0, 1.0
        for _ in range(CLIP_ITERS):
            mid = 0.5 * (lo + hi)
            ddx, ddy = (float(a) for a in arc_displacement(ct, st, v, w, mid * wp.dt))
            if self._free_scalar(i, x + ddx, y + ddy, others):
                lo = mid
            else:
                hi = mid
        if lo == 0.0:
            return x, y, 0.0
        ddx, ddy = (float(a) for a in arc_displacement(ct, st, v, w, lo * wp.dt))
        return x + ddx, y + ddy, lo

    def move(self) -> None:
        """Exact arcs, clipped before any overlap (robots in index order).

        A robot with no other robot within ``2 R + 2 v_max dt`` cannot touch
        one this step, and no other robot can touch it, so all such robots move
        at once (their wall clipping is a vectorised bisection); robots with a
        neighbour are moved one by one in index order.
        """
        wp = self.wp
        n = self.n_robots
        R = wp.robot_radius
        x0 = self.xy[:, 0].copy()
        y0 = self.xy[:, 1].copy()
        ct = self.cs[:, 0]
        st = self.cs[:, 1]
        theta1 = wrap_angle(self.theta + self.omega * wp.dt)
        reach = 2.0 * R + 2.0 * wp.v_max * wp.dt
        has_nb = np.zeros(n, bool)
        nbrs: dict[int, np.ndarray] = {}
        for rows in _blocks(n, n):
            dx = x0[None, :] - x0[rows, None]
            dy = y0[None, :] - y0[rows, None]
            close = dx * dx + dy * dy <= reach * reach
            close[np.arange(close.shape[0]), np.arange(n)[rows]] = False
            for a in np.flatnonzero(close.any(axis=1)):
                nbrs[rows.start + int(a)] = np.flatnonzero(close[a])
                has_nb[rows.start + a] = True
        frac = np.ones(n)
        x1 = x0.copy()
        y1 = y0.copy()
        solo = np.flatnonzero(~has_nb)
        if solo.size:
            dx, dy = arc_displacement(ct[solo], st[solo], self.v[solo], self.omega[solo], wp.dt)
            fx = x0[solo] + dx
            fy = y0[solo] + dy
            ok = wall_clearance(fx, fy, wp.width, wp.height) >= R - OVERLAP_EPS
            x1[solo[ok]] = fx[ok]
            y1[solo[ok]] = fy[ok]
            bad = solo[~ok]
            if bad.size:  # vectorised bisection of the fraction against the walls
                lo = np.zeros(bad.size)
                hi = np.ones(bad.size)
                args = (ct[bad], st[bad], self.v[bad], self.omega[bad])
                for _ in range(CLIP_ITERS):
                    mid = 0.5 * (lo + hi)
                    ddx, ddy = arc_displacement(*args, mid * wp.dt)
                    free = wall_clearance(x0[bad] + ddx, y0[bad] + ddy, wp.width,
                                          wp.height) >= R - OVERLAP_EPS
                    lo = np.where(free, mid, lo)
                    hi = np.where(free, hi, mid)
                ddx, ddy = arc_displacement(*args, lo * wp.dt)
                moved = lo != 0.0
                x1[bad] = np.where(moved, x0[bad] + ddx, x0[bad])
                y1[bad] = np.where(moved, y0[bad] + ddy, y0[bad])
                frac[bad] = lo
        self.xy[solo, 0] = x1[solo]
        self.xy[solo, 1] = y1[solo]
        for i in sorted(nbrs):  # index order: each against the others' current poses
            xi, yi, f = self._move_one(i, nbrs[i])
            self.xy[i, 0] = xi
            self.xy[i, 1] = yi
            frac[i] = f
        x1 = self.xy[:, 0]
        y1 = self.xy[:, 1]
        self.start_xy[:, 0] = x0
        self.start_xy[:, 1] = y0
        self.start_cs[:] = self.cs
        self.move_time[:] = frac * wp.dt
        blocked = (frac < 1.0).astype(np.int64)
        self.blocked[:] = blocked
        self.events[2] += int(blocked.sum())
        self.path_length += np.sqrt((x1 - x0) * (x1 - x0) + (y1 - y0) * (y1 - y0))
        self.theta[:] = theta1
        self.cs[:, 0] = np.cos(theta1)
        self.cs[:, 1] = np.sin(theta1)
        clear = wall_clearance(x1, y1, wp.width, wp.height) - R
        np.minimum(self.min_clearance, clear, out=self.min_clearance)
        if wp.has_goal != 0.0 and self.goal_reached < 0:
            gx = x1 - wp.goal_x
            gy = y1 - wp.goal_y
            hit = np.flatnonzero(gx * gx + gy * gy <= wp.goal_radius * wp.goal_radius)
            if hit.size:
                self.goal_reached = int(hit[0])

    # ---- grip -----------------------------------------------------------------

    def _floor_near(self, x: float, y: float, dist: float, strict: bool) -> np.ndarray:
        """Floor pucks within ``dist`` of (x, y) (``< dist`` if strict), in index order."""
        dx = self.puck_xy[:, 0] - x
        dy = self.puck_xy[:, 1] - y
        d2 = dx * dx + dy * dy
        close = d2 < dist * dist if strict else d2 <= dist * dist
        return np.flatnonzero(close & (self.puck_holder < 0))

    def _stack_level(self, gx: float, gy: float) -> int:
        under = self._floor_near(gx, gy, self.wp.stack_dist, strict=True)
        return int(self.puck_level[under].max()) + 1 if under.size else 0

    def _put_down_all(self, i: int, gx: float, gy: float) -> None:
        for a in range(int(self.holding[i])):
            q = self.held[i, a]
            self.puck_level[q] = self._stack_level(gx, gy)
            self.puck_holder[q] = -1
            self.puck_xy[q] = gx, gy
            self.held[i, a] = -1
        self.holding[i] = 0

    def _covered(self, q: int) -> bool:
        over = self._floor_near(float(self.puck_xy[q, 0]), float(self.puck_xy[q, 1]),
                                self.wp.stack_dist, strict=True)
        return bool(np.any(self.puck_level[over[over != q]] > self.puck_level[q]))

    def _settle(self, x: float, y: float, level: int) -> None:
        """Pucks above a removed one settle, lowest (level, index) first."""
        lv = self.puck_level
        queue: list[int] = []

        def queue_above(px: float, py: float, above: int) -> None:
            for o in self._floor_near(px, py, self.wp.stack_dist, strict=True):
                if lv[o] > above and int(o) not in queue:
                    queue.append(int(o))

        queue_above(x, y, level)
        while queue:
            p = min(queue, key=lambda q: (lv[q], q))
            queue.remove(p)
            px, py = float(self.puck_xy[p, 0]), float(self.puck_xy[p, 1])
            under = self._floor_near(px, py, self.wp.stack_dist, strict=True)
            under = under[(under != p) & (lv[under] < lv[p])]
            top = int(lv[under].max()) if under.size else -1
            if top + 1 < lv[p]:
                old = int(lv[p])
                lv[p] = top + 1
                queue_above(px, py, old)

    def _mouth_entry(self, x0: float, y0: float, v: float, w: float, sigma_end: float
                     ) -> float:
        wp = self.wp
        best = math.inf
        for s in path_line_roots(x0, y0, v, w, 1.0, 0.0, wp.gripper_offset):
            if s < 0.0 or s > sigma_end or s >= best:
                continue
            _, yy = path_point(x0, y0, v, w, s)
            if abs(yy) <= wp.scoop_half and -v + w * yy < 0.0:
                best = s
        return best

    def _sweep_reach(self, i: int) -> float:
        wp = self.wp
        v, w, m = float(self.v[i]), float(self.omega[i]), wp.gripper_offset
        return float(self.move_time[i]) * math.sqrt(v * v + m * m * w * w) + wp.scoop_half \
            + wp.stack_dist

    def _sweep(self, i: int, beckers: bool, cap: int) -> None:
        """The scoop along robot i's last move (the engine's rules, puck by puck)."""
        wp = self.wp
        v, w, T = float(self.v[i]), float(self.omega[i]), float(self.move_time[i])
        x, y = float(self.start_xy[i, 0]), float(self.start_xy[i, 1])
        c, s = float(self.start_cs[i, 0]), float(self.start_cs[i, 1])
        sigma_end = sigma_of_time(w, T)
        gx0 = x + wp.gripper_offset * c
        gy0 = y + wp.gripper_offset * s
        reach = self._sweep_reach(i)
        sigma_min = 0.0
        while True:
            best, best_key = -1, None
            for q in self._floor_near(gx0, gy0, reach, strict=False):
                dx = float(self.puck_xy[q, 0]) - x
                dy = float(self.puck_xy[q, 1]) - y
                x0, y0 = c * dx + s * dy, -s * dx + c * dy
                bound = T * (abs(v) + abs(w) * (abs(x0) + abs(y0) + abs(v) * T))
                if abs(x0 - wp.gripper_offset) > bound or abs(y0) > wp.scoop_half + bound:
                    continue   # the engine's cheap pre-filter: it cannot reach the mouth
                sq = self._mouth_entry(x0, y0, v, w, sigma_end)
                if sq < sigma_min or sq == math.inf:
                    continue
                key = (sq, -int(self.puck_level[q]), int(q))
                if (best_key is None or key < best_key) and not self._covered(int(q)):
                    best, best_key = int(q), key
            if best < 0:
                return
            q = best
            if self.holding[i] < cap:
                px, py, level = float(self.puck_xy[q, 0]), float(self.puck_xy[q, 1]), \
                    int(self.puck_level[q])
                self.puck_holder[q] = i
                self.puck_level[q] = 0
                self.held[i, self.holding[i]] = q
                self.holding[i] += 1
                self._settle(px, py, level)
                self.events[0] += 1
                if not beckers:
                    return
                sigma_min = best_key[0]
            else:  # Beckers: one more than the scoop holds -> leave them all in the scoop,
                # at the gripper point of the pose the robot had when that puck came in:
                # the time of sigma, the arc driven that long from the start pose
                sq = best_key[0]
                t = sq if w == 0.0 else 2.0 * math.atan(0.5 * w * sq) / w
                ddx, ddy = (float(a) for a in arc_displacement(c, s, v, w, t))
                th = math.atan2(s, c) + w * t
                gx = x + ddx + wp.gripper_offset * math.cos(th)
                gy = y + ddy + wp.gripper_offset * math.sin(th)
                if min(min(gx, wp.width - gx), min(gy, wp.height - gy)) < wp.r_puck:
                    gx, gy = float(self.puck_xy[q, 0]), float(self.puck_xy[q, 1])
                self._put_down_all(i, gx, gy)
                self.grip_event[i] = 1
                self.events[3] += 1
                self.events[1] += 1
                return

    def grip(self, cmd: np.ndarray) -> None:
        """Swept scoop / put down / Beckers release in index order; held pucks follow.

        Only robots that can change the pucks are visited one by one: those
        driving forward with a floor puck within their sweep's reach, those
        putting down, and those whose reach a put-down or a Beckers release of
        another robot may touch (generous: visiting a robot is always exact).
        """
        wp = self.wp
        n = self.n_robots
        beckers = wp.gripper_mode == MODE_BECKERS
        cap = int(wp.capacity)
        gx = self.xy[:, 0] + wp.gripper_offset * self.cs[:, 0]
        gy = self.xy[:, 1] + wp.gripper_offset * self.cs[:, 1]
        self.grip_event[:] = 0
        g = cmd[:, CMD_GRIP]
        want = np.full(n, True) if beckers else (g == GRIP_PICK) & (self.holding < cap)
        drop = ~want & (not beckers) & (g == GRIP_DROP) & (self.holding > 0)
        sweep = want & (self.v > 0.0) & (self.move_time > 0.0)
        s_idx = np.flatnonzero(sweep)
        reach = np.zeros(n)
        reach[s_idx] = [self._sweep_reach(int(i)) for i in s_idx]
        g0x = self.start_xy[:, 0] + wp.gripper_offset * self.start_cs[:, 0]
        g0y = self.start_xy[:, 1] + wp.gripper_offset * self.start_cs[:, 1]
        floor = np.flatnonzero(self.puck_holder < 0)
        active = drop.copy()
        for rows in _blocks(s_idx.size, floor.size):
            idx = s_idx[rows]
            dx = self.puck_xy[floor, 0][None, :] - g0x[idx, None]
            dy = self.puck_xy[floor, 1][None, :] - g0y[idx, None]
            active[idx] |= (dx * dx + dy * dy <= (reach[idx] ** 2)[:, None]).any(axis=1)
        # where pucks may be put down this step: at a dropping robot's gripper point of
        # the pose it decided at (before the move), or (a Beckers release) along a
        # sweeping robot's path
        put = [(float(g0x[j]), float(g0y[j]), 0.0) for j in np.flatnonzero(drop)]
        if beckers:
            put += [(float(g0x[j]), float(g0y[j]), float(reach[j]))
                    for j in np.flatnonzero(active & sweep)]
        for px, py, pr in put:
            d2 = (g0x[s_idx] - px) ** 2 + (g0y[s_idx] - py) ** 2
            active[s_idx[d2 <= (reach[s_idx] + pr + 1e-9) ** 2]] = True
        for i in np.flatnonzero(active):
            i = int(i)
            if sweep[i]:
                self._sweep(i, beckers, cap)
            elif drop[i]:
                gxi, gyi = float(g0x[i]), float(g0y[i])
                if min(min(gxi, wp.width - gxi), min(gyi, wp.height - gyi)) >= wp.r_puck:
                    self._put_down_all(i, gxi, gyi)
                    self.events[1] += 1
                else:
                    self.events[4] += 1
        rows, cols = np.nonzero(self.held >= 0)
        q = self.held[rows, cols]
        self.puck_xy[q, 0] = gx[rows]
        self.puck_xy[q, 1] = gy[rows]

    # ---- the step -------------------------------------------------------------

    def act(self, cmd: np.ndarray) -> None:
        """Apply commands ``(n, CMD_SIZE)`` for one step: track, move, grip."""
        cmd = np.asarray(cmd, np.float64)
        self.track(cmd)
        self.move()
        self.grip(cmd)


def check_commands(cmd: np.ndarray, v_max: float, omega_max: float) -> np.ndarray:
    """Robots whose command is invalid (non-finite, bad mode/grip, out of range)."""
    finite = np.isfinite(cmd).all(axis=1)
    m = cmd[:, CMD_MODE]
    g = cmd[:, CMD_GRIP]
    ok = finite & ((m == MODE_HEADING) | (m == MODE_VELOCITY)) & \
        ((g == GRIP_KEEP) | (g == GRIP_PICK) | (g == GRIP_DROP))
    hd = m == MODE_HEADING
    ok &= ~hd | ((cmd[:, CMD_SPEED] >= 0.0) & (cmd[:, CMD_SPEED] <= v_max * _TOL))
    ok &= hd | ((np.abs(cmd[:, CMD_V]) <= v_max * _TOL)
                & (np.abs(cmd[:, CMD_OMEGA]) <= omega_max * _TOL))
    return np.flatnonzero(~ok)


def run_steps(world: NumpyWorld, controller: Any, n_steps: int, step0: int = 0,
              memory: np.ndarray | None = None) -> np.ndarray:
    """Step ``world`` ``n_steps`` times with a compiled controller; returns its memory.

    ``controller`` is a ``swarm.controller.Controller`` (its default params).
    Raises ``RuntimeError`` naming the robot and step of an invalid command.
    """
    params = controller.make_params()
    cparams = params_to_array(params)
    n = world.n_robots
    if memory is None:
        memory = np.ascontiguousarray(controller.init_memory(params, n), dtype=np.float64)
    cmd = np.zeros((n, CMD_SIZE))
    decide = controller.decide
    seed = world.seed
    wp = world.wp
    for step in range(step0, step0 + n_steps):
        obs = world.sense(step)
        for i in range(n):
            cmd[i, CMD_SENSE] = wp.sense_mask   # as the engine; the baseline computes every
            decide(obs[i], memory[i], cparams, seed, i, step, cmd[i])   # declared sense
        bad = check_commands(cmd, wp.v_max, wp.omega_max)
        if bad.size:
            raise RuntimeError(f"controller {controller.name!r}, robot {int(bad[0])}, step "
                               f"{step}: invalid command {cmd[bad[0]].tolist()}")
        world.act(cmd)
    return memory
