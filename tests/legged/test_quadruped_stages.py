"""Quadruped stages as the chapter builds them: inheritance, the stage-2 copy, conditions."""

from __future__ import annotations

import numpy as np
import pytest

from legged import ga as ga_mod
from legged.conditions import Variation
from legged.evolve import episode_seed, evolve, read_checkpoint
from legged.ga import GAParams
from legged.ihu import connection_name
from legged.quadruped import body, robot, validation
from legged.quadruped.conditions import START_POSE_RAD, TRAINING, episode_world
from legged.quadruped.controller import (
    NetworkDriver,
    copy_joint_module,
    motor_name,
    pair_links,
    sensor_name,
)
from legged.quadruped.episode import simulate
from legged.quadruped.spec import N_JOINTS, QuadrupedSpec, stance_angle
from legged.quadruped.tasks import QuadrupedTask, task_spec
from legged.stages import active_modules, inherit_base, own_masks, stage_masks
from swarm.kernels import rng

NET = robot.build_network()
DEFAULT = QuadrupedSpec()

# A stage-1 module (LF.J1 sensor and motor IHU: w_own, w_ii, b each; then the links
# pos->mot, mot->pos) that oscillates well: the stage-1 genes of population 0 of the
# earlier quadruped study (tuning data). Only an input here; its scores are computed.
GOOD_JOINT_MODULE = (-0.3534778893013135, 0.8767998632646894, 0.11119329364452435,
                     0.4244412907802599, 0.8562878734896329, -0.16741077130227056,
                     0.49692223002772545, -0.6592842879387715)


def _ramp() -> np.ndarray:
    return np.arange(NET.n_params, dtype=np.float64) * 0.001 - 0.3


# ---- the stage-2 copy -----------------------------------------------------------------

def test_copying_a_joint_module_sets_every_joints_module_and_nothing_else():
    g = _ramp()
    out = copy_joint_module(NET, g, 0, range(1, N_JOINTS))
    sl = NET.slices
    changed = np.zeros(NET.n_params, bool)
    for j in range(1, N_JOINTS):
        for name_of in (sensor_name, motor_name):
            assert np.array_equal(out[sl[name_of(j)]], g[sl[name_of(0)]])
            changed[sl[name_of(j)]] = True
        for (a, b), (c, d) in zip(pair_links([j]), pair_links([0]), strict=True):
            assert out[sl[connection_name(a, b)]] == g[sl[connection_name(c, d)]]
            changed[sl[connection_name(a, b)]] = True
    assert np.array_equal(out[~changed], g[~changed])
    assert int(changed.sum()) == 11 * (2 * 3 + 2)            # 88: stage 2's own genes


def test_the_stage_2_hook_only_sets_stage_2_genes_and_the_machinery_accepts_it():
    stages = robot.stages("staged")
    own = own_masks(NET, stages)
    champion = np.where(own[0], _ramp(), 0.0)                # a stage-1 champion
    base = inherit_base(NET, stages[1], champion, own[1])
    assert np.array_equal(base[~own[1]], champion[~own[1]])
    want = copy_joint_module(NET, champion, 0, range(1, N_JOINTS))
    assert np.array_equal(base, want)


def test_stage_2_generation_0_holds_the_copy_and_it_oscillates_every_joint(tmp_path):
    stages = tuple(s._replace(generations=g) for s, g in
                   zip(robot.stages("staged_smoke"), (3, 1, 1, 1), strict=True))
    ga = GAParams(pop_size=6)
    evolve("quadruped", "staged_smoke", 11, tmp_path, ga, stages=stages, max_generations=3)
    meta, arr = read_checkpoint(tmp_path / "checkpoint.npz")
    champion = arr["champions"][0]
    own = own_masks(NET, stages)
    base = inherit_base(NET, stages[1], champion, own[1])
    state = ga_mod.init(ga, int(rng.derive_seeds(11, 4)[1]), base, stage_masks(NET, stages)[1],
                        seed_mask=own[1])
    assert np.array_equal(state.population[0], copy_joint_module(NET, champion, 0,
                                                                  range(1, N_JOINTS)))
    # the rest start near the copy, on stage 2's own genes only
    d = state.population[1:] - state.population[0]
    assert np.all(d[:, ~own[1]] == 0.0) and 0.0 < np.abs(d).max() < 1.0


def test_a_well_oscillating_stage_1_module_copied_to_all_joints_scores_near_one():
    stages = robot.stages("staged")
    own = own_masks(NET, stages)
    g1 = np.zeros(NET.n_params)
    g1[own[0]] = GOOD_JOINT_MODULE
    a1, a2 = active_modules(NET, stages, 0), active_modules(NET, stages, 1)
    g2 = robot.inherit_first_joint(NET, g1, own[1])
    for seed in (0, 1):                          # two varied episodes (training conditions)
        assert robot.evaluate(g1, a1, stages[0].task, seed) > 0.95
        assert robot.evaluate(g2, a2, stages[1].task, seed) > 0.95      # measured 0.98
    # without the copy (the other joints' modules at 0) stage 2 starts near 1/12: LF.J1
    # alone, plus the little the actuator noise makes the silent joints score
    assert robot.evaluate(g1, a2, stages[1].task, 0) < 0.15


# ---- the stage-3 champion at stage-4 generation 0 -----------------------------------------

@pytest.mark.parametrize("protocol", ["staged_smoke", "unfrozen_smoke"])
def test_the_zero_coupling_stage_3_champion_reproduces_its_stage_3_fitness_in_stage_4(
        tmp_path, protocol):
    stages = tuple(s._replace(generations=g) for s, g in
                   zip(robot.stages(protocol), (1, 1, 2, 1), strict=True))
    ga = GAParams(pop_size=4)
    seed = 3
    res = evolve("quadruped", protocol, seed, tmp_path, ga, stages=stages, max_generations=4)
    champ3, fit3 = res.stage_champions[2]
    # the generation that recorded it, and that generation's episode seeds
    log3 = res.log[res.log[:, 0] == 2]
    g = int(log3[np.flatnonzero(log3[:, 3] == fit3)[0], 1])
    stage_seeds = rng.derive_seeds(seed, len(stages))
    seeds3 = [episode_seed(int(stage_seeds[2]), g, e) for e in range(stages[2].episodes)]
    # stage 4's first population, built as evolve builds it
    own = own_masks(NET, stages)
    base = inherit_base(NET, stages[3], champ3, own[3])
    pop = ga_mod.init(ga, int(stage_seeds[3]), base, stage_masks(NET, stages)[3],
                      seed_mask=own[3]).population
    coupling = own[3]
    assert np.all(pop[0][coupling] == 0.0) and np.array_equal(pop[0][~coupling],
                                                              champ3[~coupling])
    assert np.any(pop[1][coupling] != 0.0)                    # the others are seeded near it
    assert np.max(np.abs(pop[1:, coupling])) < 1.0
    a4 = active_modules(NET, stages, 3)
    again = np.mean([robot.evaluate(pop[0], a4, stages[2].task, s) for s in seeds3])
    assert again == fit3
    # and behaves identically on the ground, where stage 4 evaluates it
    walk = stages[3].task
    a = robot.run(pop[0], a4, walk, 7).angles
    b = robot.run(champ3, active_modules(NET, stages, 2), walk, 7).angles
    assert np.array_equal(a, b)


# ---- varied conditions ---------------------------------------------------------------

def test_a_nominal_episode_is_the_unvaried_simulation_bit_for_bit():
    task = QuadrupedTask("walk", duration=1.5, transient=0.5)
    g = _ramp() * 0.5
    act = np.ones(24, bool)
    ep = robot.run(g, act, task, 4)
    ref = simulate(DEFAULT, NetworkDriver(NET, g, act, DEFAULT, 4), 1.5, "ground")
    assert np.array_equal(ep.angles, ref.angles) and np.array_equal(ep.torso, ref.torso)


def test_training_conditions_vary_with_the_seed_within_their_ranges():
    specs = [episode_world(DEFAULT, TRAINING, s) for s in range(40)]
    fr = np.array([w.ground_friction for w, _, _ in specs]) / DEFAULT.ground_friction
    ms = np.array([w.torso_mass for w, _, _ in specs]) / DEFAULT.torso_mass
    assert fr.min() >= 0.75 and fr.max() <= 1.25 and fr.max() - fr.min() > 0.3
    assert ms.min() >= 0.9 and ms.max() <= 1.1 and ms.max() - ms.min() > 0.1
    sn = np.array([w.sensor_noise for w, _, _ in specs])
    an = np.array([w.actuator_noise for w, _, _ in specs])
    assert 0.0 <= sn.min() and sn.max() <= 0.02 and 0.0 <= an.min() and an.max() <= 0.02
    offs = np.array([o for _, o, _ in specs])
    assert np.abs(offs).max() <= START_POSE_RAD and np.abs(offs).max() > 0.09
    assert episode_world(DEFAULT, TRAINING, 3)[1] == episode_world(DEFAULT, TRAINING, 3)[1]


def test_the_held_out_worlds_lie_outside_the_training_ranges():
    fr = dict(validation.WORLDS[0].world)["ground_friction"]
    assert fr < 0.75 * DEFAULT.ground_friction
    assert dict(validation.WORLDS[1].world)["torso_mass"] > 1.1 * DEFAULT.torso_mass
    assert dict(validation.WORLDS[2].world)["servo_max_torque"] < DEFAULT.servo_max_torque
    assert dict(validation.WORLDS[3].world)["control_dt"] != DEFAULT.control_dt
    assert dict(validation.WORLDS[4].world)["sensor_noise"] > TRAINING.sensor_noise[1]
    assert validation.LONG.variation.duration == 2.0


def test_a_start_pose_offset_is_the_robots_pose_at_time_zero():
    offsets = [0.05 * ((-1) ** j) for j in range(N_JOINTS)]
    r = body.build(DEFAULT, "ground", offsets)
    ang = [0.0] * N_JOINTS
    body.read_angles(r, ang)
    want = [stance_angle(DEFAULT, j) + offsets[j] for j in range(N_JOINTS)]
    assert ang == pytest.approx(want, abs=1e-12)
    lowest = min(body.foot_heights(r))
    assert abs(lowest) < 1e-9                      # placed with its lowest foot on the floor


def test_actuator_noise_moves_the_targets_and_depends_on_the_seed_only():
    g = np.zeros(NET.n_params)
    act = np.ones(24, bool)
    noisy = QuadrupedTask("oscillate", duration=0.5, transient=0.1,
                          variation=Variation(actuator_noise=(0.05, 0.05), start_pose=0.0))
    a, b = (robot.run(g, act, noisy, 2).targets for _ in range(2))
    c = robot.run(g, act, noisy, 3).targets
    quiet = robot.run(g, act, noisy._replace(variation=Variation(start_pose=0.0)), 2).targets
    assert np.array_equal(a, b) and not np.array_equal(a, c)
    stance = np.array([stance_angle(DEFAULT, j) for j in range(N_JOINTS)])
    assert np.all(quiet == stance) and np.abs(a - stance).max() > 0.01


def test_the_episode_world_of_a_task_with_overrides_keeps_them():
    task = QuadrupedTask("walk", world=(("servo_max_torque", 0.45),), variation=TRAINING)
    w, _, _ = episode_world(task_spec(task), task.variation, 1)
    assert w.servo_max_torque == 0.45


# ---- the fast Chipmunk path ------------------------------------------------------------

def test_the_direct_chipmunk_calls_give_the_public_api_episode_bit_for_bit(monkeypatch):
    g = _ramp() * 0.8
    act = np.ones(24, bool)
    fast = simulate(DEFAULT, NetworkDriver(NET, g, act, DEFAULT, 0), 1.5, "ground",
                    stop_on_fall=False)

    def drive(r, targets, angles, gain, vmax):
        for j in range(N_JOINTS):
            r.motors[j].rate = -min(vmax, max(-vmax, gain * (targets[j] - angles[j])))

    def step(r, dt, n):
        for _ in range(n):
            r.space.step(dt)

    monkeypatch.setattr(body, "read_angles", body.read_angles_public)
    monkeypatch.setattr(body, "drive_servos", drive)
    monkeypatch.setattr(body, "step_physics", step)
    public = simulate(DEFAULT, NetworkDriver(NET, g, act, DEFAULT, 0), 1.5, "ground",
                      stop_on_fall=False)
    assert np.array_equal(fast.angles, public.angles)
    assert np.array_equal(fast.torso, public.torso)
