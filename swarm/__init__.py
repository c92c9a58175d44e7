"""Swarm foraging by stigmergy: a numba engine for robots, pucks and clusters.

>>> import swarm
>>> result = swarm.run(swarm.canonical_scenario(), "random_walk", seed=1)
>>> result.censored or result.foraging_time_min > 0
True
"""

# First, before any kernel is decorated: the cache keyed by the sources (docs/engine.md).
from swarm import _numba_cache  # noqa: F401  # isort: skip
from swarm.kernels.rng import derive_seeds
from swarm.record import Cluster, Records, RunResult, load_trace, save_trace
from swarm.run import ControllerError, World, run
from swarm.scenario import (
    Scenario,
    ScenarioError,
    apply_overrides,
    canonical_scenario,
    constant_density_scenario,
    load_scenario,
    scenario_from_toml,
    scenario_to_toml,
)

__all__ = [
    "Cluster", "ControllerError", "Records", "RunResult", "Scenario", "ScenarioError", "World",
    "apply_overrides", "canonical_scenario", "constant_density_scenario", "derive_seeds",
    "load_scenario", "load_trace", "run", "save_trace", "scenario_from_toml", "scenario_to_toml",
]
