"""Khepera evolution end to end: same seed same champion; the study's smoke mode."""

import numpy as np
import pytest

from legged.evolve import evolve
from legged.ga import GAParams
from legged.khepera import robot as R
from legged.khepera.params import KheperaParams
from studies import khepera_stages


def _tiny(proto):
    return R.stages(proto, (2, 1, 1), 1, KheperaParams(steps=50))


def test_same_seed_gives_the_same_champion_and_another_seed_differs(tmp_path):
    ga = GAParams(pop_size=6)
    a = evolve("khepera", "staged", 3, tmp_path / "a", ga, stages=_tiny("staged"))
    b = evolve("khepera", "staged", 3, tmp_path / "b", ga, stages=_tiny("staged"))
    c = evolve("khepera", "staged", 4, tmp_path / "c", ga, stages=_tiny("staged"))
    assert np.array_equal(a.champion, b.champion) and a.fitness == b.fitness
    assert not np.array_equal(a.champion, c.champion)


def test_study_smoke_mode_writes_summary_results_and_plot(tmp_path):
    s = khepera_stages.main(tmp_path, smoke=True)
    for f in ("summary.md", "results.csv", "curves.png", "manifest.json", "champions.json"):
        assert (tmp_path / f).stat().st_size > 0, f
    text = (tmp_path / "summary.md").read_text()
    assert f"Verdict: **{s['verdict']}**" in text
    rows = khepera_stages.read_rows(tmp_path / "results.csv")
    assert [r["protocol"] for r in rows] == ["staged", "single", "unfrozen"] * 2
    for col in ("heldout_fitness", "heldout_valid", "heldout_long_fitness", "heldout_grasps"):
        assert col in rows[0]
    # re-analysis from the files gives the same verdict
    again = khepera_stages.main(tmp_path, smoke=True, analyse_only=True)
    assert again["verdict"] == s["verdict"]


def _row(protocol, valid, fitness):
    return {"protocol": protocol, "heldout_valid": str(valid), "heldout_fitness": fitness}


def _rows(staged, single, unfrozen=(10, 1.0)):
    """30 rows per protocol: (valid runs, held-out fitness of every run) each."""
    out = []
    for proto, (v, f) in (("staged", staged), ("single", single), ("unfrozen", unfrozen)):
        out += [_row(proto, i < v, f + 0.01 * i) for i in range(30)]
    return out


@pytest.mark.parametrize("staged,single,label", [
    ((30, 5.0), (27, 4.9), "SUPPORTED"),           # the claim's levels and ordering
    ((29, 5.0), (29, 4.0), "SUPPORTED"),
    ((27, 5.0), (27, 4.0), "NOT SUPPORTED"),       # below the claim's level
    ((30, 4.0), (28, 4.02), "NOT SUPPORTED"),      # fitness lower, not significantly
    ((13, 3.0), (28, 3.0), "CONTRADICTED"),        # single significantly more valid
    ((30, 1.0), (30, 5.0), "CONTRADICTED"),        # single significantly fitter
])
def test_the_verdict_follows_the_documented_rule(staged, single, label):
    assert khepera_stages.verdict(_rows(staged, single))[0] == label


def test_fisher_and_mann_whitney_numbers_match_hand_values():
    f = khepera_stages.fisher(30, 30, 27, 30)
    assert f["p"] == pytest.approx(0.2373, abs=1e-4)     # two-sided, 30/30 vs 27/30
    assert f["risk_difference"] == pytest.approx(0.1)
    assert f["odds_ratio"] == pytest.approx((30.5 * 3.5) / (0.5 * 27.5))
    m = khepera_stages.mann_whitney([3.0, 4.0, 5.0], [1.0, 2.0, 4.0])
    # pairs where x > y: 3>1,3>2,4>1,4>2,5>1,5>2,5>4 = 7, tie 4=4 counts 1/2
    assert m["a"] == pytest.approx(7.5 / 9)


def test_the_bootstrap_band_brackets_the_median_and_shrinks_with_more_runs():
    rng = np.random.default_rng(1)
    small = rng.normal(size=(10, 3))
    big = rng.normal(size=(200, 3))
    med, lo, hi = khepera_stages.bootstrap_median_band(small)
    assert np.all(lo <= med) and np.all(med <= hi)
    _, lo2, hi2 = khepera_stages.bootstrap_median_band(big)
    assert np.all(hi2 - lo2 < hi - lo)
