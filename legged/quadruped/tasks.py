"""The quadruped's evaluation tasks and fitness functions (stages 1-4).

A ``QuadrupedTask`` is plain picklable data naming what an episode is scored
on. All scores are in [0, 1] except the walk fitness (metres); higher is
better.

* ``oscillate`` (stages 1, 2): mean over ``task.joints`` of the oscillation
  score of each joint, held in the air. Oscillation score of one angle signal
  (after ``transient`` s) = A * C * F with
  A = min(1, (p95 - p5) / (amplitude * joint range)) — big enough swing,
  C = share of its AC power at its own dominant frequency (``phase``) — regular,
  F = 1 if that frequency lies in [f_min, f_max] Hz, else 0 — gait-like.
* ``phase`` (stage 3): per joint type, the group score = (mean over its 4
  joints of A * C * F, C and F at the group's common frequency) x (mean over
  the 3 non-reference legs of the lag agreement (1 + cos 2 pi (lag - wanted)) / 2
  with the gait ``task.gait``, lags relative to LF); the task score is the mean
  over the three groups. Held in the air.
* ``walk`` (stage 4, single-stage baseline): on the ground; 0 if the robot
  falls; otherwise d * P with d = max(0, forward torso displacement) in m
  (the planar "straight-line distance") and P the ``phase`` score computed at
  ONE common frequency for all 12 joints (the whole body shares one gait
  period).

Default gait: trot, diagonal legs in phase (LF, RH lag 0; RF, LH lag 0.5
cycle) [default: the chapter does not state its gait; a trot is statically
safe in the sagittal plane because one front and one hind foot are always
down].
"""

from __future__ import annotations

from typing import Literal, NamedTuple

import numpy as np

from legged.conditions import Variation, check_variation
from legged.quadruped import phase
from legged.quadruped.conditions import NOMINAL
from legged.quadruped.episode import Episode
from legged.quadruped.spec import N_JOINT_TYPES, N_LEGS, QuadrupedSpec, joint_limits

TROT = (0.0, 0.5, 0.5, 0.0)    # lag of LF, RF, LH, RH behind LF, cycles [default]
PACE = (0.0, 0.5, 0.0, 0.5)
WALK = (0.0, 0.5, 0.75, 0.25)  # lateral-sequence walk LF, RH, RF, LH ... [lit]


class QuadrupedTask(NamedTuple):
    """What one evaluation episode is and how it is scored (see module docstring)."""

    kind: Literal["oscillate", "phase", "walk"]
    duration: float = 5.0                  # s, episode length [default]
    transient: float = 1.0                 # s, ignored by the oscillation/phase measures
    joints: tuple[int, ...] = tuple(range(12))   # scored joints (oscillate)
    gait: tuple[float, float, float, float] = TROT
    amplitude: float = 0.25                # wanted swing, fraction of joint range [default]
    f_min: float = 0.5                     # Hz, slowest gait-like oscillation [default]
    f_max: float = 3.0                     # Hz, fastest [default]
    world: tuple[tuple[str, float], ...] = ()   # QuadrupedSpec field overrides
    variation: Variation = NOMINAL         # per-episode conditions (legged.conditions)

    @property
    def mode(self) -> str:
        return "ground" if self.kind == "walk" else "air"


KINDS = ("oscillate", "phase", "walk")
MIN_SAMPLES = 16     # shorter measuring windows score 0 (too short to see two cycles)


def check_task(task: QuadrupedTask) -> None:
    """Raise ``ValueError`` naming the field for an invalid task."""
    if task.kind not in KINDS:
        raise ValueError(f"task.kind must be one of {KINDS}, got {task.kind!r}")
    if not task.duration > task.transient >= 0.0:
        raise ValueError(f"task.duration ({task.duration}) must exceed task.transient "
                         f"({task.transient}) >= 0")
    if not 0.0 < task.amplitude <= 1.0:
        raise ValueError(f"task.amplitude must be in (0, 1], got {task.amplitude}")
    if not 0.0 < task.f_min < task.f_max:
        raise ValueError(f"task.f_min/f_max must satisfy 0 < f_min < f_max, got "
                         f"{task.f_min}, {task.f_max}")
    if not task.joints or any(not 0 <= j < 12 for j in task.joints):
        raise ValueError(f"task.joints must be non-empty indices in [0, 11], got {task.joints}")
    if len(task.gait) != N_LEGS:
        raise ValueError(f"task.gait must have 4 lags, got {task.gait}")
    check_variation(task.variation)


def task_spec(task: QuadrupedTask, base: QuadrupedSpec | None = None) -> QuadrupedSpec:
    """The world of ``task``: ``base`` (default spec) with ``task.world`` overrides."""
    base = base or QuadrupedSpec()
    if not task.world:
        return base
    return QuadrupedSpec(**{**base.model_dump(), **dict(task.world)})


def _ranges(spec: QuadrupedSpec, joints: list[int]) -> np.ndarray:
    return np.array([joint_limits(spec, j)[1] - joint_limits(spec, j)[0] for j in joints])


def _window(ep: Episode, task: QuadrupedTask) -> np.ndarray:
    k = int(round(task.transient / ep.dt))
    return ep.angles[k:]


# ---- the fitness terms, as pure functions of episode statistics ---------------

def swing_term(swing: float, joint_range: float, amplitude: float) -> float:
    """A = min(1, swing / (amplitude * joint range)): a big enough swing."""
    return min(1.0, swing / (amplitude * joint_range))


def frequency_term(frequency: float, f_min: float, f_max: float) -> float:
    """F = 1 if the oscillation's frequency is gait-like (in [f_min, f_max] Hz), else 0."""
    return 1.0 if f_min <= frequency <= f_max else 0.0


def oscillation_term(swing: float, joint_range: float, coherence: float, frequency: float,
                     task: QuadrupedTask) -> float:
    """A * C * F of one joint (C: share of its AC power at its dominant frequency)."""
    return (swing_term(swing, joint_range, task.amplitude) * coherence
            * frequency_term(frequency, task.f_min, task.f_max))


def group_term(oscillation: np.ndarray, agreement: np.ndarray) -> float:
    """One joint type: mean of its 4 joints' A * C * F x mean lag agreement of RF, LH, RH."""
    return float(np.mean(oscillation)) * float(np.mean(agreement))


def walk_fitness(fell: bool, distance: float, phase_score: float) -> float:
    """Stage-4 fitness: 0 after a fall, else max(0, forward distance) x phase score."""
    if fell:
        return 0.0
    return max(0.0, distance) * phase_score


# ---- from recorded signals to the statistics ----------------------------------

def oscillation_scores(angles: np.ndarray, dt: float, ranges: np.ndarray,
                       task: QuadrupedTask, frequency: float | None = None) -> np.ndarray:
    """A * C * F per column of ``angles`` (n, k); at ``frequency`` if given, else per signal."""
    if angles.shape[0] < MIN_SAMPLES:
        return np.zeros(angles.shape[1])
    sig = np.asarray(angles, dtype=np.float64).T
    swing = np.percentile(sig, 95, axis=1) - np.percentile(sig, 5, axis=1)
    out = np.zeros(sig.shape[0])
    for i in range(sig.shape[0]):
        est = phase.estimate_phases(sig[i:i + 1], dt, frequency=frequency)
        out[i] = oscillation_term(float(swing[i]), float(ranges[i]), float(est.coherence[0]),
                                  est.frequency, task)
    return out


def group_phase_scores(angles: np.ndarray, dt: float, spec: QuadrupedSpec,
                       task: QuadrupedTask, common: bool) -> np.ndarray:
    """Score of each joint-type group (3,); ``common``: one frequency for all 12 joints."""
    if angles.shape[0] < MIN_SAMPLES:
        return np.zeros(N_JOINT_TYPES)
    f_all = phase.dominant_frequency(angles.T, dt) if common else None
    out = np.zeros(N_JOINT_TYPES)
    wanted = np.asarray(task.gait)
    for t in range(N_JOINT_TYPES):
        joints = [leg * N_JOINT_TYPES + t for leg in range(N_LEGS)]
        sig = angles[:, joints]
        f0 = phase.dominant_frequency(sig.T, dt) if f_all is None else f_all
        if f0 <= 0.0:
            continue
        osc = oscillation_scores(sig, dt, _ranges(spec, joints), task, frequency=f0)
        lags = phase.estimate_phases(sig.T, dt, ref=0, frequency=f0).lags
        out[t] = group_term(osc, phase.lag_agreement(lags[1:], wanted[1:]))
    return out


def phase_score(ep: Episode, task: QuadrupedTask, spec: QuadrupedSpec) -> float:
    """P of a ground episode: the group scores at one common frequency, averaged."""
    return float(group_phase_scores(_window(ep, task), ep.dt, spec, task, common=True).mean())


def score(ep: Episode, task: QuadrupedTask, spec: QuadrupedSpec) -> float:
    """Fitness of one recorded episode under ``task`` (higher is better)."""
    if task.kind == "walk":
        if ep.fell or ep.distance <= 0.0:       # the phase term cannot change a 0
            return walk_fitness(ep.fell, ep.distance, 0.0)
        return walk_fitness(ep.fell, ep.distance, phase_score(ep, task, spec))
    window = _window(ep, task)
    if task.kind == "oscillate":
        joints = list(task.joints)
        return float(oscillation_scores(window[:, joints], ep.dt, _ranges(spec, joints),
                                        task).mean())
    return float(group_phase_scores(window, ep.dt, spec, task, common=False).mean())


def walk_report(ep: Episode, task: QuadrupedTask, spec: QuadrupedSpec) -> dict:
    """Distance, phase score, fall and fitness of a ground episode, for tables."""
    p = phase_score(ep, task, spec)
    return {"distance": ep.distance, "phase_score": p, "fell": bool(ep.fell),
            "fall_step": int(ep.fall_step), "fitness": score(ep, task, spec),
            "duration": ep.n_steps * ep.dt}
