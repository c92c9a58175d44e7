"""Speed of every built-in controller on the canonical scenario (robot-steps per CPU second).

    python benchmarks/bench_controllers.py [--repeats 5] [--limit-s 3600] [--out FILE.json]

Two measures, both medians over the same seeds, after one warm-up run
(compilation or cache load excluded):

- ``full runs``: ``swarm.run`` of the canonical task (docs/models.md §0) up to
  ``--limit-s``; a run's rate is n_steps * n_robots / its CPU time
  (``time.process_time``). A run that gathers the pucks early ends early, so
  its fixed costs (building the world, records) weigh more per step.
- ``fixed steps``: a built canonical world stepped ``--steps`` steps by the
  compiled loop after 10 untimed ones (``bench_scale.step_world``): the speed
  of the step itself, the same amount of work for every controller.
 The JSON also carries
the machine (platform, CPU count, load average, Python, numpy, numba) and the
ratio of each controller to random_walk; the target is ``immune_amygdala_advisor``
>= 0.7 x random_walk.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import time

import swarm
from swarm import registry

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
from benchmarks.bench_scale import resolve, step_world  # noqa: E402
from benchmarks.machine import machine  # noqa: E402
from swarm.run import senses_of  # noqa: E402

CONTROLLERS = ("random_walk", "concentration", "immune", "immune_amygdala",
               "immune_amygdala_advisor")
SEEDS = (11, 12, 13, 14, 15, 16, 17, 18, 19, 20)


def measure(name: str, scenario: swarm.Scenario, repeats: int) -> dict:
    swarm.run(scenario, name, seed=SEEDS[0])          # warm-up: load or compile
    rates, steps = [], []
    for r in range(repeats):
        t0 = time.process_time()
        res = swarm.run(scenario, name, seed=SEEDS[r % len(SEEDS)])
        cpu = time.process_time() - t0
        n = res.n_steps * scenario.robots.count
        rates.append(n / cpu)
        steps.append(n)
    return {"median_robot_steps_per_cpu_s": statistics.median(rates),
            "rates": rates, "robot_steps": steps}


def measure_fixed(name: str, scenario: swarm.Scenario, repeats: int, n_steps: int) -> dict:
    """Robot-steps per CPU s of ``n_steps`` steps of built worlds (no end test, no records)."""
    ctrl, params = resolve(name)
    rates = []
    for r in range(repeats):
        world = swarm.World(scenario, SEEDS[r % len(SEEDS)], senses_of(ctrl))
        cpu, _, _ = step_world(world, ctrl, params, n_steps, warmup=10)
        rates.append(n_steps * scenario.robots.count / cpu)
    return {"median_robot_steps_per_cpu_s": statistics.median(rates), "rates": rates,
            "steps": n_steps}


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--limit-s", type=float, default=3600.0,
                    help="simulated time limit per run (s); a run may end earlier when done")
    ap.add_argument("--steps", type=int, default=36_000,
                    help="steps of the fixed-steps measure (default: one simulated hour)")
    ap.add_argument("--out", default=None, help="JSON file (default: print only)")
    args = ap.parse_args(argv)
    scenario = swarm.apply_overrides(swarm.canonical_scenario(), [f"time.limit_s={args.limit_s}"])
    results = {name: measure(name, scenario, args.repeats) for name in CONTROLLERS}
    fixed = {name: measure_fixed(name, scenario, args.repeats, args.steps)
             for name in CONTROLLERS}
    for table in (results, fixed):
        base = table["random_walk"]["median_robot_steps_per_cpu_s"]
        for r in table.values():
            r["ratio_to_random_walk"] = r["median_robot_steps_per_cpu_s"] / base
    report = {
        "benchmark": "bench_controllers", "scenario": "canonical",
        "time_limit_s": args.limit_s, "repeats": args.repeats,
        "machine": machine(),
        "controllers": results,
        "fixed_steps": fixed,
        "advisor_vs_random_walk": results["immune_amygdala_advisor"]["ratio_to_random_walk"],
        "advisor_vs_random_walk_fixed_steps":
            fixed["immune_amygdala_advisor"]["ratio_to_random_walk"],
        "registry_names": registry.names(),
    }
    print(f"{'':<25} {'full runs':>26}   {'fixed steps':>26}")
    for name, r in results.items():
        f = fixed[name]
        print(f"{name:<25} {r['median_robot_steps_per_cpu_s'] / 1e6:7.3f} M robot-steps/s x"
              f"{r['ratio_to_random_walk']:.2f}   {f['median_robot_steps_per_cpu_s'] / 1e6:7.3f} "
              f"M robot-steps/s x{f['ratio_to_random_walk']:.2f}")
    if args.out:
        with open(args.out, "w") as fh:
            json.dump(report, fh, indent=2)
        print(f"written {args.out}")
    return report


if __name__ == "__main__":
    main()
