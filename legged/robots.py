"""Robot registry: a name maps to a module path, imported only when asked for.

A robot module implements the interface of docs/legged.md §1 (``NAME``,
``PROTOCOLS``, ``build_network``, ``stages``, ``evaluate``, ``replay``).
``get`` also accepts a dotted module path, so a robot outside this package
can be used without registering it.
"""

from __future__ import annotations

import difflib
import importlib
from types import ModuleType

ROBOTS: dict[str, str] = {
    "khepera": "legged.khepera.robot",
    "quadruped": "legged.quadruped.robot",
    "toy": "legged.toy",            # a test-function robot (checks the GA and checkpoints)
}

REQUIRED = ("NAME", "PROTOCOLS", "build_network", "stages", "evaluate", "replay")


def names() -> list[str]:
    """Registered robot names."""
    return sorted(ROBOTS)


def get(name: str) -> ModuleType:
    """The robot module registered as ``name`` (or the module at dotted path ``name``)."""
    if name in ROBOTS:
        path = ROBOTS[name]
    elif "." in name:
        path = name
    else:
        close = difflib.get_close_matches(name, ROBOTS, n=1)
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
