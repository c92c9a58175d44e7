"""The concentration sense's centroids: each sector's bearing and distance agree with an
atan2 reference to the fixed-point resolution, and are bit-identical whichever method
(brute force, the grid's finite-range candidates, the grid method) counted the pucks."""

import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

import swarm
from swarm.controller import OBS_CONC, OBS_CONC_BEARING, OBS_CONC_DISTANCE
from swarm.kernels.fixed import FIX_UNIT, check_fixed_point_range
from swarm.run import World
from tests.naive import sector_centroids_atan2, sector_counts_atan2

BEAR = slice(OBS_CONC_BEARING, OBS_CONC_BEARING + 5)
DIST = slice(OBS_CONC_DISTANCE, OBS_CONC_DISTANCE + 5)
SENSE = np.r_[OBS_CONC:OBS_CONC + 5, BEAR, DIST]
EDGES_DEG = (-90.0, -54.0, -18.0, 18.0, 54.0, 90.0)
# a centroid off by at most one fixed-point unit per coordinate (truncation) moves by
# sqrt(2) units: its distance by as much, its bearing by that over the distance
POS_TOL = 2.0 * FIX_UNIT


#: The whole-arena methods: brute force over every puck, and the grid method.
WHOLE_ARENA = {"brute": ["engine.conc_grid_min_pucks=1000000000"],
               "grid": ["engine.conc_grid_min_pucks=0"]}


def random_world(n_robots, n_pucks, side, seed, overrides=()):
    s = swarm.scenario.build_scenario({
        "arena": {"width": side, "height": side}, "robots": {"count": n_robots},
        "pucks": {"layout": "random", "count": n_pucks}})
    return World(swarm.apply_overrides(s, list(overrides)), seed)


def assert_matches_reference(x, y, th, puck_xy, holder, obs_row):
    """One robot's centroids against the atan2 reference (pucks with holder >= 0 do not
    count)."""
    for (px, py), h in zip(puck_xy, holder, strict=True):
        if h < 0:   # clear of the sector edges, where two formulations may round apart
            b = math.degrees(math.atan2(py - y, px - x) - th)
            assume(min(abs((b - e + 180.0) % 360.0 - 180.0) for e in EDGES_DEG) > 1e-7)
    counts = sector_counts_atan2(x, y, th, puck_xy, holder)
    bearing, distance = sector_centroids_atan2(x, y, th, puck_xy, holder)
    for k in range(5):
        if counts[k] == 0:
            assert obs_row[OBS_CONC_BEARING + k] == 0.0 and obs_row[OBS_CONC_DISTANCE + k] == 0
            continue
        assert obs_row[OBS_CONC_DISTANCE + k] == pytest.approx(distance[k], abs=POS_TOL)
        assert obs_row[OBS_CONC_BEARING + k] == pytest.approx(
            bearing[k], abs=POS_TOL / distance[k] + 1e-12)


@settings(max_examples=20, deadline=None)
@given(st.integers(1, 6), st.integers(1, 400), st.floats(0.5, 4.0), st.integers(0, 10**6))
def test_whole_arena_centroids_match_atan2_and_agree_across_methods(n_robots, n_pucks, side,
                                                                      seed):
    n_pucks = min(n_pucks, int(side * side * 400))
    worlds = {m: random_world(n_robots, n_pucks, side, seed, o) for m, o in WHOLE_ARENA.items()}
    obs = {m: w.sense() for m, w in worlds.items()}
    assert np.array_equal(obs["brute"][:, SENSE], obs["grid"][:, SENSE])
    w = worlds["brute"]
    for i in range(n_robots):
        assert_matches_reference(*w.robots.xy[i], w.robots.theta[i], w.pucks.xy, w.pucks.holder,
                                 obs["brute"][i])


@settings(max_examples=20, deadline=None)
@given(st.integers(1, 6), st.integers(1, 300), st.floats(1.0, 4.0), st.integers(0, 10**6),
       st.floats(0.1, 1.0))
def test_finite_range_centroids_agree_between_candidates_and_brute_force(n_robots, n_pucks,
                                                                         side, seed, reach):
    n_pucks = min(n_pucks, int(side * side * 400))
    over = [f"sensors.concentration_range={reach!r}", "engine.conc_grid_min_pucks=0"]
    near = random_world(n_robots, n_pucks, side, seed, over)     # the grid's candidates
    brute = random_world(n_robots, n_pucks, side, seed, over)
    brute.pgrid.shape[2] = 1   # an overflowed grid: every puck is scanned, by brute force
    a = near.sense()
    b = brute.sense()
    assert np.array_equal(a[:, SENSE], b[:, SENSE])
    for i in range(n_robots):   # the reference: only the pucks within range count
        x, y = near.robots.xy[i]
        inside = np.hypot(near.pucks.xy[:, 0] - x, near.pucks.xy[:, 1] - y) <= reach
        assume(not np.any(np.abs(np.hypot(near.pucks.xy[:, 0] - x,
                                          near.pucks.xy[:, 1] - y) - reach) < 1e-9))
        holder = np.where(inside, near.pucks.holder, 0)   # "held": out of range, not counted
        assert_matches_reference(x, y, near.robots.theta[i], near.pucks.xy, holder, a[i])


def test_centroids_stay_exact_while_pucks_are_picked_and_dropped():
    s = swarm.apply_overrides(swarm.Scenario(), ["robots.count=6"])
    ref = swarm.run(swarm.apply_overrides(s, ["time.limit_s=120", "time.record_every_s=30",
                                              "engine.conc_grid_min_pucks=1000000"]),
                    "immune", seed=9)
    worlds = [World(swarm.apply_overrides(s, [o]), 9) for o in
              ("engine.conc_grid_min_pucks=1000000", "engine.conc_grid_min_pucks=0")]
    for w in worlds:   # the pucks as the run left them: some moved, some held
        w.pucks.xy[:] = ref.records.puck_xy[-1]
        w.pucks.holder[:] = ref.records.puck_holder[-1]
        w.robots.xy[:] = ref.records.robot_xy[-1]
        w.robots.theta[:] = ref.records.robot_theta[-1]
        w.robots.cs[:] = np.c_[np.cos(w.robots.theta), np.sin(w.robots.theta)]
        w.rebuild_puck_grid()
    assert ref.events["pickups"] > 0
    a, b = (w.sense() for w in worlds)
    assert np.array_equal(a[:, SENSE], b[:, SENSE])
    assert np.count_nonzero(a[:, DIST].max(axis=1) > 0.0) >= 4   # most robots see pucks


def test_an_empty_sector_reads_zero_and_a_single_puck_reads_its_own_bearing():
    # one puck 0.3 m away at 50 deg left of the heading (sector S2): bearing and distance
    x, y, th = 0.75, 0.75, 0.4
    a = th + math.radians(50.0)
    s = swarm.scenario.build_scenario({
        "robots": {"count": 1, "start_poses": [[x, y, th]]},
        "pucks": {"layout": "custom",
                  "positions": [[x + 0.3 * math.cos(a), y + 0.3 * math.sin(a)]]}})
    obs = World(s, 1).sense()[0]
    assert obs[OBS_CONC:OBS_CONC + 5].tolist() == [0, 1, 0, 0, 0]
    assert obs[OBS_CONC_BEARING + 1] == pytest.approx(math.radians(50.0), abs=1e-5)
    assert obs[OBS_CONC_DISTANCE + 1] == pytest.approx(0.3, abs=POS_TOL)
    assert [obs[OBS_CONC_BEARING + k] for k in (0, 2, 3, 4)] == [0, 0, 0, 0]
    assert [obs[OBS_CONC_DISTANCE + k] for k in (0, 2, 3, 4)] == [0, 0, 0, 0]


def test_too_many_pucks_for_exact_sums_are_refused_naming_the_limit():
    check_fixed_point_range(10**6, 1000.0, 1000.0)
    with pytest.raises(ValueError, match="too many for the concentration detectors"):
        check_fixed_point_range(10**13, 1000.0, 10.0)
