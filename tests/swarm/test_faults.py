from typing import NamedTuple

import numpy as np
import pytest
from numba import njit

import swarm
from swarm.controller import DECIDE_SIG, Controller, PythonController

SHORT = swarm.apply_overrides(swarm.Scenario(), ["time.limit_s=30"])


@njit(DECIDE_SIG, cache=True)
def _nan_at_step_7(obs, memory, params, seed, robot, step, out):
    out[0] = 0.0
    out[1] = 0.0
    out[2] = 0.05
    out[3] = 0.0
    if robot == 1 and step == 7:
        out[2] = np.nan


class _NoParams(NamedTuple):
    pass


NAN_CTRL = Controller("nan_at_7", "test", _NoParams, lambda p, n: np.zeros((n, 1)),
                      _nan_at_step_7)


def test_a_compiled_controller_returning_nan_stops_the_run_naming_robot_and_step():
    with pytest.raises(swarm.ControllerError, match=r"'nan_at_7', robot 1, step 7 .*non-finite"):
        swarm.run(SHORT, NAN_CTRL, seed=1)


class Raising(PythonController):
    name = "raiser"

    def decide(self, obs, memory, params, seed, robot, step, out):
        if step == 3:
            raise ZeroDivisionError("boom")
        out[:4] = (0.0, 0.0, 0.05, 0.0)


class TooFast(PythonController):
    name = "too_fast"

    def decide(self, obs, memory, params, seed, robot, step, out):
        out[:4] = (1.0, 5.0, 0.0, 0.0)   # velocity mode, 5 m/s


class BadGrip(PythonController):
    name = "bad_grip"

    def decide(self, obs, memory, params, seed, robot, step, out):
        out[:4] = (0.0, 0.0, 0.05, 7.0)


def test_a_python_controller_that_raises_stops_the_run_with_context():
    with pytest.raises(swarm.ControllerError, match=r"'raiser', robot 0, step 3 .*raised.*boom"):
        swarm.run(SHORT, Raising(), seed=1)


@pytest.mark.parametrize("ctrl, text", [(TooFast(), "speed outside"), (BadGrip(), "grip")])
def test_out_of_range_commands_are_faults(ctrl, text):
    with pytest.raises(swarm.ControllerError, match=text):
        swarm.run(SHORT, ctrl, seed=1)


def test_unknown_controller_names_the_closest_match():
    with pytest.raises(KeyError, match=r"did you mean 'random_walk'\?.*available: random_walk"):
        swarm.run(SHORT, "random_wlak", seed=1)


def test_bad_controller_parameters_name_the_field():
    with pytest.raises(ValueError, match="random_walk.wander_period_s"):
        swarm.run(SHORT, "random_walk", seed=1, controller_params={"wander_period_s": -1})
    with pytest.raises(ValueError, match="did you mean 'cruise_speed'"):
        swarm.run(SHORT, "random_walk", seed=1, controller_params={"cruise_sped": 0.1})
