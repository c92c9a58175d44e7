"""Which of the five controllers gathers the pucks into one cluster fastest?

Question. On the canonical task (docs/models.md §0: 1.5 m arena, 49 pucks on a 7 × 7
grid, 2 robots), how long does each controller of docs/models.md take until every
puck lies in one cluster and none is held?

Time limit. The chapter runs every experiment until the pucks form one cluster;
a limit exists only to bound a run. The scenario's default of 8 simulated hours
censors every random_walk run (it gathers in about a day and a half: median
34.5 h on tuning seeds, 19 of 20 within 4 days), which would leave method 1
without a single time to compare. The study therefore runs to
``TIME_LIMIT_H`` = 96 simulated hours and also reports, per controller, how
many runs finished within the default 8 hours.

Claims checked (docs/studies.md, "Claims"):

1. methods 4 and 5 (immune_amygdala, immune_amygdala_advisor) reach a single
   cluster faster than methods 1–3 [seed];
2. concentration sensing (2) is faster than the random walk (1) [seed, lit];
3. clustering passes through three phases: many small clusters; a few grow
   fast; a few large ones compete until one is left [seed, Fig. 12].

Method. ``runs`` independent runs per controller; every controller draws its
run seeds from its own stream of one root seed (``swarm.replicates.
group_seeds``). Parameters were tuned on runs from ``TUNING_SEED`` and are
reported on ``REPORT_SEED``. Times are compared with two-sided Mann–Whitney U
tests, Holm-corrected over all ten pairs; a claim is SUPPORTED only when every
comparison it needs is significant at alpha = 0.05 in the claimed direction.
Censored runs are kept (see ``docs/studies.md``). The phase claim uses the
thresholds of ``swarm.stats.PhaseCriteria`` on every record's cluster sizes.

Run: ``swarm study compare_controllers --runs 30`` (the chapter's protocol),
or without ``--runs`` for the quick start.
"""

from __future__ import annotations

import sys
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from studies import _common
from swarm import plots, stats
from swarm.replicates import RunTask, group_seeds, trace_path
from swarm.results import iter_run_clusters, load_study
from swarm.scenario import Scenario, apply_overrides, build_scenario, puck_layout_points
from swarm.study import ExecOptions, check_params

STUDY = "compare_controllers"
METHODS = ("random_walk", "concentration", "immune", "immune_amygdala",
           "immune_amygdala_advisor")
BASELINE = "random_walk"
FAST = ("immune_amygdala", "immune_amygdala_advisor")   # methods 4 and 5
SLOW = ("random_walk", "concentration", "immune")        # methods 1-3
TUNING_SEED = 1           # root seed the controllers were tuned on (never reported)
REPORT_SEED = 2008        # root seed of the reported runs
QUICK_RUNS = 10           # runs per method of the quick start (about a minute here)
PROTOCOL_RUNS = 30        # runs per method in the chapter's protocol [seed]
TRACED_RUNS = 1           # runs per method whose full records are kept (for snapshots)

TIME_LIMIT_H = 96.0       # h, the study's cut-off: random_walk is rarely censored [default]
DEFAULT_LIMIT_H = 8.0     # h, the scenario's default time limit, reported alongside

#: The smoke task: 9 pucks in a 0.6 m arena, 5 simulated minutes.
SMOKE_OVERRIDES = ("arena.width=0.6", "arena.height=0.6", "pucks.grid_rows=3",
                   "pucks.grid_cols=3", "time.limit_s=300.0", "time.record_every_s=30.0")


class Config(BaseModel):
    """What determines this study's results (stored in manifest.json)."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    controllers: tuple[str, ...] = Field(METHODS, min_length=1)
    runs: int = Field(QUICK_RUNS, ge=1, le=100_000)
    root_seed: int = Field(REPORT_SEED, ge=0)
    smoke: bool = False
    scenario: dict[str, Any]
    controller_params: dict[str, dict[str, float]] = {}


def scenario(smoke: bool = False) -> Scenario:
    """The canonical task (docs/models.md §0) run to ``TIME_LIMIT_H``, or the tiny smoke task."""
    scen = Scenario()
    if smoke:
        return apply_overrides(scen, list(SMOKE_OVERRIDES))
    return apply_overrides(scen, [f"time.limit_s={TIME_LIMIT_H * 3600.0!r}"])


def group_scenario(config: dict, group: str) -> Scenario:
    """The scenario every group of this study ran (from the manifest's config)."""
    return build_scenario(config["scenario"])


def build_tasks(cfg: Config, run_fn: str = "swarm:run") -> list[RunTask]:
    scen = build_scenario(cfg.scenario)
    seeds = group_seeds(cfg.root_seed, len(cfg.controllers), cfg.runs)
    return [RunTask(group=name, index=i, seed=seeds[g][i], scenario=scen, controller=name,
                    controller_params=cfg.controller_params.get(name) or None, run_fn=run_fn,
                    keep_trace=i < TRACED_RUNS)
            for g, name in enumerate(cfg.controllers) for i in range(cfg.runs)]


def main(out: str | Path, *, runs: int | None = None, seed: int | None = None,
         smoke: bool = False, opts: ExecOptions | None = None,
         controllers: Sequence[str] | None = None, overrides: Sequence[str] = (),
         params: Mapping[str, Mapping[str, float]] | None = None,
         run_fn: str = "swarm:run") -> Path:
    """Run the study into ``out``, then write summary.md and the plots.

    controllers: the controllers to compare (default ``METHODS``); overrides:
    ``section.key=value`` applied to the study's scenario; params: controller
    parameter overrides, ``{controller: {name: value}}``.
    """
    names = tuple(controllers or METHODS)
    scen = apply_overrides(scenario(smoke), list(overrides))
    cfg = Config(controllers=names, runs=runs or (2 if smoke else QUICK_RUNS),
                 root_seed=REPORT_SEED if seed is None else seed, smoke=smoke,
                 scenario=_common.scenario_dict(scen),
                 controller_params=check_params(params, names))
    opts = opts or ExecOptions()
    _common.execute(STUDY, out, build_tasks(cfg, run_fn), cfg.model_dump(mode="json"), opts,
                    extra={"choices": {"controllers": list(names), "set": list(overrides),
                                       "param": cfg.controller_params}})
    summarize(out)
    plot(out)
    return Path(out)


# ---- summary -------------------------------------------------------------------------

def _n_pucks(scen: Scenario) -> int:
    pts = puck_layout_points(scen)
    return scen.pucks.count if pts is None else len(pts)


def phase_table(out: Path, groups: tuple[str, ...], n_pucks: int,
                criteria: stats.PhaseCriteria = stats.DEFAULT_PHASES) -> dict:
    """Per group: completed runs, runs showing I → II → III → one cluster, phase times (min)."""
    import csv

    held: dict[tuple[str, int], list[int]] = {}
    with open(out / "timeseries.csv", encoding="utf-8", newline="") as fh:
        for row in csv.DictReader(fh):
            held.setdefault((row["group"], int(row["index"])), []).append(int(row["n_held"]))
    table = {g: {"completed": 0, "three_phases": 0, "t_ii": [], "t_iii": [], "t_end": []}
             for g in groups}
    for g, i, times, sizes in iter_run_clusters(out / "clusters.jsonl"):
        ph = stats.cluster_phases(sizes, n_pucks, held[(g, i)], criteria)
        if g not in table or ph.end < 0:
            continue
        entry = table[g]
        entry["completed"] += 1
        entry["three_phases"] += int(ph.complete)
        if ph.complete:
            entry["t_ii"].append(times[ph.ii] / 60)
            entry["t_iii"].append(times[ph.iii] / 60)
            entry["t_end"].append(times[ph.end] / 60)
    return table


PHASE_MAJORITY = 2 / 3   # share of completed runs that must show the phases [default]


def summarize(out: str | Path) -> str:
    """Write summary.md from the folder's files and return its text."""
    out = Path(out)
    st = load_study(out, as_pandas=False, clusters=False)
    man, res = st.manifest, st.results
    cfg = man["config"]
    scen = build_scenario(cfg["scenario"])
    groups = tuple(man["groups"])
    limit_min = scen.time.limit_s / 60
    lines = [f"# {STUDY}: time to a single cluster, {len(groups)} controllers", ""]
    lines += [f"- runs per controller: {cfg['runs']}; root seed {cfg['root_seed']} "
              f"(tuning seed {TUNING_SEED} is never reported); time limit "
              f"{limit_min:.0f} min; robots {scen.robots.count}; pucks {_n_pucks(scen)}"
              + ("; SMOKE mode (tiny task, not a result)" if cfg.get("smoke") else ""),
              f"- code: {_common.code_line(man)}", ""]
    lines += ["## Foraging time (min)", ""]
    rows, desc = _common.describe_rows(res, groups, limit_min,
                                       BASELINE if BASELINE in groups else None)
    lines += rows + ["", _common.CENSORING_NOTE, ""]
    lines += within_rows(res, groups, limit_min)
    lines += ["## Pairwise Mann–Whitney U tests (two-sided, Holm over all pairs)", ""]
    prow, tests = _common.pairwise_rows(res, groups)
    lines += prow + [""]

    lines += ["## The chapter's claims", ""]
    pairs = [{"fast": f, "slow": s, **tests[(f, s)]} for f in FAST for s in SLOW
             if (f, s) in tests]
    v, why = _common.faster_verdict(pairs) if len(pairs) == len(FAST) * len(SLOW) else \
        (_common.NOT_SHOWN, "not every method of the claim was run")
    lines.append(f"- **Methods 4 and 5 reach one cluster faster than 1–3**: {v} — {why}")
    pair = [{"fast": "concentration", "slow": "random_walk",
             **tests[("concentration", "random_walk")]}] \
        if ("concentration", "random_walk") in tests else []
    v, why = _common.faster_verdict(pair) if pair else \
        (_common.NOT_SHOWN, "concentration or random_walk was not run")
    lines.append(f"- **Concentration sensing (2) is faster than random walk (1)**: {v} — {why}")
    n_pucks = _n_pucks(scen)
    ph = phase_table(out, groups, n_pucks)
    done = sum(p["completed"] for p in ph.values())
    shown = sum(p["three_phases"] for p in ph.values())
    crit = stats.DEFAULT_PHASES
    if done == 0:
        v, why = _common.NOT_SHOWN, "no run reached a single cluster"
    else:
        share = shown / done
        v = _common.SUPPORTED if share >= PHASE_MAJORITY else _common.NOT_SHOWN
        why = (f"{shown} of {done} completed runs ({100 * share:.0f} %) pass through I → II → "
               f"III → one cluster (needed: {100 * PHASE_MAJORITY:.0f} %)")
    lines.append(f"- **Clustering passes through three phases**: {v} — {why}")
    lines += ["", f"Phases (thresholds: a cluster is large from "
              f"{crit.large_fraction:.0%} of the pucks, 'a few' = at most {crit.few} clusters): "
              "I = no large cluster; II = a large cluster among more than 'a few'; III = at most "
              "'a few' clusters, two or more large; then one cluster.", "",
              "| group | completed runs | with the three phases | median start of II (min) | "
              "median start of III (min) | median end (min) |", "|---|---|---|---|---|---|"]
    for g in groups:
        p = ph[g]
        med = [fmt_med(p[k]) for k in ("t_ii", "t_iii", "t_end")]
        lines.append(f"| {g} | {p['completed']} | {p['three_phases']} | {med[0]} | {med[1]} | "
                     f"{med[2]} |")
    failed = [(g, int(i), e) for g, i, s, e in zip(res["group"], res["index"], res["status"],
                                                   res["error"], strict=True) if s != "ok"]
    if failed:
        lines += ["", "## Failed runs", ""] + [f"- {g}/{i}: {e}" for g, i, e in failed]
    lines += ["", "Figures: clusters_over_time.png, foraging_times.png, snapshots_<method>.png",
              ""]
    text = "\n".join(lines)
    (out / "summary.md").write_text(text, encoding="utf-8")
    return text


def within_rows(res: dict, groups: tuple[str, ...], limit_min: float) -> list[str]:
    """Runs per controller that finished within the default 8 h and within this study's limit."""
    default_min = DEFAULT_LIMIT_H * 60.0
    lines = [f"Runs that formed one cluster within the scenario's default limit "
             f"({DEFAULT_LIMIT_H:.0f} h) "
             f"and within this study's limit ({limit_min / 60:.0f} h):", "",
             f"| group | within {DEFAULT_LIMIT_H:.0f} h | within {limit_min / 60:.0f} h |",
             "|---|---|---|"]
    for g in groups:
        t = [float(x) for x, gg, st in zip(res["foraging_time_min"], res["group"],
                                           res["status"], strict=True)
             if gg == g and st == "ok"]
        done = [x for x in t if np.isfinite(x)]
        lines.append(f"| {g} | {sum(x <= default_min for x in done)} of {len(t)} | "
                     f"{len(done)} of {len(t)} |")
    return lines + [""]


def fmt_med(values: list[float]) -> str:
    return f"{float(np.median(values)):.1f}" if values else "n/a"


# ---- plots -----------------------------------------------------------------------------

def plot(out: str | Path) -> list[Path]:
    """Draw the study's figures from its files (``swarm plot DIR``)."""
    out = Path(out)
    st = load_study(out, as_pandas=False, clusters=False)
    man = st.manifest
    scen = build_scenario(man["config"]["scenario"])
    groups = tuple(man["groups"])
    paths = [
        plots.plot_clusters_over_time(st.timeseries, groups, out / "clusters_over_time.png"),
        plots.plot_time_distribution(st.results, groups, out / "foraging_times.png",
                                     limit_s=scen.time.limit_s),
    ]
    n_pucks = _n_pucks(scen)
    for g in groups:
        tp = trace_path(out, g, 0)
        if not tp.exists():
            continue
        with np.load(tp) as z:
            trace = {k: z[k] for k in z.files}
        recs, labels = snapshot_records(trace, n_pucks)
        paths.append(plots.plot_snapshots(trace, scen, recs, labels,
                                          out / f"snapshots_{g}.png",
                                          title=f"{g}, run 0"))
    return paths


def snapshot_records(trace: dict, n_pucks: int) -> tuple[list[int], list[str]]:
    """Records to show: the start, the middle of each phase found, and the last record."""
    n_rec = len(trace["time_s"])
    sizes = [np.bincount(lab[lab >= 0]).tolist() if np.any(lab >= 0) else []
             for lab in trace["puck_cluster"]]
    sizes = [[s for s in row if s > 0] for row in sizes]
    ph = stats.cluster_phases(sizes, n_pucks, trace["n_held"])
    last = ph.end if ph.end >= 0 else n_rec - 1
    recs, labels = [0], ["start"]
    bounds = [(1, ph.ii), (ph.ii, ph.iii), (ph.iii, last)]
    for name, (a, b) in zip(("phase I", "phase II", "phase III"), bounds, strict=True):
        if a >= 0 and b > a:
            recs.append((a + b) // 2)
            labels.append(name)
    if last > recs[-1]:
        recs.append(last)
        labels.append("end" if ph.end >= 0 else "time limit")
    if len(recs) < 5 and n_rec > len(recs):  # phases not all found: evenly spaced records
        recs = sorted({int(round(x)) for x in np.linspace(0, n_rec - 1, 5)})
        labels = [f"record {k}" for k in recs]
    return recs, labels


if __name__ == "__main__":
    raise SystemExit(_common.cli(sys.modules[__name__], STUDY))
