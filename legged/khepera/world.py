"""Compiled Khepera world: IR sensing, gripper mechanics and one whole episode.

State of one episode (struct of arrays, all owned by ``run_episode``):
pose ``(x, y, theta)``; ``arm`` (0 down, 1 up) and ``grip`` (0 open, 1 closed),
each with a target and a travel timer; ``holding`` (object index or -1);
``obj_xy (n, 2)``; ``obj_state (n,)`` (``ON_FLOOR``, ``HELD``, ``OUTSIDE``).
The arena is ``[0, arena_w] x [0, arena_h]``.

One control step, in this order:

    sense    6 IR readings + barrier                 read_ir, barrier_object
    decide   IHU forward step (legged.ihu)           ihu_forward
    grip     arm/gripper commands start or continue a movement (travel_step);
             a movement that ends changes the arm/gripper state -> grasp or
             release (actuate_gripper)
    move     wheels (+ actuator noise) -> (v, omega), clipped against walls and
             floor objects (legged.khepera.geometry.clip_move); the held object follows
    score    signed forward motion, coverage cells, wall touches, objects lifted
             (fitness formulas: robot.py)

Sensor model [default]: an IR sensor sits on the body edge at its angle and
casts one ray along it; reading = max(0, 1 - d / ir_range) for the nearest wall
or floor object at distance d, plus N(0, ir_noise^2) noise (``ir_noise`` drawn
per episode, legged.conditions; stream ``STREAM_SENSOR_NOISE``, robot = sensor
index, step = control step), clipped to [0, 1]. Held and removed objects are
invisible. The barrier reads 1 while an object is held, or, with the arm down,
while a floor object's centre lies within ``grip_tol * r_object`` of the
gripper point (``radius + r_object`` ahead of the centre).

Actuators [default]: wheel command = clip(y + N(0, act_noise^2), -1, 1) * v_max
(stream ``legged.conditions.STREAM_ACTUATOR_NOISE``, robot = wheel 0/1). The
arm and the gripper are binary with a travel time: a command (IHU output > 0:
up / closed) that differs from the current target starts a movement of
``travel_steps(arm_time)`` / ``travel_steps(grip_time)`` control steps, during
which further commands are ignored; the state changes when the movement ends.
Their IHUs read their position, -1 .. +1, linear during a movement.

Gripper [default]: the gripper finishing to close with the arm down while the
barrier sees a floor object grasps it; finishing to open while holding
releases it: with the arm up and the gripper point within ``r_object +
release_margin`` of a wall the object is put outside [seed], otherwise it is
put on the floor at the gripper point (clamped inside the arena). A floor
object overlapping the body (only after such a clamped drop) is not an
obstacle until the robot leaves it.
"""

import math

import numpy as np
from numba import njit

from legged.conditions import STREAM_ACTUATOR_NOISE
from legged.ihu import ihu_forward
from legged.khepera.geometry import clip_move
from swarm.kernels import rng
from swarm.kernels.collide import ray_box_exit
from swarm.kernels.kinematics import differential_drive

ON_FLOOR = 0
HELD = 1
OUTSIDE = 2
EV_NONE = 0
EV_GRASP = 1
EV_DROP = 2
EV_OUTSIDE = 3
PLACE_TRIES = 1000

# stats vector written by run_episode
(S_MOTION, S_SENSED, S_GRASPED, S_OUTSIDE, S_TOUCH, S_GRASPS, S_DROPS, S_LIFTED,
 S_HOLDING, S_COVERAGE) = range(10)
N_STATS = 10


@njit(cache=True)
def ray_distance(ox, oy, dx, dy, width, height, obj_xy, obj_state, r_obj):
    """Distance along the unit ray (dx, dy) from (ox, oy) to the first wall or floor object."""
    t = ray_box_exit(ox, oy, dx, dy, width, height)
    for k in range(obj_xy.shape[0]):
        if obj_state[k] != ON_FLOOR:
            continue
        ex = ox - obj_xy[k, 0]
        ey = oy - obj_xy[k, 1]
        b = dx * ex + dy * ey
        c = ex * ex + ey * ey - r_obj * r_obj
        if c <= 0.0:          # the sensor is inside the object
            return 0.0
        disc = b * b - c
        if disc < 0.0 or b > 0.0:   # misses, or the object is behind the sensor
            continue
        tk = -b - math.sqrt(disc)
        if tk < t:
            t = tk
    return t


@njit(cache=True)
def read_ir(x, y, theta, angles, obj_xy, obj_state, p, seed, step, noise_sd, out):
    """The 6 IR readings in [0, 1] into ``out``, noise s.d. ``noise_sd`` (module docstring)."""
    for s in range(angles.shape[0]):
        a = theta + angles[s]
        ca = math.cos(a)
        sa = math.sin(a)
        d = ray_distance(x + p.radius * ca, y + p.radius * sa, ca, sa, p.arena_w, p.arena_h,
                         obj_xy, obj_state, p.r_object)
        r = 1.0 - d / p.ir_range if d < p.ir_range else 0.0
        if noise_sd > 0.0:
            r += noise_sd * rng.normal(seed, rng.STREAM_SENSOR_NOISE, s, step, 0)
        out[s] = min(1.0, max(0.0, r))


@njit(cache=True)
def barrier_object(x, y, theta, arm, holding, obj_xy, obj_state, p):
    """Object breaking the barrier: the held one, else (arm down) a floor object, else -1."""
    if holding >= 0:
        return holding
    if arm != 0:
        return -1
    off = p.radius + p.r_object
    gx = x + off * math.cos(theta)
    gy = y + off * math.sin(theta)
    lim = p.grip_tol * p.r_object
    best = -1
    best_d = math.inf
    for k in range(obj_xy.shape[0]):
        if obj_state[k] != ON_FLOOR:
            continue
        d = math.hypot(obj_xy[k, 0] - gx, obj_xy[k, 1] - gy)
        if d <= lim and d < best_d:
            best = k
            best_d = d
    return best


@njit(cache=True)
def actuate_gripper(x, y, theta, arm_new, grip_old, grip_new, holding, sensed,
                    obj_xy, obj_state, p):
    """Apply the new arm/gripper states; returns (holding, event) (EV_* codes)."""
    if grip_old == 0 and grip_new == 1 and holding < 0 and arm_new == 0 and sensed >= 0:
        obj_state[sensed] = HELD
        return sensed, EV_GRASP
    if grip_old == 1 and grip_new == 0 and holding >= 0:
        off = p.radius + p.r_object
        gx = x + off * math.cos(theta)
        gy = y + off * math.sin(theta)
        wall = min(min(gx, p.arena_w - gx), min(gy, p.arena_h - gy))
        if arm_new == 1 and wall <= p.r_object + p.release_margin:
            obj_state[holding] = OUTSIDE
            return -1, EV_OUTSIDE
        r = p.r_object
        obj_xy[holding, 0] = min(p.arena_w - r, max(r, gx))
        obj_xy[holding, 1] = min(p.arena_h - r, max(r, gy))
        obj_state[holding] = ON_FLOOR
        return -1, EV_DROP
    return holding, EV_NONE


def travel_steps(seconds: float, dt: float) -> int:
    """Control steps a movement of ``seconds`` takes (at least 1)."""
    return max(1, int(round(seconds / dt)))


@njit(cache=True)
def travel_step(state, target, timer, command, n_travel):
    """One step of a binary actuator with a travel time; returns (state, target, timer).

    A ``command`` (0/1) differing from ``target`` while at rest starts a
    movement of ``n_travel`` steps; commands during a movement are ignored; the
    state becomes the target on the step the movement ends.
    """
    if timer == 0 and command != target:
        target = command
        timer = n_travel
    if timer > 0:
        timer -= 1
        if timer == 0:
            state = target
    return state, target, timer


@njit(cache=True)
def travel_position(state, target, timer, n_travel):
    """Actuator position in [-1, 1]: -1 at state 0, +1 at state 1, linear while moving."""
    if timer == 0:
        return 2.0 * state - 1.0
    frac = (n_travel - timer) / n_travel          # share of the movement done
    start = 2.0 * state - 1.0
    return start + (2.0 * target - 1.0 - start) * frac


@njit(cache=True)
def coverage_cell(x, y, cell, n_x, n_y):
    """Index of the coverage cell holding the point (x, y)."""
    i = min(n_x - 1, max(0, int(x / cell)))
    j = min(n_y - 1, max(0, int(y / cell)))
    return j * n_x + i


@njit(cache=True)
def place_world(p, seed, pose, obj_xy, obj_state):
    """Random start: robot pose, then objects apart from walls, robot and each other."""
    m = p.radius + p.place_margin
    pose[0] = rng.uniform_range(seed, rng.STREAM_START_POSE, 0, 0, 0, m, p.arena_w - m)
    pose[1] = rng.uniform_range(seed, rng.STREAM_START_POSE, 0, 0, 1, m, p.arena_h - m)
    pose[2] = rng.uniform_range(seed, rng.STREAM_START_POSE, 0, 0, 2, -math.pi, math.pi)
    r = p.r_object
    mo = r + p.place_margin
    for i in range(obj_xy.shape[0]):
        for a in range(PLACE_TRIES):
            ox = rng.uniform_range(seed, rng.STREAM_PUCK_LAYOUT, i, a, 0, mo, p.arena_w - mo)
            oy = rng.uniform_range(seed, rng.STREAM_PUCK_LAYOUT, i, a, 1, mo, p.arena_h - mo)
            ok = math.hypot(ox - pose[0], oy - pose[1]) >= p.radius + r + p.place_gap
            for j in range(i):
                if math.hypot(ox - obj_xy[j, 0], oy - obj_xy[j, 1]) < 2 * r + p.place_gap:
                    ok = False
            obj_xy[i, 0] = ox
            obj_xy[i, 1] = oy
            if ok:
                break
        obj_state[i] = ON_FLOOR


@njit(cache=True)
def run_episode(arrs, genome, active, p, angles, seed, steps, ir_noise, act_noise,
                n_arm, n_grip, n_x, n_y, record, traj, obj_traj, stats):
    """Run one episode of ``steps`` control steps; write ``stats`` (N_STATS,).

    arrs: NetworkArrays of the 11-module network (module order of params.MODULES);
    genome (n_params,); active (11,) bool; angles (6,) rad; ir_noise, act_noise:
    this episode's noise s.d.; n_arm, n_grip: travel steps; n_x, n_y: coverage
    grid of cells ``p.cover_cell``; record: fill traj (steps + 1, 7)
    [x, y, theta, arm, grip, holding, barrier] and obj_traj (steps + 1, n, 3)
    [x, y, state].
    """
    n_obj = p.n_objects
    pose = np.zeros(3)
    obj_xy = np.zeros((n_obj, 2))
    obj_state = np.zeros(n_obj, np.int64)
    place_world(p, seed, pose, obj_xy, obj_state)
    n_mod = arrs.module_type.shape[0]
    x_in = np.zeros(n_mod)
    y_prev = np.zeros(n_mod)
    y = np.zeros(n_mod)
    ir = np.zeros(6)
    circles = np.zeros((n_obj, 3))
    sensed_any = np.zeros(n_obj, np.bool_)
    grasped_any = np.zeros(n_obj, np.bool_)
    lifted_any = np.zeros(n_obj, np.bool_)
    visited = np.zeros(n_x * n_y, np.bool_)
    visited[coverage_cell(pose[0], pose[1], p.cover_cell, n_x, n_y)] = True
    arm = 0
    arm_target = 0
    arm_timer = 0
    grip = 0
    grip_target = 0
    grip_timer = 0
    holding = -1
    exec_l = 0.0
    exec_r = 0.0
    for k in range(N_STATS):
        stats[k] = 0.0
    off = p.radius + p.r_object
    for t in range(steps + 1):
        # sense
        read_ir(pose[0], pose[1], pose[2], angles, obj_xy, obj_state, p, seed, t, ir_noise,
                ir)
        sensed = barrier_object(pose[0], pose[1], pose[2], arm, holding, obj_xy, obj_state, p)
        if sensed >= 0 and holding < 0:
            sensed_any[sensed] = True
        if record:
            traj[t, 0] = pose[0]
            traj[t, 1] = pose[1]
            traj[t, 2] = pose[2]
            traj[t, 3] = arm
            traj[t, 4] = grip
            traj[t, 5] = holding
            traj[t, 6] = 1.0 if sensed >= 0 else 0.0
            for i in range(n_obj):
                obj_traj[t, i, 0] = obj_xy[i, 0]
                obj_traj[t, i, 1] = obj_xy[i, 1]
                obj_traj[t, i, 2] = obj_state[i]
        if t == steps:
            break
        # decide: x_own of a sensor IHU is its reading, of an actuator IHU the
        # actuator's last command as executed (wheel speed after clipping, arm and
        # gripper position in [-1, 1])
        for s in range(6):
            x_in[s] = ir[s]
        x_in[6] = 1.0 if sensed >= 0 else 0.0
        x_in[7] = exec_l / p.v_max
        x_in[8] = exec_r / p.v_max
        x_in[9] = travel_position(arm, arm_target, arm_timer, n_arm)
        x_in[10] = travel_position(grip, grip_target, grip_timer, n_grip)
        ihu_forward(arrs, genome, x_in, y_prev, active, y)
        c_l = y[7]
        c_r = y[8]
        if act_noise > 0.0:
            c_l = min(1.0, max(-1.0, c_l + act_noise * rng.normal(
                seed, STREAM_ACTUATOR_NOISE, 0, t, 0)))
            c_r = min(1.0, max(-1.0, c_r + act_noise * rng.normal(
                seed, STREAM_ACTUATOR_NOISE, 1, t, 0)))
        v_l = c_l * p.v_max
        v_r = c_r * p.v_max
        # grip: arm and gripper move; a finished movement changes their state
        arm_cmd = 1 if (active[9] and y[9] > 0.0) else 0
        grip_cmd = 1 if (active[10] and y[10] > 0.0) else 0
        arm_new, arm_target, arm_timer = travel_step(arm, arm_target, arm_timer, arm_cmd,
                                                     n_arm)
        grip_new, grip_target, grip_timer = travel_step(grip, grip_target, grip_timer,
                                                        grip_cmd, n_grip)
        holding, ev = actuate_gripper(pose[0], pose[1], pose[2], arm_new, grip, grip_new,
                                      holding, sensed, obj_xy, obj_state, p)
        if ev == EV_GRASP:
            stats[S_GRASPS] += 1.0
            grasped_any[holding] = True
        elif ev == EV_DROP:
            stats[S_DROPS] += 1.0
        elif ev == EV_OUTSIDE:
            stats[S_OUTSIDE] += 1.0
        arm = arm_new
        grip = grip_new
        if holding >= 0:
            stats[S_HOLDING] += 1.0
            if arm == 1:
                lifted_any[holding] = True
        # move: floor objects are obstacles unless they already overlap the body
        n_c = 0
        for i in range(n_obj):
            if obj_state[i] != ON_FLOOR:
                continue
            if math.hypot(obj_xy[i, 0] - pose[0], obj_xy[i, 1] - pose[1]) < \
                    p.radius + p.r_object - 1e-9:
                continue
            circles[n_c, 0] = obj_xy[i, 0]
            circles[n_c, 1] = obj_xy[i, 1]
            circles[n_c, 2] = p.r_object
            n_c += 1
        v, omega = differential_drive(v_l, v_r, p.wheel_base)
        x1, y1, th1, frac = clip_move(pose[0], pose[1], pose[2], v, omega, p.dt,
                                      p.radius, p.arena_w, p.arena_h, circles, n_c)
        pose[0] = x1
        pose[1] = y1
        pose[2] = th1
        exec_l = v_l * frac
        exec_r = v_r * frac
        if holding >= 0:
            obj_xy[holding, 0] = x1 + off * math.cos(th1)
            obj_xy[holding, 1] = y1 + off * math.sin(th1)
        # score: signed forward motion (backward counts against it in full; forward is
        # discounted by turning and is 0 on a step touching a wall), cells visited
        wall = min(min(x1, p.arena_w - x1), min(y1, p.arena_h - y1)) - p.radius
        touch = wall < p.touch_eps
        if touch:
            stats[S_TOUCH] += 1.0
        fwd = 0.5 * (exec_l + exec_r) / p.v_max
        if fwd < 0.0:
            stats[S_MOTION] += fwd
        elif not touch:
            stats[S_MOTION] += fwd * (1.0 - math.sqrt(abs(exec_l - exec_r) / (2.0 * p.v_max)))
        visited[coverage_cell(x1, y1, p.cover_cell, n_x, n_y)] = True
        for i in range(n_mod):
            y_prev[i] = y[i]
    stats[S_MOTION] /= steps
    stats[S_HOLDING] /= steps
    n_seen = 0
    for c in range(n_x * n_y):
        if visited[c]:
            n_seen += 1
    stats[S_COVERAGE] = (n_seen - 1) / (n_x * n_y - 1) if n_x * n_y > 1 else 0.0
    for i in range(n_obj):
        if sensed_any[i]:
            stats[S_SENSED] += 1.0
        if grasped_any[i]:
            stats[S_GRASPED] += 1.0
        if lifted_any[i]:
            stats[S_LIFTED] += 1.0
