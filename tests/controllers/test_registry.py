"""Registry matrix, parameter validation, unknown names."""

import pytest

import swarm
from controllers import _amygdala
from swarm import registry
from swarm.controller import check_controller
from swarm.registry import UnknownControllerError

BUILTINS = ("random_walk", "concentration", "immune", "immune_amygdala",
            "immune_amygdala_advisor")


def test_builtins_are_listed_first():
    assert tuple(registry.names()[:5]) == BUILTINS


@pytest.mark.parametrize("name", BUILTINS)
def test_every_builtin_passes_the_conformance_check_and_a_short_run(name):
    ctrl = registry.get(name)
    check_controller(ctrl)
    scen = swarm.apply_overrides(swarm.canonical_scenario(), ["time.limit_s=120"])
    res = swarm.run(scen, name, seed=3)
    assert res.n_steps == 1200
    assert res.events["pickups"] >= res.events["drops"] >= 0


def test_unknown_name_lists_the_available_ones_and_the_closest():
    with pytest.raises(UnknownControllerError) as err:
        registry.get("imune_amygdala")
    msg = str(err.value)
    assert "did you mean 'immune_amygdala'?" in msg
    for name in BUILTINS:
        assert name in msg


@pytest.mark.parametrize("name, field, value", [
    ("concentration", "steer_period_s", 0.0),
    ("immune", "decay", -1.0),
    ("immune", "n_substeps", 2.5),
    ("immune_amygdala", "gamma_mid", 0.1),
    ("immune_amygdala_advisor", "large_cluster", 0.0),
    ("immune_amygdala_advisor", "pick_high", 1.5),
])
def test_bad_parameters_name_the_field(name, field, value):
    with pytest.raises(ValueError, match=field):
        registry.get(name).make_params(**{field: value})


def test_misspelt_parameter_suggests_the_field():
    with pytest.raises(ValueError, match="did you mean 'gamma_rise'"):
        registry.get("immune_amygdala").make_params(gama_rise=0.1)


def test_emotional_params_extend_the_immune_layout():
    from controllers import immune, immune_amygdala, immune_amygdala_advisor
    n = len(immune.Params._fields)
    assert immune_amygdala.Params._fields[:n] == immune.Params._fields
    adv = immune_amygdala_advisor.Params()
    assert adv.decay == immune.Params().decay and adv.gamma_high == 0.8
    with pytest.raises(ValueError, match="defined twice"):
        _amygdala.extend_params("X", immune.Params, immune.Params)
