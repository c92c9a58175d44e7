"""The counter-based RNG: known answers, an independent reference, distinct streams.

Every recorded result of the project depends on these exact values, so they are
pinned: the SplitMix64 finaliser against the published reference outputs, the
five-identifier chain against a pure-Python big-integer re-implementation of the
documented formula, and a few golden draws (a change to any constant, shift or
argument of the chain changes them).
"""

import itertools
import math

import numpy as np
import pytest

from swarm.kernels import rng

MASK = 2**64 - 1
GOLDEN, M1, M2 = 0x9E3779B97F4A7C15, 0xBF58476D1CE4E5B9, 0x94D049BB133111EB


def ref_mix(z: int) -> int:
    z = ((z ^ (z >> 30)) * M1) & MASK
    z = ((z ^ (z >> 27)) * M2) & MASK
    return z ^ (z >> 31)


def ref_hash(seed: int, stream: int, robot: int, step: int, draw: int) -> int:
    """The chain of rng.hash64 in exact integers (each id taken mod 2**64, -1 allowed)."""
    z = ref_mix((seed + GOLDEN) & MASK)
    z = ref_mix(z ^ ((stream + GOLDEN) & MASK))
    z = ref_mix(z ^ (((robot + 1) * GOLDEN) & MASK))
    z = ref_mix(z ^ ((step + 1 + M1) & MASK))
    return ref_mix(z ^ (((draw + 1) * M2) & MASK))


def test_the_finaliser_gives_the_published_splitmix64_outputs():
    # SplitMix64 seeded with 0: state k * golden, output mix(state) (Vigna's reference)
    expected = [0xE220A8397B1DCDAF, 0x6E789E6AA1B965F4, 0x06C45D188009454F]
    got = [int(rng._mix(np.uint64((k * GOLDEN) & MASK))) for k in (1, 2, 3)]
    assert got == expected


ARGS = [(0, 0, 0, 0, 0), (1, 1, 0, 0, 0), (7, 101, 3, 288000, 5), (2**40 + 3, 200, -1, -1, -1),
        (123, rng.STREAM_GA, 17, 0, 2), (5, rng.STREAM_START_POSE, 0, -1, 1)]


@pytest.mark.parametrize("args", ARGS)
def test_hash_and_uniform_equal_the_integer_reference(args):
    h = ref_hash(*args)
    assert int(rng.hash64(*args)) == h
    assert rng.uniform(*args) == (h >> 11) / 2.0**53


def test_golden_draws():
    golden = {(0, 0, 0, 0, 0): 0.459209438919295,
              (1, 1, 0, 0, 0): 0.33979945868724537,
              (7, 101, 3, 288000, 5): 0.8998165326918496,
              (2**40 + 3, 200, -1, -1, -1): 0.18132149737217085,
              (123, 6, 17, 0, 2): 0.2226898099309479}
    for args, value in golden.items():
        assert float(rng.uniform(*args)) == value, args
    assert rng.derive_seeds(1, 3) == [904875826985871547, 8465805390496396341,
                                      8453301238548399858]
    assert rng.derive_seeds(2026, 2) == [5531207814668928550, 5090571151401993288]
    assert float(rng.normal(7, 101, 3, 10, 2)) == 1.4529846436190408
    # Box-Muller over draws 4 and 5, by hand
    u1, u2 = rng.uniform(7, 101, 3, 10, 4), rng.uniform(7, 101, 3, 10, 5)
    assert rng.normal(7, 101, 3, 10, 2) == pytest.approx(
        math.sqrt(-2 * math.log(1 - u1)) * math.cos(2 * math.pi * u2), rel=1e-14)


STREAMS = [rng.STREAM_START_POSE, rng.STREAM_PUCK_LAYOUT, rng.STREAM_BECKERS_TURN,
           rng.STREAM_SENSOR_NOISE, rng.STREAM_SEED_DERIVE, rng.STREAM_GA,
           rng.STREAM_CONTROLLER, 101, 102, 103, rng.STREAM_PLUGIN, 201]


def test_the_stream_table_has_distinct_ids():
    assert len(set(STREAMS)) == len(STREAMS)


def test_every_identifier_changes_every_draw():
    base = (11, 101, 2, 40, 3)
    for pos in range(5):
        for delta in (1, 2, 1000):
            other = list(base)
            other[pos] += delta
            assert rng.hash64(*base) != rng.hash64(*other), (pos, delta)


def test_streams_are_distinct_and_uncorrelated():
    n = 4000
    draws = {s: np.array([rng.uniform(3, s, r, t, 0) for r in range(4) for t in range(n // 4)])
             for s in STREAMS}
    for a, b in itertools.combinations(STREAMS, 2):
        assert not np.any(draws[a] == draws[b]), (a, b)
        # |r| of independent uniforms: sd 1/sqrt(n) = 0.016; 5 sd
        assert abs(np.corrcoef(draws[a], draws[b])[0, 1]) < 0.08, (a, b)
    for s, u in draws.items():
        assert 0.0 <= u.min() and u.max() < 1.0
        assert abs(u.mean() - 0.5) < 5 * math.sqrt(1 / 12 / n), s


def test_negative_one_identifiers_are_distinct_from_zero():
    assert rng.hash64(1, 2, -1, 0, 0) != rng.hash64(1, 2, 0, 0, 0)
    assert rng.hash64(1, 2, 0, -1, 0) != rng.hash64(1, 2, 0, 0, 0)
    assert rng.hash64(1, 2, 0, 0, -1) != rng.hash64(1, 2, 0, 0, 0)


def test_uniform_range_fills_its_interval_and_stays_inside_it():
    for lo, hi in ((2.0, 3.0), (-3.0, -1.0), (-0.5, 0.25)):
        draws = [rng.uniform_range(7, 3, robot, 0, 0, lo, hi) for robot in range(4000)]
        assert all(lo <= d < hi for d in draws), (lo, hi)
        # 4,000 draws leave no gap of 1 % of the interval at either end (p < 1e-17)
        assert min(draws) < lo + 0.01 * (hi - lo) and max(draws) > hi - 0.01 * (hi - lo)
