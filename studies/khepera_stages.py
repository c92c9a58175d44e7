"""Does staged evolution find valid Khepera garbage collectors more often than one stage?

SPEC §7 claim [seed, Téllez & Angulo 2008]: with three stages (explore; grasp;
put outside) 100 % of the runs gave a valid solution, with one stage (all 11
IHUs evolved at once on the final fitness) 90 %, and the mean fitness was
slightly better for three stages.

Method. N independent runs per protocol, each with its own seed derived from
REPORT_ROOT; both protocols get the same evaluation budget (population x
generations x episodes; the single stage runs the sum of the three stages'
generations). The final champion of every run is re-evaluated on
VALIDATION_EPISODES held-out episodes (seeds from VALIDATION_ROOT, never used
in evolution). A run is **valid** when its champion puts at least one object
outside in at least half of the validation episodes (docs/legged.md §4).
Reported: share of valid runs (with a Fisher exact test), mean and median best
fitness (recorded during evolution and on validation), best-fitness curves
against evaluations, and a verdict line.

Tuning (GA defaults, episode length, fitness weights) was done on seeds 11
and 12; the report uses REPORT_ROOT.

Run: ``python -m studies.khepera_stages OUT [--runs 30] [--workers 2]``.
"""

from __future__ import annotations

import argparse
import csv
import json
import platform
import statistics
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from legged.evolve import evolve_runs
from legged.ga import GAParams
from legged.khepera import robot as khepera
from legged.khepera.params import KheperaParams
from swarm.kernels.rng import derive_seeds

PROTOCOLS = ("staged", "single")
RUNS = 30                                # runs per protocol [seed: the chapter's protocol]
GENERATIONS = (40, 40, 60)               # per stage; single stage gets 140
EPISODES = 2                             # episodes per fitness evaluation
WORLD = KheperaParams(steps=400)         # 40 s episodes
GA = GAParams()                          # SPEC §4 defaults
VALIDATION_EPISODES = 10
VALID_SHARE = 0.5                        # >= 1 object outside in >= this share of episodes
REPORT_ROOT = 2008                       # root seed of the reported runs
VALIDATION_ROOT = 7_000_000              # root seed of the held-out episodes

SMOKE = dict(runs=2, generations=(2, 2, 2), world=KheperaParams(steps=60),
             ga=GAParams(pop_size=8), validation=2)


def validate(champion: np.ndarray, world: KheperaParams, n: int) -> dict:
    """Held-out episodes of a final champion (all 11 modules active)."""
    active = np.ones(11, dtype=np.bool_)
    eps = [khepera.episode(champion, active, world, s)
           for s in derive_seeds(VALIDATION_ROOT, n)]
    outside = [e.outside for e in eps]
    return {"val_outside_mean": float(np.mean(outside)),
            "val_fitness_mean": float(np.mean([khepera.fitness_of("outside", e)
                                               for e in eps])),
            "val_share_with_outside": float(np.mean([o >= 1 for o in outside])),
            "valid": bool(np.mean([o >= 1 for o in outside]) >= VALID_SHARE)}


def read_log(run_dir: Path) -> np.ndarray:
    """log.csv of one run as an array (stage, generation, evaluations, best, mean, sd)."""
    return np.loadtxt(run_dir / "log.csv", delimiter=",", skiprows=1, ndmin=2)


def plot_curves(logs: dict, stage_ends: list, path: Path) -> None:
    """Median and inter-quartile band of the per-generation best fitness per protocol."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7.5, 4.2))
    for proto, colour in zip(PROTOCOLS, ("tab:blue", "tab:red"), strict=True):
        best = np.array([lg[:, 3] for lg in logs[proto]])
        ev = logs[proto][0][:, 2]
        q1, med, q3 = np.percentile(best, [25, 50, 75], axis=0)
        ax.plot(ev, med, color=colour, label=f"{proto} (median of {len(best)} runs)")
        ax.fill_between(ev, q1, q3, color=colour, alpha=0.2)
    for e in stage_ends[:-1]:
        ax.axvline(e, color="0.5", ls=":", lw=1)
    ax.set_xlabel("fitness evaluations (genome x episode)")
    ax.set_ylabel("best fitness of the generation")
    ax.set_title("Khepera garbage collector: staged vs single stage\n"
                 "(staged: stages 1-2 plot their own fitness; dotted = stage ends)",
                 fontsize=9)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def verdict(share: dict, fit: dict, n: dict) -> str:
    """One line: does our measurement support the SPEC §7 claim?"""
    from scipy.stats import fisher_exact

    v_st, v_si = round(share["staged"] * n["staged"]), round(share["single"] * n["single"])
    p = fisher_exact([[v_st, n["staged"] - v_st], [v_si, n["single"] - v_si]])[1]
    head = (f"SPEC §7 claim 'three-stage 100 % valid vs 90 % single stage': we measured "
            f"{100 * share['staged']:.0f} % ({v_st}/{n['staged']}) vs "
            f"{100 * share['single']:.0f} % ({v_si}/{n['single']}), Fisher exact p = {p:.3g}; "
            f"mean validation fitness {fit['staged']:.3f} vs {fit['single']:.3f}. ")
    if share["staged"] >= 0.95 and share["single"] < share["staged"] and \
            fit["staged"] >= fit["single"]:
        return head + "Verdict: SUPPORTED (same ordering and levels)."
    if share["staged"] > share["single"] or (share["staged"] == share["single"]
                                             and fit["staged"] > fit["single"]):
        return head + ("Verdict: PARTLY supported (staged better, but not at the reported "
                       "levels).")
    return head + "Verdict: NOT supported by our measurement."


def _git_commit() -> str:
    try:
        return subprocess.run(["git", "rev-parse", "HEAD"], capture_output=True, text=True,
                              cwd=Path(__file__).parent, check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def main(out: str | Path, smoke: bool = False, runs: int = RUNS, workers: int = 2,
         executor: str = "process", resume: bool = False) -> dict:
    """Run the study into ``out``; returns the summary numbers."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    generations, world, ga, n_val = GENERATIONS, WORLD, GA, VALIDATION_EPISODES
    if smoke:
        runs, generations, world, ga, n_val = (SMOKE["runs"], SMOKE["generations"],
                                               SMOKE["world"], SMOKE["ga"],
                                               SMOKE["validation"])
        executor = "serial"
    seeds = derive_seeds(REPORT_ROOT, runs)
    t0 = time.perf_counter()
    rows, logs = [], {}
    for proto in PROTOCOLS:
        stages = khepera.stages(proto, generations, EPISODES, world)
        res = evolve_runs("khepera", proto, seeds, out / proto, ga, executor=executor,
                          workers=workers, resume=resume, stages=stages,
                          progress=not smoke)
        logs[proto] = [read_log(Path(r["out_dir"])) for r in res]
        for i, r in enumerate(res):
            rows.append({"protocol": proto, "run": i, "seed": r["seed"],
                         "best_fitness": r["fitness"],
                         **validate(np.array(r["champion"]), world, n_val)})
    wall = time.perf_counter() - t0

    with open(out / "results.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    stage_ends = list(np.cumsum(generations) * ga.pop_size * EPISODES)
    plot_curves(logs, stage_ends, out / "curves.png")

    by = {p: [r for r in rows if r["protocol"] == p] for p in PROTOCOLS}
    share = {p: float(np.mean([r["valid"] for r in by[p]])) for p in PROTOCOLS}
    n = {p: len(by[p]) for p in PROTOCOLS}
    best = {p: [r["best_fitness"] for r in by[p]] for p in PROTOCOLS}
    val = {p: [r["val_fitness_mean"] for r in by[p]] for p in PROTOCOLS}
    val_mean = {p: float(np.mean(val[p])) for p in PROTOCOLS}
    line = verdict(share, val_mean, n)
    budget = ga.pop_size * sum(generations) * EPISODES
    lines = [
        "# Khepera garbage collector: three stages vs one stage",
        "",
        f"Command: `python -m studies.khepera_stages {out} --runs {runs} --workers {workers}`"
        + (" (smoke mode)" if smoke else ""),
        "",
        f"Runs per protocol: {runs}; evaluation budget per run: {budget} episodes "
        f"(population {ga.pop_size} x {sum(generations)} generations x {EPISODES} "
        f"episodes; staged {generations}); episode {world.steps} steps of {world.dt} s; "
        f"valid = champion puts >= 1 object outside in >= {VALID_SHARE:.0%} of "
        f"{n_val} held-out episodes. Wall time {wall:.0f} s with {workers} worker(s).",
        "",
        "| protocol | valid runs | best fitness (evolution) mean / median | "
        "validation fitness mean / median | objects outside per episode (mean) |",
        "|---|---|---|---|---|",
    ]
    for p in PROTOCOLS:
        lines.append(
            f"| {p} | {100 * share[p]:.0f} % ({round(share[p] * n[p])}/{n[p]}) | "
            f"{np.mean(best[p]):.3f} / {statistics.median(best[p]):.3f} | "
            f"{val_mean[p]:.3f} / {statistics.median(val[p]):.3f} | "
            f"{np.mean([r['val_outside_mean'] for r in by[p]]):.2f} |")
    lines += ["", line, "", "![curves](curves.png)", ""]
    (out / "summary.md").write_text("\n".join(lines))
    (out / "manifest.json").write_text(json.dumps({
        "study": "khepera_stages", "smoke": smoke, "runs": runs, "workers": workers,
        "executor": executor, "seeds": seeds, "report_root": REPORT_ROOT,
        "validation_root": VALIDATION_ROOT, "validation_episodes": n_val,
        "generations": list(generations), "episodes": EPISODES, "world": world._asdict(),
        "ga": ga._asdict(), "wall_time_s": wall, "git_commit": _git_commit(),
        "python": sys.version.split()[0], "numpy": np.__version__,
        "platform": platform.platform()}, indent=1) + "\n")
    return {"share_valid": share, "mean_best": {p: float(np.mean(best[p])) for p in PROTOCOLS},
            "median_best": {p: float(statistics.median(best[p])) for p in PROTOCOLS},
            "val_mean": val_mean, "verdict": line, "wall_s": wall}


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out")
    ap.add_argument("--runs", type=int, default=RUNS)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--smoke", action="store_true")
    ap.add_argument("--resume", action="store_true")
    a = ap.parse_args()
    summary = main(a.out, smoke=a.smoke, runs=a.runs, workers=a.workers, resume=a.resume)
    print(summary["verdict"])
