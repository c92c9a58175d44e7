"""Episode conditions: what varies from one evaluation episode to the next.

One interface for every robot. A robot's task carries a ``variation`` field
(a ``Variation``: ranges); each episode draws its concrete ``Conditions`` from
the episode seed with ``sample(variation, seed)``, so an episode stays a pure
function of (genome, active, task, seed). Evolution evaluates every genome on
several such episodes (``Stage.episodes``); validation re-runs a champion on
held-out seeds, under a wider held-out ``Variation`` and on longer episodes
(``legged.validate``).

Fields a robot does not model are ignored by it (documented per robot: the
Khepera has no friction or mass parameter; the quadruped uses all of them).

Random streams: legged draws from ``rng.STREAM_PLUGIN + 20 ..`` (220-229):
``STREAM_CONDITIONS`` for the per-episode conditions here, and
``STREAM_ACTUATOR_NOISE`` for per-step actuator noise in the robots' kernels.
"""

from __future__ import annotations

from typing import Any, NamedTuple

from swarm.kernels import rng

STREAM_CONDITIONS = rng.STREAM_PLUGIN + 20       # per-episode conditions (this module)
STREAM_ACTUATOR_NOISE = rng.STREAM_PLUGIN + 21   # per-step actuator noise (robot kernels)


class Variation(NamedTuple):
    """Ranges (lo, hi) from which each episode draws its conditions, uniformly."""

    sensor_noise: tuple[float, float] = (0.0, 0.0)    # s.d. of additive sensor noise,
    #                                                   sensor reading units
    actuator_noise: tuple[float, float] = (0.0, 0.0)  # s.d. of additive noise on each
    #                                                   actuator command, full-scale units
    friction: tuple[float, float] = (1.0, 1.0)        # multiplier of the nominal friction
    mass: tuple[float, float] = (1.0, 1.0)            # multiplier of the nominal body mass
    start_pose: float = 1.0                           # scale of the start-pose perturbation
    #                                                   (0: the nominal pose; robot-defined)
    duration: float = 1.0                             # multiplier of the episode length


class Conditions(NamedTuple):
    """The concrete conditions of one episode (drawn by ``sample``)."""

    sensor_noise: float
    actuator_noise: float
    friction: float
    mass: float
    start_pose: float
    duration: float


NOMINAL = Variation()


def check_variation(v: Variation) -> Variation:
    """Return ``v`` or raise ``ValueError`` naming the bad field and its valid range."""
    for name, floor in (("sensor_noise", 0.0), ("actuator_noise", 0.0), ("friction", None),
                        ("mass", None)):
        rng_ = getattr(v, name)
        try:
            lo, hi = (float(x) for x in rng_)
        except (TypeError, ValueError) as exc:
            raise ValueError(f"Variation.{name} must be a (lo, hi) pair, got {rng_!r}") from exc
        if not lo <= hi:
            raise ValueError(f"Variation.{name} must have lo <= hi, got {rng_!r}")
        if floor is not None and lo < floor:
            raise ValueError(f"Variation.{name} must be >= 0, got {rng_!r}")
        if floor is None and lo <= 0.0:
            raise ValueError(f"Variation.{name} multipliers must be > 0, got {rng_!r}")
    if not float(v.start_pose) >= 0.0:
        raise ValueError(f"Variation.start_pose must be >= 0, got {v.start_pose}")
    if not float(v.duration) > 0.0:
        raise ValueError(f"Variation.duration must be > 0, got {v.duration}")
    return v


def _draw(lo: float, hi: float, seed: int, k: int) -> float:
    if lo == hi:
        return float(lo)
    return float(rng.uniform_range(seed, STREAM_CONDITIONS, -1, 0, k, float(lo), float(hi)))


def sample(v: Variation, seed: int) -> Conditions:
    """The conditions of the episode with ``seed`` (a pure function of both)."""
    check_variation(v)
    return Conditions(_draw(*v.sensor_noise, seed, 0), _draw(*v.actuator_noise, seed, 1),
                      _draw(*v.friction, seed, 2), _draw(*v.mass, seed, 3),
                      float(v.start_pose), float(v.duration))


def with_variation(task: Any, variation: Variation) -> Any:
    """``task`` with its ``variation`` field replaced (``TypeError`` if it has none)."""
    if not hasattr(task, "_replace") or "variation" not in getattr(task, "_fields", ()):
        raise TypeError(f"task {type(task).__name__} has no 'variation' field "
                        "(see legged.conditions)")
    return task._replace(variation=check_variation(variation))
