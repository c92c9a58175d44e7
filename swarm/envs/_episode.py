"""What both environments share: their options, seeding and spaces' bounds."""

from __future__ import annotations

from typing import Any

import numpy as np

from swarm.controller import OPTIONAL_SENSES
from swarm.envs.sim import (
    ACTION_MODES,
    ActionDecoder,
    ForagingSim,
    Rewards,
    observation_bounds,
)
from swarm.run import SEED_LIMIT
from swarm.scenario import Scenario

RENDER_MODES = ("rgb_array",)


class Episodes:
    """Options of an environment, checked once, and the episodes it runs.

    Seeding (docs/envs.md): ``reset(seed=s)`` runs the engine with run seed ``s``, the
    seed ``swarm.run(..., seed=s)`` takes, so an episode and a run of the same seed
    start alike; ``reset()`` without a seed takes the next run seed from a generator
    seeded by the last seed given (or by fresh entropy when none was ever given).
    """

    def __init__(self, scenario: Scenario | None, reward: str, shared_reward: bool,
                 max_steps: int, action_mode: str, render_mode: str | None) -> None:
        if isinstance(max_steps, bool) or not isinstance(max_steps, (int, np.integer)) \
                or max_steps < 1:
            raise ValueError(f"max_steps: {max_steps!r} is not a whole number >= 1")
        if action_mode not in ACTION_MODES:
            raise ValueError(f"action_mode: {action_mode!r} is not one of "
                             f"{', '.join(ACTION_MODES)}")
        if render_mode is not None and render_mode not in RENDER_MODES:
            raise ValueError(f"render_mode: {render_mode!r} is not None or one of "
                             f"{', '.join(RENDER_MODES)}")
        self.scenario = scenario if scenario is not None else Scenario()
        self.rewards = Rewards(reward, shared_reward)
        self.max_steps = int(max_steps)
        self.action_mode = action_mode
        self.render_mode = render_mode
        self.seeds: np.random.Generator | None = None
        self.sim = ForagingSim(self.scenario, 0, OPTIONAL_SENSES)   # sizes and bounds
        self.decode = ActionDecoder(action_mode, self.sim.world.wp)   # actions -> commands
        self.seed = 0
        self.renderer: Any = None

    def bounds(self) -> tuple[tuple[np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]]:
        """(observation low, high), (action low, high) of one robot."""
        s, wp = self.scenario, self.sim.world.wp
        return (observation_bounds(wp, self.sim.n_pucks, s.arena.width, s.arena.height,
                                   self.max_steps),
                (self.decode.low, self.decode.high))

    def new_episode(self, seed: int | None) -> ForagingSim:
        if seed is not None:
            if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) \
                    or not 0 <= seed < SEED_LIMIT:
                raise ValueError(f"seed: {seed!r} is not a whole number in [0, 2**63)")
            self.seeds = np.random.default_rng(int(seed))
            self.seed = int(seed)
        else:
            if self.seeds is None:
                self.seeds = np.random.default_rng()
            self.seed = int(self.seeds.integers(SEED_LIMIT))
        self.sim = ForagingSim(self.scenario, self.seed, OPTIONAL_SENSES)
        return self.sim

    def ended(self) -> tuple[bool, bool]:
        """(terminated, truncated): the pucks gathered (or the goal reached); max_steps."""
        sim = self.sim
        return sim.gathered or sim.goal_reached, sim.step_count >= self.max_steps

    def metadata(self, base: dict) -> dict:
        """An environment's metadata with this world's frame rate (one frame a step)."""
        return {**base, "render_fps": max(1, round(1.0 / self.sim.world.wp.control_dt))}

    def info(self) -> dict:
        sim = self.sim
        return {"step": sim.step_count, "n_clusters": sim.n_clusters,
                "largest_cluster": sim.largest, "pucks_held": sim.n_held, "seed": self.seed}

    def render(self) -> np.ndarray | None:
        if self.render_mode is None:
            return None
        if self.renderer is None:
            from swarm.envs.render import FrameRenderer

            self.renderer = FrameRenderer(self.scenario)
        return self.renderer.frame(self.sim)

    def close(self) -> None:
        if self.renderer is not None:
            self.renderer.close()
            self.renderer = None
