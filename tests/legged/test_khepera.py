"""Khepera world: IR readings, barrier and gripper outcomes for hand-placed scenes."""

import math

import numpy as np
import pytest

from legged.khepera import robot as R
from legged.khepera import world as W
from legged.khepera.params import KheperaParams, check_params, ir_angles
from legged.stages import active_modules, check_stages

P = KheperaParams()          # arena 0.60 x 0.35 m, radius 0.0275, IR range 0.05
NO_OBJ = np.zeros((0, 2))
NO_STATE = np.zeros(0, np.int64)


def _ir(x, y, theta, obj_xy=NO_OBJ, obj_state=NO_STATE, noisy=False, seed=0, step=0):
    out = np.zeros(6)
    W.read_ir(x, y, theta, ir_angles(), obj_xy, obj_state, P, seed, step,
              0.05 if noisy else 0.0, out)
    return out


def test_ir_reads_a_wall_ahead_with_the_linear_response():
    # facing +x, 2 cm gap between body and the right wall: sensors at +-10 deg cast
    # rays of length 0.02 / cos(10 deg) from the body edge point
    x = P.arena_w - P.radius - 0.02
    r = _ir(x, 0.175, 0.0)
    a = math.radians(10)
    d = (P.arena_w - (x + P.radius * math.cos(a))) / math.cos(a)
    assert r[2] == pytest.approx(1 - d / 0.05) and r[3] == pytest.approx(r[2])
    # +-45 deg: distance (gap + R(1 - cos45)) / cos45, beyond 5 cm -> 0
    d45 = (0.02 + P.radius * (1 - math.cos(math.pi / 4))) / math.cos(math.pi / 4)
    assert r[1] == pytest.approx(max(0.0, 1 - d45 / 0.05))
    assert r[0] == 0.0 and r[5] == 0.0       # side sensors see nothing within range


def test_ir_side_sensor_sees_a_wall_to_the_left_only():
    r = _ir(0.3, P.arena_h - P.radius - 0.01, 0.0)   # heading +x, top wall 1 cm left
    assert r[0] == pytest.approx(1 - 0.01 / 0.05)
    assert np.all(r[2:] == 0.0)


def test_ir_sees_an_object_and_not_a_held_one():
    # object 1 cm ahead of the body edge (centre at edge + 1 cm + r)
    ox = 0.3 + P.radius + 0.01 + P.r_object
    obj = np.array([[ox, 0.175]])
    r = _ir(0.3, 0.175, 0.0, obj, np.array([W.ON_FLOOR]))
    # the +10 deg ray from the edge point hits the circle: solve exactly
    a = math.radians(10)
    o = np.array([0.3 + P.radius * math.cos(a), 0.175 + P.radius * math.sin(a)])
    dvec = np.array([math.cos(a), math.sin(a)])
    e = o - obj[0]
    b = dvec @ e
    t = -b - math.sqrt(b * b - (e @ e - P.r_object ** 2))
    assert r[2] == pytest.approx(1 - t / 0.05)
    r_held = _ir(0.3, 0.175, 0.0, obj, np.array([W.HELD]))
    assert np.all(r_held == 0.0)


def test_ir_noise_is_reproducible_and_has_the_documented_size():
    free = [_ir(0.3, 0.175, 0.0, noisy=True, seed=3, step=t)[2] for t in range(4000)]
    again = [_ir(0.3, 0.175, 0.0, noisy=True, seed=3, step=t)[2] for t in range(4000)]
    assert free == again
    # nothing in range: reading = max(0, N(0, 0.05^2)): half zeros, mean 0.05/sqrt(2 pi)
    f = np.array(free)
    assert 0.45 < np.mean(f == 0.0) < 0.55
    assert np.mean(f) == pytest.approx(0.05 / math.sqrt(2 * math.pi), rel=0.1)


def _front_object(theta=0.0, x=0.3, y=0.175, shift=0.0):
    off = P.radius + P.r_object + shift
    return np.array([[x + off * math.cos(theta), y + off * math.sin(theta)]])


def test_barrier_sees_an_object_in_the_gripper_only_with_the_arm_down():
    obj = _front_object(0.7)
    st = np.array([W.ON_FLOOR])
    assert W.barrier_object(0.3, 0.175, 0.7, 0, -1, obj, st, P) == 0
    assert W.barrier_object(0.3, 0.175, 0.7, 1, -1, obj, st, P) == -1
    far = _front_object(0.7, shift=1.5 * P.r_object)    # beyond the 1.0 r tolerance
    assert W.barrier_object(0.3, 0.175, 0.7, 0, -1, far, st, P) == -1


def test_closing_the_gripper_on_an_object_grasps_it():
    obj = _front_object()
    st = np.array([W.ON_FLOOR])
    h, ev = W.actuate_gripper(0.3, 0.175, 0.0, 0, 0, 1, -1, 0, obj, st, P)
    assert (h, ev, st[0]) == (0, W.EV_GRASP, W.HELD)


def test_closing_with_the_arm_up_or_nothing_sensed_grasps_nothing():
    st = np.array([W.ON_FLOOR])
    assert W.actuate_gripper(0.3, 0.175, 0.0, 1, 0, 1, -1, 0, _front_object(), st, P) == \
        (-1, W.EV_NONE)
    assert W.actuate_gripper(0.3, 0.175, 0.0, 0, 0, 1, -1, -1, _front_object(), st, P) == \
        (-1, W.EV_NONE)
    assert st[0] == W.ON_FLOOR


def test_release_with_the_arm_up_next_to_a_wall_puts_the_object_outside():
    x = P.arena_w - P.radius - 0.001                      # body against the right wall
    obj = _front_object(x=x)
    st = np.array([W.HELD])
    h, ev = W.actuate_gripper(x, 0.175, 0.0, 1, 1, 0, 0, 0, obj, st, P)
    assert (h, ev, st[0]) == (-1, W.EV_OUTSIDE, W.OUTSIDE)


def test_release_away_from_walls_or_with_the_arm_down_drops_it_on_the_floor():
    st = np.array([W.HELD])
    obj = _front_object()
    h, ev = W.actuate_gripper(0.3, 0.175, 0.0, 1, 1, 0, 0, 0, obj, st, P)
    assert (h, ev, st[0]) == (-1, W.EV_DROP, W.ON_FLOOR)
    assert obj[0] == pytest.approx([0.3 + P.radius + P.r_object, 0.175])
    x = P.arena_w - P.radius - 0.001
    obj = _front_object(x=x)
    st = np.array([W.HELD])
    h, ev = W.actuate_gripper(x, 0.175, 0.0, 0, 1, 0, 0, 0, obj, st, P)
    assert (ev, st[0]) == (W.EV_DROP, W.ON_FLOOR)
    assert obj[0, 0] == pytest.approx(P.arena_w - P.r_object)   # clamped inside


def _genome_driving(v_left, v_right, arm=-0.5, grip=-0.5):
    """A genome whose wheel IHUs output constant tanh(bias) values."""
    net = R.build_network()
    g = np.zeros(net.n_params)
    for name, y in (("wheel_l", v_left), ("wheel_r", v_right), ("arm", arm),
                    ("gripper", grip)):
        g[net.slices[name].start + 2] = math.atanh(y)
    return g


def test_straight_driving_robot_reaches_a_wall_and_never_overlaps_it():
    g = _genome_driving(0.9, 0.9)
    a = np.ones(11, bool)
    s, traj, _ = R._run(g, a, P, 4, True)
    r = P.radius
    assert np.all(traj[:, 0] >= r - 1e-9) and np.all(traj[:, 0] <= P.arena_w - r + 1e-9)
    assert np.all(traj[:, 1] >= r - 1e-9) and np.all(traj[:, 1] <= P.arena_h - r + 1e-9)
    step = np.hypot(*np.diff(traj[:, :2], axis=0).T)
    assert step.max() == pytest.approx(0.9 * P.v_max * P.dt, rel=1e-9)
    assert s.touch_steps > 0
    # motion term: speed 0.9, no turning, zero on touching steps
    assert s.motion == pytest.approx(0.9 * (P.steps - s.touch_steps) / P.steps, abs=0.01)
    # coverage: the cells of the 10 x 6 grid on the straight path, start cell not counted
    cells = {(min(9, int(x / 0.06)), min(5, int(y / 0.06))) for x, y in traj[:, :2]}
    assert s.coverage == pytest.approx((len(cells) - 1) / 59)


def test_spinning_in_place_scores_no_exploration():
    s = R.episode(_genome_driving(-0.5, 0.5), np.ones(11, bool), P, 1)
    assert s.motion == 0.0 and s.coverage == 0.0 and s.touch_steps == 0
    assert R.fitness_of("explore", s) == 0.0


def test_driving_backward_counts_against_the_motion_term():
    s = R.episode(_genome_driving(-0.9, -0.9), np.ones(11, bool), P, 4)
    assert s.motion < -0.1
    assert s.motion == pytest.approx(-0.9 * (P.steps - s.touch_steps) / P.steps, abs=0.01)


def test_same_seed_same_episode_and_objects_start_apart():
    g = np.sin(np.arange(R.build_network().n_params) * 1.3)
    a = np.ones(11, bool)
    s1, t1, o1 = R._run(g, a, P, 9, True)
    s2, t2, o2 = R._run(g, a, P, 9, True)
    assert s1 == s2 and np.array_equal(t1, t2) and np.array_equal(o1, o2)
    xy = o1[0, :, :2]
    d = np.hypot(*(xy[:, None] - xy[None]).transpose(2, 0, 1))
    assert np.all(d[np.triu_indices(5, 1)] >= 2 * P.r_object + P.place_gap)


def test_protocols_have_the_documented_stages_and_budget():
    net = R.build_network()
    assert net.n_modules == 11 and net.n_params == 33 + 110
    staged, single = R.stages("staged", (3, 4, 5)), R.stages("single", (3, 4, 5))
    check_stages(net, staged)
    check_stages(net, single)
    assert [s.name for s in staged] == ["explore", "grasp", "outside"]
    assert single[0].generations == 12 and single[0].task.fitness == "outside"
    assert active_modules(net, staged, 0).sum() == 8
    assert active_modules(net, staged, 1).sum() == 10
    with pytest.raises(ValueError, match="protocol"):
        R.stages("triple")


def test_bad_parameters_name_the_field():
    with pytest.raises(ValueError, match="ir_range"):
        check_params(P._replace(ir_range=0.0))
    with pytest.raises(ValueError, match="steps"):
        R.stages("staged", params=P._replace(steps=0))
