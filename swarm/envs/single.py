"""``ForagingEnv``: one learning robot as a Gymnasium ``Env``; the others run a controller."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from swarm.batch import as_batch
from swarm.controller import params_to_array
from swarm.envs._episode import RENDER_MODES, Episodes
from swarm.run import ControllerError, resolve_controller, resolve_params
from swarm.scenario import Scenario


class ForagingEnv(gym.Env):
    """Robot ``robot`` learns; every other robot is driven by ``others`` (docs/envs.md).

    others: a registered controller name or controller object (compiled, per-robot
    Python or batch), with ``others_params`` (a dict of overrides). The rest of the
    options are those of ``ForagingParallelEnv``; the reward is the learning robot's.
    """

    metadata = {"render_modes": list(RENDER_MODES)}

    def __init__(self, scenario: Scenario | None = None, others: Any = "random_walk",
                 robot: int = 0, reward: str = "largest_cluster", shared_reward: bool = True,
                 max_steps: int = 3000, action_mode: str = "velocity",
                 render_mode: str | None = None, others_params: Any = None) -> None:
        self.episodes = Episodes(scenario, reward, shared_reward, max_steps, action_mode,
                                 render_mode)
        self.render_mode = render_mode
        self.metadata = self.episodes.metadata(type(self).metadata)
        n = self.episodes.sim.n
        if isinstance(robot, bool) or not isinstance(robot, (int, np.integer)) \
                or not 0 <= robot < n:
            raise ValueError(f"robot: {robot!r} is not a robot index in [0, {n - 1}]")
        self.robot = int(robot)
        self.others = resolve_controller(others)
        self.others_params = resolve_params(self.others, others_params)
        self._others = as_batch(self.others, skip=self.robot)
        self._cparams = params_to_array(self.others_params)
        (olo, ohi), (alo, ahi) = self.episodes.bounds()
        self.observation_space = spaces.Box(olo, ohi, dtype=np.float64)
        self.action_space = spaces.Box(alo, ahi, dtype=np.float64)
        self._memory = np.zeros((n, 1))

    @property
    def sim(self) -> Any:
        """The running ``ForagingSim`` (the world, for inspection)."""
        return self.episodes.sim

    def reset(self, *, seed: int | None = None, options: dict | None = None
              ) -> tuple[np.ndarray, dict]:
        super().reset(seed=seed)
        sim = self.episodes.new_episode(seed if seed is not None else
                                        int(self.np_random.integers(2 ** 63)))
        memory = self.others.init_memory(self.others_params, sim.n)
        self._memory = np.array(memory, dtype=np.float64, order="C")
        return sim.obs[self.robot].copy(), self.episodes.info()

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict]:
        ep = self.episodes
        sim = ep.sim
        cmd = sim.cmd
        mine = cmd[self.robot].copy()                 # NaN, senses: as pre-filled
        try:
            self._others.decide_batch(sim.obs, self._memory, self._cparams, ep.seed,
                                      sim.step_count, cmd)
        except Exception as exc:  # noqa: BLE001 - the other robots' controller's code
            raise ControllerError(f"controller {self.others.name!r}, step {sim.step_count}: "
                                  f"raised {type(exc).__name__}: {exc}") from exc
        cmd[self.robot] = mine
        ep.decode([action], cmd[self.robot:self.robot + 1], self.robot)
        ep.rewards.before(sim)
        sim.step()
        reward = float(ep.rewards.after(sim)[self.robot])
        terminated, truncated = ep.ended()
        return (sim.obs[self.robot].copy(), reward, terminated, truncated and not terminated,
                ep.info())

    def render(self) -> np.ndarray | None:
        return self.episodes.render()

    def close(self) -> None:
        self.episodes.close()
