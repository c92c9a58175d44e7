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
  test as the first method: both give identical counts. For five sectors that
  tile the front (the usual case) the grid is read edge by edge instead
  (``_grid_tiled``): per edge and row one prefix count and the edge's own cells,
  about a third of the instructions of the rows' runs between edges.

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
from swarm.kernels.grid import RANGE_SLACK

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
def _add_by_edges(lookup, g0, g1, g2, g3, g4, gx0, gx1, gx2, gx3, gx4, gy0, gy1, gy2, gy3, gy4,
                  sums, out, row):
    """Add to the five sectors' counts and fixed-point sums the totals of pucks in front
    (g0, gx0, gy0) and counter-clockwise of inner edges 1..4 (g1..g4, ...): sector
    lookup[j + 1] holds those past edge j but not past edge j + 1."""
    out[row, OBS_CONC + lookup[1]] += g0 - g1
    out[row, OBS_CONC + lookup[2]] += g1 - g2
    out[row, OBS_CONC + lookup[3]] += g2 - g3
    out[row, OBS_CONC + lookup[4]] += g3 - g4
    out[row, OBS_CONC + lookup[5]] += g4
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
    clear_sums(sums)
    _add_by_edges(lookup, g0, g1, g2, g3, g4, gx0, gx1, gx2, gx3, gx4, gy0, gy1, gy2, gy3, gy4,
                  sums, out, row)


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
        listed[np.uint64(n_listed)] = q   # >= 0: no fix-up for negative indices
        n_listed += 1
    return n_listed


@njit(cache=True, _nrt=False)
def _count_listed(x, y, c, s, edges, lookup, sorted_xy, listed, n_listed, sums, out, row):
    """Add the pucks ``listed[:n_listed]`` (indices into the cell-ordered positions) to
    their sectors, for five sectors that tile the front, by the brute-force method's
    arithmetic (``_counts_tiled``: the front test, each inner edge's flag, totals per
    edge) in one branch-free loop. The accumulators are integers, so the order of the
    pucks does not matter."""
    e1x, e1y = edges[1, 0], edges[1, 1]
    e2x, e2y = edges[2, 0], edges[2, 1]
    e3x, e3y = edges[3, 0], edges[3, 1]
    e4x, e4y = edges[4, 0], edges[4, 1]
    g0 = g1 = g2 = g3 = g4 = 0
    gx0 = gx1 = gx2 = gx3 = gx4 = 0
    gy0 = gy1 = gy2 = gy3 = gy4 = 0
    for a in range(n_listed):
        q = np.uint64(listed[a])   # >= 0: no fix-up for negative indices
        px = sorted_xy[q, 0]
        py = sorted_xy[q, 1]
        dx = px - x
        dy = py - y
        fx = c * dx + s * dy
        fy = -s * dx + c * dy
        ok = np.int64((fx > 0.0) | ((fx == 0.0) & (fy > 0.0)))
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
    _add_by_edges(lookup, g0, g1, g2, g3, g4, gx0, gx1, gx2, gx3, gx4, gy0, gy1, gy2, gy3, gy4,
                  sums, out, row)


@njit(cache=True, _nrt=False)
def _world_edge(edges, e, c, s):
    """World direction (ux, uy) of sector edge e of five sectors that tile the front.

    The outer edges bound the front test's half-plane, so their lines are taken as
    the robot's lateral axis exactly (the edge vectors can be a rounding off it):
    one of them points up and the other down, or both lie flat."""
    n_edges = edges.shape[0]
    ex = 0.0 if e == 0 or e == n_edges - 1 else edges[e, 0]
    ey = -1.0 if e == 0 else 1.0 if e == n_edges - 1 else edges[e, 1]
    return c * ex - s * ey, s * ex + c * ey


@njit(cache=True, _nrt=False)
def _bands_contiguous(edges, c, s):
    """True when the edges pointing up, and those pointing down, are consecutive
    edges (as they are, the edges spanning a half-turn and the inner ones 36 deg
    apart): ``_grid_tiled`` relies on it."""
    for sign in (1.0, -1.0):
        e0 = edges.shape[0]
        e1 = -1
        n = 0
        for e in range(edges.shape[0]):
            if sign * _world_edge(edges, e, c, s)[1] > 0.0:
                e0 = min(e0, e)
                e1 = max(e1, e)
                n += 1
        if n > 0 and e1 - e0 + 1 != n:
            return False
    return True


@njit(cache=True, _nrt=False)
def _edge_flags(c, s, ex, ey, edge, n_edges, sorted_xy, x, y, listed, n_listed):
    """Count and fixed-point sums of the pucks ``listed[:n_listed]`` that lie
    counter-clockwise of sector edge ``edge`` (direction (ex, ey) in the robot frame),
    by the brute-force method's own test: for an inner edge its cross product; for
    the two outer edges the front test (in front of edge 0, behind edge B - 1), which
    is the cross product with (0, -1), resp. (0, 1), exactly (0 * fy is 0, and 1 * fx
    is fx), except on the lateral axis itself, where the front test decides by fy."""
    outer = edge == 0 or edge == n_edges - 1
    first = edge == 0
    if outer:
        ex = 0.0
        ey = -1.0 if first else 1.0
    n = 0
    gx = 0
    gy = 0
    for t in range(n_listed):
        q = np.uint64(listed[t])   # >= 0: no fix-up for negative indices
        px = sorted_xy[q, 0]
        py = sorted_xy[q, 1]
        dx = px - x
        dy = py - y
        fx = c * dx + s * dy
        fy = -s * dx + c * dy
        cross = ex * fy - ey * fx
        f = cross > 0.0
        if outer and cross == 0.0:
            f = (fy > 0.0) == first
        k = np.int64(f)
        n += k
        gx += k * fixed(px)
        gy += k * fixed(py)
    return n, gx, gy


@njit(cache=True, _nrt=False)
def _edge_rows(x, y, slope, margin, up, c0, c1, h, inv_h, width, last, row_prefix, sorted_base,
               sorted_cum, listed):
    """One edge through rows c0..c1-1 of its band, outward from the robot: the count and
    fixed-point sums of the pucks in the cells wholly counter-clockwise of it (left of
    an edge pointing up, right of one pointing down), and the pucks of the cells it
    passes through, listed into ``listed`` (their number returned first). Once the
    edge has left the grid sideways it stays out in the rows further on, whose cells
    then all lie on one side of it: counted together.

    Every index here is >= 0: as unsigned integers, numba indexes without the fix-up
    for negative indices (about 8 % of a reading)."""
    n_listed = 0
    n = 0
    gx = 0
    gy = 0
    for i in range(c1 - c0):
        cy = c0 + i if up else c1 - 1 - i
        # the columns the edge passes through in this row, widened by the margin and
        # by RANGE_SLACK cells (the columns by the reciprocal side: a product)
        xa = x + (cy * h - y) * slope
        xb = xa + h * slope
        lo = min(xa, xb) - margin
        hi = max(xa, xb) + margin
        if hi < 0.0 or lo >= width:
            if (hi < 0.0) != up:    # the rest of the band is counter-clockwise of it
                q0 = sorted_base[np.uint64(cy if up else c0)]
                q1 = sorted_base[np.uint64(c1 if up else cy + 1)]
                n += q1 - q0
                gx += sorted_cum[np.uint64(q1), 0] - sorted_cum[np.uint64(q0), 0]
                gy += sorted_cum[np.uint64(q1), 1] - sorted_cum[np.uint64(q0), 1]
            break
        base = sorted_base[np.uint64(cy)]
        a = int(max(lo * inv_h - RANGE_SLACK, 0.0))
        b = int(min(hi * inv_h + RANGE_SLACK, float(last)))
        pa = base + row_prefix[np.uint64(cy), np.uint64(a)]
        pb = base + row_prefix[np.uint64(cy), np.uint64(b + 1)]
        for q in range(pa, pb):
            listed[np.uint64(n_listed)] = q
            n_listed += 1
        q0 = base if up else pb
        q1 = pa if up else sorted_base[np.uint64(cy + 1)]
        n += q1 - q0
        gx += sorted_cum[np.uint64(q1), 0] - sorted_cum[np.uint64(q0), 0]
        gy += sorted_cum[np.uint64(q1), 1] - sorted_cum[np.uint64(q0), 1]
    return n_listed, n, gx, gy


@njit(cache=True, _nrt=False)
def _apex_row(x, y, c, s, edges, lookup, cy, h, inv_h, width, last, row_prefix, sorted_base,
              sorted_cum, listed, n_listed, sums, out, row):
    """Row cy, one of the robot's own rows: every edge's line crosses it near the robot.
    The cells left of all the crossings (widened by the margin) lie in one sector, or
    behind, and so do those right of them: each piece is counted from the prefix counts,
    its sector found from its midpoint; the cells between are listed for
    ``_count_listed``. Returns the new number listed."""
    y0 = cy * h
    lo_all = x
    hi_all = x
    for e in range(edges.shape[0]):
        ux, uy = _world_edge(edges, e, c, s)
        if uy == 0.0:        # a line along the row: every cell puck by puck
            return _list_run(cy, 0, last, sorted_base, row_prefix, listed, n_listed)
        slope = ux / uy
        margin = MARGIN / abs(uy)
        xa = x + (y0 - y) * slope
        xb = xa + h * slope
        lo_all = min(lo_all, min(xa, xb) - margin)
        hi_all = max(hi_all, max(xa, xb) + margin)
    a = int(min(max(lo_all * inv_h - RANGE_SLACK, 0.0), float(last)))
    b = int(max(min(hi_all * inv_h + RANGE_SLACK, float(last)), 0.0))
    base = sorted_base[cy]
    ym = y0 + 0.5 * h - y
    for side in range(2):
        c0 = 0 if side == 0 else b + 1      # cells c0..c1-1, off every line
        c1 = a if side == 0 else last + 1
        if c1 > c0:
            dx = 0.5 * (c0 + c1) * h - x
            k = puck_sector(c * dx + s * ym, -s * dx + c * ym, edges, lookup, True)
            if k >= 0:
                q0 = base + row_prefix[cy, c0]
                q1 = base + row_prefix[cy, c1]
                out[row, OBS_CONC + k] += q1 - q0
                sums[k, 0] += sorted_cum[q1, 0] - sorted_cum[q0, 0]
                sums[k, 1] += sorted_cum[q1, 1] - sorted_cum[q0, 1]
    return _list_run(cy, a, b, sorted_base, row_prefix, listed, n_listed)


@njit(cache=True, _nrt=False)
def _grid_tiled(x, y, c, s, edges, lookup, nx, ny, h, inv_h, row_prefix, sorted_xy, sorted_base,
                sorted_cum, ccw, listed, sums, out, row):
    """``concentration_counts_grid`` for five sectors that tile the front.

    The rows above the robot are passed only by the edges that point up, the rows below
    only by those that point down; the robot's own rows, which every edge's line
    crosses, are read by ``_apex_row``. Each edge is followed on its own through the
    rows of its band: the pucks of the cells wholly counter-clockwise of it (left of an
    edge pointing up, right of one pointing down) are counted from the row's prefix
    counts, those of the cells it passes through (widened by ``MARGIN``) one by one by
    the brute-force method's test for that edge (``_edge_flags``). That gives, per edge,
    the band's pucks counter-clockwise of it, ``ccw[e]`` (count and fixed-point sums).
    Consecutive edges e and e + 1 bound sector ``lookup[e + 1]`` (the outermost
    "sectors", ``lookup[0]`` and ``lookup[B]``, are behind the robot), and in a band the
    pucks counter-clockwise of e + 1 are among those counter-clockwise of e, so with the
    band's edges e0..e1: sector lookup[e + 1] holds ccw[e] - ccw[e + 1] of the band's
    pucks (e0 <= e < e1), lookup[e1 + 1] holds ccw[e1] and lookup[e0] the rest. Every
    puck is classified as the brute-force method classifies it: off an edge's cells it
    lies more than MARGIN from that edge, where the test cannot round the other way.
    """
    n_edges = edges.shape[0]
    last = nx - 1
    width = nx * h
    # rows: below the robot [0, r_lo), its own [r_lo, r_hi), above it [r_hi, ny)
    r_lo = 0
    while r_lo < ny and (r_lo + 1) * h + APEX_PAD < y:
        r_lo += 1
    r_hi = r_lo
    while r_hi < ny and r_hi * h - APEX_PAD <= y:
        r_hi += 1
    n_listed = 0
    for cy in range(r_lo, r_hi):
        n_listed = _apex_row(x, y, c, s, edges, lookup, cy, h, inv_h, width, last, row_prefix,
                             sorted_base, sorted_cum, listed, n_listed, sums, out, row)
    _count_listed(x, y, c, s, edges, lookup, sorted_xy, listed, n_listed, sums, out, row)
    for band in range(2):
        up = band == 0
        c0 = r_hi if up else 0
        c1 = ny if up else r_lo
        e0 = n_edges
        e1 = -1
        for e in range(n_edges):
            ccw[e, 0] = 0
            ccw[e, 1] = 0
            ccw[e, 2] = 0
            ux, uy = _world_edge(edges, e, c, s)
            if (up and uy > 0.0) or (not up and uy < 0.0):
                e0 = min(e0, e)
                e1 = max(e1, e)
                n_listed, n, gx, gy = _edge_rows(x, y, ux / uy, MARGIN / abs(uy), up, c0, c1,
                                                 h, inv_h, width, last, row_prefix,
                                                 sorted_base, sorted_cum, listed)
                fn, fgx, fgy = _edge_flags(c, s, edges[e, 0], edges[e, 1], e, n_edges,
                                           sorted_xy, x, y, listed, n_listed)
                ccw[e, 0] = n + fn
                ccw[e, 1] = gx + fgx
                ccw[e, 2] = gy + fgy
        if e1 < 0:
            continue         # no edge passes the band: it lies behind the robot
        q0 = sorted_base[c0]
        q1 = sorted_base[c1]
        total_n = q1 - q0
        total_x = sorted_cum[q1, 0] - sorted_cum[q0, 0]
        total_y = sorted_cum[q1, 1] - sorted_cum[q0, 1]
        for e in range(e0 - 1, e1 + 1):
            k = lookup[e + 1]
            if k < 0:
                continue
            if e < e0:       # clockwise of e0
                dn = total_n - ccw[e0, 0]
                dx = total_x - ccw[e0, 1]
                dy = total_y - ccw[e0, 2]
            elif e == e1:    # counter-clockwise of e1
                dn = ccw[e1, 0]
                dx = ccw[e1, 1]
                dy = ccw[e1, 2]
            else:
                dn = ccw[e, 0] - ccw[e + 1, 0]
                dx = ccw[e, 1] - ccw[e + 1, 1]
                dy = ccw[e, 2] - ccw[e + 1, 2]
            out[row, OBS_CONC + k] += dn
            sums[k, 0] += dx
            sums[k, 1] += dy


@njit(cache=True, _nrt=False)
def concentration_counts_grid(x, y, c, s, edges, lookup, g_shape, g_cell, row_prefix, sorted_xy,
                              sorted_base, sorted_cum, dirs, spans, listed, sums, out, row):
    """Exact counts per sector from the puck grid (see the module docstring).

    Five sectors that tile the front (the usual case): edge by edge
    (``_grid_tiled``). Other layouts, row by row: in a band of cells above (below)
    the robot, only the boundary rays pointing up (down) pass, each through a few
    cells. Those cells are resolved puck by puck; every run of cells between them
    lies wholly in one sector (or in none), found from one point of the run, and is
    counted from the row's prefix counts (its coordinate sums from the running
    sums ``sorted_cum``). The robot's own row is resolved puck by puck. Each
    crossed cell is visited once, for all sectors together.

    dirs (B, 3) float64, spans (B, 3) int64, listed (n_pucks,) int32 and sums (5, 2)
    int64 are scratch buffers (B sector edges). The grid must hold every floor puck
    (no overflow) and its cell-ordered positions must be fresh
    (``grid.puck_grid_sort``).
    """
    nx = g_shape[0]
    ny = g_shape[1]
    h = g_cell[0]
    tiled = is_tiled(edges, lookup)
    if tiled and _bands_contiguous(edges, c, s):
        for k in range(N_SECTORS):
            out[row, OBS_CONC + k] = 0.0
        clear_sums(sums)
        _grid_tiled(x, y, c, s, edges, lookup, nx, ny, h, g_cell[1], row_prefix, sorted_xy,
                    sorted_base, sorted_cum, spans, listed, sums, out, row)
        write_bearings(x, y, c, s, sums, out, row)
        return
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
    last = nx - 1
    for cy in range(ny):
        y0 = cy * h
        y1 = y0 + h
        if y0 - APEX_PAD <= y <= y1 + APEX_PAD:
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
                _resolve_run(cy, max(a, pos), b, x, y, c, s, edges, lookup, tiled,
                             sorted_xy, sorted_base, row_prefix, sums, out, row)
                pos = b + 1
    write_bearings(x, y, c, s, sums, out, row)
