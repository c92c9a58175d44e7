"""Quadruped through the generic machinery: resume, CLI evolve/replay, saved champions, study."""

from __future__ import annotations

import csv
import filecmp
import json
import time

import numpy as np
import pytest

from legged import cli, robots
from legged.evolve import episode_seed, evolve
from legged.ga import GAParams
from legged.quadruped import robot
from swarm.kernels.rng import derive_seeds

GA = GAParams(pop_size=4)


def test_the_quadruped_passes_the_robot_registry_check():
    assert robots.get("quadruped") is robot


@pytest.mark.parametrize("protocol", ["staged_smoke", "unfrozen_smoke", "single_smoke"])
def test_an_interrupted_and_resumed_quadruped_run_equals_an_uninterrupted_one(tmp_path,
                                                                              protocol):
    stages = tuple(s._replace(generations=2) for s in robot.stages(protocol))
    a = evolve("quadruped", protocol, 5, tmp_path / "a", GA, stages=stages)
    total = 2 * len(stages)
    # stops at a stage boundary (after 2), inside a stage (after 3) and at the next boundary
    stops = (2, 1, 1) if len(stages) > 1 else (1,)
    for stop in stops:
        evolve("quadruped", protocol, 5, tmp_path / "b", GA, resume=True,
               max_generations=stop, stages=stages)
    b = evolve("quadruped", protocol, 5, tmp_path / "b", GA, resume=True, stages=stages)
    assert b.finished and b.log.shape[0] == total and np.array_equal(a.champion, b.champion)
    for f in ("log.csv", "champion.json", "checkpoint.npz"):
        assert filecmp.cmp(tmp_path / "a" / f, tmp_path / "b" / f, shallow=False), f


def test_a_saved_champion_reloads_and_replays_its_recorded_fitness(tmp_path, capsys):
    out = tmp_path / "runs"
    assert cli.main(["evolve", "quadruped", "--protocol", "single_smoke", "--out", str(out),
                     "--ga", "pop_size=4", "--quiet", "--seed", "3"]) == 0
    champ = out / "run_000" / "champion.json"
    stored = json.loads(champ.read_text())
    # episodes vary with their seed: replay with the seed of the generation that recorded it
    log = np.loadtxt(out / "run_000" / "log.csv", delimiter=",", skiprows=1, ndmin=2)
    g = int(log[np.flatnonzero(log[:, 3] == stored["fitness"])[0], 1])
    run_seed = json.loads((out / "runs.json").read_text())["seeds"][0]
    seed = episode_seed(derive_seeds(run_seed, 1)[0], g, 0)
    capsys.readouterr()
    assert cli.main(["replay", str(champ), "--out", str(tmp_path / "rep"),
                     "--seed", str(seed)]) == 0
    printed = capsys.readouterr().out
    fitness = float(printed.split("fitness ")[1].split()[0])
    assert fitness == round(stored["fitness"], 6)
    assert (tmp_path / "rep.png").stat().st_size > 0
    assert (tmp_path / "rep.gif").stat().st_size > 0
    # and directly through the API, bit for bit
    net = robot.build_network()
    active = np.array([m in stored["active_modules"] for m in net.module_names])
    task = robot.stages("single_smoke")[0].task
    assert robot.evaluate(np.array(stored["genome"]), active, task, seed) == stored["fitness"]


def test_the_study_smoke_mode_runs_writes_its_files_and_resumes_without_rerunning(tmp_path):
    from studies import quadruped_stages

    t0 = time.process_time()         # CPU time: the shared machine's load does not count
    s = quadruped_stages.main(tmp_path, smoke=True)
    assert time.process_time() - t0 < 60
    assert s["replay"]["reproduces_training_replay"]
    for f in ("results.csv", "timeseries.csv", "tests.csv", "summary.md", "manifest.json",
              "fitness_curves.png", "best_walker.png", "best_walker.gif"):
        assert (tmp_path / f).stat().st_size > 0, f
    assert "Verdict" in (tmp_path / "summary.md").read_text()
    rows = list(csv.DictReader(open(tmp_path / "results.csv")))
    assert len(rows) == 3 * 2                          # 3 protocols x 2 populations
    assert {r["design"] for r in rows} == {"staged", "unfrozen", "single"}
    heldout = [k for k in rows[0] if k.startswith("heldout_")]
    for cond in ("seeds", "friction_0.4", "torso_mass_x1.3", "servo_torque_0.45",
                 "control_24ms", "sensor_noise_0.05", "long"):
        assert f"heldout_{cond}_fitness" in heldout and f"heldout_{cond}_walks" in heldout
    log = tmp_path / "staged" / "run_000" / "log.csv"
    before = log.stat().st_mtime_ns
    quadruped_stages.main(tmp_path, smoke=True, resume=True)
    assert log.stat().st_mtime_ns == before           # finished populations are not re-run
