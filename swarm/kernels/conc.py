"""Whole-arena puck-concentration detectors: exact counts per sector (docs/models.md §0).

Whole-arena detectors (docs/models.md §0) use one of two exact methods, chosen by the
number of pucks:

- ``concentration_counts``: every floor puck is rotated into the robot frame
  and classified against the sector edges. Branch-free, on SIMD lanes (puck
  positions are Fortran-ordered); O(pucks) per robot, the fastest below a few
  thousand pucks.
- ``concentration_counts_grid``: row by row over the puck grid. In a row of
  cells above (below) the robot only the sector edges pointing up (down) pass,
  each through a few cells; those cells are resolved puck by puck, and every
  run of cells between them lies wholly in one sector (or in none) and is
  counted from the row's prefix counts. With about one puck per cell on a
  G x G grid this costs O(G) = O(sqrt(pucks)) per robot for all five sectors
  together. A cell counts as off an edge only with a margin of ``MARGIN`` m,
  and the robot's own row is resolved puck by puck, so any puck whose
  classification could depend on rounding is classified by the same per-puck
  test as the first method: both give identical counts.

Detectors of a finite range (``sensors.concentration_range``) count only the
pucks within that distance of the robot's centre: ``concentration_counts_near``
classifies the candidates of the puck grid around the robot, the same per-puck
test, at a cost that does not grow with the arena.

A puck lies in sector k when its bearing is in ``(lo_k, hi_k]``:
``cross(lo_k, d) > 0`` and ``cross(hi_k, d) <= 0`` (sectors narrower than 180
deg). A puck under the robot's centre has no bearing and is not counted.

Beside each count, every method sums the world coordinates of the pucks it
counts, as int64 fixed point (``swarm.kernels.fixed``): integer sums are exact
in any order, so the centroid of a sector's pucks, with its bearing relative to
the heading and its distance (``OBS_CONC_BEARING``, ``OBS_CONC_DISTANCE``; 0 for
an empty sector), is the same bit for bit whichever method counted them. The
grid method takes the sums of whole runs of cells from running sums over the
cell-ordered positions (``grid.puck_grid_sort``), as it takes counts from the
row prefix counts.
"""

import math

import numpy as np
from numba import njit

from swarm.controller import OBS_CONC, OBS_CONC_BEARING, OBS_CONC_DISTANCE
from swarm.kernels.fixed import FIX_UNIT, fixed

N_SECTORS = 5
MARGIN = 1e-9   # m: cells closer than this to an edge line are resolved puck by puck
APEX_PAD = 1e-6  # m: a row band this close to the robot's y is resolved puck by puck


@njit(cache=True, _nrt=False)
def write_bearings(x, y, c, s, sums, out, row):
    """Bearing (relative to the heading (c, s)) and distance of the centroid of each
    sector's pucks, from the counts in out[row, OBS_CONC:+5] and the fixed-point sums
    ``sums (5, 2)``, into out[row, OBS_CONC_BEARING:+5] and out[row,
    OBS_CONC_DISTANCE:+5]; 0 for an empty sector."""
    for k in range(N_SECTORS):
        n = out[row, OBS_CONC + k]
        if n > 0.0:
            dx = (sums[k, 0] / n) * FIX_UNIT - x
            dy = (sums[k, 1] / n) * FIX_UNIT - y
            out[row, OBS_CONC_BEARING + k] = math.atan2(-s * dx + c * dy, c * dx + s * dy)
            out[row, OBS_CONC_DISTANCE + k] = math.sqrt(dx * dx + dy * dy)
        else:
            out[row, OBS_CONC_BEARING + k] = 0.0
            out[row, OBS_CONC_DISTANCE + k] = 0.0


@njit(cache=True, _nrt=False)
def clear_sums(sums):
    for k in range(N_SECTORS):
        sums[k, 0] = 0
        sums[k, 1] = 0


@njit(cache=True, _nrt=False)
def is_tiled(edges, lookup):
    """Five sectors that tile the front half-plane: six edges, +-90 deg outermost."""
    return edges.shape[0] == 6 and lookup[0] == -1 and lookup[6] == -1


@njit(cache=True, _nrt=False)
def puck_sector(fx, fy, edges, lookup, tiled):
    """Sector of one direction (fx, fy) in the robot frame, or -1.

    The same arithmetic as the counting loops below, so a puck resolved here
    and a puck counted there are classified identically.
    """
    if tiled:
        ok = (fx > 0.0) | ((fx == 0.0) & (fy > 0.0))
        m = np.int64(edges[1, 0] * fy - edges[1, 1] * fx > 0.0) \
            + np.int64(edges[2, 0] * fy - edges[2, 1] * fx > 0.0) \
            + np.int64(edges[3, 0] * fy - edges[3, 1] * fx > 0.0) \
            + np.int64(edges[4, 0] * fy - edges[4, 1] * fx > 0.0)
        return lookup[m + 1] if ok else -1
    m = 0
    for e in range(edges.shape[0]):
        m += edges[e, 0] * fy - edges[e, 1] * fx > 0.0
    ok = (fx > 0.0) | ((fx == 0.0) & (fy > 0.0))
    return lookup[m] if ok else -1


@njit(cache=True, _nrt=False)
def concentration_counts(x, y, c, s, edges, lookup, puck_xy, puck_holder, r2, sums, out, row):
    """Floor pucks per sector within sqrt(r2) m of (x, y) (r2 = inf: the whole arena,
    docs/models.md §0): exact counts into out[row, OBS_CONC:OBS_CONC + 5], their centroids'
    bearings and distances (``write_bearings``) (``sums (5, 2)`` int64 is scratch).

    The hot loop is branch-free; the usual case of five sectors that tile the
    front half-plane (six edges) has its edges held in registers.
    """
    if edges.shape[0] == 6 and lookup[0] == -1 and lookup[6] == -1:
        _counts_tiled(x, y, c, s, edges, lookup, puck_xy, puck_holder, r2, sums, out, row)
        write_bearings(x, y, c, s, sums, out, row)
        return
    n_edges = edges.shape[0]
    clear_sums(sums)
    n0 = n1 = n2 = n3 = n4 = 0.0  # scalar accumulators: no allocation, no branches
    for p in range(puck_xy.shape[0]):
        dx = puck_xy[p, 0] - x
        dy = puck_xy[p, 1] - y
        fx = c * dx + s * dy
        fy = -s * dx + c * dy
        m = 0
        for e in range(n_edges):
            m += edges[e, 0] * fy - edges[e, 1] * fx > 0.0
        ok = (puck_holder[p] < 0) & ((fx > 0.0) | ((fx == 0.0) & (fy > 0.0))) \
            & (dx * dx + dy * dy <= r2)
        k = lookup[m] if ok else -1
        n0 += k == 0
        n1 += k == 1
        n2 += k == 2
        n3 += k == 3
        n4 += k == 4
        if k >= 0:
            sums[k, 0] += fixed(puck_xy[p, 0])
            sums[k, 1] += fixed(puck_xy[p, 1])
    out[row, OBS_CONC] = n0
    out[row, OBS_CONC + 1] = n1
    out[row, OBS_CONC + 2] = n2
    out[row, OBS_CONC + 3] = n3
    out[row, OBS_CONC + 4] = n4
    write_bearings(x, y, c, s, sums, out, row)


@njit(cache=True, _nrt=False)
def _counts_tiled(x, y, c, s, edges, lookup, puck_xy, puck_holder, r2, sums, out, row):
    """``concentration_counts`` for five sectors tiling the front: the outer edges
    are +-90 deg, so only the four inner edges are tested per puck."""
    e1x, e1y = edges[1, 0], edges[1, 1]
    e2x, e2y = edges[2, 0], edges[2, 1]
    e3x, e3y = edges[3, 0], edges[3, 1]
    e4x, e4y = edges[4, 0], edges[4, 1]
    # m counts the inner edges strictly passed; in front, m + 1 edges are passed
    # (edge 0 at -90 deg always), so a puck with count m lies in sector lookup[m + 1].
    # The edges are sorted by angle and 36 deg apart, so a front direction that
    # passes edge j has passed every edge before it: the number of pucks with
    # m >= j is the sum of edge j's flags, and each sector's count is a difference
    # of two such sums. Positions are Fortran-ordered (x and y each contiguous) so
    # this loop runs on SIMD lanes.
    # The coordinate sums follow the same scheme: gx_j (gy_j) sums the fixed-point x (y)
    # of the pucks that pass edge j, with flags as 0/1 multipliers (integer, exact).
    g0 = g1 = g2 = g3 = g4 = 0  # integer sums: associative, so the loop vectorises
    gx0 = gx1 = gx2 = gx3 = gx4 = 0
    gy0 = gy1 = gy2 = gy3 = gy4 = 0
    for p in range(puck_xy.shape[0]):
        px = puck_xy[p, 0]
        py = puck_xy[p, 1]
        dx = px - x
        dy = py - y
        fx = c * dx + s * dy
        fy = -s * dx + c * dy
        ok = np.int64(puck_holder[p] < 0) & np.int64((fx > 0.0) | ((fx == 0.0) & (fy > 0.0))) \
            & np.int64(dx * dx + dy * dy <= r2)
        f1 = ok & np.int64(e1x * fy - e1y * fx > 0.0)
        f2 = ok & np.int64(e2x * fy - e2y * fx > 0.0)
        f3 = ok & np.int64(e3x * fy - e3y * fx > 0.0)
        f4 = ok & np.int64(e4x * fy - e4y * fx > 0.0)
        qx = fixed(px)
        qy = fixed(py)
        g0 += ok
        g1 += f1
        g2 += f2
        g3 += f3
        g4 += f4
        gx0 += ok * qx
        gx1 += f1 * qx
        gx2 += f2 * qx
        gx3 += f3 * qx
        gx4 += f4 * qx
        gy0 += ok * qy
        gy1 += f1 * qy
        gy2 += f2 * qy
        gy3 += f3 * qy
        gy4 += f4 * qy
    for k in range(N_SECTORS):
        out[row, OBS_CONC + k] = 0.0
    out[row, OBS_CONC + lookup[1]] += g0 - g1
    out[row, OBS_CONC + lookup[2]] += g1 - g2
    out[row, OBS_CONC + lookup[3]] += g2 - g3
    out[row, OBS_CONC + lookup[4]] += g3 - g4
    out[row, OBS_CONC + lookup[5]] += g4
    clear_sums(sums)
    sums[lookup[1], 0] += gx0 - gx1
    sums[lookup[2], 0] += gx1 - gx2
    sums[lookup[3], 0] += gx2 - gx3
    sums[lookup[4], 0] += gx3 - gx4
    sums[lookup[5], 0] += gx4
    sums[lookup[1], 1] += gy0 - gy1
    sums[lookup[2], 1] += gy1 - gy2
    sums[lookup[3], 1] += gy2 - gy3
    sums[lookup[4], 1] += gy3 - gy4
    sums[lookup[5], 1] += gy4


@njit(cache=True, _nrt=False)
def concentration_counts_near(x, y, c, s, edges, lookup, reach, puck_xy, near, n_near, sums,
                              out, row):
    """Floor pucks per sector within ``reach`` m of (x, y) (centre distance), from the
    candidates ``near[:n_near]`` (``grid.pucks_around``), into out[row, OBS_CONC:+5],
    and their centroids (``sums (5, 2)`` int64 is scratch)."""
    tiled = is_tiled(edges, lookup)
    r2 = reach * reach
    clear_sums(sums)
    for k in range(N_SECTORS):
        out[row, OBS_CONC + k] = 0.0
    for a in range(n_near):
        q = near[a]
        dx = puck_xy[q, 0] - x
        dy = puck_xy[q, 1] - y
        if dx * dx + dy * dy <= r2:
            k = puck_sector(c * dx + s * dy, -s * dx + c * dy, edges, lookup, tiled)
            if k >= 0:
                out[row, OBS_CONC + k] += 1.0
                sums[k, 0] += fixed(puck_xy[q, 0])
                sums[k, 1] += fixed(puck_xy[q, 1])
    write_bearings(x, y, c, s, sums, out, row)


@njit(cache=True, _nrt=False)
def _resolve_run(cy, cx0, cx1, x, y, c, s, edges, lookup, tiled, sorted_xy, sorted_base,
                 row_prefix, sums, out, row):
    """Add the pucks of cells cx0..cx1 of row cy to their sectors, one by one: they lie
    together in the cell-ordered positions (``grid.puck_grid_sort``)."""
    base = sorted_base[cy]
    for q in range(base + row_prefix[cy, cx0], base + row_prefix[cy, cx1 + 1]):
        px = sorted_xy[q, 0]
        py = sorted_xy[q, 1]
        dx = px - x
        dy = py - y
        k = puck_sector(c * dx + s * dy, -s * dx + c * dy, edges, lookup, tiled)
        if k >= 0:
            out[row, OBS_CONC + k] += 1.0
            sums[k, 0] += fixed(px)
            sums[k, 1] += fixed(py)


@njit(cache=True, _nrt=False)
def _list_run(cy, cx0, cx1, sorted_base, row_prefix, listed, n_listed):
    """Append the cell-ordered indices of the pucks of cells cx0..cx1 of row cy to
    ``listed``; returns the new length."""
    base = sorted_base[cy]
    for q in range(base + row_prefix[cy, cx0], base + row_prefix[cy, cx1 + 1]):
        listed[n_listed] = q
        n_listed += 1
    return n_listed


@njit(cache=True, _nrt=False)
def _count_listed(x, y, c, s, edges, lookup, sorted_xy, listed, n_listed, sums, out, row):
    """Add the pucks ``listed[:n_listed]`` (indices into the cell-ordered positions) to
    their sectors, for five sectors that tile the front: ``puck_sector``'s arithmetic
    in one branch-free loop over every puck a reading resolves one by one (a loop per
    run of cells paid its set-up for one to three pucks). The accumulators are
    integers, so the order of the pucks does not matter."""
    e1x, e1y = edges[1, 0], edges[1, 1]
    e2x, e2y = edges[2, 0], edges[2, 1]
    e3x, e3y = edges[3, 0], edges[3, 1]
    e4x, e4y = edges[4, 0], edges[4, 1]
    n0 = n1 = n2 = n3 = n4 = 0   # pucks that passed m = 0..4 inner edges: sector lookup[m + 1]
    x0 = x1 = x2 = x3 = x4 = 0
    y0 = y1 = y2 = y3 = y4 = 0
    for a in range(n_listed):
        q = listed[a]
        px = sorted_xy[q, 0]
        py = sorted_xy[q, 1]
        dx = px - x
        dy = py - y
        fx = c * dx + s * dy
        fy = -s * dx + c * dy
        ok = np.int64((fx > 0.0) | ((fx == 0.0) & (fy > 0.0)))
        m = np.int64(e1x * fy - e1y * fx > 0.0) + np.int64(e2x * fy - e2y * fx > 0.0) \
            + np.int64(e3x * fy - e3y * fx > 0.0) + np.int64(e4x * fy - e4y * fx > 0.0)
        b0 = ok & np.int64(m == 0)
        b1 = ok & np.int64(m == 1)
        b2 = ok & np.int64(m == 2)
        b3 = ok & np.int64(m == 3)
        b4 = ok & np.int64(m == 4)
        qx = fixed(px)
        qy = fixed(py)
        n0 += b0
        n1 += b1
        n2 += b2
        n3 += b3
        n4 += b4
        x0 += b0 * qx
        x1 += b1 * qx
        x2 += b2 * qx
        x3 += b3 * qx
        x4 += b4 * qx
        y0 += b0 * qy
        y1 += b1 * qy
        y2 += b2 * qy
        y3 += b3 * qy
        y4 += b4 * qy
    out[row, OBS_CONC + lookup[1]] += n0
    out[row, OBS_CONC + lookup[2]] += n1
    out[row, OBS_CONC + lookup[3]] += n2
    out[row, OBS_CONC + lookup[4]] += n3
    out[row, OBS_CONC + lookup[5]] += n4
    sums[lookup[1], 0] += x0
    sums[lookup[2], 0] += x1
    sums[lookup[3], 0] += x2
    sums[lookup[4], 0] += x3
    sums[lookup[5], 0] += x4
    sums[lookup[1], 1] += y0
    sums[lookup[2], 1] += y1
    sums[lookup[3], 1] += y2
    sums[lookup[4], 1] += y3
    sums[lookup[5], 1] += y4


@njit(cache=True, _nrt=False)
def concentration_counts_grid(x, y, c, s, edges, lookup, g_shape, g_cell, row_prefix, sorted_xy,
                              sorted_base, sorted_cum, dirs, spans, listed, sums, out, row):
    """Exact counts per sector from the puck grid (see the module docstring).

    Row by row: in a band of cells above (below) the robot, only the boundary
    rays pointing up (down) pass, each through a few cells. Those cells are
    resolved puck by puck; every run of cells between them lies wholly in one
    sector (or behind the robot), found from one point of the run, and is
    counted from the row's prefix counts (its coordinate sums from the running
    sums ``sorted_cum``). The robot's own row is resolved puck by puck. Each
    crossed cell is visited once, for all sectors together.

    dirs (B, 3) float64, spans (B, 2) int64, listed (n_pucks,) int32 and sums (5, 2)
    int64 are scratch buffers (B sector edges). With five sectors that tile the front
    (the usual case) the cells to resolve are only listed on the way, and their pucks
    counted together at the end (``_count_listed``). The grid must hold every floor
    puck (no overflow) and its cell-ordered positions must be fresh
    (``grid.puck_grid_sort``).
    """
    nx = g_shape[0]
    ny = g_shape[1]
    h = g_cell[0]
    tiled = is_tiled(edges, lookup)
    n_edges = edges.shape[0]
    # boundary rays in the world frame: the sector edges. The sectors lie within
    # +-90 deg (``sector_boundaries``), so the line bounding the front half-plane is
    # either an edge (sectors that tile it) or divides two regions in no sector.
    # Per edge: its y direction, its slope dx/dy, and the horizontal distance that
    # is MARGIN away from it perpendicularly (|cross| = |uy| * horizontal offset).
    for e in range(n_edges):
        ux = c * edges[e, 0] - s * edges[e, 1]
        uy = s * edges[e, 0] + c * edges[e, 1]
        dirs[e, 0] = uy
        if uy != 0.0:
            dirs[e, 1] = ux / uy
            dirs[e, 2] = MARGIN / abs(uy)
    for k in range(N_SECTORS):
        out[row, OBS_CONC + k] = 0.0
    clear_sums(sums)
    n_listed = 0
    last = nx - 1
    for cy in range(ny):
        y0 = cy * h
        y1 = y0 + h
        if y0 - APEX_PAD <= y <= y1 + APEX_PAD:
            if tiled:
                n_listed = _list_run(cy, 0, last, sorted_base, row_prefix, listed, n_listed)
            else:
                _resolve_run(cy, 0, last, x, y, c, s, edges, lookup, tiled, sorted_xy,
                             sorted_base, row_prefix, sums, out, row)
            continue
        upper = y0 > y
        n_spans = 0
        for e in range(n_edges):
            uy = dirs[e, 0]
            if (upper and uy > 0.0) or (not upper and uy < 0.0):
                # the columns the edge passes through in this band, widened by the margin
                xa = x + (y0 - y) * dirs[e, 1]
                xb = xa + h * dirs[e, 1]
                lo = min(xa, xb) - dirs[e, 2]
                hi = max(xa, xb) + dirs[e, 2]
                if hi < 0.0 or lo >= nx * h:
                    continue
                a = max(int(math.floor(lo / h)), 0)
                b = min(int(math.floor(hi / h)), last)
                # insertion by first column keeps the spans sorted
                j = n_spans
                while j > 0 and spans[j - 1, 0] > a:
                    spans[j, 0] = spans[j - 1, 0]
                    spans[j, 1] = spans[j - 1, 1]
                    j -= 1
                spans[j, 0] = a
                spans[j, 1] = b
                n_spans += 1
        pos = 0          # first column not yet counted
        ym = 0.5 * (y0 + y1)
        for j in range(n_spans + 1):
            a = spans[j, 0] if j < n_spans else last + 1
            b = spans[j, 1] if j < n_spans else last
            if a > pos:
                # cells pos..a-1 lie off every boundary ray: one sector, or none
                dx = 0.5 * (pos + a) * h - x
                dy = ym - y
                k = puck_sector(c * dx + s * dy, -s * dx + c * dy, edges, lookup, tiled)
                if k >= 0:
                    out[row, OBS_CONC + k] += row_prefix[cy, a] - row_prefix[cy, pos]
                    q0 = sorted_base[cy] + row_prefix[cy, pos]
                    q1 = sorted_base[cy] + row_prefix[cy, a]
                    sums[k, 0] += sorted_cum[q1, 0] - sorted_cum[q0, 0]
                    sums[k, 1] += sorted_cum[q1, 1] - sorted_cum[q0, 1]
            if b >= pos:
                if tiled:
                    n_listed = _list_run(cy, max(a, pos), b, sorted_base, row_prefix, listed,
                                         n_listed)
                else:
                    _resolve_run(cy, max(a, pos), b, x, y, c, s, edges, lookup, tiled,
                                 sorted_xy, sorted_base, row_prefix, sums, out, row)
                pos = b + 1
    if tiled:
        _count_listed(x, y, c, s, edges, lookup, sorted_xy, listed, n_listed, sums, out, row)
    write_bearings(x, y, c, s, sums, out, row)
