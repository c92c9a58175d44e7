"""The older name of :mod:`swarm.registry` (controllers found by name), kept so that
code written against it keeps working: every name is looked up in ``swarm.registry``."""

from typing import Any

from swarm import registry as _registry


def __getattr__(name: str) -> Any:
    return getattr(_registry, name)


def __dir__() -> list[str]:
    return dir(_registry)
