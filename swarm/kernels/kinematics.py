"""Unicycle motion: exact arc integration and the Kanayama tracking law (docs/models.md).

Perfect velocity tracking is assumed [seed]: the (v, omega) a controller or the
tracker asks for, clipped to the robot's limits, is what the robot does during
the step, so integrating along the arc is exact (no Euler drift).
"""

import math

import numpy as np
from numba import njit


@njit(cache=True, _nrt=False)
def wrap_angle(a):
    """Angle wrapped to (-pi, pi]."""
    if -math.pi < a <= math.pi:
        return a
    b = a - 2.0 * math.pi * math.floor((a + math.pi) / (2.0 * math.pi))
    return math.pi if b <= -math.pi else b


@njit(cache=True, _nrt=False)
def _wrap_angles_into(a, out):
    for i in range(a.shape[0]):
        out[i] = wrap_angle(a[i])


def wrap_angles(a: np.ndarray) -> np.ndarray:
    """``wrap_angle`` of every element of an array (any shape), in one compiled loop: the
    compiled controllers' bits, for batch controllers, at about the cost of one NumPy
    operation (the same wrap in NumPy takes eight)."""
    if type(a) is np.ndarray and a.ndim == 1 and a.dtype == _FLOAT64:   # the common case
        out = np.empty(a.shape[0])
        _wrap_angles_into(a, out)
        return out
    a = np.asarray(a, dtype=np.float64)
    out = np.empty(a.shape)
    _wrap_angles_into(a.reshape(-1), out.reshape(-1))
    return out


_FLOAT64 = np.dtype(np.float64)


@njit(cache=True, _nrt=False)
def arc_displacement(theta, v, omega, dt):
    """(dx, dy) of a unicycle moving at (v, omega) for dt from heading theta.

    Exact: for omega != 0 the path is a circle of radius v / omega; a series
    is used near omega = 0, where the closed form loses precision.
    """
    return arc_displacement_cs(math.cos(theta), math.sin(theta), v, omega, dt)


@njit(cache=True, _nrt=False)
def arc_displacement_cs(ct, st, v, omega, dt):
    """``arc_displacement`` for a heading given by its cosine and sine."""
    phi = omega * dt
    if abs(phi) < 1e-6:
        # sin(phi)/phi and (1 - cos phi)/phi to O(phi^4)
        s = dt * (1.0 - phi * phi / 6.0)
        c = dt * (phi / 2.0 - phi * phi * phi / 24.0)
    else:
        s = math.sin(phi) / omega
        c = (1.0 - math.cos(phi)) / omega
    return v * (ct * s - st * c), v * (st * s + ct * c)


# ---- a world point seen from a moving robot -----------------------------------------
# During a move at (v, omega) a world-fixed point at robot-frame (x0, y0) at the start
# turns by -omega t about the origin and shifts back by the arc's displacement. With
# u = tan(omega t / 2) and sigma = 2 u / omega (sigma = t when omega = 0; monotone in t
# for |omega t| < pi) its coordinates are rational in sigma, and the times at which it
# meets a line are the roots of a quadratic: exact, with no 1/omega to blow up.

SERIES_Z = 1e-4   # |omega t / 2| below which tan(z) / z is summed as a series


@njit(cache=True, _nrt=False)
def sigma_of_time(omega, t):
    """sigma = 2 tan(omega t / 2) / omega (= t when omega = 0); valid for |omega t| < pi."""
    z = 0.5 * omega * t
    if abs(z) < SERIES_Z:
        return t * (1.0 + z * z / 3.0)
    return 2.0 * math.tan(z) / omega


@njit(cache=True, _nrt=False)
def path_point(x0, y0, v, omega, sigma):
    """Robot-frame position, at parameter sigma, of a world point at (x0, y0) at the start."""
    h = 0.5 * omega * sigma
    h2 = h * h
    den = 1.0 + h2
    x = (x0 * (1.0 - h2) + y0 * omega * sigma - v * sigma) / den
    y = (-x0 * omega * sigma + y0 * (1.0 - h2) + v * h * sigma) / den
    return x, y


@njit(cache=True, _nrt=False)
def path_line_roots(x0, y0, v, omega, nx, ny, c):
    """Parameters sigma at which the robot-frame path of (x0, y0) meets nx x + ny y = c.

    Returns (k, s1, s2): k in {0, 1, 2} roots, in no particular order.
    """
    a2 = -(nx * x0 + ny * y0 + c) * omega * omega * 0.25 + ny * v * omega * 0.5
    a1 = nx * (y0 * omega - v) - ny * x0 * omega
    a0 = nx * x0 + ny * y0 - c
    if a2 == 0.0:
        if a1 == 0.0:
            return 0, 0.0, 0.0
        return 1, -a0 / a1, 0.0
    disc = a1 * a1 - 4.0 * a2 * a0
    if disc < 0.0:
        return 0, 0.0, 0.0
    sq = math.sqrt(disc)
    q = -0.5 * (a1 + (sq if a1 >= 0.0 else -sq))
    if q == 0.0:
        return 1, 0.0, 0.0
    return 2, q / a2, a0 / q


@njit(cache=True, _nrt=False)
def path_bound(x0, y0, v, omega, T):
    """Upper bound on the robot-frame path length of (x0, y0) over a move of duration T.

    Its robot-frame speed is at most |v| + |omega| d, and its distance d from the
    centre grows at most |v| t: no square root, no division (a cheap pre-filter).
    """
    av = abs(v)
    return T * (av + abs(omega) * (abs(x0) + abs(y0) + av * T))


@njit(cache=True, _nrt=False)
def integrate_arc(xy, theta, v, omega, dt, out_xy, out_theta):
    """Advance unicycles exactly along their arcs for one step.

    xy (n, 2) m; theta (n,) rad; v (n,) m/s; omega (n,) rad/s; dt s.
    Writes out_xy (n, 2) and out_theta (n,) (wrapped); may alias the inputs.
    """
    for i in range(xy.shape[0]):
        dx, dy = arc_displacement(theta[i], v[i], omega[i], dt)
        out_xy[i, 0] = xy[i, 0] + dx
        out_xy[i, 1] = xy[i, 1] + dy
        out_theta[i] = wrap_angle(theta[i] + omega[i] * dt)


@njit(cache=True, _nrt=False)
def clip(x, lo, hi):
    return lo if x < lo else (hi if x > hi else x)


@njit(cache=True, _nrt=False)
def kanayama(x, y, theta, x_r, y_r, theta_r, v_r, omega_r, k_x, k_y, k_theta):
    """Kanayama et al. (1990) tracking law: (v, omega) toward a reference posture.

    Errors are taken in the robot frame:
    x_e, y_e = R(-theta) (p_r - p), theta_e = theta_r - theta;
    v = v_r cos(theta_e) + k_x x_e, omega = omega_r + v_r (k_y y_e + k_theta sin(theta_e)).
    Units: k_x 1/s, k_y 1/m^2, k_theta 1/m.
    """
    return kanayama_cs(x, y, math.cos(theta), math.sin(theta), x_r, y_r, math.cos(theta_r),
                       math.sin(theta_r), v_r, omega_r, k_x, k_y, k_theta)


@njit(cache=True, _nrt=False)
def kanayama_cs(x, y, ct, st, x_r, y_r, cr, sr, v_r, omega_r, k_x, k_y, k_theta):
    """``kanayama`` with both headings given by cosine and sine (no trigonometry).

    cos(theta_e) and sin(theta_e) follow from the angle-difference identities.
    """
    dx = x_r - x
    dy = y_r - y
    x_e = ct * dx + st * dy
    y_e = -st * dx + ct * dy
    cos_e = cr * ct + sr * st
    sin_e = sr * ct - cr * st
    v = v_r * cos_e + k_x * x_e
    omega = omega_r + v_r * (k_y * y_e + k_theta * sin_e)
    return v, omega


@njit(cache=True, _nrt=False)
def differential_drive(v_left, v_right, wheel_base):
    """(v, omega) of a differential-drive robot from its wheel speeds (m/s)."""
    return 0.5 * (v_left + v_right), (v_right - v_left) / wheel_base
