"""Why is the random walk slow? Time to one cluster against the gripper and motion parameters.

Question. With the random-walk rules on the canonical task (1.5 m arena, 49
pucks on a 7 × 7 grid, 2 robots), how does the time until every puck lies in
one cluster change with the scoop's width, the cruise speed, the puck-ahead
cone, the integration step (numerics, the control period held) and the
robots' control period (the model), and what in the mechanism makes it slow?

Method. One factor at a time around the canonical setting (``BASE``): each
row of ``SWEEP`` changes one scenario key or one controller parameter. Every
setting runs ``runs`` independent runs (each setting draws its seeds from its
own stream of one root seed) to ``TIME_LIMIT_H`` simulated hours. Per
setting: the median time to one cluster with a distribution-free 95 %
confidence interval (censored runs sort last), and two mechanism measures:

- **re-drop share**: of the pucks picked up from a cluster during the first
  ``TRACE_H`` hours, the share put down again on the same cluster (the
  dropped puck joins a cluster that holds one of the pucks it was taken
  from). Such a pick-up moves no puck from one pile to another;
- **end-phase share**: the share of the run (until one cluster, or the limit)
  spent with at most ``FEW_CLUSTERS`` clusters left, where piles only shrink
  or grow by pucks taken from their far edges.

The study reports what it measures; it makes no claim of the chapter.

Run: ``swarm study sensitivity --runs 10`` (the committed run), ``--smoke`` for CI.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from studies import _common
from swarm import plots, stats
from swarm.record import RunResult
from swarm.replicates import RunTask, group_seeds
from swarm.results import load_study
from swarm.scenario import Scenario, apply_overrides, build_scenario

STUDY = "sensitivity"
CONTROLLER = "random_walk"
REPORT_SEED = 4242          # root seed of the reported runs (nothing was tuned on it)
QUICK_RUNS = 4              # runs per setting without --runs
TIME_LIMIT_H = 96.0         # h: the random walk gathers in about two days [default]
TRACE_H = 4.0               # h of every run traced for the re-drop share
TRACE_CHUNK_S = 1.0         # s per traced chunk (shorter than a pick-drop-pick cycle)
FEW_CLUSTERS = 3            # "end phase": at most this many clusters left
CONFIDENCE = 0.95
SMOKE_OVERRIDES = ("arena.width=0.6", "arena.height=0.6", "pucks.grid_rows=3",
                   "pucks.grid_cols=3", "time.limit_s=300.0", "time.record_every_s=30.0")
SMOKE_TRACE_H = 300.0 / 3600.0


class Setting(NamedTuple):
    """One row of the sweep: a factor, the value shown on its axis, and what it changes."""

    factor: str
    value: float
    overrides: tuple[str, ...] = ()          # scenario KEY=VALUE
    params: tuple[tuple[str, float], ...] = ()  # random_walk parameter overrides

    @property
    def group(self) -> str:
        return f"{self.factor}_{self.value:g}".replace("-", "m")


#: Factor name -> (axis label, value of the canonical setting).
FACTORS = {
    "scoop_width": ("scoop opening (puck radii)", 3.0),
    "cruise_speed": ("cruise speed (m/s)", 0.1),
    "ahead_angle": ("puck-ahead half-angle (deg)", 30.0),
    "dt": ("integration step (s), control period 0.1 s", 0.1),
    "control_period": ("control period (s), integration step 0.05 s", 0.1),
}


def _scoop(width_radii: float) -> Setting:
    width = width_radii * Scenario().pucks.radius
    return Setting("scoop_width", width_radii, (f"gripper.scoop_width={width!r}",))


SWEEP: tuple[Setting, ...] = (
    *(_scoop(w) for w in (2.5, 3.0, 4.0, 4.8)),
    *(Setting("cruise_speed", v, (), (("cruise_speed", v),)) for v in (0.025, 0.05, 0.1)),
    *(Setting("ahead_angle", a, (f"gripper.ahead_angle_deg={a!r}",)) for a in (10.0, 30.0, 60.0)),
    # the numerics alone: the robots' control period held at 0.1 s
    *(Setting("dt", d, (f"time.dt={d!r}", "time.control_period_s=0.1"))
      for d in (0.1, 0.05, 0.025)),
    # the robot: how often its controller runs (0.1 s is the canonical setting)
    *(Setting("control_period", p, ("time.dt=0.05", f"time.control_period_s={p!r}"))
      for p in (0.05, 0.2)),
)


class Config(BaseModel):
    """What determines this study's results (stored in manifest.json)."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    controller: str = CONTROLLER
    runs: int = Field(QUICK_RUNS, ge=1, le=100_000)
    root_seed: int = Field(REPORT_SEED, ge=0)
    smoke: bool = False
    trace_h: float = Field(TRACE_H, ge=0)
    scenario: dict[str, Any]
    settings: tuple[dict[str, Any], ...]


def scenario(smoke: bool = False) -> Scenario:
    """The canonical task run to ``TIME_LIMIT_H``, or the tiny smoke task."""
    if smoke:
        return apply_overrides(Scenario(), list(SMOKE_OVERRIDES))
    return apply_overrides(Scenario(), [f"time.limit_s={TIME_LIMIT_H * 3600.0!r}"])


def _setting(d: dict) -> Setting:
    return Setting(d["factor"], float(d["value"]), tuple(d["overrides"]),
                   tuple((k, float(v)) for k, v in d["params"]))


def group_scenario(config: dict, group: str) -> Scenario:
    """The scenario of one setting (from the manifest's config)."""
    for d in config["settings"]:
        s = _setting(d)
        if s.group == group:
            return apply_overrides(build_scenario(config["scenario"]), list(s.overrides))
    raise KeyError(f"no setting {group!r} in this study")


# ---- the mechanism trace ------------------------------------------------------------

class Mechanism(NamedTuple):
    """Pick-ups and put-downs of the traced hours, classified by where they went."""

    pickups: int           # every pick-up
    from_cluster: int      # pick-ups of a puck that had a cluster-mate on the floor
    redropped_same: int    # ...put down again on a cluster holding one of those mates
    drops: int             # every put-down


def trace_mechanism(scen: Scenario, controller: str, seed: int,
                    controller_params: dict | None, hours: float,
                    chunk_s: float = TRACE_CHUNK_S) -> Mechanism:
    """Run ``hours`` of one run in chunks of ``chunk_s`` and classify its pick-ups.

    The same compiled loop as ``swarm.run``, so the run is the study's run (same
    seed, same commands). A puck whose position changed during a chunk was
    picked up; its cluster-mates are read from the labels at the chunk's start,
    and once it lies on the floor again at a chunk's end, it was re-dropped on
    the same pile if its cluster holds one of them. A chunk (1 s) is shorter
    than any pick-drop-pick cycle of the rules (a drop is followed by a 1-s
    back-off), so no pick-up is missed.
    """
    from swarm.controller import params_to_array
    from swarm.run import World, own_memory, resolve_controller, resolve_params, senses_of
    from swarm.step import STATUS_OK, compiled_advance

    ctrl = resolve_controller(controller)
    params = resolve_params(ctrl, controller_params)
    world = World(scen, seed, senses_of(ctrl))
    wp = world.wp
    memory = own_memory(ctrl.init_memory(params, world.robots.xy.shape[0]))
    cparams = params_to_array(params)
    loop = compiled_advance(wp, world.robots, world.pucks, world.obst, world.pgrid,
                            world.rgrid, world.scratch)
    pucks, events = world.pucks, world.scratch.events
    k = max(1, int(round(chunk_s / wp.dt)))
    total = int(round(hours * 3600.0 / wp.dt))
    world.label()
    labels = world.labels.copy()
    xy = pucks.xy.copy()
    mates: dict[int, np.ndarray] = {}
    from_cluster = same = 0
    step = 0
    while step < total:
        before = int(events[0] + events[1])
        step += loop(ctrl.decide, step, min(k, total - step), world.seed, wp, world.robots,
                     pucks, world.obst, world.pgrid, world.rgrid, world.scratch, memory,
                     cparams, world.mask_ones)
        if world.scratch.status[0] != STATUS_OK:
            break
        if world.pgrid.shape[2] != 0:
            world.rebuild_puck_grid()
        if int(events[0] + events[1]) == before and not mates:
            continue
        taken = np.flatnonzero(np.any(pucks.xy != xy, axis=1) & (labels >= 0))
        for q in (int(q) for q in taken if q not in mates):
            m = np.flatnonzero(labels == labels[q])
            mates[q] = m[m != q]
            from_cluster += mates[q].size > 0
        world.label()
        labels = world.labels.copy()
        for q in [q for q in mates if pucks.holder[q] < 0]:
            m = mates.pop(q)
            same += bool(m.size and np.any(labels[m] == labels[q]))
        xy[:] = pucks.xy
    return Mechanism(int(events[0]), from_cluster, same, int(events[1]))


def run_traced(scen: Scenario, controller: str, seed: int = 0,
               controller_params: dict | None = None, trace_h: float = TRACE_H) -> RunResult:
    """``swarm.run`` plus the mechanism counts of its first ``trace_h`` hours (in ``events``)."""
    import swarm

    res = swarm.run(scen, controller, seed=seed, controller_params=controller_params)
    mech = trace_mechanism(scen, controller, seed, controller_params,
                           min(trace_h, scen.time.limit_s / 3600.0))
    res.events.update({f"trace_{k}": int(v) for k, v in mech._asdict().items()})
    return res


def run_traced_smoke(scen: Scenario, controller: str, seed: int = 0,
                     controller_params: dict | None = None) -> RunResult:
    return run_traced(scen, controller, seed, controller_params, trace_h=SMOKE_TRACE_H)


def build_tasks(cfg: Config) -> list[RunTask]:
    base = build_scenario(cfg.scenario)
    settings = [_setting(d) for d in cfg.settings]
    seeds = group_seeds(cfg.root_seed, len(settings), cfg.runs)
    fn = "studies.sensitivity:run_traced_smoke" if cfg.smoke else "studies.sensitivity:run_traced"
    return [RunTask(group=s.group, index=i, seed=seeds[g][i],
                    scenario=apply_overrides(base, list(s.overrides)),
                    controller=cfg.controller, controller_params=dict(s.params) or None,
                    run_fn=fn)
            for g, s in enumerate(settings) for i in range(cfg.runs)]


def main(out: str | Path, *, runs: int | None = None, seed: int | None = None,
         smoke: bool = False, opts: _common.ExecOptions | None = None) -> Path:
    """Run the study into ``out``, then write summary.md and the plots."""
    sweep = SWEEP if not smoke else tuple(s for s in SWEEP if s.factor in ("scoop_width", "dt")
                                          and s.value in (3.0, 4.0, 0.1, 0.05))
    cfg = Config(runs=runs or (1 if smoke else QUICK_RUNS),
                 root_seed=REPORT_SEED if seed is None else seed, smoke=smoke,
                 trace_h=SMOKE_TRACE_H if smoke else TRACE_H,
                 scenario=_common.scenario_dict(scenario(smoke)),
                 settings=tuple(s._asdict() for s in sweep))
    _common.execute(STUDY, out, build_tasks(cfg), cfg.model_dump(mode="json"),
                    opts or _common.ExecOptions())
    summarize(out)
    plot(out)
    return Path(out)


# ---- summary -------------------------------------------------------------------

def _col(table: dict, name: str, rows: np.ndarray) -> np.ndarray:
    return np.asarray(table[name], dtype=float)[rows] if name in table else \
        np.full(int(rows.sum()), np.nan)


def end_phase_share(ts: dict, group: str, few: int = FEW_CLUSTERS) -> list[float]:
    """Per run of a group: share of its records with at most ``few`` clusters."""
    rows = np.asarray(ts["group"]) == group
    idx = np.asarray(ts["index"])[rows].astype(int)
    n = np.asarray(ts["n_clusters"], dtype=float)[rows]
    return [float(np.mean(n[idx == run] <= few)) for run in sorted(set(idx.tolist()))]


def per_setting(st: Any, settings: list[Setting]) -> dict[str, dict]:
    """Times, censoring, CI and mechanism shares of every setting, from the folder's tables."""
    res = st.results
    out = {}
    for s in settings:
        t, c, failed = _common.group_times(res, s.group)
        rows = (np.asarray(res["group"]) == s.group) & (np.asarray(res["status"]) == "ok")
        fc = _col(res, "events_trace_from_cluster", rows).sum()
        same = _col(res, "events_trace_redropped_same", rows).sum()
        lo, hi = stats.median_ci(t, c, CONFIDENCE)
        out[s.group] = {
            "setting": s, "t": t, "c": c, "failed": failed,
            "median": stats.quantile(t, c, 0.5), "lo": lo, "hi": hi,
            "pickups": _col(res, "events_trace_pickups", rows).sum(),
            "from_cluster": fc, "redrop_share": same / fc if fc else math.nan,
            "end_phase": float(np.mean(end_phase_share(st.timeseries, s.group)))
            if len(t) else math.nan,
        }
    return out


def summarize(out: str | Path) -> str:
    """Write summary.md from the folder's files and return its text."""
    out = Path(out)
    st = load_study(out, as_pandas=False, clusters=False)
    man = st.manifest
    cfg = man["config"]
    settings = [_setting(d) for d in cfg["settings"]]
    scen = build_scenario(cfg["scenario"])
    limit_min = scen.time.limit_s / 60.0
    table = per_setting(st, settings)
    f = _common.fmt_min
    lines = [f"# {STUDY}: why the random walk is slow", "",
             f"- controller {cfg['controller']}; runs per setting {cfg['runs']}; root seed "
             f"{cfg['root_seed']}; time limit {limit_min:.0f} min; mechanism traced over the "
             f"first {cfg['trace_h']:g} h of every run"
             + ("; SMOKE mode (tiny task, not a result)" if cfg.get("smoke") else ""),
             f"- code: {_common.code_line(man)}", "",
             "One factor at a time around the canonical setting (scoop opening 3 puck radii, "
             "cruise 0.1 m/s, puck-ahead half-angle 30°, control period and dt 0.1 s).", "",
             "| factor | value | runs | censored | median (min) | 95 % CI | pick-ups traced | "
             f"re-dropped on the same pile | time with ≤ {FEW_CLUSTERS} clusters |",
             "|---|---|---|---|---|---|---|---|---|"]
    for s in settings:
        r = table[s.group]
        share = "n/a" if math.isnan(r["redrop_share"]) else f"{r['redrop_share']:.0%}"
        end = "n/a" if math.isnan(r["end_phase"]) else f"{r['end_phase']:.0%}"
        lines.append(f"| {s.factor} | {s.value:g} | {len(r['t'])} | {int(np.sum(r['c']))} | "
                     f"{f(r['median'])} | {f(r['lo'])}–{f(r['hi'])} | {r['pickups']:.0f} | "
                     f"{share} | {end} |")
    lines += ["", "## What the numbers say", ""] + findings(table, settings) + [
        "", "Re-drop share: of the pick-ups of a puck that had a cluster-mate on the floor, "
        "the share put down again on a cluster holding one of those mates. End-phase share: "
        f"records (one a minute) with at most {FEW_CLUSTERS} clusters, over each run until it "
        "ended, averaged over runs.", "", _common.CENSORING_NOTE, "",
        "Figures: sensitivity.png (median time per factor), mechanism.png", ""]
    text = "\n".join(lines)
    (out / "summary.md").write_text(text, encoding="utf-8")
    return text


def findings(table: dict[str, dict], settings: list[Setting]) -> list[str]:
    """One line per factor: how the median time and the re-drop share move along it."""
    lines = []
    for factor, (label, _) in FACTORS.items():
        rows = [table[s.group] for s in settings if s.factor == factor]
        if len(rows) < 2:
            continue
        parts = [f"{r['setting'].value:g}: {_common.fmt_min(r['median'])} min"
                 + ("" if math.isnan(r["redrop_share"])
                    else f" ({r['redrop_share']:.0%} re-dropped)") for r in rows]
        lines.append(f"- {label}: " + "; ".join(parts))
    shares = [r["redrop_share"] for r in table.values() if not math.isnan(r["redrop_share"])]
    ends = [r["end_phase"] for r in table.values() if not math.isnan(r["end_phase"])]
    if shares:
        lines.append(f"- over all settings, {min(shares):.0%}–{max(shares):.0%} of the pick-ups "
                     "from a cluster went back onto the same pile")
    if ends:
        lines.append(f"- runs spent {min(ends):.0%}–{max(ends):.0%} of their time with at most "
                     f"{FEW_CLUSTERS} clusters left")
    return lines


def plot(out: str | Path) -> list[Path]:
    """Draw the study's figures from its files (``swarm plot DIR``)."""
    out = Path(out)
    st = load_study(out, as_pandas=False, clusters=False)
    cfg = st.manifest["config"]
    settings = [_setting(d) for d in cfg["settings"]]
    scen = build_scenario(cfg["scenario"])
    limit = scen.time.limit_s / 60.0
    table = per_setting(st, settings)
    factors = [fa for fa in FACTORS if any(s.factor == fa for s in settings)]
    plt = plots._plt()
    fig, axes = plt.subplots(1, len(factors), figsize=(3.4 * len(factors), 3.4),
                             constrained_layout=True, squeeze=False)
    for ax, fa in zip(axes[0], factors, strict=True):
        rows = [table[s.group] for s in settings if s.factor == fa]
        x = np.array([r["setting"].value for r in rows])
        med = np.array([min(r["median"], limit) for r in rows])
        lo = np.array([min(r["lo"], limit) if math.isfinite(r["lo"]) else np.nan for r in rows])
        hi = np.array([min(r["hi"], limit) for r in rows])
        for r in rows:
            pts = np.where(r["c"], limit, r["t"])
            ax.scatter(np.full(len(pts), r["setting"].value), pts / 60.0, s=8, color="grey",
                       alpha=0.5)
        ax.errorbar(x, med / 60.0, yerr=[(med - np.nan_to_num(lo, nan=med)) / 60.0,
                                         (hi - med) / 60.0],
                    fmt="o-", color=plots.colour(0), capsize=3, label="median, 95 % CI")
        ax.axhline(limit / 60.0, color="grey", ls=":", lw=1, label="time limit")
        ax.axvline(FACTORS[fa][1], color=plots.colour(2), ls="--", lw=0.8, label="canonical")
        ax.set_xlabel(FACTORS[fa][0])
        ax.set_ylabel("time to one cluster (h)")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    fig.suptitle("random_walk: time to one cluster, one factor at a time")
    p1 = plots._save(fig, out / "sensitivity.png")
    labels = [f"{s.factor}\n{s.value:g}" for s in settings]
    p2 = plots.plot_bars(labels, {
        "re-dropped on the same pile": [table[s.group]["redrop_share"] for s in settings],
        f"time with ≤ {FEW_CLUSTERS} clusters": [table[s.group]["end_phase"] for s in settings],
    }, out / "mechanism.png", ylabel="share", title="random_walk: mechanism per setting")
    return [p1, p2]


if __name__ == "__main__":
    raise SystemExit(_common.cli(sys.modules[__name__], STUDY))
