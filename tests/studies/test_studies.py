"""Every study runs in smoke mode; summaries' verdicts follow from the numbers in the folder."""

import csv
import math
import re

import numpy as np
import pytest
from PIL import Image
from scipy.stats import mannwhitneyu

from studies import _common, compare_controllers, group_size, navigation
from swarm import study_cli

SERIAL = _common.ExecOptions(executor="serial", progress=False)
FAKE = "fake_engine:run"


def _pngs_decode(folder, names):
    for n in names:
        with Image.open(folder / n) as im:
            im.load()
            assert im.size[0] > 100


def _verdict(summary, claim_start):
    line = next(ln for ln in summary.splitlines() if ln.startswith(f"- **{claim_start}"))
    return re.search(r"\*\*: (SUPPORTED|NOT SHOWN|CONTRADICTED) —", line).group(1)


def _times(folder):
    out = {}
    with open(folder / "results.csv", newline="") as fh:
        for row in csv.DictReader(fh):
            if row["status"] != "ok":
                continue
            t = math.inf if row["censored"] == "true" else float(row["foraging_time_s"])
            out.setdefault(row["group"], []).append(t)
    return out


def test_compare_controllers_verdicts_follow_from_results_csv(tmp_path):
    out = compare_controllers.main(tmp_path, runs=8, smoke=True, opts=SERIAL, run_fn=FAKE)
    summary = (out / "summary.md").read_text()
    times = _times(out)
    big = 1e12  # censored: above every completed time, tied
    groups = list(compare_controllers.METHODS)
    pairs = [(a, b) for i, a in enumerate(groups) for b in groups[i + 1:]]
    raw = {}
    for a, b in pairs:
        x = np.minimum(times[a], big)
        y = np.minimum(times[b], big)
        raw[(a, b)] = (mannwhitneyu(x, y).pvalue,
                       np.mean([(u < v) + 0.5 * (u == v) for u in x for v in y]))
    # Holm by hand
    order = sorted(pairs, key=lambda p: raw[p][0])
    adj, running = {}, 0.0
    for k, p in enumerate(order):
        running = max(running, min(1.0, (len(pairs) - k) * raw[p][0]))
        adj[p] = running

    def claim(fast, slow):
        res = []
        for f in fast:
            for s in slow:
                key = (f, s) if (f, s) in adj else (s, f)
                eff = raw[key][1] if key == (f, s) else 1 - raw[key][1]
                res.append((eff, adj[key]))
        if any(e < 0.5 and p < 0.05 for e, p in res):
            return "CONTRADICTED"
        return "SUPPORTED" if all(e > 0.5 and p < 0.05 for e, p in res) else "NOT SHOWN"

    assert _verdict(summary, "Methods 4 and 5") == claim(compare_controllers.FAST,
                                                       compare_controllers.SLOW)
    assert _verdict(summary, "Concentration") == claim(["concentration"], ["random_walk"])
    # the fake makes methods 4 and 5 four times faster than random walk: a real signal
    assert claim(["immune_amygdala"], ["random_walk"]) == "SUPPORTED"
    _pngs_decode(out, ["clusters_over_time.png", "foraging_times.png",
                       "snapshots_random_walk.png"])


def test_faster_verdict_words():
    ok = {"fast": "a", "slow": "b", "effect": 0.9, "p_holm": 0.001}
    weak = dict(ok, p_holm=0.2)
    wrong = dict(ok, effect=0.1)
    assert _common.faster_verdict([ok])[0] == _common.SUPPORTED
    assert _common.faster_verdict([ok, weak])[0] == _common.NOT_SHOWN
    assert _common.faster_verdict([ok, wrong])[0] == _common.CONTRADICTED


def _size_table(medians):
    """Per-size samples with the given medians, 12 runs each, spread +-5 %."""
    table = {}
    for n, m in medians.items():
        t = np.array(m * (1 + 0.05 * np.linspace(-1, 1, 12)))
        table[n] = {"t": t, "c": np.zeros(12, bool), "median": float(np.median(t))}
    return table


def test_group_size_verdict_reads_the_shape_of_the_medians():
    v, _ = group_size.verdict(_size_table({1: 100, 2: 70, 3: 50, 4: 60, 5: 80}))
    assert v == _common.SUPPORTED
    v, _ = group_size.verdict(_size_table({1: 100, 2: 70, 3: 50, 4: 45, 5: 40}))
    assert v == _common.CONTRADICTED   # 5 robots significantly faster than 3
    v, _ = group_size.verdict(_size_table({1: 100, 2: 70, 3: 50, 4: 50.1, 5: 50.2}))
    assert v == _common.NOT_SHOWN      # the rise after 3 is not significant


def test_group_size_smoke(tmp_path):
    out = group_size.main(tmp_path, smoke=True, runs=5, opts=SERIAL, run_fn=FAKE)
    text = (out / "summary.md").read_text()
    # per geometry, the optimum named in the summary is the size with the smallest median of
    # results.csv (censored runs as +inf; ties to the smaller group), computed here with numpy
    times = _times(out)
    assert sorted(times) == sorted(group_size.group_name(g, n) for g in group_size.GEOMETRIES
                                   for n in (1, 2, 3))
    assert all(len(t) == 5 for t in times.values())
    for geometry in group_size.GEOMETRIES:
        section = text.split(f"## Geometry `{geometry}`")[1].split("## Geometry")[0]
        medians = {n: float(np.median(times[group_size.group_name(geometry, n)]))
                   for n in (1, 2, 3)}
        finite = {n: m for n, m in medians.items() if math.isfinite(m)}
        assert finite, "the fake finishes most smoke runs"
        best = min(finite, key=lambda n: (finite[n], n))
        assert f"smallest median time at **{best} robots**" in section
        assert "**Claim:" in section
    _pngs_decode(out, ["time_vs_group_size.png", "foraging_times.png"])


def test_navigation_smoke_measures_paths(tmp_path):
    out = navigation.main(tmp_path, smoke=True, opts=SERIAL, run_fn=FAKE)
    with open(out / "results.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 4
    # the fake drives straight from (0.15, 0.4) to the goal at (0.65, 0.4): 0.5 m less the
    # goal radius (reached at the first record inside it)
    for r in rows:
        assert r["reached"] == "true"
        assert 0.45 - 0.05 <= float(r["path_length_m"]) <= 0.5
    _pngs_decode(out, ["trajectories.png", "success_rate.png"])


def test_clearance_of_hand_placed_points():
    import swarm

    scen = swarm.scenario_from_toml(
        '[arena]\nwidth = 1.0\nheight = 1.0\n[robots]\ncount = 1\nradius = 0.05\n'
        '[[obstacles]]\nkind = "circle"\nx = 0.5\ny = 0.5\nradius = 0.1\n'
        '[[obstacles]]\nkind = "rect"\nx = 0.2\ny = 0.8\nwidth = 0.2\nheight = 0.1\n'
        'angle_deg = 90.0\n')
    pts = np.array([[0.5, 0.75],   # 0.15 from the circle's surface -> 0.10 after R
                    [0.1, 0.5],    # 0.1 from the left wall -> 0.05
                    [0.35, 0.8]])  # rect rotated 90 deg: half-width 0.05 in x -> 0.1 -> 0.05
    np.testing.assert_allclose(navigation.clearance(pts, scen), [0.10, 0.05, 0.05], atol=1e-12)


def _rerun_matches_run_file(out, module, group, run, index=0):
    """The run file of (group, index) equals a direct call of ``run`` on the study's
    group scenario (from its manifest) with that run's seed."""
    import json

    man = json.loads((out / "manifest.json").read_text())
    stored = json.loads((out / "runs" / group / f"{index:05d}.json").read_text())
    scen = module.group_scenario(man["config"], group)
    res = run(scen, stored["controller"], seed=stored["seed"])
    ft = res.foraging_time_s
    assert stored["result"]["foraging_time_s"] == (None if math.isnan(ft) else ft)
    assert stored["result"]["censored"] == bool(res.censored)
    assert stored["result"]["n_steps"] == int(res.n_steps)
    assert stored["timeseries"]["n_clusters"] == [int(v) for v in res.records.n_clusters]
    return scen


@pytest.mark.parametrize("module", [compare_controllers, group_size, navigation])
def test_every_study_has_a_group_scenario_for_animation(module, tmp_path):
    import fake_engine

    out = module.main(tmp_path, smoke=True, opts=SERIAL, run_fn=FAKE)
    groups = sorted(p.name for p in (out / "runs").iterdir())
    for group in groups:
        scen = _rerun_matches_run_file(out, module, group, fake_engine.run)
        if module is group_size:
            assert scen.robots.count == int(group.rpartition("_robots_")[2])


def test_cli_runs_the_real_engine_then_redraws_and_animates(tmp_path, capsys):
    from swarm import registry

    out = tmp_path / "cc"
    if set(compare_controllers.METHODS) <= set(registry.names()):
        argv = ["study", "compare_controllers", "--smoke", "--out", str(out), "--executor",
                "serial", "--no-progress"]
        assert study_cli.main(argv) == 0
    else:  # until every controller is registered, run the ones that are
        names = tuple(n for n in compare_controllers.METHODS if n in registry.names())
        compare_controllers.main(out, smoke=True, opts=SERIAL, controllers=names)
    # the study's stored run equals the engine called directly on the same scenario and seed
    import swarm
    _rerun_matches_run_file(out, compare_controllers, "random_walk", swarm.run, index=1)
    (out / "clusters_over_time.png").unlink()
    assert study_cli.main(["plot", str(out)]) == 0
    assert (out / "clusters_over_time.png").exists()
    gif = tmp_path / "run.gif"
    assert study_cli.main(["animate", "--study", str(out), "--index", "1", "--out", str(gif),
                           "--max-frames", "3", "--no-mp4"]) == 0
    with Image.open(gif) as im:
        assert im.n_frames == 3
