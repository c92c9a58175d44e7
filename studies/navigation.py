"""Does the artificial amygdala help an immune-network robot reach a goal past obstacles?

Question (docs/models.md §6, the chapter's Fig. 9-11). One robot must reach a goal point
in three environments: scattered obstacles, a wall with a gap, and a U-shaped
trap facing the start. Compared navigators: ``immune`` and ``immune_amygdala``.
Per run: reached or not within the time limit, time to the goal, path length
and minimum clearance (closest approach of the robot's body to a wall or an
obstacle).

Method. 30 runs [seed] per environment and navigator, seeds from one root
seed, every (environment, navigator) pair with its own seed stream. The engine
measures path length and clearance every step; the pose is recorded every
``RECORD_EVERY_S`` for the trajectory plots. A run that does not reach the goal is censored at the
limit: its time ranks above every successful run (Mann–Whitney U), and path
length and clearance are summarised over successful runs only. Success rates
are compared with Fisher's exact test. There is no claim for
navigation; the summary states which navigator does better where the test is
significant (alpha = 0.05, Holm over the environments).
"""

from __future__ import annotations

import math
import sys
from collections.abc import Mapping, Sequence
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from studies import _common
from swarm import plots, stats
from swarm.replicates import RunTask, group_seeds, trace_path
from swarm.results import load_study
from swarm.scenario import Scenario, apply_overrides, build_scenario, load_scenario
from swarm.study import ExecOptions, check_params

STUDY = "navigation"
ENVIRONMENTS = ("nav_scattered", "nav_wall_gap", "nav_u_trap")  # swarm/scenarios/<name>.toml
NAVIGATORS = ("immune", "immune_amygdala")
PROTOCOL_RUNS = 30          # per environment and navigator [seed]
QUICK_RUNS = 10
REPORT_SEED = 2009
RECORD_EVERY_S = 1.0        # s, pose record interval of the trajectory plots [default]

#: The smoke world: one robot, one obstacle, a goal 0.5 m away, 20 simulated seconds.
SMOKE_SCENARIO = {
    "name": "nav_smoke", "arena": {"width": 0.8, "height": 0.8},
    "robots": {"count": 1, "start_poses": [[0.15, 0.4, 0.0]]},
    "pucks": {"layout": "custom", "positions": []},
    "time": {"limit_s": 20.0, "record_every_s": 1.0},
    "goal": {"x": 0.65, "y": 0.4, "radius": 0.05},
    "obstacles": [{"kind": "circle", "x": 0.4, "y": 0.4, "radius": 0.06}],
}


class Config(BaseModel):
    """What determines this study's results (stored in manifest.json)."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    environments: dict[str, dict[str, Any]] = Field(min_length=1)   # name -> scenario
    navigators: tuple[str, ...] = Field(NAVIGATORS, min_length=1)
    runs: int = Field(QUICK_RUNS, ge=1, le=100_000)
    root_seed: int = Field(REPORT_SEED, ge=0)
    smoke: bool = False
    controller_params: dict[str, dict[str, float]] = {}


def environment(name: str) -> Scenario:
    """A navigation environment shipped with ``swarm`` (``swarm/scenarios/<name>.toml``)."""
    path = resources.files("swarm") / "scenarios" / f"{name}.toml"
    if not path.is_file():
        raise FileNotFoundError(f"navigation environment {name!r} not found at {path}")
    scen = load_scenario(str(path))
    if scen.goal is None:
        raise ValueError(f"{name}: a navigation environment needs a [goal]")
    return apply_overrides(scen, [f"time.record_every_s={RECORD_EVERY_S}"])


def group_name(env: str, nav: str) -> str:
    return f"{env}-{nav}"


def group_scenario(config: dict, group: str) -> Scenario:
    """The environment of ``<environment>-<navigator>`` (from the manifest's config)."""
    return build_scenario(config["environments"][group.rsplit("-", 1)[0]])


def build_tasks(cfg: Config, run_fn: str = "swarm:run") -> list[RunTask]:
    pairs = [(e, n) for e in cfg.environments for n in cfg.navigators]
    seeds = group_seeds(cfg.root_seed, len(pairs), cfg.runs)
    tasks = []
    for g, (env, nav) in enumerate(pairs):
        scen = build_scenario(cfg.environments[env])
        tasks += [RunTask(group=group_name(env, nav), index=i, seed=seeds[g][i], scenario=scen,
                          controller=nav,
                          controller_params=cfg.controller_params.get(nav) or None,
                          run_fn=run_fn,
                          metrics_fn="studies.navigation:navigation_metrics", keep_trace=True)
                  for i in range(cfg.runs)]
    return tasks


def main(out: str | Path, *, runs: int | None = None, seed: int | None = None,
         smoke: bool = False, opts: ExecOptions | None = None,
         controllers: Sequence[str] | None = None, overrides: Sequence[str] = (),
         params: Mapping[str, Mapping[str, float]] | None = None,
         run_fn: str = "swarm:run") -> Path:
    """Run the study into ``out``, then write summary.md and the plots.

    controllers: the navigators (default ``NAVIGATORS``); overrides:
    ``section.key=value`` applied to every environment; params:
    ``{controller: {name: value}}``.
    """
    if smoke:
        envs = {"nav_smoke": SMOKE_SCENARIO}
    else:
        envs = {e: _common.scenario_dict(environment(e)) for e in ENVIRONMENTS}
    if overrides:
        envs = {e: _common.scenario_dict(apply_overrides(build_scenario(d), list(overrides)))
                for e, d in envs.items()}
    navigators = tuple(controllers or NAVIGATORS)
    cfg = Config(environments=envs, navigators=navigators,
                 runs=runs or (2 if smoke else QUICK_RUNS),
                 root_seed=REPORT_SEED if seed is None else seed, smoke=smoke,
                 controller_params=check_params(params, navigators))
    _common.execute(STUDY, out, build_tasks(cfg, run_fn), cfg.model_dump(mode="json"),
                    opts or ExecOptions(),
                    extra={"choices": {"controllers": list(navigators), "set": list(overrides),
                                       "param": cfg.controller_params}})
    summarize(out)
    plot(out)
    return Path(out)


# ---- per-run metrics (run in the worker) ------------------------------------------------

def clearance(xy: np.ndarray, scen: Scenario) -> np.ndarray:
    """Distance (m) from the robot's body (disc of radius R at ``xy (k, 2)``) to the
    nearest wall or obstacle surface; negative would mean overlap."""
    xy = np.asarray(xy, dtype=float).reshape(-1, 2)
    w, h = scen.arena.width, scen.arena.height
    d = np.minimum.reduce([xy[:, 0], w - xy[:, 0], xy[:, 1], h - xy[:, 1]])
    for ob in scen.obstacles:
        if ob.kind == "circle":
            dist = np.hypot(xy[:, 0] - ob.x, xy[:, 1] - ob.y) - ob.radius
        else:
            a = math.radians(ob.angle_deg)
            dx, dy = xy[:, 0] - ob.x, xy[:, 1] - ob.y
            lx = np.abs(math.cos(a) * dx + math.sin(a) * dy) - ob.width / 2
            ly = np.abs(-math.sin(a) * dx + math.cos(a) * dy) - ob.height / 2
            outside = np.hypot(np.maximum(lx, 0.0), np.maximum(ly, 0.0))
            dist = outside + np.minimum(np.maximum(lx, ly), 0.0)
        d = np.minimum(d, dist)
    return d - scen.robots.radius


def navigation_metrics(result: Any, scen: Scenario) -> dict:
    """Reached, time to goal, path length and minimum clearance of robot 0.

    The engine measures these every step (``goal_reached``, ``goal_time_s``,
    ``path_length``, ``min_clearance``); where a run function does not, they
    are measured from the records, up to the first record within the goal
    radius (the whole run if never reached), which is coarser.
    """
    rec = result.records
    xy = np.asarray(rec.robot_xy, dtype=float)[:, 0, :]
    t = np.asarray(rec.time_s, dtype=float)
    g = scen.goal
    dist = np.hypot(xy[:, 0] - g.x, xy[:, 1] - g.y)
    hit = np.flatnonzero(dist <= g.radius)
    end = int(hit[0]) if hit.size else len(t) - 1
    seg = np.hypot(np.diff(xy[:end + 1, 0]), np.diff(xy[:end + 1, 1]))
    out = {
        "reached": bool(hit.size),
        "time_to_goal_s": float(t[end]) if hit.size else math.nan,
        "path_length_m": float(seg.sum()),
        "min_clearance_m": float(clearance(xy[:end + 1], scen).min()),
        "final_goal_distance_m": float(dist[-1]),
        "per_step": False,
    }
    if hasattr(result, "goal_reached") and hasattr(result, "path_length"):
        out.update(reached=bool(result.goal_reached),
                   time_to_goal_s=float(result.goal_time_s) if result.goal_reached else math.nan,
                   path_length_m=float(np.asarray(result.path_length)[0]),
                   min_clearance_m=float(np.asarray(result.min_clearance)[0]), per_step=True)
    return out


# ---- summary and plots -------------------------------------------------------------------

def _rows(res: dict, group: str) -> dict:
    sel = (res["group"] == group) & (res["status"] == "ok")
    return {k: res[k][sel] for k in ("reached", "time_to_goal_s", "path_length_m",
                                     "min_clearance_m")}


def summarize(out: str | Path) -> str:
    """Write summary.md from the folder's files and return its text."""
    from scipy.stats import fisher_exact

    out = Path(out)
    st = load_study(out, as_pandas=False, clusters=False)
    man, res = st.manifest, st.results
    cfg = man["config"]
    envs, navs = list(cfg["environments"]), list(cfg["navigators"])
    lines = [f"# {STUDY}: reaching a goal past obstacles", "",
             f"- runs per environment and navigator: {cfg['runs']}; root seed "
             f"{cfg['root_seed']}; pose record interval "
             f"{build_scenario(cfg['environments'][envs[0]]).time.record_every_s} s"
             + ("; SMOKE mode (tiny task, not a result)" if cfg.get("smoke") else ""),
             f"- code: {_common.code_line(man)}", "",
             "| environment | navigator | runs | reached | success rate | median time to goal "
             "(s) | median path length (m) | median min clearance (m) |",
             "|---|---|---|---|---|---|---|---|"]
    for e in envs:
        limit = build_scenario(cfg["environments"][e]).time.limit_s
        for n in navs:
            r = _rows(res, group_name(e, n))
            k, m = int(r["reached"].sum()), int(r["reached"].size)
            tmed = stats.quantile(np.where(r["reached"], r["time_to_goal_s"], limit),
                                  ~r["reached"].astype(bool), 0.5) if m else math.nan
            ok = r["reached"].astype(bool)
            pl = _common.fmt_min(float(np.median(r["path_length_m"][ok]))) if k else "n/a"
            cl = f"{float(np.median(r['min_clearance_m'][ok])):.3f}" if k else "n/a"
            rate = f"{100 * k / m:.0f} %" if m else "n/a"
            lines.append(f"| {e} | {n} | {m} | {k} | {rate} | {_common.fmt_min(tmed)} | {pl} | "
                         f"{cl} |")
    lines += [""]
    if len(navs) == 2:
        a, b = navs
        ps, descr = [], []
        for e in envs:
            ra, rb = _rows(res, group_name(e, a)), _rows(res, group_name(e, b))
            ka, kb = int(ra["reached"].sum()), int(rb["reached"].sum())
            na, nb = ra["reached"].size, rb["reached"].size
            p = float(fisher_exact([[ka, na - ka], [kb, nb - kb]]).pvalue) if na and nb \
                else math.nan
            ps.append(p)
            descr.append((e, ka, na, kb, nb))
        adj = stats.holm(ps)
        lines += [f"## Success: {a} vs {b} (Fisher's exact test, Holm over environments)", ""]
        for (e, ka, na, kb, nb), p, pa in zip(descr, ps, adj, strict=True):
            if pa < _common.ALPHA:
                better = a if ka / na > kb / nb else b
                word = f"{better} succeeds significantly more often"
            else:
                word = "no significant difference in success"
            lines.append(f"- {e}: {a} {ka}/{na}, {b} {kb}/{nb}; p={_common.fmt_p(p)}, "
                         f"p_Holm={_common.fmt_p(float(pa))} → {word}")
    lines += ["", "Unreached runs are censored at the time limit (ranked last); path length "
              "and clearance are over successful runs (per-step engine measurements when "
              "the results.csv column per_step is true).", "",
              "Figures: trajectories.png, success_rate.png", ""]
    text = "\n".join(lines)
    (out / "summary.md").write_text(text, encoding="utf-8")
    return text


def plot(out: str | Path) -> list[Path]:
    """Trajectories per environment and navigator, and success rates (``swarm plot DIR``)."""
    out = Path(out)
    st = load_study(out, as_pandas=False, clusters=False)
    cfg = st.manifest["config"]
    envs, navs = list(cfg["environments"]), list(cfg["navigators"])
    panels = []
    for e in envs:
        scen = build_scenario(cfg["environments"][e])
        paths: dict[str, list[np.ndarray]] = {}
        for n in navs:
            paths[n] = []
            for i in range(cfg["runs"]):
                tp = trace_path(out, group_name(e, n), i)
                if tp.exists():
                    with np.load(tp) as z:
                        paths[n].append(z["robot_xy"][:, 0, :])
        panels.append((e, scen, paths))
    rates = {n: [float(np.mean(_rows(st.results, group_name(e, n))["reached"]))
                 if _rows(st.results, group_name(e, n))["reached"].size else math.nan
                 for e in envs] for n in navs}
    return [plots.plot_trajectories(panels, out / "trajectories.png",
                                    title="Robot paths (dot = start, star = goal)"),
            plots.plot_bars(envs, {n: [100 * v for v in r] for n, r in rates.items()},
                            out / "success_rate.png", ylabel="runs reaching the goal (%)",
                            title="Success rate")]


if __name__ == "__main__":
    raise SystemExit(_common.cli(sys.modules[__name__], STUDY))
