"""The planar quadruped as a ``legged`` robot (interface of docs/legged.md §1).

Protocols (stage lists; see docs/quadruped.md for the reasoning):

``staged`` — the chapter's four stages [seed], with [default] sizes:
  1. ``one_joint``: modules LF_J1_pos, LF_J1_mot and their two pair links
     (8 genes); task: that joint oscillates, robot held in the air;
  2. ``all_joints``: the other 22 modules and their pair links (88 genes);
     task: every joint oscillates, in the air;
  3. ``joint_types``: the within-group links, 6 per IHU (144 genes); task:
     per joint type, the 4 joints oscillate in the trot phase relationship,
     in the air ("lying on its back");
  4. ``coupling``: the 16 links per IHU between the three groups (384 genes);
     task: on the ground, distance x phase score, 0 on a fall.
``single`` — one stage: all 24 modules and all 552 links (624 genes) on the
  stage-4 task, with as many generations as the four staged stages together
  (same evaluation budget at equal population size).
``staged_reduced`` / ``single_reduced`` — the same designs with fewer
  generations (the committed study); ``staged_smoke`` / ``single_smoke`` — a
  few generations and short episodes, for tests.

Episodes are deterministic given (genome, active, task, seed); the seed only
feeds the sensor noise (``spec.sensor_noise``, 0 by default).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from legged.ihu import Network
from legged.quadruped import draw
from legged.quadruped.controller import (
    NetworkDriver,
    build_quadruped_network,
    coupling_links,
    group_links,
    module_names,
    motor_name,
    pair_links,
    sensor_name,
)
from legged.quadruped.episode import Episode, simulate
from legged.quadruped.spec import N_JOINTS, QuadrupedSpec
from legged.quadruped.tasks import QuadrupedTask, check_task, score, task_spec, walk_report
from legged.stages import Stage

NAME = "quadruped"
PROTOCOLS = ("staged", "single", "staged_reduced", "single_reduced",
             "staged_smoke", "single_smoke")

# generations per stage (1, 2, 3, 4) of each protocol size [default]
GENERATIONS = {"": (20, 30, 40, 80), "_reduced": (8, 12, 15, 40), "_smoke": (1, 1, 1, 2)}
AIR_DURATION = {"": 5.0, "_reduced": 5.0, "_smoke": 2.0}     # s, stages 1-3 episodes
WALK_DURATION = {"": 8.0, "_reduced": 8.0, "_smoke": 2.0}    # s, stage-4 episodes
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
    for suffix in ("_reduced", "_smoke"):
        if protocol.endswith(suffix):
            return protocol[: -len(suffix)], suffix
    return protocol, ""


def walk_task(protocol: str = "staged") -> QuadrupedTask:
    """The stage-4 (and single-stage) task of ``protocol``."""
    _, size = _split(protocol)
    return QuadrupedTask("walk", duration=WALK_DURATION[size], transient=1.0)


def stages(protocol: str) -> tuple[Stage, ...]:
    """The stage list of ``protocol`` (``ValueError`` naming the valid ones if unknown)."""
    design, size = _split(protocol)
    gens = GENERATIONS[size]
    air = AIR_DURATION[size]
    transient = min(1.0, 0.25 * air)
    walk = walk_task(protocol)
    names = module_names()
    if design == "single":
        links = pair_links(range(N_JOINTS)) + group_links() + coupling_links()
        return (Stage("all_at_once", tuple(names), tuple(links), walk,
                      generations=sum(gens)),)
    first = (sensor_name(FIRST_JOINT), motor_name(FIRST_JOINT))
    others = tuple(n for n in names if n not in first)
    rest = [j for j in range(N_JOINTS) if j != FIRST_JOINT]
    return (
        Stage("one_joint", first, tuple(pair_links([FIRST_JOINT])),
              QuadrupedTask("oscillate", duration=air, transient=transient,
                            joints=(FIRST_JOINT,)), generations=gens[0]),
        Stage("all_joints", others, tuple(pair_links(rest)),
              QuadrupedTask("oscillate", duration=air, transient=transient),
              generations=gens[1]),
        Stage("joint_types", (), tuple(group_links()),
              QuadrupedTask("phase", duration=air, transient=transient),
              generations=gens[2]),
        Stage("coupling", (), tuple(coupling_links()), walk, generations=gens[3]),
    )


def run(genome: np.ndarray, active: np.ndarray, task: QuadrupedTask, seed: int,
        spec: QuadrupedSpec | None = None, stop_on_fall: bool = True) -> Episode:
    """One episode of ``task`` in ``spec`` (default: the task's world)."""
    check_task(task)
    spec = spec or task_spec(task)
    driver = NetworkDriver(build_network(), genome, active, spec, seed)
    return simulate(spec, driver, task.duration, task.mode, stop_on_fall=stop_on_fall)


def evaluate(genome: np.ndarray, active: np.ndarray, task: QuadrupedTask, seed: int) -> float:
    """Fitness of one episode (higher is better); pure in its arguments."""
    spec = task_spec(task)
    return score(run(genome, active, task, seed, spec), task, spec)


def replay(genome: np.ndarray, active: np.ndarray, task: QuadrupedTask, seed: int,
           out: Path) -> dict:
    """Run one episode as ``evaluate`` does; write ``out``.png (gait) and ``out``.gif."""
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    spec = task_spec(task)
    ep = run(genome, active, task, seed, spec)
    fitness = score(ep, task, spec)
    files = [draw.gait_diagram(ep, spec, out.with_suffix(".png"),
                               title=f"{task.kind}: fitness {fitness:.4g}"),
             draw.animation(ep, spec, out.with_suffix(".gif"), mode=task.mode)]
    result = {"fitness": fitness, "files": [str(f) for f in files],
              "steps": ep.n_steps, "fell": bool(ep.fell)}
    if task.kind == "walk":
        result.update(walk_report(ep, task, spec))
    return result
