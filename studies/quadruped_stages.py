"""Does staged evolution teach the planar quadruped to walk, and better than one stage?

Claim checked (Téllez & Angulo 2008 [seed]): with the four-stage progressive
design, "a walking behaviour was obtained after 37 generations for around
87 % of the populations".

Method
------
1. N populations per protocol evolve the 24-IHU controller
   (``legged.quadruped.robot``): ``staged`` (the chapter's four stages, each
   starting from the previous champion: stage 2 copies the stage-1 joint
   module to all 12 joints, stages 3 and 4 start their new links at 0;
   earlier genes frozen), ``unfrozen`` (the same stages, earlier genes free
   to evolve: shaping without freezing) and ``single`` (all 624 genes at once
   on the walking fitness for as many generations as the four stages
   together: the same number of evaluations). Every evaluation averages
   ``episodes`` episodes under varied conditions (``conditions.TRAINING``).
2. Every final champion (for staged, the champion after 37 stage-4
   generations) is validated on episodes evolution never saw
   (``legged.quadruped.validation``): unseen seeds under the training
   conditions, five unseen worlds and a twice-longer episode; every episode
   is judged by the gait rule (``gait.walks``: forward, all four feet used,
   no thigh or shank on the floor beyond a small share, torso height kept).
   ``heldout_*`` columns in results.csv.
3. A champion WALKS if it walks in the majority of its unseen-seed episodes;
   it is ROBUST if it walks in the majority of the unseen-world episodes.
   The training-fitness rule of the earlier study (best logged fitness >=
   ``FITNESS_WALK``) is reported beside it, never as a validation score.
4. Protocols are compared with Fisher's exact test (walk counts; effect: risk
   difference and odds ratio) and Mann-Whitney U (validation fitness; effect:
   rank-biserial r = 2U/(n1 n2) - 1, > 0 when the first protocol scores
   higher), Holm-corrected over the three pairs of each measure. Curves: the
   median over populations of each generation's best walking fitness, with
   bootstrap 95 % bands, against evaluations and against nominal simulated
   seconds (episodes x episode length; a fall ends an episode earlier).
5. Verdict on the claim, from the staged share k/n of WALKS after G stage-4
   generations with its Wilson 95 % interval: SUPPORTED if the interval
   reaches 87 % and G <= 37; CONTRADICTED if it stays below 87 % with G >= 37
   and the training-fitness rule also stays below; NOT SUPPORTED otherwise
   (the fitness rises but the gait is not a walk; or G < 37 and too few walk,
   which fewer generations than the claim's cannot contradict; or G > 37).

Seeds: sizes and gait thresholds were chosen looking only at the populations
of the earlier study (root ``TUNING_ROOT``) and ``TUNING_SEEDS``; the reported
populations use ``derive_seeds(REPORT_ROOT, N)``, disjoint from them.

Runs are interleaved (population i of every protocol before population i+1),
checkpointed every generation and validated once (``validation.json``), so an
interrupted study resumes with ``--resume`` and a summary of the finished
populations can be written at any time with ``--summary-only``.

    python -m studies.quadruped_stages OUT [--populations 30] [--pop-size 16]
        [--size reduced|full] [--workers 2] [--resume] [--summary-only] [--smoke]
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

from legged.evolve import CHAMPION, evolve, run_dir
from legged.ga import GAParams
from legged.quadruped import robot, validation
from legged.quadruped.gait import CRITERIA
from swarm import parallel
from swarm.kernels.rng import derive_seeds

TUNING_ROOT = 20080512              # the earlier study's populations (looked at)
TUNING_SEEDS = (1,)                 # looked at while choosing sizes and thresholds
REPORT_ROOT = 20261216              # root of the reported seeds
DESIGNS = ("staged", "unfrozen", "single")
PAIRS = (("staged", "single"), ("staged", "unfrozen"), ("unfrozen", "single"))
CLAIM_SHARE = 0.87                  # [seed]
CLAIM_GENERATION = 37               # [seed], stage-4 generations
BOOTSTRAP = 2000                    # resamples of the curve bands [default]
VALIDATION = "validation.json"


def fitness_walk(protocol: str) -> float:
    """Training-fitness threshold of the earlier rule: min speed x episode length x P = 1."""
    return CRITERIA.min_speed * robot.walk_task(protocol).duration


# ---- running ------------------------------------------------------------------

def run_population(task: tuple) -> dict:
    """Worker: evolve (or resume) one population, then validate its final champion once."""
    protocol, seed, out_dir, ga_json, n_val = task
    out_dir = Path(out_dir)
    evolve("quadruped", protocol, int(seed), out_dir, GAParams(**ga_json), resume=True)
    vfile = out_dir / VALIDATION
    if not vfile.exists():
        genome, active, task_, _ = load_champion(out_dir / CHAMPION)
        cols = validation.validate_walker(genome, active, task_, n_seeds=n_val)
        vfile.write_text(json.dumps(cols, indent=1, sort_keys=True) + "\n")
    return {"protocol": protocol, "seed": int(seed), "out_dir": str(out_dir)}


def load_champion(path: Path) -> tuple[np.ndarray, np.ndarray, object, dict]:
    """Genome, active mask, stage task and raw JSON of a saved champion."""
    c = json.loads(Path(path).read_text())
    net = robot.build_network()
    active = np.array([m in c["active_modules"] for m in net.module_names])
    stage = {s.name: s for s in robot.stages(c["protocol"])}[c["stage"]]
    return np.array(c["genome"], dtype=np.float64), active, stage.task, c


def population_dir(out: Path, design: str, i: int) -> Path:
    return run_dir(out / design, i)


# ---- reading results back -----------------------------------------------------

def read_log(path: Path) -> np.ndarray:
    """log.csv as an array (rows, 6): stage, generation, evaluations, best, mean, sd."""
    rows = list(csv.reader(open(path)))[1:]
    return np.array([[float(v) for v in r] for r in rows]).reshape(-1, 6)


def finished(out: Path, design: str, i: int, protocol: str) -> bool:
    d = population_dir(out, design, i)
    if not (d / VALIDATION).exists() or not (d / "log.csv").exists():
        return False
    total = sum(s.generations for s in robot.stages(protocol))
    return read_log(d / "log.csv").shape[0] == total


def nominal_sim_seconds(log: np.ndarray, protocol: str) -> np.ndarray:
    """Cumulative nominal simulated seconds after each logged generation."""
    st = robot.stages(protocol)
    evals = np.diff(np.r_[0.0, log[:, 2]])
    dur = np.array([st[int(k)].task.duration for k in log[:, 0]])
    return np.cumsum(evals * dur)


def walk_stage(log: np.ndarray) -> np.ndarray:
    return log[log[:, 0] == log[:, 0].max()]


def wilson(k: int, n: int, z: float = 1.96) -> tuple[float, float]:
    """Wilson score interval of a proportion k / n."""
    if n == 0:
        return (0.0, 1.0)
    p = k / n
    d = 1 + z * z / n
    c = (p + z * z / (2 * n)) / d
    h = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / d
    return (max(0.0, c - h), min(1.0, c + h))


def population_row(out: Path, design: str, i: int, seed: int, protocol: str) -> dict:
    d = population_dir(out, design, i)
    log = read_log(d / "log.csv")
    cols = json.loads((d / VALIDATION).read_text())
    c = json.loads((d / CHAMPION).read_text())
    ws = walk_stage(log)
    thr = fitness_walk(protocol)
    hits = np.flatnonzero(ws[:, 3] >= thr)
    row = {
        "design": design, "population": i, "seed": seed,
        "walks": validation.walks_on(cols, "seeds"),
        "robust": cols["heldout_walk_share"] > validation.WALKS_MAJORITY,
        "fitness_rule_walks_by_gen37": bool(np.any(ws[ws[:, 1] < CLAIM_GENERATION, 3] >= thr)),
        "fitness_rule_first_generation": int(ws[hits[0], 1]) if hits.size else "",
        "fitness_rule_first_evaluations": int(ws[hits[0], 2]) if hits.size else "",
        "training_best_fitness": c["fitness"],
        "walk_gen0_best": float(ws[0, 3]),
        "stage_best": " ".join(f"{log[log[:, 0] == k, 3].max():.3f}"
                               for k in range(int(log[:, 0].max()) + 1)),
        "evaluations": int(log[-1, 2]),
        "nominal_sim_s": float(nominal_sim_seconds(log, protocol)[-1]),
        "walk_stage_generations": int(ws.shape[0]),
    }
    row.update(cols)
    return row


# ---- statistics ---------------------------------------------------------------

def holm(p: list[float]) -> list[float]:
    """Holm-adjusted p-values (same order as ``p``)."""
    m = len(p)
    order = np.argsort(p)
    adj = np.empty(m)
    run = 0.0
    for rank, i in enumerate(order):
        run = max(run, min(1.0, (m - rank) * p[i]))
        adj[i] = run
    return [float(v) for v in adj]


def compare(rows: list[dict]) -> list[dict]:
    """Fisher (walks, robust) and Mann-Whitney (validation fitness) for every pair."""
    from scipy.stats import fisher_exact, mannwhitneyu

    by = {d: [r for r in rows if r["design"] == d] for d in DESIGNS}
    out = []
    for measure in ("walks", "robust"):
        block = []
        for a, b in PAIRS:
            ka, na = sum(r[measure] for r in by[a]), len(by[a])
            kb, nb = sum(r[measure] for r in by[b]), len(by[b])
            if na == 0 or nb == 0:
                continue
            odds, p = fisher_exact([[ka, na - ka], [kb, nb - kb]])
            block.append({"measure": measure, "test": "Fisher exact", "a": a, "b": b,
                          "a_value": f"{ka}/{na}", "b_value": f"{kb}/{nb}",
                          "effect": f"risk difference {ka / na - kb / nb:+.2f}, odds ratio "
                                    f"{odds:.2f}", "p": float(p)})
        for r, q in zip(block, holm([r["p"] for r in block]), strict=True):
            r["p_holm"] = q
        out += block
    for measure in ("heldout_seeds_fitness", "heldout_fitness", "heldout_long_fitness"):
        block = []
        for a, b in PAIRS:
            xa = [r[measure] for r in by[a]]
            xb = [r[measure] for r in by[b]]
            if not xa or not xb:
                continue
            u, p = mannwhitneyu(xa, xb, alternative="two-sided")
            rb = 2.0 * u / (len(xa) * len(xb)) - 1.0
            block.append({"measure": measure, "test": "Mann-Whitney U", "a": a, "b": b,
                          "a_value": f"median {np.median(xa):.3f}",
                          "b_value": f"median {np.median(xb):.3f}",
                          "effect": f"rank-biserial r {rb:+.2f}", "p": float(p)})
        for r, q in zip(block, holm([r["p"] for r in block]), strict=True):
            r["p_holm"] = q
        out += block
    return out


def verdict(rows: list[dict]) -> tuple[str, dict]:
    """The claim's verdict from the staged rows (rule in the module docstring)."""
    st = [r for r in rows if r["design"] == "staged"]
    n = len(st)
    if n == 0:
        return "NOT SUPPORTED: no finished staged population to test it on.", {}
    gens = st[0]["walk_stage_generations"]
    k = sum(r["walks"] for r in st)
    kf = sum(r["fitness_rule_walks_by_gen37"] for r in st)
    lo, hi = wilson(k, n)
    flo, fhi = wilson(kf, n)
    nums = {"n": n, "walks": k, "ci95": (lo, hi), "fitness_rule": kf,
            "fitness_rule_ci95": (flo, fhi), "walk_stage_generations": gens}
    text = (f"{k} of {n} staged champions after {gens} stage-4 generations walk on unseen "
            f"episodes ({100 * k / n:.0f} %, 95 % CI {100 * lo:.0f}-{100 * hi:.0f} %; "
            f"claimed {100 * CLAIM_SHARE:.0f} % after {CLAIM_GENERATION}); by the "
            f"training-fitness rule {kf} of {n} ({100 * kf / n:.0f} %, CI "
            f"{100 * flo:.0f}-{100 * fhi:.0f} %).")
    if hi >= CLAIM_SHARE and gens <= CLAIM_GENERATION:
        return "SUPPORTED: " + text, nums
    if hi < CLAIM_SHARE and gens >= CLAIM_GENERATION:
        if fhi >= CLAIM_SHARE:
            return ("NOT SUPPORTED: " + text + " The fitness rises as claimed but the gait "
                    "measures do not show walking."), nums
        return "CONTRADICTED: " + text, nums
    why = (f"stage 4 ran {gens} generations, fewer than the claim's {CLAIM_GENERATION}, so "
           "too few walkers cannot contradict it" if gens < CLAIM_GENERATION else
           f"stage 4 ran {gens} generations, more than the claim's {CLAIM_GENERATION}, so "
           "walkers at the end cannot support it")
    return f"NOT SUPPORTED: {text} ({why}).", nums


# ---- curves -------------------------------------------------------------------

def band(curves: np.ndarray, seed: int = 0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Median over populations (rows) and its bootstrap 95 % band, per column."""
    gen = np.random.default_rng(seed)         # analysis only; fixed for reproducible bands
    n = curves.shape[0]
    idx = gen.integers(0, n, size=(BOOTSTRAP, n))
    meds = np.median(curves[idx], axis=1)
    return (np.median(curves, axis=0), np.percentile(meds, 2.5, axis=0),
            np.percentile(meds, 97.5, axis=0))


def plot_curves(out: Path, logs: dict[str, list[np.ndarray]], suffix: str) -> Path:
    """Walking-stage best fitness per generation: median and band vs evaluations and sim s."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(12, 4.5), sharey=True)
    colours = {"staged": "#1f77b4", "unfrozen": "#2ca02c", "single": "#d62728"}
    for design, runs in logs.items():
        if not runs:
            continue
        protocol = design + suffix
        ws = np.array([walk_stage(lg)[:, 3] for lg in runs])
        first = runs[0]
        rows = first[:, 0] == first[:, 0].max()
        x_eval = first[rows, 2]
        x_sim = nominal_sim_seconds(first, protocol)[rows]
        med, lo, hi = band(ws)
        for ax, x in ((axes[0], x_eval), (axes[1], x_sim)):
            ax.plot(x, med, color=colours[design], label=f"{design} (n = {len(runs)})")
            ax.fill_between(x, lo, hi, color=colours[design], alpha=0.25, lw=0)
    axes[0].set_xlabel("evaluations (all stages)")
    axes[1].set_xlabel("nominal simulated seconds (all stages)")
    axes[0].set_ylabel("best walking fitness of the generation (m x phase score)")
    for ax in axes:
        ax.legend()
        ax.grid(alpha=0.3)
    fig.suptitle("walking stage: median over populations, bootstrap 95 % band "
                 "(training episodes)")
    fig.tight_layout()
    path = out / "fitness_curves.png"
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


# ---- the study ----------------------------------------------------------------

def _git_commit() -> str:
    try:
        return subprocess.run(["git", "rev-parse", "HEAD"], capture_output=True, text=True,
                              cwd=Path(__file__).parent, check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def main(out: str | Path, smoke: bool = False, populations: int = 30, pop_size: int = 16,
         size: str = "reduced", workers: int = 2, executor: str = "process",
         resume: bool = False, summary_only: bool = False, n_val: int = validation.N_SEEDS,
         command: str = "") -> dict:
    """Run (or resume) the study into ``out``; write and return the summary."""
    out = Path(out)
    if smoke:
        populations, pop_size, size, executor, workers, n_val = 2, 4, "smoke", "serial", 1, 1
    suffix = {"full": "", "reduced": "_reduced", "smoke": "_smoke"}[size]
    seeds = derive_seeds(REPORT_ROOT, populations)
    ga = GAParams(pop_size=pop_size)
    manifest = out / "manifest.json"
    if (out / "runs.json").exists() and not (resume or summary_only):
        raise FileExistsError(f"{out} holds a study; pass --resume to continue it")
    out.mkdir(parents=True, exist_ok=True)
    (out / "runs.json").write_text(json.dumps({
        "populations": populations, "pop_size": pop_size, "size": size, "seeds": seeds,
        "ga": ga._asdict(), "n_validation_seeds": n_val}, indent=1) + "\n")
    wall_file = out / "wall_s.json"
    wall = json.loads(wall_file.read_text())["wall_s"] if wall_file.exists() else 0.0
    if not summary_only:
        tasks = [(d + suffix, s, str(population_dir(out, d, i)), ga._asdict(), n_val)
                 for i, s in enumerate(seeds) for d in DESIGNS
                 if not finished(out, d, i, d + suffix)]
        t0 = time.perf_counter()
        try:
            for oc in parallel.map_tasks(run_population, tasks, executor=executor,
                                         workers=workers):
                if not oc.ok:
                    raise RuntimeError(f"population task {oc.index} failed:\n{oc.error}")
                wall_file.write_text(json.dumps(
                    {"wall_s": wall + time.perf_counter() - t0}) + "\n")
        finally:
            wall += time.perf_counter() - t0
            wall_file.write_text(json.dumps({"wall_s": wall}) + "\n")

    rows, logs = [], {d: [] for d in DESIGNS}
    for i, s in enumerate(seeds):
        for d in DESIGNS:
            if finished(out, d, i, d + suffix):
                rows.append(population_row(out, d, i, s, d + suffix))
                logs[d].append(read_log(population_dir(out, d, i) / "log.csv"))
    summary = {"populations": populations, "pop_size": pop_size, "size": size,
               "finished": {d: len(logs[d]) for d in DESIGNS}, "wall_s": wall}
    if not rows:
        return summary
    keys = list(dict.fromkeys(k for r in rows for k in r))
    with open(out / "results.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=keys)
        w.writeheader()
        w.writerows(rows)
    with open(out / "timeseries.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["design", "population", "stage", "generation", "evaluations",
                    "nominal_sim_s", "best", "mean", "sd"])
        for d in DESIGNS:
            pops = [r["population"] for r in rows if r["design"] == d]
            for i, log in zip(pops, logs[d], strict=True):
                sim = nominal_sim_seconds(log, d + suffix)
                for r, t in zip(log, sim, strict=True):
                    w.writerow([d, i, int(r[0]), int(r[1]), int(r[2]), repr(float(t))]
                               + [repr(float(v)) for v in r[3:]])
    tests = compare(rows)
    with open(out / "tests.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(tests[0]) if tests else ["measure"])
        w.writeheader()
        w.writerows(tests)
    text, nums = verdict(rows)
    curves = plot_curves(out, logs, suffix)
    best = max((r for r in rows if r["design"] == "staged"),
               key=lambda r: r["heldout_seeds_fitness"], default=None)
    replay = None
    if best is not None:
        path = population_dir(out, "staged", best["population"]) / CHAMPION
        genome, active, task, c = load_champion(path)
        replay = robot.replay(genome, active, task, 0, out / "best_walker")
        replay["population"] = best["population"]
        replay["reproduces_training_replay"] = (
            robot.evaluate(genome, active, task, 0) == replay["fitness"])
    summary.update(verdict=text, verdict_numbers=nums, tests=tests, replay=replay,
                   designs=_design_table(rows))
    manifest.write_text(json.dumps({
        "study": "quadruped_stages", "command": command, "smoke": smoke,
        "populations": populations, "pop_size": pop_size, "size": size, "seeds": seeds,
        "report_root": REPORT_ROOT, "tuning_root": TUNING_ROOT,
        "tuning_seeds": TUNING_SEEDS, "ga": ga._asdict(), "executor": executor,
        "workers": workers, "gait_criteria": CRITERIA._asdict(),
        "validation": {"root": validation.VALIDATION_ROOT, "seeds": n_val,
                       "conditions": [c._asdict() for c in validation.CONDITIONS]},
        "stages": {d: [{"name": st.name, "generations": st.generations,
                        "episodes": st.episodes, "freeze": st.freeze,
                        "inherit": st.inherit.__name__ if st.inherit else "copy_champion",
                        "task": st.task._asdict()}
                       for st in robot.stages(d + suffix)] for d in DESIGNS},
        "git_commit": _git_commit(), "numpy": np.__version__,
    }, indent=1, default=str) + "\n")
    write_summary(out, summary, curves, suffix)
    return summary


def _design_table(rows: list[dict]) -> dict:
    table = {}
    for d in DESIGNS:
        rs = [r for r in rows if r["design"] == d]
        if not rs:
            continue
        k, kr = sum(r["walks"] for r in rs), sum(r["robust"] for r in rs)
        kf = sum(r["fitness_rule_walks_by_gen37"] for r in rs)
        table[d] = {
            "n": len(rs), "walks": k, "walks_ci95": wilson(k, len(rs)), "robust": kr,
            "robust_ci95": wilson(kr, len(rs)), "fitness_rule_by_gen37": kf,
            "median_training_best": float(np.median([r["training_best_fitness"] for r in rs])),
            "median_walk_gen0_best": float(np.median([r["walk_gen0_best"] for r in rs])),
            "stage1_oscillator": int(sum(float(r["stage_best"].split()[0]) >= 0.5
                                         for r in rs)) if d != "single" else None,
            "median_heldout_seeds_fitness": float(np.median(
                [r["heldout_seeds_fitness"] for r in rs])),
            "median_heldout_fitness": float(np.median([r["heldout_fitness"] for r in rs])),
            "median_heldout_seeds_distance": float(np.median(
                [r["heldout_seeds_distance"] for r in rs])),
            "median_min_stance": float(np.median([r["heldout_seeds_min_stance"] for r in rs])),
            "median_shin_contact": float(np.median(
                [r["heldout_seeds_shin_contact"] for r in rs])),
            "median_torso_kept": float(np.median([r["heldout_seeds_torso_kept"] for r in rs])),
            "falls_share": float(np.mean([r["heldout_seeds_fell"] for r in rs])),
            "evaluations": rs[0]["evaluations"], "nominal_sim_s": rs[0]["nominal_sim_s"],
        }
    return table


def write_summary(out: Path, summary: dict, curves: Path, suffix: str) -> None:
    """summary.md: the numbers, the tests, the verdict, the pictures."""
    fin = summary["finished"]
    lines = ["# Quadruped: staged vs unfrozen vs single-stage evolution", "",
             f"Finished populations: {', '.join(f'{d} {n}' for d, n in fin.items())} of "
             f"{summary['populations']} per protocol; GA population {summary['pop_size']}, "
             f"protocol size `{summary['size']}`; evolution wall time "
             f"{summary['wall_s']:.0f} s on the shared machine.", "",
             "Validation (unseen episodes; every episode judged by the gait rule): `walks` = "
             "walks in the majority of the unseen-seed episodes (training conditions); "
             "`robust` = walks in the majority of the episodes in five unseen worlds. "
             "Fitness columns are validation means, except `training best` (the best "
             "logged training fitness, an optimistic noisy maximum).", "",
             "| protocol | n | walks (95 % CI) | robust (95 % CI) | training-fitness rule by "
             "gen 37 | training best | validation fitness | unseen worlds fitness | "
             "distance (m) | min foot stance | shin contact | torso kept | falls |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for d, s in summary["designs"].items():
        lo, hi = s["walks_ci95"]
        rlo, rhi = s["robust_ci95"]
        lines.append(
            f"| {d} | {s['n']} | {s['walks']} ({100 * lo:.0f}-{100 * hi:.0f} %) | "
            f"{s['robust']} ({100 * rlo:.0f}-{100 * rhi:.0f} %) | "
            f"{s['fitness_rule_by_gen37']} | {s['median_training_best']:.3f} | "
            f"{s['median_heldout_seeds_fitness']:.3f} | {s['median_heldout_fitness']:.3f} | "
            f"{s['median_heldout_seeds_distance']:.3f} | {s['median_min_stance']:.2f} | "
            f"{s['median_shin_contact']:.2f} | {s['median_torso_kept']:.2f} | "
            f"{100 * s['falls_share']:.0f} % |")
    lines += ["", "Medians over populations; gait columns from the unseen-seed episodes "
              "(min foot stance: the least-used foot's share of steps on the floor).", "",
              "| protocol | walking-stage generation 0 best (training) | populations whose "
              "stage 1 reached an oscillation score >= 0.5 |", "|---|---|---|"]
    for d, s in summary["designs"].items():
        osc = "-" if s["stage1_oscillator"] is None else f"{s['stage1_oscillator']}/{s['n']}"
        lines.append(f"| {d} | {s['median_walk_gen0_best']:.3f} | {osc} |")
    lines += ["", "Per population, `stage_best` in results.csv lists the best training fitness "
              "of each stage.", "",
              "## Tests", "",
              "| measure | test | a | b | a | b | effect | p | p (Holm) |",
              "|---|---|---|---|---|---|---|---|---|"]
    for t in summary["tests"]:
        lines.append(f"| {t['measure']} | {t['test']} | {t['a']} | {t['b']} | "
                     f"{t['a_value']} | {t['b_value']} | {t['effect']} | {t['p']:.3g} | "
                     f"{t['p_holm']:.3g} |")
    lines += ["", f"**Verdict on the claim 'walking after 37 generations in ~87 % of "
              f"populations':** {summary['verdict']}", ""]
    rep = summary.get("replay")
    if rep:
        lines += [f"Best staged champion on the unseen-seed episodes: population "
                  f"{rep['population']}; its replay (episode seed 0, training conditions): "
                  f"fitness {rep['fitness']:.3f}, distance {rep.get('distance', 0.0):.3f} m, "
                  f"stance shares {[round(v, 2) for v in rep.get('stance', ())]}, shin "
                  f"contact {rep.get('shin_contact', 0.0):.2f}, walks {rep.get('walks')}; "
                  f"replay equals evaluate: {rep['reproduces_training_replay']}.", ""]
    lines += [f"![fitness]({curves.name})", "", "![gait](best_walker.png)", "",
              "![walker](best_walker.gif)", ""]
    (out / "summary.md").write_text("\n".join(lines))


def _cli() -> None:
    import sys

    ap = argparse.ArgumentParser(description="Staged vs unfrozen vs single-stage quadruped")
    ap.add_argument("out")
    ap.add_argument("--populations", type=int, default=30)
    ap.add_argument("--pop-size", type=int, default=16)
    ap.add_argument("--size", choices=("full", "reduced"), default="reduced")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--executor", default="process")
    ap.add_argument("--validation-seeds", type=int, default=validation.N_SEEDS)
    ap.add_argument("--resume", action="store_true")
    ap.add_argument("--summary-only", action="store_true")
    ap.add_argument("--smoke", action="store_true")
    a = ap.parse_args()
    s = main(a.out, smoke=a.smoke, populations=a.populations, pop_size=a.pop_size,
             size=a.size, workers=a.workers, executor=a.executor, resume=a.resume,
             summary_only=a.summary_only, n_val=a.validation_seeds,
             command="python -m studies.quadruped_stages " + " ".join(sys.argv[1:]))
    print(s.get("verdict", f"finished: {s['finished']}"))


if __name__ == "__main__":
    _cli()
