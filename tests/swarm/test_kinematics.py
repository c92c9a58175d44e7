import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from swarm.kernels.kinematics import integrate_arc, kanayama, kanayama_cs, wrap_angle


def test_arc_integration_lands_on_the_analytic_circle():
    # a unicycle at (0, 0) heading +x with v, omega moves on the circle of radius v/omega
    # centred at (0, v/omega); after time t it is at angle omega*t on that circle
    v, omega, dt = 0.1, 0.5, 0.1
    xy = np.zeros((1, 2))
    th = np.zeros(1)
    for _ in range(100):
        integrate_arc(xy, th, np.array([v]), np.array([omega]), dt, xy, th)
    r = v / omega
    t = 100 * dt
    assert np.allclose(xy[0], [r * math.sin(omega * t), r - r * math.cos(omega * t)], atol=1e-12)
    assert math.isclose(th[0], wrap_angle(omega * t), abs_tol=1e-12)


def test_straight_motion_for_zero_angular_velocity():
    xy = np.array([[0.2, 0.3]])
    th = np.array([math.pi / 3])
    integrate_arc(xy, th, np.array([0.1]), np.array([0.0]), 2.0, xy, th)
    c, s = math.cos(math.pi / 3), math.sin(math.pi / 3)
    assert np.allclose(xy[0], [0.2 + 0.2 * c, 0.3 + 0.2 * s])


@settings(deadline=None)   # the first example compiles the kernel
@given(st.floats(-1.0, 1.0),
       st.one_of(st.just(0.0), st.floats(1e-3, 3.0), st.floats(-3.0, -1e-3)),
       st.floats(-math.pi, math.pi))
def test_small_angle_series_matches_a_stable_closed_form(v, omega, theta):
    # near omega = 0 the kernel uses a series; compare with the closed form written
    # without cancellation: sin(phi)/omega and 2 sin^2(phi/2)/omega
    w = omega * 1e-6
    dt = 0.1
    xy = np.zeros((1, 2))
    th = np.array([theta])
    integrate_arc(xy, th, np.array([v]), np.array([w]), dt, xy, th)
    if w == 0.0:
        s, c = dt, 0.0
    else:
        s, c = math.sin(w * dt) / w, 2.0 * math.sin(w * dt / 2.0) ** 2 / w
    exact = [v * (math.cos(theta) * s - math.sin(theta) * c),
             v * (math.sin(theta) * s + math.cos(theta) * c)]
    assert np.allclose(xy[0], exact, rtol=0, atol=1e-15)


def kanayama_reference(x, y, theta, x_r, y_r, theta_r, v_r, omega_r, k_x, k_y, k_theta):
    """Kanayama et al. (1990), eq. (2)-(3), as printed: the posture error is the
    reference rotated into the robot frame by a 3x3 matrix, theta_e an angle."""
    rot = np.array([[math.cos(theta), math.sin(theta), 0.0],
                    [-math.sin(theta), math.cos(theta), 0.0],
                    [0.0, 0.0, 1.0]])
    x_e, y_e, theta_e = rot @ np.array([x_r - x, y_r - y, theta_r - theta])
    return (v_r * math.cos(theta_e) + k_x * x_e,
            omega_r + v_r * (k_y * y_e + k_theta * math.sin(theta_e)))


@settings(max_examples=200, deadline=None)
@given(st.floats(-math.pi, math.pi), st.floats(-math.pi, math.pi),
       st.floats(-0.05, 0.05), st.floats(-0.05, 0.05), st.floats(-0.1, 0.1),
       st.floats(-2.0, 2.0))
def test_both_kanayama_forms_equal_the_printed_law(th, th_r, dx, dy, v_r, w_r):
    gains = (10.0, 64.0, 16.0)
    want = kanayama_reference(0.5, 0.5, th, 0.5 + dx, 0.5 + dy, th_r, v_r, w_r, *gains)
    a = kanayama(0.5, 0.5, th, 0.5 + dx, 0.5 + dy, th_r, v_r, w_r, *gains)
    b = kanayama_cs(0.5, 0.5, math.cos(th), math.sin(th), 0.5 + dx, 0.5 + dy, math.cos(th_r),
                    math.sin(th_r), v_r, w_r, *gains)
    assert np.allclose(a, want, rtol=0, atol=1e-12)
    assert np.allclose(b, want, rtol=0, atol=1e-12)


def test_kanayama_hand_computed_case():
    # reference 1 cm ahead and 1 cm to the left, heading error 30 deg, v_r = 0.1
    v, w = kanayama(0.0, 0.0, 0.0, 0.01, 0.01, math.pi / 6, 0.1, 0.0, 10.0, 64.0, 16.0)
    assert math.isclose(v, 0.1 * math.cos(math.pi / 6) + 10.0 * 0.01)
    assert math.isclose(w, 0.1 * (64.0 * 0.01 + 16.0 * 0.5))


def test_kanayama_hand_computed_case_heading_north():
    # robot at the origin heading +y (90 deg); reference at (0.01, 0.02) heading 120 deg,
    # omega_r = 0.3. In the robot frame the reference is 2 cm ahead (x_e = 0.02) and
    # 1 cm to the right (y_e = -0.01); theta_e = 30 deg.
    # v = 0.1 cos 30 + 10 * 0.02; omega = 0.3 + 0.1 (64 * -0.01 + 16 sin 30) = 1.036
    args = (0.0, 0.0, math.pi / 2, 0.01, 0.02, 2 * math.pi / 3, 0.1, 0.3, 10.0, 64.0, 16.0)
    for v, w in (kanayama(*args), kanayama_cs(0.0, 0.0, 0.0, 1.0, 0.01, 0.02, -0.5,
                                               math.sqrt(3) / 2, 0.1, 0.3, 10.0, 64.0, 16.0)):
        assert math.isclose(v, 0.1 * math.sqrt(3) / 2 + 0.2, rel_tol=1e-12)
        assert math.isclose(w, 1.036, rel_tol=1e-12)


@settings(deadline=None)
@given(st.floats(-100.0, 100.0))
def test_wrap_angle_range_and_equivalence(a):
    w = wrap_angle(a)
    assert -math.pi < w <= math.pi
    assert math.isclose(math.cos(w), math.cos(a), abs_tol=1e-9)
    assert math.isclose(math.sin(w), math.sin(a), abs_tol=1e-9)
