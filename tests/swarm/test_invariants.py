"""Invariants that hold at every step of many random runs."""

import numpy as np
import pytest

import swarm

EPS = 1e-9


def scenarios():
    yield swarm.Scenario()
    yield swarm.apply_overrides(swarm.Scenario(), ["robots.count=6", "pucks.layout='random'",
                                                   "pucks.count=80"])
    yield swarm.apply_overrides(swarm.Scenario(), ["robots.count=4", "gripper.mode='beckers'"])
    yield swarm.scenario.build_scenario({
        "robots": {"count": 3},
        "obstacles": [{"kind": "circle", "x": 0.4, "y": 0.4, "radius": 0.1},
                      {"kind": "rect", "x": 1.1, "y": 1.0, "width": 0.3, "height": 0.05,
                       "angle_deg": 30.0}],
        "pucks": {"layout": "random", "count": 40},
    })


@pytest.mark.parametrize("scenario", list(scenarios()), ids=lambda s: f"{s.robots.count}r")
@pytest.mark.parametrize("seed", range(6))
def test_every_step_keeps_the_world_consistent(scenario, seed):
    s = swarm.apply_overrides(scenario, ["time.limit_s=120", "time.record_every_s=0.1"])
    res = swarm.run(s, "random_walk", seed=seed)
    rec = res.records
    R = s.robots.radius
    W, H = s.arena.width, s.arena.height
    cap = s.gripper.beckers_threshold - 1 if s.gripper.mode == "beckers" else 1
    obst = swarm.state.make_obstacles(s)
    from swarm.kernels.collide import obstacle_clearance
    n_pucks = rec.puck_xy.shape[1]
    for k in range(len(rec)):
        xy = rec.robot_xy[k]
        # inside the arena, off the walls
        assert (xy >= R - EPS).all() and (xy[:, 0] <= W - R + EPS).all() \
            and (xy[:, 1] <= H - R + EPS).all()
        # no robot-robot overlap
        d = np.hypot(*(xy[:, None, :] - xy[None, :, :]).transpose(2, 0, 1))
        np.fill_diagonal(d, np.inf)
        assert d.min() >= 2 * R - EPS
        # no robot inside a static obstacle
        for x, y in xy:
            assert obstacle_clearance(x, y, obst.circles, obst.rects) >= R - EPS
        # pucks conserved and inside the arena; each held by one robot, within capacity
        assert rec.puck_xy[k].shape == (n_pucks, 2)
        holders = rec.puck_holder[k]
        counts = np.bincount(holders[holders >= 0], minlength=s.robots.count)
        assert counts.tolist() == rec.robot_holding[k].tolist()  # both sides agree
        assert counts.max(initial=0) <= cap
        assert rec.n_held[k] == (holders >= 0).sum()
        # a lifted puck is in no cluster, every floor puck in exactly one (Beckers'
        # scoop pushes its pucks along the floor: they are in clusters too)
        if s.gripper.mode == "beckers":
            assert (rec.puck_cluster[k] >= 0).all()
        else:
            assert ((holders >= 0) == (rec.puck_cluster[k] < 0)).all()
        floor = rec.puck_xy[k][holders < 0]
        assert (floor >= 0).all() and (floor[:, 0] <= W).all() and (floor[:, 1] <= H).all()


def test_state_arrays_never_alias_one_another():
    # with one robot a (1, 2) slice is contiguous: a view would let the tracker's
    # reference point drag the robot through walls
    for n in (1, 2):
        s = swarm.apply_overrides(swarm.Scenario(), [f"robots.count={n}"])
        w = swarm.World(s, 1)
        arrays = list(w.robots) + list(w.pucks)
        for a in range(len(arrays)):
            for b in range(a + 1, len(arrays)):
                assert not np.shares_memory(arrays[a], arrays[b]), (n, a, b)


def test_one_robot_never_enters_a_wall_in_the_navigation_worlds():
    for name in ("nav_wall_gap", "nav_u_trap", "nav_scattered"):
        s = swarm.load_scenario(f"swarm/scenarios/{name}.toml", ["time.limit_s=300"])
        for ctrl in ("immune", "random_walk"):
            res = swarm.run(s, ctrl, seed=1001)
            assert res.min_clearance[0] >= -EPS, (name, ctrl, res.min_clearance)
