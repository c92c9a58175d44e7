"""Khepera garbage collector as a ``legged`` robot (interface: docs/legged.md §1).

Network: 11 IHUs (6 IR, barrier, 2 wheels, arm, gripper; order in
``params.MODULES``) and every directed connection between two distinct modules
(110), 33 + 110 = 143 genes. Stages ([default], after Téllez & Angulo 2008):

    staged    1 explore   IR + wheels, connections among them        fitness "explore"
              2 grasp     + barrier + gripper, connections touching them   "grasp"
              3 outside   + arm, connections touching it                   "outside"
    unfrozen  the same three stages, earlier genes evolving again (no freezing)
    single    all         all 11 modules and 110 connections at once       "outside"

Fitness of one episode (higher is better) is a weighted sum of the episode's
terms (``FITNESS_WEIGHTS``; terms in ``fitness_terms``):
M = signed forward motion (mean over steps of the executed forward speed /
v_max; backward counts against in full, forward is discounted by turning,
(1 - sqrt(|v_l - v_r| / 2 v_max)), and is 0 on steps touching a wall),
C = coverage (cells of the ``cover_cell`` grid visited, the start cell not
counted, over the cells that could be visited), X = explore = (M + C) / 2
(a robot that jitters, spins or stands scores about 0), B = distinct objects
brought into the gripper (barrier broken), G = distinct objects grasped,
R = re-grasps (grasp events beyond the first of each object: chatter),
L = distinct objects lifted (held with the arm up), H = fraction of steps
holding an object, O = objects put outside:

    explore = X
    grasp   = G + 2 H + 0.2 B + 0.5 X - 0.25 R
    outside = 3 O + 0.5 L + G + H + 0.2 B + 0.5 X - 0.25 R

Episodes vary (``legged.conditions``): every episode draws its start pose and
object layout, its IR noise s.d. and its wheel-command noise s.d. from the
episode seed (``TRAIN_VARIATION`` in evolution, ``HELDOUT_VARIATION`` in
validation; ``Variation.duration`` scales the episode length; friction, mass
and start_pose are not modelled for this robot and ignored).
"""

from __future__ import annotations

from pathlib import Path
from typing import NamedTuple

import numpy as np

from legged import ihu
from legged.conditions import Variation, check_variation, sample
from legged.ihu import Connection, Module, Network
from legged.khepera import world
from legged.khepera.params import (
    IR_MODULES,
    MODULES,
    KheperaParams,
    check_params,
    coverage_grid,
    ir_angles,
)
from legged.stages import Stage, unfrozen

NAME = "khepera"
PROTOCOLS = ("staged", "single", "unfrozen")
DEFAULT_GENERATIONS = (30, 30, 40)   # per stage of "staged"; "single" gets the sum [default]
DEFAULT_EPISODES = 2                 # episodes per fitness evaluation [default]
_SENSOR = set(IR_MODULES) | {"barrier"}
DEFAULT_PARAMS = KheperaParams()

# weights of the episode terms per stage fitness [default; chosen on tuning seeds 11 and 12:
# the re-grasp cost after a seed-11 single-stage champion re-grasped ~9 times an episode]
FITNESS_WEIGHTS: dict[str, dict[str, float]] = {
    "explore": {"explore": 1.0},
    "grasp": {"grasped": 1.0, "holding": 2.0, "sensed": 0.2, "explore": 0.5,
              "regrasps": -0.25},
    "outside": {"outside": 3.0, "lifted": 0.5, "grasped": 1.0, "holding": 1.0,
                "sensed": 0.2, "explore": 0.5, "regrasps": -0.25},
}
FITNESSES = tuple(FITNESS_WEIGHTS)
REGRASP_COST = -FITNESS_WEIGHTS["outside"]["regrasps"]   # 0.25 [default]

# episode conditions [default]: evolution draws from TRAIN_VARIATION; validation from
# the wider HELDOUT_VARIATION on unseen seeds, and on HELDOUT_LONG (twice as long)
TRAIN_VARIATION = Variation(sensor_noise=(0.02, 0.08), actuator_noise=(0.0, 0.05))
HELDOUT_VARIATION = Variation(sensor_noise=(0.02, 0.10), actuator_noise=(0.0, 0.10))
HELDOUT_LONG = HELDOUT_VARIATION._replace(duration=2.0)
NOMINAL = Variation(sensor_noise=(0.05, 0.05))    # fixed IR noise 0.05, no wheel noise


class KheperaTask(NamedTuple):
    """What a stage evaluates: a fitness name (FITNESSES), the world, the episode variation,
    and the price of a re-grasp in the fitnesses that count them (``REGRASP_COST``)."""

    fitness: str
    params: KheperaParams = KheperaParams()
    variation: Variation = TRAIN_VARIATION
    regrasp_cost: float = REGRASP_COST


class EpisodeStats(NamedTuple):
    """Counts of one episode (see the module docstring)."""

    motion: float        # M, signed forward motion in [-1, 1]
    coverage: float      # C, share of coverage cells visited in [0, 1]
    sensed: int          # B
    grasped: int         # G
    outside: int         # O
    touch_steps: int     # steps touching a wall
    grasps: int          # grasp events
    drops: int           # releases on the floor
    lifted: int          # L
    holding: float       # H
    steps: int           # control steps of the episode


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
           episodes: int = DEFAULT_EPISODES, params: KheperaParams = DEFAULT_PARAMS,
           variation: Variation = TRAIN_VARIATION,
           regrasp_cost: float = REGRASP_COST) -> tuple[Stage, ...]:
    """Stage list of ``protocol``; "single" runs sum(generations) generations (same budget)."""
    check_params(params)
    check_variation(variation)
    if not regrasp_cost >= 0:
        raise ValueError(f"regrasp_cost must be >= 0, got {regrasp_cost}")

    def task(fitness: str) -> KheperaTask:
        return KheperaTask(fitness, params, variation, float(regrasp_cost))

    g1, g2, g3 = (int(g) for g in generations)
    s1 = IR_MODULES + ("wheel_l", "wheel_r")
    s2 = ("barrier", "gripper")
    s3 = ("arm",)
    if protocol == "staged":
        return (Stage("explore", s1, _pairs(s1, ()), task("explore"), g1, episodes),
                Stage("grasp", s2, _pairs(s2, s1), task("grasp"), g2, episodes),
                Stage("outside", s3, _pairs(s3, s1 + s2), task("outside"), g3, episodes))
    if protocol == "unfrozen":
        return unfrozen(stages("staged", generations, episodes, params, variation,
                               regrasp_cost))
    if protocol == "single":
        return (Stage("all", MODULES, _pairs(MODULES, ()), task("outside"), g1 + g2 + g3,
                      episodes),)
    raise ValueError(f"protocol must be one of {PROTOCOLS}, got {protocol!r}")


_NET = None


def _network() -> Network:
    global _NET
    if _NET is None:
        _NET = build_network()
    return _NET


def _run(genome: np.ndarray, active: np.ndarray, params: KheperaParams, seed: int,
         record: bool, variation: Variation = NOMINAL):
    net = _network()
    genome = np.ascontiguousarray(genome, dtype=np.float64)
    if genome.shape != (net.n_params,):
        raise ValueError(f"genome must have shape ({net.n_params},), got {genome.shape}")
    active = np.ascontiguousarray(active, dtype=np.bool_)
    if active.shape != (net.n_modules,):
        raise ValueError(f"active must have shape ({net.n_modules},), got {active.shape}")
    cond = sample(variation, int(seed))
    steps = max(1, int(round(int(params.steps) * cond.duration)))
    n = steps + 1 if record else 1
    traj = np.zeros((n, 7))
    obj = np.zeros((n, int(params.n_objects), 3))
    stats = np.zeros(world.N_STATS)
    n_x, n_y = coverage_grid(params)
    world.run_episode(net.arrays, genome, active, params, ir_angles(), int(seed), steps,
                      cond.sensor_noise, cond.actuator_noise,
                      world.travel_steps(params.arm_time, params.dt),
                      world.travel_steps(params.grip_time, params.dt), n_x, n_y, record,
                      traj, obj, stats)
    s = EpisodeStats(float(stats[world.S_MOTION]), float(stats[world.S_COVERAGE]),
                     *(int(round(v)) for v in stats[world.S_SENSED:world.S_HOLDING]),
                     float(stats[world.S_HOLDING]), steps)
    return s, traj, obj


def episode(genome: np.ndarray, active: np.ndarray, params: KheperaParams, seed: int,
            variation: Variation = NOMINAL) -> EpisodeStats:
    """Counts of one episode (no recording); ``variation`` default: fixed IR noise 0.05."""
    return _run(genome, active, params, seed, False, variation)[0]


def fitness_terms(s: EpisodeStats) -> dict[str, float]:
    """The terms the stage fitnesses weigh (letters of the module docstring)."""
    return {"explore": 0.5 * (s.motion + s.coverage), "sensed": float(s.sensed),
            "grasped": float(s.grasped), "regrasps": float(s.grasps - s.grasped),
            "lifted": float(s.lifted), "holding": float(s.holding),
            "outside": float(s.outside)}


def fitness_of(name: str, s: EpisodeStats, regrasp_cost: float = REGRASP_COST) -> float:
    """The stage fitness ``name`` of an episode's counts (``FITNESS_WEIGHTS``, a re-grasp
    priced at ``regrasp_cost`` where the fitness counts them)."""
    if name not in FITNESS_WEIGHTS:
        raise ValueError(f"fitness must be one of {FITNESSES}, got {name!r}")
    if not regrasp_cost >= 0:
        raise ValueError(f"regrasp_cost must be >= 0, got {regrasp_cost}")
    terms = fitness_terms(s)
    weights = FITNESS_WEIGHTS[name]
    if "regrasps" in weights:
        weights = {**weights, "regrasps": -float(regrasp_cost)}
    return float(sum(w * terms[t] for t, w in weights.items()))


def evaluate(genome: np.ndarray, active: np.ndarray, task: KheperaTask, seed: int) -> float:
    """Fitness of one episode (higher is better)."""
    if task.fitness not in FITNESSES:
        raise ValueError(f"fitness must be one of {FITNESSES}, got {task.fitness!r}")
    return fitness_of(task.fitness, episode(genome, active, task.params, seed, task.variation),
                      task.regrasp_cost)


def episode_report(genome: np.ndarray, active: np.ndarray, task: KheperaTask,
                   seed: int) -> dict[str, float]:
    """Fitness, the explore score and every count of one episode (for validation)."""
    s = episode(genome, active, task.params, seed, task.variation)
    return {"fitness": fitness_of(task.fitness, s, task.regrasp_cost),
            "explore": fitness_terms(s)["explore"], **{k: float(v) for k, v in
                                                      s._asdict().items()}}


def replay(genome: np.ndarray, active: np.ndarray, task: KheperaTask, seed: int,
           out: Path) -> dict:
    """Run one recorded episode, draw ``out``.png and ``out``.gif, return fitness and counts."""
    from legged.khepera import draw

    s, traj, obj = _run(genome, active, task.params, seed, True, task.variation)
    f = fitness_of(task.fitness, s, task.regrasp_cost)
    out = Path(out)
    title = f"Khepera, task {task.fitness}, seed {seed}: fitness {f:.3f}"
    png = draw.trajectory_png(traj, obj, task.params, out.with_suffix(".png"), title)
    gif = draw.trajectory_gif(traj, obj, task.params, out.with_suffix(".gif"), title)
    return {"fitness": f, "files": [str(png), str(gif)], **s._asdict()}
