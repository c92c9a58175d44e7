"""Uniform cell lists behind every neighbour query.

Two kinds, for two access patterns:

- ``PuckGrid``: fixed capacity per cell, updated in place (O(capacity)) when a
  puck is picked up or put down, because pucks move rarely and one scoop must
  not cost a rebuild. A puck whose cell is full goes to a short list of extra
  pucks that every query also returns, and sets ``overflow``: queries stay exact
  and cost O(cells + extras), until the orchestrator rebuilds the grid with a
  larger capacity between steps. A grid is derived data, so a rebuild never
  changes a result.
- ``CsrGrid``: compressed rows built by a counting sort (O(n + cells)), used for
  robots, which all move every step, and for the one-shot cluster labelling. It
  cannot overflow.

Cell ``(cx, cy)`` is number ``cy * nx + cx``; coordinates outside the grid are
clamped to the border cells, so a query never misses an item.
"""

from typing import NamedTuple

import numpy as np
from numba import njit, prange

from swarm.kernels.fixed import fixed
from swarm.kernels.inlining import inlined
from swarm.scenario import PUCK_GRID_MIN_CELLS


class PuckGrid(NamedTuple):
    counts: np.ndarray   # (n_cells,) int32, pucks in each cell
    items: np.ndarray    # (n_cells, capacity) int32, puck indices (first counts[c] valid)
    slot: np.ndarray     # (n_pucks,) int32, cell of each gridded puck, -2 if an extra,
    #                      -1 if not gridded (held)
    extra: np.ndarray    # (n_pucks,) int32, floor pucks whose cell was full (first shape[4])
    shape: np.ndarray    # (5,) int64: nx, ny, overflow flag (0/1), changes made so far,
    #                      extra pucks
    cell: np.ndarray     # (2,) float64, cell side (m) and its reciprocal
    row_prefix: np.ndarray  # (ny, nx + 1) int32, pucks in cells 0..j-1 of each row
    # the gridded pucks' positions in cell order (row by row), for scans of whole runs of
    # cells (the grid concentration method); empty when no controller needs them
    sorted_xy: np.ndarray    # (n_pucks or 0, 2) float64
    sorted_base: np.ndarray  # (ny + 1,) int64, first entry of each row in sorted_xy
    sorted_at: np.ndarray    # (1,) int64, shape[3] when sorted_xy was made (-1: never)
    # running sums of sorted_xy in int64 fixed point (``conc.fixed``): entry q sums the
    # entries before q, so any run of entries has exact coordinate sums
    sorted_cum: np.ndarray   # (n_pucks + 1 or 0, 2) int64


class CsrGrid(NamedTuple):
    start: np.ndarray    # (n_cells + 1,) int32, items of cell c are items[start[c]:start[c+1]]
    items: np.ndarray    # (n,) int32
    cell_of: np.ndarray  # (n,) int32
    fill: np.ndarray     # (n_cells,) int32, scratch cursor of the counting sort
    shape: np.ndarray    # (2,) int64: nx, ny
    cell: np.ndarray     # (2,) float64, cell side (m) and its reciprocal


def grid_shape(width: float, height: float, cell: float, n_items: int | None = None
               ) -> tuple[int, int]:
    """Cells along x and y: sides of at least ``cell``, and about one cell per item.

    Capping the cell count at the item count keeps a grid cheap for few items
    (two robots live in one cell) while keeping O(1) items per cell at scale.
    """
    nx = max(1, int(width / cell))
    ny = max(1, int(height / cell))
    if n_items is not None and nx * ny > max(1, n_items):
        k = (nx * ny / max(1, n_items)) ** 0.5
        nx = max(1, int(nx / k))
        ny = max(1, int(ny / k))
    return nx, ny


def make_puck_grid(width: float, height: float, min_cell: float, n_pucks: int,
                   capacity: int, keep_sorted: bool = False) -> PuckGrid:
    """An empty grid; ``keep_sorted`` allocates the cell-ordered copy of positions."""
    nx, ny = grid_shape(width, height, min_cell, max(n_pucks, PUCK_GRID_MIN_CELLS))
    cell = max(width / nx, height / ny)
    # int32 indices and counts: half the memory of int64, ample for 2**31 pucks
    return PuckGrid(np.zeros(nx * ny, np.int32), np.full((nx * ny, capacity), -1, np.int32),
                    np.full(n_pucks, -1, np.int32), np.full(n_pucks, -1, np.int32),
                    np.array([nx, ny, 0, 0, 0], np.int64),
                    np.array([cell, 1.0 / cell]), np.zeros((ny, nx + 1), np.int32),
                    np.zeros((n_pucks if keep_sorted else 0, 2)), np.zeros(ny + 1, np.int64),
                    np.array([-1], np.int64),
                    np.zeros((n_pucks + 1 if keep_sorted else 0, 2), np.int64))


def make_csr_grid(width: float, height: float, min_cell: float, n: int) -> CsrGrid:
    nx, ny = grid_shape(width, height, min_cell, n)
    cell = max(width / nx, height / ny)
    return CsrGrid(np.zeros(nx * ny + 1, np.int32), np.zeros(n, np.int32),
                   np.zeros(n, np.int32), np.zeros(nx * ny, np.int32),
                   np.array([nx, ny], np.int64), np.array([cell, 1.0 / cell]))


@njit(cache=True, _nrt=False)
def cell_coords(x, y, cell, nx, ny):
    """Clamped integer cell coordinates of a point."""
    cx = int(x / cell)
    cy = int(y / cell)
    if cx < 0:
        cx = 0
    elif cx >= nx:
        cx = nx - 1
    if cy < 0:
        cy = 0
    elif cy >= ny:
        cy = ny - 1
    return cx, cy


#: cells of slack on each side of a query's box: more than the rounding of a product by the
#: reciprocal cell side can move a bound (a few ulps, < 1e-9 cells below 10**6 cells)
RANGE_SLACK = 1e-9


@njit(cache=True, _nrt=False)
def cell_range(x, y, reach, cell, nx, ny):
    """Inclusive cell box (cx0, cx1, cy0, cy1) covering the disc (x, y, reach).

    ``cell`` is the grid's (side, 1 / side). The bounds are products by the reciprocal
    (a division costs several times a product, and a step makes a few queries per
    robot), widened by ``RANGE_SLACK``: the box holds every cell that ``cell_coords``
    would give a point of the disc, and at most a cell more on a side, whose points
    the caller's exact test rejects like those of the disc's other cells.
    """
    inv = cell[1]
    cx0 = int((x - reach) * inv - RANGE_SLACK)
    cy0 = int((y - reach) * inv - RANGE_SLACK)
    cx1 = int((x + reach) * inv + RANGE_SLACK)
    cy1 = int((y + reach) * inv + RANGE_SLACK)
    return (min(max(cx0, 0), nx - 1), min(max(cx1, 0), nx - 1),
            min(max(cy0, 0), ny - 1), min(max(cy1, 0), ny - 1))


# ---- fixed-capacity puck grid ------------------------------------------------

@njit(cache=True, _nrt=False)
def _add_extra(slot, extra, shape, k):
    """Puck k into the extra list (its cell is full); the grid is marked overflowed."""
    extra[shape[4]] = k
    shape[4] += 1
    slot[k] = -2
    shape[2] = 1


@njit(cache=True, _nrt=False)
def puck_grid_insert(counts, items, slot, extra, shape, cell, row_prefix, k, x, y):
    """Put puck k at (x, y) into its cell; a full cell puts it among the extra pucks (and
    sets the overflow flag). Returns whether it went into its cell."""
    nx = shape[0]
    cx, cy = cell_coords(x, y, cell[0], nx, shape[1])
    c = cy * nx + cx
    n = counts[c]
    shape[3] += 1
    if n >= items.shape[1]:
        _add_extra(slot, extra, shape, k)
        return False
    items[c, n] = k
    counts[c] = n + 1
    slot[k] = c
    for j in range(cx + 1, nx + 1):  # O(nx) per event: events are rare, queries are not
        row_prefix[cy, j] += 1
    return True


@njit(cache=True, _nrt=False)
def _drop(row, n, k):
    """Take k out of row[:n], the others kept in order; row[n - 1] becomes -1."""
    j = 0
    while j < n and row[j] != k:
        j += 1
    while j < n - 1:
        row[j] = row[j + 1]
        j += 1
    row[n - 1] = -1


@njit(cache=True, _nrt=False)
def puck_grid_remove(counts, items, slot, extra, shape, row_prefix, k):
    """Take puck k out of its cell or the extra list (order of the rest kept)."""
    c = slot[k]
    if c == -1:
        return
    if c == -2:
        _drop(extra, shape[4], k)
        shape[4] -= 1
    else:
        nx = shape[0]
        cy = c // nx
        for j in range(c - cy * nx + 1, nx + 1):
            row_prefix[cy, j] -= 1
        _drop(items[c], counts[c], k)
        counts[c] -= 1
    slot[k] = -1
    shape[3] += 1


@njit(cache=True, _nrt=False)
def puck_grid_build(counts, items, slot, extra, shape, cell, row_prefix, puck_xy, puck_holder):
    """Fill the grid with every floor puck, in index order; returns False on overflow
    (the pucks of full cells are then the extra pucks: the grid stays exact)."""
    counts[:] = 0
    items[:, :] = -1
    slot[:] = -1
    extra[:] = -1
    shape[2] = 0
    shape[4] = 0
    shape[3] += 1
    nx = shape[0]
    ny = shape[1]
    for k in range(puck_xy.shape[0]):
        if puck_holder[k] < 0:
            cx, cy = cell_coords(puck_xy[k, 0], puck_xy[k, 1], cell[0], nx, ny)
            c = cy * nx + cx
            n = counts[c]
            if n >= items.shape[1]:
                _add_extra(slot, extra, shape, k)
                continue
            items[c, n] = k
            counts[c] = n + 1
            slot[k] = c
    for cy in range(ny):
        row_prefix[cy, 0] = 0
        for cx in range(nx):
            row_prefix[cy, cx + 1] = row_prefix[cy, cx] + counts[cy * nx + cx]
    return shape[2] == 0


@njit(cache=True, _nrt=False, inline='always')
def pucks_around(x, y, reach, pgrid, out):
    """Candidate floor pucks for a query of radius ``reach`` around (x, y).

    Writes puck indices into ``out`` and returns how many: the pucks of the cells
    the disc touches, then the extra pucks of full cells (none unless the grid has
    overflowed since it was built). Callers filter by exact distance; the order of
    candidates is not defined, so callers break ties by puck index. A row of the box
    whose cells hold no puck (the row prefix counts) is skipped whole: most are, where
    pucks lie in a few piles.
    """
    counts = pgrid.counts
    items = pgrid.items
    prefix = pgrid.row_prefix
    shape = pgrid.shape
    n = 0
    nx = shape[0]
    cx0, cx1, cy0, cy1 = cell_range(x, y, reach, pgrid.cell, nx, shape[1])
    for cy in range(cy0, cy1 + 1):
        if prefix[cy, cx1 + 1] == prefix[cy, cx0]:
            continue
        for cx in range(cx0, cx1 + 1):
            cc = cy * nx + cx
            for a in range(counts[cc]):
                out[n] = items[cc, a]
                n += 1
    for a in range(shape[4]):
        out[n] = pgrid.extra[a]
        n += 1
    return n


@njit(cache=True, _nrt=False)
def _sort_row(cy, nx, counts, items, puck_xy, pos, sx, sy, sorted_xy, sorted_cum):
    """Row cy's pucks in cell order into ``sorted_xy`` from entry ``pos``, their running
    fixed-point sums from (sx, sy) into ``sorted_cum``; returns the next entry and sums."""
    for cx in range(nx):
        cc = cy * nx + cx
        for k in range(counts[cc]):
            q = items[cc, k]
            sorted_xy[pos, 0] = puck_xy[q, 0]
            sorted_xy[pos, 1] = puck_xy[q, 1]
            sx += fixed(puck_xy[q, 0])
            sy += fixed(puck_xy[q, 1])
            pos += 1
            sorted_cum[pos, 0] = sx
            sorted_cum[pos, 1] = sy
    return pos, sx, sy


_sort_row_inlined = inlined(_sort_row)


@njit(cache=True, _nrt=False)
def puck_grid_sort(counts, items, shape, row_prefix, puck_xy, sorted_xy, sorted_base,
                   sorted_at, sorted_cum):
    """Refresh the cell-ordered positions and their running fixed-point sums if the grid
    changed since they were made.

    The pucks of cells cx0..cx1 of row cy are then sorted_xy[a:b] with
    a = sorted_base[cy] + row_prefix[cy, cx0], b = sorted_base[cy] + row_prefix[cy, cx1 + 1],
    and their coordinate sums are sorted_cum[b] - sorted_cum[a].
    """
    if sorted_at[0] == shape[3]:
        return
    nx = shape[0]
    ny = shape[1]
    pos = 0
    sx = 0
    sy = 0
    sorted_cum[0, 0] = 0
    sorted_cum[0, 1] = 0
    for cy in range(ny):
        sorted_base[cy] = pos
        pos, sx, sy = _sort_row_inlined(cy, nx, counts, items, puck_xy, pos, sx, sy,
                                        sorted_xy, sorted_cum)
    sorted_base[ny] = pos
    sorted_at[0] = shape[3]


@njit(cache=True, _nrt=False, parallel=True)
def puck_grid_sort_threads(counts, items, shape, row_prefix, puck_xy, sorted_xy, sorted_base,
                           sorted_at, sorted_cum):
    """``puck_grid_sort`` over the rows in parallel, with the same result bit for bit.

    Each row's pucks are copied with running sums from zero; each row's last sum then
    becomes a total from the start (in row order: the rows' totals), and the row's other
    sums are shifted by the total before the row. The sums are integers, so their order
    does not change them.
    """
    if sorted_at[0] == shape[3]:
        return
    nx = shape[0]
    ny = shape[1]
    pos = 0
    for cy in range(ny):
        sorted_base[cy] = pos
        pos += row_prefix[cy, nx]
    sorted_base[ny] = pos
    sorted_cum[0, 0] = 0
    sorted_cum[0, 1] = 0
    for cy in prange(ny):
        _sort_row(cy, nx, counts, items, puck_xy, sorted_base[cy], 0, 0, sorted_xy,
                  sorted_cum)
    for cy in range(ny):              # entry sorted_base[cy] is a total from the start
        a = sorted_base[cy]
        b = sorted_base[cy + 1]
        if b > a:
            sorted_cum[b, 0] += sorted_cum[a, 0]
            sorted_cum[b, 1] += sorted_cum[a, 1]
    for cy in prange(ny):             # reads only the row ends, writes only the rest
        a = sorted_base[cy]
        b = sorted_base[cy + 1]
        for e in range(a + 1, b):
            sorted_cum[e, 0] += sorted_cum[a, 0]
            sorted_cum[e, 1] += sorted_cum[a, 1]
    sorted_at[0] = shape[3]


# ---- CSR grid ------------------------------------------------------------------

@njit(cache=True, _nrt=False)
def csr_build(start, items, cell_of, fill, shape, cell, xy, mask):
    """Counting sort of the points with mask[i] != 0 into cells (index order kept)."""
    nx = shape[0]
    ny = shape[1]
    start[:] = 0
    for i in range(xy.shape[0]):
        if mask[i] != 0:
            cx, cy = cell_coords(xy[i, 0], xy[i, 1], cell[0], nx, ny)
            c = cy * nx + cx
            cell_of[i] = c
            start[c + 1] += 1
        else:
            cell_of[i] = -1
    for c in range(nx * ny):
        start[c + 1] += start[c]
    for c in range(nx * ny):
        fill[c] = start[c]
    for i in range(xy.shape[0]):
        c = cell_of[i]
        if c >= 0:
            items[fill[c]] = i
            fill[c] += 1
