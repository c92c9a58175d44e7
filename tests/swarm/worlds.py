"""Hand-built worlds for the engine tests."""

from __future__ import annotations

import swarm
from swarm.run import World


def world(robots: list[tuple[float, float, float]], pucks: list[tuple[float, float]] = (),
          obstacles: list[dict] = (), **sections) -> World:
    """A world with robots at fixed poses and pucks at fixed positions."""
    data = {
        "robots": {"count": len(robots), "start_poses": [list(p) for p in robots]},
        "pucks": {"layout": "custom", "positions": [list(p) for p in pucks],
                  "allow_overlap": True},   # hand-built piles and coincident pucks
        "obstacles": list(obstacles),
    }
    for key, value in sections.items():
        data.setdefault(key, {}).update(value)
    return World(swarm.scenario.build_scenario(data), seed=1)
