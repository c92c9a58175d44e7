"""Held-out validation of a quadruped walker: unseen seeds, unseen worlds, longer episodes.

Evolution's best fitness is an optimistic noisy maximum over the training
episodes. A champion is judged instead on episodes it never met
(``legged.validate``): seeds from ``VALIDATION_ROOT`` (disjoint from every
evolution seed, which are hashed from the run seeds) and

* ``seeds``: the training conditions (``conditions.TRAINING``) on unseen seeds;
* held-out worlds outside the training ranges, each with the training
  start-pose spread and no other variation: floor friction 0.4 (training
  0.6-1.0), torso mass x1.3 (training x0.9-1.1), servo torque 0.45 N m (0.6),
  a 24 ms control step (32 ms), sensor noise s.d. 0.05 (at most 0.02);
* ``long``: the training conditions in an episode twice as long.

Every episode is judged by ``legged.quadruped.gait.walks`` (distance, all four
feet, no thigh or shank on the floor, torso height kept) as well as scored.
Columns: ``heldout_<condition>_<number>`` (fitness, distance, phase_score,
walks, ... averaged over the condition's seeds) and the summaries
``heldout_fitness`` / ``heldout_walk_share`` over the unseen-world episodes.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from legged.conditions import Variation
from legged.quadruped.conditions import TRAINING
from legged.quadruped.tasks import QuadrupedTask
from legged.validate import heldout_seeds, validate

VALIDATION_ROOT = 77_000_001     # root of the validation seeds [default]
N_SEEDS = 3                      # episodes per held-out condition [default]
WALKS_MAJORITY = 0.5             # a champion walks if it walks in more than this share


class HeldOut(NamedTuple):
    """One held-out condition: world overrides and the episode variation."""

    name: str
    world: tuple[tuple[str, float], ...] = ()
    variation: Variation = Variation(start_pose=1.0)


SEEDS = HeldOut("seeds", variation=TRAINING)
LONG = HeldOut("long", variation=TRAINING._replace(duration=2.0))
WORLDS = (
    HeldOut("friction_0.4", (("ground_friction", 0.4),)),
    HeldOut("torso_mass_x1.3", (("torso_mass", 1.3),)),        # kg: 1.3 x the default 1.0
    HeldOut("servo_torque_0.45", (("servo_max_torque", 0.45),)),
    HeldOut("control_24ms", (("control_dt", 0.024),)),
    HeldOut("sensor_noise_0.05", (("sensor_noise", 0.05),)),
)
CONDITIONS = (SEEDS, *WORLDS, LONG)


def _world(task: QuadrupedTask, cond: HeldOut) -> QuadrupedTask:
    """``task`` in the held-out world (its overrides replace the task's own)."""
    world = {**dict(task.world), **dict(cond.world)}
    return task._replace(world=tuple(sorted(world.items())))


def validate_walker(genome: np.ndarray, active: np.ndarray, task: QuadrupedTask,
                    n_seeds: int = N_SEEDS, robot_name: str = "quadruped",
                    conditions: tuple[HeldOut, ...] = CONDITIONS) -> dict[str, float]:
    """Every ``heldout_*`` column of one champion on the walk ``task``."""
    seeds = heldout_seeds(VALIDATION_ROOT, n_seeds)
    out: dict[str, float] = {}
    world_fit, world_walks = [], []
    for cond in conditions:
        means, reports = validate(robot_name, genome, active, _world(task, cond), seeds,
                                  variation=cond.variation, prefix=f"heldout_{cond.name}")
        out.update(means)
        if cond in WORLDS:
            world_fit += [r["fitness"] for r in reports]
            world_walks += [r["walks"] for r in reports]
    if world_fit:
        out["heldout_fitness"] = float(np.mean(world_fit))
        out["heldout_walk_share"] = float(np.mean(world_walks))
    return out


def walks_on(columns: dict[str, float], condition: str = "seeds") -> bool:
    """A champion walks under ``condition`` if it walks in more than half its episodes."""
    return float(columns[f"heldout_{condition}_walks"]) > WALKS_MAJORITY
