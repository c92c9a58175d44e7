"""A stand-in for ``swarm.run`` with the same result attributes (ENGINE_API.md).

Clusters merge at a controller-dependent rate, rich-get-richer, with draws
from the counter-based generator, so results depend only on (scenario,
controller, seed). The controller ``explode`` raises, ``slow_explode`` raises
only for odd seeds.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from swarm.kernels.rng import uniform
from swarm.scenario import puck_layout_points

RATES = {"random_walk": 1, "concentration": 2, "immune": 2, "immune_amygdala": 4,
         "immune_amygdala_advisor": 4}


class Cluster(NamedTuple):
    size: int
    cx: float
    cy: float


class Records:
    def __init__(self, **arrays):
        for k, v in arrays.items():
            setattr(self, k, v)

    def clusters(self, i):
        lab, xy = self.puck_cluster[i], self.puck_xy[i]
        out = []
        for c in range(int(self.n_clusters[i])):
            m = lab == c
            out.append(Cluster(int(m.sum()), float(xy[m, 0].mean()), float(xy[m, 1].mean())))
        return sorted(out, key=lambda c: (-c.size,))


class Result:
    pass


def run(scenario, controller, seed=0, controller_params=None):
    if controller == "explode" or (controller == "slow_explode" and seed % 2):
        raise RuntimeError(f"controller {controller!r} failed at robot 0, step 3")
    pts = puck_layout_points(scenario)
    xy0 = np.array(pts if pts is not None else [(0.5, 0.5)] * scenario.pucks.count,
                   float).reshape(-1, 2)
    p = len(xy0)
    if p == 0:
        return _navigate(scenario, controller, seed)
    n = scenario.robots.count
    rate = RATES.get(controller, 1) * (1 + (seed % 3 == 0))
    owner = np.arange(p)
    dt_rec = scenario.time.record_every_s
    limit = scenario.time.limit_s
    times, owners = [], []
    draw = 0
    k = 0
    while True:
        times.append(k * dt_rec)
        owners.append(owner.copy())
        roots = np.unique(owner)
        if roots.size == 1 or (k + 1) * dt_rec > limit:
            break
        for _ in range(rate):
            roots = np.unique(owner)
            if roots.size == 1:
                break
            sizes = np.array([(owner == r).sum() for r in roots], float)
            ua = uniform(seed, 250, -1, k, draw)
            ub = uniform(seed, 251, -1, k, draw)
            draw += 1
            a = roots[min(int(np.searchsorted(np.cumsum(sizes / sizes.sum()), ua)),
                          roots.size - 1)]
            others = roots[roots != a]
            b = others[int(ub * others.size)]
            owner[owner == b] = a
        k += 1
    K = len(times)
    labels = np.empty((K, p), np.int64)
    pxy = np.empty((K, p, 2))
    for i, own in enumerate(owners):
        roots = np.unique(own)
        sizes = np.array([(own == r).sum() for r in roots])
        order = sorted(range(roots.size), key=lambda j: (-sizes[j], roots[j]))
        rank = {roots[j]: c for c, j in enumerate(order)}
        labels[i] = [rank[o] for o in own]
        pxy[i] = xy0[own] + 0.02 * np.stack([np.cos(np.arange(p)), np.sin(np.arange(p))], 1)
    done = np.unique(owners[-1]).size == 1
    res = Result()
    res.seed, res.controller, res.n_steps = seed, controller, int(times[-1] / scenario.time.dt)
    res.censored = not done
    res.foraging_time_s = times[-1] if done else math.nan
    res.foraging_time_min = res.foraging_time_s / 60
    ang = np.array([[uniform(seed, 252, r, i, 0) * 6.28 for r in range(n)] for i in range(K)])
    res.records = Records(
        time_s=np.array(times, float), n_clusters=labels.max(axis=1) + 1,
        largest=np.array([np.bincount(lab).max() for lab in labels], np.int64),
        n_held=np.zeros(K, np.int64),
        robot_xy=0.2 + 0.1 * np.stack([np.cos(ang), np.sin(ang)], -1),
        robot_theta=ang, puck_xy=pxy, puck_level=np.zeros((K, p), np.int64),
        puck_holder=np.full((K, p), -1, np.int64), puck_cluster=labels)
    res.events = {"pickups": k * rate, "drops": k * rate, "clipped": 0}
    return res


def _navigate(scenario, controller, seed):
    """No pucks: the robot drives straight at the goal (faster for 'immune_amygdala')."""
    n = scenario.robots.count
    x0, y0, _ = (scenario.robots.start_poses or [[0.1, 0.1, 0.0]])[0]
    g = scenario.goal
    speed = 0.05 if controller == "immune_amygdala" else 0.03 + 0.001 * (seed % 5)
    dt_rec, limit = scenario.time.record_every_s, scenario.time.limit_s
    times = np.arange(0.0, limit + 1e-9, dt_rec)
    d0 = math.hypot(g.x - x0, g.y - y0)
    frac = np.minimum(1.0, speed * times / d0)
    xy = np.stack([x0 + frac * (g.x - x0), y0 + frac * (g.y - y0)], 1)
    K = times.size
    res = Result()
    res.seed, res.controller, res.n_steps = seed, controller, int(limit / scenario.time.dt)
    res.censored, res.foraging_time_s, res.foraging_time_min = True, math.nan, math.nan
    res.records = Records(
        time_s=times, n_clusters=np.zeros(K, np.int64), largest=np.zeros(K, np.int64),
        n_held=np.zeros(K, np.int64), robot_xy=np.repeat(xy[:, None, :], n, 1),
        robot_theta=np.zeros((K, n)), puck_xy=np.zeros((K, 0, 2)),
        puck_level=np.zeros((K, 0), np.int64), puck_holder=np.zeros((K, 0), np.int64),
        puck_cluster=np.zeros((K, 0), np.int64))
    res.events = {"pickups": 0, "drops": 0, "clipped": 0}
    return res


def slow_run(scenario, controller, seed=0, controller_params=None):
    """``run`` after a pause, so a test can kill a study between runs."""
    import time

    time.sleep(0.3)
    return run(scenario, controller, seed, controller_params)
