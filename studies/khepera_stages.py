"""Does staged evolution find valid Khepera garbage collectors more often than one stage?

Claim [seed, Téllez & Angulo 2008]: with three stages (explore; grasp; put
outside) 100 % of the runs gave a valid solution, with one stage (all 11 IHUs
evolved at once on the final fitness) 90 %, and the mean fitness was slightly
better for three stages.

Method. RUNS independent runs per protocol, ``staged`` (three stages, earlier
genes frozen), ``single`` (one stage) and ``unfrozen`` (the three stages with
earlier genes left free: shaping without freezing, which tells the two effects
apart). Every protocol gets the same evaluation budget (population x
generations x episodes; the single stage runs the sum of the stages'
generations). Run seeds derive from REPORT_ROOT and are disjoint from the
tuning seeds (TUNING_SEEDS, checked). Every evaluation averages EPISODES
episodes whose start pose, object layout, IR and wheel noise vary
(``robot.TRAIN_VARIATION``).

Validation (what is reported): every final champion (all 11 modules) runs
VALIDATION_EPISODES episodes on seeds from VALIDATION_ROOT (never used in
evolution) under the wider ``robot.HELDOUT_VARIATION`` (columns
``heldout_*``) and as many episodes twice as long (``heldout_long_*``). Every
stage champion of the staged protocols is also validated on its own stage
task (``heldout_s{k}_*``). A run is **valid** when its champion puts at least
one object outside in at least VALID_SHARE of the held-out episodes.

Reported: valid share per protocol with Fisher's exact test, risk difference
and odds ratio; held-out fitness compared by Mann-Whitney U with the
probability of superiority A = P(X > Y) + P(X = Y)/2; best-fitness curves
(median, bootstrap 95 % band of the median over runs) against evaluations and
against simulated seconds; and the verdict on the claim, computed from
results.csv (``verdict``).

Run: ``python -m studies.khepera_stages OUT [--runs 30] [--workers 2] [--resume]``;
``--analyse`` re-makes the tables and plots from OUT/results.csv and the logs.
"""

from __future__ import annotations

import argparse
import csv
import json
import platform
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from legged.evolve import RunSpec, evolve_batch, run_dir
from legged.ga import GAParams
from legged.khepera import robot as khepera
from legged.khepera.params import KheperaParams
from legged.stages import active_modules
from legged.validate import heldout_seeds, validate
from swarm.kernels.rng import derive_seeds

PROTOCOLS = ("staged", "single", "unfrozen")
COLOURS = {"staged": "tab:blue", "single": "tab:red", "unfrozen": "tab:green"}
RUNS = 30                                # runs per protocol [seed: the chapter's protocol]
GENERATIONS = (15, 15, 20)               # per stage; single stage gets 50 [default]
EPISODES = 2                             # episodes per fitness evaluation [default]
WORLD = KheperaParams(steps=300)         # 30 s episodes
# the one documented reduction, the same for every protocol: population 50 instead of
# the default 100 (the machine is shared; the full size did not fit the time available)
GA = GAParams(pop_size=50)
VALIDATION_EPISODES = 10
VALID_SHARE = 0.5                        # >= 1 object outside in >= this share of episodes
REPORT_ROOT = 2008                       # root seed of the reported runs
TUNING_SEEDS = (11, 12)                  # run seeds looked at while tuning
VALIDATION_ROOT = 7_000_000              # root seed of the held-out episodes
BOOTSTRAP = 2000                         # resamples for the bands of the median curves
ALPHA = 0.05
CLAIM = ("three stages: 100 % valid vs 90 % for one stage, slightly better mean "
         "fitness [seed]")

SMOKE = dict(runs=2, generations=(2, 2, 2), world=KheperaParams(steps=60),
             ga=GAParams(pop_size=8), validation=2)


# ---- validation ---------------------------------------------------------------

def validate_run(protocol: str, result: dict, world: KheperaParams, generations: tuple,
                 n_val: int, regrasp_cost: float = khepera.REGRASP_COST) -> dict:
    """Held-out numbers of one run's final champion (and of its stage champions)."""
    net = khepera.build_network()
    stages = khepera.stages(protocol, generations, EPISODES, world,
                            regrasp_cost=regrasp_cost)
    seeds = heldout_seeds(VALIDATION_ROOT, n_val)
    final_task = khepera.KheperaTask("outside", world, regrasp_cost=regrasp_cost)
    active = np.ones(net.n_modules, dtype=np.bool_)
    row: dict = {}
    for prefix, variation in (("heldout", khepera.HELDOUT_VARIATION),
                              ("heldout_long", khepera.HELDOUT_LONG)):
        means, reports = validate("khepera", np.array(result["champion"]), active, final_task,
                                  seeds, variation, prefix)
        share = float(np.mean([r["outside"] >= 1 for r in reports]))
        row.update({f"{prefix}_fitness": means[f"{prefix}_fitness"],
                    f"{prefix}_outside": means[f"{prefix}_outside"],
                    f"{prefix}_share_with_outside": share,
                    f"{prefix}_valid": bool(share >= VALID_SHARE),
                    f"{prefix}_grasps": means[f"{prefix}_grasps"],
                    f"{prefix}_max_grasps": max(r["grasps"] for r in reports),
                    f"{prefix}_regrasps": float(np.mean([r["grasps"] - r["grasped"]
                                                         for r in reports])),
                    f"{prefix}_motion": means[f"{prefix}_motion"],
                    f"{prefix}_coverage": means[f"{prefix}_coverage"],
                    f"{prefix}_holding": means[f"{prefix}_holding"]})
    if len(stages) > 1:
        for k, (st, genome) in enumerate(zip(stages, result["stage_champions"],
                                             strict=True)):
            means, _ = validate("khepera", np.array(genome),
                                active_modules(net, stages, k), st.task, seeds,
                                khepera.HELDOUT_VARIATION, f"heldout_s{k + 1}")
            for key in ("fitness", "motion", "coverage", "grasps"):
                row[f"heldout_s{k + 1}_{key}"] = means[f"heldout_s{k + 1}_{key}"]
    return row


# ---- statistics -----------------------------------------------------------------

def fisher(valid_a: int, n_a: int, valid_b: int, n_b: int) -> dict:
    """Fisher's exact test of two valid counts, with risk difference and odds ratio."""
    from scipy.stats import fisher_exact

    p = float(fisher_exact([[valid_a, n_a - valid_a], [valid_b, n_b - valid_b]])[1])
    # odds ratio with the Haldane-Anscombe correction (finite with empty cells)
    odds = ((valid_a + 0.5) * (n_b - valid_b + 0.5)) / ((n_a - valid_a + 0.5)
                                                        * (valid_b + 0.5))
    return {"p": p, "risk_difference": valid_a / n_a - valid_b / n_b, "odds_ratio": odds}


def mann_whitney(x, y) -> dict:
    """Two-sided Mann-Whitney U of x vs y, A = P(X > Y) + P(X = Y) / 2."""
    from scipy.stats import mannwhitneyu

    x, y = np.asarray(x, float), np.asarray(y, float)
    if np.all(x == x[0]) and np.all(y == x[0]):
        return {"u": x.size * y.size / 2.0, "p": 1.0, "a": 0.5}
    res = mannwhitneyu(x, y, alternative="two-sided")
    return {"u": float(res.statistic), "p": float(res.pvalue),
            "a": float(res.statistic) / (x.size * y.size)}


def bootstrap_median_band(values: np.ndarray, n_boot: int = BOOTSTRAP,
                          seed: int = 0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per column: median over rows and the percentile-bootstrap 95 % band of the median."""
    values = np.asarray(values, float)
    gen = np.random.default_rng(seed)
    idx = gen.integers(0, values.shape[0], size=(n_boot, values.shape[0]))
    meds = np.median(values[idx], axis=1)                 # (n_boot, columns)
    lo, hi = np.percentile(meds, [2.5, 97.5], axis=0)
    return np.median(values, axis=0), lo, hi


def compare(rows: list[dict]) -> dict:
    """Per protocol pair (a, b): Fisher on heldout_valid, Mann-Whitney on heldout_fitness."""
    by = {p: [r for r in rows if r["protocol"] == p] for p in PROTOCOLS}
    out = {}
    for a, b in (("staged", "single"), ("staged", "unfrozen"), ("unfrozen", "single")):
        va = sum(_bool(r["heldout_valid"]) for r in by[a])
        vb = sum(_bool(r["heldout_valid"]) for r in by[b])
        out[f"{a}_vs_{b}"] = {
            "valid": fisher(va, len(by[a]), vb, len(by[b])),
            "fitness": mann_whitney([float(r["heldout_fitness"]) for r in by[a]],
                                    [float(r["heldout_fitness"]) for r in by[b]])}
    return out


def _bool(v) -> bool:
    return v if isinstance(v, bool) else str(v) == "True"


def verdict(rows: list[dict]) -> tuple[str, str]:
    """(label, sentence) for the claim, computed from the result rows.

    SUPPORTED: staged >= 95 % valid, at least the single stage's share, and a
    mean held-out fitness at least the single stage's. CONTRADICTED: the single
    stage is significantly better (Fisher on validity or Mann-Whitney on
    held-out fitness, p < ALPHA). NOT SUPPORTED: neither.
    """
    by = {p: [r for r in rows if r["protocol"] == p] for p in ("staged", "single")}
    n = {p: len(by[p]) for p in by}
    v = {p: sum(_bool(r["heldout_valid"]) for r in by[p]) for p in by}
    share = {p: v[p] / n[p] for p in by}
    fit = {p: float(np.mean([float(r["heldout_fitness"]) for r in by[p]])) for p in by}
    c = compare(rows)["staged_vs_single"]
    pv, pf, a = c["valid"]["p"], c["fitness"]["p"], c["fitness"]["a"]
    text = (f"valid (held-out): staged {v['staged']}/{n['staged']} "
            f"({100 * share['staged']:.0f} %) vs single {v['single']}/{n['single']} "
            f"({100 * share['single']:.0f} %), Fisher p = {pv:.3g}; mean held-out fitness "
            f"{fit['staged']:.3f} vs {fit['single']:.3f}, Mann-Whitney p = {pf:.3g}, "
            f"A(staged > single) = {a:.2f}.")
    if (share["single"] > share["staged"] and pv < ALPHA) or \
            (fit["single"] > fit["staged"] and pf < ALPHA):
        return "CONTRADICTED", text
    if share["staged"] >= 0.95 and share["staged"] >= share["single"] and \
            fit["staged"] >= fit["single"]:
        return "SUPPORTED", text
    return "NOT SUPPORTED", text


# ---- files ----------------------------------------------------------------------

def read_log(path: Path) -> np.ndarray:
    """log.csv of one run as an array (stage, generation, evaluations, best, mean, sd)."""
    return np.loadtxt(path / "log.csv", delimiter=",", skiprows=1, ndmin=2)


def plot_curves(logs: dict, stage_ends: list, episode_s: float, path: Path) -> None:
    """Median best fitness per generation with bootstrap 95 % bands, two x axes."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(12, 4.4), sharey=True)
    for ax, scale, label in ((axes[0], 1.0, "fitness evaluations (genome x episode)"),
                             (axes[1], episode_s, "simulated seconds in evolution")):
        for proto in PROTOCOLS:
            if not logs.get(proto):
                continue
            best = np.array([lg[:, 3] for lg in logs[proto]])
            x = logs[proto][0][:, 2] * scale
            med, lo, hi = bootstrap_median_band(best)
            ax.plot(x, med, color=COLOURS[proto], label=f"{proto} (median of {len(best)})")
            ax.fill_between(x, lo, hi, color=COLOURS[proto], alpha=0.2, lw=0)
        for e in stage_ends[:-1]:
            ax.axvline(e * scale, color="0.5", ls=":", lw=1)
        ax.set_xlabel(label)
    axes[0].set_ylabel("best fitness of the generation")
    axes[0].legend(fontsize=8)
    fig.suptitle("Khepera garbage collector: staged vs single vs unfrozen; band = bootstrap "
                 "95 % of the median\n(staged/unfrozen: stages 1-2 plot their own fitness; "
                 "dotted = stage ends)", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _git_commit() -> str:
    try:
        return subprocess.run(["git", "rev-parse", "HEAD"], capture_output=True, text=True,
                              cwd=Path(__file__).parent, check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def _fmt(p: float) -> str:
    return f"{p:.2g}" if p >= 1e-3 else f"{p:.1e}"


def write_summary(out: Path, rows: list[dict], cfg: dict) -> tuple[str, str]:
    """summary.md from the rows (the verdict is computed here, from the rows)."""
    label, text = verdict(rows)
    cmp_ = compare(rows)
    lines = ["# Khepera garbage collector: three stages vs one stage vs unfrozen stages", "",
             f"Command: `{cfg['command']}`", "",
             f"Runs per protocol: {cfg['runs']}; budget per run: {cfg['budget']} episodes "
             f"(population {cfg['pop_size']} x {cfg['generations_total']} generations x "
             f"{EPISODES} episodes; staged/unfrozen {tuple(cfg['generations'])}); episode "
             f"{cfg['steps']} steps of {cfg['dt']} s; validation: {cfg['n_val']} held-out "
             f"episodes (unseen seeds, wider noise) and {cfg['n_val']} twice as long; valid = "
             f">= 1 object outside in >= {VALID_SHARE:.0%} of the held-out episodes; a "
             f"re-grasp costs {cfg.get('regrasp_cost', khepera.REGRASP_COST):g} fitness.", "",
             "| protocol | valid (held-out) | valid (long) | held-out fitness mean / median "
             "| objects outside / episode | grasp events / episode (max) | best fitness "
             "in evolution (optimistic) |", "|---|---|---|---|---|---|---|"]
    for p in PROTOCOLS:
        rp = [r for r in rows if r["protocol"] == p]
        if not rp:
            continue
        v = sum(_bool(r["heldout_valid"]) for r in rp)
        vl = sum(_bool(r["heldout_long_valid"]) for r in rp)
        f = [float(r["heldout_fitness"]) for r in rp]
        lines.append(
            f"| {p} | {v}/{len(rp)} ({100 * v / len(rp):.0f} %) | {vl}/{len(rp)} | "
            f"{np.mean(f):.3f} / {np.median(f):.3f} | "
            f"{np.mean([float(r['heldout_outside']) for r in rp]):.2f} | "
            f"{np.mean([float(r['heldout_grasps']) for r in rp]):.1f} "
            f"({max(int(float(r['heldout_max_grasps'])) for r in rp)}) | "
            f"{np.mean([float(r['best_fitness']) for r in rp]):.3f} |")
    lines += ["", "| comparison | valid: Fisher p, risk difference, odds ratio | held-out "
              "fitness: Mann-Whitney p, A = P(first > second) |", "|---|---|---|"]
    for k, c in cmp_.items():
        lines.append(f"| {k.replace('_vs_', ' vs ')} | {_fmt(c['valid']['p'])}, "
                     f"{c['valid']['risk_difference']:+.2f}, {c['valid']['odds_ratio']:.2f} | "
                     f"{_fmt(c['fitness']['p'])}, {c['fitness']['a']:.2f} |")
    staged_s1 = [float(r.get("heldout_s1_motion", "nan")) for r in rows
                 if r["protocol"] == "staged"]
    if staged_s1 and np.all(np.isfinite(staged_s1)):
        lines += ["", f"Stage-1 (explore) champions of the staged protocol on held-out "
                  f"episodes: signed motion median {np.median(staged_s1):.2f}, "
                  f"{sum(m <= 0 for m in staged_s1)} of {len(staged_s1)} with motion <= 0."]
    lines += ["", f"Claim: {CLAIM}.", "", f"Measured: {text}", "", f"Verdict: **{label}**.",
              "", "![curves](curves.png)", ""]
    (out / "summary.md").write_text("\n".join(lines))
    return label, text


BEHAVIOUR = ("sensed", "grasped", "regrasps", "lifted", "holding", "outside", "motion",
             "coverage", "touch_share")


def behaviour(champions: list[dict], world: KheperaParams, n_val: int) -> dict:
    """Per protocol, the mean per-episode behaviour of the final champions (referee check).

    Held-out seeds and variation as in validation: objects brought into the
    gripper, grasped, re-grasped, lifted, share of steps holding, put outside,
    signed motion, coverage and share of steps touching a wall.
    """
    seeds = heldout_seeds(VALIDATION_ROOT, n_val)
    task = khepera.KheperaTask("outside", world, khepera.HELDOUT_VARIATION)
    active = np.ones(11, dtype=np.bool_)
    out: dict = {}
    for p in PROTOCOLS:
        per = []
        for ch in (c for c in champions if c["protocol"] == p):
            for s in seeds:
                e = khepera.episode(np.array(ch["genome"]), active, world, s, task.variation)
                per.append({"sensed": e.sensed, "grasped": e.grasped,
                            "regrasps": e.grasps - e.grasped, "lifted": e.lifted,
                            "holding": e.holding, "outside": e.outside, "motion": e.motion,
                            "coverage": e.coverage, "touch_share": e.touch_steps / e.steps})
        if per:
            out[p] = {k: float(np.mean([r[k] for r in per])) for k in BEHAVIOUR}
    return out


def _behaviour_lines(table: dict) -> list[str]:
    lines = ["", "Referee check: mean per held-out episode of the final champions",
             "", "| protocol | " + " | ".join(BEHAVIOUR) + " |",
             "|---|" + "---|" * len(BEHAVIOUR)]
    for p, row in table.items():
        lines.append(f"| {p} | " + " | ".join(f"{row[k]:.2f}" for k in BEHAVIOUR) + " |")
    return lines


def analyse(out: Path, rows: list[dict], cfg: dict) -> dict:
    """Curves, summary and the verdict from the rows and the run logs in ``out``."""
    logs = {p: [read_log(Path(r["out_dir"])) for r in rows if r["protocol"] == p]
            for p in PROTOCOLS}
    stage_ends = list(np.cumsum(cfg["generations"]) * cfg["pop_size"] * EPISODES)
    plot_curves(logs, stage_ends, cfg["steps"] * cfg["dt"], out / "curves.png")
    label, text = write_summary(out, rows, cfg)
    if (out / "champions.json").exists():
        table = behaviour(json.loads((out / "champions.json").read_text()), cfg["world"],
                          cfg["n_val"])
        summary = (out / "summary.md").read_text().rstrip("\n").split("\n")
        at = summary.index("![curves](curves.png)")
        summary[at:at] = _behaviour_lines(table) + [""]
        (out / "summary.md").write_text("\n".join(summary) + "\n")
        (out / "behaviour.json").write_text(json.dumps(table, indent=1) + "\n")
    return {"verdict": label, "text": text, "comparisons": compare(rows)}


def _write_rows(path: Path, rows: list[dict]) -> None:
    with open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)


def read_rows(path: Path) -> list[dict]:
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


def main(out: str | Path, smoke: bool = False, runs: int = RUNS, workers: int = 2,
         executor: str = "process", resume: bool = False, analyse_only: bool = False,
         progress: bool = True, regrasp_cost: float = khepera.REGRASP_COST) -> dict:
    """Run (or with ``analyse_only`` re-analyse) the study in ``out``; returns the summary."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    generations, world, ga, n_val = GENERATIONS, WORLD, GA, VALIDATION_EPISODES
    if smoke:
        runs, generations, world, ga, n_val = (SMOKE["runs"], SMOKE["generations"],
                                               SMOKE["world"], SMOKE["ga"],
                                               SMOKE["validation"])
        executor, progress = "serial", False
    seeds = derive_seeds(REPORT_ROOT, runs)
    if set(seeds) & set(TUNING_SEEDS):
        raise ValueError("report seeds overlap the tuning seeds")
    cfg = {"command": "python -m studies.khepera_stages " + " ".join(sys.argv[1:])
           if not smoke else f"main({str(out)!r}, smoke=True)",
           "runs": runs, "generations": list(generations),
           "generations_total": int(sum(generations)), "pop_size": int(ga.pop_size),
           "budget": int(ga.pop_size) * int(sum(generations)) * EPISODES,
           "steps": int(world.steps), "dt": float(world.dt), "n_val": n_val,
           "regrasp_cost": float(regrasp_cost),
           "world": world}
    t0 = time.perf_counter()
    if analyse_only:
        rows = read_rows(out / "results.csv")
        if (out / "manifest.json").exists():       # the command that made the runs
            made = json.loads((out / "manifest.json").read_text())
            cfg["command"] = made["command"]
            cfg["regrasp_cost"] = made.get("regrasp_cost", khepera.REGRASP_COST)
    else:
        specs = [RunSpec("khepera", p, s, str(run_dir(out / p, i)),
                         khepera.stages(p, generations, EPISODES, world,
                                        regrasp_cost=regrasp_cost))
                 for i, s in enumerate(seeds) for p in PROTOCOLS]      # interleaved
        results = evolve_batch(specs, ga, executor, workers, resume=resume,
                               progress=progress, desc="khepera runs")
        rows, champions = [], []
        for spec, r in zip(specs, results, strict=True):
            i = seeds.index(spec.seed)
            rows.append({"protocol": spec.protocol, "run": i, "seed": spec.seed,
                         "out_dir": spec.out_dir, "best_fitness": r["fitness"],
                         **validate_run(spec.protocol, r, world, generations, n_val,
                                        regrasp_cost)})
            champions.append({"protocol": spec.protocol, "run": i, "seed": spec.seed,
                              "genome": r["champion"],
                              "stage_fitness": r["stage_fitness"]})
        _write_rows(out / "results.csv", rows)
        (out / "champions.json").write_text(json.dumps(champions) + "\n")
    wall = time.perf_counter() - t0
    summary = analyse(out, rows, cfg)
    if not analyse_only:
        (out / "manifest.json").write_text(json.dumps({
            "study": "khepera_stages", "smoke": smoke,
            **{k: v for k, v in cfg.items() if k != "world"}, "workers": workers,
            "executor": executor, "seeds": seeds, "report_root": REPORT_ROOT,
            "tuning_seeds": list(TUNING_SEEDS), "validation_root": VALIDATION_ROOT,
            "validation_episodes": n_val, "episodes": EPISODES, "world": world._asdict(),
            "train_variation": khepera.TRAIN_VARIATION._asdict(),
            "heldout_variation": khepera.HELDOUT_VARIATION._asdict(),
            "heldout_long": khepera.HELDOUT_LONG._asdict(), "ga": ga._asdict(),
            "wall_time_s": wall, "git_commit": _git_commit(),
            "python": sys.version.split()[0], "numpy": np.__version__,
            "platform": platform.platform()}, indent=1) + "\n")
    summary["wall_s"] = wall
    return summary


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out")
    ap.add_argument("--runs", type=int, default=RUNS)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--smoke", action="store_true")
    ap.add_argument("--resume", action="store_true", help="continue the runs' checkpoints")
    ap.add_argument("--analyse", action="store_true",
                    help="only re-make summary and plots from OUT/results.csv")
    ap.add_argument("--regrasp-cost", type=float, default=khepera.REGRASP_COST,
                    help="fitness price of a re-grasp (default %(default)s; a sensitivity "
                         "check of the verdict)")
    a = ap.parse_args()
    s = main(a.out, smoke=a.smoke, runs=a.runs, workers=a.workers, resume=a.resume,
             analyse_only=a.analyse, regrasp_cost=a.regrasp_cost)
    print(f"Verdict: {s['verdict']}. {s['text']}")
