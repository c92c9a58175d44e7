"""A test-function "robot": fitness is minus the squared distance to a target genome.

It implements the robot interface (docs/legged.md §1) with no physics, so the
GA, the stage masks, checkpoints and the CLI can be checked quickly and
against a known optimum. Protocols: ``staged`` (two stages), ``single`` and
``unfrozen`` (the two stages, the first one's genes free in the second).
"""

from __future__ import annotations

from pathlib import Path
from typing import NamedTuple

import numpy as np

from legged import ihu
from legged.ihu import Connection, Module, Network
from legged.stages import Stage, unfrozen
from swarm.kernels import rng

NAME = "toy"
PROTOCOLS = ("staged", "single", "unfrozen")

_MODULES = (Module("s0", "sensor"), Module("s1", "sensor"), Module("a0", "actuator"))
_CONNECTIONS = (Connection("s0", "a0"), Connection("a0", "s0"), Connection("s1", "a0"))


class ToyTask(NamedTuple):
    """Target genome and the size of the seed-dependent noise on the fitness."""

    target: tuple[float, ...]
    noise: float = 1e-3


def build_network() -> Network:
    """Two sensor IHUs and one actuator IHU, three connections (12 genes)."""
    return ihu.build_network(_MODULES, _CONNECTIONS)


def target() -> tuple[float, ...]:
    """The optimum: genes 0.1 * (index - 4), inside the gene range."""
    n = build_network().n_params
    return tuple(0.1 * (i - 4) for i in range(n))


def stages(protocol: str, generations: int = 20) -> tuple[Stage, ...]:
    task = ToyTask(target())
    if protocol in ("staged", "unfrozen"):
        st = (Stage("first", ("s0", "a0"), (("s0", "a0"), ("a0", "s0")), task, generations),
              Stage("second", ("s1",), (("s1", "a0"),), task, generations))
        return st if protocol == "staged" else unfrozen(st)
    if protocol == "single":
        return (Stage("all", ("s0", "s1", "a0"), tuple(tuple(c) for c in _CONNECTIONS), task,
                      2 * generations),)
    raise ValueError(f"protocol must be one of {PROTOCOLS}, got {protocol!r}")


def evaluate(genome: np.ndarray, active: np.ndarray, task: ToyTask, seed: int) -> float:
    """-(squared distance to the target) + noise * U(0, 1) from ``seed``."""
    t = np.asarray(task.target)
    return float(-np.sum((np.asarray(genome) - t) ** 2)
                 + task.noise * rng.uniform(seed, rng.STREAM_PLUGIN, -1, 0, 0))


def replay(genome: np.ndarray, active: np.ndarray, task: ToyTask, seed: int,
           out: Path) -> dict:
    """Write the genome and its fitness as text (the toy has no trajectory)."""
    f = evaluate(genome, active, task, seed)
    path = Path(out).with_suffix(".txt")
    path.write_text(f"fitness {f!r}\n" + "\n".join(repr(float(g)) for g in genome) + "\n")
    return {"fitness": f, "files": [str(path)]}
