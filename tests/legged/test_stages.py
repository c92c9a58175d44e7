"""Stages: validation errors and freezing of earlier parameters."""

import numpy as np
import pytest

from legged import toy
from legged.evolve import evolve
from legged.ihu import Connection, Module, build_network
from legged.stages import (
    Stage,
    StageError,
    active_modules,
    check_stages,
    inherit_base,
    own_masks,
    stage_masks,
    unfrozen,
)


def _net():
    return build_network([Module("a", "sensor"), Module("b", "actuator"),
                          Module("c", "sensor")],
                         [Connection("a", "b"), Connection("c", "b")])


def test_masks_select_exactly_the_new_modules_and_connections():
    net = _net()
    st = [Stage("1", ("a", "b"), (("a", "b"),), None), Stage("2", ("c",), (("c", "b"),), None)]
    m1, m2 = stage_masks(net, st)
    assert list(np.flatnonzero(m1)) == [0, 1, 2, 3, 4, 5, 9]
    assert list(np.flatnonzero(m2)) == [6, 7, 8, 10]
    assert list(active_modules(net, st, 0)) == [True, True, False]


@pytest.mark.parametrize("stages,msg", [
    ([Stage("1", ("a", "zz"), (), None)], "unknown module 'zz'"),
    ([Stage("1", ("a", "b"), (("c", "b"),), None)], "does not exist yet"),
    ([Stage("1", ("a",), (), None), Stage("2", (), (), None)], "empty stage"),
    ([Stage("1", ("a", "b"), (("b", "a"),), None)], "not in the network"),
    ([Stage("1", ("a",), (), None), Stage("2", ("a",), (), None)], "already introduced"),
    ([], "at least one stage"),
])
def test_bad_stage_lists_are_refused_naming_the_problem(stages, msg):
    with pytest.raises(StageError, match=msg):
        check_stages(_net(), stages)


def test_bad_stage_is_refused_before_anything_is_written(tmp_path):
    bad = [Stage("x", ("nope",), (), toy.ToyTask(toy.target()), 2)]
    with pytest.raises(StageError):
        evolve("toy", "staged", 1, tmp_path / "out", stages=bad)
    assert not (tmp_path / "out").exists()


def test_parameters_of_frozen_modules_are_bit_identical_after_a_later_stage(tmp_path):
    net = toy.build_network()
    st = toy.stages("staged", generations=6)
    res = evolve("toy", "staged", 5, tmp_path, stages=st)
    first, second = res.stage_champions[0][0], res.stage_champions[1][0]
    m2 = stage_masks(net, st)[1]
    assert np.array_equal(first[~m2].view(np.uint64), second[~m2].view(np.uint64))
    assert not np.array_equal(first[m2], second[m2])


def _two_stages(**kw):
    return [Stage("1", ("a", "b"), (("a", "b"),), None),
            Stage("2", ("c",), (("c", "b"),), None, **kw)]


def test_an_unfrozen_stage_also_evolves_every_earlier_gene():
    net = _net()
    own = own_masks(net, _two_stages())
    frozen = stage_masks(net, _two_stages())
    free = stage_masks(net, unfrozen(_two_stages()))
    assert [list(np.flatnonzero(m)) for m in own] == [[0, 1, 2, 3, 4, 5, 9], [6, 7, 8, 10]]
    assert np.array_equal(frozen[1], own[1])
    assert list(np.flatnonzero(free[1])) == list(range(11))
    assert np.array_equal(free[0], own[0])
    assert [s.freeze for s in unfrozen(_two_stages())] == [True, False]


def test_default_inheritance_copies_the_champion_with_the_new_genes_at_zero():
    net = _net()
    st = _two_stages()
    champ = np.arange(1.0, 12.0)
    base = inherit_base(net, st[1], champ, own_masks(net, st)[1])
    assert list(base) == [1, 2, 3, 4, 5, 6, 0, 0, 0, 10, 0]


def _copy_a_to_c(network, champion, own_mask):
    base = np.where(own_mask, 0.0, champion)
    base[network.slices["c"]] = champion[network.slices["a"]]
    return base


def _breaks_inherited(network, champion, own_mask):
    return np.where(own_mask, 0.0, champion + 1.0)


def test_an_inherit_hook_maps_the_champion_and_may_only_set_the_stage_own_genes():
    net = _net()
    st = _two_stages(inherit=_copy_a_to_c)
    champ = np.arange(1.0, 12.0)
    base = inherit_base(net, st[1], champ, own_masks(net, st)[1])
    assert list(base) == [1, 2, 3, 4, 5, 6, 1, 2, 3, 10, 0]
    bad = _two_stages(inherit=_breaks_inherited)
    with pytest.raises(StageError, match="changed inherited genes"):
        inherit_base(net, bad[1], champ, own_masks(net, bad)[1])
