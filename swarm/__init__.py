"""Swarm foraging by stigmergy: a numba engine for robots, pucks and clusters.

Four pucks in a 0.5 m arena, gathered by two random walkers into one cluster:

>>> import swarm
>>> small = swarm.apply_overrides(swarm.canonical_scenario(), [
...     "arena.width=0.5", "arena.height=0.5", "pucks.grid_rows=2", "pucks.grid_cols=2"])
>>> result = swarm.run(small, "random_walk", seed=1)
>>> result.censored, result.foraging_time_min
(False, 3.0)
>>> [int(n) for n in result.records.n_clusters]    # clusters at each record (every minute)
[4, 4, 2, 1]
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
