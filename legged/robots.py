"""Robot registry: a name maps to a module path, imported only when asked for.

A robot module implements the interface of docs/legged.md §1 (``NAME``,
``PROTOCOLS``, ``build_network``, ``stages``, ``evaluate``, ``replay``).
A robot outside this package registers an entry point in the group
``legged.robots`` (name = the robot's name, value = its module). ``get`` never
imports a module named by its argument: names come from files (``champion.json``,
checkpoints), and a file must not choose which code runs (docs/trust.md).
"""

from __future__ import annotations

import difflib
import importlib
from importlib.metadata import entry_points
from types import ModuleType

#: Entry-point group of robots installed by other distributions.
GROUP = "legged.robots"

ROBOTS: dict[str, str] = {
    "khepera": "legged.khepera.robot",
    "quadruped": "legged.quadruped.robot",
    "toy": "legged.toy",            # a test-function robot (checks the GA and checkpoints)
}

REQUIRED = ("NAME", "PROTOCOLS", "build_network", "stages", "evaluate", "replay")


def _plugins() -> dict[str, str]:
    return {ep.name: ep.value for ep in entry_points(group=GROUP) if ep.name not in ROBOTS}


def names() -> list[str]:
    """Registered robot names (built-in and entry points)."""
    return sorted({*ROBOTS, *_plugins()})


def get(name: str) -> ModuleType:
    """The robot module registered as ``name`` (built-in or entry point; never a path)."""
    if not isinstance(name, str):
        raise ValueError(f"robot name must be a string, got {name!r}")
    plugins = _plugins() if name not in ROBOTS else {}
    if name in ROBOTS:
        path = ROBOTS[name]
    elif name in plugins:
        path = plugins[name].partition(":")[0]
    else:
        close = difflib.get_close_matches(str(name), names(), n=1)
        hint = f"; did you mean {close[0]!r}?" if close else ""
        raise ValueError(f"unknown robot {name!r} (known: {', '.join(names())}){hint}")
    try:
        module = importlib.import_module(path)
    except ImportError as exc:
        raise ValueError(f"robot {name!r}: cannot import {path}: {exc}") from exc
    check_robot(module)
    return module


def check_robot(module: ModuleType) -> None:
    """Raise ``TypeError`` if ``module`` lacks part of the robot interface."""
    missing = [a for a in REQUIRED if not hasattr(module, a)]
    if missing:
        raise TypeError(f"robot module {module.__name__} lacks {', '.join(missing)} "
                        "(see docs/legged.md §1)")
    if not module.PROTOCOLS:
        raise TypeError(f"robot module {module.__name__}: PROTOCOLS is empty")
