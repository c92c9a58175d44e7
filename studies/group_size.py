"""How does the time to one cluster depend on the number of robots, with Beckers' rules?

Question. With the Beckers gripper (``gripper.mode = "beckers"``: the scoop
holds up to ``threshold - 1`` pucks and leaves them when one more would enter,
then backs off and turns by a random angle [lit: Beckers, Holland & Deneubourg
1994]) and the random-walk controller, how does the time until all pucks lie
in one cluster change from 1 to 6 robots, and where is the optimum?

Claim checked (SPEC §7): with Beckers' rules, time falls from 1 to 3 robots
and rises for 4 and 5 [lit].

Method. ``runs`` independent runs per group size, every size drawing its
seeds from its own stream of the root seed. Per size: median time with a
distribution-free 95 % confidence interval (binomial order statistics;
censored runs sort last, so a censored bound shows as "> limit"). The claim
is SUPPORTED when the medians fall from 1 to 2 to 3 robots and rise from 3 to
4 to 5, and the two end comparisons (1 vs 3 and 5 vs 3 robots, Mann–Whitney U,
Holm over the two) are significant at alpha = 0.05; CONTRADICTED when either
end comparison is significant the other way; otherwise NOT SHOWN. The optimum
is the size with the smallest median.
"""

from __future__ import annotations

import math
import sys
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from pydantic import BaseModel, ConfigDict, Field

from studies import _common
from swarm import plots, stats
from swarm.replicates import RunTask, group_seeds
from swarm.results import load_study
from swarm.scenario import Scenario, apply_overrides, build_scenario
from swarm.study import ExecOptions, StudyError, check_params

STUDY = "group_size"
CONTROLLER = "random_walk"       # Beckers' robots: obstacle avoidance + random walk [lit]
SIZES = (1, 2, 3, 4, 5, 6)       # robots
CLAIM_SIZES = (1, 2, 3, 4, 5)    # the sizes the SPEC §7 claim speaks about
REPORT_SEED = 1994
QUICK_RUNS = 8                   # runs per size of the quick start (a few minutes here)
PROTOCOL_RUNS = 30
CONFIDENCE = 0.95
SMOKE_OVERRIDES = ("arena.width=0.6", "arena.height=0.6", "pucks.grid_rows=3",
                   "pucks.grid_cols=3", "time.limit_s=300.0", "time.record_every_s=30.0")


class Config(BaseModel):
    """What determines this study's results (stored in manifest.json)."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    controller: str = CONTROLLER
    sizes: tuple[int, ...] = Field(SIZES, min_length=1)
    runs: int = Field(QUICK_RUNS, ge=1, le=100_000)
    root_seed: int = Field(REPORT_SEED, ge=0)
    smoke: bool = False
    scenario: dict[str, Any]
    controller_params: dict[str, dict[str, float]] = {}


def scenario(smoke: bool = False) -> Scenario:
    """The canonical task with the Beckers gripper (threshold 3 [lit]), or the smoke task."""
    scen = apply_overrides(Scenario(), ["gripper.mode=beckers"])
    return apply_overrides(scen, list(SMOKE_OVERRIDES)) if smoke else scen


def group_name(n_robots: int) -> str:
    return f"robots_{n_robots}"


def group_scenario(config: dict, group: str) -> Scenario:
    """The scenario of one group size (from the manifest's config)."""
    n = int(group.removeprefix("robots_"))
    return apply_overrides(build_scenario(config["scenario"]), [f"robots.count={n}"])


def build_tasks(cfg: Config, run_fn: str = "swarm:run") -> list[RunTask]:
    base = build_scenario(cfg.scenario)
    seeds = group_seeds(cfg.root_seed, len(cfg.sizes), cfg.runs)
    tasks = []
    for g, n in enumerate(cfg.sizes):
        scen = apply_overrides(base, [f"robots.count={n}"])
        tasks += [RunTask(group=group_name(n), index=i, seed=seeds[g][i], scenario=scen,
                          controller=cfg.controller,
                          controller_params=cfg.controller_params.get(cfg.controller) or None,
                          run_fn=run_fn) for i in range(cfg.runs)]
    return tasks


def main(out: str | Path, *, runs: int | None = None, seed: int | None = None,
         smoke: bool = False, opts: ExecOptions | None = None,
         sizes: tuple[int, ...] | None = None, controllers: Sequence[str] | None = None,
         overrides: Sequence[str] = (), params: Mapping[str, Mapping[str, float]] | None = None,
         run_fn: str = "swarm:run") -> Path:
    """Run the study into ``out``, then write summary.md and the plots.

    controllers: one controller instead of ``CONTROLLER``; overrides:
    ``section.key=value`` applied to the scenario (not ``robots.count``, the
    study's factor); params: ``{controller: {name: value}}``.
    """
    if controllers is not None and len(controllers) != 1:
        raise StudyError(f"study {STUDY!r} runs one controller at every group size; got "
                         f"--controllers {','.join(controllers)}")
    if any(o.partition("=")[0].strip() == "robots.count" for o in overrides):
        raise StudyError(f"study {STUDY!r} sets robots.count itself (its sizes: "
                         f"{', '.join(map(str, SIZES))}); drop --set robots.count")
    controller = controllers[0] if controllers else CONTROLLER
    scen = apply_overrides(scenario(smoke), list(overrides))
    cfg = Config(controller=controller, sizes=sizes or ((1, 2, 3) if smoke else SIZES),
                 runs=runs or (2 if smoke else QUICK_RUNS),
                 root_seed=REPORT_SEED if seed is None else seed,
                 smoke=smoke, scenario=_common.scenario_dict(scen),
                 controller_params=check_params(params, (controller,)))
    _common.execute(STUDY, out, build_tasks(cfg, run_fn), cfg.model_dump(mode="json"),
                    opts or ExecOptions(),
                    extra={"choices": {"controllers": [controller], "set": list(overrides),
                                       "param": cfg.controller_params}})
    summarize(out)
    plot(out)
    return Path(out)


def _per_size(res: dict, sizes: tuple[int, ...]) -> dict[int, dict]:
    table = {}
    for n in sizes:
        t, c, failed = _common.group_times(res, group_name(n))
        lo, hi = stats.median_ci(t, c, CONFIDENCE)
        table[n] = {"t": t, "c": c, "failed": failed, "median": stats.quantile(t, c, 0.5),
                    "lo": lo, "hi": hi}
    return table


HALF = 0.5   # the progress measure: time until the largest cluster holds half the pucks


def time_to_fraction(ts: dict, group: str, n_pucks: int, limit_min: float,
                     fraction: float = HALF) -> tuple[list[float], list[bool]]:
    """Per run of a group: minutes until the largest cluster first holds ``fraction`` of
    the pucks, and whether the run never got there (censored at the limit)."""
    import numpy as np

    rows = np.asarray(ts["group"]) == group
    idx = np.asarray(ts["index"])[rows].astype(int)
    t = np.asarray(ts["time_s"], dtype=float)[rows] / 60.0
    big = np.asarray(ts["largest"], dtype=float)[rows] >= fraction * n_pucks
    times, cens = [], []
    for run in sorted(set(idx.tolist())):
        hit = t[(idx == run) & big]
        times.append(float(hit.min()) if hit.size else limit_min)
        cens.append(not hit.size)
    return times, cens


def verdict(table: dict[int, dict]) -> tuple[str, str]:
    """The SPEC §7 verdict line for the group-size claim, from the per-size numbers."""
    if any(n not in table for n in CLAIM_SIZES):
        return _common.NOT_SHOWN, "not every size from 1 to 5 robots was run"
    m = {n: table[n]["median"] for n in CLAIM_SIZES}
    shape = m[1] > m[2] > m[3] and m[3] < m[4] < m[5]
    ends = {}
    for a in (1, 5):
        ends[a] = stats.mann_whitney(table[3]["t"], table[a]["t"], table[3]["c"],
                                     table[a]["c"])
    adj = stats.holm([ends[1].p, ends[5].p])
    against = [a for a, pa in zip((1, 5), adj, strict=True)
               if ends[a].effect < 0.5 and pa < _common.ALPHA]
    agree = [a for a, pa in zip((1, 5), adj, strict=True)
             if ends[a].effect > 0.5 and pa < _common.ALPHA]
    medians = ", ".join(f"{n}: {_common.fmt_min(m[n])}" for n in CLAIM_SIZES)
    tests = "; ".join(f"3 vs {a} robots P(3 faster)={ends[a].effect:.2f}, "
                      f"p_Holm={_common.fmt_p(float(pa))}"
                      for a, pa in zip((1, 5), adj, strict=True))
    why = f"medians (min) {medians}; {tests}"
    if against:
        return _common.CONTRADICTED, f"3 robots significantly slower than " \
                                     f"{' and '.join(map(str, against))}; {why}"
    if shape and len(agree) == 2:
        return _common.SUPPORTED, why
    reason = "medians do not fall 1 → 3 and rise 3 → 5" if not shape else \
        "the end comparisons are not both significant"
    return _common.NOT_SHOWN, f"{reason}; {why}"


def summarize(out: str | Path) -> str:
    """Write summary.md from the folder's files and return its text."""
    out = Path(out)
    st = load_study(out, as_pandas=False, clusters=False)
    man, res = st.manifest, st.results
    cfg = man["config"]  # timeseries: st.timeseries (group, index, time_s, largest, ...)
    scen = build_scenario(cfg["scenario"])
    sizes = tuple(cfg["sizes"])
    limit_min = scen.time.limit_s / 60
    table = _per_size(res, sizes)
    lines = [f"# {STUDY}: time to one cluster vs number of robots (Beckers rules)", "",
             f"- controller {cfg['controller']}; gripper {scen.gripper.mode}, threshold "
             f"{scen.gripper.beckers_threshold}; runs per size {cfg['runs']}; root seed "
             f"{cfg['root_seed']}; time limit {limit_min:.0f} min"
             + ("; SMOKE mode (tiny task, not a result)" if cfg.get("smoke") else ""),
             f"- code: {_common.code_line(man)}", "",
             "## Foraging time (min)", ""]
    rows, _ = _common.describe_rows(res, [group_name(n) for n in sizes], limit_min)
    lines += rows + ["", f"Median and {CONFIDENCE:.0%} confidence interval (order statistics):",
                     "", "| robots | median | CI low | CI high |", "|---|---|---|---|"]
    for n in sizes:
        r = table[n]
        lines.append(f"| {n} | {_common.fmt_min(r['median'])} | {_common.fmt_min(r['lo'])} | "
                     f"{_common.fmt_min(r['hi'])} |")
    finite = {n: r["median"] for n, r in table.items() if math.isfinite(r["median"])}
    best = min(finite, key=lambda n: (finite[n], n)) if finite else None
    lines += ["", "## Optimum", "",
              f"- smallest median time at **{best} robots**" if best is not None else
              "- no size has a finite median (more than half the runs censored everywhere)"]
    n_pucks = scen.pucks.grid_rows * scen.pucks.grid_cols if scen.pucks.layout == "grid" \
        else len(scen.pucks.positions or []) or scen.pucks.count
    lines += ["", f"## Progress: time until the largest cluster holds {HALF:.0%} of the pucks",
              "", "A secondary measure, for when runs do not finish; it is not the SPEC "
              "claim's measure.", "", "| robots | reached | median (min) |", "|---|---|---|"]
    half = {}
    for n in sizes:
        t, c = time_to_fraction(st.timeseries, group_name(n), n_pucks, limit_min)
        half[n] = stats.quantile(t, c, 0.5)
        lines.append(f"| {n} | {len(c) - sum(c)}/{len(c)} | {_common.fmt_min(half[n])} |")
    finite_half = {n: m for n, m in half.items() if math.isfinite(m)}
    if finite_half:
        b = min(finite_half, key=lambda n: (finite_half[n], n))
        lines.append(f"\n- by this measure the fastest size is **{b} robots**")
    lines += ["", "## SPEC §7 claim", ""]
    v, why = verdict(table)
    lines.append(f"- **With Beckers' rules, time falls from 1 to 3 robots and rises for 4 and "
                 f"5**: {v} — {why}")
    lines += ["", _common.CENSORING_NOTE, "", "Figures: time_vs_group_size.png, "
              "foraging_times.png, clusters_over_time.png", ""]
    text = "\n".join(lines)
    (out / "summary.md").write_text(text, encoding="utf-8")
    return text


def plot(out: str | Path) -> list[Path]:
    """Draw the study's figures from its files (``swarm plot DIR``)."""
    out = Path(out)
    st = load_study(out, as_pandas=False, clusters=False)
    cfg = st.manifest["config"]
    scen = build_scenario(cfg["scenario"])
    sizes = tuple(cfg["sizes"])
    table = _per_size(st.results, sizes)
    limit = scen.time.limit_s / 60
    groups = [group_name(n) for n in sizes]
    pts = [[limit if c else t for t, c in zip(table[n]["t"], table[n]["c"], strict=True)]
           for n in sizes]
    return [
        plots.plot_against(sizes, [table[n]["median"] for n in sizes],
                           [table[n]["lo"] for n in sizes], [table[n]["hi"] for n in sizes],
                           out / "time_vs_group_size.png", points=pts,
                           xlabel="robots", ylabel="time to one cluster (min)",
                           title="Beckers rules: time vs group size", limit=limit),
        plots.plot_time_distribution(st.results, groups, out / "foraging_times.png",
                                     limit_s=scen.time.limit_s),
        plots.plot_clusters_over_time(st.timeseries, groups, out / "clusters_over_time.png"),
    ]


if __name__ == "__main__":
    raise SystemExit(_common.cli(sys.modules[__name__], STUDY))
