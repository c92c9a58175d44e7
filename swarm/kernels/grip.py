"""The gripper: scoop, put down with stacking, and Beckers' threshold release.

Tsankova mode [seed]: a floor puck is scooped on a ``GRIP_PICK`` command only
when its centre lies within ``scoop_radius`` of the gripper point (it fits the
U); a puck only partly inside is neither scooped nor pushed, the robot passes
over it. ``GRIP_DROP`` puts the held puck down at the gripper point, on empty
floor or on top of other pucks: its level is one above the highest floor puck
it overlaps (centre distance < 2 r).

Beckers mode [lit]: the scoop collects pucks by itself up to ``capacity =
threshold - 1``; when one more fits, it leaves all of them there (stacked on
the one that entered) and raises ``grip_event`` so the controller backs off
and turns.

Among several scoopable pucks the top of a stack wins, then the nearest, then
the lowest index, so the choice never depends on grid order.
"""

import math

from numba import njit

from controllers.api import CMD_GRIP, GRIP_DROP, GRIP_PICK
from swarm.kernels.grid import puck_grid_insert, puck_grid_remove, pucks_around
from swarm.params import MODE_BECKERS

EVENT_PICKUPS = 0
EVENT_DROPS = 1
EVENT_CLIPPED = 2
EVENT_RELEASES = 3
N_EVENTS = 4


@njit(cache=True, _nrt=False)
def _better(q, d2, level, best, best_d2, best_level):
    if best < 0 or level > best_level:
        return True
    if level < best_level:
        return False
    return d2 < best_d2 or (d2 == best_d2 and q < best)


@njit(cache=True, _nrt=False)
def find_scoopable(gx, gy, scoop_radius, puck_xy, puck_level, near, n_near):
    """The candidate puck (of ``near[:n_near]``) that fits the gripper at (gx, gy), or -1."""
    lim2 = scoop_radius * scoop_radius
    best = -1
    best_d2 = math.inf
    best_level = -1
    for a in range(n_near):
        q = near[a]
        dx = puck_xy[q, 0] - gx
        dy = puck_xy[q, 1] - gy
        d2 = dx * dx + dy * dy
        if d2 <= lim2 and _better(q, d2, puck_level[q], best, best_d2, best_level):
            best, best_d2, best_level = q, d2, puck_level[q]
    return best


@njit(cache=True, _nrt=False)
def stack_level(gx, gy, stack_dist, puck_xy, puck_level, near, n_near):
    """Level a puck put down at (gx, gy) takes: 1 + top of the pucks it overlaps, or 0."""
    lim2 = stack_dist * stack_dist
    top = -1
    for a in range(n_near):
        q = near[a]
        dx = puck_xy[q, 0] - gx
        dy = puck_xy[q, 1] - gy
        if dx * dx + dy * dy < lim2 and puck_level[q] > top:
            top = puck_level[q]
    return top + 1


@njit(cache=True, _nrt=False)
def _pick(i, q, gx, gy, robots, pucks, pgrid):
    puck_grid_remove(pgrid.counts, pgrid.items, pgrid.slot, pgrid.shape, pgrid.row_prefix, q)
    pucks.holder[q] = i
    pucks.level[q] = 0
    pucks.xy[q, 0] = gx
    pucks.xy[q, 1] = gy
    robots.held[i, robots.holding[i]] = q
    robots.holding[i] += 1


@njit(cache=True, _nrt=False)
def _drop_all(i, gx, gy, wp, robots, pucks, pgrid, near):
    for a in range(robots.holding[i]):
        q = robots.held[i, a]
        n_near = pucks_around(gx, gy, wp.stack_dist, pucks.holder, pgrid.counts, pgrid.items,
                              pgrid.shape, pgrid.cell, near)
        lvl = stack_level(gx, gy, wp.stack_dist, pucks.xy, pucks.level, near, n_near)
        pucks.holder[q] = -1
        pucks.level[q] = lvl
        pucks.xy[q, 0] = gx
        pucks.xy[q, 1] = gy
        puck_grid_insert(pgrid.counts, pgrid.items, pgrid.slot, pgrid.shape, pgrid.cell,
                         pgrid.row_prefix, q, gx, gy)
        robots.held[i, a] = -1
    robots.holding[i] = 0


@njit(cache=True, _nrt=False)
def grip_all(wp, robots, pucks, pgrid, cmd, events, near):
    """The 'grip' stage for every robot in index order; held pucks ride at the gripper.

    near (n_pucks,) is a scratch buffer for candidate pucks.
    """
    beckers = wp.gripper_mode == MODE_BECKERS
    cap = int(wp.capacity)
    xy = robots.xy
    cs = robots.cs
    holding = robots.holding
    held = robots.held
    grip_event = robots.grip_event
    puck_xy = pucks.xy
    level = pucks.level
    holder = pucks.holder
    g_counts = pgrid.counts
    g_items = pgrid.items
    g_shape = pgrid.shape
    g_cell = pgrid.cell
    for i in range(xy.shape[0]):
        gx = xy[i, 0] + wp.gripper_offset * cs[i, 0]
        gy = xy[i, 1] + wp.gripper_offset * cs[i, 1]
        grip_event[i] = 0
        want = beckers or (cmd[i, CMD_GRIP] == GRIP_PICK and holding[i] < cap)
        if want:
            n_near = pucks_around(gx, gy, wp.scoop_radius, holder, g_counts, g_items, g_shape,
                                  g_cell, near)
            q = find_scoopable(gx, gy, wp.scoop_radius, puck_xy, level, near, n_near)
            if q >= 0:
                if holding[i] < cap:
                    _pick(i, q, gx, gy, robots, pucks, pgrid)
                    events[EVENT_PICKUPS] += 1
                else:  # Beckers: one more than the scoop holds -> leave them all here
                    _drop_all(i, gx, gy, wp, robots, pucks, pgrid, near)
                    grip_event[i] = 1
                    events[EVENT_RELEASES] += 1
                    events[EVENT_DROPS] += 1
        elif not beckers and cmd[i, CMD_GRIP] == GRIP_DROP and holding[i] > 0:
            _drop_all(i, gx, gy, wp, robots, pucks, pgrid, near)
            events[EVENT_DROPS] += 1
        for a in range(holding[i]):
            q = held[i, a]
            puck_xy[q, 0] = gx
            puck_xy[q, 1] = gy
