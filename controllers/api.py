"""The older name of :mod:`swarm.controller` (the controller contract), kept so that
plugins written against it keep working: every name is looked up in ``swarm.controller``,
so ``from controllers.api import Controller`` gives the engine's one ``Controller``."""

from typing import Any

from swarm import controller as _controller


def __getattr__(name: str) -> Any:
    return getattr(_controller, name)


def __dir__() -> list[str]:
    return dir(_controller)
