"""Khepera fitness measures the task: exact term weights, hand-written controllers ordered
as a designer would order them, a gripper that cannot chatter faster than it moves, and
inheritance that reproduces the previous stage exactly."""

import math

import numpy as np
import pytest

from legged.evolve import evolve
from legged.ga import GAParams
from legged.khepera import robot as R
from legged.khepera import world as W
from legged.khepera.params import KheperaParams
from legged.stages import active_modules, own_masks

NET = R.build_network()
ALL = np.ones(11, bool)


def _stats(**kw):
    base = dict(motion=0.0, coverage=0.0, sensed=0, grasped=0, outside=0, touch_steps=0,
                grasps=0, drops=0, lifted=0, holding=0.0, steps=400)
    base.update(kw)
    return R.EpisodeStats(**base)


# every term alone, with the value the documented formula gives (module docstring)
@pytest.mark.parametrize("kw,explore,grasp,outside", [
    (dict(motion=0.6), 0.3, 0.15, 0.15),
    (dict(coverage=0.4), 0.2, 0.1, 0.1),
    (dict(motion=-0.5), -0.25, -0.125, -0.125),
    (dict(sensed=3), 0.0, 0.6, 0.6),
    (dict(grasped=2, grasps=2), 0.0, 2.0, 2.0),
    (dict(grasped=1, grasps=6), 0.0, 1.0 - 1.25, 1.0 - 1.25),   # 5 re-grasps, 0.25 each
    (dict(holding=0.25), 0.0, 0.5, 0.25),
    (dict(lifted=2), 0.0, 0.0, 1.0),
    (dict(outside=2), 0.0, 0.0, 6.0),
    (dict(touch_steps=100, drops=4, steps=800), 0.0, 0.0, 0.0),  # not rewarded themselves
])
def test_every_fitness_term_has_its_documented_weight(kw, explore, grasp, outside):
    s = _stats(**kw)
    assert R.fitness_of("explore", s) == pytest.approx(explore, abs=1e-12)
    assert R.fitness_of("grasp", s) == pytest.approx(grasp, abs=1e-12)
    assert R.fitness_of("outside", s) == pytest.approx(outside, abs=1e-12)


def test_a_full_episode_record_sums_its_terms():
    s = _stats(motion=0.5, coverage=0.3, sensed=4, grasped=3, grasps=5, holding=0.5,
               lifted=2, outside=1)
    x = 0.5 * (0.5 + 0.3)
    assert R.fitness_of("explore", s) == pytest.approx(x)
    assert R.fitness_of("grasp", s) == pytest.approx(3 + 2 * 0.5 + 0.2 * 4 + 0.5 * x - 0.5)
    assert R.fitness_of("outside", s) == pytest.approx(3 * 1 + 0.5 * 2 + 3 + 0.5 + 0.2 * 4
                                                       + 0.5 * x - 0.5)
    with pytest.raises(ValueError, match="fitness"):
        R.fitness_of("carry", s)


def test_the_regrasp_price_is_a_task_setting_carried_by_every_stage():
    s = _stats(grasped=1, grasps=6, outside=1)         # 5 re-grasps
    assert R.fitness_of("outside", s, 1.0) == pytest.approx(3 + 1 - 5.0)
    assert R.fitness_of("grasp", s, 0.0) == pytest.approx(1.0)
    assert R.fitness_of("explore", s, 1.0) == 0.0      # explore counts no grasps
    with pytest.raises(ValueError, match="regrasp_cost"):
        R.fitness_of("outside", s, -0.5)
    for protocol in R.PROTOCOLS:
        tasks = [st.task for st in R.stages(protocol, (2, 2, 2), 1, regrasp_cost=1.0)]
        assert {t.regrasp_cost for t in tasks} == {1.0}
    assert {st.task.regrasp_cost for st in R.stages("staged")} == {R.REGRASP_COST}


# ---- hand-written controllers: what a designer means by "explores" ---------------

def _genome(wheels=(0.0, 0.0)):
    g = np.zeros(NET.n_params)
    for name, y in zip(("wheel_l", "wheel_r"), wheels, strict=True):
        g[NET.slices[name].start + 2] = math.atanh(y)
    g[NET.slices["arm"].start + 2] = -0.5
    g[NET.slices["gripper"].start + 2] = -0.5
    return g


def jitter():
    """Full forward one tick, full back the next: each wheel IHU negates its last speed."""
    g = _genome()
    for w in ("wheel_l", "wheel_r"):
        g[NET.slices[w].start] = -3.0          # w_own: x_own = last executed speed
        g[NET.slices[w].start + 2] = 0.3       # a kick to start
    return g


def spin():
    return _genome((-0.5, 0.5))


def straight():
    return _genome((0.9, 0.9))


def wall_follower():
    """Forward with a right turn bias; right-side and front IR turn it left (wall on the right)."""
    g = _genome((0.0, 0.0))
    g[NET.slices["wheel_l"].start + 2] = 0.9 + 0.3
    g[NET.slices["wheel_r"].start + 2] = 0.9 - 0.3
    for ir, w in (("ir5", 1.0), ("ir4", 1.0), ("ir3", 2.0), ("ir2", 2.0)):
        g[NET.slices[f"{ir}->wheel_l"].start] = -w
        g[NET.slices[f"{ir}->wheel_r"].start] = w
    for i in range(6):
        g[NET.slices[f"ir{i}"].start] = 2.0    # the IR IHU passes its reading on
    return g


P_EMPTY = KheperaParams(steps=400, n_objects=0)


def _explore(genome, params=P_EMPTY, seeds=range(6)):
    return [R.fitness_of("explore", R.episode(genome, ALL, params, s, R.TRAIN_VARIATION))
            for s in seeds]


def test_jittering_and_spinning_score_about_zero_and_a_wall_follower_scores_most():
    jit, spn, lin, wf = (np.mean(_explore(g())) for g in (jitter, spin, straight,
                                                          wall_follower))
    assert abs(jit) < 0.03 and abs(spn) < 0.03
    assert max(jit, spn) + 0.03 < lin < wf - 0.15
    assert wf > 0.3


def test_the_jitter_controller_really_alternates_and_stays_put():
    s, traj, _ = R._run(jitter(), ALL, P_EMPTY, 2, True)
    step = np.diff(traj[:, :2], axis=0)
    heading = np.stack([np.cos(traj[:-1, 2]), np.sin(traj[:-1, 2])], 1)
    fwd = np.sum(step * heading, axis=1)
    assert np.mean(np.sign(fwd[10:-1]) != np.sign(fwd[11:])) > 0.95    # flips every step
    assert np.hypot(*(traj[-1, :2] - traj[0, :2])) < 0.02
    assert s.coverage <= 1 / 59


def test_objects_in_the_way_still_order_the_controllers():
    p = KheperaParams(steps=400)
    jit, lin, wf = (np.mean(_explore(g(), p)) for g in (jitter, straight, wall_follower))
    assert jit < lin < wf


# ---- the gripper's travel time ---------------------------------------------------

def test_an_actuator_reaches_its_commanded_state_after_its_travel_time():
    state, target, timer = 0, 0, 0
    seen = []
    for t in range(12):
        state, target, timer = W.travel_step(state, target, timer, 1 if t < 2 else 0, 5)
        seen.append(state)
    # closing starts at t=0 and ends at t=4; the open command at t=2 is ignored until the
    # movement ends; opening starts at t=5 and ends at t=9
    assert seen == [0, 0, 0, 0, 1, 1, 1, 1, 1, 0, 0, 0]
    assert W.travel_position(0, 1, 5, 5) == -1.0
    assert W.travel_position(0, 1, 2, 5) == pytest.approx(-1 + 2 * 3 / 5)
    assert W.travel_position(1, 1, 0, 5) == 1.0


@pytest.mark.parametrize("n_travel,bound", [(1, 200), (5, 40)])
def test_a_command_flipping_every_step_closes_at_most_once_per_close_open_cycle(n_travel,
                                                                               bound):
    state, target, timer, closes = 0, 0, 0, 0
    for t in range(400):
        old = state
        state, target, timer = W.travel_step(state, target, timer, t % 2 == 0, n_travel)
        closes += old == 0 and state == 1
    assert closes == bound


def test_travel_steps_follow_the_documented_times():
    p = KheperaParams()
    assert W.travel_steps(p.grip_time, p.dt) == 5 and W.travel_steps(p.arm_time, p.dt) == 5
    assert W.travel_steps(0.01, 0.1) == 1


def test_a_chattering_gripper_in_an_episode_is_bounded_by_its_travel_time():
    """Gripper IHU negating its own position: commands flip as fast as the gripper allows."""
    g = wall_follower()
    g[NET.slices["gripper"].start] = -3.0        # w_own on the gripper position
    g[NET.slices["gripper"].start + 2] = 0.0
    p = KheperaParams(steps=400)
    for seed in range(3):
        s, traj, _ = R._run(g, ALL, p, seed, True, R.TRAIN_VARIATION)
        closes = int(np.sum((traj[:-1, 4] == 0) & (traj[1:, 4] == 1)))
        assert closes == 400 // 10               # one close-open cycle = 10 steps
        assert s.grasps <= closes


# ---- inheritance reproduces the previous stage ----------------------------------

def test_the_champion_with_zero_new_genes_reproduces_the_previous_stage_exactly(tmp_path,
                                                                                monkeypatch):
    calls = []
    real = R.evaluate

    def rec(genome, active, task, seed):
        f = real(genome, active, task, seed)
        calls.append((np.array(genome), np.array(active), task, int(seed), f))
        return f

    monkeypatch.setattr(R, "evaluate", rec)
    params = KheperaParams(steps=80)
    stages = R.stages("staged", (3, 1, 1), 1, params)
    res = evolve("khepera", "staged", 3, tmp_path, GAParams(pop_size=6), stages=stages)
    champ0, f0 = res.stage_champions[0]
    own1 = own_masks(NET, stages)[1]
    g, active1, task1, seed1, _ = calls[3 * 6]                     # stage 2, generation 0
    assert np.array_equal(g, np.where(own1, 0.0, champ0))
    assert np.array_equal(active1, active_modules(NET, stages, 1))
    # the same behaviour, step for step, on the new stage's first episode
    active0 = active_modules(NET, stages, 0)
    new = R._run(g, active1, params, seed1, True, task1.variation)
    old = R._run(champ0, active0, params, seed1, True, task1.variation)
    assert new[0] == old[0]
    assert np.array_equal(new[1], old[1]) and np.array_equal(new[2], old[2])
    # and the recorded stage-1 fitness, on the episode that recorded it
    rec_seed = next(s for gg, _, _, s, f in calls[:3 * 6] if np.array_equal(gg, champ0)
                    and f == f0)
    assert real(g, active1, stages[0].task, rec_seed) == f0


def grasp_and_hold():
    """Hand-made champion: drive straight; close the gripper while the barrier sees an object."""
    g = straight()
    g[NET.slices["barrier"].start] = 2.0                 # y_barrier = tanh(2 x_barrier)
    g[NET.slices["gripper"].start + 2] = -1.0            # open by default
    g[NET.slices["barrier->gripper"].start] = 3.0        # ... closed when an object is in
    return g


def test_a_hand_made_grasp_and_hold_champion_grasps_once_per_object_without_chatter():
    p = KheperaParams(steps=300, n_objects=12)            # a crowded arena: it meets objects
    episodes = [R.episode(grasp_and_hold(), ALL, p, s, R.TRAIN_VARIATION) for s in range(40)]
    assert sum(e.grasped for e in episodes) >= 4          # it does meet and grasp objects
    for e in episodes:
        assert e.grasps == e.grasped <= 1                 # one grasp, then it holds on
        assert e.drops == 0
    held = [e.holding for e in episodes if e.grasped]
    assert min(held) > 0.05
    assert R.fitness_of("grasp", episodes[0]) == pytest.approx(
        episodes[0].grasped + 2 * episodes[0].holding + 0.2 * episodes[0].sensed
        + 0.25 * (episodes[0].motion + episodes[0].coverage))
