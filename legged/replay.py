"""Load a saved champion and replay it through its robot's ``replay``.

``champion.json`` (written by ``legged.evolve``) names the robot, protocol and
stage; the stage is rebuilt from the robot's ``stages(protocol)`` by name and
its task overlaid with the task values stored in the file, so a champion
evolved with non-default world settings replays in the same world.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from legged import robots
from legged.evolve import task_from_json


class Champion(NamedTuple):
    """A champion read from file, ready to evaluate."""

    robot: str
    protocol: str
    stage: str
    genome: np.ndarray
    active: np.ndarray
    task: Any
    fitness: float
    meta: dict


def load_champion(path: str | Path) -> Champion:
    """Read and check ``champion.json``; ``ValueError`` with the reason if it is unusable."""
    path = Path(path)
    try:
        meta = json.loads(path.read_text())
        robot_name, protocol, stage_name = meta["robot"], meta["protocol"], meta["stage"]
        genome = np.array(meta["genome"], dtype=np.float64)
        active_names = list(meta["active_modules"])
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise ValueError(f"{path}: not a champion file ({exc})") from exc
    bot = robots.get(robot_name)
    net = bot.build_network()
    if genome.shape != (net.n_params,):
        raise ValueError(f"{path}: genome has {genome.size} genes, robot {robot_name!r} "
                         f"needs {net.n_params}")
    unknown = set(active_names) - set(net.module_names)
    if unknown:
        raise ValueError(f"{path}: unknown modules {sorted(unknown)}")
    stages = {s.name: s for s in bot.stages(protocol)}
    if stage_name not in stages:
        raise ValueError(f"{path}: protocol {protocol!r} of {robot_name!r} has no stage "
                         f"{stage_name!r} (stages: {list(stages)})")
    task = task_from_json(stages[stage_name].task, meta.get("task"))
    active = np.array([m in active_names for m in net.module_names], dtype=np.bool_)
    return Champion(robot_name, protocol, stage_name, genome, active, task,
                    float(meta.get("fitness", np.nan)), meta)


def replay_file(path: str | Path, seed: int = 0, out: str | Path | None = None) -> dict:
    """Replay the champion in ``path`` for episode ``seed``; files go to ``out`` (prefix)."""
    ch = load_champion(path)
    prefix = Path(out) if out is not None else Path(path).with_name(
        f"replay_{ch.stage}_seed{seed}")
    prefix.parent.mkdir(parents=True, exist_ok=True)
    return robots.get(ch.robot).replay(ch.genome, ch.active, ch.task, int(seed), prefix)
