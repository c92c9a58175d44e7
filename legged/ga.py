"""A real-valued generational GA as ask/tell over explicit state (evosax style).

Fitness is always **higher is better** (said once, here). ``tell`` keeps the
raw fitness in the state; there is no shaping step.

    state = ga.init(params, seed, base, mask)     # base: frozen genes, mask: evolved genes
    state = ga.init(params, seed, base, mask, seed_mask=new)   # seeded around ``base``
    genomes, state = ga.ask(state)                # (pop_size, n_genes)
    state = ga.tell(state, fitness)               # fitness (pop_size,), higher is better

Operators (docs/legged.md §2 [default]): genes in [gene_lo, gene_hi], initial
evolved genes U(init_lo, init_hi) — or, for a stage that inherits a champion
(``seed_mask`` given), genome 0 is ``base`` unchanged and every other genome is
``base`` with the ``seed_mask`` genes moved by N(0, seed_sigma^2), clipped to
the gene range, and its other genes equal to ``base``; the ``elitism`` best
are copied unchanged; every other child takes two parents by tournaments of
size ``tournament_k`` (with replacement, ties to the lower index), is a
uniform crossover of them with probability ``p_crossover`` (else a copy of
the first parent), then every evolved gene mutates with probability
``p_mutation`` by N(0, sigma^2), clipped to the gene range. Genes outside
``mask`` are ``base`` in every genome, bit for bit — that is the freezing of
earlier stages.

Randomness: ``swarm.kernels.rng`` stream ``STREAM_GA``; a draw is a function of
(seed, child index, generation, draw id), so the state is (arrays, seed,
generation) and a resumed run repeats an uninterrupted one exactly.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

from swarm.kernels import rng


class GAParams(NamedTuple):
    """GA settings ([default] unless noted; docs/legged.md §2)."""

    pop_size: int = 100          # genomes per generation [default]
    gene_lo: float = -4.0        # lower gene bound [default]
    gene_hi: float = 4.0         # upper gene bound [default]
    init_lo: float = -1.0        # initial genes U(init_lo, init_hi) [default]
    init_hi: float = 1.0         # [default]
    tournament_k: int = 3        # tournament size [default]
    elitism: int = 2             # best genomes copied unchanged [default]
    p_crossover: float = 0.7     # probability a child is a crossover [default]
    p_mutation: float = 0.05     # per evolved gene [default]
    sigma: float = 0.2           # mutation s.d., gene units [default]
    seed_sigma: float = 0.1      # s.d. of the new genes around an inherited champion [default]


def check_params(p: GAParams) -> GAParams:
    """Return ``p`` or raise ``ValueError`` naming the bad field and its valid range."""
    if int(p.pop_size) < 2:
        raise ValueError(f"pop_size must be >= 2, got {p.pop_size}")
    if not p.gene_lo < p.gene_hi:
        raise ValueError(f"gene_lo must be < gene_hi, got {p.gene_lo}, {p.gene_hi}")
    if not (p.gene_lo <= p.init_lo < p.init_hi <= p.gene_hi):
        raise ValueError(f"init range must satisfy gene_lo <= init_lo < init_hi <= gene_hi, "
                         f"got [{p.init_lo}, {p.init_hi}]")
    if not 1 <= int(p.tournament_k) <= int(p.pop_size):
        raise ValueError(f"tournament_k must be in [1, pop_size], got {p.tournament_k}")
    if not 0 <= int(p.elitism) < int(p.pop_size):
        raise ValueError(f"elitism must be in [0, pop_size), got {p.elitism}")
    for name in ("p_crossover", "p_mutation"):
        v = getattr(p, name)
        if not 0.0 <= v <= 1.0:
            raise ValueError(f"{name} must be in [0, 1], got {v}")
    for name in ("sigma", "seed_sigma"):
        if not getattr(p, name) >= 0.0:
            raise ValueError(f"{name} must be >= 0, got {getattr(p, name)}")
    return p


class GAState(NamedTuple):
    """Everything the GA needs to continue; plain arrays and integers only."""

    population: np.ndarray       # (pop, n) genomes to evaluate at ``generation``
    generation: int              # generations told so far
    seed: int                    # GA seed (>= 0)
    base: np.ndarray             # (n,) frozen genes
    mask: np.ndarray             # (n,) bool, evolved genes
    best_genome: np.ndarray      # (n,) best genome told so far
    best_fitness: float          # its fitness (-inf before the first tell)
    last_fitness: np.ndarray     # (pop,) fitness of the last told population (NaN before)
    params: GAParams


def init(params: GAParams, seed: int, base: np.ndarray, mask: np.ndarray,
         seed_mask: np.ndarray | None = None) -> GAState:
    """Initial state: evolved genes U(init_lo, init_hi), the others = ``base``.

    With ``seed_mask`` (bool, a subset of ``mask``: the genes new in this
    stage) the population is seeded around ``base`` instead: genome 0 is
    ``base`` bit for bit, genome i > 0 is ``base`` + N(0, seed_sigma^2) on the
    ``seed_mask`` genes (clipped to the gene range), ``base`` elsewhere.
    """
    check_params(params)
    base = np.ascontiguousarray(base, dtype=np.float64)
    mask = np.ascontiguousarray(mask, dtype=np.bool_)
    if base.ndim != 1 or mask.shape != base.shape:
        raise ValueError(f"base and mask must be 1-D of equal length, got {base.shape}, "
                         f"{mask.shape}")
    if not mask.any():
        raise ValueError("mask selects no gene to evolve")
    if seed < 0:
        raise ValueError(f"seed must be >= 0, got {seed}")
    pop = np.empty((int(params.pop_size), base.size))
    if seed_mask is None:
        _init_population(base, mask, int(seed), params.init_lo, params.init_hi, pop)
    else:
        seed_mask = np.ascontiguousarray(seed_mask, dtype=np.bool_)
        if seed_mask.shape != base.shape or np.any(seed_mask & ~mask):
            raise ValueError("seed_mask must be a bool vector like base and a subset of mask")
        if np.any((base < params.gene_lo) | (base > params.gene_hi)):
            raise ValueError(f"base has genes outside [gene_lo, gene_hi] = "
                             f"[{params.gene_lo}, {params.gene_hi}]")
        _seed_population(base, seed_mask, int(seed), params.seed_sigma, params.gene_lo,
                         params.gene_hi, pop)
    return GAState(pop, 0, int(seed), base, mask, base.copy(), -np.inf,
                   np.full(int(params.pop_size), np.nan), params)


def ask(state: GAState) -> tuple[np.ndarray, GAState]:
    """The genomes to evaluate now (a copy) and the unchanged state."""
    return state.population.copy(), state


def tell(state: GAState, fitness: np.ndarray) -> GAState:
    """Record ``fitness`` (higher is better) of the asked genomes and breed the next ones."""
    fitness = np.ascontiguousarray(fitness, dtype=np.float64)
    p = state.params
    if fitness.shape != (int(p.pop_size),):
        raise ValueError(f"fitness must have shape ({p.pop_size},), got {fitness.shape}")
    if not np.all(np.isfinite(fitness)):
        raise ValueError("fitness must be finite for every genome")
    i_best = int(np.argmax(fitness))          # first maximum: ties to the lower index
    best_genome, best_fitness = state.best_genome, state.best_fitness
    if fitness[i_best] > best_fitness:
        best_genome, best_fitness = state.population[i_best].copy(), float(fitness[i_best])
    children = np.empty_like(state.population)
    _reproduce(state.population, fitness, state.mask, state.base, state.seed,
               state.generation, int(p.tournament_k), int(p.elitism), p.p_crossover,
               p.p_mutation, p.sigma, p.gene_lo, p.gene_hi, children)
    return state._replace(population=children, generation=state.generation + 1,
                          best_genome=best_genome, best_fitness=best_fitness,
                          last_fitness=fitness.copy())


# ---- kernels ----------------------------------------------------------------
# draw ids inside one (child, generation): tournaments use 0 .. 2k-1, the
# crossover decision 2k, per-gene crossover 2k+1+j, per-gene mutation
# 2k+1+n+j (uniform, step = 2 g); the Gaussian of gene j is draw j at step 2 g + 1.

@njit(cache=True)
def _init_population(base, mask, seed, lo, hi, pop):
    for i in range(pop.shape[0]):
        for j in range(base.size):
            if mask[j]:
                pop[i, j] = rng.uniform_range(seed, rng.STREAM_GA, i, -1, j, lo, hi)
            else:
                pop[i, j] = base[j]


@njit(cache=True)
def _seed_population(base, seed_mask, seed, sigma, lo, hi, pop):
    pop[0, :] = base
    for i in range(1, pop.shape[0]):
        for j in range(base.size):
            g = base[j]
            if seed_mask[j]:
                g += sigma * rng.normal(seed, rng.STREAM_GA, i, -1, j)
                if g < lo:
                    g = lo
                elif g > hi:
                    g = hi
            pop[i, j] = g


@njit(cache=True)
def _tournament(fitness, k, seed, child, step, draw0):
    n = fitness.size
    best = -1
    for t in range(k):
        c = int(rng.uniform(seed, rng.STREAM_GA, child, step, draw0 + t) * n)
        if c >= n:
            c = n - 1
        if best < 0 or fitness[c] > fitness[best] or (fitness[c] == fitness[best] and c < best):
            best = c
    return best


@njit(cache=True)
def _reproduce(pop, fitness, mask, base, seed, gen, k, elitism, p_c, p_m, sigma,
               lo, hi, out):
    n_pop, n = pop.shape
    order = np.argsort(-fitness, kind="mergesort")   # stable: ties keep index order
    for e in range(elitism):
        out[e, :] = pop[order[e]]
    step_u = 2 * gen
    step_n = 2 * gen + 1
    for i in range(elitism, n_pop):
        a = _tournament(fitness, k, seed, i, step_u, 0)
        b = _tournament(fitness, k, seed, i, step_u, k)
        cross = rng.uniform(seed, rng.STREAM_GA, i, step_u, 2 * k) < p_c
        for j in range(n):
            if not mask[j]:
                out[i, j] = base[j]
                continue
            g = pop[a, j]
            if cross and rng.uniform(seed, rng.STREAM_GA, i, step_u, 2 * k + 1 + j) < 0.5:
                g = pop[b, j]
            if rng.uniform(seed, rng.STREAM_GA, i, step_u, 2 * k + 1 + n + j) < p_m:
                g += sigma * rng.normal(seed, rng.STREAM_GA, i, step_n, j)
                if g < lo:
                    g = lo
                elif g > hi:
                    g = hi
            out[i, j] = g
