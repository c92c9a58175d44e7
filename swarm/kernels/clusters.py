"""Cluster labelling in O(pucks): a cell list plus union-find (docs/models.md §0).

Two floor pucks are in one cluster when their centres are at most
``cluster_dist`` apart (edges at most one puck diameter apart), transitively;
stacked pucks are one cluster; held pucks are in none (label -1). With cells of
side >= ``cluster_dist`` every neighbour lies in the 3 x 3 block around a
puck's cell, so each puck is compared with O(1) others at bounded density.

Labels are canonical: clusters are numbered in the order of their lowest puck
index, so the labelling does not depend on the grid or the union order.
"""

from numba import njit

from swarm.kernels.grid import cell_coords, csr_build


@njit(cache=True)
def _find(parent, a):
    root = a
    while parent[root] != root:
        root = parent[root]
    while parent[a] != root:  # path compression
        nxt = parent[a]
        parent[a] = root
        a = nxt
    return root


@njit(cache=True)
def _union(parent, a, b):
    ra = _find(parent, a)
    rb = _find(parent, b)
    if ra == rb:
        return
    if ra < rb:  # the lower index becomes the root: deterministic
        parent[rb] = ra
    else:
        parent[ra] = rb


@njit(cache=True, _nrt=False)
def label_clusters(puck_xy, puck_holder, cluster_dist, start, items, cell_of, fill, shape,
                   cell, parent, labels, sizes, centroids, floor):
    """Label floor pucks; returns the number of clusters.

    Writes labels (p,) (-1 for held pucks), sizes (p,) and centroids (p, 2),
    of which the first n_clusters entries are valid. The CSR buffers
    (start, items, cell_of, fill, shape, cell) must describe a grid whose cell
    side is >= cluster_dist; ``floor`` (p,) int8 is scratch (1 for a floor puck).
    """
    p = puck_xy.shape[0]
    for k in range(p):
        floor[k] = 1 if puck_holder[k] < 0 else 0
        parent[k] = k
    csr_build(start, items, cell_of, fill, shape, cell, puck_xy, floor)
    nx = shape[0]
    ny = shape[1]
    lim2 = cluster_dist * cluster_dist
    for k in range(p):
        if floor[k] == 0:
            continue
        cx, cy = cell_coords(puck_xy[k, 0], puck_xy[k, 1], cell[0], nx, ny)
        for yy in range(max(cy - 1, 0), min(cy + 1, ny - 1) + 1):
            for xx in range(max(cx - 1, 0), min(cx + 1, nx - 1) + 1):
                c = yy * nx + xx
                for a in range(start[c], start[c + 1]):
                    q = items[a]
                    if q <= k:
                        continue
                    dx = puck_xy[k, 0] - puck_xy[q, 0]
                    dy = puck_xy[k, 1] - puck_xy[q, 1]
                    if dx * dx + dy * dy <= lim2:
                        _union(parent, k, q)
    n = 0
    for k in range(p):
        labels[k] = -1
    for k in range(p):
        if floor[k] == 0:
            continue
        r = _find(parent, k)
        if r == k:
            labels[k] = n
            sizes[n] = 0
            centroids[n, 0] = 0.0
            centroids[n, 1] = 0.0
            n += 1
        lab = labels[r]
        labels[k] = lab
        sizes[lab] += 1
        centroids[lab, 0] += puck_xy[k, 0]
        centroids[lab, 1] += puck_xy[k, 1]
    for c in range(n):
        centroids[c, 0] /= sizes[c]
        centroids[c, 1] /= sizes[c]
    return n
