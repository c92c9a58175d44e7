"""Validation of champions on held-out episodes (unseen seeds, conditions, lengths).

The best fitness recorded during evolution is an optimistic noisy maximum;
a champion is judged on episodes evolution never saw: seeds derived from a
validation root disjoint from every evolution seed, a held-out
``legged.conditions.Variation`` (typically wider than the training one) and
longer episodes (``Variation.duration``).

A robot may expose ``episode_report(genome, active, task, seed) -> dict`` of
per-episode numbers (must include ``"fitness"``); without it only the fitness
(``evaluate``) is reported. ``validate`` averages each number over the
episodes and names the columns ``{prefix}_{name}`` (``heldout_fitness``, ...).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from legged import robots
from legged.conditions import Variation, with_variation
from swarm.kernels.rng import derive_seeds


def heldout_seeds(root: int, n: int) -> list[int]:
    """``n`` episode seeds from a validation root (disjoint roots give disjoint seeds)."""
    return derive_seeds(int(root), int(n))


def episode_reports(robot_name: str, genome: np.ndarray, active: np.ndarray, task: Any,
                    seeds: Sequence[int]) -> list[dict[str, float]]:
    """One report per seed (the robot's ``episode_report``, or just its fitness)."""
    bot = robots.get(robot_name)
    genome = np.asarray(genome, dtype=np.float64)
    active = np.asarray(active, dtype=np.bool_)
    if hasattr(bot, "episode_report"):
        return [dict(bot.episode_report(genome, active, task, int(s))) for s in seeds]
    return [{"fitness": float(bot.evaluate(genome, active, task, int(s)))} for s in seeds]


def validate(robot_name: str, genome: np.ndarray, active: np.ndarray, task: Any,
             seeds: Sequence[int], variation: Variation | None = None,
             prefix: str = "heldout") -> tuple[dict[str, float], list[dict[str, float]]]:
    """Mean of every reported number over held-out ``seeds``, as ``{prefix}_{name}``.

    variation: replaces the task's ``variation`` (held-out conditions, longer
    episodes); None keeps the task's own. Returns (means, per-episode reports).
    """
    if not seeds:
        raise ValueError("validate needs at least one held-out seed")
    if variation is not None:
        task = with_variation(task, variation)
    reports = episode_reports(robot_name, genome, active, task, seeds)
    means = {f"{prefix}_{k}": float(np.mean([float(r[k]) for r in reports]))
             for k in reports[0]}
    return means, reports
