"""Does staged evolution teach the planar quadruped to walk, and faster than one stage?

Claim checked (SPEC §7, Téllez & Angulo 2008 [seed]): with the four-stage
progressive design, "a walking behaviour was obtained after 37 generations
for around 87 % of the populations".

Method
------
1. N populations (30 in the chapter's protocol) evolve the 24-IHU controller
   through the four stages of ``legged.quadruped.robot.stages("staged")``
   (one joint oscillates; every joint oscillates; per joint type the four
   joints oscillate in a trot phase relationship, held in the air; the
   links between the three groups evolve on the ground, fitness = forward
   distance x phase score, 0 on a fall).
2. The same N seeds run the single-stage baseline: all 624 genes at once on
   the stage-4 fitness for as many generations as the four stages together
   (same number of evaluations).
3. A population WALKS at the first generation whose best stage-4 fitness is
   at least ``WALK_FITNESS`` (docs/quadruped.md: 0.10 m of forward travel in
   the 8 s episode at a perfect phase score, more at a lower one, never
   after a fall). Reported: share of populations walking at the end and at
   stage-4 generation 37, the generation (and evaluation count) of first
   walking, the champions' distances and phase scores.
4. The best walker is replayed from its saved ``champion.json``: gait diagram
   (joint angles, footfalls), stick-figure GIF; the replay must equal the
   recorded fitness. It is then replayed in perturbed worlds (floor friction,
   torso mass, sensor noise) to see how far it still walks.

Seeds: the protocol sizes and ``WALK_FITNESS`` were chosen while looking at
``TUNING_SEEDS`` only; reported runs use ``derive_seeds(REPORT_ROOT, N)``.

    python -m studies.quadruped_stages OUT [--populations 10] [--pop-size 30]
        [--size reduced|full] [--workers 2] [--resume] [--smoke]
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import subprocess
import time
from pathlib import Path

import numpy as np

from legged.evolve import evolve_runs, run_dir
from legged.ga import GAParams
from legged.quadruped import robot
from legged.quadruped.draw import footfalls
from swarm.kernels.rng import derive_seeds

TUNING_SEEDS = (1,)                 # looked at while choosing sizes and thresholds
REPORT_ROOT = 20080512              # root of the reported seeds
WALK_FITNESS = 0.10                 # m x phase score: "walks" (docs/quadruped.md)
FOOT_USED = 0.10                    # a foot is "used" if on the ground >= 10 % of the time
CLAIM_SHARE = 0.87                  # [seed]
CLAIM_GENERATION = 37               # [seed], stage-4 generations
DESIGNS = ("staged", "single")
PERTURBATIONS = (                   # (label, QuadrupedSpec overrides, episode seeds)
    ("nominal", (), (0,)),
    ("friction x0.5", (("ground_friction", 0.4),), (0,)),
    ("friction x1.5", (("ground_friction", 1.2),), (0,)),
    ("torso mass x0.8", (("torso_mass", 0.8),), (0,)),
    ("torso mass x1.2", (("torso_mass", 1.2),), (0,)),
    ("sensor noise 0.02", (("sensor_noise", 0.02),), (0, 1, 2, 3, 4)),
    ("sensor noise 0.05", (("sensor_noise", 0.05),), (0, 1, 2, 3, 4)),
)


def read_log(path: Path) -> np.ndarray:
    """log.csv as an array (rows, 6): stage, generation, evaluations, best, mean, sd."""
    rows = list(csv.reader(open(path)))[1:]
    return np.array([[float(v) for v in r] for r in rows]).reshape(-1, 6)


def first_walk(log: np.ndarray) -> tuple[int, int] | None:
    """(generation within the walking stage, evaluations so far) of first walking, or None."""
    last_stage = log[:, 0].max()
    walk = log[log[:, 0] == last_stage]
    hits = np.flatnonzero(walk[:, 3] >= WALK_FITNESS)
    if hits.size == 0:
        return None
    return int(walk[hits[0], 1]), int(walk[hits[0], 2])


def wilson(k: int, n: int, z: float = 1.96) -> tuple[float, float]:
    """Wilson score interval of a proportion k / n."""
    if n == 0:
        return (0.0, 1.0)
    p = k / n
    d = 1 + z * z / n
    c = (p + z * z / (2 * n)) / d
    h = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / d
    return (max(0.0, c - h), min(1.0, c + h))


def load_champion(path: Path) -> tuple[np.ndarray, np.ndarray, object, dict]:
    """Genome, active mask, stage task and raw JSON of a saved champion."""
    c = json.loads(Path(path).read_text())
    net = robot.build_network()
    active = np.array([m in c["active_modules"] for m in net.module_names])
    stage = {s.name: s for s in robot.stages(c["protocol"])}[c["stage"]]
    return np.array(c["genome"], dtype=np.float64), active, stage.task, c


def transfer(champion: Path) -> list[dict]:
    """Replay a saved champion in the perturbed worlds; distance, phase, falls."""
    genome, active, task, _ = load_champion(champion)
    rows = []
    for label, world, seeds in PERTURBATIONS:
        t = task._replace(world=tuple(world))
        reps = []
        for s in seeds:
            ep = robot.run(genome, active, t, s)
            spec = robot.task_spec(t)
            reps.append(robot.walk_report(ep, t, spec))
        rows.append({"world": label, "episodes": len(reps),
                     "distance_m": float(np.mean([r["distance"] for r in reps])),
                     "phase_score": float(np.mean([r["phase_score"] for r in reps])),
                     "fitness": float(np.mean([r["fitness"] for r in reps])),
                     "falls": int(sum(r["fell"] for r in reps)),
                     "walks": int(sum(r["fitness"] >= WALK_FITNESS for r in reps))})
    return rows


def plot_curves(out: Path, logs: dict[str, list[np.ndarray]]) -> Path:
    """Best walk fitness against evaluations, every population, both designs."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(8, 4.5))
    colours = {"staged": "#1f77b4", "single": "#d62728"}
    for design, runs in logs.items():
        for i, log in enumerate(runs):
            last = log[log[:, 0] == log[:, 0].max()]
            ax.plot(last[:, 2], np.maximum.accumulate(last[:, 3]), color=colours[design],
                    alpha=0.5, lw=1, label=design if i == 0 else None)
    ax.axhline(WALK_FITNESS, color="k", ls="--", lw=1, label="walks")
    ax.set_xlabel("evaluations (all stages)")
    ax.set_ylabel("best walk fitness (m x phase score)")
    ax.legend()
    ax.set_title("stage-4 / single-stage fitness per population")
    fig.tight_layout()
    path = out / "fitness_curves.png"
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def _git_commit() -> str:
    try:
        return subprocess.run(["git", "rev-parse", "HEAD"], capture_output=True, text=True,
                              cwd=Path(__file__).parent, check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def main(out: str | Path, smoke: bool = False, populations: int = 10, pop_size: int = 30,
         size: str = "reduced", workers: int = 2, executor: str = "process",
         resume: bool = False) -> dict:
    """Run (or resume) the study into ``out``; return the summary numbers."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    if smoke:
        populations, pop_size, size, executor, workers = 2, 6, "smoke", "serial", 1
    suffix = {"full": "", "reduced": "_reduced", "smoke": "_smoke"}[size]
    seeds = derive_seeds(REPORT_ROOT, populations)
    ga = GAParams(pop_size=pop_size)
    t0 = time.perf_counter()
    wall = {}
    for design in DESIGNS:
        t = time.perf_counter()
        evolve_runs("quadruped", design + suffix, seeds, out / design, ga=ga,
                    executor=executor, workers=workers, resume=resume)
        # evolution wall time, accumulated over interrupted/resumed calls
        wall_file = out / design / "wall_s.json"
        before = json.loads(wall_file.read_text())["wall_s"] if wall_file.exists() else 0.0
        wall[design] = before + time.perf_counter() - t
        wall_file.write_text(json.dumps({"wall_s": wall[design]}) + "\n")

    # ---- per-population results ---------------------------------------------
    rows, logs = [], {d: [] for d in DESIGNS}
    for design in DESIGNS:
        for i, seed in enumerate(seeds):
            d = run_dir(out / design, i)
            log = read_log(d / "log.csv")
            logs[design].append(log)
            genome, active, task, c = load_champion(d / "champion.json")
            ep = robot.run(genome, active, task, 0)
            rep = robot.walk_report(ep, task, robot.task_spec(task))
            stance = footfalls(ep).mean(axis=0)
            hit = first_walk(log)
            walk_stage = log[log[:, 0] == log[:, 0].max()]
            rows.append({
                "design": design, "population": i, "seed": seed,
                "walks": hit is not None,
                "walk_generation": "" if hit is None else hit[0],
                "walk_evaluations": "" if hit is None else hit[1],
                "walks_by_gen37": bool(np.any(walk_stage[walk_stage[:, 1] < CLAIM_GENERATION,
                                                         3] >= WALK_FITNESS)),
                "final_fitness": c["fitness"], "replay_fitness": rep["fitness"],
                "distance_m": rep["distance"], "phase_score": rep["phase_score"],
                "fell": rep["fell"], "evaluations": int(log[-1, 2]),
                "stance_share_LF_RF_LH_RH": " ".join(f"{v:.2f}" for v in stance),
                "feet_used": int(np.sum(stance >= FOOT_USED)),
                "walk_stage_generations": int(walk_stage.shape[0]),
            })
    with open(out / "results.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    with open(out / "timeseries.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["design", "population", "stage", "generation", "evaluations", "best",
                    "mean", "sd"])
        for design in DESIGNS:
            for i, log in enumerate(logs[design]):
                for r in log:
                    w.writerow([design, i, int(r[0]), int(r[1]), int(r[2])]
                               + [repr(float(v)) for v in r[3:]])

    # ---- the best walker: replay, pictures, transfer ------------------------------
    staged = [r for r in rows if r["design"] == "staged"]
    best = max(staged, key=lambda r: r["final_fitness"])
    best_json = run_dir(out / "staged", best["population"]) / "champion.json"
    genome, active, task, c = load_champion(best_json)
    replayed = robot.replay(genome, active, task, 0, out / "best_walker")
    identical = replayed["fitness"] == c["fitness"]
    transfer_rows = transfer(best_json)
    with open(out / "transfer.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(transfer_rows[0]))
        w.writeheader()
        w.writerows(transfer_rows)
    curves = plot_curves(out, logs)

    # ---- summary and verdict ------------------------------------------------------
    summary = {"populations": populations, "pop_size": pop_size, "size": size,
               "seeds": seeds, "walk_fitness": WALK_FITNESS, "designs": {},
               "episode_s": robot.walk_task("staged" + suffix).duration}
    for design in DESIGNS:
        rs = [r for r in rows if r["design"] == design]
        k = sum(r["walks"] for r in rs)
        k37 = sum(r["walks_by_gen37"] for r in rs)
        gens = [r["walk_generation"] for r in rs if r["walks"]]
        evals = [r["walk_evaluations"] for r in rs if r["walks"]]
        summary["designs"][design] = {
            "walk_share": k / len(rs), "walk_share_ci95": wilson(k, len(rs)),
            "walk_share_by_gen37": k37 / len(rs),
            "walk_share_by_gen37_ci95": wilson(k37, len(rs)),
            "median_walk_generation": float(np.median(gens)) if gens else None,
            "median_walk_evaluations": float(np.median(evals)) if evals else None,
            "median_distance_m": float(np.median([r["distance_m"] for r in rs])),
            "median_phase_score": float(np.median([r["phase_score"] for r in rs])),
            "falls": int(sum(r["fell"] for r in rs)),
            "four_footed_champions": int(sum(r["feet_used"] == 4 for r in rs)),
            "walk_stage_generations": rs[0]["walk_stage_generations"],
            "wall_s": wall[design]}
    s = summary["designs"]["staged"]
    lo, hi = s["walk_share_by_gen37_ci95"]
    enough = s["walk_stage_generations"] >= CLAIM_GENERATION
    if not enough:
        verdict = (f"NOT TESTED: stage 4 ran {s['walk_stage_generations']} generations, "
                   f"fewer than the claim's {CLAIM_GENERATION}.")
    elif lo <= CLAIM_SHARE <= hi:
        verdict = (f"SUPPORTED (within our precision): {100 * s['walk_share_by_gen37']:.0f} % "
                   f"of {populations} staged populations walked within {CLAIM_GENERATION} "
                   f"stage-4 generations (95 % CI {100 * lo:.0f}-{100 * hi:.0f} %, contains "
                   f"the claimed {100 * CLAIM_SHARE:.0f} %).")
    else:
        side = "more" if lo > CLAIM_SHARE else "fewer"
        verdict = (f"NOT SUPPORTED: {100 * s['walk_share_by_gen37']:.0f} % of {populations} "
                   f"staged populations walked within {CLAIM_GENERATION} stage-4 generations "
                   f"(95 % CI {100 * lo:.0f}-{100 * hi:.0f} %): {side} than the claimed "
                   f"{100 * CLAIM_SHARE:.0f} %.")
    b = summary["designs"]["single"]
    verdict += (f" Same budget, single stage: {100 * b['walk_share']:.0f} % walked (median "
                f"first walk after {b['median_walk_evaluations']} evaluations vs "
                f"{s['median_walk_evaluations']} for staged, counting all stages), so this "
                + ("run does NOT show an advantage of staging for walking."
                   if b["walk_share"] >= s["walk_share"] else
                   "run shows staging walking more often."))
    best_stance = next(r["stance_share_LF_RF_LH_RH"] for r in staged
                       if r["population"] == best["population"])
    summary.update(verdict=verdict, best_population=best["population"],
                   best_stance_share=best_stance,
                   best_replay=replayed, replay_identical=identical,
                   transfer=transfer_rows, wall_s_total=time.perf_counter() - t0)
    (out / "manifest.json").write_text(json.dumps({
        "study": "quadruped_stages", "smoke": smoke, "populations": populations,
        "pop_size": pop_size, "size": size, "seeds": seeds, "report_root": REPORT_ROOT,
        "tuning_seeds": TUNING_SEEDS, "ga": ga._asdict(), "executor": executor,
        "workers": workers, "walk_fitness": WALK_FITNESS,
        "stages": {d: [{"name": st.name, "generations": st.generations,
                        "task": st.task._asdict()}
                       for st in robot.stages(d + suffix)] for d in DESIGNS},
        "git_commit": _git_commit(), "numpy": np.__version__,
    }, indent=1, default=str) + "\n")
    write_summary(out, summary, curves)
    return summary


def write_summary(out: Path, summary: dict, curves: Path) -> None:
    """summary.md: the numbers, the verdict, the pictures."""
    lines = ["# Quadruped: staged vs single-stage evolution", "",
             f"Populations: {summary['populations']} per design, GA population "
             f"{summary['pop_size']}, protocol size `{summary['size']}`; seeds "
             f"{summary['seeds']}.", "",
             f"A population walks when its best stage-4 fitness (forward distance in m x "
             f"phase score, 0 on a fall, {summary['episode_s']:g} s episode) reaches "
             f"{summary['walk_fitness']}. For the single-stage design the 'walking stage' is "
             "its only stage, so its generation counts start at the first generation.", "",
             "| design | walk share (95 % CI) | share by stage-4 gen 37 | median first-walk "
             "generation | median first-walk evaluations | median distance (m) | median "
             "phase score | champion falls | champions using 4 feet | wall (s) |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for design, s in summary["designs"].items():
        lo, hi = s["walk_share_ci95"]
        lines.append(
            f"| {design} | {100 * s['walk_share']:.0f} % ({100 * lo:.0f}-{100 * hi:.0f}) | "
            f"{100 * s['walk_share_by_gen37']:.0f} % | {s['median_walk_generation']} | "
            f"{s['median_walk_evaluations']} | {s['median_distance_m']:.3f} | "
            f"{s['median_phase_score']:.2f} | {s['falls']} | {s['four_footed_champions']} | "
            f"{s['wall_s']:.0f} |")
    lines += ["", f"**Verdict (SPEC §7, 'walking after 37 generations in ~87 % of "
              f"populations'):** {summary['verdict']}", "",
              f"Best staged walker: population {summary['best_population']}; replay from "
              f"champion.json reproduces its recorded fitness exactly: "
              f"{summary['replay_identical']} (fitness "
              f"{summary['best_replay']['fitness']:.4f}, distance "
              f"{summary['best_replay'].get('distance', float('nan')):.3f} m; share of time "
              f"each foot LF RF LH RH is on the ground: {summary['best_stance_share']}).", "",
              f"'Champions using 4 feet': feet on the ground at least {100 * FOOT_USED:.0f} % "
              "of the replayed episode. 'wall (s)' is the evolution's wall time on the "
              "shared 2-core machine.", "",
              "## Transfer: the best walker in perturbed worlds", "",
              "| world | episodes | distance (m) | phase score | fitness | falls | walks |",
              "|---|---|---|---|---|---|---|"]
    for r in summary["transfer"]:
        lines.append(f"| {r['world']} | {r['episodes']} | {r['distance_m']:.3f} | "
                     f"{r['phase_score']:.2f} | {r['fitness']:.3f} | {r['falls']} | "
                     f"{r['walks']} |")
    lines += ["", f"![fitness]({curves.name})", "", "![gait](best_walker.png)", "",
              "![walker](best_walker.gif)", ""]
    (out / "summary.md").write_text("\n".join(lines))


def _cli() -> None:
    ap = argparse.ArgumentParser(description="Staged vs single-stage quadruped evolution")
    ap.add_argument("out")
    ap.add_argument("--populations", type=int, default=10)
    ap.add_argument("--pop-size", type=int, default=30)
    ap.add_argument("--size", choices=("full", "reduced"), default="reduced")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--executor", default="process")
    ap.add_argument("--resume", action="store_true")
    ap.add_argument("--smoke", action="store_true")
    a = ap.parse_args()
    s = main(a.out, smoke=a.smoke, populations=a.populations, pop_size=a.pop_size,
             size=a.size, workers=a.workers, executor=a.executor, resume=a.resume)
    print(s["verdict"])


if __name__ == "__main__":
    _cli()
