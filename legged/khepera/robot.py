"""Khepera garbage collector as a ``legged`` robot (interface: docs/legged.md §1).

Network: 11 IHUs (6 IR, barrier, 2 wheels, arm, gripper; order in
``params.MODULES``) and every directed connection between two distinct modules
(110), 33 + 110 = 143 genes. Stages ([default], after Téllez & Angulo 2008):

    staged  1 explore   IR + wheels, connections among them        fitness "explore"
            2 grasp     + barrier + gripper, connections touching them   "grasp"
            3 outside   + arm, connections touching it                   "outside"
    single  all         all 11 modules and 110 connections at once       "outside"

Fitness of one episode (higher is better), from the episode's counts:
E = explore term in [0, 1] (mean over steps of forward speed / v_max times
(1 - sqrt(|v_l - v_r| / 2 v_max)), zero on steps touching a wall), B = distinct
objects that broke the barrier, G = distinct objects grasped, L = distinct
objects lifted (held with the arm up), H = fraction of steps holding an object,
O = objects put outside:

    explore = E
    grasp   = G + 2 H + 0.2 B + 0.5 E
    outside = 3 O + 0.5 L + G + H + 0.2 B + 0.5 E
"""

from __future__ import annotations

from pathlib import Path
from typing import NamedTuple

import numpy as np

from legged import ihu
from legged.ihu import Connection, Module, Network
from legged.khepera import world
from legged.khepera.params import (
    IR_MODULES,
    MODULES,
    KheperaParams,
    check_params,
    ir_angles,
)
from legged.stages import Stage

NAME = "khepera"
PROTOCOLS = ("staged", "single")
FITNESSES = ("explore", "grasp", "outside")
DEFAULT_GENERATIONS = (30, 30, 40)   # per stage of "staged"; "single" gets the sum [default]
DEFAULT_EPISODES = 2                 # episodes per fitness evaluation [default]
_SENSOR = set(IR_MODULES) | {"barrier"}
DEFAULT_PARAMS = KheperaParams()


class KheperaTask(NamedTuple):
    """What a stage evaluates: a fitness name (FITNESSES) and the world parameters."""

    fitness: str
    params: KheperaParams = KheperaParams()


class EpisodeStats(NamedTuple):
    """Counts of one episode (see the module docstring)."""

    explore: float
    sensed: int
    grasped: int
    outside: int
    touch_steps: int
    grasps: int
    drops: int
    lifted: int
    holding: float


def build_network() -> Network:
    """The 11-module, 110-connection Khepera IHU network."""
    modules = [Module(m, "sensor" if m in _SENSOR else "actuator") for m in MODULES]
    conns = [Connection(a, b) for b in MODULES for a in MODULES if a != b]
    return ihu.build_network(modules, conns)


def _pairs(new: tuple[str, ...], old: tuple[str, ...]) -> tuple[tuple[str, str], ...]:
    """Connections among ``new + old`` that touch a new module, in network order."""
    pool = set(new) | set(old)
    return tuple((a, b) for b in MODULES for a in MODULES
                 if a != b and a in pool and b in pool and (a in new or b in new))


def stages(protocol: str, generations: tuple[int, int, int] = DEFAULT_GENERATIONS,
           episodes: int = DEFAULT_EPISODES,
           params: KheperaParams = DEFAULT_PARAMS) -> tuple[Stage, ...]:
    """Stage list of ``protocol``; "single" runs sum(generations) generations (same budget)."""
    check_params(params)
    g1, g2, g3 = (int(g) for g in generations)
    s1 = IR_MODULES + ("wheel_l", "wheel_r")
    s2 = ("barrier", "gripper")
    s3 = ("arm",)
    if protocol == "staged":
        return (Stage("explore", s1, _pairs(s1, ()), KheperaTask("explore", params),
                      g1, episodes),
                Stage("grasp", s2, _pairs(s2, s1), KheperaTask("grasp", params), g2, episodes),
                Stage("outside", s3, _pairs(s3, s1 + s2), KheperaTask("outside", params),
                      g3, episodes))
    if protocol == "single":
        return (Stage("all", MODULES, _pairs(MODULES, ()), KheperaTask("outside", params),
                      g1 + g2 + g3, episodes),)
    raise ValueError(f"protocol must be one of {PROTOCOLS}, got {protocol!r}")


_NET = None


def _network() -> Network:
    global _NET
    if _NET is None:
        _NET = build_network()
    return _NET


def _run(genome: np.ndarray, active: np.ndarray, params: KheperaParams, seed: int,
         record: bool):
    net = _network()
    genome = np.ascontiguousarray(genome, dtype=np.float64)
    if genome.shape != (net.n_params,):
        raise ValueError(f"genome must have shape ({net.n_params},), got {genome.shape}")
    active = np.ascontiguousarray(active, dtype=np.bool_)
    if active.shape != (net.n_modules,):
        raise ValueError(f"active must have shape ({net.n_modules},), got {active.shape}")
    n = int(params.steps) + 1 if record else 1
    traj = np.zeros((n, 7))
    obj = np.zeros((n, int(params.n_objects), 3))
    stats = np.zeros(world.N_STATS)
    world.run_episode(net.arrays, genome, active, params, ir_angles(), int(seed), record,
                      traj, obj, stats)
    s = EpisodeStats(float(stats[0]), *(int(round(v)) for v in stats[1:8]), float(stats[8]))
    return s, traj, obj


def episode(genome: np.ndarray, active: np.ndarray, params: KheperaParams,
            seed: int) -> EpisodeStats:
    """Counts of one episode (no recording)."""
    return _run(genome, active, params, seed, False)[0]


def fitness_of(name: str, s: EpisodeStats) -> float:
    """The stage fitness ``name`` of an episode's counts (formulas in the module docstring)."""
    if name == "explore":
        return s.explore
    if name == "grasp":
        return s.grasped + 2.0 * s.holding + 0.2 * s.sensed + 0.5 * s.explore
    if name == "outside":
        return (3.0 * s.outside + 0.5 * s.lifted + s.grasped + s.holding + 0.2 * s.sensed
                + 0.5 * s.explore)
    raise ValueError(f"fitness must be one of {FITNESSES}, got {name!r}")


def evaluate(genome: np.ndarray, active: np.ndarray, task: KheperaTask, seed: int) -> float:
    """Fitness of one episode (higher is better)."""
    if task.fitness not in FITNESSES:
        raise ValueError(f"fitness must be one of {FITNESSES}, got {task.fitness!r}")
    return fitness_of(task.fitness, episode(genome, active, task.params, seed))


def replay(genome: np.ndarray, active: np.ndarray, task: KheperaTask, seed: int,
           out: Path) -> dict:
    """Run one recorded episode, draw ``out``.png and ``out``.gif, return fitness and counts."""
    from legged.khepera import draw

    s, traj, obj = _run(genome, active, task.params, seed, True)
    f = fitness_of(task.fitness, s)
    out = Path(out)
    title = f"Khepera, task {task.fitness}, seed {seed}: fitness {f:.3f}"
    png = draw.trajectory_png(traj, obj, task.params, out.with_suffix(".png"), title)
    gif = draw.trajectory_gif(traj, obj, task.params, out.with_suffix(".gif"), title)
    return {"fitness": f, "files": [str(png), str(gif)], **s._asdict()}
