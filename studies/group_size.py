"""How does the time to one cluster depend on the number of robots, with Beckers' rules?

Question. With the Beckers gripper (``gripper.mode = "beckers"``: the scoop
holds up to ``threshold - 1`` pucks and leaves them when one more would enter,
then backs off and turns by a random angle [lit: Beckers, Holland & Deneubourg
1994]) and the random-walk controller, how does the time until all pucks lie
in one cluster change from 1 to 6 robots, and where is the optimum?

Two geometries, each a panel of the figures:

- ``beckers1994``: the shipped scenario of the 1994 experiments (81 pucks, a
  robot-wide scoop, robots large relative to the arena);
- ``canonical``: the canonical 1.5 m task (49 pucks, small robots) with the
  Beckers gripper, to show what the geometry changes.

Claim checked (docs/studies.md, "Claims"): with Beckers' rules, time falls from 1 to 3 robots
and rises for 4 and 5 [lit].

Method. ``runs`` independent runs per geometry and group size, every group
drawing its seeds from its own stream of the root seed, to ``TIME_LIMIT_H``
simulated hours. Per size: median time with a
distribution-free 95 % confidence interval (binomial order statistics;
censored runs sort last, so a censored bound shows as "> limit"). The claim
is SUPPORTED when the medians fall from 1 to 2 to 3 robots and rise from 3 to
4 to 5, and the two end comparisons (1 vs 3 and 5 vs 3 robots, Mann–Whitney U,
Holm over the two) are significant at alpha = 0.05; CONTRADICTED when either
end comparison is significant the other way; otherwise NOT SHOWN. The optimum
is the size with the smallest median. Each geometry gets its own verdict.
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
from swarm.scenario import Scenario, apply_overrides, build_scenario, load_scenario
from swarm.study import ExecOptions, StudyError, check_params

STUDY = "group_size"
CONTROLLER = "random_walk"       # Beckers' robots: obstacle avoidance + random walk [lit]
SIZES = (1, 2, 3, 4, 5, 6)       # robots
GEOMETRIES = ("beckers1994", "canonical")
TIME_LIMIT_H = 24.0              # h, the study's cut-off [default]
CLAIM_SIZES = (1, 2, 3, 4, 5)    # the sizes the claim speaks about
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
    geometries: dict[str, dict[str, Any]] = Field(min_length=1)
    controller_params: dict[str, dict[str, float]] = {}


def scenario(geometry: str, smoke: bool = False) -> Scenario:
    """One geometry with the Beckers gripper, run to ``TIME_LIMIT_H`` (or its smoke task)."""
    if geometry == "beckers1994":
        scen = named_scenario("beckers1994")
    elif geometry == "canonical":
        scen = apply_overrides(Scenario(), ["gripper.mode=beckers"])
    else:
        raise ValueError(f"unknown geometry {geometry!r}; valid: {', '.join(GEOMETRIES)}")
    if smoke:
        side = 3.0 * scen.robots.radius * 2.0 * 3.0
        return apply_overrides(scen, [f"arena.width={side!r}", f"arena.height={side!r}",
                                      "pucks.layout=grid", "pucks.grid_rows=3",
                                      "pucks.grid_cols=3", "time.limit_s=300.0",
                                      "time.record_every_s=30.0"])
    return apply_overrides(scen, [f"time.limit_s={TIME_LIMIT_H * 3600.0!r}"])


def named_scenario(name: str) -> Scenario:
    """A scenario shipped with ``swarm`` (``swarm/scenarios/<name>.toml``)."""
    from importlib import resources

    return load_scenario(str(resources.files("swarm") / "scenarios" / f"{name}.toml"))


def group_name(geometry: str, n_robots: int) -> str:
    return f"{geometry}_robots_{n_robots}"


def parse_group(group: str) -> tuple[str, int]:
    """(geometry, robots) of a group name."""
    geometry, _, n = group.rpartition("_robots_")
    return geometry, int(n)


def group_scenario(config: dict, group: str) -> Scenario:
    """The scenario of one group (from the manifest's config)."""
    geometry, n = parse_group(group)
    return apply_overrides(build_scenario(config["geometries"][geometry]),
                           [f"robots.count={n}"])


def build_tasks(cfg: Config, run_fn: str = "swarm:run") -> list[RunTask]:
    groups = [(geo, n) for geo in cfg.geometries for n in cfg.sizes]
    seeds = group_seeds(cfg.root_seed, len(groups), cfg.runs)
    tasks = []
    for g, (geo, n) in enumerate(groups):
        scen = apply_overrides(build_scenario(cfg.geometries[geo]), [f"robots.count={n}"])
        tasks += [RunTask(group=group_name(geo, n), index=i, seed=seeds[g][i], scenario=scen,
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
    cfg = Config(controller=controller, sizes=sizes or ((1, 2, 3) if smoke else SIZES),
                 runs=runs or (2 if smoke else QUICK_RUNS),
                 root_seed=REPORT_SEED if seed is None else seed, smoke=smoke,
                 geometries={g: _common.scenario_dict(apply_overrides(scenario(g, smoke),
                                                                      list(overrides)))
                             for g in GEOMETRIES},
                 controller_params=check_params(params, (controller,)))
    _common.execute(STUDY, out, build_tasks(cfg, run_fn), cfg.model_dump(mode="json"),
                    opts or ExecOptions(),
                    extra={"choices": {"controllers": [controller], "set": list(overrides),
                                       "param": cfg.controller_params}})
    summarize(out)
    plot(out)
    return Path(out)


def _per_size(res: dict, geometry: str, sizes: tuple[int, ...]) -> dict[int, dict]:
    table = {}
    for n in sizes:
        t, c, failed = _common.group_times(res, group_name(geometry, n))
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
    """The verdict line for the group-size claim, from the per-size numbers."""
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


def n_pucks_of(scen: Scenario) -> int:
    if scen.pucks.layout == "grid":
        return scen.pucks.grid_rows * scen.pucks.grid_cols
    return len(scen.pucks.positions or []) if scen.pucks.layout == "custom" else scen.pucks.count


def _geometry_section(st: Any, geometry: str, scen: Scenario, sizes: tuple[int, ...]
                      ) -> list[str]:
    res = st.results
    limit_min = scen.time.limit_s / 60
    table = _per_size(res, geometry, sizes)
    side = f"{scen.arena.width:g} × {scen.arena.height:g} m"
    lines = [f"## Geometry `{geometry}`", "",
             f"- arena {side}, {n_pucks_of(scen)} pucks, robot diameter "
             f"{2 * scen.robots.radius:g} m, scoop opening {_scoop_text(scen)}, threshold "
             f"{scen.gripper.beckers_threshold}; time limit {limit_min:.0f} min", "",
             "### Foraging time (min)", ""]
    rows, _ = _common.describe_rows(res, [group_name(geometry, n) for n in sizes], limit_min)
    lines += rows + ["", f"Median and {CONFIDENCE:.0%} confidence interval (order statistics):",
                     "", "| robots | median | CI low | CI high |", "|---|---|---|---|"]
    for n in sizes:
        r = table[n]
        lines.append(f"| {n} | {_common.fmt_min(r['median'])} | {_common.fmt_min(r['lo'])} | "
                     f"{_common.fmt_min(r['hi'])} |")
    finite = {n: r["median"] for n, r in table.items() if math.isfinite(r["median"])}
    best = min(finite, key=lambda n: (finite[n], n)) if finite else None
    lines += ["", f"- smallest median time at **{best} robots**" if best is not None else
              "- no size has a finite median (more than half the runs censored everywhere)"]
    lines += ["", f"### Progress: time until the largest cluster holds {HALF:.0%} of the pucks",
              "", "A secondary measure, for when runs do not finish; it is not the claim's "
              "measure.", "", "| robots | reached | median (min) |", "|---|---|---|"]
    half = {}
    for n in sizes:
        t, c = time_to_fraction(st.timeseries, group_name(geometry, n), n_pucks_of(scen),
                                limit_min)
        half[n] = stats.quantile(t, c, 0.5)
        lines.append(f"| {n} | {len(c) - sum(c)}/{len(c)} | {_common.fmt_min(half[n])} |")
    finite_half = {n: m for n, m in half.items() if math.isfinite(m)}
    if finite_half:
        b = min(finite_half, key=lambda n: (finite_half[n], n))
        lines.append(f"\n- by this measure the fastest size is **{b} robots**")
    v, why = verdict(table)
    lines += ["", f"- **Claim: with Beckers' rules, time falls from 1 to 3 robots and rises for "
                  f"4 and 5** ({geometry}): {v} — {why}", ""]
    return lines


def _scoop_text(scen: Scenario) -> str:
    g = scen.gripper
    for name, unit in (("scoop_width", "m"), ("scoop_width_radii", "puck radii")):
        if hasattr(g, name) and getattr(g, name) is not None:
            return f"{getattr(g, name):g} {unit}"
    return "default"


def summarize(out: str | Path) -> str:
    """Write summary.md from the folder's files and return its text."""
    out = Path(out)
    st = load_study(out, as_pandas=False, clusters=False)
    man = st.manifest
    cfg = man["config"]
    sizes = tuple(cfg["sizes"])
    lines = [f"# {STUDY}: time to one cluster vs number of robots (Beckers rules)", "",
             f"- controller {cfg['controller']}; runs per size {cfg['runs']}; root seed "
             f"{cfg['root_seed']}; geometries {', '.join(cfg['geometries'])}"
             + ("; SMOKE mode (tiny task, not a result)" if cfg.get("smoke") else ""),
             f"- code: {_common.code_line(man)}", ""]
    for geo, data in cfg["geometries"].items():
        lines += _geometry_section(st, geo, build_scenario(data), sizes)
    lines += [_common.CENSORING_NOTE, "", "Figures: time_vs_group_size.png, "
              "foraging_times.png, clusters_over_time_<geometry>.png", ""]
    text = "\n".join(lines)
    (out / "summary.md").write_text(text, encoding="utf-8")
    return text


def plot(out: str | Path) -> list[Path]:
    """Draw the study's figures from its files (``swarm plot DIR``)."""
    import numpy as np

    out = Path(out)
    st = load_study(out, as_pandas=False, clusters=False)
    cfg = st.manifest["config"]
    sizes = tuple(cfg["sizes"])
    geos = list(cfg["geometries"])
    plt = plots._plt()
    fig, axes = plt.subplots(1, len(geos), figsize=(5.2 * len(geos), 4.0),
                             constrained_layout=True, squeeze=False)
    for ax, geo in zip(axes[0], geos, strict=True):
        scen = build_scenario(cfg["geometries"][geo])
        limit = scen.time.limit_s / 60
        table = _per_size(st.results, geo, sizes)
        x = np.asarray(sizes, dtype=float)
        med = np.array([min(table[n]["median"], limit) for n in sizes])
        lo = np.array([min(table[n]["lo"], limit) if math.isfinite(table[n]["lo"]) else np.nan
                       for n in sizes])
        hi = np.array([min(table[n]["hi"], limit) if not math.isnan(table[n]["hi"]) else np.nan
                       for n in sizes])
        for n in sizes:
            pts = np.where(table[n]["c"], limit, table[n]["t"])
            ax.scatter(np.full(len(pts), n) + np.linspace(-0.12, 0.12, max(1, len(pts)))[
                :len(pts)], pts / 60.0, s=8, color="grey", alpha=0.5)
        ax.errorbar(x, med / 60.0, yerr=[np.nan_to_num((med - lo) / 60.0),
                                         np.nan_to_num((hi - med) / 60.0)],
                    fmt="o-", color=plots.colour(0), capsize=4, lw=1.8,
                    label="median, 95 % CI (runs: grey)")
        ax.axhline(limit / 60.0, color="grey", ls=":", lw=1, label="time limit (censored)")
        ax.set_xticks(x)
        ax.set_xlabel("robots")
        ax.set_ylabel("time to one cluster (h)")
        ax.set_title(f"{geo}: {n_pucks_of(scen)} pucks, "
                     f"{scen.arena.width:g} m arena")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    fig.suptitle("Beckers rules: time to one cluster vs group size")
    paths = [plots._save(fig, out / "time_vs_group_size.png")]
    groups = [group_name(g, n) for g in geos for n in sizes]
    limit_s = max(build_scenario(d).time.limit_s for d in cfg["geometries"].values())
    paths.append(plots.plot_time_distribution(st.results, groups, out / "foraging_times.png",
                                              limit_s=limit_s))
    for geo in geos:    # one figure per geometry: six curves each stay readable
        paths.append(plots.plot_clusters_over_time(
            st.timeseries, [group_name(geo, n) for n in sizes],
            out / f"clusters_over_time_{geo}.png"))
    return paths


if __name__ == "__main__":
    raise SystemExit(_common.cli(sys.modules[__name__], STUDY))
