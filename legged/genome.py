"""Named slices over the flat genome: masks and views by module or connection name.

The genome of an IHU network is one float64 vector (layout in ``legged.ihu``).
Stages, checkpoints and reports refer to blocks of it by name; these helpers
turn names into boolean masks and back, so freezing is a single mask.
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np

from legged.ihu import Network


def mask_of(network: Network, names: Iterable[str]) -> np.ndarray:
    """Boolean mask (n_params,) that is True on the slices named ``names``."""
    mask = np.zeros(network.n_params, dtype=np.bool_)
    for name in names:
        if name not in network.slices:
            raise KeyError(f"no parameter block named {name!r} in the network")
        mask[network.slices[name]] = True
    return mask


def block(network: Network, genome: np.ndarray, name: str) -> np.ndarray:
    """A copy of the genes of block ``name``."""
    return np.array(genome[network.slices[name]], dtype=np.float64)


def names_of(network: Network, mask: np.ndarray) -> list[str]:
    """Names of the blocks that are entirely True in ``mask`` (in layout order)."""
    return [n for n, s in network.slices.items() if bool(np.all(mask[s]))]
