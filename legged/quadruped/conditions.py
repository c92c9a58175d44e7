"""What the generic episode conditions (``legged.conditions``) mean for the quadruped.

``episode_world(spec, variation, seed)`` draws the episode's ``Conditions``
from its seed (``legged.conditions.sample``) and applies them:

* ``friction``: multiplies ``ground_friction``; ``mass``: multiplies
  ``torso_mass`` (the legs keep their masses);
* ``sensor_noise`` / ``actuator_noise``: s.d. added to the world's own, on the
  normalised readings and commands (range [-1, 1]);
* ``start_pose``: joint j starts at stance + start_pose x ``START_POSE_RAD`` x
  U(-1, 1), drawn from ``(seed, STREAM_CONDITIONS, j, 0, 0)``; 0 keeps the
  stance pose;
* ``duration``: multiplies the task's episode length (``episode_duration``).

A world with every condition nominal is returned unchanged (same object), so
unvaried episodes are bit-identical to episodes before conditions existed.
"""

from __future__ import annotations

from legged.conditions import STREAM_CONDITIONS, Conditions, Variation, sample
from legged.quadruped.spec import N_JOINTS, QuadrupedSpec
from swarm.kernels import rng

START_POSE_RAD = 0.10     # rad, largest start offset of a joint at start_pose = 1 [default]

#: The quadruped's unvaried episode (its tasks' default): the stance pose, no noise.
NOMINAL = Variation(start_pose=0.0)
#: Conditions of every evolution episode [default]: start pose +-0.1 rad per joint,
#: noise s.d. up to 0.02 on sensors and actuators, floor friction x0.75-1.25, torso
#: mass x0.9-1.1. The held-out conditions (``legged.quadruped.validation``) lie outside.
TRAINING = Variation(sensor_noise=(0.0, 0.02), actuator_noise=(0.0, 0.02),
                     friction=(0.75, 1.25), mass=(0.9, 1.1), start_pose=1.0)
#: Conditions of the episodes in the air (stages 1-3) [default]: the start pose only.
#: Friction and mass do not matter there, and noise drowned the weak fitness gradient
#: of a not yet oscillating joint at the study's small population (tuning seed, stage 1,
#: population 16, 10 generations: best 0.03 with noise, 0.83 with the start pose only,
#: 0.99 unvaried).
AIR = Variation(start_pose=1.0)


def start_offsets(scale: float, seed: int) -> list[float] | None:
    """Per-joint start offsets (rad) of the episode ``seed``; None for the stance pose."""
    if scale <= 0.0:
        return None
    s = scale * START_POSE_RAD
    return [float(rng.uniform_range(seed, STREAM_CONDITIONS, j, 0, 0, -s, s))
            for j in range(N_JOINTS)]


def apply(spec: QuadrupedSpec, c: Conditions) -> QuadrupedSpec:
    """``spec`` with the friction, mass and noise of ``c`` (unchanged if all nominal)."""
    changes = {}
    if c.friction != 1.0:
        changes["ground_friction"] = spec.ground_friction * c.friction
    if c.mass != 1.0:
        changes["torso_mass"] = spec.torso_mass * c.mass
    if c.sensor_noise > 0.0:
        changes["sensor_noise"] = spec.sensor_noise + c.sensor_noise
    if c.actuator_noise > 0.0:
        changes["actuator_noise"] = spec.actuator_noise + c.actuator_noise
    if not changes:
        return spec
    return QuadrupedSpec(**{**spec.model_dump(), **changes})


def episode_world(spec: QuadrupedSpec, variation: Variation,
                  seed: int) -> tuple[QuadrupedSpec, list[float] | None, float]:
    """(world, start offsets or None, duration factor) of the episode ``seed``."""
    c = sample(variation, seed)
    return apply(spec, c), start_offsets(c.start_pose, seed), c.duration
