"""Geometry of discs, walls and static obstacles; clipping moves that would overlap.

Static obstacles come as two arrays: ``circles (k, 3)`` rows ``(cx, cy, r)``
and ``rects (k, 5)`` rows ``(cx, cy, half_w, half_h, angle)`` (rad, counter-
clockwise). Walls bound the arena ``[0, width] x [0, height]``.

A move that would make a robot overlap a wall, a static obstacle or another
robot is clipped along its own arc by bisection on the travelled fraction: the
start is free, the largest free fraction found in ``CLIP_ITERS`` halvings is
kept, and the heading still turns fully (a disc turning on the spot never
overlaps). Robots move one at a time in index order, each against the others'
current poses, so the result is defined and collision-free by construction.
"""

import math

from numba import njit

from swarm.kernels.kinematics import arc_displacement_cs, wrap_angle

CLIP_ITERS = 16       # bisection halvings: 2**-16 of a 1 cm step is below 1e-6 m
OVERLAP_EPS = 1e-12   # m, contact is allowed, interpenetration is not


@njit(cache=True, _nrt=False)
def ray_box_exit(x, y, dx, dy, xmax, ymax):
    """Length t >= 0 along (dx, dy) at which the ray from (x, y) leaves [0, xmax] x [0, ymax]."""
    t = math.inf
    if dx > 0.0:
        t = min(t, (xmax - x) / dx)
    elif dx < 0.0:
        t = min(t, -x / dx)
    if dy > 0.0:
        t = min(t, (ymax - y) / dy)
    elif dy < 0.0:
        t = min(t, -y / dy)
    return max(t, 0.0)


@njit(cache=True, _nrt=False)
def point_rect_distance(px, py, cx, cy, hw, hh, angle):
    """Signed distance from a point to a rotated rectangle (negative inside)."""
    ca = math.cos(angle)
    sa = math.sin(angle)
    dx = px - cx
    dy = py - cy
    lx = abs(ca * dx + sa * dy) - hw
    ly = abs(-sa * dx + ca * dy) - hh
    if lx > 0.0 and ly > 0.0:
        return math.sqrt(lx * lx + ly * ly)
    return max(lx, ly)


@njit(cache=True, _nrt=False)
def obstacle_clearance(x, y, circles, rects):
    """Distance from a point to the nearest static obstacle surface (inf if none)."""
    best = math.inf
    for k in range(circles.shape[0]):
        d = math.hypot(x - circles[k, 0], y - circles[k, 1]) - circles[k, 2]
        if d < best:
            best = d
    for k in range(rects.shape[0]):
        d = point_rect_distance(x, y, rects[k, 0], rects[k, 1], rects[k, 2], rects[k, 3],
                                rects[k, 4])
        if d < best:
            best = d
    return best


@njit(cache=True, _nrt=False)
def static_clearance(x, y, width, height, circles, rects):
    """Distance from a point to the nearest wall or static obstacle surface."""
    best = min(min(x, width - x), min(y, height - y))
    return min(best, obstacle_clearance(x, y, circles, rects))


@njit(cache=True, _nrt=False)
def disc_free(i, x, y, radius, width, height, circles, rects, robot_xy, cand, n_cand):
    """True if robot i's disc at (x, y) overlaps no wall, obstacle or candidate robot."""
    if static_clearance(x, y, width, height, circles, rects) < radius - OVERLAP_EPS:
        return False
    lim = 2.0 * radius - OVERLAP_EPS
    lim2 = lim * lim
    for a in range(n_cand):
        j = cand[a]
        if j == i:
            continue
        dx = x - robot_xy[j, 0]
        dy = y - robot_xy[j, 1]
        if dx * dx + dy * dy < lim2:
            return False
    return True


@njit(cache=True, _nrt=False)
def clip_move(i, x, y, theta, ct, st, v, omega, dt, radius, width, height, circles, rects,
              robot_xy, cand, n_cand):
    """Pose after moving robot i along its arc, clipped before any overlap.

    (ct, st) are cos and sin of theta. Returns (x1, y1, theta1, fraction) with
    fraction = 1 for a free move.
    """
    theta1 = wrap_angle(theta + omega * dt)
    dx, dy = arc_displacement_cs(ct, st, v, omega, dt)
    if disc_free(i, x + dx, y + dy, radius, width, height, circles, rects, robot_xy, cand,
                 n_cand):
        return x + dx, y + dy, theta1, 1.0
    lo = 0.0
    hi = 1.0
    for _ in range(CLIP_ITERS):
        mid = 0.5 * (lo + hi)
        ddx, ddy = arc_displacement_cs(ct, st, v, omega, mid * dt)
        if disc_free(i, x + ddx, y + ddy, radius, width, height, circles, rects, robot_xy,
                     cand, n_cand):
            lo = mid
        else:
            hi = mid
    if lo == 0.0:
        return x, y, theta1, 0.0
    ddx, ddy = arc_displacement_cs(ct, st, v, omega, lo * dt)
    return x + ddx, y + ddy, theta1, lo


# ---- sector (wedge) intersection tests, for the IR sensors -------------------------
# A sector has its apex at (ox, oy), radius `reach`, and spans the directions
# between unit vectors (lx, ly) (clockwise edge) and (hx, hy) (counter-clockwise
# edge), with mid direction (mx, my) and half-angle < 90 deg.

@njit(cache=True, _nrt=False)
def _in_wedge(dx, dy, lx, ly, hx, hy, mx, my):
    """Direction (dx, dy) lies between the edges (inclusive)."""
    return (lx * dy - ly * dx >= 0.0) and (hx * dy - hy * dx <= 0.0) and (mx * dx + my * dy >= 0.0)


@njit(cache=True, _nrt=False)
def _seg_point_dist2(ax, ay, bx, by, px, py):
    ex = bx - ax
    ey = by - ay
    L2 = ex * ex + ey * ey
    t = 0.0
    if L2 > 0.0:
        t = ((px - ax) * ex + (py - ay) * ey) / L2
        t = 0.0 if t < 0.0 else (1.0 if t > 1.0 else t)
    qx = ax + t * ex - px
    qy = ay + t * ey - py
    return qx * qx + qy * qy


@njit(cache=True, _nrt=False)
def sector_hits_disc(ox, oy, reach, lx, ly, hx, hy, mx, my, cx, cy, cr):
    """The sector and the disc (cx, cy, cr) share a point."""
    dx = cx - ox
    dy = cy - oy
    d2 = dx * dx + dy * dy
    if d2 <= cr * cr:
        return True
    if _in_wedge(dx, dy, lx, ly, hx, hy, mx, my):
        lim = reach + cr
        return d2 <= lim * lim
    r2 = cr * cr
    if _seg_point_dist2(ox, oy, ox + reach * lx, oy + reach * ly, cx, cy) <= r2:
        return True
    return _seg_point_dist2(ox, oy, ox + reach * hx, oy + reach * hy, cx, cy) <= r2


@njit(cache=True, _nrt=False)
def sector_support(ox, oy, reach, lx, ly, hx, hy, mx, my, nx, ny):
    """max over the sector of p . n (n a unit vector): its extent along n."""
    best = ox * nx + oy * ny
    a = (ox + reach * lx) * nx + (oy + reach * ly) * ny
    b = (ox + reach * hx) * nx + (oy + reach * hy) * ny
    if a > best:
        best = a
    if b > best:
        best = b
    if _in_wedge(nx, ny, lx, ly, hx, hy, mx, my):
        c = (ox + reach * nx) * nx + (oy + reach * ny) * ny
        if c > best:
            best = c
    return best


@njit(cache=True, _nrt=False)
def sector_hits_walls(ox, oy, reach, lx, ly, hx, hy, mx, my, width, height):
    """The sector reaches past a wall of the arena [0, width] x [0, height].

    Only walls within ``reach`` of the apex can be hit, so only those are tested.
    """
    if ox + reach >= width and \
            sector_support(ox, oy, reach, lx, ly, hx, hy, mx, my, 1.0, 0.0) >= width:
        return True
    if ox - reach <= 0.0 and \
            sector_support(ox, oy, reach, lx, ly, hx, hy, mx, my, -1.0, 0.0) >= 0.0:
        return True
    if oy + reach >= height and \
            sector_support(ox, oy, reach, lx, ly, hx, hy, mx, my, 0.0, 1.0) >= height:
        return True
    return oy - reach <= 0.0 and \
        sector_support(ox, oy, reach, lx, ly, hx, hy, mx, my, 0.0, -1.0) >= 0.0


@njit(cache=True, _nrt=False)
def _segments_cross(ax, ay, bx, by, cx, cy, dx, dy):
    """Closed segments ab and cd intersect."""
    d1 = (bx - ax) * (cy - ay) - (by - ay) * (cx - ax)
    d2 = (bx - ax) * (dy - ay) - (by - ay) * (dx - ax)
    d3 = (dx - cx) * (ay - cy) - (dy - cy) * (ax - cx)
    d4 = (dx - cx) * (by - cy) - (dy - cy) * (bx - cx)
    if ((d1 > 0.0 and d2 < 0.0) or (d1 < 0.0 and d2 > 0.0)) and \
            ((d3 > 0.0 and d4 < 0.0) or (d3 < 0.0 and d4 > 0.0)):
        return True
    if d1 == 0.0 and _on_seg(ax, ay, bx, by, cx, cy):
        return True
    if d2 == 0.0 and _on_seg(ax, ay, bx, by, dx, dy):
        return True
    if d3 == 0.0 and _on_seg(cx, cy, dx, dy, ax, ay):
        return True
    return d4 == 0.0 and _on_seg(cx, cy, dx, dy, bx, by)


@njit(cache=True, _nrt=False)
def _on_seg(ax, ay, bx, by, px, py):
    return min(ax, bx) <= px <= max(ax, bx) and min(ay, by) <= py <= max(ay, by)


@njit(cache=True, _nrt=False)
def _arc_hits_segment(ox, oy, reach, lx, ly, hx, hy, mx, my, ax, ay, bx, by):
    """The sector's arc crosses segment ab."""
    ex = bx - ax
    ey = by - ay
    fx = ax - ox
    fy = ay - oy
    A = ex * ex + ey * ey
    B = 2.0 * (fx * ex + fy * ey)
    C = fx * fx + fy * fy - reach * reach
    disc = B * B - 4.0 * A * C
    if A == 0.0 or disc < 0.0:
        return False
    sq = math.sqrt(disc)
    for t in ((-B - sq) / (2.0 * A), (-B + sq) / (2.0 * A)):
        if 0.0 <= t <= 1.0 and _in_wedge(fx + t * ex, fy + t * ey, lx, ly, hx, hy, mx, my):
            return True
    return False


@njit(cache=True, _nrt=False)
def sector_hits_rect(ox, oy, reach, lx, ly, hx, hy, mx, my, cx, cy, hw, hh, angle):
    """The sector and the rotated rectangle share a point (exact, convex sets)."""
    if point_rect_distance(ox, oy, cx, cy, hw, hh, angle) <= 0.0:
        return True
    ca = math.cos(angle)
    sa = math.sin(angle)
    r2 = reach * reach
    for k in range(4):
        ax, ay = _rect_corner(cx, cy, hw, hh, ca, sa, k)
        dx = ax - ox
        dy = ay - oy
        if dx * dx + dy * dy <= r2 and _in_wedge(dx, dy, lx, ly, hx, hy, mx, my):
            return True
    for k in range(4):
        ax, ay = _rect_corner(cx, cy, hw, hh, ca, sa, k)
        bx, by = _rect_corner(cx, cy, hw, hh, ca, sa, (k + 1) % 4)
        if _segments_cross(ox, oy, ox + reach * lx, oy + reach * ly, ax, ay, bx, by):
            return True
        if _segments_cross(ox, oy, ox + reach * hx, oy + reach * hy, ax, ay, bx, by):
            return True
        if _arc_hits_segment(ox, oy, reach, lx, ly, hx, hy, mx, my, ax, ay, bx, by):
            return True
    return False


@njit(cache=True, _nrt=False)
def _rect_corner(cx, cy, hw, hh, ca, sa, k):
    """Corner k (counter-clockwise from (+hw, +hh)) of a rotated rectangle."""
    sx = 1.0 if (k == 0 or k == 3) else -1.0
    sy = 1.0 if k < 2 else -1.0
    return cx + ca * sx * hw - sa * sy * hh, cy + sa * sx * hw + ca * sy * hh
