"""Foraging and navigation controllers (docs/models.md), found by name.

>>> from controllers import registry
>>> registry.get("random_walk").name
'random_walk'
"""

# First, before any kernel is decorated: the cache keyed by the sources (docs/engine.md).
import swarm._numba_cache  # noqa: F401  # isort: skip
from controllers.api import (
    CMD_SIZE,
    DECIDE_SIG,
    OBS_SIZE,
    Controller,
    PythonController,
    check_controller,
)

__all__ = ["CMD_SIZE", "DECIDE_SIG", "OBS_SIZE", "Controller", "PythonController",
           "check_controller"]
