"""The cluster rule pinned on both sides of the limit: a centre distance of exactly
``cluster_dist`` joins, a relative 1e-12 more splits.

The distances are chosen so that the floating-point squares are exact (binary
fractions, a 3-4-5 triangle), so "exactly at the limit" really is equality in the
kernel's ``dx * dx + dy * dy <= lim2``.
"""

import numpy as np
import pytest

from swarm.kernels.clusters import label_clusters
from swarm.kernels.grid import make_csr_grid
from tests.swarm.worlds import world

BEYOND = 1.0 + 1e-12


def label(xy, dist):
    xy = np.asfortranarray(np.array(xy, dtype=float))
    p = len(xy)
    g = make_csr_grid(1.5, 1.5, dist, p)
    labels = np.full(p, -1)
    n = label_clusters(xy, np.full(p, -1), dist, g.start, g.items, g.cell_of, g.fill,
                       g.shape, g.cell, np.zeros(p, np.int64), labels, np.zeros(p, np.int64),
                       np.zeros((p, 2)), np.zeros(p, np.int8))
    return n, labels.tolist()


@pytest.mark.parametrize("dx, dy, dist", [
    (0.0625, 0.0, 0.0625),                    # along x, 2**-4
    (0.0, 0.0625, 0.0625),                    # along y
    (3 / 128, 4 / 128, 5 / 128),              # a 3-4-5 triangle: exact squares
])
def test_exactly_at_the_limit_joins_and_a_relative_1e_12_beyond_splits(dx, dy, dist):
    x0, y0 = 0.5, 0.5
    assert ((x0 + dx) - x0) ** 2 + ((y0 + dy) - y0) ** 2 == dist * dist  # exact
    assert label([(x0, y0), (x0 + dx, y0 + dy)], dist) == (1, [0, 0])
    far = [(x0, y0), (x0 + dx * BEYOND, y0 + dy * BEYOND)]
    assert label(far, dist) == (2, [0, 1])


def test_a_chain_at_exactly_the_limit_is_one_cluster_and_one_link_beyond_splits_it():
    dist = 0.0625
    xy = [(0.25 + dist * k, 0.7) for k in range(8)]    # all sums exact in binary
    assert label(xy, dist) == (1, [0] * 8)
    hair = 2.0 ** -44   # exact in binary: 9.1e-13 of dist, sums stay exact
    xy[5:] = [(x + hair, y) for x, y in xy[5:]]         # one gap a hair wider
    n, labels = label(xy, dist)
    assert n == 2 and labels == [0] * 5 + [1] * 3


def test_the_engine_counts_clusters_with_the_same_rule_at_the_default_distance():
    # default cluster distance 0.06 m (two puck radii + one diameter); x = 0.25 and
    # 0.31 differ by exactly 0.06 in floating point
    d = 0.06
    assert (0.25 + d) - 0.25 == d
    w = world([(1.2, 1.2, 0.0)], pucks=[(0.25, 0.5), (0.25 + d, 0.5)])
    assert w.wp.cluster_dist == d
    assert w.label() == 1
    w = world([(1.2, 1.2, 0.0)], pucks=[(0.25, 0.5), (0.25 + d * BEYOND, 0.5)])
    assert w.label() == 2
