import json
import math

import numpy as np

import swarm
from swarm.cli import main
from swarm.record import ARRAY_FIELDS


def test_a_trace_saves_and_loads_back(tmp_path):
    s = swarm.apply_overrides(swarm.Scenario(), ["time.limit_s=120", "time.record_every_s=30"])
    res = swarm.run(s, "random_walk", seed=4)
    swarm.save_trace(res, tmp_path / "t")
    back = swarm.load_trace(tmp_path / "t")
    for f in ARRAY_FIELDS:
        assert np.array_equal(getattr(back.records, f), getattr(res.records, f)), f
    assert back.scenario == res.scenario and back.seed == 4 and back.censored
    m = json.loads((tmp_path / "t" / "manifest.json").read_text())
    assert m["controller"] == "random_walk" and "numba" in m["versions"]
    assert len(res.records) == 5  # t = 0, 30, 60, 90, 120 s


def test_a_run_that_gathers_everything_reports_its_time():
    # two pucks one gap apart already form one cluster: the run ends at the first record
    s = swarm.scenario.build_scenario({"pucks": {"layout": "custom",
                                                 "positions": [[0.3, 0.3], [0.35, 0.3]]}})
    res = swarm.run(s, "random_walk", seed=1)
    assert res.foraging_time_s == 0.0 and not res.censored
    assert math.isnan(swarm.run(swarm.apply_overrides(swarm.Scenario(), ["time.limit_s=60"]),
                                "random_walk", seed=1).foraging_time_s)


def test_cli_run_prints_and_writes_a_trace(tmp_path, capsys):
    assert main(["run", "--seed", "2", "--set", "time.limit_s=60", "--out",
                 str(tmp_path / "tr")]) == 0
    out = capsys.readouterr().out
    assert "censored" in out and (tmp_path / "tr" / "records.npz").exists()


def test_cli_show_config_round_trips(capsys):
    assert main(["show-config", "--set", "robots.count=3"]) == 0
    text = capsys.readouterr().out
    assert swarm.scenario_from_toml(text).robots.count == 3


def test_cli_lists_controllers_and_refuses_bad_input(capsys):
    assert main(["controllers"]) == 0
    assert "random_walk" in capsys.readouterr().out
    assert main(["run", "--set", "robots.cont=3"]) == 2
    assert "did you mean 'robots.count'" in capsys.readouterr().err
