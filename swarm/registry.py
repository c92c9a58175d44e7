"""Find controllers by name: the built-in set first, then entry points.

Entry points of the group ``swarm.controllers`` are listed lazily and only the
one asked for is loaded (no import-time plugin loading). An unknown name fails
with the available names and the closest match.
"""

from __future__ import annotations

import difflib
import importlib
from importlib.metadata import entry_points
from typing import Any

GROUP = "swarm.controllers"

#: Built-in controllers: name -> "module:attribute", imported on first use.
BUILTIN = {
    "random_walk": "controllers.random_walk:CONTROLLER",
    "concentration": "controllers.concentration:CONTROLLER",
    "immune": "controllers.immune:CONTROLLER",
    "immune_amygdala": "controllers.immune_amygdala:CONTROLLER",
    "immune_amygdala_advisor": "controllers.immune_amygdala_advisor:CONTROLLER",
}

_loaded: dict[str, Any] = {}


class PluginError(RuntimeError):
    """A plugin that cannot be loaded: names the entry point and its distribution."""


class UnknownControllerError(KeyError):
    def __str__(self) -> str:  # KeyError quotes its message; show it plain
        return str(self.args[0])


def _entry_points() -> dict[str, Any]:
    return {ep.name: ep for ep in entry_points(group=GROUP)}


def names() -> list[str]:
    """Every available controller name, built-ins first, then plugins (sorted)."""
    plugins = sorted(n for n in _entry_points() if n not in BUILTIN)
    return list(BUILTIN) + plugins


def _load_target(target: str) -> Any:
    module, _, attr = target.partition(":")
    return getattr(importlib.import_module(module), attr)


def get(name: str) -> Any:
    """The controller registered under ``name``."""
    if name in _loaded:
        return _loaded[name]
    if name in BUILTIN:
        ctrl = _load_target(BUILTIN[name])
    else:
        eps = _entry_points()
        if name not in eps:
            available = names()
            close = difflib.get_close_matches(name, available, n=1)
            hint = f"did you mean {close[0]!r}? " if close else ""
            raise UnknownControllerError(f"unknown controller {name!r}; {hint}"
                                         f"available: {', '.join(available)}")
        ctrl = _load_plugin(eps[name])
    _loaded[name] = ctrl
    return ctrl


def _load_plugin(ep: Any) -> Any:
    """Load an entry point; any failure names the entry point and its distribution."""
    dist = getattr(ep, "dist", None)
    origin = f"{dist.name} {dist.version}" if dist is not None else "an unknown distribution"
    where = f"plugin {ep.name!r} (entry point {ep.value!r} in group {GROUP!r}, from {origin})"
    try:
        ctrl = ep.load()
    except Exception as exc:  # noqa: BLE001 - any import-time failure of foreign code
        raise PluginError(f"{where} failed to load: {type(exc).__name__}: {exc}") from exc
    missing = [a for a in ("name", "decide", "init_memory", "make_params")
               if not hasattr(ctrl, a)]
    if missing:
        raise PluginError(f"{where} is not a controller: it lacks {', '.join(missing)} "
                          "(see docs/plugins.md)")
    return ctrl


def describe() -> dict[str, str]:
    """name -> one-line description, for ``swarm controllers``."""
    out = {}
    for n in names():
        try:
            out[n] = get(n).description
        except Exception as exc:  # noqa: BLE001 - a broken plugin must not hide the others
            out[n] = f"(failed to load: {exc})"
    return out
