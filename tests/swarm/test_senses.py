"""Optional senses: a controller that does not read the concentration detectors is
spared their cost, and nothing else about its run changes."""

from __future__ import annotations

import dataclasses
from typing import NamedTuple

import numpy as np
import pytest

import swarm
from controllers import registry
from controllers.api import (
    CMD_GRIP,
    CMD_HEADING,
    CMD_MODE,
    CMD_SPEED,
    GRIP_KEEP,
    MODE_HEADING,
    N_SECTORS,
    OBS_CONC,
    OPTIONAL_SENSES,
    Controller,
    PythonController,
    check_controller,
)
from swarm.run import World

CONC = slice(OBS_CONC, OBS_CONC + N_SECTORS)


def test_random_walk_declares_no_concentration_sensing():
    assert registry.get("random_walk").senses == frozenset()
    for name in ("concentration", "immune", "immune_amygdala", "immune_amygdala_advisor"):
        assert "concentration" in registry.get(name).senses


@pytest.mark.parametrize("seed", [3, 11])
def test_skipping_an_unread_sense_leaves_the_run_unchanged(seed):
    # the same controller, once told to compute the detectors it never reads
    scen = swarm.apply_overrides(swarm.canonical_scenario(), ["time.limit_s=1800"])
    lean = registry.get("random_walk")
    full = dataclasses.replace(lean, senses=OPTIONAL_SENSES)
    a = swarm.run(scen, lean, seed=seed)
    b = swarm.run(scen, full, seed=seed)
    assert a.n_steps == b.n_steps
    assert a.events == b.events
    for field in ("n_clusters", "robot_xy", "robot_theta", "puck_xy", "puck_holder"):
        assert np.array_equal(getattr(a.records, field), getattr(b.records, field)), field


def test_an_undeclared_sense_reads_zero_and_the_rest_is_unchanged():
    scen = swarm.canonical_scenario()
    full = World(scen, 5).sense()
    lean = World(scen, 5, frozenset()).sense()
    assert np.all(lean[:, CONC] == 0.0)
    # the canonical robots start inside the 7 x 7 grid: each sees pucks ahead of it
    assert np.allclose(full[:, CONC].sum(axis=1), 1.0)
    rest = np.ones(full.shape[1], bool)
    rest[CONC] = False
    assert np.array_equal(full[:, rest], lean[:, rest])


def test_an_unknown_sense_is_refused_with_the_valid_names():
    rw = registry.get("random_walk")
    with pytest.raises(ValueError, match=r"'mine'.*unknown sense\(s\) smell; valid: concentration"):
        Controller(name="mine", description="", Params=rw.Params, init_memory=rw.init_memory,
                   decide=rw.decide, senses={"smell"})
    for bad in (3, "concentration"):
        with pytest.raises(ValueError, match="must be a set of names"):
            Controller(name="mine", description="", Params=rw.Params,
                       init_memory=rw.init_memory, decide=rw.decide, senses=bad)


class _NoParams(NamedTuple):
    pass


class _Sniffer(PythonController):
    """Steers toward the first sector's concentration reading: it reads the detectors."""

    name = "sniffer"
    Params = _NoParams

    def decide(self, obs, memory, params, seed, robot, step, out):  # noqa: ANN001
        out[CMD_MODE] = MODE_HEADING
        out[CMD_HEADING] = obs[OBS_CONC]
        out[CMD_SPEED] = 0.05
        out[CMD_GRIP] = GRIP_KEEP


def test_check_controller_catches_a_controller_reading_an_undeclared_sense():
    honest = _Sniffer()
    check_controller(honest, n_steps=20)   # declares every sense (the default): passes
    liar = _Sniffer()
    liar.senses = frozenset()
    with pytest.raises(AssertionError, match="reads concentration, which its senses leave out"):
        check_controller(liar, n_steps=20)
