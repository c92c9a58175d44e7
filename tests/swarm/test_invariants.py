"""Invariants that hold at every record of many random runs.

At every record: pucks are conserved and each held by at most one robot within
capacity; every floor puck's disc lies wholly inside the walls and outside every
static obstacle; every stacked floor puck rests on an overlapping floor puck one
level below; no robot overlaps a wall, an obstacle or another robot; the cluster
sizes sum to the pucks on the floor (and to every puck in Beckers mode, where
the scoop pushes its pucks along the floor).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import swarm
from swarm.controller import GRIP_PICK, MODE_VELOCITY, PythonController
from swarm.kernels.collide import obstacle_clearance
from swarm.kernels.rng import uniform

EPS = 1e-9
BUILT_IN = ("random_walk", "concentration", "immune", "immune_amygdala",
            "immune_amygdala_advisor")
N_RANDOM_RUNS = 1000


def check_records(res: swarm.RunResult) -> None:
    """Assert every invariant at every record of a run."""
    s = res.scenario
    rec = res.records
    R, r = s.robots.radius, s.pucks.radius
    W, H = s.arena.width, s.arena.height
    beckers = s.gripper.mode == "beckers"
    cap = s.gripper.beckers_threshold - 1 if beckers else 1
    obst = swarm.state.make_obstacles(s)
    n_pucks = rec.puck_xy.shape[1]
    for k in range(len(rec)):
        xy = rec.robot_xy[k]
        # robots inside the arena, off the obstacles and off one another
        assert (xy >= R - EPS).all() and (xy[:, 0] <= W - R + EPS).all() \
            and (xy[:, 1] <= H - R + EPS).all()
        if len(xy) > 1:
            d = np.hypot(*(xy[:, None, :] - xy[None, :, :]).transpose(2, 0, 1))
            np.fill_diagonal(d, np.inf)
            assert d.min() >= 2 * R - EPS
        for x, y in xy:
            assert obstacle_clearance(x, y, obst.circles, obst.rects) >= R - EPS
        # pucks conserved; each held by one robot, within capacity; both sides agree
        assert rec.puck_xy[k].shape == (n_pucks, 2)
        holders = rec.puck_holder[k]
        counts = np.bincount(holders[holders >= 0], minlength=s.robots.count)
        assert counts.tolist() == rec.robot_holding[k].tolist()
        assert counts.max(initial=0) <= cap
        assert rec.n_held[k] == (holders >= 0).sum()
        # floor pucks wholly inside the walls and outside the obstacles
        floor = holders < 0
        fxy = rec.puck_xy[k][floor]
        assert (fxy >= r - EPS).all() and (fxy[:, 0] <= W - r + EPS).all() \
            and (fxy[:, 1] <= H - r + EPS).all(), (k, fxy)
        for x, y in fxy:
            assert obstacle_clearance(x, y, obst.circles, obst.rects) >= r - EPS
        # every stacked floor puck rests on an overlapping floor puck one level below
        lv = rec.puck_level[k][floor]
        if lv.size:
            dd = np.hypot(*(fxy[:, None, :] - fxy[None, :, :]).transpose(2, 0, 1))
            below = (dd < 2 * r) & (lv[None, :] == lv[:, None] - 1)
            assert ((lv == 0) | below.any(axis=1)).all(), (k, lv)
        # cluster sizes sum to the floor pucks (every puck in Beckers mode)
        lab = rec.puck_cluster[k]
        in_clusters = np.ones(n_pucks, bool) if beckers else floor
        assert ((lab >= 0) == in_clusters).all()
        sizes = np.bincount(lab[lab >= 0], minlength=int(rec.n_clusters[k]))
        assert len(sizes) == rec.n_clusters[k] and sizes.sum() == in_clusters.sum()
        assert rec.largest[k] == sizes.max(initial=0)


def random_scenario(index: int) -> swarm.Scenario | None:
    """A random small world (None when it cannot be built): arena 0.35-3 m, 1-20 robots,
    0-3 obstacles, 0-80 random pucks, either gripper mode, a random scoop width and dt,
    8-25 s long."""
    def u(draw: int, lo: float, hi: float) -> float:
        return lo + (hi - lo) * uniform(20261216, 0, index, 0, draw)

    large = index % 2 == 1
    w = u(0, 1.5, 3.0) if large else u(0, 0.35, 1.0)
    h = w * u(1, 0.7, 1.3)
    n = 1 + int(u(2, 0, 20))
    beckers = u(3, 0, 1) < 0.3
    R, r = 0.036, 0.015
    obstacles = []
    for j in range(int(u(4, 0, 4))):
        cx, cy = u(10 + 6 * j, 0.1, w - 0.1), u(11 + 6 * j, 0.1, h - 0.1)
        size = u(12 + 6 * j, 0.02, 0.15) * min(w, h)
        if u(13 + 6 * j, 0, 1) < 0.5:
            obstacles.append({"kind": "circle", "x": cx, "y": cy, "radius": size})
        else:
            obstacles.append({"kind": "rect", "x": cx, "y": cy, "width": size,
                              "height": size * u(14 + 6 * j, 0.2, 2.0),
                              "angle_deg": u(15 + 6 * j, 0, 180)})
    data = {
        "arena": {"width": w, "height": h},
        "robots": {"count": n, "placement_tries": 200},
        "pucks": {"layout": "random", "count": int(u(5, 0, 81)), "placement_tries": 200},
        "obstacles": obstacles,
        "gripper": {"mode": "beckers" if beckers else "tsankova",
                    "beckers_threshold": 2 + int(u(6, 0, 3)),
                    "scoop_width": u(7, 2 * r, 2 * R)},
        "time": {"dt": (0.05, 0.1, 0.2)[int(u(8, 0, 3))], "limit_s": u(9, 8.0, 25.0),
                 "record_every_s": 1.0},
    }
    try:
        scen = swarm.scenario.build_scenario(data)
        swarm.World(scen, index)   # placement may not fit
    except swarm.ScenarioError:
        return None
    return scen


def test_invariants_hold_at_every_record_of_a_thousand_random_runs():
    done = 0
    index = 0
    events = {"pickups": 0, "drops": 0, "clipped_moves": 0, "releases": 0,
              "drops_refused": 0}
    modes = set()
    while done < N_RANDOM_RUNS:
        scen = random_scenario(index)      # placed with seed = index
        ctrl = BUILT_IN[index % len(BUILT_IN)]
        seed = index
        index += 1
        if scen is None:
            continue
        res = swarm.run(scen, ctrl, seed=seed)
        check_records(res)
        for key in events:
            events[key] += res.events[key]
        modes.add((scen.gripper.mode, bool(scen.obstacles)))
        done += 1
    # the runs exercised what the invariants are about
    assert all(v > 0 for v in events.values()), events
    assert modes == {("tsankova", False), ("tsankova", True), ("beckers", False),
                     ("beckers", True)}


class Straight(PythonController):
    """Drives straight at full speed, scooping (never turns: its moves get clipped)."""

    name = "straight"

    def decide(self, obs, memory, params, seed, robot, step, out):  # noqa: ANN001
        out[:4] = (MODE_VELOCITY, 0.1, 0.0, GRIP_PICK)


@pytest.mark.parametrize("mode", ["tsankova", "beckers"])
def test_crowded_straight_drivers_clip_and_scoop_and_keep_the_invariants(mode):
    clipped = pickups = 0
    for seed in range(4):
        scen = swarm.scenario.build_scenario({
            "arena": {"width": 0.6, "height": 0.5},
            "robots": {"count": 12},
            "pucks": {"layout": "random", "count": 60},
            "obstacles": [{"kind": "circle", "x": 0.3, "y": 0.25, "radius": 0.05}],
            "gripper": {"mode": mode},
            "time": {"limit_s": 30.0, "record_every_s": 0.5}})
        res = swarm.run(scen, Straight(), seed=seed)
        check_records(res)
        clipped += res.events["clipped_moves"]
        pickups += res.events["pickups"]
    assert clipped > 0 and pickups > 0


def scenarios():
    yield swarm.Scenario()
    yield swarm.apply_overrides(swarm.Scenario(), ["robots.count=6", "pucks.layout='random'",
                                                   "pucks.count=80"])
    yield swarm.apply_overrides(swarm.Scenario(), ["robots.count=4", "gripper.mode='beckers'"])
    yield swarm.load_scenario("beckers1994")
    yield swarm.scenario.build_scenario({
        "robots": {"count": 3},
        "obstacles": [{"kind": "circle", "x": 0.4, "y": 0.4, "radius": 0.1},
                      {"kind": "rect", "x": 1.1, "y": 1.0, "width": 0.3, "height": 0.05,
                       "angle_deg": 30.0}],
        "pucks": {"layout": "random", "count": 40},
    })


@pytest.mark.parametrize("scenario", list(scenarios()), ids=lambda s: f"{s.robots.count}r")
@pytest.mark.parametrize("seed", range(3))
def test_longer_runs_keep_the_world_consistent(scenario, seed):
    s = swarm.apply_overrides(scenario, ["time.limit_s=300", "time.record_every_s=0.5"])
    res = swarm.run(s, "random_walk", seed=seed)
    check_records(res)
    assert res.events["pickups"] > 0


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
        s = swarm.load_scenario(name, ["time.limit_s=300"])
        for ctrl in ("immune", "random_walk"):
            res = swarm.run(s, ctrl, seed=1001)
            assert res.min_clearance[0] >= -EPS, (name, ctrl, res.min_clearance)
            assert math.isfinite(res.min_clearance[0])
