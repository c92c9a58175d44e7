"""Random placement through cell lists (swarm.kernels.place) places exactly what testing
every earlier disc does."""

import math
import time

import numpy as np
import pytest

import swarm
from swarm.kernels import rng
from swarm.kernels.collide import disc_free, obstacle_clearance
from swarm.kernels.place import disc_cells, first_overlap, place_discs
from swarm.scenario import ScenarioError
from swarm.state import _random_pucks, _start_poses, make_obstacles


def reference_poses(n, R, width, height, circles, rects, tries, seed):
    """The rule as first written: each try against every robot placed before it. The
    poses, and the robot that found no place in ``tries`` tries (-1 if none)."""
    poses = np.zeros((n, 3))
    cand = np.arange(n, dtype=np.int64)
    draw = 0
    for i in range(n):
        for _ in range(tries):
            x = rng.uniform_range(seed, rng.STREAM_START_POSE, i, 0, draw, R, width - R)
            y = rng.uniform_range(seed, rng.STREAM_START_POSE, i, 0, draw + 1, R, height - R)
            th = rng.uniform_range(seed, rng.STREAM_START_POSE, i, 0, draw + 2, -math.pi, math.pi)
            draw += 3
            poses[i] = x, y, th
            if disc_free(i, x, y, R, width, height, circles, rects, poses[:, :2].copy(), cand,
                         i):
                break
        else:
            return poses, i
    return poses, -1


def reference_pucks(s, obst, seed):
    r, w, h = s.pucks.radius, s.arena.width, s.arena.height
    pts = np.zeros((s.pucks.count, 2))
    draw = 0
    for k in range(s.pucks.count):
        for _ in range(s.pucks.placement_tries):
            x = rng.uniform_range(seed, rng.STREAM_PUCK_LAYOUT, k, 0, draw, r, w - r)
            y = rng.uniform_range(seed, rng.STREAM_PUCK_LAYOUT, k, 0, draw + 1, r, h - r)
            draw += 2
            if k and np.min(np.hypot(pts[:k, 0] - x, pts[:k, 1] - y)) < 2 * r:
                continue
            if obstacle_clearance(x, y, obst.circles, obst.rects) >= r:
                pts[k] = x, y
                break
        else:
            return None
    return pts


# crowded (many rejected tries), with obstacles, and a robot radius that is no
# divisor of the arena (cells cut by the far walls)
SCENARIOS = {
    "crowded": ["robots.count=120", "pucks.layout='random'", "pucks.count=900"],
    "obstacles": ["robots.count=40", "pucks.layout='random'", "pucks.count=300",
                  "obstacles=[{kind='circle', x=0.75, y=0.75, radius=0.3}, "
                  "{kind='rect', x=0.3, y=1.2, width=0.4, height=0.1, angle_deg=30.0}]"],
    "odd radius": ["robots.count=60", "robots.radius=0.0413", "pucks.layout='random'",
                   "pucks.count=500", "pucks.radius=0.0171"],
}


@pytest.mark.parametrize("name", SCENARIOS)
@pytest.mark.parametrize("seed", [1, 7, 123])
def test_placement_equals_the_test_against_every_earlier_disc(name, seed):
    s = swarm.apply_overrides(swarm.Scenario(), SCENARIOS[name])
    w = swarm.World(s, seed)
    obst = make_obstacles(s)
    want, failed = reference_poses(s.robots.count, w.wp.robot_radius, w.wp.width, w.wp.height,
                                   obst.circles, obst.rects, s.robots.placement_tries, seed)
    assert failed == -1
    assert np.array_equal(_start_poses(s, w.wp, obst, seed), want)
    pucks = reference_pucks(s, obst, seed)
    assert pucks is not None
    assert np.array_equal(_random_pucks(s, obst, seed), pucks)
    # the crowded layouts do reject tries: cells must find the near discs
    d = np.hypot(*(want[:, None, :2] - want[None, :, :2]).transpose(2, 0, 1))
    np.fill_diagonal(d, 1.0)
    assert d.min() >= 2 * s.robots.radius - 1e-9


def test_given_start_poses_overlapping_a_far_earlier_robot_are_refused():
    # robot 5 overlaps robot 0 (not its predecessor): found through the cells
    poses = [[0.2, 0.2, 0.0]] + [[0.3 + 0.2 * k, 1.0, 0.0] for k in range(4)] + \
        [[0.25, 0.2, 0.0]]
    s = swarm.apply_overrides(swarm.Scenario(), ["robots.count=6",
                                                 f"robots.start_poses={poses}"])
    with pytest.raises(ScenarioError, match=r"robots\.start_poses\[5\]: robot 5"):
        swarm.World(s, 1)


def test_large_random_placements_are_not_refused_and_cost_linear_time():
    # 20,000 random robots and pucks: about 2e8 pairs each if every earlier disc were
    # tested; the cells make it O(n) (a loose bound, against 1,000 in the same run)
    def build(n):
        side = 1.5 * math.sqrt(n / 2)       # the canonical density of robots
        s = swarm.apply_overrides(swarm.Scenario(), [
            f"arena.width={side}", f"arena.height={side}", f"robots.count={n}",
            "pucks.layout='random'", f"pucks.count={n}", "time.limit_s=1"])
        t0 = time.process_time()
        w = swarm.World(s, 1)
        return time.process_time() - t0, w
    small, _ = build(1000)
    large, w = build(20_000)
    assert w.robots.xy.shape == (20_000, 2) and w.pucks.xy.shape == (20_000, 2)
    assert large < 60 * max(small, 0.05)


def test_a_crowded_cell_table_keeps_every_disc_and_finds_every_overlap():
    # the smallest table (16 slots for 8 discs) over 60 seeds: probes go past taken
    # slots and wrap around the table's end, a cell can hold two discs (a chain); each
    # placement must be the brute-force one, and each disc must be found again in its cell
    R, side, n, tries = 0.05, 0.5, 8, 200
    none = np.zeros((0, 3))
    rects = np.zeros((0, 5))
    for seed in range(60):
        cells = disc_cells(n)
        assert cells.keys.shape == (16,)
        got = np.zeros((n, 3))
        failed = place_discs(seed, rng.STREAM_START_POSE, True, R, side, side, none, rects,
                             tries, got, cells)
        want, want_failed = reference_poses(n, R, side, side, none, rects, tries, seed)
        assert failed == want_failed
        placed = n if failed < 0 else failed
        assert np.array_equal(got[:placed], want[:placed])
        # every placed disc overlaps itself: first_overlap on a copy of the placed poses
        # plus one more at a placed disc's centre names that last one
        for j in range(placed):
            probe = np.vstack([got[:placed], got[j]])
            assert first_overlap(probe, R, side, side, none, rects, disc_cells(placed + 1)) \
                == placed
