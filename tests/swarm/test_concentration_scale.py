"""The grid concentration method gives exactly the brute-force counts."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import swarm
from swarm.controller import OBS_CONC, OBS_CONC_BEARING, OBS_CONC_DISTANCE
from swarm.kernels.conc import _bands_contiguous
from swarm.kernels.sense import sector_boundaries
from swarm.run import SECTOR_CENTRES, World


def detectors(obs):
    """The counts, centroid bearings and centroid distances of every robot's sectors."""
    return np.concatenate([obs[:, k:k + 5] for k in (OBS_CONC, OBS_CONC_BEARING,
                                                      OBS_CONC_DISTANCE)], axis=1)


def worlds_pair(n_robots, n_pucks, side, seed, capacity=16):
    base = swarm.scenario.build_scenario({
        "arena": {"width": side, "height": side},
        "robots": {"count": n_robots},
        "pucks": {"layout": "random", "count": n_pucks},
        "engine": {"puck_cell_capacity": capacity},
    })
    brute = World(swarm.apply_overrides(base, ["engine.conc_grid_min_pucks=1000000000"]), seed)
    grid = World(swarm.apply_overrides(base, ["engine.conc_grid_min_pucks=0"]), seed)
    return brute, grid


@settings(max_examples=25, deadline=None)
@given(st.integers(1, 12), st.integers(1, 600), st.floats(0.5, 6.0), st.integers(0, 10**6))
def test_grid_counts_equal_brute_force_on_random_layouts(n_robots, n_pucks, side, seed):
    n_pucks = min(n_pucks, int(side * side * 400))  # what fits without overlap
    brute, grid = worlds_pair(n_robots, n_pucks, side, seed)
    assert np.array_equal(detectors(brute.sense()), detectors(grid.sense()))


def edge_line_world(theta, x=1.0, y=1.0):
    """A robot at (x, y) heading theta among pucks placed exactly on its sector edge lines,
    a hair to either side of them (where rounding decides) and on grid cell borders."""
    pts = []
    for edge in (-90.0, -54.0, -18.0, 18.0, 54.0, 90.0):
        a = theta + math.radians(edge)
        for dist in (0.1, 0.25, 0.5, 0.75):
            for off in (0.0, 1e-15, -1e-15, 1e-12, -1e-12):
                px = x + dist * math.cos(a) - off * math.sin(a)
                py = y + dist * math.sin(a) + off * math.cos(a)
                if 0.02 < px < 1.98 and 0.02 < py < 1.98:
                    pts.append([px, py])
    pts += [[0.5, 0.5], [1.5, 1.5], [1.0, 1.5], [1.5, 1.0], [0.25, 1.0]]
    data = {"arena": {"width": 2.0, "height": 2.0},
            "robots": {"count": 1, "start_poses": [[x, y, theta]]},
            "pucks": {"layout": "custom", "positions": pts, "allow_overlap": True}}
    return swarm.scenario.build_scenario(data)


@pytest.mark.parametrize("theta", [0.0, math.pi / 2, -math.pi / 2, math.pi, math.pi / 4,
                                   math.radians(18.0), math.radians(-54.0),
                                   math.pi - math.radians(18.0), math.radians(72.0)])
def test_edge_aligned_headings_and_pucks_on_edge_lines(theta):
    # headings that lay an edge flat (on a row of cells), or upright
    s = edge_line_world(theta)
    a = World(swarm.apply_overrides(s, ["engine.conc_grid_min_pucks=1000000"]), 1).sense()
    b = World(swarm.apply_overrides(s, ["engine.conc_grid_min_pucks=0"]), 1).sense()
    assert np.array_equal(detectors(a), detectors(b))


@settings(max_examples=40, deadline=None)
@given(st.floats(-math.pi, math.pi), st.floats(0.3, 1.7), st.floats(0.3, 1.7))
def test_any_heading_and_place_with_pucks_on_edge_lines(theta, x, y):
    s = edge_line_world(theta, x, y)
    a = World(swarm.apply_overrides(s, ["engine.conc_grid_min_pucks=1000000"]), 1).sense()
    b = World(swarm.apply_overrides(s, ["engine.conc_grid_min_pucks=0"]), 1).sense()
    assert np.array_equal(detectors(a), detectors(b))


@given(st.floats(-math.pi, math.pi))
def test_the_edge_by_edge_method_reads_every_heading(theta):
    # the tiled sectors' up- and down-pointing edges are runs of consecutive edges, so
    # the edge-by-edge method (not its row-by-row fallback) is what the tests above check
    edges, lookup = sector_boundaries(SECTOR_CENTRES, math.radians(18.0))
    assert _bands_contiguous(edges, math.cos(theta), math.sin(theta))
    for c, s in ((0.0, 1.0), (0.0, -1.0), (1.0, 0.0), (-1.0, 0.0)):
        assert _bands_contiguous(edges, c, s)


def test_edges_that_do_not_split_into_two_runs_are_refused():
    edges, _ = sector_boundaries(SECTOR_CENTRES, math.radians(18.0))
    odd = edges.copy()
    odd[1] = -odd[1]       # an inner edge reversed: at heading 0 edges 1, 3, 4, 5 point up
    assert not _bands_contiguous(odd, 1.0, 0.0)


@pytest.mark.parametrize("name", ["concentration", "immune_amygdala_advisor"])
def test_grid_counts_stay_exact_while_pucks_are_picked_and_dropped(name):
    # controllers that steer by the detectors: a wrong count would change their paths
    s = swarm.apply_overrides(swarm.Scenario(), ["robots.count=6", "time.limit_s=300",
                                                 "time.record_every_s=30"])
    brute = swarm.run(swarm.apply_overrides(s, ["engine.conc_grid_min_pucks=1000000"]),
                      name, seed=9)
    grid = swarm.run(swarm.apply_overrides(s, ["engine.conc_grid_min_pucks=0"]), name, seed=9)
    assert brute.events["pickups"] > 10 and brute.events["drops"] > 10
    assert np.array_equal(brute.records.puck_xy, grid.records.puck_xy)
    assert np.array_equal(brute.records.robot_xy, grid.records.robot_xy)


def test_an_overflowing_grid_falls_back_to_the_exact_scan():
    brute, grid = worlds_pair(5, 300, 1.0, 3)
    grid.pgrid.shape[2] = 1  # as after an insert into a full cell, before the rebuild
    assert np.array_equal(brute.sense()[:, OBS_CONC:OBS_CONC + 5],
                          grid.sense()[:, OBS_CONC:OBS_CONC + 5])


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 10**6), st.floats(-math.pi, math.pi), st.integers(0, 3),
       st.sampled_from([36.0, 30.0, 12.0]))
def test_robots_on_cell_borders_and_sectors_with_gaps(seed, theta, where, width_deg):
    # robots exactly on grid lines (the row bands' borders, a cell corner), pucks on the
    # robot's own row and on cell borders; sectors narrower than 36 deg leave gaps
    rng = np.random.default_rng(seed)
    side = 1.5
    base = swarm.scenario.build_scenario({
        "arena": {"width": side, "height": side},
        "robots": {"count": 1},
        "pucks": {"layout": "random", "count": 300},
        "sensors": {"sector_width_deg": width_deg},
    })
    brute = World(swarm.apply_overrides(base, ["engine.conc_grid_min_pucks=1000000000"]), seed)
    grid = World(swarm.apply_overrides(base, ["engine.conc_grid_min_pucks=0"]), seed)
    h = grid.pgrid.cell[0]
    k = int(rng.integers(3, int(side / h) - 3))
    x, y = [(k * h, 0.7), (0.7, k * h), (k * h, k * h), (0.7 + h / 3, k * h + 1e-9)][where]
    for w in (brute, grid):
        w.robots.xy[0] = (x, y)
        w.robots.theta[0] = theta
        w.robots.cs[0] = (math.cos(theta), math.sin(theta))
    a = brute.sense()[:, OBS_CONC:OBS_CONC + 5]
    b = grid.sense()[:, OBS_CONC:OBS_CONC + 5]
    assert a.sum() > 0
    assert np.array_equal(a, b)
