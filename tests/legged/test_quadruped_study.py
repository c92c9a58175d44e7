"""The quadruped study's statistics and verdict rule on hand-made numbers."""

from __future__ import annotations

import numpy as np
import pytest

from studies import quadruped_stages as qs


def test_wilson_intervals_match_published_values():
    lo, hi = qs.wilson(0, 10)
    assert lo == 0.0 and hi == pytest.approx(0.2775, abs=1e-4)
    lo, hi = qs.wilson(9, 10)
    assert lo == pytest.approx(0.5958, abs=1e-4) and hi == pytest.approx(0.9821, abs=1e-4)


def test_holm_adjusts_step_down_and_keeps_the_order():
    assert qs.holm([0.01, 0.04, 0.03]) == pytest.approx([0.03, 0.06, 0.06])
    assert qs.holm([0.5, 0.9]) == [1.0, 1.0]


def _rows(k: int, n: int, k_fit: int, gens: int) -> list[dict]:
    return [{"design": "staged", "walks": i < k, "fitness_rule_walks_by_gen37": i < k_fit,
             "walk_stage_generations": gens} for i in range(n)]


@pytest.mark.parametrize("k, k_fit, gens, word", [
    (27, 27, 37, "SUPPORTED"),          # 90 %: the interval holds 87 %
    (20, 20, 37, "CONTRADICTED"),       # 67 %, CI 49-81 %: below, and so is the fitness
    (20, 28, 37, "NOT SUPPORTED"),      # the fitness says walking, the gait does not
    (20, 20, 20, "NOT SUPPORTED"),      # too few walk, but after fewer generations
    (27, 27, 20, "SUPPORTED"),          # walking already after 20 generations
    (27, 27, 80, "NOT SUPPORTED"),      # walkers after 80 generations say nothing about 37
])
def test_the_verdict_rule(k, k_fit, gens, word):
    text, nums = qs.verdict(_rows(k, 30, k_fit, gens))
    assert text.startswith(word + ":"), text
    assert nums["walks"] == k and nums["n"] == 30


def test_the_bootstrap_band_brackets_the_median_and_narrows_with_agreement():
    rng = np.random.default_rng(1)
    spread = rng.normal(size=(30, 5))
    med, lo, hi = qs.band(spread)
    assert np.all(lo <= med) and np.all(med <= hi)
    same = np.ones((30, 5))
    med, lo, hi = qs.band(same)
    assert np.all(lo == 1.0) and np.all(hi == 1.0)
