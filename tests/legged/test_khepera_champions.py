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
CHAMPIONS = json.loads((RESULTS / "champions.json").read_text())
ROWS = K.read_rows(RESULTS / "results.csv")
SEEDS = heldout_seeds(K.VALIDATION_ROOT, K.VALIDATION_EPISODES)
TASK = R.KheperaTask("outside", K.WORLD)
ALL = np.ones(11, bool)


def _champion(protocol, run):
    return next(np.array(c["genome"]) for c in CHAMPIONS
                if c["protocol"] == protocol and c["run"] == run)


def _row(protocol, run):
    return next(r for r in ROWS if r["protocol"] == protocol and int(r["run"]) == run)


def test_the_study_holds_thirty_runs_per_protocol():
    for p in K.PROTOCOLS:
        assert sum(r["protocol"] == p for r in ROWS) >= 30
        assert sum(c["protocol"] == p for c in CHAMPIONS) >= 30


@pytest.mark.parametrize("protocol", K.PROTOCOLS)
def test_a_committed_champion_reproduces_its_heldout_numbers_exactly(protocol):
    means, _ = validate("khepera", _champion(protocol, 0), ALL, TASK, SEEDS,
                        R.HELDOUT_VARIATION)
    row = _row(protocol, 0)
    assert means["heldout_fitness"] == float(row["heldout_fitness"])
    assert means["heldout_grasps"] == float(row["heldout_grasps"])


def _grasps(genome):
    return [R.episode(genome, ALL, K.WORLD, s, R.HELDOUT_VARIATION).grasps for s in SEEDS]


def test_no_champion_grasps_faster_than_the_gripper_can_close_and_open():
    cycle = 2 * W.travel_steps(K.WORLD.grip_time, K.WORLD.dt)
    for c in CHAMPIONS:
        assert max(_grasps(np.array(c["genome"]))) <= K.WORLD.steps // cycle


def test_the_committed_verdict_is_the_one_the_study_code_computes_from_results_csv():
    label, text = K.verdict(ROWS)
    summary = (RESULTS / "summary.md").read_text()
    assert f"Verdict: **{label}**." in summary and text in summary
