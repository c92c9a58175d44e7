"""The committed Khepera study: its champions reproduce their held-out numbers and do not
chatter beyond what the gripper's travel time and the documented bound allow."""

import json
from pathlib import Path

import numpy as np
import pytest

from legged.khepera import robot as R
from legged.khepera import world as W
from legged.validate import heldout_seeds, validate
from studies import khepera_stages as K

RESULTS = Path(__file__).resolve().parents[2] / "docs" / "results" / "khepera"
# the reported study and its re-run with re-grasps priced as a grasp
STUDIES = (RESULTS, RESULTS / "regrasp_cost_1")
CHAMPIONS = json.loads((RESULTS / "champions.json").read_text())
SEEDS = heldout_seeds(K.VALIDATION_ROOT, K.VALIDATION_EPISODES)
ALL = np.ones(11, bool)


def _study(folder):
    manifest = json.loads((folder / "manifest.json").read_text())
    cost = manifest.get("regrasp_cost", R.REGRASP_COST)
    return (json.loads((folder / "champions.json").read_text()),
            K.read_rows(folder / "results.csv"),
            R.KheperaTask("outside", K.WORLD, regrasp_cost=cost))


@pytest.mark.parametrize("folder", STUDIES, ids=lambda f: f.name)
def test_the_study_holds_thirty_runs_per_protocol(folder):
    champions, rows, _ = _study(folder)
    for p in K.PROTOCOLS:
        assert sum(r["protocol"] == p for r in rows) >= 30
        assert sum(c["protocol"] == p for c in champions) >= 30


@pytest.mark.parametrize("folder", STUDIES, ids=lambda f: f.name)
@pytest.mark.parametrize("protocol", K.PROTOCOLS)
def test_a_committed_champion_reproduces_its_heldout_numbers_exactly(folder, protocol):
    champions, rows, task = _study(folder)
    genome = next(np.array(c["genome"]) for c in champions
                  if c["protocol"] == protocol and c["run"] == 0)
    row = next(r for r in rows if r["protocol"] == protocol and int(r["run"]) == 0)
    means, _ = validate("khepera", genome, ALL, task, SEEDS, R.HELDOUT_VARIATION)
    assert means["heldout_fitness"] == float(row["heldout_fitness"])
    assert means["heldout_grasps"] == float(row["heldout_grasps"])


def _grasps(genome):
    return [R.episode(genome, ALL, K.WORLD, s, R.HELDOUT_VARIATION).grasps for s in SEEDS]


def test_no_champion_grasps_faster_than_the_gripper_can_close_and_open():
    cycle = 2 * W.travel_steps(K.WORLD.grip_time, K.WORLD.dt)
    for c in CHAMPIONS:
        assert max(_grasps(np.array(c["genome"]))) <= K.WORLD.steps // cycle


@pytest.mark.parametrize("folder", STUDIES, ids=lambda f: f.name)
def test_the_committed_verdict_is_the_one_the_study_code_computes_from_results_csv(folder):
    _, rows, _ = _study(folder)
    label, text = K.verdict(rows)
    summary = (folder / "summary.md").read_text()
    assert f"Verdict: **{label}**." in summary and text in summary
