"""Compiled kernels of the foraging engine.

Every kernel is a plain ``@njit(cache=True)`` function over arrays, scalars and
``NamedTuple`` parameters. Kernels write into caller-allocated outputs, never
allocate per step on the hot path, never read module-level configuration, and
iterate in index order so results do not depend on scheduling. Public wrappers
that validate inputs live one level up (``swarm.clusters``, ``swarm.sensing``).
"""
