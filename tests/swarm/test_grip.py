import numpy as np

from controllers.api import (
    CMD_SIZE,
    GRIP_DROP,
    GRIP_KEEP,
    GRIP_PICK,
    MODE_VELOCITY,
)
from tests.swarm.worlds import world

R, r = 0.036, 0.015
G = R + r  # gripper point ahead of the centre


def cmd(n=1, grip=GRIP_KEEP, v=0.0, w=0.0):
    c = np.zeros((n, CMD_SIZE))
    c[:, 0] = MODE_VELOCITY
    c[:, 1] = v
    c[:, 2] = w
    c[:, 3] = grip
    return c


def test_a_puck_that_fits_the_gripper_is_scooped():
    w = world([(0.5, 0.5, 0.0)], [(0.5 + G + 0.4 * r, 0.5)])
    w.act(cmd(grip=GRIP_PICK))
    assert w.robots.holding[0] == 1 and w.pucks.holder[0] == 0
    # the held puck rides at the gripper point
    assert np.allclose(w.pucks.xy[0], [0.5 + G, 0.5])


def test_a_puck_only_partly_inside_is_passed_over_not_scooped_or_pushed():
    start = (0.5 + G + 0.6 * r, 0.5)
    w = world([(0.5, 0.5, 0.0)], [start])
    w.act(cmd(grip=GRIP_PICK))
    assert w.robots.holding[0] == 0 and w.pucks.holder[0] == -1
    # drive over it for a while: it never moves and is never scooped from the side
    for _ in range(30):
        w.act(cmd(grip=GRIP_KEEP, v=0.1))
    assert np.array_equal(w.pucks.xy[0], start)


def test_no_scoop_without_a_pick_command_and_capacity_of_one():
    w = world([(0.5, 0.5, 0.0)], [(0.5 + G, 0.5), (0.5 + G + 0.1 * r, 0.5)])
    w.act(cmd(grip=GRIP_KEEP))
    assert w.robots.holding[0] == 0
    w.act(cmd(grip=GRIP_PICK))
    w.act(cmd(grip=GRIP_PICK))
    assert w.robots.holding[0] == 1 and (w.pucks.holder == 0).sum() == 1


def test_put_down_on_another_puck_stacks_it():
    w = world([(0.5, 0.5, 0.0)], [(0.5 + G, 0.5), (0.5 + G + 0.5 * r, 0.5)])
    w.act(cmd(grip=GRIP_PICK))      # takes the nearer, puck 0
    assert w.pucks.holder.tolist() == [0, -1]
    w.act(cmd(grip=GRIP_DROP))      # put down overlapping puck 1 -> one level up
    assert w.pucks.holder.tolist() == [-1, -1]
    assert w.pucks.level.tolist() == [1, 0]
    # the top of the stack is what the next scoop takes
    w.act(cmd(grip=GRIP_PICK))
    assert w.pucks.holder.tolist() == [0, -1]


def test_put_down_on_empty_floor_is_level_zero():
    w = world([(0.5, 0.5, 0.0)], [(0.5 + G, 0.5)])
    w.act(cmd(grip=GRIP_PICK))
    w.act(cmd(v=0.1))
    for _ in range(9):
        w.act(cmd(v=0.1))
    w.act(cmd(grip=GRIP_DROP))
    assert w.pucks.level[0] == 0 and w.pucks.holder[0] == -1
    assert w.pucks.xy[0, 0] > 0.5 + G + 0.09


def test_beckers_mode_holds_two_and_releases_all_at_the_third():
    pucks = [(0.5 + G, 0.5), (0.5 + G + 0.02, 0.5), (0.5 + G + 0.04, 0.5)]
    w = world([(0.5, 0.5, 0.0)], pucks, gripper={"mode": "beckers", "beckers_threshold": 3})
    w.act(cmd())                          # no command needed: the scoop collects
    assert w.robots.holding[0] == 1
    for _ in range(2):
        w.act(cmd(v=0.1))
    assert w.robots.holding[0] == 2       # second puck entered
    for _ in range(2):
        w.act(cmd(v=0.1))
    # the third would enter: all are left in a pile and the event is raised
    assert w.robots.holding[0] == 0 and w.robots.grip_event[0] == 1
    assert (w.pucks.holder == -1).all()
    assert sorted(w.pucks.level.tolist()) == [0, 1, 2]


def test_in_beckers_mode_pushed_pucks_count_in_the_clusters_where_they_lie():
    import swarm
    from controllers.api import PythonController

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
