"""The scale suite's quick mode runs end to end on tiny sizes and writes the promised JSON."""

from __future__ import annotations

import json

import pytest
from PIL import Image

from benchmarks import bench_scale, plot_scale


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    out = tmp_path_factory.mktemp("scale") / "scale.json"
    bench_scale.main(["--quick", "--sizes", "2,10", "--repeats", "1", "--budget", "400",
                      "--max-s", "0.2", "--baseline-steps", "20", "--memory-robots", "10",
                      "--controllers", "random_walk", "--out", str(out)])
    return out, json.loads(out.read_text())


def test_quick_mode_writes_machine_and_load(report):
    _, r = report
    assert r["quick"] is True
    assert {"python", "numpy", "numba", "cpus", "cpu_model"} <= set(r["machine"])
    assert len(r["load_average_start"]) == 3 and len(r["load_average_end"]) == 3


def test_scale_rows_cover_the_sizes_and_the_named_small_point(report):
    _, r = report
    rows = r["scale"]["random_walk"]
    assert [row["robots"] for row in rows] == [2, 10, 10]
    named = rows[-1]
    assert named["label"] == "named_small" and named["pucks"] == 490
    assert rows[0]["pucks"] == 49  # the canonical 7 x 7 grid at n = 2
    for row in rows:
        assert row["steps"] >= 5 and row["robot_steps"] == row["robots"] * row["steps"]
        assert row["robot_steps_per_s_cpu"] > 0
        assert row["ns_per_robot_step_cpu"] == pytest.approx(
            1e9 * row["median_cpu_s"] / row["robot_steps"])


def test_baseline_is_identical_and_slower(report):
    _, r = report
    b = r["numpy_baseline"]
    assert b["final_states_identical"] == [True]
    assert b["ratio_cpu"] == pytest.approx(
        b["engine_robot_steps_per_s_cpu"] / b["numpy_robot_steps_per_s_cpu"])
    assert b["ratio_cpu"] > 1.0


def test_startup_memory_and_targets_are_reported(report):
    _, r = report
    assert r["compile"]["random_walk"]["cached_start_s"] > 0
    assert r["compile"]["random_walk"]["cold_compile_s"] is None  # skipped in quick mode
    m = r["memory"]
    assert m["robots"] == 10 and m["peak_rss_mb"] >= m["rss_after_imports_mb"] > 0
    names = [t["name"] for t in r["targets"]]
    assert len(names) == 4
    cost = r["targets"][0]
    assert cost["value"] is None and cost["met"] is None  # (10k, 100k) not run in quick mode
    assert all(t["met"] in (True, False) for t in r["targets"][1:])


def test_plot_decodes(report, tmp_path):
    path, _ = report
    png = plot_scale.main([str(path), str(tmp_path / "scale.png")])
    with Image.open(png) as im:
        assert im.size[0] > 300 and im.size[1] > 200


def test_cost_ratio_alternates_the_points_and_takes_the_median_of_its_rounds(tmp_path):
    from benchmarks import bench_cost_ratio

    out = tmp_path / "cost.json"
    r = bench_cost_ratio.main(["--controllers", "random_walk", "--rounds", "3",
                               "--out", str(out)])
    assert json.loads(out.read_text()) == json.loads(json.dumps(r))
    e = r["controllers"]["random_walk"]
    small, large = e["small"], e["large"]
    assert (small["robots"], small["pucks"]) == (10, 490)
    assert (large["robots"], large["pucks"]) == (10_000, 100_000)
    # the same robot-steps per round at both points: 30 steps of 10,000 robots
    assert large["steps_per_round"] == 30 and small["steps_per_round"] == 30_000
    rounds = [b / a for a, b in zip(small["all_ns_per_robot_step_cpu"],
                                    large["all_ns_per_robot_step_cpu"], strict=True)]
    assert len(rounds) == 3 and e["round_ratios_cpu"] == pytest.approx(rounds)
    assert e["ratio_cpu"] == pytest.approx(sorted(rounds)[1])
    assert e["met"] == (e["ratio_cpu"] <= 2.0)
