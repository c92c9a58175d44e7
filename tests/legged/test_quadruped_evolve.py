"""Quadruped through the generic machinery: resume, CLI evolve/replay, saved champions, study."""

from __future__ import annotations

import filecmp
import json
import time

import numpy as np

from legged import cli, robots
from legged.evolve import evolve
from legged.ga import GAParams
from legged.quadruped import robot

GA = GAParams(pop_size=4)


def test_the_quadruped_passes_the_robot_registry_check():
    assert robots.get("quadruped") is robot


def test_an_interrupted_and_resumed_quadruped_run_equals_an_uninterrupted_one(tmp_path):
    stages = tuple(s._replace(generations=g)
                   for s, g in zip(robot.stages("staged_smoke"), (2, 2, 2, 2), strict=True))
    a = evolve("quadruped", "staged_smoke", 5, tmp_path / "a", GA, stages=stages)
    # stops inside stage 2 (after 3 generations) and inside stage 3 (after 5); a stop
    # exactly at a stage boundary is not used here, see docs/quadruped.md "Known issues"
    for stop in (3, 2):
        evolve("quadruped", "staged_smoke", 5, tmp_path / "b", GA, resume=True,
               max_generations=stop, stages=stages)
    b = evolve("quadruped", "staged_smoke", 5, tmp_path / "b", GA, resume=True,
               stages=stages)
    assert b.finished and np.array_equal(a.champion, b.champion)
    for f in ("log.csv", "champion.json", "checkpoint.npz"):
        assert filecmp.cmp(tmp_path / "a" / f, tmp_path / "b" / f, shallow=False), f


def test_a_saved_champion_reloads_and_replays_its_recorded_fitness(tmp_path, capsys):
    out = tmp_path / "runs"
    assert cli.main(["evolve", "quadruped", "--protocol", "single_smoke", "--out", str(out),
                     "--ga", "pop_size=4", "--quiet", "--seed", "3"]) == 0
    champ = out / "run_000" / "champion.json"
    stored = json.loads(champ.read_text())
    capsys.readouterr()
    assert cli.main(["replay", str(champ), "--out", str(tmp_path / "rep")]) == 0
    printed = capsys.readouterr().out
    fitness = float(printed.split("fitness ")[1].split()[0])
    assert fitness == round(stored["fitness"], 6)
    assert (tmp_path / "rep.png").stat().st_size > 0
    assert (tmp_path / "rep.gif").stat().st_size > 0
    # and directly through the API, bit for bit
    net = robot.build_network()
    active = np.array([m in stored["active_modules"] for m in net.module_names])
    task = robot.stages("single_smoke")[0].task
    assert robot.evaluate(np.array(stored["genome"]), active, task, 0) == stored["fitness"]


def test_the_study_smoke_mode_runs_in_well_under_a_minute(tmp_path):
    from studies import quadruped_stages

    t0 = time.process_time()         # CPU time: the shared machine's load does not count
    s = quadruped_stages.main(tmp_path, smoke=True)
    assert time.process_time() - t0 < 30
    assert s["replay_identical"]
    for f in ("results.csv", "timeseries.csv", "transfer.csv", "summary.md",
              "manifest.json", "fitness_curves.png", "best_walker.png", "best_walker.gif"):
        assert (tmp_path / f).stat().st_size > 0, f
    assert "Verdict" in (tmp_path / "summary.md").read_text()
    rows = (tmp_path / "results.csv").read_text().splitlines()
    assert len(rows) == 1 + 2 * 2                     # header + 2 designs x 2 populations
