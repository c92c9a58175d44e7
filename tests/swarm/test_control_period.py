"""The control period: sense, decide and track once per period, the command held over the
period's integration steps, so that refining ``time.dt`` refines the physics alone."""

import math
from typing import NamedTuple

import numpy as np
import pytest

import swarm
from swarm.controller import (
    CMD_GRIP,
    CMD_HEADING,
    CMD_MODE,
    CMD_SIZE,
    CMD_SPEED,
    GRIP_DROP,
    GRIP_KEEP,
    GRIP_PICK,
    MODE_HEADING,
    MODE_VELOCITY,
    OBS_BLOCKED,
    OBS_DT,
    OBS_PUCK_AHEAD,
    OBS_TIME,
    PythonController,
)
from swarm.scenario import ScenarioError, build_scenario
from swarm.step import move_all
from tests.swarm.worlds import world

R, r = 0.036, 0.015
G = R + r


def velocity(v, w, grip=GRIP_KEEP):
    c = np.zeros((1, CMD_SIZE))
    c[0, :4] = MODE_VELOCITY, v, w, grip
    return c


def arc_end(x0, y0, th0, v, w, t):
    """Pose after the arc (v, w) for t, by hand in the world frame."""
    rho = v / w
    return (x0 + rho * (math.sin(th0 + w * t) - math.sin(th0)),
            y0 - rho * (math.cos(th0 + w * t) - math.cos(th0)), th0 + w * t)


class _NoParams(NamedTuple):
    pass


class _Log(PythonController):
    """Drives to the heading step * 0.3 rad, logging what each decide saw."""

    name = "log"
    Params = _NoParams
    senses = frozenset()

    def __init__(self) -> None:
        self.seen: list = []

    def decide(self, obs, memory, params, seed, robot, step, out):
        self.seen.append((step, obs[OBS_DT], obs[OBS_TIME]))
        out[:] = 0.0
        out[CMD_MODE] = MODE_HEADING
        out[CMD_HEADING] = math.remainder(0.3 * step, 2 * math.pi)
        out[CMD_SPEED] = 0.08
        out[CMD_GRIP] = GRIP_KEEP


ONE_ROBOT = {"robots": {"count": 1, "start_poses": [[0.75, 0.75, 0.0]]},
             "pucks": {"layout": "custom", "positions": []},
             "time": {"limit_s": 3.0, "record_every_s": 0.5}}


def _run(dt, period, ctrl):
    data = {**ONE_ROBOT, "time": {**ONE_ROBOT["time"], "dt": dt, "control_period_s": period}}
    return swarm.run(build_scenario(data), ctrl, seed=2)


def test_decide_runs_once_per_period_and_counts_periods():
    ctrl = _Log()
    res = _run(0.025, 0.1, ctrl)
    assert res.n_steps == 120
    steps, dts, times = zip(*ctrl.seen, strict=True)
    assert list(steps) == list(range(30))            # 120 steps of 25 ms: 30 periods
    assert set(dts) == {0.1}
    assert np.allclose(times, np.arange(30) * 0.1)


def test_periods_are_counted_across_calls_that_end_mid_period():
    # records every 7 steps of 25 ms: the loop is entered mid-period and must go on
    # counting the period's steps where it stopped
    def run(ctrl, record_s):
        data = {**ONE_ROBOT, "time": {**ONE_ROBOT["time"], "dt": 0.025, "control_period_s": 0.1,
                                      "record_every_s": record_s}}
        return swarm.run(build_scenario(data), ctrl, seed=2)

    ctrl = _Log()
    run(ctrl, 0.175)
    steps, _, times = zip(*ctrl.seen, strict=True)
    assert list(steps) == list(range(30))
    assert np.allclose(times, np.arange(30) * 0.1)
    odd, even = run("random_walk", 0.175).records, run("random_walk", 0.5).records
    assert np.array_equal(odd.robot_xy[-1], even.robot_xy[-1])
    assert np.array_equal(odd.robot_theta[-1], even.robot_theta[-1])


def test_heading_tracking_is_the_same_at_any_integration_step():
    # the tracking law runs once per period and moves are exact arcs, so a free robot's
    # trajectory does not depend on dt (it would if the law ran at every step: k_x dt = 1)
    coarse = _run(0.1, 0.1, _Log()).records
    fine = _run(0.025, 0.1, _Log()).records
    assert np.allclose(coarse.robot_xy, fine.robot_xy, atol=1e-12)
    assert np.allclose(coarse.robot_theta, fine.robot_theta, atol=1e-12)
    coupled = _run(0.025, None, _Log()).records     # the period falls with dt: another model
    assert np.abs(coupled.robot_xy - coarse.robot_xy).max() > 1e-3


def test_a_held_command_integrates_to_the_one_long_arc():
    for dt in (0.1, 0.02):
        w = world([(0.5, 0.5, 0.2)], time={"dt": dt, "control_period_s": 0.1})
        w.act(velocity(0.08, 0.7))
        x, y, th = arc_end(0.5, 0.5, 0.2, 0.08, 0.7, 0.1)
        assert w.robots.xy[0] == pytest.approx([x, y], abs=1e-12)
        assert w.robots.theta[0] == pytest.approx(th, abs=1e-12)
        chords = round(0.1 / dt) * 2 * (0.08 / 0.7) * math.sin(0.7 * dt / 2)  # per step
        assert w.robots.path_length[0] == pytest.approx(chords, rel=1e-9)


def test_a_put_down_lands_where_it_was_commanded_at_any_step():
    # picked up on the first period; the put-down is commanded at the pose the second
    # period starts from, while driving on: the puck lands at that pose's gripper point
    for dt in (0.1, 0.025):
        w = world([(0.5, 0.5, 0.0)], [(0.5 + G + 0.005, 0.5)],
                  time={"dt": dt, "control_period_s": 0.1})
        w.act(velocity(0.1, 0.0, GRIP_PICK))
        assert w.robots.holding[0] == 1
        x, y, th = w.robots.xy[0, 0], w.robots.xy[0, 1], w.robots.theta[0]
        w.act(velocity(0.1, 0.4, GRIP_DROP))
        assert w.robots.holding[0] == 0 and w.scratch.events[1] == 1
        assert w.pucks.xy[0] == pytest.approx([x + G * math.cos(th), y + G * math.sin(th)],
                                              abs=1e-12)
        assert w.robots.xy[0, 0] > x + 0.009             # and the robot drove on


def test_puck_ahead_covers_the_whole_period_path():
    # a 4 cm period in four 1 cm steps: the puck starts 1 cm beyond the zone's near edge
    # and ends behind the gripper point, so the zone passed over it in the first steps
    for dt in (0.4, 0.1):
        w = world([(0.5, 0.5, 0.0)], [(0.5 + G + 0.01, 0.5)],
                  time={"dt": dt, "control_period_s": 0.4})
        w.act(velocity(0.1, 0.0))
        assert w.sense()[0, OBS_PUCK_AHEAD] == 1


def test_blocked_says_whether_any_move_of_the_period_was_clipped():
    w = world([(1.5 - R - 0.001, 0.75, 0.0)])            # 1 mm from the east wall, facing it
    rb = w.robots
    sc = w.scratch

    def move(fresh):
        move_all(w.wp, rb, w.obst, w.rgrid, sc.cand, sc.events, sc.status, fresh)

    rb.v[0], rb.omega[0] = 0.1, 0.0
    move(True)
    assert rb.blocked[0] == 1                             # clipped at the wall
    rb.theta[0], rb.cs[0] = math.pi, (-1.0, 0.0)          # now facing away: a free move
    move(False)
    assert rb.blocked[0] == 1 and sc.events[2] == 1       # still within the same period
    move(True)
    assert rb.blocked[0] == 0                             # a new period starts clear
    assert w.sense()[0, OBS_BLOCKED] == 0


def test_beckers_scoop_rests_after_a_release_until_the_next_period():
    # three pucks in a row: the third makes the scoop release (threshold 3); a fourth
    # further on is not collected before the controller has seen the release
    line = [(0.5 + G + d, 0.5) for d in (0.002, 0.02, 0.04, 0.06)]
    outcomes = []
    for dt in (0.8, 0.1):
        w = world([(0.5, 0.5, 0.0)], line, gripper={"mode": "beckers"},
                  time={"dt": dt, "control_period_s": 0.8})
        w.act(velocity(0.1, 0.0))                         # 8 cm in one period
        assert w.scratch.events[3] == 1                   # one release
        assert w.robots.holding[0] == 0 and w.robots.grip_event[0] == 1
        outcomes.append(w.pucks.xy.copy())
    assert np.allclose(outcomes[0], outcomes[1], atol=1e-12)


@pytest.mark.parametrize("bad, field", [
    ({"dt": 0.03, "control_period_s": 0.1}, "time.control_period_s"),
    ({"dt": 0.1, "control_period_s": 0.05}, "time.control_period_s"),
])
def test_the_period_must_be_a_whole_multiple_of_dt(bad, field):
    with pytest.raises(ScenarioError, match=field.replace(".", r"\.")):
        build_scenario({"time": bad})


def test_a_period_may_not_turn_half_a_turn():
    with pytest.raises(ScenarioError, match=r"time\.control_period_s"):
        build_scenario({"time": {"dt": 0.1, "control_period_s": 1.0},
                        "robots": {"omega_max": 4.0}})


SMALL = swarm.apply_overrides(swarm.canonical_scenario(), [
    "arena.width=1.0", "arena.height=1.0", "robots.count=8", "pucks.grid_rows=6",
    "pucks.grid_cols=6", "time.limit_s=90", "time.record_every_s=10",
    "time.dt=0.025", "time.control_period_s=0.1"])


def _digest(res):
    from tests.swarm.test_determinism import digest
    return digest(res), res.events, res.path_length.tobytes()


def test_batch_python_and_threaded_paths_hold_commands_as_the_compiled_loop():
    from controllers.random_walk_numpy import CONTROLLER as RW_NUMPY
    compiled = swarm.run(SMALL, "random_walk", seed=6)
    assert compiled.events["pickups"] > 0 and compiled.n_steps == 3600
    assert _digest(swarm.run(SMALL, RW_NUMPY, seed=6)) == _digest(compiled)
    threaded = swarm.apply_overrides(SMALL, ["engine.threads=2"])
    for ctrl in ("random_walk", "immune_amygdala_advisor"):
        assert _digest(swarm.run(threaded, ctrl, seed=6)) == \
            _digest(swarm.run(SMALL, ctrl, seed=6))


def test_an_environment_step_is_one_control_period():
    pytest.importorskip("gymnasium")
    from swarm.envs import ForagingSim
    sim = ForagingSim(SMALL, seed=3)
    t0 = sim.obs[0, OBS_TIME]
    sim.cmd[:] = 0.0
    sim.cmd[:, CMD_MODE] = MODE_VELOCITY
    sim.step()
    assert sim.obs[0, OBS_TIME] - t0 == pytest.approx(0.1)
    assert sim.obs[0, OBS_DT] == pytest.approx(0.1)
