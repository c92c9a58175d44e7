"""The NumPy baseline computes the engine's step: same observations, same moves, same grip.

The baseline (``benchmarks/numpy_baseline.py``) shares no stage code with the
engine's kernels, not even the sector tables: only the scenario and the start
state; both start from the same ``Scenario`` and seed. Observations must be equal
(the goal and concentration bearings, computed with ``np.arctan2``, to 1e-12;
the counts and the coordinate sums behind the latter exactly) and a sequence of
commands must give the same poses and pucks as ``World.act``.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import swarm
from benchmarks.numpy_baseline import NumpyWorld, run_steps
from swarm import registry
from swarm.controller import (
    CMD_SIZE,
    GRIP_DROP,
    GRIP_KEEP,
    GRIP_PICK,
    MODE_HEADING,
    MODE_VELOCITY,
    OBS_CONC_BEARING,
    OBS_GOAL_BEARING,
)
from swarm.scenario import build_scenario
from swarm.step import compiled_advance

R = 0.036
OFFSET = R + 0.015  # gripper point: R + r_puck


def assert_obs_equal(engine: np.ndarray, base: np.ndarray) -> None:
    g = [OBS_GOAL_BEARING] + list(range(OBS_CONC_BEARING, OBS_CONC_BEARING + 5))
    np.testing.assert_array_equal(np.delete(engine, g, axis=1), np.delete(base, g, axis=1))
    np.testing.assert_allclose(engine[:, g], base[:, g], rtol=0, atol=1e-12)


def assert_state_equal(w: swarm.World, b: NumpyWorld, atol: float = 0.0) -> None:
    for name, a, c in (("robot xy", w.robots.xy, b.xy), ("theta", w.robots.theta, b.theta),
                       ("puck xy", w.pucks.xy, b.puck_xy), ("v", w.robots.v, b.v),
                       ("omega", w.robots.omega, b.omega)):
        np.testing.assert_allclose(a, c, rtol=0, atol=atol, err_msg=name)
    np.testing.assert_array_equal(w.pucks.holder, b.puck_holder)
    np.testing.assert_array_equal(w.pucks.level, b.puck_level)
    np.testing.assert_array_equal(w.robots.holding, b.holding)
    np.testing.assert_array_equal(w.robots.blocked, b.blocked)
    np.testing.assert_array_equal(w.robots.grip_event, b.grip_event)
    np.testing.assert_array_equal(w.scratch.events, b.events)


def drive(scenario: swarm.Scenario, seed: int, commands: list[np.ndarray]) -> swarm.World:
    """Both implementations through the same commands, compared at every step."""
    w = swarm.World(scenario, seed)
    b = NumpyWorld(scenario, seed)
    for step, cmd in enumerate(commands):
        assert_obs_equal(w.sense(step), b.sense(step))
        w.act(cmd)
        b.act(cmd)
        assert_state_equal(w, b, atol=1e-12)
    assert_obs_equal(w.sense(len(commands)), b.sense(len(commands)))
    return w


command = st.tuples(st.sampled_from([MODE_HEADING, MODE_VELOCITY]),
                    st.floats(-math.pi, math.pi), st.floats(0.0, 1.0),
                    st.sampled_from([GRIP_KEEP, GRIP_PICK, GRIP_PICK, GRIP_DROP]))


def to_cmd(rows: list[tuple[float, float, float, float]]) -> np.ndarray:
    """(mode, angle, fraction, grip) rows to valid commands (v_max 0.1, omega_max 2)."""
    cmd = np.zeros((len(rows), CMD_SIZE))
    for i, (mode, angle, frac, grip) in enumerate(rows):
        if mode == MODE_HEADING:
            cmd[i, :4] = mode, angle, 0.1 * frac, grip
        else:  # reversing and turning on the spot included
            cmd[i, :4] = mode, 0.1 * (2 * frac - 1), 2.0 * angle / math.pi, grip
    return cmd


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(n_robots=st.integers(1, 6), side=st.floats(0.35, 1.5), n_pucks=st.integers(0, 40),
       seed=st.integers(0, 2**31), beckers=st.booleans(), goal=st.booleans(),
       data=st.data())
def test_random_small_worlds_sense_and_step_like_the_engine(n_robots, side, n_pucks, seed,
                                                             beckers, goal, data):
    sections = {"arena": {"width": side, "height": side}, "robots": {"count": n_robots},
                "pucks": {"layout": "random", "count": n_pucks},
                "gripper": {"mode": "beckers" if beckers else "tsankova"}}
    if goal:
        sections["goal"] = {"x": side / 3, "y": side / 2}
    try:
        scenario = build_scenario(sections)
        swarm.World(scenario, seed)
    except swarm.ScenarioError:  # the random draw did not fit the arena: nothing to compare
        return
    steps = data.draw(st.lists(st.lists(command, min_size=n_robots, max_size=n_robots),
                               min_size=1, max_size=12))
    drive(scenario, seed, [to_cmd(rows) for rows in steps])


def test_a_single_robot_steps_like_the_engine():
    scenario = build_scenario({"robots": {"count": 1}, "pucks": {"layout": "random", "count": 0}})
    drive(scenario, 0, [to_cmd([(MODE_HEADING, 0.0, 1.0, GRIP_KEEP)])] * 3)


def hand_world(**extra: object) -> swarm.Scenario:
    """Two robots facing each other 10 cm apart, a puck at robot 0's mouth, a puck
    ahead of it to put the first one down on, and a third robot heading into a wall
    with a puck in its mouth (to put down against the wall: refused)."""
    x0, y0 = 0.5, 0.75
    robots = [[x0, y0, 0.0], [x0 + 0.25, y0, math.pi], [1.5 - 0.07, 0.3, 0.0]]
    # the second puck just clear of the first (scenarios refuse overlapping pucks), near
    # enough that the first, put down a step ahead, stacks on it
    pucks = [[x0 + OFFSET + 0.002, y0], [x0 + OFFSET + 0.032, y0 + 0.005], [0.2, 0.2],
             [1.2, 1.2], [1.5 - 0.07 + OFFSET + 0.002, 0.3]]
    data = {"robots": {"count": 3, "start_poses": robots},
            "pucks": {"layout": "custom", "positions": pucks}}
    data.update(extra)
    return build_scenario(data)


def commands(rows: list[list[float]]) -> np.ndarray:
    """Command rows (mode, heading or v, speed or omega, grip), no sense request."""
    cmd = np.zeros((len(rows), CMD_SIZE))
    cmd[:, :4] = rows
    return cmd


def test_hand_world_exercises_pickup_stacking_drop_and_clipping():
    pick = commands([[MODE_HEADING, 0.0, 0.05, GRIP_PICK],
                     [MODE_HEADING, math.pi, 0.1, GRIP_KEEP],
                     [MODE_HEADING, 0.0, 0.05, GRIP_PICK]])
    push = pick.copy()
    push[:, 3] = GRIP_KEEP
    push[0, 2] = push[2, 2] = 0.1
    drop = push.copy()
    drop[0, 3] = GRIP_DROP
    wall_drop = push.copy()
    wall_drop[2, 3] = GRIP_DROP
    w = drive(hand_world(), 1, [pick, drop] + [push] * 10 + [wall_drop])
    events = dict(zip(("pickups", "drops", "clipped", "releases", "refused"),
                      w.scratch.events.tolist(), strict=True))
    # the comparison above is only meaningful if each path really ran
    assert events["pickups"] >= 2 and events["drops"] >= 1 and events["clipped"] >= 1, events
    assert events["refused"] == 1, events
    assert w.pucks.level.max() >= 1  # a puck put down on another one stacks


def test_beckers_release_matches():
    scen = hand_world(gripper={"mode": "beckers", "beckers_threshold": 2})
    go = commands([[MODE_HEADING, 0.0, 0.02, GRIP_KEEP]] * 3)
    w = drive(scen, 1, [go] * 25)   # 5 cm: far enough for the second puck to enter
    assert w.scratch.events[3] >= 1  # a release happened


@pytest.mark.parametrize("n", [2, 10])
def test_a_controller_run_gives_the_engine_loop_state(n):
    """The compiled loop (decide included) and the baseline's run_steps end bit-identical."""
    scen = swarm.constant_density_scenario(n)
    ctrl = registry.get("random_walk")
    params = ctrl.make_params()
    w = swarm.World(scen, 3)
    memory = np.ascontiguousarray(ctrl.init_memory(params, n))
    loop = compiled_advance(w.wp, w.robots, w.pucks, w.obst, w.pgrid, w.rgrid, w.scratch)
    from swarm.controller import params_to_array
    steps = 400
    done = loop(ctrl.decide, 0, steps, 3, w.wp, w.robots, w.pucks, w.obst, w.pgrid, w.rgrid,
                w.scratch, memory, params_to_array(params), w.mask_ones)
    assert done == steps
    b = NumpyWorld(scen, 3)
    mem_b = run_steps(b, ctrl, steps)
    assert_state_equal(w, b)
    np.testing.assert_array_equal(memory, mem_b)
    assert w.robots.path_length.min() > 0  # the robots did move


def test_static_obstacles_are_refused():
    scen = build_scenario({"obstacles": [{"kind": "circle", "x": 0.3, "y": 0.3,
                                          "radius": 0.05}]})
    with pytest.raises(NotImplementedError, match="obstacles"):
        NumpyWorld(scen, 0)
