"""Naive twins of the fast kernels: obvious O(n^2) or trigonometric versions.

They share no code with ``swarm.kernels``; the fast kernels must match them
exactly on small worlds.
"""

from __future__ import annotations

import math
from collections import deque

import numpy as np

SECTOR_CENTRES_DEG = (72.0, 36.0, 0.0, -36.0, -72.0)


def clusters_bfs(xy: np.ndarray, holder: np.ndarray, dist: float) -> np.ndarray:
    """Labels by breadth-first search over all pairs; clusters numbered by lowest index."""
    p = len(xy)
    labels = np.full(p, -1)
    n = 0
    for start in range(p):
        if holder[start] >= 0 or labels[start] >= 0:
            continue
        labels[start] = n
        queue = deque([start])
        while queue:
            a = queue.popleft()
            for b in range(p):
                if holder[b] < 0 and labels[b] < 0 and math.dist(xy[a], xy[b]) <= dist:
                    labels[b] = n
                    queue.append(b)
        n += 1
    return labels


def sector_counts_atan2(x: float, y: float, theta: float, xy: np.ndarray, holder: np.ndarray,
                        half_deg: float = 18.0) -> np.ndarray:
    """Floor pucks per sector from bearings: sector k holds bearings in (c_k - h, c_k + h]."""
    counts = np.zeros(5)
    for (px, py), h in zip(xy, holder, strict=True):
        if h >= 0 or (px == x and py == y):  # held, or under the robot's centre: no bearing
            continue
        b = math.degrees(math.atan2(py - y, px - x) - theta)
        b = (b + 180.0) % 360.0 - 180.0
        for k, c in enumerate(SECTOR_CENTRES_DEG):
            if c - half_deg < b <= c + half_deg:
                counts[k] += 1
                break
    return counts


def sector_centroids_atan2(x: float, y: float, theta: float, xy: np.ndarray, holder: np.ndarray,
                           half_deg: float = 18.0) -> tuple[np.ndarray, np.ndarray]:
    """Bearing (rad, relative to theta, in (-pi, pi]) and distance (m) of the mean position
    of each sector's floor pucks, sectors as in ``sector_counts_atan2``; 0 where empty."""
    members: list[list[tuple[float, float]]] = [[] for _ in range(5)]
    for (px, py), h in zip(xy, holder, strict=True):
        if h >= 0 or (px == x and py == y):
            continue
        b = math.degrees(math.atan2(py - y, px - x) - theta)
        b = (b + 180.0) % 360.0 - 180.0
        for k, c in enumerate(SECTOR_CENTRES_DEG):
            if c - half_deg < b <= c + half_deg:
                members[k].append((px, py))
                break
    bearing = np.zeros(5)
    distance = np.zeros(5)
    for k, pts in enumerate(members):
        if pts:
            mx, my = np.mean(np.array(pts), axis=0)
            a = math.atan2(my - y, mx - x) - theta
            bearing[k] = math.atan2(math.sin(a), math.cos(a))
            distance[k] = math.hypot(mx - x, my - y)
    return bearing, distance


def disc_in_sector_polar(x: float, y: float, theta: float, reach: float, cx: float, cy: float,
                         cr: float, half_deg: float = 18.0) -> list[float]:
    """IR bits of a disc (cx, cy, cr) for a robot at (x, y, theta): sector k is hit when the
    disc's centre lies within cr of the circular sector of radius ``reach`` between bearings
    c_k - h and c_k + h. Distances from angles: the radial gap when the centre's bearing is
    inside the sector, else the nearer of the two edge segments."""
    d = math.hypot(cx - x, cy - y)
    bits = []
    for c in SECTOR_CENTRES_DEG:
        rel = math.degrees(math.atan2(cy - y, cx - x) - theta) - c
        rel = (rel + 180.0) % 360.0 - 180.0
        if abs(rel) <= half_deg:
            gap = max(0.0, d - reach)
        else:
            gap = math.inf
            for edge in (c - half_deg, c + half_deg):
                a = theta + math.radians(edge)
                along = min(max((cx - x) * math.cos(a) + (cy - y) * math.sin(a), 0.0), reach)
                gap = min(gap, math.hypot(cx - x - along * math.cos(a),
                                          cy - y - along * math.sin(a)))
        bits.append(1.0 if gap <= cr else 0.0)
    return bits
