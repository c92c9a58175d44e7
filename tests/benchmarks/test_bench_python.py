"""bench_python's quick mode: every path timed at every robot count, the batch paths'
final states equal to the compiled one's (so they ran the same steps); and the report's
split of the batch step, checked on hand-made rates."""

import json

import pytest


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    from benchmarks import bench_python
    out = tmp_path_factory.mktemp("bench_python") / "bench_python.json"
    bench_python.main(["--quick", "--out", str(out)])
    return json.loads(out.read_text())


def test_every_path_is_timed_at_every_robot_count(report):
    from benchmarks.bench_python import PATHS, ROBOTS
    assert [p["robots"] for p in report["points"]] == list(ROBOTS)
    for p in report["points"]:
        for name in PATHS:
            assert len(p[name]["rates"]) == report["repeats"]
            assert all(r > 0 for r in p[name]["rates"])


def test_the_batch_paths_end_in_the_compiled_paths_state(report):
    # the NumPy batch controller and the compiled decide run through the batch path
    assert all(all(p["batch_equals_compiled"]) for p in report["points"])
    assert all(all(p["compiled_rows_equal_compiled"]) for p in report["points"])


def _point(robots: int, step_us: dict) -> dict:
    """A bench_python point whose paths took the given CPU microseconds a step (lists:
    one per repeat; the median is the middle one)."""
    p = {"robots": robots, "pucks": 1, "batch_equals_compiled": [True],
         "compiled_rows_equal_compiled": [True]}
    for path, us in step_us.items():
        rates = [robots / (u * 1e-6) for u in us]
        p[path] = {"rates": rates, "median_robot_steps_per_cpu_s": sorted(rates)[len(rates) // 2]}
    p["batch_over_per_robot"] = (p["batch_numpy"]["median_robot_steps_per_cpu_s"]
                                 / p["per_robot_python"]["median_robot_steps_per_cpu_s"])
    p["batch_over_compiled"] = 1.0
    return p


def test_the_report_splits_the_step_and_gives_the_repeats_range_by_hand():
    from benchmarks.report import render_python
    # 100 robots: compiled 20 us, the batch path with the compiled decide 30, NumPy batch
    # 50 (repeats 25, 50, 50 against the per-robot path's 1,000): own cost 10, decide_batch
    # 20; 10x is a 100 us step, leaving 70 us for decide_batch (350 %); repeats 20x-40x
    same = {"compiled": [20] * 3, "batch_compiled_rows": [30] * 3, "batch_floor": [40] * 3,
            "per_robot_python": [1000] * 3}
    points = [_point(n, {**same, "batch_numpy": [25, 50, 50]}) for n in (2, 100, 1000)]
    bench = {"machine": {"load_average_start": [0.5], "load_average_end": [0.5]},
             "repeats": 3, "points": points,
             "targets": {"batch_numpy_at_100": 1e6, "batch_numpy_at_1000": 3e6,
                         "batch_over_per_robot_at_100": 10.0},
             "met": {"batch_numpy_at_100": True, "batch_numpy_at_1000": True,
                     "batch_over_per_robot_at_100": True}}
    text = render_python(bench)
    assert "20.0x (repeats 20.0-40.0x)" in text
    assert "is 10.0 us a step" in text and "its `decide_batch`, 20.0 us" in text
    assert "a step of 100.0 us" in text
    assert "leaves 70.0 us for `decide_batch`" in text and "350% of what it costs" in text
