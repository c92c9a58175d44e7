"""Stages as data: which modules are new, which connections evolve, on which task.

A stage (SPEC §4, Téllez & Angulo 2008) introduces modules and evolves the
parameters of those modules and of the connections it lists; everything
evolved in an earlier stage is frozen, and the stage starts from the previous
stage's champion [default]. Freezing is one boolean mask over the genome
(``stage_masks``), so "only new parameters evolve" is one line to audit in
``legged.ga``: ``child = np.where(mask, child, base)``.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, NamedTuple

import numpy as np

from legged.genome import mask_of
from legged.ihu import Network, connection_name


class StageError(ValueError):
    """A stage list that cannot be run (names the stage and the offending item)."""


class Stage(NamedTuple):
    """One stage of a progressive design.

    name: label; new_modules: module names introduced here;
    evolved_connections: (src, dst) pairs evolved here; task: robot-defined,
    picklable description of the evaluation; generations: GA generations;
    episodes: episodes averaged per fitness evaluation.
    """

    name: str
    new_modules: tuple[str, ...]
    evolved_connections: tuple[tuple[str, str], ...]
    task: Any
    generations: int = 50
    episodes: int = 1


def check_stages(network: Network, stages: Sequence[Stage]) -> None:
    """Raise ``StageError`` unless every stage can run on ``network`` in order."""
    if not stages:
        raise StageError("a protocol needs at least one stage")
    known = set(network.module_names)
    conns = set(network.connections)
    introduced: dict[str, str] = {}
    evolved: dict[tuple[str, str], str] = {}
    names = set()
    for k, st in enumerate(stages):
        label = f"stage {k} ({st.name!r})"
        if st.name in names:
            raise StageError(f"{label}: duplicate stage name")
        names.add(st.name)
        if not st.new_modules and not st.evolved_connections:
            raise StageError(f"{label}: empty stage (no new modules, no evolved connections)")
        if int(st.generations) < 1:
            raise StageError(f"{label}: generations must be >= 1, got {st.generations}")
        if int(st.episodes) < 1:
            raise StageError(f"{label}: episodes must be >= 1, got {st.episodes}")
        for m in st.new_modules:
            if m not in known:
                raise StageError(f"{label}: unknown module {m!r}; the network has "
                                 f"{sorted(known)}")
            if m in introduced:
                raise StageError(f"{label}: module {m!r} was already introduced by "
                                 f"{introduced[m]}")
            introduced[m] = label
        for c in st.evolved_connections:
            c = tuple(c)
            cname = connection_name(*c)
            for end in c:
                if end not in known:
                    raise StageError(f"{label}: connection {cname} names unknown module "
                                     f"{end!r}")
                if end not in introduced:
                    raise StageError(f"{label}: connection {cname} ends at module {end!r}, "
                                     "which does not exist yet (introduced by no stage "
                                     "up to this one)")
            if c not in conns:
                raise StageError(f"{label}: connection {cname} is not in the network")
            if c in evolved:
                raise StageError(f"{label}: connection {cname} was already evolved by "
                                 f"{evolved[c]}")
            evolved[c] = label


def stage_masks(network: Network, stages: Sequence[Stage]) -> list[np.ndarray]:
    """Per stage, the bool mask (n_params,) of the genes that stage evolves."""
    check_stages(network, stages)
    return [mask_of(network, list(st.new_modules)
                    + [connection_name(*c) for c in st.evolved_connections])
            for st in stages]


def active_modules(network: Network, stages: Sequence[Stage], k: int) -> np.ndarray:
    """Bool (n_modules,): modules introduced by stages 0..k."""
    idx = network.module_index
    active = np.zeros(network.n_modules, dtype=np.bool_)
    for st in stages[: k + 1]:
        for m in st.new_modules:
            active[idx[m]] = True
    return active
