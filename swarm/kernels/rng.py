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


# ---- the same draws over arrays (batch controllers) ------------------------------------

@njit(cache=True, _nrt=False)
def _uniform_outer(seed, stream, robot, step, draw, out):
    """out[i, k] = uniform(seed, stream, robot[i], step, draw[k])."""
    for i in range(robot.size):
        for k in range(draw.size):
            out[i, k] = uniform(seed, stream, robot[i], step, draw[k])


@njit(cache=True, _nrt=False)
def _uniform_robots(seed, stream, robot, step, draw, out):
    """out[i] = uniform(seed, stream, robot[i], step, draw)."""
    for i in range(robot.size):
        out[i] = uniform(seed, stream, robot[i], step, draw)


@njit(cache=True, _nrt=False)
def _uniform_pairs(seed, stream, robot, step, draw, out):
    """out[i] = uniform(seed, stream, robot[i], step, draw[i])."""
    for i in range(robot.size):
        out[i] = uniform(seed, stream, robot[i], step, draw[i])


def uniform_array(seed: int, stream: int, robot: np.ndarray | int, step: int,
                  draw: np.ndarray | int) -> np.ndarray:
    """``uniform`` over arrays: the draw of every robot index in ``robot`` (any shape,
    integers >= -1) at one step, broadcast against ``draw``: the compiled ``uniform`` of
    each element, in one compiled loop (about a microsecond for a step's draws). The
    common shapes, robots of any shape with one draw or robots (k, 1) against draws
    (1, m), skip ``np.broadcast_arrays``, which costs more than the draws."""
    robot, draw = _int64_array(robot), _int64_array(draw)
    seed, stream, step = int(seed), int(stream), int(step)
    if draw.ndim == 0:   # one draw of each robot
        out = np.empty(robot.shape)
        _uniform_robots(seed, stream, robot.reshape(-1), step, int(draw), out.reshape(-1))
        return out
    r_shape, d_shape = robot.shape, draw.shape
    if robot.ndim == 2 and draw.ndim == 2 and r_shape[1] == 1 and d_shape[0] == 1:
        out = np.empty((r_shape[0], d_shape[1]))
        _uniform_outer(seed, stream, robot[:, 0], step, draw[0], out)
        return out
    robot, draw = np.broadcast_arrays(robot, draw)
    out = np.empty(robot.shape)
    _uniform_pairs(seed, stream, robot.ravel(), step, draw.ravel(), out.reshape(-1))
    return out


_INT64 = np.dtype(np.int64)


def _int64_array(x: np.ndarray | int) -> np.ndarray:
    """``x`` as an int64 array, without a call when it is one already."""
    return x if type(x) is np.ndarray and x.dtype == _INT64 else np.asarray(x, dtype=np.int64)
