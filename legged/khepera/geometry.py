"""Khepera-specific geometry: one disc against the arena walls and floor objects.

``swarm.kernels.collide`` was still changing while this package was written,
so the few helpers the Khepera needs live here (same method: the move along
the arc is clipped by bisection on the travelled fraction before any overlap;
the heading still turns fully, a disc turning in place never overlaps).
"""

from numba import njit

from swarm.kernels.kinematics import arc_displacement, wrap_angle

CLIP_ITERS = 16       # bisection halvings: 2**-16 of an 8 mm step is ~1e-7 m
OVERLAP_EPS = 1e-12   # m, contact is allowed, interpenetration is not


@njit(cache=True)
def disc_free(x, y, radius, width, height, circles, n_circles):
    """True if the disc at (x, y) overlaps neither a wall nor circles[:n_circles] (cx, cy, r)."""
    if min(min(x, width - x), min(y, height - y)) < radius - OVERLAP_EPS:
        return False
    for k in range(n_circles):
        lim = radius + circles[k, 2] - OVERLAP_EPS
        dx = x - circles[k, 0]
        dy = y - circles[k, 1]
        if dx * dx + dy * dy < lim * lim:
            return False
    return True


@njit(cache=True)
def clip_move(x, y, theta, v, omega, dt, radius, width, height, circles, n_circles):
    """Pose after moving along the (v, omega) arc for dt, clipped before any overlap.

    Returns (x1, y1, theta1, fraction), fraction = 1 for a free move.
    """
    theta1 = wrap_angle(theta + omega * dt)
    dx, dy = arc_displacement(theta, v, omega, dt)
    if disc_free(x + dx, y + dy, radius, width, height, circles, n_circles):
        return x + dx, y + dy, theta1, 1.0
    lo = 0.0
    hi = 1.0
    for _ in range(CLIP_ITERS):
        mid = 0.5 * (lo + hi)
        ddx, ddy = arc_displacement(theta, v, omega, mid * dt)
        if disc_free(x + ddx, y + ddy, radius, width, height, circles, n_circles):
            lo = mid
        else:
            hi = mid
    if lo == 0.0:
        return x, y, theta1, 0.0
    ddx, ddy = arc_displacement(theta, v, omega, lo * dt)
    return x + ddx, y + ddy, theta1, lo


@njit(cache=True)
def wall_clearance(x, y, width, height):
    """Distance from a point to the nearest wall of [0, width] x [0, height] (< 0 outside)."""
    return min(min(x, width - x), min(y, height - y))

