"""``ForagingParallelEnv``: the foraging world as a PettingZoo ``ParallelEnv``, an agent a robot."""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium import spaces
from pettingzoo import ParallelEnv

from swarm.envs._episode import RENDER_MODES, Episodes
from swarm.scenario import Scenario


class ForagingParallelEnv(ParallelEnv):
    """Every robot an agent (``robot_0`` ...); all act at once (docs/envs.md).

    scenario: a ``swarm.Scenario`` (default: the canonical task). reward: one of
    ``swarm.envs.REWARDS``; shared_reward: every agent gets the team's reward, else
    its own share. max_steps: truncation. action_mode: one of ``ACTION_MODES``.
    An observation is the robot's observation row (``controllers.api`` layout) as a
    float64 ``Box``; an action a float64 ``Box`` row whose last entry is the grip.
    Episodes end for every agent at once: terminated when the pucks form one cluster
    (or a scenario's goal is reached), truncated at ``max_steps``.
    """

    metadata = {"render_modes": list(RENDER_MODES), "name": "swarm_foraging_v0",
                "is_parallelizable": True}

    def __init__(self, scenario: Scenario | None = None, reward: str = "largest_cluster",
                 shared_reward: bool = True, max_steps: int = 3000,
                 action_mode: str = "velocity", render_mode: str | None = None) -> None:
        self.episodes = Episodes(scenario, reward, shared_reward, max_steps, action_mode,
                                 render_mode)
        self.render_mode = render_mode
        self.metadata = self.episodes.metadata(type(self).metadata)
        n = self.episodes.sim.n
        self.possible_agents = [f"robot_{i}" for i in range(n)]
        self.agents: list[str] = []
        (olo, ohi), (alo, ahi) = self.episodes.bounds()
        self._obs_space = spaces.Box(olo, ohi, dtype=np.float64)
        self._act_space = spaces.Box(alo, ahi, dtype=np.float64)
        self._index = {a: i for i, a in enumerate(self.possible_agents)}

    def observation_space(self, agent: str) -> spaces.Box:
        """The one observation space every agent shares (the same object each call)."""
        self._check_agent(agent)
        return self._obs_space

    def action_space(self, agent: str) -> spaces.Box:
        """The one action space every agent shares (the same object each call)."""
        self._check_agent(agent)
        return self._act_space

    def _check_agent(self, agent: str) -> None:
        if agent not in self._index:
            raise KeyError(f"agent {agent!r}: not one of robot_0 .. "
                           f"robot_{len(self.possible_agents) - 1}")

    @property
    def sim(self) -> Any:
        """The running ``ForagingSim`` (the world, for inspection)."""
        return self.episodes.sim

    def _observations(self) -> dict[str, np.ndarray]:
        obs = self.episodes.sim.obs
        return {a: obs[i].copy() for i, a in enumerate(self.agents)}

    def reset(self, seed: int | None = None, options: dict | None = None
              ) -> tuple[dict[str, np.ndarray], dict[str, dict]]:
        self.episodes.new_episode(seed)
        self.agents = list(self.possible_agents)
        info = self.episodes.info()
        return self._observations(), {a: dict(info) for a in self.agents}

    def step(self, actions: dict[str, Any]) -> tuple[dict, dict, dict, dict, dict]:
        if not self.agents:
            raise RuntimeError("the episode has ended: call reset() first")
        missing = [a for a in self.agents if a not in actions]
        if missing:
            raise ValueError(f"actions: no action for {', '.join(missing)}")
        unknown = sorted(set(actions) - set(self.agents))
        if unknown:
            raise ValueError(f"actions: {', '.join(unknown)} is not a live agent")
        ep = self.episodes
        sim = ep.sim
        ep.decode([actions[a] for a in self.agents], sim.cmd)
        ep.rewards.before(sim)
        sim.step()
        reward = ep.rewards.after(sim)
        terminated, truncated = ep.ended()
        agents = self.agents
        obs = self._observations()
        info = ep.info()
        rewards = {a: float(reward[self._index[a]]) for a in agents}
        terminations = dict.fromkeys(agents, terminated)
        truncations = dict.fromkeys(agents, truncated and not terminated)
        infos = {a: dict(info) for a in agents}
        if terminated or truncated:
            self.agents = []
        return obs, rewards, terminations, truncations, infos

    def render(self) -> np.ndarray | None:
        return self.episodes.render()

    def close(self) -> None:
        self.episodes.close()
