"""Inlined forms of the engine's per-robot and per-stage kernels.

numba passes every array of a struct-of-arrays argument as seven machine words, so a
call that takes the robots, the puck grid and the world parameters copies some three
hundred words; made once per robot per step, those copies cost about as much as the
work itself. ``inlined(kernel)`` is a second compiled form of an ``@njit`` kernel that
numba inlines at each call site from another kernel (at the level of its own IR: the
caller reads the arrays in place); the kernel itself stays a normal function for
callers from Python and for the threaded stages.

Never call an inlined form from a ``prange`` body: numba's parallel lowering can
misclassify the inlined function's locals (observed: a threaded run that differed from
the one-thread run). The threaded stages call the plain kernels.
"""

from numba import njit


def inlined(kernel):
    """``kernel`` (an ``@njit`` dispatcher) as a function numba inlines into its callers
    (with numba's JIT disabled, the plain Python function)."""
    return njit(_nrt=False, inline="always")(getattr(kernel, "py_func", kernel))
