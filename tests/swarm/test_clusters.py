import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from swarm.kernels.clusters import label_clusters
from swarm.kernels.grid import make_csr_grid
from tests.naive import clusters_bfs

DIST = 0.06


def label(xy, holder, width=1.5, height=1.5):
    p = len(xy)
    g = make_csr_grid(width, height, DIST, p)
    labels = np.full(p, -1)
    sizes = np.zeros(p, np.int64)
    cent = np.zeros((p, 2))
    n = label_clusters(np.asfortranarray(xy), holder, DIST, g.start, g.items, g.cell_of,
                       g.fill, g.shape, g.cell, np.zeros(p, np.int64), labels, sizes, cent,
                       np.zeros(p, np.int8))
    return n, labels, sizes[:n], cent[:n]


@settings(max_examples=80, deadline=None)
@given(st.lists(st.tuples(st.floats(0.0, 1.5), st.floats(0.0, 1.5), st.booleans()),
                min_size=1, max_size=120))
def test_labels_equal_brute_force_connected_components(rows):
    xy = np.array([(x, y) for x, y, _ in rows])
    holder = np.array([0 if held else -1 for *_, held in rows])
    n, labels, sizes, cent = label(xy, holder)
    expected = clusters_bfs(xy, holder, DIST)
    assert labels.tolist() == expected.tolist()
    assert n == (expected.max() + 1 if (expected >= 0).any() else 0)
    for c in range(n):
        members = expected == c
        assert sizes[c] == members.sum()
        assert np.allclose(cent[c], xy[members].mean(axis=0))


def test_edges_one_diameter_apart_join_and_a_hair_more_split():
    # centre distance 0.06 m = edges one puck diameter apart: 0.25 -> 0.31 is exactly
    # 0.06 in floating point (joins); the third is a relative 1e-12 further (splits)
    assert (0.25 + DIST) - 0.25 == DIST
    xy = np.array([[0.25, 0.5], [0.25 + DIST, 0.5], [0.25 + DIST + DIST * (1 + 1e-12), 0.5]])
    n, labels, sizes, _ = label(xy, np.full(3, -1))
    assert n == 2 and labels.tolist() == [0, 0, 1]


def test_stacked_pucks_are_one_cluster_and_held_pucks_none():
    xy = np.array([[0.5, 0.5], [0.5, 0.5], [0.9, 0.9]])
    n, labels, sizes, _ = label(xy, np.array([-1, -1, 2]))
    assert n == 1 and labels.tolist() == [0, 0, -1] and sizes.tolist() == [2]


def test_chain_is_transitive_across_grid_cells():
    xy = np.array([[0.05 + 0.055 * k, 0.7] for k in range(25)])
    n, labels, _, _ = label(xy, np.full(25, -1))
    assert n == 1
