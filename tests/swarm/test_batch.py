"""Batch controllers: the NumPy RNG equals the compiled one, random_walk_numpy's runs equal
random_walk's, and faults name robot and step."""

from typing import NamedTuple

import numpy as np
import pytest

import swarm
from controllers import random_walk
from controllers.random_walk_numpy import CONTROLLER as RW_NUMPY
from swarm.batch import BatchController, check_all
from swarm.controller import CMD_GRIP, CMD_HEADING, CMD_MODE, CMD_SPEED, OBS_THETA
from swarm.kernels import rng
from swarm.kernels.kinematics import wrap_angle, wrap_angles
from tests.swarm.test_determinism import digest

SHORT = swarm.apply_overrides(swarm.Scenario(), ["time.limit_s=300", "time.record_every_s=10"])


@pytest.mark.parametrize("seed", [0, 1, 987654321, 2 ** 63 - 1])
@pytest.mark.parametrize("stream", [rng.STREAM_START_POSE, random_walk.STREAM, 200])
def test_uniform_array_equals_the_compiled_draws_element_for_element(seed, stream):
    robots = np.array([-1, 0, 1, 2, 17, 999])
    draws = np.arange(6)
    for step in (0, 1, 49, 123_456_789):
        got = rng.uniform_array(seed, stream, robots[:, None], step, draws[None, :])
        want = np.array([[rng.uniform(seed, stream, int(r), step, int(d)) for d in draws]
                         for r in robots])
        assert got.shape == (6, 6)
        assert np.array_equal(got, want)
        # scalar draw, unsorted robots, and a 0-d robot give the same values
        assert np.array_equal(rng.uniform_array(seed, stream, robots[::-1], step, 3),
                              want[::-1, 3])
        assert rng.uniform_array(seed, stream, 2, step, 4) == want[3, 4]
        # arrays of one shape pair up element for element; a 0-d robot spans the draws;
        # a 2-d array of robots against one draw keeps its shape
        assert np.array_equal(rng.uniform_array(seed, stream, robots, step, draws),
                              np.diag(want))
        assert np.array_equal(rng.uniform_array(seed, stream, 17, step, draws), want[4])
        assert np.array_equal(rng.uniform_array(seed, stream, robots.reshape(2, 3), step, 1),
                              want[:, 1].reshape(2, 3))


def test_uniform_array_draws_stay_in_the_unit_interval_and_look_uniform():
    u = rng.uniform_array(5, 200, np.arange(20_000), 3, 0)
    assert u.min() >= 0.0 and u.max() < 1.0
    assert abs(u.mean() - 0.5) < 0.01   # sd of the mean 0.002
    assert np.histogram(u, bins=10, range=(0, 1))[0].min() > 1800


def test_wrap_angles_gives_the_scalar_wrap_of_every_element_in_any_shape_and_layout():
    a = np.array([0.0, -0.0, np.pi, -np.pi, 3.5, -3.5, 7.0, -20.0, 2 * np.pi, 1e3,
                  -np.pi - 1e-12, np.inf, np.nan])
    want = np.array([wrap_angle(float(x)) for x in a])
    got = wrap_angles(a)
    assert np.array_equal(got, want, equal_nan=True)
    assert np.array_equal(np.signbit(got), np.signbit(want))         # -0.0 stays -0.0
    grid = np.arange(24.0).reshape(4, 6) - 12.0
    assert np.array_equal(wrap_angles(grid), [[wrap_angle(x) for x in r] for r in grid])
    strided = grid[:, 1]                                             # a non-contiguous view
    assert np.array_equal(wrap_angles(strided), [wrap_angle(x) for x in strided])
    assert wrap_angles(2.5 * np.pi).shape == () and wrap_angles(2.5 * np.pi) == 0.5 * np.pi


def test_wrap_angles_lands_in_the_half_open_turn_a_whole_number_of_turns_away():
    # a dense sweep over four turns, and the values next to +-pi, +-2 pi one ulp either side
    two_pi = 2 * np.pi
    edges = [np.pi, -np.pi, two_pi, -two_pi]
    near = [np.nextafter(e, t) for e in edges for t in (-np.inf, np.inf)] + edges
    a = np.concatenate([np.linspace(-2 * two_pi, 2 * two_pi, 200_001), near])
    got = wrap_angles(a)
    assert got.max() <= np.pi and got.min() > -np.pi
    turns = (a - got) / two_pi
    assert np.abs(turns - np.round(turns)).max() < 1e-12
    inside = (a > -np.pi) & (a <= np.pi)
    assert np.array_equal(got[inside], a[inside])                    # inside: untouched


def test_check_all_returns_the_first_faulting_robot_and_its_code():
    cmd = np.zeros((4, 5))
    assert tuple(check_all(cmd, 0.1, 2.0)) == (-1, 0)
    cmd[2, CMD_GRIP] = 7.0          # robot 2: bad grip
    cmd[3, CMD_MODE] = 5.0          # robot 3: bad mode, later in index order
    robot, code = check_all(cmd, 0.1, 2.0)
    assert (robot, code) == (2, swarm.step.FAULT_GRIP)
    cmd[1, CMD_SPEED] = 0.2         # robot 1: faster than v_max
    assert tuple(check_all(cmd, 0.1, 2.0)) == (1, swarm.step.FAULT_SPEED)


def _same_run(a, b) -> None:
    assert digest(a) == digest(b)
    assert a.n_steps == b.n_steps
    assert a.events == b.events
    assert np.array_equal(a.path_length, b.path_length)
    assert np.array_equal(a.min_clearance, b.min_clearance)


@pytest.mark.parametrize("overrides, seed", [
    ([], 3),                                                    # canonical, 2 robots
    (["robots.count=12", "time.limit_s=120"], 4),               # crowded: many turns
    (["gripper.mode=beckers", "robots.count=6", "time.limit_s=200"], 5),   # grip events
])
def test_random_walk_numpy_gives_random_walks_runs_bit_for_bit(overrides, seed):
    s = swarm.apply_overrides(SHORT, overrides)
    compiled = swarm.run(s, "random_walk", seed=seed)
    batch = swarm.run(s, RW_NUMPY, seed=seed)
    assert batch.controller == "random_walk_numpy"
    _same_run(compiled, batch)
    # and the runs did something worth comparing: robots moved and pucks were put down
    assert compiled.path_length.min() > 1.0
    assert compiled.events != dict.fromkeys(compiled.events, 0)


def test_random_walk_numpy_equals_random_walk_at_100_robots():
    s = swarm.apply_overrides(swarm.constant_density_scenario(100), ["time.limit_s=60"])
    _same_run(swarm.run(s, "random_walk", seed=8), swarm.run(s, RW_NUMPY, seed=8))


class _NoParams(NamedTuple):
    pass


class _Straight(BatchController):
    """Every robot drives straight; one fault on request."""

    name = "straight_batch"
    Params = _NoParams
    senses = frozenset()

    def __init__(self, bad_robot: int = -1, bad_step: int = -1, raise_at: int = -1) -> None:
        self.bad_robot, self.bad_step, self.raise_at = bad_robot, bad_step, raise_at

    def decide_batch(self, obs, memory, params, seed, step, out):
        if step == self.raise_at:
            raise ZeroDivisionError("boom")
        out[:, CMD_MODE] = 0.0
        out[:, CMD_HEADING] = obs[:, OBS_THETA]
        out[:, CMD_SPEED] = 0.05
        out[:, CMD_GRIP] = 0.0
        if step == self.bad_step:
            out[self.bad_robot, CMD_SPEED] = np.nan


def test_a_batch_fault_names_the_first_faulting_robot_and_the_step():
    s = swarm.apply_overrides(SHORT, ["robots.count=4", "time.limit_s=30"])
    with pytest.raises(swarm.ControllerError,
                       match=r"'straight_batch', robot 2, step 7 .*non-finite"):
        swarm.run(s, _Straight(bad_robot=2, bad_step=7), seed=1)


def test_an_exception_in_decide_batch_names_the_step():
    s = swarm.apply_overrides(SHORT, ["time.limit_s=30"])
    with pytest.raises(swarm.ControllerError,
                       match=r"'straight_batch', decide_batch \(all robots\), step 4 .*"
                             r"raised.*ZeroDivisionError") as info:
        swarm.run(s, _Straight(raise_at=4), seed=1)
    assert isinstance(info.value.__cause__, ZeroDivisionError)


def test_as_batch_runs_a_per_robot_controller_over_every_row_but_the_skipped_one():
    from swarm.batch import as_batch
    from tests.swarm.test_determinism import PyRandomWalk

    world = swarm.World(swarm.apply_overrides(SHORT, ["robots.count=5"]), 3, frozenset())
    obs = world.sense(0)
    params = random_walk.CONTROLLER.make_params()
    p = np.array(list(params), dtype=np.float64)
    outs = {}
    for name, ctrl in (("compiled", random_walk.CONTROLLER), ("python", PyRandomWalk())):
        memory = random_walk.init_memory(params, 5)
        out = np.full((5, 5), np.nan)
        as_batch(ctrl, skip=2).decide_batch(obs, memory, p, 3, 0, out)
        outs[name] = (out, memory)
    # robot by robot, the compiled decide itself
    memory = random_walk.init_memory(params, 5)
    want = np.full((5, 5), np.nan)
    for r in (0, 1, 3, 4):
        random_walk.decide(obs[r], memory[r], p, 3, r, 0, want[r])
    for out, mem in outs.values():
        assert np.array_equal(out, want, equal_nan=True)   # row 2 left as it was: NaN
        assert np.isnan(out[2]).all() and np.isnan(mem[2, 2])   # its memory untouched
        assert np.array_equal(mem, memory, equal_nan=True)
    assert as_batch(RW_NUMPY) is RW_NUMPY


def test_as_batch_of_a_compiled_controller_raises_what_its_decide_raises():
    from numba import njit

    from swarm.batch import as_batch
    from swarm.controller import CMD_SIZE, DECIDE_SIG, OBS_SIZE, Controller

    @njit(DECIDE_SIG)
    def decide(obs, memory, params, seed, robot, step, out):  # noqa: ANN001
        out[0] = robot
        if robot == 2:
            raise ValueError("robot 2 refuses")

    ctrl = Controller(name="refuses", description="", Params=random_walk.Params,
                      init_memory=random_walk.init_memory, decide=decide)
    assert ctrl.compiled   # so its rows run in one compiled loop
    obs, memory, p = np.zeros((4, OBS_SIZE)), np.zeros((4, 5)), np.zeros(10)
    out = np.zeros((4, CMD_SIZE))
    with pytest.raises(ValueError, match="robot 2 refuses"):
        as_batch(ctrl).decide_batch(obs, memory, p, 1, 0, out)
    assert out[:, 0].tolist() == [0.0, 1.0, 2.0, 0.0]   # stopped at robot 2
    as_batch(ctrl, skip=2).decide_batch(obs, memory, p, 1, 0, out)
    assert out[:, 0].tolist() == [0.0, 1.0, 2.0, 3.0]
