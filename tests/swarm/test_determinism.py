"""Same seed, same run: across drivers, processes and grid capacities."""

import hashlib
import subprocess
import sys

import numpy as np
import pytest

import swarm
from controllers import random_walk
from swarm.controller import PythonController
from swarm.record import ARRAY_FIELDS

SHORT = swarm.apply_overrides(swarm.Scenario(), ["time.limit_s=300", "time.record_every_s=10"])


def digest(res) -> str:
    h = hashlib.sha256()
    for f in ARRAY_FIELDS:
        h.update(np.ascontiguousarray(getattr(res.records, f)).tobytes())
    return h.hexdigest()


def test_same_seed_gives_identical_traces_and_different_seeds_differ():
    a = swarm.run(SHORT, "random_walk", seed=11)
    b = swarm.run(SHORT, "random_walk", seed=11)
    c = swarm.run(SHORT, "random_walk", seed=12)
    assert digest(a) == digest(b)
    assert digest(a) != digest(c)


class PyRandomWalk(PythonController):
    """random_walk's rules run as plain Python (its decide's Python source)."""

    name = "py_random_walk"
    Params = random_walk.Params

    def init_memory(self, params, n_robots):
        return random_walk.init_memory(params, n_robots)

    def decide(self, obs, memory, params, seed, robot, step, out):
        random_walk.decide.py_func(obs, memory, params, seed, robot, step, out)


def test_a_python_controller_and_its_compiled_twin_give_identical_runs():
    s = swarm.apply_overrides(SHORT, ["time.limit_s=60"])
    compiled = swarm.run(s, "random_walk", seed=5)
    python = swarm.run(s, PyRandomWalk(), seed=5)
    assert digest(compiled) == digest(python)
    assert compiled.events == python.events


def test_another_process_gives_the_same_run():
    here = digest(swarm.run(SHORT, "random_walk", seed=3))
    code = ("import swarm, sys; sys.path.insert(0, '.');"
            "from tests.swarm.test_determinism import SHORT, digest;"
            "print(digest(swarm.run(SHORT, 'random_walk', seed=3)))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    assert out.stdout.strip() == here


@pytest.mark.parametrize("capacity", [1, 2])
def test_an_overflowing_puck_grid_changes_nothing(capacity):
    # stacked pucks overflow tiny cells: queries fall back to exact scans until the
    # grid is rebuilt larger; the run must equal one with ample capacity
    s = swarm.apply_overrides(SHORT, ["robots.count=4"])
    tiny = swarm.apply_overrides(s, [f"engine.puck_cell_capacity={capacity}"])
    small = swarm.run(tiny, "random_walk", seed=9)
    assert small.events["puck_grid_growths"] > 0   # the tiny cells really did overflow
    assert digest(small) == digest(swarm.run(s, "random_walk", seed=9))
