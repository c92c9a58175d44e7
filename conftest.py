"""Collection rules shared by every test path.

The doctests of ``swarm.envs`` import Gymnasium and PettingZoo, which come with the
``rl`` extra (and the ``test`` extra); without them those modules are left out of
collection instead of failing it, as ``tests/swarm/test_envs.py`` skips.
"""

collect_ignore_glob: list[str] = []
try:
    import gymnasium  # noqa: F401
    import pettingzoo  # noqa: F401
except ImportError:
    collect_ignore_glob.append("swarm/envs/*")
