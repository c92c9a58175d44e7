"""Speed of every built-in controller on the canonical scenario (robot-steps per CPU second).

    python benchmarks/bench_controllers.py [--repeats 5] [--limit-s 3600] [--out FILE.json]

Two measures, both medians over the same seeds, after one warm-up run
(compilation or cache load excluded); within each repeat the controllers take turns:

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


def full_run(name: str, scenario: swarm.Scenario, seed: int) -> tuple[float, int]:
    """(robot-steps per CPU s, robot-steps) of one ``swarm.run``."""
    t0 = time.process_time()
    res = swarm.run(scenario, name, seed=seed)
    n = res.n_steps * scenario.robots.count
    return n / (time.process_time() - t0), n


def fixed_steps(name: str, scenario: swarm.Scenario, seed: int, n_steps: int) -> float:
    """Robot-steps per CPU s of ``n_steps`` steps of a built world (no end test, no records)."""
    ctrl, params = resolve(name)
    world = swarm.World(scenario, seed, senses_of(ctrl))
    cpu, _, _ = step_world(world, ctrl, params, n_steps, warmup=10)
    return n_steps * scenario.robots.count / cpu


def measure(scenario: swarm.Scenario, repeats: int, n_steps: int) -> tuple[dict, dict]:
    """Both measures of every controller, the controllers taking turns within each repeat
    (so a change in the shared machine's speed falls on all of them alike)."""
    for name in CONTROLLERS:
        swarm.run(scenario, name, seed=SEEDS[0])          # warm-up: load or compile
    full = {name: {"rates": [], "robot_steps": []} for name in CONTROLLERS}
    fixed = {name: {"rates": [], "steps": n_steps} for name in CONTROLLERS}
    for r in range(repeats):
        seed = SEEDS[r % len(SEEDS)]
        for name in CONTROLLERS:
            rate, n = full_run(name, scenario, seed)
            full[name]["rates"].append(rate)
            full[name]["robot_steps"].append(n)
            fixed[name]["rates"].append(fixed_steps(name, scenario, seed, n_steps))
    for table in (full, fixed):
        for r in table.values():
            r["median_robot_steps_per_cpu_s"] = statistics.median(r["rates"])
    return full, fixed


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
    results, fixed = measure(scenario, args.repeats, args.steps)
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
