"""Summary cells of censored groups read as censored, never as a number."""

import numpy as np

from studies import _common


def _results(groups):
    g, t, c = [], [], []
    for name, times in groups.items():
        for x in times:
            g.append(name)
            t.append(np.inf if x is None else x)
            c.append(x is None)
    return {"group": np.array(g), "status": np.array(["ok"] * len(g)),
            "foraging_time_min": np.array(t, dtype=float), "censored": np.array(c)}


def test_a_group_with_every_run_censored_shows_n_a_not_zero():
    res = _results({"base": [10.0, 20.0, 30.0], "stuck": [None, None, None],
                    "half": [5.0, 6.0, None, None, None]})
    rows, _ = _common.describe_rows(res, ["base", "stuck", "half"], 100.0, baseline="base")
    cells = {r.split("|")[1].strip(): [c.strip() for c in r.split("|")[2:-1]] for r in rows[2:]}
    # columns: runs, failed, censored, mean (restricted), mean (completed), median, IQR, speed-up
    assert cells["base"][-1] == "1.00×"
    assert cells["base"][-2] == "10.0 (15.0–25.0)"
    assert cells["stuck"][-1] == "n/a (median censored)"
    assert cells["stuck"][-2] == "n/a (every quartile censored)"
    assert cells["stuck"][-4] == "n/a (none completed)"
    assert cells["stuck"][-3] == "> limit"
    assert cells["half"][-2].startswith("n/a (") and cells["half"][-2].endswith("–> limit)")
    text = "\n".join(rows)
    assert "0.00×" not in text and "> limit (> limit" not in text


def test_a_censored_baseline_gives_a_lower_bound_on_the_speed_up():
    assert _common.fmt_speedup(np.inf, 20.0, 100.0) == "> 5.00×"
    assert _common.fmt_speedup(np.inf, np.inf, 100.0) == "n/a (median censored)"
    assert _common.fmt_speedup(40.0, 20.0, 100.0) == "2.00×"
