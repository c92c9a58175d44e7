"""compare_controllers runs to its own cut-off and reports completion within the default 8 h."""

from __future__ import annotations

import math

from studies import compare_controllers as cc


def test_the_study_runs_the_canonical_task_to_its_own_limit():
    scen = cc.scenario()
    assert scen.time.limit_s == 96 * 3600.0
    assert scen.pucks.grid_rows * scen.pucks.grid_cols == 49 and scen.robots.count == 2
    assert cc.scenario(smoke=True).time.limit_s == 300.0


def test_within_rows_counts_runs_done_by_8_h_and_by_the_limit():
    res = {
        "group": ["a", "a", "a", "a", "b", "b"],
        "status": ["ok", "ok", "ok", "error", "ok", "ok"],
        # a: one run at 8 h exactly (counts), one after it, one censored, one failed
        "foraging_time_min": [480.0, 3000.0, math.nan, math.nan, 40.0, 41.0],
    }
    rows = cc.within_rows(res, ("a", "b"), limit_min=96 * 60.0)
    assert "| a | 1 of 3 | 2 of 3 |" in rows
    assert "| b | 2 of 2 | 2 of 2 |" in rows
