"""Optional senses: a controller that does not read the concentration detectors (or the
cluster ahead) is spared their cost, and nothing else about its run changes."""

from __future__ import annotations

import dataclasses
from typing import NamedTuple

import numpy as np
import pytest

import swarm
from swarm import registry
from swarm.controller import (
    CMD_GRIP,
    CMD_HEADING,
    CMD_MODE,
    CMD_SENSE,
    CMD_SPEED,
    GRIP_KEEP,
    MODE_HEADING,
    N_SECTORS,
    OBS_CLUSTER_AHEAD,
    OBS_CONC,
    OBS_CONC_BEARING,
    OBS_CONC_DISTANCE,
    OBS_PUCK_AHEAD,
    OPTIONAL_SENSES,
    SENSE_ALL,
    SENSE_BIT_CONCENTRATION,
    Controller,
    PythonController,
    check_controller,
)
from swarm.run import World

CONC = slice(OBS_CONC, OBS_CONC + N_SECTORS)
#: every slot of the concentration sense: C_i, the centroids' bearings and distances
CONC_SENSE = np.r_[CONC, OBS_CONC_BEARING:OBS_CONC_BEARING + N_SECTORS,
                   OBS_CONC_DISTANCE:OBS_CONC_DISTANCE + N_SECTORS]


def test_each_built_in_controller_declares_the_senses_it_reads():
    assert registry.get("random_walk").senses == frozenset()
    for name in ("concentration", "immune", "immune_amygdala"):
        assert registry.get(name).senses == {"concentration"}
    # only the advisor reads the cluster ahead (docs/models.md §5)
    assert registry.get("immune_amygdala_advisor").senses == {"concentration", "cluster_ahead"}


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
    assert np.all(lean[:, CONC_SENSE] == 0.0)
    # the canonical robots start inside the 7 x 7 grid: each sees pucks ahead of it
    assert np.allclose(full[:, CONC].sum(axis=1), 1.0)
    assert np.all(full[:, OBS_CONC_DISTANCE:OBS_CONC_DISTANCE + N_SECTORS].max(axis=1) > 0.0)
    rest = np.ones(full.shape[1], bool)
    rest[CONC_SENSE] = False
    assert np.array_equal(full[:, rest], lean[:, rest])


def _two_pucks_ahead(scen, seed, senses):
    """A world with pucks 0 and 1 0.03 m apart (within one cluster gap, 0.06 m) straight
    ahead of robot 0's gripper, or None when another puck lies within two gaps of them."""
    w = World(scen, seed, senses)
    x, y = w.robots.xy[0]
    c, s = w.robots.cs[0]
    d = w.wp.gripper_offset + 0.5 * w.wp.ahead_reach
    w.pucks.xy[0] = (x + d * c, y + d * s)
    w.pucks.xy[1] = (x + (d + 0.03) * c, y + (d + 0.03) * s)
    if np.hypot(*(w.pucks.xy[2:] - w.pucks.xy[0]).T).min() <= 2 * w.wp.cluster_dist:
        return None
    w.rebuild_puck_grid()
    return w


def test_an_undeclared_cluster_ahead_reads_zero_and_the_rest_is_unchanged():
    scen = swarm.canonical_scenario()
    seed = next(k for k in range(1, 100) if _two_pucks_ahead(scen, k, OPTIONAL_SENSES))
    full = _two_pucks_ahead(scen, seed, OPTIONAL_SENSES).sense()
    lean = _two_pucks_ahead(scen, seed, frozenset({"concentration"})).sense()
    assert full[0, OBS_PUCK_AHEAD] >= 1.0
    assert full[0, OBS_CLUSTER_AHEAD] == 2.0      # the two pucks, no other
    assert np.all(lean[:, OBS_CLUSTER_AHEAD] == 0.0)
    rest = np.ones(full.shape[1], bool)
    rest[OBS_CLUSTER_AHEAD] = False
    assert np.array_equal(full[:, rest], lean[:, rest])


def test_an_unknown_sense_is_refused_with_the_valid_names():
    rw = registry.get("random_walk")
    with pytest.raises(ValueError, match=r"'mine'.*unknown sense\(s\) smell; "
                                         r"valid: cluster_ahead, concentration"):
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


class _ClusterSniffer(_Sniffer):
    """Slows down in front of a cluster: it reads the cluster ahead."""

    name = "cluster_sniffer"

    def decide(self, obs, memory, params, seed, robot, step, out):  # noqa: ANN001
        super().decide(obs, memory, params, seed, robot, step, out)
        out[CMD_SPEED] = 0.01 if obs[OBS_CLUSTER_AHEAD] > 2.0 else 0.05


def test_check_controller_catches_a_controller_reading_an_undeclared_cluster_ahead():
    check_controller(_ClusterSniffer(), n_steps=40)   # every sense declared: passes
    liar = _ClusterSniffer()
    liar.senses = frozenset({"concentration"})
    with pytest.raises(AssertionError, match="reads cluster_ahead, which its senses leave out"):
        check_controller(liar, n_steps=40)


# ---- per-step requests (out[CMD_SENSE]) ---------------------------------------------------

class _AlwaysSense(PythonController):
    """A built-in controller that asks for the detectors at every step."""

    def __init__(self, inner):
        self.inner = inner
        self.name = f"{inner.name}_always"
        self.Params = inner.Params

    def init_memory(self, params, n_robots):
        return self.inner.init_memory(params, n_robots)

    def validate(self, params):
        self.inner.validate(params)

    def decide(self, obs, memory, params, seed, robot, step, out):  # noqa: ANN001
        self.inner.decide(obs, memory, params, seed, robot, step, out)
        out[CMD_SENSE] = int(out[CMD_SENSE]) | SENSE_BIT_CONCENTRATION


@pytest.mark.parametrize("name", ["concentration", "immune_amygdala_advisor"])
def test_requesting_the_detectors_only_when_read_leaves_the_run_unchanged(name):
    scen = swarm.apply_overrides(swarm.canonical_scenario(), ["time.limit_s=900"])
    lean = registry.get(name)
    a = swarm.run(scen, lean, seed=4)
    b = swarm.run(scen, _AlwaysSense(lean), seed=4)
    assert a.events == b.events
    for field in ("robot_xy", "robot_theta", "puck_xy", "puck_holder"):
        assert np.array_equal(getattr(a.records, field), getattr(b.records, field)), field


class _EveryOther(PythonController):
    """Asks for the detectors on odd steps only; remembers what it saw at each step."""

    name = "every_other"
    Params = _NoParams

    def init_memory(self, params, n_robots):
        return np.zeros((n_robots, 40))

    def decide(self, obs, memory, params, seed, robot, step, out):  # noqa: ANN001
        if step < 40:
            memory[step] = obs[CONC].sum()
        out[CMD_MODE] = MODE_HEADING
        out[CMD_HEADING] = 0.3
        out[CMD_SPEED] = 0.02
        out[CMD_GRIP] = GRIP_KEEP
        out[CMD_SENSE] = SENSE_BIT_CONCENTRATION if step % 2 == 1 else 0.0


def test_a_cleared_request_skips_the_detectors_at_the_next_step_only():
    scen = swarm.apply_overrides(swarm.canonical_scenario(), ["time.limit_s=4"])
    ctrl = _EveryOther()
    world = World(scen, 2)
    memory = np.ascontiguousarray(ctrl.init_memory(None, 2))
    from swarm.step import python_advance
    args = (0, 40, world.seed, world.wp, world.robots, world.pucks, world.obst, world.pgrid,
            world.rgrid, world.scratch, memory, np.zeros(0), world.mask_ones)
    done, raised = python_advance(ctrl.decide, *args)
    assert raised is None and done == 40
    seen = memory[:, :40]
    # step 0 gets every declared sense; after an even step (bit cleared) the next reads 0
    assert np.allclose(seen[:, 0], 1.0)
    assert np.all(seen[:, 1::2] == 0.0)
    assert np.allclose(seen[:, 2::2], 1.0)   # the robots see pucks in front throughout


@pytest.mark.parametrize("bad", [SENSE_ALL + 1.0, 0.5, -1.0])
def test_an_invalid_sense_request_stops_the_run_naming_it(bad):
    class Bad(_EveryOther):
        name = "bad_request"

        def decide(self, obs, memory, params, seed, robot, step, out):  # noqa: ANN001
            super().decide(obs, memory, params, seed, robot, step, out)
            out[CMD_SENSE] = bad

    scen = swarm.apply_overrides(swarm.canonical_scenario(), ["time.limit_s=4"])
    with pytest.raises(swarm.ControllerError, match="bad_request.*sense request"):
        swarm.run(scen, Bad(), seed=1)


def test_check_controller_catches_a_controller_reading_what_it_did_not_request():
    class Forgetful(_Sniffer):
        def decide(self, obs, memory, params, seed, robot, step, out):  # noqa: ANN001
            super().decide(obs, memory, params, seed, robot, step, out)
            out[CMD_SENSE] = 0.0    # "not needed next step", yet it reads it every step

    with pytest.raises(AssertionError, match="did not request"):
        check_controller(Forgetful(), n_steps=20)
    for name in ("concentration", "immune", "immune_amygdala", "immune_amygdala_advisor"):
        check_controller(registry.get(name), n_steps=150)   # their requests are honest


def test_a_runs_memory_is_its_own_without_copying_a_fresh_array():
    from swarm.run import own_memory
    made = {}

    def make():
        a = np.zeros((4, 3))
        made["ptr"] = a.ctypes.data
        return a

    mine = own_memory(make())      # (outside an assert, which would hold a reference)
    assert mine.ctypes.data == made["ptr"]                      # fresh: used as it is
    kept = np.zeros((4, 3))
    assert own_memory(kept) is not kept                         # still held: copied
    assert own_memory(kept[:, :2]).flags.owndata                # a view: copied
    assert own_memory(np.zeros((4, 3), np.float32)).dtype == np.float64
