"""The foraging world as reinforcement-learning environments (docs/envs.md).

``ForagingParallelEnv`` (PettingZoo ``ParallelEnv``, one agent per robot) and
``ForagingEnv`` (Gymnasium ``Env``, one learning robot among robots driven by a
controller), both stepped through the batch path of ``swarm.batch``. They need
the ``rl`` extra: ``pip install "swarm-foraging[rl]"``. Importing ``swarm`` never
imports PettingZoo or Gymnasium; importing ``swarm.envs`` does.
"""

from __future__ import annotations

try:
    import gymnasium  # noqa: F401
    import pettingzoo  # noqa: F401
except ImportError as exc:  # pragma: no cover - depends on the installation
    raise ImportError(f"swarm.envs needs the rl extra (gymnasium, pettingzoo): "
                      f"pip install 'swarm-foraging[rl]' ({exc})") from exc

from swarm.envs.parallel import ForagingParallelEnv
from swarm.envs.sim import ACTION_MODES, REWARDS, ForagingSim
from swarm.envs.single import ForagingEnv

#: ``gymnasium.make("swarm/Foraging-v0", ...)`` builds a ``ForagingEnv``.
ENV_ID = "swarm/Foraging-v0"
if ENV_ID not in gymnasium.registry:
    gymnasium.register(id=ENV_ID, entry_point="swarm.envs.single:ForagingEnv")

__all__ = ["ACTION_MODES", "ENV_ID", "REWARDS", "ForagingEnv", "ForagingParallelEnv", "ForagingSim"]
