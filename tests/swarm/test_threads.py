"""engine.threads: the per-robot stages in parallel give runs bit-identical to one thread,
on every executor; faults are placed as with one thread; the field is validated."""

import hashlib
import os
from pathlib import Path
from typing import NamedTuple

import numpy as np
import pytest
from numba import njit

import swarm
from controllers.api import DECIDE_SIG, Controller
from swarm.parallel import map_tasks
from swarm.record import ARRAY_FIELDS

ROOT = Path(__file__).resolve().parents[2]
# 8 robots among 36 pucks in a 1 m arena: contacts, piles and pick-ups within 2 minutes;
# the concentration grid method and its cell-ordered copy forced on (from 0 pucks)
SMALL = swarm.apply_overrides(swarm.canonical_scenario(), [
    "arena.width=1.0", "arena.height=1.0", "robots.count=8", "pucks.grid_rows=6",
    "pucks.grid_cols=6", "time.limit_s=120", "time.record_every_s=10",
    "engine.conc_grid_min_pucks=0"])
CONTROLLERS = ("random_walk", "immune_amygdala_advisor")


def run_digest(task: tuple) -> str:
    """(threads, controller, seed) -> sha256 of the run (module-level: workers import it)."""
    threads, ctrl, seed = task
    res = swarm.run(swarm.apply_overrides(SMALL, [f"engine.threads={threads}"]), ctrl,
                    seed=seed)
    h = hashlib.sha256()
    for f in ARRAY_FIELDS:
        h.update(np.ascontiguousarray(getattr(res.records, f)).tobytes())
    h.update(repr(sorted(res.events.items())).encode())
    h.update(res.path_length.tobytes() + res.min_clearance.tobytes())
    return h.hexdigest()


@pytest.fixture
def importable(monkeypatch):
    """Worker processes import this module by name."""
    monkeypatch.setenv("PYTHONPATH", os.pathsep.join([str(ROOT),
                                                      os.environ.get("PYTHONPATH", "")]))


@pytest.mark.parametrize("executor", ["serial", "process", "dask"])
def test_two_threads_give_the_one_thread_runs_on_every_executor(executor, importable):
    tasks = [(t, c, 5) for c in CONTROLLERS for t in (1, 2)]
    out = {o.index: o for o in map_tasks(run_digest, tasks, executor=executor, workers=2)}
    assert all(o.ok for o in out.values()), [o.error for o in out.values() if not o.ok]
    digests = [out[i].value for i in range(len(tasks))]
    assert digests[0] == digests[1] and digests[2] == digests[3]
    assert digests[0] != digests[2]   # the controllers differ: identity is not trivial


def test_the_threaded_run_moves_pucks_and_reads_concentration():
    # the identity above covers the senses and the grip only if they were exercised
    res = swarm.run(swarm.apply_overrides(SMALL, ["engine.threads=2"]),
                    "immune_amygdala_advisor", seed=5)
    assert res.events["pickups"] > 0 and res.events["drops"] > 0
    w = swarm.World(SMALL, 5)
    assert w.keep_sorted   # the grid concentration method's cell-ordered copy is in use


@njit(DECIDE_SIG, cache=True)
def _nan_late(obs, memory, params, seed, robot, step, out):
    out[0] = 0.0
    out[1] = 0.0
    out[2] = 0.05
    out[3] = 0.0
    if (robot == 3 or robot == 6) and step == 9:
        out[2] = np.nan


class _NoParams(NamedTuple):
    pass


NAN_LATE = Controller("nan_late", "test", _NoParams, lambda p, n: np.zeros((n, 1)), _nan_late)


def test_a_fault_names_the_lowest_robot_as_with_one_thread():
    # robots 3 and 6 fault at the same step: the threaded decide runs both, the report
    # names robot 3, as the index-ordered loop (which stops at robot 3) does
    for threads in (1, 2):
        with pytest.raises(swarm.ControllerError, match=r"'nan_late', robot 3, step 9 "):
            swarm.run(swarm.apply_overrides(SMALL, [f"engine.threads={threads}"]), NAN_LATE,
                      seed=1)


@pytest.mark.parametrize("value", ["0", "-1", "1000"])
def test_threads_out_of_range_is_refused_naming_the_field(value):
    with pytest.raises(swarm.ScenarioError, match="threads"):
        swarm.apply_overrides(SMALL, [f"engine.threads={value}"])
