"""The gripper: a swept scoop, put down with stacking, settling piles, Beckers' release.

Geometry, in the robot frame (x ahead, y to the left, origin at the centre):
the U's mouth is the segment ``x = m``, ``|y| <= scoop_half`` with
``m = gripper_offset = R + r`` and ``scoop_half = scoop_width / 2 - r`` (the
puck must fit wholly). A held puck rides at the gripper point ``(m, 0)``.

Swept scoop [default]: during the move a world-fixed puck centre follows, in
the robot frame, a rotation about the instantaneous centre plus a translation;
its coordinates are rational in ``sigma = 2 tan(omega t / 2) / omega``, so the
time it crosses a line solves a quadratic (``kinematics.path_line_roots``;
exact, and well conditioned as omega -> 0). A floor puck is caught when its
centre crosses the mouth inwards during the translating part of the move
(``[0, move_time]``) and the robot drives forward (``v > 0``) [lit: Beckers'
robots push with the scoop, reversing leaves the pucks]; the first puck met wins
(earliest crossing, then the top of a stack, then the lowest index: never grid
order). A covered puck (a floor puck overlapping it lies higher) cannot be
scooped; the robot passes over it. A puck on the mouth line at the start of a
forward move (one just put down there) enters at once.

Tsankova mode [seed]: the sweep runs on ``GRIP_PICK`` with an empty gripper.
``GRIP_DROP`` puts the held puck down at the gripper point of the pose the
control period started from (where the controller decided), one level above the
highest floor puck it overlaps (centre distance < 2 r); a put-down whose disc
would cross a wall or a static obstacle is refused (the robot keeps its puck,
``EVENT_DROPS_REFUSED``).

Beckers mode [lit]: the scoop collects every puck it meets, up to ``capacity =
threshold - 1`` (several in one move if they come one after another); when one
more comes, all held pucks are put down in the scoop, at the gripper point of the
moment it came in (stacked on what they overlap; so where they land does not
depend on dt), or, when a puck's disc there would cross a
wall or an obstacle, on top of the puck that came in (a floor puck, so inside);
the sweep ends and ``grip_event`` is raised so the controller backs off and turns.

Piles settle [default]: when a puck is taken away, each floor puck that rested
above it takes level 1 + the highest level of the overlapping floor pucks below
it (0 if none), cascading upwards, lowest (level, index) first; so every floor
puck at level L > 0 overlaps one at level L - 1.
"""

import math

from numba import njit

from swarm.controller import CMD_GRIP, GRIP_DROP, GRIP_PICK
from swarm.kernels.collide import static_clearance
from swarm.kernels.grid import puck_grid_insert, puck_grid_remove, pucks_around
from swarm.kernels.kinematics import path_bound, path_line_roots, path_point, sigma_of_time
from swarm.params import MODE_BECKERS

EVENT_PICKUPS = 0
EVENT_DROPS = 1
EVENT_CLIPPED = 2
EVENT_RELEASES = 3
EVENT_DROPS_REFUSED = 4
N_EVENTS = 5
EVENT_NAMES = ("pickups", "drops", "clipped_moves", "releases", "drops_refused")



@njit(cache=True, _nrt=False)
def mouth_entry(x0, y0, v, omega, sigma_end, mouth_x, half):
    """sigma in [0, sigma_end] at which (x0, y0) enters the mouth, or inf.

    Entering: crossing x = mouth_x inwards (x decreasing) with |y| <= half.
    """
    best = math.inf
    k, s1, s2 = path_line_roots(x0, y0, v, omega, 1.0, 0.0, mouth_x)
    for j in range(k):
        s = s1 if j == 0 else s2
        if s < 0.0 or s > sigma_end or s >= best:
            continue
        x, y = path_point(x0, y0, v, omega, s)
        if abs(y) <= half and -v + omega * y < 0.0:
            best = s
    return best


@njit(cache=True, _nrt=False, inline='always')
def is_covered(q, wp, pucks, pgrid, buf):
    """A floor puck overlapping q lies higher than q (buf: scratch for the query)."""
    puck_xy = pucks.xy
    puck_level = pucks.level
    stack_dist = wp.stack_dist
    n_near = pucks_around(puck_xy[q, 0], puck_xy[q, 1], stack_dist, pgrid, buf)
    lim2 = stack_dist * stack_dist
    for a in range(n_near):
        o = buf[a]
        if o == q or puck_level[o] <= puck_level[q]:
            continue
        dx = puck_xy[o, 0] - puck_xy[q, 0]
        dy = puck_xy[o, 1] - puck_xy[q, 1]
        if dx * dx + dy * dy < lim2:
            return True
    return False


@njit(cache=True, _nrt=False, inline='always')
def first_entry(x, y, c, s, v, omega, T, sigma_min, wp, pucks, pgrid, near, n_near, buf):
    """(puck, sigma) of the first uncovered candidate to enter the mouth at sigma >= sigma_min.

    (x, y, c, s) is the pose at the start of the move, T its translating time.
    Ties: higher level, then lower index. (-1, inf) if none. buf: scratch.
    """
    puck_xy = pucks.xy
    puck_level = pucks.level
    best = -1
    best_s = math.inf
    best_level = -1
    m = wp.gripper_offset
    half = wp.scoop_half
    sigma_end = -1.0   # computed when a candidate can reach the mouth
    for a in range(n_near):
        q = near[a]
        dx = puck_xy[q, 0] - x
        dy = puck_xy[q, 1] - y
        x0 = c * dx + s * dy
        y0 = -s * dx + c * dy
        reach = path_bound(x0, y0, v, omega, T)
        if abs(x0 - m) > reach or abs(y0) > half + reach:
            continue
        if sigma_end < 0.0:
            sigma_end = sigma_of_time(omega, T)
        sq = mouth_entry(x0, y0, v, omega, sigma_end, m, half)
        if sq < sigma_min or sq == math.inf:
            continue
        lv = puck_level[q]
        if best >= 0 and (sq > best_s or (sq == best_s and (lv < best_level or (
                lv == best_level and q > best)))):
            continue
        if is_covered(q, wp, pucks, pgrid, buf):
            continue
        best, best_s, best_level = q, sq, lv
    return best, best_s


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
def _queue_above(x, y, level, wp, pucks, pgrid, near, queue, n_queue):
    """Add to the queue the floor pucks overlapping (x, y) that lie above ``level``."""
    n_near = pucks_around(x, y, wp.stack_dist, pgrid, near)
    lim2 = wp.stack_dist * wp.stack_dist
    for a in range(n_near):
        o = near[a]
        if pucks.level[o] <= level:
            continue
        dx = pucks.xy[o, 0] - x
        dy = pucks.xy[o, 1] - y
        if dx * dx + dy * dy >= lim2:
            continue
        seen = False
        for b in range(n_queue):
            if queue[b] == o:
                seen = True
                break
        if not seen:
            queue[n_queue] = o
            n_queue += 1
    return n_queue


@njit(cache=True, _nrt=False)
def settle(x, y, level, wp, pucks, pgrid, near, queue):
    """Let the pucks above a puck removed from (x, y, level) settle (cascading upwards).

    Lowest (level, index) first, so the result never depends on grid order; a
    queued puck's level can only fall, and only pucks above it can follow.
    queue (n_pucks,) is scratch.
    """
    n_queue = _queue_above(x, y, level, wp, pucks, pgrid, near, queue, 0)
    lim2 = wp.stack_dist * wp.stack_dist
    lv = pucks.level
    pxy = pucks.xy
    while n_queue > 0:
        k = 0
        for b in range(1, n_queue):
            qb = queue[b]
            qk = queue[k]
            if lv[qb] < lv[qk] or (lv[qb] == lv[qk] and qb < qk):
                k = b
        p = queue[k]
        n_queue -= 1
        queue[k] = queue[n_queue]
        n_near = pucks_around(pxy[p, 0], pxy[p, 1], wp.stack_dist, pgrid, near)
        top = -1
        for a in range(n_near):
            o = near[a]
            if o == p or lv[o] >= lv[p] or lv[o] <= top:
                continue
            dx = pxy[o, 0] - pxy[p, 0]
            dy = pxy[o, 1] - pxy[p, 1]
            if dx * dx + dy * dy < lim2:
                top = lv[o]
        if top + 1 < lv[p]:
            old = lv[p]
            lv[p] = top + 1
            n_queue = _queue_above(pxy[p, 0], pxy[p, 1], old, wp, pucks, pgrid, near, queue,
                                   n_queue)


@njit(cache=True, _nrt=False)
def _pick(i, q, wp, robots, pucks, pgrid, near, queue):
    x = pucks.xy[q, 0]
    y = pucks.xy[q, 1]
    level = pucks.level[q]
    puck_grid_remove(pgrid.counts, pgrid.items, pgrid.slot, pgrid.extra, pgrid.shape,
                     pgrid.row_prefix, q)
    pucks.holder[q] = i
    pucks.level[q] = 0
    robots.held[i, robots.holding[i]] = q
    robots.holding[i] += 1
    settle(x, y, level, wp, pucks, pgrid, near, queue)


@njit(cache=True, _nrt=False)
def _put_down_all(i, gx, gy, wp, robots, pucks, pgrid, near):
    """Every held puck down at (gx, gy), each on top of what it overlaps."""
    for a in range(robots.holding[i]):
        q = robots.held[i, a]
        n_near = pucks_around(gx, gy, wp.stack_dist, pgrid, near)
        lvl = stack_level(gx, gy, wp.stack_dist, pucks.xy, pucks.level, near, n_near)
        pucks.holder[q] = -1
        pucks.level[q] = lvl
        pucks.xy[q, 0] = gx
        pucks.xy[q, 1] = gy
        puck_grid_insert(pgrid.counts, pgrid.items, pgrid.slot, pgrid.extra, pgrid.shape,
                         pgrid.cell, pgrid.row_prefix, q, gx, gy)
        robots.held[i, a] = -1
    robots.holding[i] = 0


@njit(cache=True, _nrt=False, inline='always')
def _sweep(i, beckers, cap, wp, robots, pucks, obst, pgrid, events, near, queue):
    """The scoop along robot i's last move: pick-ups, and Beckers' release."""
    T = robots.move_time[i]
    v = robots.v[i]
    if not (v > 0.0 and T > 0.0):
        return
    w = robots.omega[i]
    x = robots.start_xy[i, 0]
    y = robots.start_xy[i, 1]
    c = robots.start_cs[i, 0]
    s = robots.start_cs[i, 1]
    m = wp.gripper_offset
    reach = T * math.sqrt(v * v + m * m * w * w) + wp.scoop_half
    gx0 = x + m * c
    gy0 = y + m * s
    sigma_min = 0.0
    while True:
        n_near = pucks_around(gx0, gy0, reach, pgrid, near)
        q, sq = first_entry(x, y, c, s, v, w, T, sigma_min, wp, pucks, pgrid, near, n_near,
                            queue)
        if q < 0:
            return
        if robots.holding[i] < cap:
            _pick(i, q, wp, robots, pucks, pgrid, near, queue)
            events[EVENT_PICKUPS] += 1
            if not beckers:
                return
            sigma_min = sq
        else:  # Beckers: one more than the scoop holds -> leave them all in the scoop,
            # where the gripper point was when q came in (q on the mouth line, off the
            # axis by its robot-frame y then; the heading turned by 2 atan(omega sigma / 2))
            qx = pucks.xy[q, 0]
            qy = pucks.xy[q, 1]
            _, yq = path_point(c * (qx - x) + s * (qy - y), -s * (qx - x) + c * (qy - y),
                               v, w, sq)
            h = 0.5 * w * sq
            den = 1.0 + h * h
            cd = (1.0 - h * h) / den
            sd = 2.0 * h / den
            gx = qx + yq * (s * cd + c * sd)
            gy = qy - yq * (c * cd - s * sd)
            if static_clearance(gx, gy, wp.width, wp.height, obst.circles,
                                obst.rects) < wp.r_puck:
                gx = pucks.xy[q, 0]   # the scoop pokes through a wall or an obstacle:
                gy = pucks.xy[q, 1]   # on the puck that came in (a floor puck: legal)
            _put_down_all(i, gx, gy, wp, robots, pucks, pgrid, near)
            robots.grip_event[i] = 1
            events[EVENT_RELEASES] += 1
            events[EVENT_DROPS] += 1
            return


@njit(cache=True, _nrt=False, inline='always')
def grip_all(wp, robots, pucks, obst, pgrid, cmd, events, near, queue, fresh):
    """The 'grip' stage for every robot in index order; held pucks ride at the gripper.

    The commands are held over the control period: a pick sweeps every step until a
    puck is caught, a drop happens once, at the pose the period started from.
    ``fresh``: the first step of a control period, when ``grip_event`` restarts; after
    a Beckers release the scoop stays idle until the next period, when the controller
    has seen it.
    near (n_pucks,) and queue (n_pucks,) are scratch buffers.
    """
    beckers = wp.gripper_mode == MODE_BECKERS
    cap = int(wp.capacity)
    xy = robots.xy
    cs = robots.cs
    holding = robots.holding
    held = robots.held
    puck_xy = pucks.xy
    for i in range(xy.shape[0]):
        if fresh:
            robots.grip_event[i] = 0
        if (beckers and robots.grip_event[i] == 0) or \
                (not beckers and cmd[i, CMD_GRIP] == GRIP_PICK and holding[i] < cap):
            _sweep(i, beckers, cap, wp, robots, pucks, obst, pgrid, events, near, queue)
        if fresh and not beckers and cmd[i, CMD_GRIP] == GRIP_DROP and holding[i] > 0:
            # at the gripper point of the pose the controller decided at (the period's
            # start), not of the end of the first move: the puck lands where it was sensed
            dx = robots.period_xy[i, 0] + wp.gripper_offset * robots.period_cs[i, 0]
            dy = robots.period_xy[i, 1] + wp.gripper_offset * robots.period_cs[i, 1]
            if static_clearance(dx, dy, wp.width, wp.height, obst.circles,
                                obst.rects) >= wp.r_puck:
                _put_down_all(i, dx, dy, wp, robots, pucks, pgrid, near)
                events[EVENT_DROPS] += 1
            else:
                events[EVENT_DROPS_REFUSED] += 1
        gx = xy[i, 0] + wp.gripper_offset * cs[i, 0]
        gy = xy[i, 1] + wp.gripper_offset * cs[i, 1]
        for a in range(holding[i]):
            q = held[i, a]
            puck_xy[q, 0] = gx
            puck_xy[q, 1] = gy
