"""Every quadruped fitness term and gait criterion on hand-made statistics with exact values."""

from __future__ import annotations

import numpy as np
import pytest

from legged.quadruped import body, gait, phase
from legged.quadruped.episode import Episode
from legged.quadruped.gait import CRITERIA, GaitMeasures
from legged.quadruped.spec import N_JOINTS, QuadrupedSpec, joint_limits, stance_angle
from legged.quadruped.tasks import (
    TROT,
    QuadrupedTask,
    frequency_term,
    group_term,
    oscillation_term,
    phase_score,
    score,
    swing_term,
    walk_fitness,
)

DEFAULT = QuadrupedSpec()
WALK = QuadrupedTask("walk", duration=4.0, transient=1.0)
STANCE = np.array([stance_angle(DEFAULT, j) for j in range(N_JOINTS)])


# ---- the terms ------------------------------------------------------------------

def test_the_swing_term_is_the_swing_over_the_wanted_swing_capped_at_one():
    # wanted swing = amplitude 0.25 x range 2.0 rad = 0.5 rad
    assert swing_term(0.25, 2.0, 0.25) == 0.5
    assert swing_term(0.5, 2.0, 0.25) == 1.0
    assert swing_term(1.5, 2.0, 0.25) == 1.0          # capped: more swing earns nothing
    assert swing_term(0.0, 2.0, 0.25) == 0.0


def test_the_frequency_term_is_one_inside_the_gait_band_and_zero_outside():
    assert frequency_term(0.5, 0.5, 3.0) == 1.0       # both ends belong to the band
    assert frequency_term(3.0, 0.5, 3.0) == 1.0
    assert frequency_term(1.7, 0.5, 3.0) == 1.0
    assert frequency_term(0.49, 0.5, 3.0) == 0.0
    assert frequency_term(3.01, 0.5, 3.0) == 0.0
    assert frequency_term(0.0, 0.5, 3.0) == 0.0       # no oscillation at all


def test_the_oscillation_term_multiplies_swing_coherence_and_frequency():
    task = QuadrupedTask("oscillate")                 # amplitude 0.25, band 0.5-3 Hz
    assert oscillation_term(0.25, 2.0, 0.75, 1.0, task) == 0.5 * 0.75
    assert oscillation_term(1.0, 2.0, 0.75, 1.0, task) == 0.75
    assert oscillation_term(1.0, 2.0, 0.75, 4.0, task) == 0.0
    assert oscillation_term(1.0, 2.0, 0.0, 1.0, task) == 0.0


def test_the_group_term_is_mean_oscillation_times_mean_lag_agreement():
    assert group_term(np.array([1.0, 0.5, 0.5, 1.0]), np.array([1.0, 0.5, 0.0])) == 0.75 * 0.5
    assert group_term(np.ones(4), np.ones(3)) == 1.0
    assert group_term(np.ones(4), np.zeros(3)) == 0.0


def test_the_lag_agreement_is_one_in_phase_half_a_quarter_off_zero_in_antiphase():
    got = phase.lag_agreement(np.array([0.5, 0.25, 0.0, 0.75]), np.array([0.5, 0.5, 0.5, 0.5]))
    assert got == pytest.approx([1.0, 0.5, 0.0, 0.5], abs=1e-15)


def test_the_walk_fitness_rewards_forward_distance_only_and_nothing_after_a_fall():
    assert walk_fitness(False, 1.5, 0.5) == 0.75
    assert walk_fitness(False, 3.0, 0.5) == 1.5        # linear in the distance
    assert walk_fitness(False, 1.5, 0.25) == 0.375      # and in the phase score
    assert walk_fitness(False, -1.5, 0.5) == 0.0        # walking backwards earns nothing
    assert walk_fitness(False, 0.0, 0.5) == 0.0
    assert walk_fitness(True, 1.5, 0.5) == 0.0          # a fall voids the distance
    assert walk_fitness(True, -1.5, 0.5) == 0.0


# ---- the walk score of a hand-made episode --------------------------------------------

def _episode(distance: float, fell: bool = False, n: int = 125, f: float = 1.25,
             lags: tuple = TROT) -> Episode:
    """A recorded trot: every joint a sine about its stance, the torso moving ``distance``."""
    dt = DEFAULT.control_dt
    t = np.arange(n) * dt
    half = np.array([0.5 * (joint_limits(DEFAULT, j)[1] - joint_limits(DEFAULT, j)[0])
                     for j in range(N_JOINTS)])
    lag = np.array([lags[j // 3] for j in range(N_JOINTS)])
    angles = STANCE + 0.4 * half * np.sin(2 * np.pi * (f * t[:, None] - lag))
    h = body.standing_height(DEFAULT)
    torso = np.stack([np.linspace(0.0, distance, n), np.full(n, h), np.zeros(n)], axis=1)
    return Episode(dt, angles, angles.copy(), torso, np.zeros((n, 4)), 0.0, fell,
                   n // 2 if fell else -1)


def test_a_forward_trot_scores_distance_times_its_phase_score_and_backwards_scores_zero():
    fwd, back = _episode(0.8), _episode(-0.8)
    p = phase_score(fwd, WALK, DEFAULT)
    assert p > 0.9                                     # a clean trot at 1.25 Hz
    assert phase_score(back, WALK, DEFAULT) == p          # same joint signals
    assert score(fwd, WALK, DEFAULT) == 0.8 * p
    assert score(back, WALK, DEFAULT) == 0.0              # abs(distance) would give 0.8 p
    assert score(_episode(0.8, fell=True), WALK, DEFAULT) == 0.0


def test_the_first_transient_seconds_do_not_count_and_the_next_step_does():
    clean = _episode(0.8)
    k = int(round(WALK.transient / clean.dt))           # 1 s of control steps
    rng = np.random.default_rng(4)

    def scrambled(rows: slice) -> Episode:
        angles = clean.angles.copy()
        angles[rows] = STANCE + rng.uniform(-0.3, 0.3, angles[rows].shape)
        return clean._replace(angles=angles)

    assert phase_score(scrambled(slice(0, k)), WALK, DEFAULT) == \
        phase_score(clean, WALK, DEFAULT)                 # the start-up is ignored
    assert phase_score(scrambled(slice(k, k + 10)), WALK, DEFAULT) != \
        phase_score(clean, WALK, DEFAULT)                 # the window starts right after it


def test_a_pace_scores_a_third_of_a_trot_on_the_trot_task():
    # pace lags (0, .5, 0, .5): RF agrees (1), LH and RH are half a cycle off (0)
    trot, pace = _episode(0.8), _episode(0.8, lags=(0.0, 0.5, 0.0, 0.5))
    assert score(pace, WALK, DEFAULT) == pytest.approx(score(trot, WALK, DEFAULT) / 3, rel=1e-6)


# ---- the gait rule ------------------------------------------------------------------

WALKER = GaitMeasures(speed=0.05, distance=0.2, fell=False, stance=(0.4, 0.5, 0.45, 0.6),
                      shin_contact=0.0, torso_kept=1.0)


def test_a_clean_walk_passes_the_gait_rule():
    assert gait.walks(WALKER)
    assert gait.failed_criteria(WALKER) == []


@pytest.mark.parametrize("change, passes, name", [
    ({"fell": True}, False, "fell"),
    ({"speed": CRITERIA.min_speed}, True, "speed"),
    ({"speed": 0.99 * CRITERIA.min_speed}, False, "speed"),
    ({"speed": -0.05}, False, "speed"),                      # backwards
    ({"stance": (0.4, CRITERIA.foot_used, 0.45, 0.6)}, True, "feet"),
    ({"stance": (0.4, 0.09, 0.45, 0.6)}, False, "feet"),      # a leg held up
    ({"shin_contact": CRITERIA.max_shin_contact}, True, "shin"),
    ({"shin_contact": 0.11}, False, "shin"),                  # on its knees
    ({"torso_kept": CRITERIA.min_torso_kept}, True, "torso"),
    ({"torso_kept": 0.89}, False, "torso"),                   # slumped
])
def test_each_gait_criterion_at_and_beyond_its_threshold(change, passes, name):
    m = WALKER._replace(**change)
    assert gait.walks(m) is passes
    assert (name in gait.failed_criteria(m)) is not passes


def test_gait_measures_of_a_hand_made_episode():
    n = 8
    h = body.standing_height(DEFAULT)
    angles = np.tile(STANCE, (n, 1))
    torso = np.stack([np.linspace(0.0, 0.07, n), np.full(n, h), np.zeros(n)], axis=1)
    torso[6:, 1] = 0.7 * h                                 # 2 of 8 steps slumped
    feet = np.full((n, 4), 0.01)
    feet[:6, 0] = 0.0                                      # LF down 6 of 8 steps
    feet[:2, 3] = 0.002                                    # RH down 2 of 8 (below 3 mm)
    ep = Episode(DEFAULT.control_dt, angles, angles, torso, feet, 0.0, False, -1)
    m = gait.measure(ep, DEFAULT)
    assert m.stance == (0.75, 0.0, 0.0, 0.25)
    assert m.distance == 0.07 and m.speed == 0.07 / (n * DEFAULT.control_dt)
    assert m.torso_kept == 0.75
    # standing: the lowest leg part is the ankle end of the shank, 27 mm up; lowered by
    # 0.3 x 176 mm (2 of 8 steps) the rigid legs reach below the floor
    parts = gait.leg_part_heights(ep, DEFAULT)
    ankle = DEFAULT.foot_length + DEFAULT.foot_radius - DEFAULT.leg_radius
    assert parts[0, :, 1] == pytest.approx(ankle, abs=1e-12)
    assert parts[7, :, 1] == pytest.approx(ankle - 0.3 * h, abs=1e-12)
    assert m.shin_contact == 0.25


def test_a_torso_on_the_floor_puts_thighs_and_shanks_in_contact():
    n = 4
    angles = np.tile(STANCE, (n, 1))
    angles[:, 0::3] = 1.0                 # hips swung forward: thighs point forward and up
    angles[:, 1::3] = 0.0
    h = 0.5 * DEFAULT.torso_height + DEFAULT.leg_radius     # torso resting on the floor
    torso = np.stack([np.zeros(n), np.full(n, h), np.zeros(n)], axis=1)
    torso[:2, 1] = 0.5                                # lifted high for 2 of 4 steps
    ep = Episode(DEFAULT.control_dt, angles, angles, torso, np.zeros((n, 4)), 0.0, False, -1)
    assert gait.measure(ep, DEFAULT).shin_contact == 0.5
