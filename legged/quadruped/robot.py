"""The planar quadruped as a ``legged`` robot (interface of docs/legged.md §1).

Protocols (stage lists; see docs/quadruped.md §3 for the reasoning):

``staged`` — the chapter's four stages [seed], with [default] sizes, each
  stage starting from the previous champion (``legged.stages`` inheritance):
  1. ``one_joint``: modules LF_J1_pos, LF_J1_mot and their two pair links
     (8 genes); task: that joint oscillates, robot held in the air;
  2. ``all_joints``: the other 22 modules and their pair links (88 genes),
     every joint starting from the module evolved in stage 1
     (``inherit_first_joint``); task: every joint oscillates, in the air;
  3. ``joint_types``: the within-group links, 6 per IHU (144 genes), starting
     at 0; task: per joint type, the 4 joints oscillate in the trot phase
     relationship, in the air ("lying on its back");
  4. ``coupling``: the 16 links per IHU between the three groups (384 genes),
     starting at 0, so the stage-3 champion is in its first population
     unchanged; task: on the ground, distance x phase score, 0 on a fall.
``unfrozen`` — the same stages, but every earlier gene evolves again in each
  later stage (shaping without freezing: ``legged.stages.unfrozen``).
``single`` — one stage: all 24 modules and all 552 links (624 genes) on the
  stage-4 task, with as many generations as the four staged stages together
  (same evaluation budget at equal population size).
Sizes: ``<protocol>`` (full), ``<protocol>_reduced`` (the committed study) and
``<protocol>_smoke`` (a few generations and short episodes, for tests).

Every evaluation episode draws its conditions from its seed (on the ground
``conditions.TRAINING``: start pose, sensor and actuator noise, friction,
torso mass; in the air ``conditions.AIR``: the start pose);
``episode_report`` adds the gait measures used by validation.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from legged.ihu import Network
from legged.quadruped import draw, gait
from legged.quadruped.conditions import AIR, TRAINING, episode_world
from legged.quadruped.controller import (
    NetworkDriver,
    build_quadruped_network,
    copy_joint_module,
    coupling_links,
    group_links,
    module_names,
    motor_name,
    pair_links,
    sensor_name,
)
from legged.quadruped.episode import Episode, simulate
from legged.quadruped.spec import N_JOINTS, QuadrupedSpec
from legged.quadruped.tasks import (
    QuadrupedTask,
    check_task,
    phase_score,
    score,
    task_spec,
    walk_report,
)
from legged.stages import Stage, unfrozen

NAME = "quadruped"
DESIGNS = ("staged", "single", "unfrozen")
SIZES = ("", "_reduced", "_smoke")
PROTOCOLS = tuple(d + z for z in SIZES for d in DESIGNS)

# generations per stage (1, 2, 3, 4) of each protocol size [default]
GENERATIONS = {"": (20, 30, 40, 80), "_reduced": (10, 3, 5, 20), "_smoke": (1, 1, 1, 2)}
EPISODES = {"": 3, "_reduced": 1, "_smoke": 1}               # per evaluation, every stage
AIR_DURATION = {"": 5.0, "_reduced": 3.0, "_smoke": 2.0}     # s, stages 1-3 episodes
WALK_DURATION = {"": 8.0, "_reduced": 4.0, "_smoke": 2.0}    # s, stage-4 episodes
FIRST_JOINT = 0                                              # LF.J1, stage 1 [default]

_NETWORK: Network | None = None


def build_network() -> Network:
    """The full 24-IHU network (cached; equal on every call)."""
    global _NETWORK
    if _NETWORK is None:
        _NETWORK = build_quadruped_network()
    return _NETWORK


def _split(protocol: str) -> tuple[str, str]:
    if protocol not in PROTOCOLS:
        raise ValueError(f"unknown quadruped protocol {protocol!r}; valid: "
                         f"{', '.join(PROTOCOLS)}")
    for suffix in SIZES[1:]:
        if protocol.endswith(suffix):
            return protocol[: -len(suffix)], suffix
    return protocol, ""


def walk_task(protocol: str = "staged") -> QuadrupedTask:
    """The stage-4 (and single-stage) task of ``protocol``, with the training conditions."""
    _, size = _split(protocol)
    return QuadrupedTask("walk", duration=WALK_DURATION[size], transient=1.0,
                         variation=TRAINING)


def inherit_first_joint(network: Network, champion: np.ndarray,
                        own_mask: np.ndarray) -> np.ndarray:
    """Stage-2 base: stage 1's champion with its joint module copied to every other joint."""
    others = [j for j in range(N_JOINTS) if j != FIRST_JOINT]
    return copy_joint_module(network, champion, FIRST_JOINT, others)


def stages(protocol: str) -> tuple[Stage, ...]:
    """The stage list of ``protocol`` (``ValueError`` naming the valid ones if unknown)."""
    design, size = _split(protocol)
    gens = GENERATIONS[size]
    episodes = EPISODES[size]
    air = AIR_DURATION[size]
    transient = min(1.0, 0.25 * air)
    walk = walk_task(protocol)
    names = module_names()
    if design == "single":
        links = pair_links(range(N_JOINTS)) + group_links() + coupling_links()
        return (Stage("all_at_once", tuple(names), tuple(links), walk,
                      generations=sum(gens), episodes=episodes),)
    first = (sensor_name(FIRST_JOINT), motor_name(FIRST_JOINT))
    others = tuple(n for n in names if n not in first)
    rest = [j for j in range(N_JOINTS) if j != FIRST_JOINT]
    in_air = {"duration": air, "transient": transient, "variation": AIR}
    staged = (
        Stage("one_joint", first, tuple(pair_links([FIRST_JOINT])),
              QuadrupedTask("oscillate", joints=(FIRST_JOINT,), **in_air),
              generations=gens[0], episodes=episodes),
        Stage("all_joints", others, tuple(pair_links(rest)),
              QuadrupedTask("oscillate", **in_air), generations=gens[1], episodes=episodes,
              inherit=inherit_first_joint),
        Stage("joint_types", (), tuple(group_links()), QuadrupedTask("phase", **in_air),
              generations=gens[2], episodes=episodes),
        Stage("coupling", (), tuple(coupling_links()), walk, generations=gens[3],
              episodes=episodes),
    )
    return unfrozen(staged) if design == "unfrozen" else staged


def run(genome: np.ndarray, active: np.ndarray, task: QuadrupedTask, seed: int,
        spec: QuadrupedSpec | None = None, stop_on_fall: bool = True) -> Episode:
    """One episode of ``task`` (world: ``spec``, default the task's; conditions from ``seed``)."""
    check_task(task)
    spec, offsets, stretch = episode_world(spec or task_spec(task), task.variation, seed)
    driver = NetworkDriver(build_network(), genome, active, spec, seed)
    return simulate(spec, driver, task.duration * stretch, task.mode,
                    stop_on_fall=stop_on_fall, offsets=offsets)


def episode_spec(task: QuadrupedTask, seed: int) -> QuadrupedSpec:
    """The world the episode ``seed`` of ``task`` runs in (conditions applied)."""
    return episode_world(task_spec(task), task.variation, seed)[0]


def evaluate(genome: np.ndarray, active: np.ndarray, task: QuadrupedTask, seed: int) -> float:
    """Fitness of one episode (higher is better); pure in its arguments."""
    spec = episode_spec(task, seed)
    return score(run(genome, active, task, seed), task, spec)


def episode_report(genome: np.ndarray, active: np.ndarray, task: QuadrupedTask,
                   seed: int) -> dict[str, float]:
    """Fitness and, on the ground, distance, phase score and gait measures of one episode."""
    spec = episode_spec(task, seed)
    ep = run(genome, active, task, seed)
    fitness = score(ep, task, spec)
    if task.kind != "walk":
        return {"fitness": fitness}
    m = gait.measure(ep, spec)
    return {"fitness": fitness, "distance": m.distance, "speed": m.speed,
            "phase_score": phase_score(ep, task, spec), "fell": float(m.fell),
            "min_stance": min(m.stance), "shin_contact": m.shin_contact,
            "torso_kept": m.torso_kept, "walks": float(gait.walks(m)),
            "sim_s": ep.n_steps * ep.dt}


def replay(genome: np.ndarray, active: np.ndarray, task: QuadrupedTask, seed: int,
           out: Path) -> dict:
    """Run one episode as ``evaluate`` does; write ``out``.png (gait) and ``out``.gif."""
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    spec = episode_spec(task, seed)
    ep = run(genome, active, task, seed)
    fitness = score(ep, task, spec)
    files = [draw.gait_diagram(ep, spec, out.with_suffix(".png"),
                               title=f"{task.kind}: fitness {fitness:.4g}"),
             draw.animation(ep, spec, out.with_suffix(".gif"), mode=task.mode)]
    result = {"fitness": fitness, "files": [str(f) for f in files],
              "steps": ep.n_steps, "fell": bool(ep.fell)}
    if task.kind == "walk":
        result.update(walk_report(ep, task, spec))
        result.update(gait.measure(ep, spec)._asdict())
        result["walks"] = gait.walks(gait.measure(ep, spec))
    return result
