"""The gripper: swept scoop, forward only, opening width, put-downs, piles, Beckers' release.

Expectations are computed by hand in the world frame (where the gripper point
is at a given time of an arc), independently of the kernel's robot-frame roots.
"""

import math

import numpy as np
import pytest

from swarm.controller import (
    CMD_SIZE,
    GRIP_DROP,
    GRIP_KEEP,
    GRIP_PICK,
    MODE_VELOCITY,
)
from swarm.scenario import ScenarioError, build_scenario
from tests.swarm.worlds import world

R, r = 0.036, 0.015
G = R + r  # gripper point ahead of the centre
HALF = 0.5 * r  # canonical opening 3 r: a centre within 0.5 r of the axis fits


def cmd(n=1, grip=GRIP_KEEP, v=0.0, w=0.0):
    c = np.zeros((n, CMD_SIZE))
    c[:, 0] = MODE_VELOCITY
    c[:, 1] = v
    c[:, 2] = w
    c[:, 3] = grip
    return c


def gripper_at(x0, y0, th0, v, w, t):
    """World position of the gripper point after driving the arc (v, w) for t."""
    if w == 0.0:
        x, y = x0 + v * t * math.cos(th0), y0 + v * t * math.sin(th0)
    else:
        rho = v / w
        x = x0 + rho * (math.sin(th0 + w * t) - math.sin(th0))
        y = y0 - rho * (math.cos(th0 + w * t) - math.cos(th0))
    th = th0 + w * t
    return x + G * math.cos(th), y + G * math.sin(th), th


def test_a_puck_between_two_step_end_points_is_scooped():
    # a 3 cm step: the puck lies 1.5 cm past the start's gripper point, 1.5 cm short of
    # the end's, so neither end pose has it within 0.5 r of the gripper point
    w = world([(0.5, 0.5, 0.0)], [(0.5 + G + 0.015, 0.5)], time={"dt": 0.3})
    w.act(cmd(grip=GRIP_PICK, v=0.1))
    assert w.robots.holding[0] == 1 and w.pucks.holder[0] == 0
    # the held puck rides at the end-of-step gripper point
    assert np.allclose(w.pucks.xy[0], [0.5 + 0.03 + G, 0.5])


@pytest.mark.parametrize("offset, caught", [(HALF - 1e-4, True), (HALF + 1e-4, False),
                                            (-(HALF - 1e-4), True), (-(HALF + 1e-4), False)])
def test_a_puck_beside_a_straight_path_is_not_scooped(offset, caught):
    w = world([(0.5, 0.5, 0.0)], [(0.5 + G + 0.015, 0.5 + offset)], time={"dt": 0.3})
    w.act(cmd(grip=GRIP_PICK, v=0.1))
    assert w.robots.holding[0] == int(caught)


@pytest.mark.parametrize("side, caught", [(HALF - 1e-4, True), (HALF + 1e-4, False),
                                          (-(HALF - 1e-4), True), (-(HALF + 1e-4), False)])
def test_curved_sweep_catches_a_puck_where_the_mouth_passed(side, caught):
    # arc of 0.5 rad (v 0.1 m/s, omega 1 rad/s, dt 0.5 s); the puck lies where the mouth
    # was at t = 0.2 s, shifted sideways along the mouth by `side`
    x0, y0, th0, v, om = 0.6, 0.5, 0.3, 0.1, 1.0
    gx, gy, th = gripper_at(x0, y0, th0, v, om, 0.2)
    p = (gx - side * math.sin(th), gy + side * math.cos(th))
    w = world([(x0, y0, th0)], [p], time={"dt": 0.5})
    w.act(cmd(grip=GRIP_PICK, v=v, w=om))
    assert w.robots.holding[0] == int(caught)
    # the end pose's gripper point is far from the puck: an end-of-step test would miss it
    ex, ey, _ = gripper_at(x0, y0, th0, v, om, 0.5)
    assert math.hypot(ex - p[0], ey - p[1]) > 2 * HALF


def test_the_first_puck_met_is_taken_not_the_lowest_index():
    pucks = [(0.5 + G + 0.02, 0.5), (0.5 + G + 0.005, 0.5 + 0.002)]
    w = world([(0.5, 0.5, 0.0)], pucks, time={"dt": 0.3})
    w.act(cmd(grip=GRIP_PICK, v=0.1))
    assert w.pucks.holder.tolist() == [-1, 0]


def test_equal_entry_times_go_to_the_higher_level_then_the_lower_index():
    # a robot-wide opening; two pucks side by side (not overlapping) enter together
    pucks = [(0.5 + G + 0.01, 0.5 + 0.016), (0.5 + G + 0.01, 0.5 - 0.016)]
    w = world([(0.5, 0.5, 0.0)], pucks, gripper={"scoop_width": 2 * R}, time={"dt": 0.3})
    w.act(cmd(grip=GRIP_PICK, v=0.1))
    assert w.pucks.holder.tolist() == [0, -1]
    w = world([(0.5, 0.5, 0.0)], pucks, gripper={"scoop_width": 2 * R}, time={"dt": 0.3})
    w.pucks.level[1] = 1     # hand-set tie-break case (the rule, not a physical pile)
    w.act(cmd(grip=GRIP_PICK, v=0.1))
    assert w.pucks.holder.tolist() == [-1, 0]


def test_no_scoop_while_reversing_or_standing_in_either_mode():
    for gripper in ({}, {"mode": "beckers"}):
        # a puck just inside the mouth: reversing carries it out, it is not caught
        w = world([(0.5, 0.5, 0.0)], [(0.5 + G - 0.002, 0.5)], gripper=gripper)
        for _ in range(5):
            w.act(cmd(grip=GRIP_PICK, v=-0.1))
        assert w.robots.holding[0] == 0
        # a puck ahead while standing still or turning on the spot: not caught
        w = world([(0.5, 0.5, 0.0)], [(0.5 + G + 0.001, 0.5)], gripper=gripper)
        w.act(cmd(grip=GRIP_PICK))
        w.act(cmd(grip=GRIP_PICK, w=0.5))
        assert w.robots.holding[0] == 0
        # the same puck driving forward: caught
        w.act(cmd(grip=GRIP_PICK, v=0.1))
        assert w.robots.holding[0] == 1, gripper


def test_no_scoop_without_a_pick_command_and_capacity_of_one():
    w = world([(0.5, 0.5, 0.0)], [(0.5 + G + 0.003, 0.5), (0.5 + G + 0.006, 0.5 + 0.001)])
    w.act(cmd(grip=GRIP_KEEP, v=0.01))        # 1 mm: reaches neither
    w.act(cmd(grip=GRIP_KEEP, v=0.03))        # passes over the first without a command
    assert w.robots.holding[0] == 0
    w.act(cmd(grip=GRIP_PICK, v=0.1))         # meets the second: takes it
    w.act(cmd(grip=GRIP_PICK, v=0.1))
    assert w.pucks.holder.tolist() == [-1, 0]


def test_a_covered_puck_is_passed_over():
    # puck 1 is put down overlapping puck 0 (level 1); robot 0 then drives through puck 0
    # but puck 1 lies beside its mouth: puck 0 is covered, nothing is taken
    b = (0.5 + G + 0.005, 0.5)
    robots = [(0.5, 0.5, 0.0), (b[0], 0.5 + 0.03 + G, -math.pi / 2)]
    w = world(robots, [b, (b[0], 0.5 + 0.025)])
    step = np.vstack([cmd(), cmd(grip=GRIP_PICK, v=0.1)])
    w.act(step)                                # robot 1 takes puck 1 (1 cm step)
    assert w.pucks.holder.tolist() == [-1, 1]
    w.act(np.vstack([cmd(), cmd(grip=GRIP_DROP)]))
    assert w.pucks.level.tolist() == [0, 1]
    w.act(np.vstack([cmd(grip=GRIP_PICK, v=0.1), cmd()]))
    assert w.robots.holding.tolist() == [0, 0]


def test_put_down_on_another_puck_stacks_it_and_only_the_top_can_be_taken():
    w = world([(0.5, 0.5, 0.0)], [(0.5 + G + 0.005, 0.5), (0.5 + G + 0.025, 0.5)])
    w.act(cmd(grip=GRIP_PICK, v=0.1))      # takes puck 0 (1 cm step)
    assert w.pucks.holder.tolist() == [0, -1]
    w.act(cmd(grip=GRIP_DROP))             # gripper 1.5 cm from puck 1: overlaps, level 1
    assert w.pucks.level.tolist() == [1, 0] and w.pucks.holder.tolist() == [-1, -1]
    w.act(cmd(v=-0.1))
    w.act(cmd(v=-0.1))
    for _ in range(4):                     # drive back in: the top puck is met first
        w.act(cmd(grip=GRIP_PICK, v=0.1))
    assert w.pucks.holder.tolist() == [0, -1]


def test_put_down_on_empty_floor_is_level_zero():
    w = world([(0.5, 0.5, 0.0)], [(0.5 + G + 0.005, 0.5)])
    w.act(cmd(grip=GRIP_PICK, v=0.1))
    for _ in range(10):
        w.act(cmd(v=0.1))
    w.act(cmd(grip=GRIP_DROP))
    assert w.pucks.level[0] == 0 and w.pucks.holder[0] == -1
    assert w.pucks.xy[0, 0] == pytest.approx(0.5 + 0.11 + G)


def test_a_put_down_through_a_wall_or_an_obstacle_is_refused():
    # facing the east wall, 1 cm of clearance: the gripper point is r - 1 cm from the wall
    x = 1.5 - R - 0.01
    w = world([(x - 0.05, 0.5, 0.0)], [(x - 0.05 + G + 0.005, 0.5)])
    w.act(cmd(grip=GRIP_PICK, v=0.1))
    for _ in range(4):
        w.act(cmd(v=0.1))
    assert w.robots.holding[0] == 1 and w.robots.xy[0, 0] == pytest.approx(x)
    w.act(cmd(grip=GRIP_DROP))             # the disc would reach 2 cm past the wall
    assert w.robots.holding[0] == 1 and w.pucks.holder[0] == 0
    assert w.scratch.events[4] == 1        # drops refused
    for _ in range(3):                     # 3 cm back: the disc fits, the drop goes
        w.act(cmd(v=-0.1))
    w.act(cmd(grip=GRIP_DROP))
    assert w.robots.holding[0] == 0 and w.pucks.xy[0, 0] <= 1.5 - r
    # a circular obstacle just beyond the gripper point
    obst = [{"kind": "circle", "x": 0.5 + G + r + 0.05, "y": 0.5, "radius": 0.0505}]
    w = world([(0.5, 0.5, 0.0)], [(0.5 + G - 0.005, 0.5)], obstacles=obst)
    w.act(cmd(v=-0.1))
    w.act(cmd(grip=GRIP_PICK, v=0.1))
    assert w.robots.holding[0] == 1
    w.act(cmd(grip=GRIP_DROP))
    assert w.robots.holding[0] == 1 and w.scratch.events[4] == 1


def test_beckers_mode_holds_two_and_releases_all_on_the_third():
    pucks = [(0.5 + G + 0.005, 0.5), (0.5 + G + 0.025, 0.5), (0.5 + G + 0.045, 0.5)]
    w = world([(0.5, 0.5, 0.0)], pucks, gripper={"mode": "beckers", "beckers_threshold": 3})
    w.act(cmd(v=0.1))                    # no command needed: the scoop collects
    assert w.robots.holding[0] == 1
    for _ in range(2):
        w.act(cmd(v=0.1))
    assert w.robots.holding[0] == 2      # the second puck entered
    for _ in range(2):
        w.act(cmd(v=0.1))
    # the third would enter: the two are left in the scoop where the gripper point was
    # as it came in (on the axis: on the third, not 0.5 cm on at the end of the step),
    # on top of each other and of the third, and the event is raised
    assert w.robots.holding[0] == 0 and w.robots.grip_event[0] == 1
    assert (w.pucks.holder == -1).all()
    assert np.allclose(w.pucks.xy[:2], pucks[2]) and np.allclose(w.pucks.xy[2], pucks[2])
    assert w.pucks.level.tolist() == [1, 2, 0]


def test_a_beckers_release_leaves_the_pucks_where_the_gripper_was_as_the_next_came_in():
    from scipy.optimize import brentq
    # threshold 2: one held, the second releases it; a curved 5 cm step, the second puck
    # 4 mm off the path of the gripper point
    x0, y0, th0, v, w_ = 0.5, 0.5, 0.0, 0.1, 0.6
    gx1, gy1, _ = gripper_at(x0, y0, th0, v, w_, 0.05)
    gx2, gy2, th2 = gripper_at(x0, y0, th0, v, w_, 0.35)
    second = (gx2 - 0.004 * math.sin(th2), gy2 + 0.004 * math.cos(th2))
    w = world([(x0, y0, th0)], [(gx1, gy1), second],
              gripper={"mode": "beckers", "beckers_threshold": 2}, time={"dt": 0.5})
    w.act(cmd(v=v, w=w_))
    assert w.scratch.events[3] == 1 and w.robots.holding[0] == 0

    def mouth_x(t):                       # robot-frame x of the second puck at time t
        x, y, th = gripper_at(x0, y0, th0, v, w_, t)
        cx, cy = x - G * math.cos(th), y - G * math.sin(th)
        return (second[0] - cx) * math.cos(th) + (second[1] - cy) * math.sin(th) - G

    t_in = brentq(mouth_x, 0.1, 0.5, xtol=1e-14)
    gx, gy, _ = gripper_at(x0, y0, th0, v, w_, t_in)
    assert w.pucks.xy[0] == pytest.approx([gx, gy], abs=1e-9)
    assert w.pucks.level.tolist() == [1, 0]   # 4 mm from the second: on top of it


def test_a_beckers_release_at_a_wall_goes_onto_the_entering_puck():
    # facing the east wall, the gripper point 1 cm inside it: a puck's disc there would
    # cross the wall, so the held pucks are left on the puck that came in
    x = 1.5 - G - 0.01 - 0.05
    pucks = [(x + G + 0.005, 0.5), (x + G + 0.025, 0.5), (x + G + 0.045, 0.5)]
    w = world([(x, 0.5, 0.0)], pucks, gripper={"mode": "beckers"})
    for _ in range(5):
        w.act(cmd(v=0.1))
    assert w.scratch.events[3] == 1 and w.robots.holding[0] == 0
    assert np.allclose(w.pucks.xy, pucks[2]) and w.pucks.level.tolist() == [1, 2, 0]
    assert (w.pucks.xy <= 1.5 - r).all()


def test_beckers_scoop_takes_several_pucks_in_one_long_step():
    pucks = [(0.5 + G + 0.005, 0.5), (0.5 + G + 0.04, 0.5 + 0.01)]
    w = world([(0.5, 0.5, 0.0)], pucks, gripper={"mode": "beckers"}, time={"dt": 0.5})
    w.act(cmd(v=0.1))                    # 5 cm: both enter, one after the other
    assert w.robots.holding[0] == 2 and w.scratch.events[0] == 2


def test_beckers_default_opening_is_the_robots_width():
    side = R - r - 1e-4                  # just inside the robot-wide mouth
    w = world([(0.5, 0.5, 0.0)], [(0.5 + G + 0.005, 0.5 + side)], gripper={"mode": "beckers"})
    w.act(cmd(v=0.1))
    assert w.robots.holding[0] == 1
    w = world([(0.5, 0.5, 0.0)], [(0.5 + G + 0.005, 0.5 + side)])
    w.act(cmd(grip=GRIP_PICK, v=0.1))
    assert w.robots.holding[0] == 0      # the canonical U is narrow


def test_scoop_width_is_validated_against_puck_and_robot():
    with pytest.raises(ScenarioError, match=r"gripper\.scoop_width.*0\.03 m.*0\.072 m"):
        build_scenario({"gripper": {"scoop_width": 0.02}})
    with pytest.raises(ScenarioError, match=r"gripper\.scoop_width"):
        build_scenario({"gripper": {"scoop_width": 0.08}})
    with pytest.raises(ScenarioError, match="not both"):
        build_scenario({"gripper": {"scoop_width": 0.05, "scoop_tolerance": 0.5}})
    # the older tolerance form maps onto the opening: a centre within t r of the axis
    from swarm.params import world_params
    wp = world_params(build_scenario({"gripper": {"scoop_tolerance": 1.0}}))
    assert wp.scoop_half == pytest.approx(r)
    assert world_params(build_scenario({})).scoop_half == pytest.approx(0.5 * r)


def test_in_beckers_mode_pushed_pucks_count_in_the_clusters_where_they_lie():
    import swarm
    from swarm.controller import PythonController

    class Straight(PythonController):
        name = "straight"

        def decide(self, obs, memory, params, seed, robot, step, out):
            out[:4] = (MODE_VELOCITY, 0.1, 0.0, GRIP_KEEP)

    # two pucks 7 cm apart (two clusters); the gripper reaches the first after one step
    # and pushes it into the second, which it collects too: one pile, both in the scoop
    first = 0.5 + G + 0.01
    data = {"robots": {"count": 1, "start_poses": [[0.5, 0.5, 0.0]]},
            "pucks": {"layout": "custom", "positions": [[first, 0.5], [first + 0.07, 0.5]]},
            "gripper": {"mode": "beckers"}, "time": {"limit_s": 10.0, "record_every_s": 1.0}}
    res = swarm.run(swarm.scenario.build_scenario(data), Straight(), seed=1)
    assert res.records.n_clusters[0] == 2
    assert not res.censored and res.records.n_held[-1] == 2   # ended while pushing
    assert res.records.n_clusters[-1] == 1 and res.foraging_time_s == 1.0


def _remove_and_settle(w, q):
    """Take puck q off the floor as a pick-up does, then let the pile settle."""
    from swarm.kernels.grid import puck_grid_remove
    from swarm.kernels.grip import settle

    g = w.pgrid
    x, y, level = w.pucks.xy[q, 0], w.pucks.xy[q, 1], w.pucks.level[q]
    puck_grid_remove(g.counts, g.items, g.slot, g.extra, g.shape, g.row_prefix, q)
    w.pucks.holder[q] = 0
    settle(x, y, level, w.wp, w.pucks, g, w.scratch.near, w.scratch.settle)


def test_pucks_above_a_removed_one_settle_cascading_upwards():
    # C (0) <- B (1) <- A (2) <- E (3): each overlaps only its neighbours (2.5 cm apart)
    x = [0.5, 0.525, 0.55, 0.575]
    w = world([(0.2, 0.2, 0.0)], [(x[2], 0.5), (x[1], 0.5), (x[0], 0.5), (x[3], 0.5)])
    w.pucks.level[:] = [2, 1, 0, 3]
    _remove_and_settle(w, 2)                  # C taken: B falls to the floor, A onto B...
    assert w.pucks.level.tolist() == [1, 0, 0, 2]


def test_a_puck_still_resting_on_another_does_not_fall():
    # B (1) overlaps C (0) and D (0); A (2) rests on B. Removing C leaves B on D.
    w = world([(0.2, 0.2, 0.0)], [(0.5, 0.5), (0.5, 0.52), (0.5, 0.54), (0.51, 0.5)])
    w.pucks.level[:] = [0, 1, 2, 0]          # C = 0, B = 1, A = 2, D = 3 (0)
    _remove_and_settle(w, 0)
    assert w.pucks.level.tolist() == [0, 1, 2, 0]
    _remove_and_settle(w, 3)                  # now D too: B and A come down one each
    assert w.pucks.level.tolist()[1:3] == [0, 1]


def test_settling_does_not_depend_on_grid_order():
    # P3 rests on P0 and P1, which also carries P2; P4 rests on P3. Taking P0: P1 falls
    # to 0, P2 onto P1 (1), and P3 now rests on P2 (1 + 1 = 2): it and P4 stay. A grid
    # whose cells overflow (capacity 1: queries also return the full cells' extra pucks,
    # in another order) gives the same
    pts = [(0.5, 0.5), (0.52, 0.5), (0.54, 0.5), (0.52, 0.52), (0.53, 0.535)]
    levels = [0, 1, 2, 2, 3]
    out = []
    for capacity in (1, 8):
        w = world([(0.2, 0.2, 0.0)], pts, engine={"puck_cell_capacity": capacity})
        w.pucks.level[:] = levels
        _remove_and_settle(w, 0)
        out.append(w.pucks.level.tolist())
    assert out[0] == out[1] == [0, 0, 1, 2, 3]
