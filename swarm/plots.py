"""Figures of a study: clusters over time, time distributions, arena snapshots.

Every function takes plain arrays (the dict tables of ``swarm.results``),
draws with matplotlib's non-interactive Agg backend and writes one PNG. The
arena drawing (``draw_arena``) is shared with ``swarm.animate``.

Runs end at different times: a finished run keeps its final state (one
cluster holding every puck) for the rest of the time axis, so medians across
runs are taken over all runs at every record time, never only over the runs
still going (which would bias the curves toward slow runs).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

#: A log time axis is used when completed times span more than this factor.
LOG_TIME_SPAN = 10.0

_COLOURS = ("#1b9e77", "#d95f02", "#7570b3", "#e7298a", "#66a61e", "#e6ab02", "#a6761d",
            "#666666")


def _plt():  # noqa: ANN202 - pyplot module
    import matplotlib

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    return plt


def colour(i: int) -> str:
    return _COLOURS[i % len(_COLOURS)]


def clusters_label(n: int) -> str:
    """The label of a cluster count: "1 cluster", "7 clusters"."""
    return f"{n} cluster" if n == 1 else f"{n} clusters"


def _save(fig: Any, path: str | Path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.stem}.tmp.png")
    fig.savefig(tmp, dpi=110, metadata={"Software": None})
    _plt().close(fig)
    tmp.replace(path)
    return path


# ---- clusters over time ---------------------------------------------------------

def runs_on_grid(ts: dict[str, np.ndarray], group: str, column: str
                 ) -> tuple[np.ndarray, np.ndarray]:
    """(record times, values (runs, records)) of one group, finished runs carried forward.

    ``ts`` is the timeseries table. Record k of every run is at the same time
    (a common record interval); the time axis is the longest run's.
    """
    sel = np.asarray(ts["group"]) == group
    idx = np.asarray(ts["index"])[sel].astype(np.int64)
    rec = np.asarray(ts["record"])[sel].astype(np.int64)
    t = np.asarray(ts["time_s"], dtype=float)[sel]
    v = np.asarray(ts[column], dtype=float)[sel]
    if idx.size == 0:
        return np.zeros(0), np.zeros((0, 0))
    runs = np.unique(idx)
    n_rec = int(rec.max()) + 1
    times = np.full(n_rec, np.nan)
    times[rec] = t
    grid = np.full((runs.size, n_rec), np.nan)
    row = np.searchsorted(runs, idx)
    grid[row, rec] = v
    for r in range(runs.size):  # carry the last record forward
        last = np.flatnonzero(~np.isnan(grid[r]))
        if last.size:
            grid[r, last[-1] + 1:] = grid[r, last[-1]]
    return times, grid


def plot_clusters_over_time(ts: dict[str, np.ndarray], groups: Sequence[str],
                            path: str | Path, title: str = "") -> Path:
    """Number of clusters and largest cluster vs time: median line, IQR band per group.

    Time is on a log axis from the first record on, so groups that finish in
    minutes and groups that take days are all readable on one figure; each
    group's curve ends at its longest run.
    """
    plt = _plt()
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.4), constrained_layout=True)
    for gi, g in enumerate(groups):
        for ax, col in zip(axes, ("n_clusters", "largest"), strict=True):
            times, grid = runs_on_grid(ts, g, col)
            if grid.size == 0:
                continue
            tmin = times / 60.0
            keep = tmin > 0  # log time: the start (t = 0) is off the axis
            q1, med, q3 = np.nanpercentile(grid[:, keep], [25, 50, 75], axis=0)
            ax.plot(tmin[keep], med, color=colour(gi), lw=1.8,
                    label=f"{g} (n={grid.shape[0]})", drawstyle="steps-post")
            ax.fill_between(tmin[keep], q1, q3, color=colour(gi), alpha=0.2, lw=0,
                            step="post")
    axes[0].set_ylabel("number of clusters (log scale)")
    axes[1].set_ylabel("size of the largest cluster (pucks)")
    axes[0].set_yscale("log")
    # the curves fall to the right on the left panel and rise to the right on the right one
    for ax, where in zip(axes, ("upper right", "upper left"), strict=True):
        ax.set_xscale("log")
        ax.set_xlabel("time (min, log scale)")
        ax.grid(alpha=0.3, which="major")
        _plain_log_ticks(ax.xaxis, subs=(1.0, 3.0))   # 1, 3, 10, 30, ...: labels never touch
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=8, loc=where, framealpha=0.85)
    _plain_log_ticks(axes[0].yaxis)
    fig.suptitle(title or "Clusters over time (median of the runs, band = IQR)")
    return _save(fig, path)


def _plain_log_ticks(axis: Any, subs: tuple[float, ...] = (1.0, 2.0, 5.0)) -> None:
    """Ticks at ``subs`` x 10^k labelled as plain numbers (0.5, 10, 2000), none in between."""
    from matplotlib.ticker import FuncFormatter, LogLocator, NullFormatter, NullLocator

    axis.set_major_locator(LogLocator(base=10, subs=subs))
    axis.set_major_formatter(FuncFormatter(lambda v, _pos: f"{v:g}"))
    axis.set_minor_locator(NullLocator())
    axis.set_minor_formatter(NullFormatter())


# ---- foraging-time distributions ------------------------------------------------------

def plot_time_distribution(results: dict[str, np.ndarray], groups: Sequence[str],
                           path: str | Path, limit_s: float | None = None,
                           xlabel: str = "", title: str = "") -> Path:
    """Foraging times per group: box plot of completed runs, every run as a dot,
    censored runs as open triangles at the time limit."""
    plt = _plt()
    fig, ax = plt.subplots(figsize=(max(5.0, 1.3 * len(groups) + 2), 4.2),
                           constrained_layout=True)
    ok = results["status"] == "ok"
    for gi, g in enumerate(groups):
        sel = ok & (results["group"] == g)
        t = results["foraging_time_min"][sel]
        cens = results["censored"][sel].astype(bool)
        done = t[~cens]
        if done.size:
            ax.boxplot([done], positions=[gi], widths=0.5, showfliers=False,
                       medianprops={"color": colour(gi)})
        # evenly spread dots: deterministic, no random jitter
        offs = np.linspace(-0.18, 0.18, max(1, sel.sum())) if sel.sum() > 1 else np.zeros(1)
        ax.scatter(gi + offs[:done.size], done, s=12, color=colour(gi), alpha=0.7, zorder=3)
        if cens.any() and limit_s is not None:
            n_c = int(cens.sum())
            ax.scatter(gi + offs[done.size:done.size + n_c], np.full(n_c, limit_s / 60.0),
                       marker="^", facecolors="none", edgecolors=colour(gi), s=30, zorder=3)
    if limit_s is not None:
        ax.axhline(limit_s / 60.0, color="grey", ls=":", lw=1)
        ax.text(len(groups) - 0.5, limit_s / 60.0, " time limit (censored = open triangles)",
                va="bottom", ha="right", fontsize=7, color="grey")
    ax.set_xticks(range(len(groups)))
    ax.set_xticklabels(groups, rotation=20, ha="right")
    done_all = results["foraging_time_min"][ok & ~results["censored"].astype(bool)]
    done_all = done_all[np.isfinite(done_all) & (done_all > 0)]
    if done_all.size and done_all.max() > LOG_TIME_SPAN * done_all.min():
        ax.set_yscale("log")   # fast and slow groups both readable
        _plain_log_ticks(ax.yaxis, subs=(1.0, 3.0))
        ax.set_ylabel("foraging time (min, log scale)")
    else:
        ax.set_ylim(bottom=0)
        ax.set_ylabel("foraging time (min)")
    ax.set_xlabel(xlabel)
    ax.grid(alpha=0.3, axis="y")
    ax.set_title(title or "Time to a single cluster")
    return _save(fig, path)


# ---- statistics against a numeric factor (group size) ---------------------------

def plot_against(x: Sequence[float], medians: Sequence[float], lo: Sequence[float],
                 hi: Sequence[float], path: str | Path, points: Sequence[Sequence[float]] = (),
                 xlabel: str = "", ylabel: str = "", title: str = "",
                 limit: float | None = None) -> Path:
    """Median with a confidence interval vs a numeric factor, raw runs as dots.

    Infinite bounds (censored) are drawn up to ``limit`` with an arrow marker.
    """
    plt = _plt()
    fig, ax = plt.subplots(figsize=(6, 4.2), constrained_layout=True)
    x = np.asarray(x, dtype=float)
    cap = limit if limit is not None else np.nanmax(np.where(np.isfinite(hi), hi, np.nan))
    med = np.asarray(medians, dtype=float)
    lo_a, hi_a = np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)
    for xi, pts in zip(x, points, strict=False):
        pts = np.asarray(pts, dtype=float)
        offs = np.linspace(-0.12, 0.12, max(1, pts.size)) if pts.size > 1 else np.zeros(1)
        ax.scatter(xi + offs[:pts.size], np.minimum(pts, cap), s=9, color="grey", alpha=0.5)
    shown = np.minimum(med, cap)
    ax.errorbar(x, shown, yerr=[shown - np.minimum(lo_a, cap), np.minimum(hi_a, cap) - shown],
                fmt="o-", color=colour(0), capsize=4, lw=1.8, label="median, 95% CI")
    if np.any(~np.isfinite(hi_a)):
        ax.scatter(x[~np.isfinite(hi_a)], np.full((~np.isfinite(hi_a)).sum(), cap),
                   marker="^", color=colour(1), label="bound censored (> limit)")
    if limit is not None:
        ax.axhline(limit, color="grey", ls=":", lw=1)
    ax.set_xticks(x)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title(title)
    return _save(fig, path)


def plot_bars(labels: Sequence[str], series: dict[str, Sequence[float]], path: str | Path,
              ylabel: str = "", title: str = "") -> Path:
    """Grouped bars: one group of bars per label, one bar per series."""
    plt = _plt()
    fig, ax = plt.subplots(figsize=(max(5.0, 1.6 * len(labels) + 2), 4), constrained_layout=True)
    k = max(1, len(series))
    w = 0.8 / k
    for si, (name, vals) in enumerate(series.items()):
        pos = np.arange(len(labels)) - 0.4 + w * (si + 0.5)
        ax.bar(pos, np.nan_to_num(np.asarray(vals, dtype=float)), width=w, color=colour(si),
               label=name)
    ax.set_xticks(range(len(labels)))
    ax.set_xticklabels(labels)
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.grid(alpha=0.3, axis="y")
    ax.legend(fontsize=8)
    return _save(fig, path)


# ---- the arena ----------------------------------------------------------------

def _cluster_outline(points: np.ndarray, r: float) -> np.ndarray | None:
    """A convex outline around a cluster's pucks, padded by 1.6 puck radii."""
    if points.shape[0] < 2:
        return None
    ang = np.linspace(0, 2 * np.pi, 12, endpoint=False)
    ring = np.stack([np.cos(ang), np.sin(ang)], axis=1) * (1.6 * r)
    cloud = (points[:, None, :] + ring[None, :, :]).reshape(-1, 2)
    from scipy.spatial import ConvexHull

    hull = ConvexHull(cloud)
    return cloud[hull.vertices]


def scale_bar_length(width_m: float, fraction: float = 0.25) -> float:
    """A round length (1, 2 or 5 times a power of ten, in m) near ``fraction`` of the width."""
    target = width_m * fraction
    exp = math.floor(math.log10(target))
    return max(m * 10.0 ** exp for m in (1, 2, 5) if m * 10.0 ** exp <= target)


def _length_label(metres: float) -> str:
    return f"{metres * 100:g} cm" if metres < 1 else f"{metres:g} m"


def add_scale_bar(ax: Any, width_m: float) -> None:
    """A scale bar in the lower left corner of an arena drawing."""
    from mpl_toolkits.axes_grid1.anchored_artists import AnchoredSizeBar

    length = scale_bar_length(width_m)
    bar = AnchoredSizeBar(ax.transData, length, _length_label(length), "lower left",
                          pad=0.3, borderpad=0.6, sep=3, frameon=True, size_vertical=0,
                          fontproperties={"size": 7})
    bar.patch.set_alpha(0.8)
    bar.patch.set_edgecolor("none")
    ax.add_artist(bar)


def draw_arena(ax: Any, scenario: Any, frame: dict[str, np.ndarray], *,
               sectors: bool = True, outlines: bool = True, title: str = "",
               scale_bar: bool = True) -> None:
    """Draw walls, obstacles, goal, pucks (coloured by cluster), robots and sensors.

    scenario: a ``swarm.Scenario``. frame: one record, with ``robot_xy (n, 2)``,
    ``robot_theta (n,)``, ``puck_xy (p, 2)``, ``puck_cluster (p,)`` (-1 = held)
    and optionally ``puck_level (p,)`` and ``time_s``. scale_bar: a length
    scale in the lower left corner.
    """
    from matplotlib.patches import Circle, Polygon, Rectangle, Wedge

    w, h = scenario.arena.width, scenario.arena.height
    R, r = scenario.robots.radius, scenario.pucks.radius
    ax.add_patch(Rectangle((0, 0), w, h, fill=False, lw=2, color="black"))
    for ob in scenario.obstacles:
        if ob.kind == "circle":
            ax.add_patch(Circle((ob.x, ob.y), ob.radius, color="#555555"))
        else:
            ax.add_patch(Rectangle((ob.x - ob.width / 2, ob.y - ob.height / 2), ob.width,
                                   ob.height, angle=ob.angle_deg, rotation_point="center",
                                   color="#555555"))
    if scenario.goal is not None:
        g = scenario.goal
        ax.add_patch(Circle((g.x, g.y), g.radius, fill=False, ls="--", color="red"))
        ax.plot([g.x], [g.y], marker="*", color="red", ms=10)
    pxy = np.asarray(frame.get("puck_xy", np.zeros((0, 2))), dtype=float).reshape(-1, 2)
    lab = np.asarray(frame.get("puck_cluster", np.full(len(pxy), -1)), dtype=np.int64)
    if pxy.size:
        sizes = np.bincount(lab[lab >= 0]) if np.any(lab >= 0) else np.zeros(0, dtype=int)
        for i, (x, y) in enumerate(pxy):
            if lab[i] < 0:
                continue  # held: drawn with its robot
            big = sizes[lab[i]] > 1
            ax.add_patch(Circle((x, y), r, color=colour(int(lab[i])) if big else "#999999",
                                ec="black", lw=0.3))
        if outlines:
            for c in range(sizes.size):
                poly = _cluster_outline(pxy[lab == c], r)
                if poly is not None:
                    ax.add_patch(Polygon(poly, closed=True, fill=False, lw=0.8,
                                         color=colour(c)))
    rxy = np.asarray(frame.get("robot_xy", np.zeros((0, 2))), dtype=float).reshape(-1, 2)
    rth = np.asarray(frame.get("robot_theta", np.zeros(len(rxy))), dtype=float)
    reach = R + scenario.sensors.ir_range
    half = scenario.sensors.sector_width_deg / 2
    for (x, y), th in zip(rxy, rth, strict=True):
        if sectors:
            for centre in (72.0, 36.0, 0.0, -36.0, -72.0):
                a = math.degrees(th) + centre
                ax.add_patch(Wedge((x, y), reach, a - half, a + half, fill=False, lw=0.4,
                                   color="#3b6fb6", alpha=0.6))
        ax.add_patch(Circle((x, y), R, color="#3b6fb6", alpha=0.85))
        ax.plot([x, x + R * math.cos(th)], [y, y + R * math.sin(th)], color="white", lw=1.2)
    held = np.flatnonzero(lab < 0) if pxy.size else np.zeros(0, dtype=int)
    for i in held:
        ax.add_patch(Circle(tuple(pxy[i]), r, color="orange", ec="black", lw=0.3))
    ax.set_xlim(-0.02 * w, 1.02 * w)
    ax.set_ylim(-0.02 * h, 1.02 * h)
    ax.set_aspect("equal")
    ax.set_xticks([])
    ax.set_yticks([])
    if scale_bar:
        add_scale_bar(ax, w)
    if title:
        ax.set_title(title, fontsize=9)


def frame_of(trace: dict[str, np.ndarray], k: int) -> dict[str, np.ndarray]:
    """Record ``k`` of a trace as a frame for ``draw_arena``."""
    return {name: np.asarray(trace[name][k]) for name in
            ("robot_xy", "robot_theta", "puck_xy", "puck_cluster", "puck_level", "time_s")
            if name in trace}


def plot_snapshots(trace: dict[str, np.ndarray], scenario: Any, records: Sequence[int],
                   labels: Sequence[str], path: str | Path, title: str = "") -> Path:
    """The arena at the chosen records of one run, side by side (cf. the chapter's Fig. 12)."""
    plt = _plt()
    n = len(records)
    fig, axes = plt.subplots(1, n, figsize=(2.9 * n, 3.3), constrained_layout=True)
    axes = np.atleast_1d(axes)
    for ax, k, lab in zip(axes, records, labels, strict=True):
        frame = frame_of(trace, k)
        t = float(trace["time_s"][k]) / 60.0
        nc = int(trace["n_clusters"][k]) if "n_clusters" in trace else -1
        draw_arena(ax, scenario, frame, sectors=False,
                   title=f"{lab}\nt = {t:.1f} min, {clusters_label(nc)}")
    fig.suptitle(title)
    return _save(fig, path)


def plot_trajectories(panels: Sequence[tuple[str, Any, dict[str, list[np.ndarray]]]],
                      path: str | Path, title: str = "") -> Path:
    """One panel per environment: obstacles, goal, and every run's path per navigator.

    panels: (panel title, scenario, {navigator: [path (k, 2), ...]}).
    """
    plt = _plt()
    n = len(panels)
    fig, axes = plt.subplots(1, n, figsize=(3.8 * n, 4.1), constrained_layout=True)
    axes = np.atleast_1d(axes)
    for ax, (name, scen, paths) in zip(axes, panels, strict=True):
        draw_arena(ax, scen, {}, sectors=False, outlines=False, title=name)
        for ni, (nav, runs) in enumerate(paths.items()):
            for j, p in enumerate(runs):
                p = np.asarray(p, dtype=float).reshape(-1, 2)
                ax.plot(p[:, 0], p[:, 1], color=colour(ni), lw=0.7, alpha=0.5,
                        label=nav if j == 0 else None)
                if p.size:
                    ax.plot(p[0, 0], p[0, 1], "o", color=colour(ni), ms=3)
        ax.legend(fontsize=7, loc="upper left")
    fig.suptitle(title)
    return _save(fig, path)
