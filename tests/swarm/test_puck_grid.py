"""The puck grid: full cells spill into the extra list, and every query stays exact."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from swarm.kernels.grid import (
    cell_range,
    make_puck_grid,
    puck_grid_build,
    puck_grid_insert,
    puck_grid_remove,
    pucks_around,
)

SIDE = 1.0
CELL = 0.1   # a 10 x 10 grid (the minimum cell count is capped by the puck count)


def grid(n_pucks: int, capacity: int):
    return make_puck_grid(SIDE, SIDE, CELL, n_pucks, capacity)


def around(g, x, y, reach):
    out = np.zeros(max(g.slot.shape[0], 1), np.int32)
    n = pucks_around(x, y, reach, g, out)
    return out[:n].tolist()


def test_a_full_cell_puts_the_puck_among_the_extras_and_queries_still_find_it():
    g = grid(3, capacity=1)
    assert puck_grid_insert(g.counts, g.items, g.slot, g.extra, g.shape, g.cell, g.row_prefix,
                            0, 0.55, 0.55)
    assert not puck_grid_insert(g.counts, g.items, g.slot, g.extra, g.shape, g.cell,
                                g.row_prefix, 1, 0.56, 0.56)     # same cell, full
    assert g.shape[2] == 1 and g.shape[4] == 1 and g.slot[1] == -2 and g.extra[0] == 1
    assert sorted(around(g, 0.55, 0.55, 0.01)) == [0, 1]
    # extras come with every query (callers filter by distance), cells only where asked
    assert around(g, 0.05, 0.05, 0.01) == [1]
    puck_grid_remove(g.counts, g.items, g.slot, g.extra, g.shape, g.row_prefix, 1)
    assert g.shape[4] == 0 and g.slot[1] == -1 and around(g, 0.55, 0.55, 0.01) == [0]
    puck_grid_remove(g.counts, g.items, g.slot, g.extra, g.shape, g.row_prefix, 0)
    assert around(g, 0.55, 0.55, 0.01) == [] and g.counts.sum() == 0


def test_an_overflowed_grid_does_not_fall_back_to_scanning_every_puck():
    # 1,000 pucks on a 0.02 m lattice, two in one corner cell of capacity 1: a query far
    # from that corner returns its own cells' pucks and the one extra, not all 1,000
    k = np.arange(1000)
    xy = np.stack([0.01 + 0.03 * (k % 33), 0.01 + 0.03 * (k // 33)], axis=1)
    xy[1] = xy[0] + 0.001
    g = make_puck_grid(SIDE, SIDE, 0.03, len(xy), 1)
    holder = np.full(len(xy), -1, np.int64)
    assert not puck_grid_build(g.counts, g.items, g.slot, g.extra, g.shape, g.cell,
                               g.row_prefix, np.asfortranarray(xy), holder)
    assert g.shape[2] == 1 and g.shape[4] >= 1
    found = around(g, 0.5, 0.5, 0.02)
    assert 1 in found and len(found) <= 9 * g.items.shape[1] + g.shape[4]


@settings(max_examples=60, deadline=None)
@given(st.lists(st.tuples(st.floats(0.0, SIDE), st.floats(0.0, SIDE)), min_size=1,
                max_size=80),
       st.integers(1, 3), st.lists(st.integers(0, 79), max_size=30),
       st.floats(0.0, SIDE), st.floats(0.0, SIDE), st.floats(0.0, 0.6))
def test_every_floor_puck_within_reach_is_a_candidate_once(points, capacity, moves, x, y,
                                                           reach):
    # brute force: the floor pucks within reach of (x, y); the grid, built with small
    # cells (overflowing), then pucks taken out and put back elsewhere, must return each
    # of them exactly once, and only floor pucks
    xy = np.asfortranarray(np.array(points, np.float64))
    p = len(xy)
    holder = np.full(p, -1, np.int64)
    g = grid(p, capacity)
    puck_grid_build(g.counts, g.items, g.slot, g.extra, g.shape, g.cell, g.row_prefix, xy,
                    holder)
    for j, m in enumerate(moves):
        q = m % p
        if holder[q] < 0:          # pick it up
            puck_grid_remove(g.counts, g.items, g.slot, g.extra, g.shape, g.row_prefix, q)
            holder[q] = 0
        else:                      # put it down on another puck's spot (a pile)
            xy[q] = xy[(q + j + 1) % p]
            holder[q] = -1
            puck_grid_insert(g.counts, g.items, g.slot, g.extra, g.shape, g.cell,
                             g.row_prefix, q, xy[q, 0], xy[q, 1])
    found = around(g, x, y, reach)
    assert len(found) == len(set(found))
    assert all(holder[q] < 0 for q in found)
    inside = {q for q in range(p) if holder[q] < 0
              and np.hypot(xy[q, 0] - x, xy[q, 1] - y) <= reach}
    assert inside <= set(found)


def _box_by_division(x, y, reach, cell, nx, ny):
    """The cells of the disc's box as a point's own cell is found (``int(v / cell)``, clamped)."""
    def one(v, n):
        return min(max(int(v / cell), 0), n - 1)
    return one(x - reach, nx), one(x + reach, nx), one(y - reach, ny), one(y + reach, ny)


@given(st.integers(0, 40), st.integers(0, 40), st.integers(-3, 3), st.integers(-3, 3),
       st.floats(0.0, 0.5), st.sampled_from([0.1, 0.07, 1 / 3, 0.0625, 1.5]))
@settings(max_examples=400, deadline=None)
def test_a_query_box_holds_every_cell_of_its_disc_and_at_most_one_more_per_side(kx, ky, ux, uy,
                                                                                 reach, cell):
    # the box's bounds land on cell boundaries (kx cells, give or take a few ulps), where
    # the reciprocal's product and the quotient can round to different sides
    nx = ny = 30
    x = np.nextafter(kx * cell + reach, np.inf if ux > 0 else -np.inf) if ux else kx * cell + reach
    y = ky * cell - reach + uy * np.spacing(max(ky * cell, 1e-300))
    grid_cell = np.array([cell, 1.0 / cell])
    got = cell_range(x, y, reach, grid_cell, nx, ny)
    want = _box_by_division(x, y, reach, cell, nx, ny)
    assert got[0] <= want[0] and got[1] >= want[1] and got[2] <= want[2] and got[3] >= want[3]
    assert got[0] >= want[0] - 1 and got[1] <= want[1] + 1
    assert got[2] >= want[2] - 1 and got[3] <= want[3] + 1
    assert all(0 <= got[k] < n for k, n in ((0, nx), (1, nx), (2, ny), (3, ny)))
