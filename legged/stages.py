"""Stages as data: which modules are new, which connections evolve, on which task.

A stage (Téllez & Angulo 2008) introduces modules and evolves the
parameters of those modules and of the connections it lists (its *own*
genes, ``own_masks``); everything evolved in an earlier stage is frozen
(``freeze=True``, the method) or left free to evolve again (``freeze=False``,
the "shaping without freezing" ablation, see ``unfrozen``). The evolved genes
of a stage are one boolean mask over the genome (``stage_masks``); genes
outside it are copied from the stage's base genome into every child.

Inheritance: stage k > 0 starts from ``inherit_base``: the previous stage's
champion mapped by the stage's ``inherit`` hook (default ``copy_champion``:
the champion unchanged with the stage's own genes at 0, so the inherited
behaviour is reproduced exactly while the new modules output tanh(0) = 0 and
the new connections carry nothing). The GA then seeds its first population
around that base (``legged.ga.init`` with ``seed_mask`` = the own genes).
A hook is any module-level function ``(network, champion, own_mask) -> base``
(picklable, pure) that may set only the stage's own genes, e.g. the
quadruped's "every joint starts from the module evolved for joint 1".
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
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
    episodes: episodes averaged per fitness evaluation; freeze: genes of
    earlier stages stay frozen (False: they evolve again in this stage);
    inherit: ``(network, champion, own_mask) -> base`` hook mapping the
    previous champion to this stage's base genome (None: ``copy_champion``).
    """

    name: str
    new_modules: tuple[str, ...]
    evolved_connections: tuple[tuple[str, str], ...]
    task: Any
    generations: int = 50
    episodes: int = 1
    freeze: bool = True
    inherit: Callable[[Network, np.ndarray, np.ndarray], np.ndarray] | None = None


def copy_champion(network: Network, champion: np.ndarray, own_mask: np.ndarray) -> np.ndarray:
    """The default inheritance: the champion unchanged, the stage's own genes at 0."""
    return np.where(own_mask, 0.0, np.asarray(champion, dtype=np.float64))


def inherit_name(stage: Stage) -> str:
    """Qualified name of a stage's inheritance hook (recorded in checkpoints)."""
    fn = stage.inherit or copy_champion
    return f"{fn.__module__}.{fn.__qualname__}"


def unfrozen(stages: Sequence[Stage]) -> tuple[Stage, ...]:
    """The same stages with earlier genes left free to evolve (``freeze=False`` after stage 0).

    The ablation that tells shaping (the stage sequence of tasks) from
    freezing: stage k evolves its own genes and every gene of stages 0..k-1.
    """
    return tuple(st if k == 0 else st._replace(freeze=False) for k, st in enumerate(stages))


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


def own_masks(network: Network, stages: Sequence[Stage]) -> list[np.ndarray]:
    """Per stage, the bool mask (n_params,) of its own genes (new modules and connections)."""
    check_stages(network, stages)
    return [mask_of(network, list(st.new_modules)
                    + [connection_name(*c) for c in st.evolved_connections])
            for st in stages]


def stage_masks(network: Network, stages: Sequence[Stage]) -> list[np.ndarray]:
    """Per stage, the bool mask (n_params,) of the genes that stage evolves.

    Its own genes, plus every gene of the earlier stages when ``freeze`` is False.
    """
    own = own_masks(network, stages)
    out, earlier = [], np.zeros(network.n_params, dtype=np.bool_)
    for st, m in zip(stages, own, strict=True):
        out.append(m.copy() if st.freeze else m | earlier)
        earlier = earlier | m
    return out


def inherit_base(network: Network, stage: Stage, champion: np.ndarray,
                 own_mask: np.ndarray) -> np.ndarray:
    """Base genome of ``stage`` from the previous stage's ``champion`` (through its hook)."""
    hook = stage.inherit or copy_champion
    base = np.ascontiguousarray(hook(network, np.array(champion, dtype=np.float64),
                                     own_mask.copy()), dtype=np.float64)
    if base.shape != (network.n_params,) or not np.all(np.isfinite(base)):
        raise StageError(f"stage {stage.name!r}: inherit hook {inherit_name(stage)} must "
                         f"return {network.n_params} finite genes, got shape {base.shape}")
    if not np.array_equal(base[~own_mask], np.asarray(champion)[~own_mask]):
        raise StageError(f"stage {stage.name!r}: inherit hook {inherit_name(stage)} changed "
                         "inherited genes; a hook may only set the stage's own genes")
    return base


def active_modules(network: Network, stages: Sequence[Stage], k: int) -> np.ndarray:
    """Bool (n_modules,): modules introduced by stages 0..k."""
    idx = network.module_index
    active = np.zeros(network.n_modules, dtype=np.bool_)
    for st in stages[: k + 1]:
        for m in st.new_modules:
            active[idx[m]] = True
    return active
