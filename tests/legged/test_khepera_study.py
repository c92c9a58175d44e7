"""Khepera evolution end to end: same seed same champion; the study's smoke mode."""

import numpy as np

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
    for f in ("summary.md", "results.csv", "curves.png", "manifest.json"):
        assert (tmp_path / f).stat().st_size > 0, f
    text = (tmp_path / "summary.md").read_text()
    assert "Verdict" in text and s["verdict"] in text
    assert len((tmp_path / "results.csv").read_text().splitlines()) == 1 + 2 * 2
