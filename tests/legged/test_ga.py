"""The GA: finds a known optimum, respects the mask and bounds, is deterministic."""

import numpy as np
import pytest

from legged import ga


def _run(seed, n_gen, target, mask=None, params=None):
    params = ga.GAParams() if params is None else params
    n = target.size
    mask = np.ones(n, bool) if mask is None else mask
    s = ga.init(params, seed, np.full(n, 0.25), mask)
    for _ in range(n_gen):
        x, s = ga.ask(s)
        s = ga.tell(s, -np.sum((x - target) ** 2, axis=1))
    return s


def test_ga_finds_the_minimum_of_a_shifted_sphere():
    target = np.array([1.5, -2.0, 0.5, 3.0, -1.0])   # outside the init box for some genes
    s = _run(11, 150, target)
    assert np.max(np.abs(s.best_genome - target)) < 0.05


def test_genes_outside_the_mask_never_change_and_genes_stay_in_bounds():
    target = np.full(6, 10.0)                         # pushes genes against the bound
    mask = np.array([True, False, True, False, True, True])
    s = _run(2, 40, target, mask, ga.GAParams(p_mutation=0.5, sigma=2.0))
    assert np.all(s.population[:, ~mask] == 0.25)
    assert np.all(s.population <= 4.0) and np.all(s.population >= -4.0)
    assert np.max(s.population[:, mask]) == 4.0


def test_same_seed_same_population_and_other_seed_differs():
    t = np.zeros(4)
    a, b, c = _run(3, 5, t), _run(3, 5, t), _run(4, 5, t)
    assert np.array_equal(a.population, b.population)
    assert not np.array_equal(a.population, c.population)


def test_elites_are_copied_unchanged():
    s = ga.init(ga.GAParams(pop_size=10, elitism=2), 0, np.zeros(3), np.ones(3, bool))
    x, s = ga.ask(s)
    f = -np.arange(10.0)
    f[7] = 5.0
    s2 = ga.tell(s, f)
    assert np.array_equal(s2.population[0], x[7])
    assert np.array_equal(s2.population[1], x[0])


@pytest.mark.parametrize("field,value", [("pop_size", 1), ("tournament_k", 0),
                                         ("elitism", 100), ("p_crossover", 1.5),
                                         ("sigma", -1.0), ("init_lo", -5.0)])
def test_bad_settings_name_the_field(field, value):
    with pytest.raises(ValueError, match=field.split("_")[0]):
        ga.check_params(ga.GAParams()._replace(**{field: value}))


def test_non_finite_fitness_is_refused():
    s = ga.init(ga.GAParams(pop_size=4), 0, np.zeros(2), np.ones(2, bool))
    with pytest.raises(ValueError, match="finite"):
        ga.tell(s, np.array([0.0, np.nan, 1.0, 2.0]))
