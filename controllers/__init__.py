"""The built-in foraging and navigation controllers (docs/models.md).

They are plugins of the engine like any other: each module defines a
``CONTROLLER`` against the contract in :mod:`swarm.controller`, and
:mod:`swarm.registry` finds them by name. ``controllers`` depends on ``swarm``,
never the other way.

>>> from swarm import registry
>>> registry.get("random_walk").name
'random_walk'
"""

# First, before any kernel is decorated: the cache keyed by the sources (docs/engine.md).
import swarm._numba_cache  # noqa: F401  # isort: skip
from swarm.controller import (
    CMD_SIZE,
    DECIDE_SIG,
    OBS_SIZE,
    Controller,
    PythonController,
    check_controller,
)

__all__ = ["CMD_SIZE", "DECIDE_SIG", "OBS_SIZE", "Controller", "PythonController",
           "check_controller"]
