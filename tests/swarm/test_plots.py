"""Plots are written, decode as images, and change with the data."""

import numpy as np
from PIL import Image

import swarm
from swarm import animate, plots


def _ts(speed):
    """A timeseries table of 3 runs in 2 groups; clusters fall at ``speed`` per record."""
    rows = {k: [] for k in ("group", "index", "record", "time_s", "n_clusters", "largest")}
    for g in ("a", "b"):
        for i in range(3):
            n = 20
            for k in range(12):
                rows["group"].append(g)
                rows["index"].append(i)
                rows["record"].append(k)
                rows["time_s"].append(60.0 * k)
                n = max(1, n - speed - i)
                rows["n_clusters"].append(n)
                rows["largest"].append(21 - n)
                if n == 1:
                    break
    return {k: np.array(v, dtype=object if k == "group" else float) for k, v in rows.items()}


def _decoded(path):
    with Image.open(path) as im:
        im.load()
        return np.asarray(im.convert("RGB"))


def test_carried_forward_grid_keeps_finished_runs_at_their_final_state():
    ts = _ts(5)
    times, grid = plots.runs_on_grid(ts, "a", "n_clusters")
    assert grid.shape[0] == 3 and np.all(grid[:, -1] == 1)
    assert times[0] == 0.0 and np.all(np.diff(times) == 60.0)


def test_cluster_plot_is_written_and_shows_the_data(tmp_path):
    a = plots.plot_clusters_over_time(_ts(1), ["a", "b"], tmp_path / "a.png")
    b = plots.plot_clusters_over_time(_ts(4), ["a", "b"], tmp_path / "b.png")
    ia, ib = _decoded(a), _decoded(b)
    assert ia.shape[0] > 100 and ia.std() > 0
    assert ia.shape != ib.shape or np.any(ia != ib)


def test_time_distribution_marks_censored_runs(tmp_path):
    res = {"group": np.array(["a"] * 4 + ["b"] * 4, dtype=object),
           "status": np.array(["ok"] * 8, dtype=object),
           "foraging_time_min": np.array([10, 12, 15, np.nan, 30, 32, 35, 40.0]),
           "censored": np.array([0, 0, 0, 1, 0, 0, 0, 0], dtype=bool)}
    p1 = plots.plot_time_distribution(res, ["a", "b"], tmp_path / "t1.png", limit_s=3600)
    res2 = dict(res, censored=np.zeros(8, dtype=bool),
                foraging_time_min=np.array([10, 12, 15, 20, 30, 32, 35, 40.0]))
    p2 = plots.plot_time_distribution(res2, ["a", "b"], tmp_path / "t2.png", limit_s=3600)
    assert np.any(_decoded(p1) != _decoded(p2))


def test_snapshots_and_animation_of_a_real_run(tmp_path):
    scen = swarm.apply_overrides(swarm.canonical_scenario(), [
        "arena.width=0.5", "arena.height=0.5", "pucks.grid_rows=3", "pucks.grid_cols=3",
        "time.limit_s=60.0", "time.record_every_s=10.0"])
    rec = swarm.run(scen, "random_walk", seed=3).records
    trace = animate._as_trace(rec)
    p = plots.plot_snapshots(trace, scen, [0, len(rec.time_s) - 1], ["start", "end"],
                             tmp_path / "snap.png")
    assert _decoded(p).std() > 0
    out = animate.animate(rec, scen, tmp_path / "run.gif", fps=5, max_frames=4, mp4=False)
    with Image.open(out[0]) as im:
        assert im.n_frames == min(4, len(rec.time_s))
        frames = []
        for k in range(im.n_frames):
            im.seek(k)
            frames.append(np.asarray(im.convert("RGB")))
    assert any(np.any(frames[0] != f) for f in frames[1:])  # robots moved


def test_frame_indices_keep_first_and_last_and_bound_the_count():
    idx = animate.frame_indices(1000, 50)
    assert idx[0] == 0 and idx[-1] == 999 and len(idx) <= 50
    assert list(animate.frame_indices(3, 50)) == [0, 1, 2]


def test_cluster_labels_and_scale_bars_read_right():
    from swarm.plots import clusters_label, scale_bar_length

    assert [clusters_label(n) for n in (0, 1, 2)] == ["0 clusters", "1 cluster", "2 clusters"]
    # a round length (1, 2 or 5 x 10^k) no longer than a quarter of the arena
    assert [scale_bar_length(w) for w in (0.6, 1.5, 3.0, 10.6)] == [0.1, 0.2, 0.5, 2.0]
