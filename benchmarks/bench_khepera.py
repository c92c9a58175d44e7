"""Khepera benchmark: episode steps per second and the wall time of the full study.

    python benchmarks/bench_khepera.py [--out docs/results/khepera/bench_khepera.json]

Medians of REPEATS repeats of BATCH episodes each (compile time excluded) for
a random genome with all 11 modules active, plus one GA generation
(population x episodes) through ``legged.evolve.evaluate_population``. The
study estimate multiplies the per-episode time by the study's evaluation
budget (studies/khepera_stages.py) and divides by 2 cores.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from benchmarks.machine import machine  # noqa: E402
from legged.evolve import evaluate_population  # noqa: E402
from legged.khepera import robot as khepera  # noqa: E402
from studies import khepera_stages as study  # noqa: E402

REPEATS = 5
BATCH = 200


def main(out: Path) -> dict:
    world = study.WORLD
    net = khepera.build_network()
    genome = np.sin(np.arange(net.n_params) * 1.7)      # a fixed, non-trivial controller
    active = np.ones(net.n_modules, dtype=np.bool_)
    khepera.episode(genome, active, world, 0)            # compile / load the cache
    per_episode = []
    for r in range(REPEATS):
        t = time.perf_counter()
        for s in range(BATCH):
            khepera.episode(genome, active, world, r * BATCH + s)
        per_episode.append((time.perf_counter() - t) / BATCH)
    ep = statistics.median(per_episode)
    task = khepera.stages("single", study.GENERATIONS, study.EPISODES, world)[0].task
    pop = np.tile(genome, (study.GA.pop_size, 1))
    gen_times = []
    for _ in range(REPEATS):
        t = time.perf_counter()
        evaluate_population("khepera", pop, active, task, list(range(study.EPISODES)))
        gen_times.append(time.perf_counter() - t)
    gen = statistics.median(gen_times)
    n_gen = sum(study.GENERATIONS)
    episodes_per_run = study.GA.pop_size * n_gen * study.EPISODES
    runs = len(study.PROTOCOLS) * study.RUNS
    cpu_s = runs * n_gen * gen
    res = {
        "machine": machine(),
        "episode_steps": int(world.steps),
        "steps_per_second": world.steps / ep,
        "episode_seconds": ep,
        "generation_seconds": gen,
        "repeats": REPEATS, "batch": BATCH,
        "study": {"runs_total": runs, "episodes_per_run": episodes_per_run,
                  "generations_per_run": n_gen,
                  "cpu_seconds_estimate": cpu_s,
                  "wall_seconds_estimate_2_cores": cpu_s / 2,
                  "note": "GA bookkeeping, validation and plots add a few percent; "
                          "process start-up adds ~2 s per worker"},
    }
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(res, indent=1) + "\n")
    return res


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=Path("docs/results/khepera/bench_khepera.json"))
    r = main(ap.parse_args().out)
    print(f"{r['steps_per_second']:.3g} Khepera steps/s ({r['episode_seconds'] * 1e3:.3f} ms "
          f"per {r['episode_steps']}-step episode); one generation {r['generation_seconds']:.3f}"
          f" s; full study ~{r['study']['wall_seconds_estimate_2_cores'] / 60:.1f} min on 2 "
          "cores")
