"""check_controller rejects each kind of broken controller, and only those.

A well-behaved controller passes; each variant below breaks it in one way (at one
robot and step only, where it can), and the check must name what is wrong.
"""

import math

import numpy as np
import pytest

from swarm.controller import (
    CMD_GRIP,
    CMD_MODE,
    CMD_OMEGA,
    CMD_V,
    GRIP_DROP,
    GRIP_KEEP,
    GRIP_PICK,
    MODE_HEADING,
    MODE_VELOCITY,
    OBS_THETA,
    PythonController,
    check_controller,
)

BAD_ROBOT, BAD_STEP = 1, 7


class Good(PythonController):
    """Drives slowly, turning by its memory; picks and drops now and then."""

    name = "good"

    def init_memory(self, params, n_robots):  # noqa: ANN001
        return np.zeros((n_robots, 2))

    def decide(self, obs, memory, params, seed, robot, step, out):  # noqa: ANN001
        memory[0] = (memory[0] + 0.01) % 1.0
        out[CMD_MODE] = MODE_VELOCITY
        out[CMD_V] = 0.05
        out[CMD_OMEGA] = 0.5 * math.sin(obs[OBS_THETA] + memory[0])
        out[CMD_GRIP] = (GRIP_KEEP, GRIP_PICK, GRIP_DROP)[step % 3]

    @staticmethod
    def bad(robot, step) -> bool:  # noqa: ANN001
        return robot == BAD_ROBOT and step == BAD_STEP


class ReturnsNaN(Good):
    def decide(self, obs, memory, params, seed, robot, step, out):  # noqa: ANN001
        super().decide(obs, memory, params, seed, robot, step, out)
        if self.bad(robot, step):
            out[CMD_OMEGA] = math.nan


class LeavesGripUnwritten(Good):
    def decide(self, obs, memory, params, seed, robot, step, out):  # noqa: ANN001
        saved = out[CMD_GRIP]
        super().decide(obs, memory, params, seed, robot, step, out)
        if self.bad(robot, step):
            out[CMD_GRIP] = saved   # what the engine put there: not a command


class Overwrite(Good):
    """Good, except that at its bad (robot, step) it writes ``value`` into ``slot``."""

    slot = CMD_MODE
    value = 2.0

    def decide(self, obs, memory, params, seed, robot, step, out):  # noqa: ANN001
        super().decide(obs, memory, params, seed, robot, step, out)
        if self.bad(robot, step):
            out[self.slot] = self.value


class BadMode(Overwrite):
    slot, value = CMD_MODE, 2.0


class HalfMode(BadMode):
    value = 0.5


class BadGrip(Overwrite):
    slot, value = CMD_GRIP, 3.0


class NegativeGrip(BadGrip):
    value = -1.0


class NonDeterministic(Good):
    """Keeps hidden state across calls: the second pass differs from the first."""

    def __init__(self) -> None:
        self.calls = 0

    def decide(self, obs, memory, params, seed, robot, step, out):  # noqa: ANN001
        super().decide(obs, memory, params, seed, robot, step, out)
        self.calls += 1
        if self.calls == 700:   # in the second pass (3 robots x 200 steps each)
            out[CMD_V] = 0.04


class FlatMemory(Good):
    def init_memory(self, params, n_robots):  # noqa: ANN001
        return np.zeros(n_robots)


class MemoryForTooManyRobots(Good):
    def init_memory(self, params, n_robots):  # noqa: ANN001
        return np.zeros((n_robots + 1, 2))


class MemoryOverflows(Good):
    def decide(self, obs, memory, params, seed, robot, step, out):  # noqa: ANN001
        super().decide(obs, memory, params, seed, robot, step, out)
        if self.bad(robot, step):
            memory[1] = math.inf


def test_a_well_behaved_controller_passes():
    check_controller(Good())
    # its heading-mode twin too
    class Heading(Good):
        def decide(self, obs, memory, params, seed, robot, step, out):  # noqa: ANN001
            super().decide(obs, memory, params, seed, robot, step, out)
            out[CMD_MODE] = MODE_HEADING
    check_controller(Heading())


@pytest.mark.parametrize("ctrl, match", [
    (ReturnsNaN(), "out not finite at robot 1, step 7"),
    (LeavesGripUnwritten(), "out not finite at robot 1, step 7"),
    (BadMode(), "CMD_MODE"),
    (HalfMode(), "CMD_MODE"),
    (BadGrip(), "CMD_GRIP"),
    (NegativeGrip(), "CMD_GRIP"),
    (NonDeterministic(), "differ"),
    (FlatMemory(), "init_memory"),
    (MemoryForTooManyRobots(), "init_memory"),
    (MemoryOverflows(), "memory not finite after step 7"),
], ids=lambda v: type(v).__name__ if isinstance(v, Good) else "")
def test_each_defect_is_reported(ctrl, match):
    with pytest.raises(AssertionError, match=match):
        check_controller(ctrl)
