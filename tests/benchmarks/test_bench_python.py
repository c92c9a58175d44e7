"""bench_python's quick mode: every path at every robot count over the same steps, the
batch path's final state equal to the compiled one's, and the ratios it reports
computed from the rates it reports."""

import json

import pytest


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    from benchmarks import bench_python
    out = tmp_path_factory.mktemp("bench_python") / "bench_python.json"
    bench_python.main(["--quick", "--out", str(out)])
    return json.loads(out.read_text())


def test_every_path_runs_the_same_steps_at_every_robot_count(report):
    from benchmarks.bench_python import PATHS, ROBOTS
    assert [p["robots"] for p in report["points"]] == list(ROBOTS)
    for p in report["points"]:
        steps = {p[name]["steps"] for name in PATHS}
        assert steps == {p["steps"]} and p["steps"] >= 20
        for name in PATHS:
            assert len(p[name]["rates"]) == report["repeats"]
            assert all(r > 0 for r in p[name]["rates"])


def test_the_batch_paths_end_in_the_compiled_paths_state(report):
    # the NumPy batch controller and the compiled decide run through the batch path
    assert all(all(p["batch_equals_compiled"]) for p in report["points"])
    assert all(all(p["compiled_rows_equal_compiled"]) for p in report["points"])


def test_ratios_and_targets_follow_from_the_rates(report):
    for p in report["points"]:
        med = {k: p[k]["median_robot_steps_per_cpu_s"] for k in ("batch_numpy",
                                                                   "per_robot_python")}
        assert p["batch_over_per_robot"] == pytest.approx(med["batch_numpy"]
                                                          / med["per_robot_python"])
        by_repeat = [b / r for b, r in zip(p["batch_numpy"]["rates"],
                                           p["per_robot_python"]["rates"], strict=True)]
        assert p["batch_over_per_robot_by_repeat"] == pytest.approx(by_repeat)
    at_100 = next(p for p in report["points"] if p["robots"] == 100)
    assert report["met"]["batch_over_per_robot_at_100"] == \
        (at_100["batch_over_per_robot"] >= report["targets"]["batch_over_per_robot_at_100"])
