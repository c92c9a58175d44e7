"""Foraging and navigation controllers (SPEC §2), found by name.

>>> from controllers import registry
>>> registry.get("random_walk").name
'random_walk'
"""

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
