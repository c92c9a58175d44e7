"""The GA: finds a known optimum, respects the mask and bounds, is deterministic."""

import numpy as np
import pytest

from legged import ga
from swarm.kernels import rng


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


# ---- the operators pinned exactly (expected values computed here from the rule) ----

def _state(pop, params, seed=7, mask=None):
    """A GAState holding ``pop`` as the population to tell (any values, for rule tests)."""
    pop = np.array(pop, dtype=np.float64)
    mask = np.ones(pop.shape[1], bool) if mask is None else mask
    s = ga.init(params, seed, np.zeros(pop.shape[1]), mask)
    return s._replace(population=pop)


def _pop(n=10, m=4):
    # distinct values everywhere, so every gene of a child names the parent it came from
    return np.arange(n * m, dtype=np.float64).reshape(n, m) / (n * m) - 0.5


def _tournament_winner(fitness, k, seed, child, gen, draw0):
    """The documented rule: k draws with replacement, best fitness, ties to the lower index."""
    n = len(fitness)
    picks = [min(n - 1, int(rng.uniform(seed, rng.STREAM_GA, child, 2 * gen, draw0 + t) * n))
             for t in range(k)]
    return min(picks, key=lambda c: (-fitness[c], c))


@pytest.mark.parametrize("elitism", [0, 1, 2, 5])
def test_with_every_gene_mutating_exactly_the_elites_equal_a_parent(elitism):
    p = ga.GAParams(pop_size=10, elitism=elitism, p_mutation=1.0, sigma=0.3, p_crossover=0.5)
    pop = _pop()
    fit = np.array([3.0, 9.0, 1.0, 7.0, 5.0, 0.0, 8.0, 2.0, 6.0, 4.0])
    child = ga.tell(_state(pop, p), fit).population
    equal = [i for i in range(10) if any(np.array_equal(child[i], q) for q in pop)]
    assert equal == list(range(elitism))
    order = np.argsort(-fit, kind="stable")
    for e in range(elitism):                       # elites in fitness order: 1, 6, 3, 8, 4
        assert np.array_equal(child[e], pop[order[e]])


def test_elites_with_tied_fitness_keep_index_order():
    p = ga.GAParams(pop_size=6, elitism=3, p_mutation=1.0)
    pop = _pop(6)
    child = ga.tell(_state(pop, p), np.array([1.0, 2.0, 2.0, 0.0, 2.0, 1.0])).population
    assert [next(j for j in range(6) if np.array_equal(child[e], pop[j])) for e in range(3)] \
        == [1, 2, 4]


@pytest.mark.parametrize("k,fit", [(3, [3.0, 9.0, 1.0, 7.0, 5.0, 0.0, 8.0, 2.0, 6.0, 4.0]),
                                   (2, [1.0] * 10), (1, list(range(10)))])
def test_without_crossover_and_mutation_each_child_copies_its_first_tournament_winner(k, fit):
    p = ga.GAParams(pop_size=10, elitism=2, tournament_k=k, p_crossover=0.0, p_mutation=0.0)
    pop = _pop()
    s = _state(pop, p, seed=11)._replace(generation=3)
    child = ga.tell(s, np.array(fit)).population
    for i in range(2, 10):
        a = _tournament_winner(fit, k, 11, i, 3, 0)
        assert np.array_equal(child[i], pop[a]), i


def test_crossover_takes_each_gene_from_the_second_parent_on_a_draw_below_one_half():
    k, n = 3, 4
    p = ga.GAParams(pop_size=10, elitism=0, tournament_k=k, p_crossover=1.0, p_mutation=0.0)
    pop = _pop(10, n)
    fit = [3.0, 9.0, 1.0, 7.0, 5.0, 0.0, 8.0, 2.0, 6.0, 4.0]
    child = ga.tell(_state(pop, p, seed=5), np.array(fit)).population
    from_b = 0
    for i in range(10):
        a = _tournament_winner(fit, k, 5, i, 0, 0)
        b = _tournament_winner(fit, k, 5, i, 0, k)
        for j in range(n):
            u = rng.uniform(5, rng.STREAM_GA, i, 0, 2 * k + 1 + j)
            want = pop[b, j] if u < 0.5 else pop[a, j]
            from_b += u < 0.5 and a != b
            assert child[i, j] == want, (i, j)
    assert from_b > 0                                # the rule was exercised


def test_crossover_probability_decides_per_child():
    k = 3
    p = ga.GAParams(pop_size=40, elitism=0, tournament_k=k, p_crossover=0.5, p_mutation=0.0)
    pop = _pop(40, 6)
    fit = list(np.sin(np.arange(40.0)))
    child = ga.tell(_state(pop, p, seed=2), np.array(fit)).population
    crossed = 0
    for i in range(40):
        a = _tournament_winner(fit, k, 2, i, 0, 0)
        if rng.uniform(2, rng.STREAM_GA, i, 0, 2 * k) >= 0.5:
            assert np.array_equal(child[i], pop[a]), i
        else:
            crossed += 1
    assert 5 < crossed < 35


def test_mutation_adds_sigma_times_the_documented_normal_draw_clipped_to_the_range():
    p = ga.GAParams(pop_size=8, elitism=0, tournament_k=2, p_crossover=0.0, p_mutation=1.0,
                    sigma=2.5)
    pop = _pop(8, 5) * 6.0                          # some genes near the +-4 bounds
    fit = list(range(8))
    child = ga.tell(_state(pop, p, seed=3)._replace(generation=2), np.array(fit)).population
    clipped = 0
    for i in range(8):
        a = _tournament_winner(fit, 2, 3, i, 2, 0)
        for j in range(5):
            raw = pop[a, j] + 2.5 * rng.normal(3, rng.STREAM_GA, i, 5, j)
            clipped += not -4.0 <= raw <= 4.0
            assert child[i, j] == min(4.0, max(-4.0, raw))
    assert clipped > 0


def test_mutation_probability_is_per_gene():
    p = ga.GAParams(pop_size=50, elitism=0, p_crossover=0.0, p_mutation=0.2)
    pop = _pop(50, 20)
    child = ga.tell(_state(pop, p), np.zeros(50)).population
    changed = np.mean([not any(child[i, j] == pop[r, j] for r in range(50))
                       for i in range(50) for j in range(20)])
    assert 0.15 < changed < 0.25


def test_seeded_population_keeps_the_base_first_and_moves_only_the_new_genes():
    base = np.array([0.5, -1.0, 3.95, 0.0, 2.0, 0.0])
    mask = np.array([True, True, True, True, False, True])        # evolved
    new = np.array([False, False, True, True, False, True])       # new in this stage
    p = ga.GAParams(pop_size=400, seed_sigma=0.1)
    s = ga.init(p, 9, base, mask, seed_mask=new)
    assert np.array_equal(s.population[0], base)
    assert np.all(s.population[:, ~new] == base[~new])           # inherited genes identical
    for i in (1, 2, 399):
        for j in np.flatnonzero(new):
            want = min(4.0, base[j] + 0.1 * rng.normal(9, rng.STREAM_GA, i, -1, j))
            assert s.population[i, j] == want
    moved = s.population[1:, 3]
    assert abs(np.std(moved) - 0.1) < 0.01 and abs(np.mean(moved)) < 0.015
    assert s.population[:, 2].max() == 4.0                       # clipped to the range


def test_seed_mask_must_be_part_of_the_evolved_genes():
    p = ga.GAParams(pop_size=4)
    with pytest.raises(ValueError, match="subset of mask"):
        ga.init(p, 0, np.zeros(3), np.array([True, False, True]),
                seed_mask=np.array([False, True, False]))
