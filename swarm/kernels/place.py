"""Random placement of non-overlapping discs: robots' start poses and random pucks.

Discs are placed one after the other; each try draws a position (and, for a robot, a
heading) and is kept if it overlaps no wall, obstacle or earlier disc. The earlier
discs are kept in square cells of one overlap distance, so a try is tested against the
discs of its own and the eight neighbouring cells only: placing n discs is O(n), and
the decisions, hence the discs placed, are those of testing every earlier disc (a disc
outside those cells cannot overlap; testing more would reject nothing more).

The cells live in an open-addressed hash table of preallocated arrays (``DiscCells``),
so a sparse arena of many discs needs no dense grid and placing allocates nothing.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from swarm.kernels import rng
from swarm.kernels.collide import OVERLAP_EPS, obstacle_clearance, static_clearance

_EMPTY = np.int64(-(2 ** 63))          # a free slot of the cell table
_GOLDEN = np.uint64(0x9E3779B97F4A7C15)


class DiscCells(NamedTuple):
    """The placed discs by cell: ``keys`` and ``heads`` (slots of the table, a power of
    two at least twice the discs) and ``chain`` (per disc, the next disc of its cell)."""

    keys: np.ndarray
    heads: np.ndarray
    chain: np.ndarray


def disc_cells(n: int) -> DiscCells:
    """An empty table for up to ``n`` discs."""
    size = 16
    while size < 2 * n:
        size *= 2
    return DiscCells(np.full(size, _EMPTY, np.int64), np.full(size, -1, np.int64),
                     np.full(max(n, 1), -1, np.int64))


@njit(cache=True, _nrt=False)
def _slot(keys, key):
    """The slot of ``key``: where it is, else the free slot where it would go."""
    mask = np.uint64(keys.shape[0] - 1)
    h = (np.uint64(key) * _GOLDEN) >> np.uint64(32)
    k = h & mask
    while keys[k] != _EMPTY and keys[k] != key:
        k = (k + np.uint64(1)) & mask
    return k


@njit(cache=True, _nrt=False)
def _cell_of(v, cell):
    """The cell column (row) of coordinate v."""
    return np.int64(math.floor(v / cell))


@njit(cache=True, _nrt=False)
def _cell_key(cx, cy):
    return cx * np.int64(4294967296) + cy


@njit(cache=True, _nrt=False)
def _add(cells, i, x, y, cell):
    key = _cell_key(_cell_of(x, cell), _cell_of(y, cell))
    k = _slot(cells.keys, key)
    cells.keys[k] = key
    cells.chain[i] = cells.heads[k]
    cells.heads[k] = i


@njit(cache=True, _nrt=False)
def _overlaps(cells, x, y, cell, xy, robots, radius):
    """True if the disc at (x, y) overlaps an earlier one: robots closer than
    2 radius - OVERLAP_EPS (squared distances, as ``collide.disc_free``), pucks closer
    than 2 radius (``hypot``)."""
    cx = _cell_of(x, cell)
    cy = _cell_of(y, cell)
    lim = 2.0 * radius - OVERLAP_EPS
    lim2 = lim * lim
    for kx in range(cx - 1, cx + 2):
        for ky in range(cy - 1, cy + 2):
            key = _cell_key(kx, ky)
            k = _slot(cells.keys, key)
            if cells.keys[k] != key:
                continue
            j = cells.heads[k]
            while j >= 0:
                dx = x - xy[j, 0]
                dy = y - xy[j, 1]
                if robots:
                    if dx * dx + dy * dy < lim2:
                        return True
                elif math.hypot(dx, dy) < 2.0 * radius:
                    return True
                j = cells.chain[j]
    return False


@njit(cache=True, _nrt=False)
def _clear(x, y, robots, radius, width, height, circles, rects):
    """A robot clears walls and obstacles by radius - OVERLAP_EPS; a puck (drawn inside
    the walls) clears the obstacles by its radius."""
    if robots:
        return static_clearance(x, y, width, height, circles, rects) >= radius - OVERLAP_EPS
    return obstacle_clearance(x, y, circles, rects) >= radius


@njit(cache=True, _nrt=False)
def place_discs(seed, stream, robots, radius, width, height, circles, rects, tries, out,
                cells):
    """Random discs into ``out``: (n, 3) x, y, heading for robots, (n, 2) x, y for
    pucks. Try k of disc i draws ``3 d, 3 d + 1, 3 d + 2`` (robots: x, y, heading) or
    ``2 d, 2 d + 1`` (pucks: x, y) of ``stream`` for i, d counting every try, x in
    [radius, width - radius) and y likewise. Returns -1 when every disc is placed,
    else the disc that found no free place in ``tries`` tries."""
    per_try = 3 if robots else 2
    cell = 2.0 * radius
    draw = 0
    for i in range(out.shape[0]):
        placed = False
        for _ in range(tries):
            x = rng.uniform_range(seed, stream, i, 0, draw, radius, width - radius)
            y = rng.uniform_range(seed, stream, i, 0, draw + 1, radius, height - radius)
            th = rng.uniform_range(seed, stream, i, 0, draw + 2, -math.pi, math.pi) \
                if robots else 0.0
            draw += per_try
            if _clear(x, y, robots, radius, width, height, circles, rects) and \
                    not _overlaps(cells, x, y, cell, out, robots, radius):
                out[i, 0] = x
                out[i, 1] = y
                if robots:
                    out[i, 2] = th
                _add(cells, i, x, y, cell)
                placed = True
                break
        if not placed:
            return i
    return -1


@njit(cache=True, _nrt=False)
def first_overlap(poses, radius, width, height, circles, rects, cells):
    """The first robot of ``poses`` (x, y, heading rows) that overlaps a wall, an
    obstacle or an earlier robot, by the test of ``place_discs``; -1 if none."""
    cell = 2.0 * radius
    for i in range(poses.shape[0]):
        x = poses[i, 0]
        y = poses[i, 1]
        if not _clear(x, y, True, radius, width, height, circles, rects) or \
                _overlaps(cells, x, y, cell, poses, True, radius):
            return i
        _add(cells, i, x, y, cell)
    return -1
