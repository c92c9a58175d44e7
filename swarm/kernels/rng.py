"""Counter-based random numbers: every draw is a pure function of identifiers.

``uniform(seed, stream, robot, step, draw)`` hashes its five integer arguments
with a SplitMix64-style finaliser chain, so a run's randomness does not depend
on the order in which robots are processed, the number of threads, the driver
(compiled or Python) or the process that runs it (docs/models.md §0).

A stateful generator (``np.random.Generator``) was rejected: its stream would
have to be threaded through every kernel and would tie results to call order.

Stream identifiers live in the table below. Built-in controllers use 100-199,
plugins use ids >= 200.
"""

import numpy as np
from numba import njit

# ---- stream table ----------------------------------------------------------
STREAM_START_POSE = 1      # robot start poses
STREAM_PUCK_LAYOUT = 2     # random-uniform puck layouts
STREAM_BECKERS_TURN = 3    # Beckers-mode back-off turn angle
STREAM_SENSOR_NOISE = 4    # sensor noise (Khepera IR)
STREAM_SEED_DERIVE = 5     # deriving run seeds from a root seed
STREAM_GA = 6              # genetic algorithm draws (legged)
STREAM_CONTROLLER = 100    # first id of the built-in controllers' block (100-199):
#                            101 random_walk, 102 concentration, 103 the immune family
STREAM_PLUGIN = 200        # first id free for plugins

_GOLDEN = np.uint64(0x9E3779B97F4A7C15)
_M1 = np.uint64(0xBF58476D1CE4E5B9)
_M2 = np.uint64(0x94D049BB133111EB)
_S30 = np.uint64(30)
_S27 = np.uint64(27)
_S31 = np.uint64(31)
_S11 = np.uint64(11)
_INV_2_53 = 1.0 / 9007199254740992.0


@njit(cache=True, _nrt=False)
def _mix(z):
    """SplitMix64 finaliser: a bijective avalanche of a 64-bit word."""
    z = (z ^ (z >> _S30)) * _M1
    z = (z ^ (z >> _S27)) * _M2
    return z ^ (z >> _S31)


@njit(cache=True, _nrt=False)
def hash64(seed, stream, robot, step, draw):
    """64-bit hash of the five identifiers (each an integer >= 0 or -1)."""
    z = _mix(np.uint64(seed) + _GOLDEN)
    z = _mix(z ^ (np.uint64(stream) + _GOLDEN))
    z = _mix(z ^ (np.uint64(robot + 1) * _GOLDEN))
    z = _mix(z ^ (np.uint64(step + 1) + _M1))
    z = _mix(z ^ (np.uint64(draw + 1) * _M2))
    return z


@njit(cache=True, _nrt=False)
def uniform(seed, stream, robot, step, draw):
    """A float64 in [0, 1) from the top 53 bits of ``hash64``."""
    return np.float64(hash64(seed, stream, robot, step, draw) >> _S11) * _INV_2_53


@njit(cache=True, _nrt=False)
def uniform_range(seed, stream, robot, step, draw, lo, hi):
    """A float64 in [lo, hi)."""
    return lo + (hi - lo) * uniform(seed, stream, robot, step, draw)


@njit(cache=True, _nrt=False)
def normal(seed, stream, robot, step, draw):
    """A standard normal draw (Box-Muller over draws ``2*draw`` and ``2*draw+1``)."""
    u1 = uniform(seed, stream, robot, step, 2 * draw)
    u2 = uniform(seed, stream, robot, step, 2 * draw + 1)
    return np.sqrt(-2.0 * np.log(1.0 - u1)) * np.cos(2.0 * np.pi * u2)


def derive_seeds(root_seed: int, n: int) -> list[int]:
    """``n`` run seeds derived from one root seed, each below 2**63."""
    if root_seed < 0:
        raise ValueError(f"root_seed must be >= 0, got {root_seed}")
    return [int(hash64(root_seed, STREAM_SEED_DERIVE, -1, i, 0) >> np.uint64(1))
            for i in range(n)]


# ---- the same draws over arrays, in NumPy (batch controllers) --------------------------
_MASK64 = (1 << 64) - 1


def _mix_int(z: int) -> int:
    """``_mix`` on a Python int (exact, modulo 2**64)."""
    z = ((z ^ (z >> 30)) * int(_M1)) & _MASK64
    z = ((z ^ (z >> 27)) * int(_M2)) & _MASK64
    return z ^ (z >> 31)


# 0-d uint64 constants: NumPy combines them with uint64 arrays faster than scalars
_A30, _A27, _A31, _A11 = (np.array(k, np.uint64) for k in (30, 27, 31, 11))
_AM1, _AM2 = np.array(_M1), np.array(_M2)


def _mix_array(z: np.ndarray) -> np.ndarray:
    """``_mix`` in place on a uint64 array (NumPy's uint64 products wrap modulo 2**64)."""
    t = np.right_shift(z, _A30)
    z ^= t
    z *= _AM1
    np.right_shift(z, _A27, out=t)
    z ^= t
    z *= _AM2
    np.right_shift(z, _A31, out=t)
    z ^= t
    return z


_PREFIX_CACHE: dict[tuple[int, int], np.ndarray] = {}
_PREFIX_CACHE_SIZE = 16   # (seed, stream) pairs kept: a run uses one or a few


def _robot_prefix(seed: int, stream: int, n_robots: int) -> np.ndarray:
    """The first three rounds of ``hash64`` (seed, stream, robot) for robots -1 .. n-1
    (entry r + 1): they do not depend on the step, so they are computed once per seed."""
    key = (seed, stream)
    cached = _PREFIX_CACHE.get(key)
    if cached is not None and cached.size >= n_robots + 1:
        return cached
    z = _mix_int((seed + int(_GOLDEN)) & _MASK64)
    z = _mix_int(z ^ ((stream + int(_GOLDEN)) & _MASK64))
    n = max(n_robots, 2 * (cached.size - 1) if cached is not None else 0)
    r = np.arange(n + 1, dtype=np.uint64)           # robot + 1 for robots -1 .. n-1
    r *= _GOLDEN
    r ^= np.uint64(z)
    prefix = _mix_array(r)
    if len(_PREFIX_CACHE) >= _PREFIX_CACHE_SIZE:
        _PREFIX_CACHE.pop(next(iter(_PREFIX_CACHE)))
    _PREFIX_CACHE[key] = prefix
    return prefix


_DRAW_CACHE: dict[tuple, np.ndarray] = {}


def _draw_term(draw: np.ndarray) -> np.ndarray:
    """(draw + 1) * M2 of the last round of ``hash64``; a controller asks for the same few
    draw arrays every step, so they are kept."""
    key = (draw.shape, draw.tobytes())
    d = _DRAW_CACHE.get(key)
    if d is None:
        if draw.ndim == 0:
            d = np.array(((int(draw) + 1) * int(_M2)) & _MASK64, np.uint64)
        else:
            d = draw.astype(np.uint64) + np.uint64(1)
            d *= _AM2
        if len(_DRAW_CACHE) >= 64:
            _DRAW_CACHE.clear()
        _DRAW_CACHE[key] = d
    return d


def hash64_array(seed: int, stream: int, robot: np.ndarray, step: int,
                 draw: np.ndarray | int) -> np.ndarray:
    """``hash64`` of every robot index in ``robot`` (any shape, integers >= -1) at one
    step, broadcast against ``draw``: element for element the value the compiled
    ``hash64(seed, stream, robot, step, draw)`` returns (tested)."""
    robot = np.asarray(robot, dtype=np.int64)
    draw = np.asarray(draw, dtype=np.int64)
    scalar_robot = robot.ndim == 0
    if scalar_robot:   # 0-d arithmetic would warn on the intended wrap-around
        robot = robot.reshape(1)
    prefix = _PREFIX_CACHE.get((int(seed), int(stream)))
    try:
        r = prefix[robot + 1]                     # a copy: fancy indexing
    except (TypeError, IndexError):               # none yet, or too few robots
        prefix = _robot_prefix(int(seed), int(stream), int(robot.max(initial=-1)) + 1)
        r = prefix[robot + 1]
    r ^= np.array((int(step) + 1 + int(_M1)) & _MASK64, np.uint64)
    r = _mix_array(r)
    z = _mix_array(r ^ _draw_term(draw))
    return z.reshape(draw.shape) if scalar_robot else z   # the shape robot x draw broadcast to


def uniform_array(seed: int, stream: int, robot: np.ndarray, step: int,
                  draw: np.ndarray | int) -> np.ndarray:
    """``uniform`` over arrays: float64 draws in [0, 1), equal bit for bit to the
    compiled ``uniform(seed, stream, robot, step, draw)`` of each element."""
    z = hash64_array(seed, stream, robot, step, draw)
    z >>= _A11
    return z.astype(np.float64) * _INV_2_53
