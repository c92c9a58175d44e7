"""Swarm foraging by stigmergy: a numba engine for robots, pucks and clusters.

Four pucks in a 0.5 m arena, gathered by two random walkers into one cluster: the
run ends at the first record (one a minute) with every puck in one cluster on the floor.

>>> import swarm
>>> small = swarm.apply_overrides(swarm.canonical_scenario(), [
...     "arena.width=0.5", "arena.height=0.5", "pucks.grid_rows=2", "pucks.grid_cols=2"])
>>> result = swarm.run(small, "random_walk", seed=1)
>>> rec = result.records
>>> result.censored, int(rec.n_clusters[0]), int(rec.n_clusters[-1]), int(rec.n_held[-1])
(False, 4, 1, 0)
>>> result.foraging_time_s == float(rec.time_s[-1]) == 60 * result.foraging_time_min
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
