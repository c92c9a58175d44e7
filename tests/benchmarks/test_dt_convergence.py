"""Results converge as the integration step falls (held commands, the swept gripper, a
put-down at the decision pose), and the benchmark runs."""

from __future__ import annotations

import json

import numpy as np
import pytest

from benchmarks import bench_dt_convergence as bench


@pytest.mark.slow
def test_pickups_per_hour_agree_at_dt_and_a_quarter_of_it():
    # 8 seeds x 1 h of random_walk at dt 0.1 and 0.025 s, the control period held at
    # 0.1 s. With the gripper tested only at the end of each step the finer step gave
    # ~12 % more pick-ups per hour; with put-downs made after the step's move, 13 % fewer
    # (both far outside 1 %); what is left to differ is contacts, which are rare here
    coarse, fine = ([bench.one_run("random_walk", dt, 1.0, seed, control_period=0.1)
                     ["pickups_per_h"] for seed in range(8)] for dt in (0.1, 0.025))
    w = bench.welch_ci(np.array(coarse), np.array(fine))
    assert w["lo"] <= 0.0 <= w["hi"], w
    assert abs(w["relative"]) < 0.01, w


def test_quick_mode_writes_the_summary(tmp_path):
    out = tmp_path / "dt.json"
    r = bench.main(["--quick", "--controllers", "random_walk", "--out", str(out)])
    assert json.loads(out.read_text())["dts"] == [0.1, 0.05, 0.025] == r["dts"]
    s = r["summary"]["random_walk"]
    assert set(s["by_dt"]) == {"0.1", "0.05", "0.025"}
    for m in bench.MEASURES:
        ci = s["by_dt"]["0.1"][m]
        assert ci["n"] == 2 and ci["lo"] <= ci["mean"] <= ci["hi"]
    assert set(s["vs_coarsest"]) == {"0.05", "0.025"} and isinstance(r["agree"], bool)
