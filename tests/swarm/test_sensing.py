import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

import swarm
from swarm.controller import (
    OBS_CLUSTER_AHEAD,
    OBS_CONC,
    OBS_GOAL_BEARING,
    OBS_GOAL_DISTANCE,
    OBS_IR,
    OBS_PUCK_AHEAD,
)
from tests.naive import disc_in_sector_polar, sector_counts_atan2
from tests.swarm.worlds import world

R = 0.036
REACH = R + 0.072  # IR range is measured beyond the body


def polar(x, y, theta, dist, bearing_deg):
    a = theta + math.radians(bearing_deg)
    return x + dist * math.cos(a), y + dist * math.sin(a)


def ir(w):
    return w.sense()[0, OBS_IR:OBS_IR + 5]


def test_no_obstacle_in_open_space():
    assert ir(world([(0.75, 0.75, 0.3)])).tolist() == [0, 0, 0, 0, 0]


def test_a_robot_in_one_sector_sets_only_that_bit():
    for k, bearing in enumerate((72.0, 36.0, 0.0, -36.0, -72.0)):
        # at this distance the other disc subtends +-15 deg: inside one 36-deg sector
        ox, oy = polar(0.75, 0.75, 0.4, REACH + R - 0.005, bearing)
        bits = world([(0.75, 0.75, 0.4), (ox, oy, 0.0)]).sense()[0, OBS_IR:OBS_IR + 5]
        expected = [0.0] * 5
        expected[k] = 1.0
        assert bits.tolist() == expected, (bearing, bits)


def test_a_robot_just_out_of_range_is_not_seen_and_just_inside_is():
    far = polar(0.75, 0.75, 0.0, REACH + R + 1e-4, 0.0)
    near = polar(0.75, 0.75, 0.0, REACH + R - 1e-4, 0.0)
    assert ir(world([(0.75, 0.75, 0.0), (*far, 0.0)])).sum() == 0
    assert ir(world([(0.75, 0.75, 0.0), (*near, 0.0)])).tolist() == [0, 0, 1, 0, 0]


def test_walls_ahead_and_to_the_left():
    # heading +x, centre 10.5 cm from the right wall: only the front sector (+-18 deg,
    # reach 10.8 cm from the centre) gets past it: 0.108 > 0.105 > 0.108 cos(18 deg)
    assert ir(world([(1.5 - 0.105, 0.75, 0.0)])).tolist() == [0, 0, 1, 0, 0]
    # 5 cm from the wall the oblique sectors reach it as well (0.108 cos(54 deg) > 0.05)
    assert ir(world([(1.5 - 0.05, 0.75, 0.0)])).tolist() == [1, 1, 1, 1, 1]
    # heading +x with the top wall 6 cm to the left: S1 (+72 deg) sees it, S5 does not
    bits = ir(world([(0.75, 1.5 - 0.06, 0.0)]))
    assert bits[0] == 1.0 and bits[4] == 0.0 and bits[2] == 0.0


def test_a_wall_behind_is_not_seen():
    assert ir(world([(0.05, 0.75, 0.0)])).sum() == 0


@pytest.mark.parametrize("radius, seen", [(0.02, True), (0.01, False)])
def test_a_circle_beyond_the_reach_is_seen_only_when_its_edge_comes_within_it(radius, seen):
    # centre 1.5 cm past the reach (10.8 cm): a 2 cm radius brings the edge inside, 1 cm
    # does not; a second circle far away must not lend its numbers to the first
    ahead = {"kind": "circle", "x": 0.75 + REACH + 0.015, "y": 0.75, "radius": radius}
    far = {"kind": "circle", "x": 0.2, "y": 0.2, "radius": 0.05}
    bits = ir(world([(0.75, 0.75, 0.0)], obstacles=[ahead, far])).tolist()
    assert bits == ([0, 0, 1, 0, 0] if seen else [0, 0, 0, 0, 0])


@pytest.mark.parametrize("theta", [0.0, 0.4, 1.3, 2.5, -2.0, -0.7])
def test_a_small_circle_on_a_sectors_middle_ray_is_seen_by_that_sector_alone(theta):
    # centre 5 mm past the reach on the ray through the sector's middle, radius 1 cm: its
    # edge is 5 mm inside the reach, and the ray's +-18 deg edges pass 3.5 cm from its
    # centre, so exactly that sector sees it, whatever the heading
    for k, bearing in enumerate((72.0, 36.0, 0.0, -36.0, -72.0)):
        cx, cy = polar(0.75, 0.75, theta, REACH + 0.005, bearing)
        disc = {"kind": "circle", "x": cx, "y": cy, "radius": 0.01}
        expected = [0.0] * 5
        expected[k] = 1.0
        bits = ir(world([(0.75, 0.75, theta)], obstacles=[disc])).tolist()
        assert bits == expected, (theta, bearing, bits)


@settings(max_examples=300, deadline=None)
@given(theta=st.floats(-math.pi, math.pi), bearing=st.floats(-100.0, 100.0),
       beyond=st.floats(-0.02, 0.02), radius=st.floats(0.004, 0.03))
def test_a_circle_is_seen_by_exactly_the_sectors_it_reaches(theta, bearing, beyond, radius):
    # reference: distances to each circular sector from angles (tests.naive), no shared code
    cx, cy = polar(0.75, 0.75, theta, REACH + beyond, bearing)
    assume(math.hypot(cx - 0.75, cy - 0.75) - radius > R + 1e-3)   # clear of the body
    expected = disc_in_sector_polar(0.75, 0.75, theta, REACH, cx, cy, radius)
    # a hair off the boundary either way must not decide the case
    assume(disc_in_sector_polar(0.75, 0.75, theta, REACH, cx, cy, radius + 1e-7) ==
           disc_in_sector_polar(0.75, 0.75, theta, REACH, cx, cy, radius - 1e-7))
    disc = {"kind": "circle", "x": cx, "y": cy, "radius": radius}
    assert ir(world([(0.75, 0.75, theta)], obstacles=[disc])).tolist() == expected


@pytest.mark.parametrize("offset_deg", [-12.0, 12.0])
def test_a_circle_just_past_the_arc_near_an_edge_is_seen_at_every_heading(offset_deg):
    # the disc's centre 3 mm past the arc, 12 deg off the sector's middle: only the arc
    # part of the sector reaches it (the edge segments end 5.7 mm short of its edge)
    for theta in np.linspace(-math.pi, math.pi, 36, endpoint=False):
        for bearing in (72.0, 36.0, 0.0, -36.0, -72.0):
            cx, cy = polar(0.75, 0.75, theta, REACH + 0.003, bearing + offset_deg)
            disc = {"kind": "circle", "x": cx, "y": cy, "radius": 0.008}
            expected = disc_in_sector_polar(0.75, 0.75, theta, REACH, cx, cy, 0.008)
            assert sum(expected) == 1.0
            bits = ir(world([(0.75, 0.75, theta)], obstacles=[disc])).tolist()
            assert bits == expected, (theta, bearing, bits)


def test_static_circle_and_rotated_rect_are_seen_in_their_sectors():
    circle = {"kind": "circle", "x": 0.75 + 0.09, "y": 0.75, "radius": 0.02}
    assert ir(world([(0.75, 0.75, 0.0)], obstacles=[circle])).tolist() == [0, 0, 1, 0, 0]
    # a thin rectangle at -72 deg (right), rotated 45 deg
    rx, ry = polar(0.75, 0.75, 0.0, 0.09, -72.0)
    rect = {"kind": "rect", "x": rx, "y": ry, "width": 0.03, "height": 0.01, "angle_deg": 45.0}
    assert ir(world([(0.75, 0.75, 0.0)], obstacles=[rect])).tolist() == [0, 0, 0, 0, 1]


def test_concentration_hand_case_and_normalisation():
    x, y, th = 0.75, 0.75, 0.5
    pucks = [polar(x, y, th, 0.3, b) for b in (70.0, 60.0, 0.0, 5.0, 10.0, -80.0, 170.0)]
    obs = world([(x, y, th)], pucks).sense()[0]
    # 2 in S1, 3 in S3, 1 in S5, the one behind is not counted: C = N_i / 6
    assert np.allclose(obs[OBS_CONC:OBS_CONC + 5], np.array([2, 0, 3, 0, 1]) / 6)


def test_concentration_is_all_zero_without_pucks_in_front():
    obs = world([(0.75, 0.75, 0.0)], [(0.2, 0.75), (0.3, 0.2)]).sense()[0]
    assert obs[OBS_CONC:OBS_CONC + 5].tolist() == [0, 0, 0, 0, 0]


@settings(max_examples=60, deadline=None)
@given(st.lists(st.tuples(st.floats(0.02, 1.48), st.floats(0.02, 1.48)), min_size=1,
                max_size=60),
       st.floats(0.1, 1.4), st.floats(0.1, 1.4), st.floats(-math.pi, math.pi))
def test_concentration_counts_equal_brute_force_bearings(pucks, x, y, th):
    # two formulations (rotated cross products vs atan2) may round differently only for a
    # bearing on a sector edge itself, a set of measure zero: keep clear of it
    for px, py in pucks:
        b = math.degrees(math.atan2(py - y, px - x) - th)
        b = (b + 180.0) % 360.0 - 180.0
        assume(min(abs(b - e) for e in (-90, -54, -18, 18, 54, 90)) > 1e-7)
    w = world([(x, y, th)], pucks)
    counts = sector_counts_atan2(x, y, th, w.pucks.xy, w.pucks.holder)
    obs = w.sense()[0]
    total = counts.sum()
    expected = counts / total if total else counts
    assert np.allclose(obs[OBS_CONC:OBS_CONC + 5], expected, rtol=0, atol=1e-15)


def test_puck_ahead_and_cluster_ahead():
    x, y, th = 0.75, 0.75, 0.0
    g = R + 0.015  # gripper point distance
    pucks = [(x + g + 0.02, y), (x + g + 0.02 + 0.04, y + 0.01), (x + g + 0.02 + 0.08, y),
             (x + 0.3, y + 0.3)]
    obs = world([(x, y, th)], pucks).sense()[0]
    assert obs[OBS_PUCK_AHEAD] == 1       # only the first lies within a diameter beyond
    assert obs[OBS_CLUSTER_AHEAD] == 2    # itself and the one 4.1 cm away (<= 6 cm)


def test_a_puck_outside_the_cone_is_not_ahead():
    x, y = 0.75, 0.75
    p = polar(x, y, 0.0, R + 0.03, 40.0)
    assert world([(x, y, 0.0)], [p]).sense()[0, OBS_PUCK_AHEAD] == 0


def test_goal_bearing_and_distance():
    w = world([(0.5, 0.5, math.pi / 2)], goal={"x": 1.0, "y": 0.5})
    obs = w.sense()[0]
    assert math.isclose(obs[OBS_GOAL_BEARING], -math.pi / 2)
    assert math.isclose(obs[OBS_GOAL_DISTANCE], 0.5)


@settings(max_examples=60, deadline=None)
@given(st.lists(st.tuples(st.floats(0.02, 1.48), st.floats(0.02, 1.48)), min_size=1,
                max_size=60),
       st.floats(0.1, 1.4), st.floats(0.1, 1.4), st.floats(-math.pi, math.pi),
       st.floats(0.05, 2.5), st.sampled_from(["brute", "grid", "overflow"]))
def test_concentration_of_finite_range_counts_only_pucks_within_it(pucks, x, y, th, reach,
                                                                   method):
    for px, py in pucks:
        b = math.degrees(math.atan2(py - y, px - x) - th)
        b = (b + 180.0) % 360.0 - 180.0
        assume(min(abs(b - e) for e in (-90, -54, -18, 18, 54, 90)) > 1e-7)
        assume(abs(math.hypot(px - x, py - y) - reach) > 1e-9)
    # the grid's candidates around the robot (forced by conc_grid_min_pucks = 0; used by
    # itself when the range is small against the arena), brute force over all pucks (for a
    # range beyond a quarter of the arena), or an overflowed grid (brute force again)
    min_pucks = 10**9 if method == "brute" else 0
    w = world([(x, y, th)], pucks, sensors={"concentration_range": reach},
              engine={"puck_cell_capacity": 1, "conc_grid_min_pucks": min_pucks})
    if method == "overflow":
        w.pgrid.shape[2] = 1   # as after an insert into a full cell, before the rebuild
    inside = np.array([math.hypot(px - x, py - y) <= reach for px, py in w.pucks.xy])
    holder = np.where(inside, w.pucks.holder, 0)   # "held" = not counted: outside the range
    counts = sector_counts_atan2(x, y, th, w.pucks.xy, holder)
    obs = w.sense()[0]
    total = counts.sum()
    expected = counts / total if total else counts
    assert np.allclose(obs[OBS_CONC:OBS_CONC + 5], expected, rtol=0, atol=1e-15)


def test_a_range_beyond_the_arena_counts_what_the_whole_arena_detectors_count():
    pucks = [(0.1 + 0.13 * i, 0.2 + 0.11 * (i % 7)) for i in range(10)]
    for th in (0.0, 1.0, -2.5):
        whole = world([(0.7, 0.6, th)], pucks).sense()[0]
        ranged = world([(0.7, 0.6, th)], pucks, sensors={"concentration_range": 3.0}).sense()[0]
        assert np.array_equal(whole, ranged)
        assert whole[OBS_CONC:OBS_CONC + 5].sum() > 0


@pytest.mark.parametrize("bad", [0.0, -1.0])
def test_a_non_positive_concentration_range_is_refused(bad):
    with pytest.raises(ValueError, match="concentration_range"):
        swarm.apply_overrides(swarm.canonical_scenario(), [f"sensors.concentration_range={bad}"])
