"""Sensing: IR sectors, puck-concentration detectors, puck ahead, cluster ahead.

Sector geometry is precomputed once per scenario as ``sector_geom (5, 6)``:
rows S1..S5, columns ``cos/sin`` of the clockwise edge, the counter-clockwise
edge and the mid direction, all relative to the heading. A robot rotates them
by its heading (no trigonometry per puck), and a puck is assigned to sector k
when its bearing lies in ``(lo_k, hi_k]`` -- cross products against the edges,
so boundaries are exact and each puck lands in at most one sector.
"""

import math

import numpy as np
from numba import get_thread_id, njit, prange

from swarm.controller import (
    CMD_SENSE,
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
    OBS_THETA,
    OBS_TIME,
    OBS_V,
    OBS_V_MAX,
    OBS_X,
    OBS_Y,
    SENSE_BIT_CLUSTER_AHEAD,
    SENSE_BIT_CONCENTRATION,
)
from swarm.kernels.collide import (
    point_rect_distance,
    sector_hits_disc,
    sector_hits_rect,
    sector_hits_walls,
)
from swarm.kernels.conc import (
    concentration_counts,
    concentration_counts_grid,
    concentration_counts_near,
)
from swarm.kernels.grid import cell_range, puck_grid_sort, puck_grid_sort_threads, pucks_around
from swarm.kernels.inlining import inlined
from swarm.kernels.kinematics import (
    path_bound,
    path_line_roots,
    path_point,
    sigma_of_time,
    wrap_angle,
)

N_SECTORS = 5
ZONE_EPS = 1e-12   # m: a path point on an edge of the puck-ahead zone counts as inside


def sector_geometry(centres_rad, half_rad):
    """``(5, 6)`` relative edge/mid unit vectors of the sectors."""
    g = np.zeros((len(centres_rad), 6))
    for k, c in enumerate(centres_rad):
        g[k] = (math.cos(c - half_rad), math.sin(c - half_rad),
                math.cos(c + half_rad), math.sin(c + half_rad), math.cos(c), math.sin(c))
    return g


def sector_boundaries(centres_rad, half_rad):
    """Distinct sector edges, clockwise first, and the count -> sector lookup table.

    Returns ``edges (B, 2)`` (relative unit vectors) and ``lookup (B + 1,)``:
    a direction strictly counter-clockwise of exactly m edges lies in sector
    ``lookup[m]`` (-1: a gap or outside). Bearings in ``(lo, hi]`` belong to a
    sector, so a direction on a shared edge goes to the clockwise sector.
    Sectors must lie within +-90 deg of the heading.
    """
    angles = sorted({round(c + d * half_rad, 12) for c in centres_rad for d in (-1.0, 1.0)})
    if angles[0] < -math.pi / 2 - 1e-9 or angles[-1] > math.pi / 2 + 1e-9:
        raise ValueError("sectors must lie within +-90 deg of the heading")
    edges = np.array([(math.cos(a), math.sin(a)) for a in angles])
    lookup = np.full(len(angles) + 1, -1, np.int64)
    for k, c in enumerate(centres_rad):
        lo = angles.index(round(c - half_rad, 12))
        lookup[lo + 1] = k  # strictly past `lo`, not past the next edge `hi`
    return edges, lookup


@njit(cache=True, _nrt=False)
def world_sectors(sector_geom, c, s, out):
    """Rotate the relative sector vectors by a heading (cos c, sin s) into out (5, 6)."""
    for k in range(sector_geom.shape[0]):
        for e in range(3):
            rx = sector_geom[k, 2 * e]
            ry = sector_geom[k, 2 * e + 1]
            out[k, 2 * e] = c * rx - s * ry
            out[k, 2 * e + 1] = s * rx + c * ry


@njit(cache=True, _nrt=False)
def ensure_world_sectors(have, sector_geom, c, s, ws):
    """Rotate the sector vectors into ws unless already done; returns True."""
    if not have:
        world_sectors(sector_geom, c, s, ws)
    return True


@njit(cache=True, _nrt=False)
def sector_of(fx, fy, edges, lookup):
    """Sector index of a direction (fx, fy) in the robot frame, or -1.

    Branch-free counting of the edges the direction is strictly counter-clockwise
    of; only directions in the front half-plane (fx > 0, or straight left) count.
    """
    m = 0
    for e in range(edges.shape[0]):
        m += edges[e, 0] * fy - edges[e, 1] * fx > 0.0
    front = (fx > 0.0) | ((fx == 0.0) & (fy > 0.0))
    return lookup[m] if front else -1


@njit(cache=True, _nrt=False, inline='always')
def ir_bits(i, x, y, c, s, sector_geom, ws, reach, radius, width, height, circles, rects,
            robot_xy, r_start, r_items, r_shape, r_cell, out, row):
    """Obstacle-in-sector bits of robot i (walls, obstacles, other robots) into
    out[row, OBS_IR:OBS_IR + 5].

    The sector vectors ws (5, 6) are rotated to the heading (c, s) only once
    something lies within reach: most of the time nothing does. Returns whether
    ws was filled.
    """
    for k in range(N_SECTORS):
        out[row, OBS_IR + k] = 0.0
    have_ws = False
    if min(min(x, width - x), min(y, height - y)) <= reach:
        have_ws = ensure_world_sectors(have_ws, sector_geom, c, s, ws)
        for k in range(N_SECTORS):
            if sector_hits_walls(x, y, reach, ws[k, 0], ws[k, 1], ws[k, 2], ws[k, 3],
                                 ws[k, 4], ws[k, 5], width, height):
                out[row, OBS_IR + k] = 1.0
    for o in range(circles.shape[0]):
        if math.sqrt((x - circles[o, 0]) ** 2 + (y - circles[o, 1]) ** 2) - circles[o, 2] > reach:
            continue
        have_ws = ensure_world_sectors(have_ws, sector_geom, c, s, ws)
        for k in range(N_SECTORS):
            if out[row, OBS_IR + k] == 0.0 and sector_hits_disc(
                    x, y, reach, ws[k, 0], ws[k, 1], ws[k, 2], ws[k, 3], ws[k, 4], ws[k, 5],
                    circles[o, 0], circles[o, 1], circles[o, 2]):
                out[row, OBS_IR + k] = 1.0
    for o in range(rects.shape[0]):
        if point_rect_distance(x, y, rects[o, 0], rects[o, 1], rects[o, 2], rects[o, 3],
                               rects[o, 4]) > reach:
            continue
        have_ws = ensure_world_sectors(have_ws, sector_geom, c, s, ws)
        for k in range(N_SECTORS):
            if out[row, OBS_IR + k] == 0.0 and sector_hits_rect(
                    x, y, reach, ws[k, 0], ws[k, 1], ws[k, 2], ws[k, 3], ws[k, 4], ws[k, 5],
                    rects[o, 0], rects[o, 1], rects[o, 2], rects[o, 3], rects[o, 4]):
                out[row, OBS_IR + k] = 1.0
    nx = r_shape[0]
    lim = reach + radius
    cx0, cx1, cy0, cy1 = cell_range(x, y, lim, r_cell, nx, r_shape[1])
    for cy in range(cy0, cy1 + 1):
        for cx in range(cx0, cx1 + 1):
            cell = cy * nx + cx
            for a in range(r_start[cell], r_start[cell + 1]):
                j = r_items[a]
                if j == i:
                    continue
                dx = robot_xy[j, 0] - x
                dy = robot_xy[j, 1] - y
                if dx * dx + dy * dy > lim * lim:
                    continue
                have_ws = ensure_world_sectors(have_ws, sector_geom, c, s, ws)
                for k in range(N_SECTORS):
                    if out[row, OBS_IR + k] == 0.0 and sector_hits_disc(
                            x, y, reach, ws[k, 0], ws[k, 1], ws[k, 2], ws[k, 3], ws[k, 4],
                            ws[k, 5], robot_xy[j, 0], robot_xy[j, 1], radius):
                        out[row, OBS_IR + k] = 1.0
    return have_ws


@njit(cache=True, _nrt=False)
def in_ahead_zone(x, y, near_x, far_x, tan_a, eps):
    """Robot-frame point (x, y) lies in the puck-ahead zone (widened by eps)."""
    return near_x - eps <= x <= far_x + eps and abs(y) <= x * tan_a + eps


@njit(cache=True, _nrt=False)
def path_meets_ahead_zone(x0, y0, v, omega, sigma_end, near_x, far_x, tan_a):
    """The robot-frame path of (x0, y0) over sigma in [0, sigma_end] meets the zone.

    The zone is convex, so a path that meets it starts in it or crosses one of
    its four edges: the lines x = near_x, x = far_x and y = +-x tan_a.
    """
    if in_ahead_zone(x0, y0, near_x, far_x, tan_a, 0.0):
        return True
    for e in range(4):
        if e < 2:
            k, s1, s2 = path_line_roots(x0, y0, v, omega, 1.0, 0.0, near_x if e == 0 else far_x)
        else:
            k, s1, s2 = path_line_roots(x0, y0, v, omega, tan_a, -1.0 if e == 2 else 1.0, 0.0)
        for j in range(k):
            sg = s1 if j == 0 else s2
            if sg < 0.0 or sg > sigma_end:
                continue
            px, py = path_point(x0, y0, v, omega, sg)
            if in_ahead_zone(px, py, near_x, far_x, tan_a, ZONE_EPS):
                return True
    return False


@njit(cache=True, _nrt=False, inline='always')
def puck_ahead(i, x, y, c, s, wp, robots, puck_xy, near, n_near):
    """(count, nearest) of the candidate pucks ``near[:n_near]`` that are ahead.

    The zone, in the robot frame: from the gripper point to ``ahead_reach``
    beyond it along the heading (``R + r <= x <= R + r + ahead_reach``) and
    within the half-angle seen from the centre (``|y| <= x tan(angle)``). A
    puck is ahead when it lies in the zone now or the zone passed over it during
    the translating part of the last control period's path (one arc, the commands
    being held, so the reading does not depend on dt; approximate only when a move
    of the period was clipped). The nearest is the closest to the centre now, ties
    to the lowest index.
    """
    near_x = wp.gripper_offset
    far_x = wp.gripper_offset + wp.ahead_reach
    tan_a = wp.ahead_tan
    T = robots.period_move_time[i]
    v = robots.v[i]
    w = robots.omega[i]
    sweep = T > 0.0 and (v != 0.0 or w != 0.0)
    sx = robots.period_xy[i, 0]
    sy = robots.period_xy[i, 1]
    sc = robots.period_cs[i, 0]
    ss = robots.period_cs[i, 1]
    sigma_end = -1.0   # computed when a puck can have met the zone
    count = 0
    best = -1
    best_d = math.inf
    for a in range(n_near):
        p = near[a]
        dx = puck_xy[p, 0] - x
        dy = puck_xy[p, 1] - y
        ahead = in_ahead_zone(c * dx + s * dy, -s * dx + c * dy, near_x, far_x, tan_a, 0.0)
        if not ahead and sweep:
            ex = puck_xy[p, 0] - sx
            ey = puck_xy[p, 1] - sy
            x0 = sc * ex + ss * ey
            y0 = -ss * ex + sc * ey
            # cheap rejections: the start lies farther from the zone's box than the path
            # is long; then the path's box, widened by half its L1 length (an arc of less
            # than half a turn bulges less), misses the zone's box
            lp = path_bound(x0, y0, v, w, T)
            if x0 < near_x - lp or x0 > far_x + lp or abs(y0) > far_x * tan_a + lp:
                continue
            if sigma_end < 0.0:
                sigma_end = sigma_of_time(w, T)
            x1, y1 = path_point(x0, y0, v, w, sigma_end)
            pad = 0.5 * (abs(x1 - x0) + abs(y1 - y0))
            if min(x0, x1) - pad <= far_x and max(x0, x1) + pad >= near_x and \
                    min(y0, y1) - pad <= far_x * tan_a and max(y0, y1) + pad >= -far_x * tan_a:
                ahead = path_meets_ahead_zone(x0, y0, v, w, sigma_end, near_x, far_x, tan_a)
        if not ahead:
            continue
        count += 1
        d = math.sqrt(dx * dx + dy * dy)
        if d < best_d or (d == best_d and p < best):
            best = p
            best_d = d
    return count, best


@njit(cache=True, _nrt=False)
def pucks_within(px, py, dist, puck_xy, near, n_near):
    """How many of the candidate pucks ``near[:n_near]`` lie within ``dist`` of (px, py)."""
    n = 0
    d2 = dist * dist
    for a in range(n_near):
        q = near[a]
        dx = puck_xy[q, 0] - px
        dy = puck_xy[q, 1] - py
        if dx * dx + dy * dy <= d2:
            n += 1
    return n


@njit(cache=True, _nrt=False, inline='always')
def sense_all(step, wp, sector_geom, edges, lookup, robots, pucks, obst, pgrid, rgrid, obs, ws,
              near, conc_dirs, conc_spans, conc_sums, cmd):
    """Fill one observation row per robot (the 'sense' stage), in index order.

    An optional sense is computed for robot i when the controller declares it
    (``wp.sense_mask``) and requested it in its last command (``cmd[i, CMD_SENSE]``);
    otherwise its slots read 0.

    ws (5, 6), near (n_pucks,), conc_dirs (B, 3), conc_spans (B, 3) and conc_sums
    (5, 2) int64 are scratch buffers (B sector edges).
    """
    for i in range(robots.xy.shape[0]):
        _sense_robot_inlined(i, step, wp, sector_geom, edges, lookup, robots, pucks, obst, pgrid,
                             rgrid, obs, ws, near, conc_dirs, conc_spans, conc_sums, cmd)


@njit(cache=True, _nrt=False, parallel=True)
def sense_all_threads(step, wp, sector_geom, edges, lookup, robots, pucks, obst, pgrid, rgrid,
                      obs, ws, near, conc_dirs, conc_spans, conc_sums, cmd):
    """``sense_all`` over robots in parallel (``prange``); the scratch buffers carry a
    leading axis of one row per thread (``numba.get_thread_id()``).

    Robot i reads the world and writes only ``obs[i]`` and its thread's scratch, so
    the rows equal ``sense_all``'s bit for bit. The cell-ordered puck copy of the grid
    concentration method (shared) is refreshed before the robots (its rows in
    parallel), not by the first robot that needs it.
    """
    if pgrid.sorted_xy.shape[0] == pucks.xy.shape[0] and pucks.xy.shape[0] > 0:
        puck_grid_sort_threads(pgrid.counts, pgrid.items, pgrid.shape, pgrid.row_prefix,
                               pucks.xy, pgrid.sorted_xy, pgrid.sorted_base, pgrid.sorted_at,
                               pgrid.sorted_cum)
    for i in prange(robots.xy.shape[0]):
        t = get_thread_id()
        sense_robot(np.int64(i), step, wp, sector_geom, edges, lookup, robots, pucks, obst,
                    pgrid, rgrid, obs, ws[t], near[t], conc_dirs[t], conc_spans[t],
                    conc_sums[t], cmd)


@njit(cache=True, _nrt=False)
def sense_robot(i, step, wp, sector_geom, edges, lookup, robots, pucks, obst, pgrid, rgrid, obs,
                ws, near, conc_dirs, conc_spans, conc_sums, cmd):
    """Robot i's observation row ``obs[i]`` (the body of the 'sense' stage)."""
    rxy = robots.xy
    rcs = robots.cs
    theta = robots.theta
    holding = robots.holding
    rv = robots.v
    romega = robots.omega
    blocked = robots.blocked
    grip_event = robots.grip_event
    puck_xy = pucks.xy
    holder = pucks.holder
    circles = obst.circles
    rects = obst.rects
    g_shape = pgrid.shape
    r_start = rgrid.start
    r_items = rgrid.items
    r_shape = rgrid.shape
    r_cell = rgrid.cell
    t = step * wp.dt
    x = rxy[i, 0]
    y = rxy[i, 1]
    th = theta[i]
    c = rcs[i, 0]
    s = rcs[i, 1]
    ir_bits(i, x, y, c, s, sector_geom, ws, wp.ir_reach, wp.robot_radius, wp.width,
            wp.height, circles, rects, rxy, r_start, r_items, r_shape, r_cell, obs, i)
    wanted = int(wp.sense_mask) & int(cmd[i, CMD_SENSE])   # declared and requested
    if (wanted & SENSE_BIT_CONCENTRATION) == 0:
        for k in range(N_SECTORS):
            obs[i, OBS_CONC + k] = 0.0  # not read by the controller: not computed
            obs[i, OBS_CONC_BEARING + k] = 0.0
            obs[i, OBS_CONC_DISTANCE + k] = 0.0
    else:
        # a finite range: the grid's candidates around the robot when the range is
        # small against the arena (or there are many pucks), else all pucks
        many = puck_xy.shape[0] >= wp.conc_grid_min_pucks and g_shape[2] == 0
        if wp.conc_range < math.inf and g_shape[2] == 0 and (many or wp.conc_local != 0.0):
            n_near = pucks_around(x, y, wp.conc_range, pgrid, near)
            concentration_counts_near(x, y, c, s, edges, lookup, wp.conc_range, puck_xy,
                                      near, n_near, conc_sums, obs, i)
        elif many and pgrid.sorted_xy.shape[0] == puck_xy.shape[0]:
            puck_grid_sort(pgrid.counts, pgrid.items, g_shape, pgrid.row_prefix, puck_xy,
                           pgrid.sorted_xy, pgrid.sorted_base, pgrid.sorted_at,
                           pgrid.sorted_cum)
            concentration_counts_grid(x, y, c, s, edges, lookup, g_shape, pgrid.cell,
                                      pgrid.row_prefix, pgrid.sorted_xy, pgrid.sorted_base,
                                      pgrid.sorted_cum, conc_dirs, conc_spans, near,
                                      conc_sums, obs, i)
        else:
            concentration_counts(x, y, c, s, edges, lookup, puck_xy, holder,
                                 wp.conc_range * wp.conc_range, conc_sums, obs, i)
        total = 0.0
        for k in range(N_SECTORS):
            total += obs[i, OBS_CONC + k]
        if total > 0.0:
            for k in range(N_SECTORS):
                obs[i, OBS_CONC + k] /= total
    # around the zone's centre: its far corners, plus the path of that centre in the
    # last control period, its on-the-spot remainder included (a puck the zone passed over lies
    # within this reach now)
    far = wp.gripper_offset + wp.ahead_reach
    mid = 0.5 * (wp.gripper_offset + far)
    half_len = 0.5 * wp.ahead_reach
    reach = math.sqrt(half_len * half_len + far * far * wp.ahead_tan * wp.ahead_tan) + \
        robots.period_move_time[i] * abs(rv[i]) + wp.control_dt * abs(romega[i]) * mid
    n_near = pucks_around(x + mid * c, y + mid * s, reach, pgrid, near)
    n_ahead, nearest = puck_ahead(i, x, y, c, s, wp, robots, puck_xy, near, n_near)
    obs[i, OBS_PUCK_AHEAD] = n_ahead
    if nearest >= 0 and (wanted & SENSE_BIT_CLUSTER_AHEAD) != 0:
        qx = puck_xy[nearest, 0]
        qy = puck_xy[nearest, 1]
        n_near = pucks_around(qx, qy, wp.cluster_dist, pgrid, near)
        obs[i, OBS_CLUSTER_AHEAD] = pucks_within(qx, qy, wp.cluster_dist, puck_xy, near,
                                                 n_near)
    else:
        obs[i, OBS_CLUSTER_AHEAD] = 0.0
    obs[i, OBS_HOLDING] = holding[i]
    obs[i, OBS_X] = x
    obs[i, OBS_Y] = y
    obs[i, OBS_THETA] = th
    obs[i, OBS_V] = rv[i]
    obs[i, OBS_OMEGA] = romega[i]
    obs[i, OBS_TIME] = t
    obs[i, OBS_BLOCKED] = blocked[i]
    obs[i, OBS_GRIP_EVENT] = grip_event[i]
    obs[i, OBS_DT] = wp.control_dt
    obs[i, OBS_V_MAX] = wp.v_max
    obs[i, OBS_OMEGA_MAX] = wp.omega_max
    obs[i, OBS_SECTOR_HALF] = wp.sector_half
    obs[i, OBS_GRIP_MODE] = wp.gripper_mode
    if wp.has_goal != 0.0:
        gx = wp.goal_x - x
        gy = wp.goal_y - y
        obs[i, OBS_HAS_GOAL] = 1.0
        obs[i, OBS_GOAL_BEARING] = wrap_angle(math.atan2(gy, gx) - th)
        obs[i, OBS_GOAL_DISTANCE] = math.sqrt(gx * gx + gy * gy)
    else:
        obs[i, OBS_HAS_GOAL] = 0.0
        obs[i, OBS_GOAL_BEARING] = 0.0
        obs[i, OBS_GOAL_DISTANCE] = 0.0


# the serial stage's form (the threaded stage calls sense_robot itself)
_sense_robot_inlined = inlined(sense_robot)
