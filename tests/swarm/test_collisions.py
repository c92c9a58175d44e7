"""Robots driven straight into walls, obstacles and each other stop at contact.

Each robot is commanded full speed ahead until it can move no more; the move is
clipped by bisection, so it must end within 1e-6 m of touching (gap R to a
surface, 2R between robots), never inside, with ``blocked`` set and the clipped
moves counted. Expected end points are worked by hand from the geometry.
"""

import math

import numpy as np
import pytest

import swarm
from swarm.controller import CMD_MODE, CMD_SIZE, CMD_V, MODE_VELOCITY
from swarm.kernels.grip import EVENT_CLIPPED
from tests.swarm.worlds import world

R = 0.036          # default robot radius (m)
W = H = 1.5        # default arena (m)
STEP = 0.01        # v_max * dt: 0.1 m/s for 0.1 s
TOL = 1e-6
NO_OVERLAP = 1e-12


def drive_until_stuck(w, steps: int) -> list[np.ndarray]:
    """Full speed straight ahead for ``steps`` steps; the positions after each step."""
    cmd = np.zeros((w.robots.xy.shape[0], CMD_SIZE))
    cmd[:, CMD_MODE] = MODE_VELOCITY
    cmd[:, CMD_V] = 0.1
    path = []
    for _ in range(steps):
        w.act(cmd)
        path.append(w.robots.xy.copy())
    return path


def steps_for(distance: float) -> int:
    """Enough steps to cover ``distance`` and then push against the contact a while."""
    return int(distance / STEP) + 20


@pytest.mark.parametrize("theta, end, axis", [
    (0.0, W - R, 0),              # east wall
    (math.pi, R, 0),              # west wall
    (math.pi / 2, H - R, 1),      # north wall
    (-math.pi / 2, R, 1),         # south wall
])
def test_a_robot_driven_into_a_wall_stops_touching_it(theta, end, axis):
    start = (0.6, 0.7)
    w = world([(start[0], start[1], theta)])
    path = drive_until_stuck(w, steps_for(abs(end - start[axis])))
    x, y = w.robots.xy[0]
    assert abs((x, y)[axis] - end) < TOL
    assert (x, y)[1 - axis] == pytest.approx(start[1 - axis], abs=1e-12)  # no sideways drift
    # never beyond the wall at any step
    coord = np.array([p[0, axis] for p in path])
    assert (coord <= H - R + NO_OVERLAP).all() and (coord >= R - NO_OVERLAP).all()
    assert w.robots.blocked[0] == 1
    assert w.scratch.events[EVENT_CLIPPED] > 0


def test_the_first_free_step_is_neither_blocked_nor_clipped():
    w = world([(0.6, 0.7, 0.0)])
    drive_until_stuck(w, 1)
    assert w.robots.xy[0, 0] == pytest.approx(0.61, abs=1e-12)   # a full 1 cm step
    assert w.robots.blocked[0] == 0 and w.scratch.events[EVENT_CLIPPED] == 0


def test_a_robot_driven_into_a_circle_stops_touching_it():
    cx, cy, cr = 1.0, 0.75, 0.1
    w = world([(0.4, cy, 0.0)], obstacles=[{"kind": "circle", "x": cx, "y": cy, "radius": cr}])
    path = drive_until_stuck(w, steps_for(0.6 - cr - R))
    x, y = w.robots.xy[0]
    assert abs(x - (cx - cr - R)) < TOL and y == pytest.approx(cy, abs=1e-12)
    gaps = [math.hypot(p[0, 0] - cx, p[0, 1] - cy) for p in path]
    assert min(gaps) >= cr + R - NO_OVERLAP
    assert w.robots.blocked[0] == 1 and w.scratch.events[EVENT_CLIPPED] > 0


def test_a_robot_driven_into_a_rotated_rectangle_stops_touching_its_face():
    # a 30 cm x 5 cm plate turned 30 deg; the robot comes along the normal of its long
    # face (direction 120 deg from the centre) straight towards the centre
    cx, cy, hh, angle = 0.75, 0.7, 0.025, math.radians(30.0)
    nx, ny = math.cos(angle + math.pi / 2), math.sin(angle + math.pi / 2)
    d0 = 0.4
    w = world([(cx + d0 * nx, cy + d0 * ny, angle - math.pi / 2)],
              obstacles=[{"kind": "rect", "x": cx, "y": cy, "width": 0.3, "height": 2 * hh,
                          "angle_deg": 30.0}])
    path = drive_until_stuck(w, steps_for(d0 - hh - R))
    x, y = w.robots.xy[0]
    assert math.hypot(x - (cx + (hh + R) * nx), y - (cy + (hh + R) * ny)) < TOL
    # distance to the face plane along the normal, at every step
    along = [(p[0, 0] - cx) * nx + (p[0, 1] - cy) * ny for p in path]
    assert min(along) >= hh + R - NO_OVERLAP
    assert w.robots.blocked[0] == 1 and w.scratch.events[EVENT_CLIPPED] > 0


def test_two_robots_driven_head_on_stop_touching_each_other():
    w = world([(0.5, 0.75, 0.0), (1.0, 0.75, math.pi)])
    path = drive_until_stuck(w, steps_for((0.5 - 2 * R) / 2))
    (x0, y0), (x1, y1) = w.robots.xy
    assert abs((x1 - x0) - 2 * R) < TOL
    assert y0 == pytest.approx(0.75, abs=1e-12) and y1 == pytest.approx(0.75, abs=1e-12)
    # they meet in the middle (same speed), to within one step of the sequential update
    assert abs((x0 + x1) / 2 - 0.75) <= STEP
    assert min(p[1, 0] - p[0, 0] for p in path) >= 2 * R - NO_OVERLAP
    assert w.robots.blocked.tolist() == [1, 1]
    assert w.scratch.events[EVENT_CLIPPED] > 0


def test_a_corridor_narrower_than_a_grid_cell_is_simulated():
    # 10 cm wide: narrower than the robot grid's cells (IR reach + R = 14.4 cm), so the
    # grids have a single column; the robot drives along the corridor and stays inside
    s = swarm.scenario.build_scenario({
        "arena": {"width": 0.1, "height": 1.0},
        "robots": {"count": 1, "start_poses": [[0.05, 0.5, math.pi / 2]]},
        "pucks": {"layout": "custom", "positions": [[0.05, 0.15], [0.05, 0.9]]},
        "time": {"limit_s": 20, "record_every_s": 10}})
    r = swarm.run(s, "random_walk", seed=1)
    assert r.n_steps == 200 and r.path_length[0] > 0.1
    assert r.min_clearance[0] >= -1e-9                 # never into a wall
    assert np.all(np.abs(r.records.robot_xy[:, 0, 0] - 0.05) <= 0.05 - 0.036 + 1e-9)
