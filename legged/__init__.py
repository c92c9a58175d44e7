"""Progressive design through staged evolution of modular (IHU) controllers (docs/legged.md).

Public names: ``legged.ihu`` (modules, networks), ``legged.stages`` (Stage),
``legged.ga`` (ask/tell GA), ``legged.evolve`` (runs with checkpoints),
``legged.robots`` (robot registry). See docs/legged.md.
"""

# First, before any kernel is decorated: the cache keyed by the sources (docs/engine.md).
import swarm._numba_cache  # noqa: F401

__all__ = ["ga", "genome", "ihu", "robots", "stages"]
