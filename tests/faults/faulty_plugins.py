"""Controllers that fail on purpose, one way each, for the fault-injection tests.

They are installed as plugins of a fake distribution (``faulty-plugins``) by the
tests' fixture, so every path a real plugin takes is exercised: entry points,
worker processes, studies.
"""

from __future__ import annotations

import os
import signal
import time
from typing import NamedTuple

import numpy as np
from numba import njit

from swarm.controller import CMD_SIZE, DECIDE_SIG, Controller, PythonController

FAULT_ROBOT, FAULT_STEP = 1, 5


class NoParams(NamedTuple):
    pass


def _memory(params: NoParams, n: int) -> np.ndarray:
    return np.zeros((n, 1))


@njit(DECIDE_SIG, cache=True)
def _forward(obs, memory, params, seed, robot, step, out):
    out[0] = 0.0
    out[1] = 0.0
    out[2] = 0.05
    out[3] = 0.0


@njit(DECIDE_SIG, cache=True)
def _raises(obs, memory, params, seed, robot, step, out):
    _forward(obs, memory, params, seed, robot, step, out)
    if robot == FAULT_ROBOT and step == FAULT_STEP:
        raise ZeroDivisionError("planned fault in a compiled decide")


@njit(DECIDE_SIG, cache=True)
def _nan(obs, memory, params, seed, robot, step, out):
    _forward(obs, memory, params, seed, robot, step, out)
    if robot == FAULT_ROBOT and step == FAULT_STEP:
        out[2] = np.nan


@njit(DECIDE_SIG, cache=True)
def _bad_memory(obs, memory, params, seed, robot, step, out):
    _forward(obs, memory, params, seed, robot, step, out)
    if robot == FAULT_ROBOT and step == FAULT_STEP:
        memory[0] = np.inf


@njit(DECIDE_SIG, cache=True)
def _past_out(obs, memory, params, seed, robot, step, out):
    _forward(obs, memory, params, seed, robot, step, out)
    if step == FAULT_STEP:
        out[CMD_SIZE + 2] = 0.0      # past the command row


def _compiled(name: str, decide) -> Controller:
    return Controller(name, f"fails on purpose: {name}", NoParams, _memory, decide)


RAISES = _compiled("raises", _raises)
NAN = _compiled("nan", _nan)
BAD_MEMORY = _compiled("bad_memory", _bad_memory)
PAST_OUT = _compiled("past_out", _past_out)
GOOD = _compiled("good", _forward)


class _Python(PythonController):
    Params = NoParams

    def init_memory(self, params, n_robots):
        return np.zeros((n_robots, 1))

    def decide(self, obs, memory, params, seed, robot, step, out):
        out[:4] = (0.0, 0.0, 0.05, 0.0)
        if robot == FAULT_ROBOT and step == FAULT_STEP:
            self.fault(out)

    def fault(self, out):
        raise NotImplementedError


class WritesNothing(_Python):
    name = "writes_nothing"

    def decide(self, obs, memory, params, seed, robot, step, out):
        return np.array([0.0, 0.0, 0.05, 0.0, 0.0])   # a new array: out stays unwritten


class Dies(_Python):
    name = "dies"

    def fault(self, out):
        os._exit(7)


class Segfaults(_Python):
    name = "segfaults"

    def fault(self, out):
        os.kill(os.getpid(), signal.SIGSEGV)


class Hangs(_Python):
    name = "hangs"

    def fault(self, out):
        while True:
            time.sleep(0.05)


WRITES_NOTHING, DIES, SEGFAULTS, HANGS = WritesNothing(), Dies(), Segfaults(), Hangs()

#: entry point name -> attribute of this module
PLUGINS = {"good": "GOOD", "raises": "RAISES", "nan": "NAN", "bad_memory": "BAD_MEMORY",
           "past_out": "PAST_OUT", "writes_nothing": "WRITES_NOTHING", "dies": "DIES",
           "segfaults": "SEGFAULTS", "hangs": "HANGS"}
