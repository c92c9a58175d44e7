"""The planar quadruped: physics model, servos, fall rule, phase estimator, tasks, robot API."""

from __future__ import annotations

import math

import numpy as np
import pytest

from legged.quadruped import body, phase, robot
from legged.quadruped.controller import (
    N_MODULES,
    NetworkDriver,
    coupling_links,
    group_links,
    module_names,
)
from legged.quadruped.episode import ConstantPose, SineGait, has_fallen, simulate
from legged.quadruped.spec import (
    N_JOINTS,
    QuadrupedSpec,
    joint_limits,
    stance_angle,
    total_mass,
)
from legged.quadruped.tasks import TROT, QuadrupedTask, score
from legged.stages import stage_masks
from swarm.kernels import rng

SPEC = QuadrupedSpec()
STANCE = np.array([stance_angle(SPEC, j) for j in range(N_JOINTS)])
LOW = np.array([joint_limits(SPEC, j)[0] for j in range(N_JOINTS)])
HIGH = np.array([joint_limits(SPEC, j)[1] for j in range(N_JOINTS)])


class RandomCommands:
    """Targets drawn uniformly from 1.5x the joint range, held for ``hold`` steps."""

    def __init__(self, seed: int, hold: int = 4) -> None:
        self.seed, self.hold = seed, hold

    def act(self, step: int, angles: np.ndarray) -> np.ndarray:
        k = step // self.hold
        mid, half = 0.5 * (LOW + HIGH), 0.5 * (HIGH - LOW)
        u = np.array([rng.uniform_range(self.seed, rng.STREAM_PLUGIN, j, k, 0, -1.5, 1.5)
                      for j in range(N_JOINTS)])
        return mid + u * half


# ---- the model --------------------------------------------------------------

def test_the_robot_weighs_about_as_much_as_an_aibo_ers7():
    assert 1.4 <= total_mass(SPEC) <= 1.9          # ERS-7: 1.65 kg


def test_a_bad_spec_field_is_refused_with_its_name():
    with pytest.raises(ValueError, match="servo_max_torque"):
        QuadrupedSpec(servo_max_torque=-1.0)
    with pytest.raises(ValueError, match="stance"):
        QuadrupedSpec(stance=(3.0, 0.7, -0.35))
    with pytest.raises(ValueError, match="whole multiple"):
        QuadrupedSpec(physics_dt=0.003)


def test_a_constant_standing_pose_stays_upright_for_ten_seconds():
    ep = simulate(SPEC, ConstantPose(STANCE), 10.0, "ground", stop_on_fall=False)
    assert ep.n_steps == round(10.0 / SPEC.control_dt)
    assert not ep.fell
    h0 = body.standing_height(SPEC)
    assert np.all(np.abs(ep.torso[:, 2]) < 0.05)                 # pitch below 3 degrees
    assert np.all(np.abs(ep.torso[:, 1] - h0) < 0.1 * h0)        # no sagging
    assert abs(ep.distance) < 0.01                               # no creeping
    assert np.all(ep.foot_heights[-1] < 0.002)                   # all four feet down


def test_the_standing_height_is_the_leg_chain_projected_by_hand():
    # stance (front) = (-0.35, 0.70, -0.35): thigh at -0.35, shank at +0.35, foot at 0 rad
    drop = (SPEC.thigh_length * math.cos(0.35) + SPEC.shank_length * math.cos(0.35)
            + SPEC.foot_length + SPEC.foot_radius)
    assert body.standing_height(SPEC) == pytest.approx(0.5 * SPEC.torso_height + drop)


@pytest.mark.parametrize("mode", ["air", "ground"])
def test_joint_angles_stay_within_limits_under_random_commands(mode):
    ep = simulate(SPEC, RandomCommands(seed=3), 4.0, mode, stop_on_fall=False)
    tol = 0.05     # rad; Chipmunk limits are soft: worst seen 0.036 on the ground (docs)
    assert np.all(ep.angles >= LOW - tol)
    assert np.all(ep.angles <= HIGH + tol)
    assert np.all(ep.targets >= LOW) and np.all(ep.targets <= HIGH)   # commands clipped
    # the commands did push against the limits: some joint got within 0.05 rad of one
    assert np.any(ep.angles <= LOW + 0.05) and np.any(ep.angles >= HIGH - 0.05)


def test_servo_speed_never_exceeds_its_limit_by_much():
    ep = simulate(SPEC, RandomCommands(seed=5, hold=10), 3.0, "air")
    speed = np.abs(np.diff(ep.angles, axis=0)) / SPEC.control_dt
    assert speed.max() <= SPEC.servo_max_speed * 1.1


def test_a_weak_servo_cannot_lift_what_a_strong_one_can():
    # hold the hips at +0.8 rad in the air (upside down): gravity loads the hip servo
    targets = STANCE.copy()
    targets[0::3] = 0.8
    strong = simulate(SPEC, ConstantPose(targets), 1.5, "air")
    weak = simulate(QuadrupedSpec(servo_max_torque=0.005), ConstantPose(targets), 1.5, "air")
    assert np.all(np.abs(strong.angles[-1, 0::3] - 0.8) < 0.05)
    assert np.all(np.abs(weak.angles[-1, 0::3] - 0.8) > 0.2)


def test_in_the_air_the_torso_does_not_move():
    ep = simulate(SPEC, RandomCommands(seed=1), 2.0, "air")
    assert np.all(ep.torso[:, 1] == SPEC.air_height)
    assert not ep.fell


def test_tipping_the_body_over_triggers_the_fall_detector():
    calm = simulate(SPEC, ConstantPose(STANCE), 3.0, "ground", torso_spin=12.0)
    assert not calm.fell                           # a small push is absorbed
    ep = simulate(SPEC, ConstantPose(STANCE), 3.0, "ground", torso_spin=30.0)
    assert ep.fell
    k = ep.fall_step
    tilted = abs(ep.torso[k, 2]) > SPEC.fall_tilt
    low = ep.torso[k, 1] < SPEC.fall_height_fraction * body.standing_height(SPEC)
    assert tilted or low
    # and no step before the detection met either condition
    h = SPEC.fall_height_fraction * body.standing_height(SPEC)
    assert np.all((np.abs(ep.torso[:k, 2]) <= SPEC.fall_tilt) & (ep.torso[:k, 1] >= h))


def test_limp_legs_collapse_the_robot_and_the_height_rule_sees_it():
    # wide joint ranges so that the limits cannot prop the body up (with the default
    # limits a limp robot comes to rest on its joint stops at 0.124 m: not a fall)
    limp = QuadrupedSpec(servo_max_torque=1e-4, limits_low=(-1.5, -0.2, -1.5),
                         limits_high=(1.5, 2.6, 1.5))
    ep = simulate(limp, ConstantPose(STANCE), 3.0, "ground")
    assert ep.fell
    assert abs(ep.torso[ep.fall_step, 2]) < limp.fall_tilt            # not by tilting
    assert ep.torso[ep.fall_step, 1] < limp.fall_height_fraction * body.standing_height(limp)


def test_the_fall_rule_on_hand_picked_poses():
    h = 0.2
    assert not has_fallen(SPEC, 0.19, 0.1, h)
    assert has_fallen(SPEC, 0.19, SPEC.fall_tilt + 0.01, h)
    assert has_fallen(SPEC, 0.19, -SPEC.fall_tilt - 0.01, h)
    assert has_fallen(SPEC, 0.19, 2 * math.pi + SPEC.fall_tilt + 0.01, h)   # wrapped
    assert has_fallen(SPEC, SPEC.fall_height_fraction * h - 1e-6, 0.0, h)


# ---- phase estimator -----------------------------------------------------------

@pytest.mark.parametrize("f", [0.63, 1.0, 1.37, 2.41])
def test_the_phase_estimator_recovers_known_lags_of_synthetic_signals(f):
    dt, n = 0.032, 150
    t = np.arange(n) * dt
    lags = np.array([rng.uniform(int(f * 100), rng.STREAM_PLUGIN, k, 0, 0) for k in range(6)])
    lags[0] = 0.0
    sig = np.stack([np.sin(2 * np.pi * (f * t - lag)) + 0.4 for lag in lags])
    sig[2] = np.sign(sig[2] - 0.4)                           # a square wave
    sig[3] = 2 / np.pi * np.arcsin(np.sin(2 * np.pi * (f * t - lags[3])))   # a triangle
    sig[4] += 0.1 * np.array([rng.normal(7, rng.STREAM_PLUGIN, 4, i, 0) for i in range(n)])
    est = phase.estimate_phases(sig, dt)
    assert est.frequency == pytest.approx(f, rel=0.02)
    err = np.abs((est.lags - lags + 0.5) % 1.0 - 0.5)
    assert np.all(err < 0.02), (est.lags, lags)
    assert np.all(est.coherence[[0, 1, 3, 5]] > 0.9)
    assert 0.7 < est.coherence[2] < 0.9                       # square: 8/pi^2 = 0.81


def test_the_phase_estimator_gives_zero_for_flat_signals_and_low_coherence_for_noise():
    est = phase.estimate_phases(np.ones((3, 100)), 0.032)
    assert est.frequency == 0.0 and np.all(est.amplitudes == 0.0)
    noise = np.array([[rng.normal(1, rng.STREAM_PLUGIN, k, i, 0) for i in range(200)]
                      for k in range(2)])
    assert np.all(phase.estimate_phases(noise, 0.032).coherence < 0.3)


# ---- tasks and fitness ----------------------------------------------------------

def _air(task_kind: str, driver) -> float:
    task = QuadrupedTask(task_kind, duration=5.0, transient=1.0)
    return score(simulate(SPEC, driver, task.duration, "air"), task, SPEC)


def test_a_scripted_trot_scores_high_on_the_phase_task_and_a_pace_scores_lower():
    trot = _air("phase", SineGait(SPEC, 1.2, 0.5, TROT))
    pace = _air("phase", SineGait(SPEC, 1.2, 0.5, (0.0, 0.5, 0.0, 0.5)))
    # pace agrees with trot on RF (0.5) and disagrees by 0.5 cycle on LH and RH
    assert trot > 0.8
    assert pace == pytest.approx(trot / 3, rel=0.15)


def test_oscillation_scores_a_slow_swing_near_one_and_a_still_or_fast_joint_zero():
    assert _air("oscillate", SineGait(SPEC, 1.0, 0.5, TROT)) > 0.85
    assert _air("oscillate", ConstantPose(STANCE)) < 1e-9
    assert _air("oscillate", SineGait(SPEC, 6.0, 0.5, TROT)) == 0.0      # above f_max


def test_the_walk_fitness_is_zero_when_the_robot_falls():
    task = QuadrupedTask("walk", duration=3.0)
    limp = QuadrupedSpec(servo_max_torque=1e-4, limits_low=(-1.5, -0.2, -1.5),
                         limits_high=(1.5, 2.6, 1.5))
    ep = simulate(limp, SineGait(limp, 1.2, 0.5, TROT), 3.0, "ground", stop_on_fall=False)
    assert ep.fell and score(ep, task, limp) == 0.0


# ---- the controller and the robot interface ---------------------------------------

def test_the_network_has_24_ihus_and_16_coupling_inputs_each():
    net = robot.build_network()
    assert net.n_modules == N_MODULES == 24
    names = module_names()
    groups = {n: names.index(n) // 2 % 3 for n in names}
    for dst in names:
        srcs = [s for s, d in coupling_links() if d == dst]
        assert len(srcs) == 16 and all(groups[s] != groups[dst] for s in srcs)
        inside = [s for s, d in group_links() if d == dst]
        assert len(inside) == 6 and all(groups[s] == groups[dst] for s in inside)


def test_the_staged_protocol_evolves_8_88_144_384_genes():
    net = robot.build_network()
    masks = stage_masks(net, robot.stages("staged"))
    # 2 modules x 3 + 2 links; 22 x 3 + 22; 24 x 6; 24 x 16
    assert [int(m.sum()) for m in masks] == [8, 88, 144, 384]
    assert not np.any(np.sum(masks, axis=0) > 1)               # each gene in one stage
    single = stage_masks(net, robot.stages("single"))
    assert int(single[0].sum()) == net.n_params == 624
    gens = sum(s.generations for s in robot.stages("staged"))
    assert robot.stages("single")[0].generations == gens       # same evaluation budget


def test_an_unknown_protocol_names_the_valid_ones():
    with pytest.raises(ValueError, match="staged"):
        robot.stages("stagged")


def test_silent_or_inactive_motor_ihus_hold_the_stance_pose():
    net = robot.build_network()
    for active in (np.zeros(24, bool), np.ones(24, bool)):
        ep = simulate(SPEC, NetworkDriver(net, np.zeros(net.n_params), active, SPEC, 0),
                      1.0, "air")
        assert np.all(np.abs(ep.targets - STANCE) < 1e-12)
        assert np.all(np.abs(ep.angles[-1] - STANCE) < 0.02)


def _genome(seed: int) -> np.ndarray:
    net = robot.build_network()
    return np.array([rng.uniform_range(seed, rng.STREAM_PLUGIN, 0, i, 0, -0.5, 0.5)
                     for i in range(net.n_params)])


def test_the_same_genome_gives_the_same_distance():
    task = QuadrupedTask("walk", duration=2.0)
    g = _genome(11)
    a = robot.run(g, np.ones(24, bool), task, seed=0, stop_on_fall=False)
    b = robot.run(g, np.ones(24, bool), task, seed=0, stop_on_fall=False)
    assert a.distance == b.distance
    assert np.array_equal(a.angles, b.angles)
    assert robot.evaluate(g, np.ones(24, bool), task, 0) == robot.evaluate(
        g, np.ones(24, bool), task, 0)


def test_sensor_noise_depends_on_the_seed_only():
    task = QuadrupedTask("oscillate", duration=1.0, transient=0.25,
                         world=(("sensor_noise", 0.05),))
    g = _genome(2)
    act = np.ones(24, bool)
    a, b = (robot.run(g, act, task, seed=s).angles for s in (4, 4))
    c = robot.run(g, act, task, seed=5).angles
    assert np.array_equal(a, b) and not np.array_equal(a, c)
