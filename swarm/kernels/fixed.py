"""Puck coordinates as int64 fixed point, for sums that are exact in any order.

The concentration detectors report the bearing of the centroid of the pucks
each sector counts. Their three methods (``swarm.kernels.conc``) visit the
pucks in different orders and take whole runs of cells at once from running
sums (``swarm.kernels.grid.puck_grid_sort``); floating-point sums would then
differ in the last bits between methods. Integer sums do not: every method
sums ``fixed(x)`` and ``fixed(y)`` and gets the same centroid bit for bit.
"""

import numpy as np
from numba import njit

FIX_SCALE = 2.0 ** 20   # fixed-point units per metre (a unit is about 1 micrometre) [default]
FIX_UNIT = 1.0 / FIX_SCALE
#: The sums stay below 2**63 while pucks * (the arena's larger side, m) < FIX_LIMIT_M.
FIX_LIMIT_M = 2.0 ** 63 / FIX_SCALE


def check_fixed_point_range(n_pucks: int, width: float, height: float) -> None:
    """ValueError if the exact coordinate sums of the detectors could overflow int64."""
    if n_pucks * max(width, height) >= FIX_LIMIT_M:
        raise ValueError(f"pucks: {n_pucks} pucks in a {width} x {height} m arena are too many "
                         f"for the concentration detectors' exact sums (needs pucks x the "
                         f"larger side < {FIX_LIMIT_M:.3g} m)")


@njit(cache=True, _nrt=False)
def fixed(v):
    """A coordinate (m) as int64 fixed point in units of FIX_UNIT (truncated)."""
    return np.int64(v * FIX_SCALE)
