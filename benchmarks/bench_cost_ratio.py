"""Cost per robot-step at scale over the small reference point, for every built-in controller.

    python benchmarks/bench_cost_ratio.py --out benchmarks/bench_cost_ratio.json

The two named points of ``bench_scale`` (10 robots and 490 pucks; 10,000 robots and
100,000 pucks, canonical density), for each built-in controller: both worlds are built,
stepped ``WARMUP_STEPS`` untimed, then stepped on in alternating chunks of the same
robot-steps (one steering period of the large world, 30 steps of 10,000 robots, against
30,000 steps of 10 robots), CPU time of each chunk (``bench_scale.WorldDriver``). On a
shared machine whose speed drifts over minutes, the two points measured one after the
other gave ratios off by up to 2x; alternating chunks of a second or so see the machine
in the same state. The ratio is the median over rounds of the large chunk's CPU ns per
robot-step over the small one's. Target: <= 2x for every controller.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

import swarm  # noqa: E402
from benchmarks.bench_scale import (  # noqa: E402
    NAMED_LARGE,
    NAMED_SMALL,
    WARMUP_STEPS,
    WorldDriver,
    load_average,
    machine,
    resolve,
    scale_scenario,
    warm_up,
)
from swarm.run import senses_of  # noqa: E402

CONTROLLERS = ("random_walk", "concentration", "immune", "immune_amygdala",
               "immune_amygdala_advisor")
TARGET = 2.0
CHUNK_ROBOT_STEPS = 300_000   # per point and round: 30 steps of 10,000 robots


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", type=Path, default=Path("benchmarks/bench_cost_ratio.json"))
    ap.add_argument("--rounds", type=int, default=7, help="alternating chunks per point")
    ap.add_argument("--controllers", default=",".join(CONTROLLERS))
    args = ap.parse_args(argv)
    n, p, rows, cols = NAMED_SMALL
    small = scale_scenario(n, p, (rows, cols))
    large = scale_scenario(NAMED_LARGE[0])
    report: dict = {"machine": machine(), "load_average_start": load_average(),
                    "target": TARGET, "controllers": {}}
    for name in args.controllers.split(","):
        warm_up(name)
        ctrl, params = resolve(name)
        points = {}
        for point, scenario in (("small", small), ("large", large)):
            world = swarm.World(scenario, 1, senses_of(ctrl))
            driver = WorldDriver(world, ctrl, params)
            driver.run(WARMUP_STEPS)
            n = scenario.robots.count
            points[point] = (driver, n, CHUNK_ROBOT_STEPS // n, int(world.pucks.xy.shape[0]))
        ns: dict[str, list] = {"small": [], "large": []}
        for _ in range(args.rounds):   # alternating: each round sees the same machine
            for point in ("large", "small"):
                driver, n, k, _ = points[point]
                cpu, _, _ = driver.run(k)
                ns[point].append(1e9 * cpu / (n * k))
        ratios = [b / a for a, b in zip(ns["small"], ns["large"], strict=True)]
        ratio = statistics.median(ratios)
        entry: dict = {"ratio_cpu": ratio, "round_ratios_cpu": ratios, "met": ratio <= TARGET}
        for point, (_, n, k, p) in points.items():
            entry[point] = {"robots": n, "pucks": p, "steps_per_round": k,
                            "ns_per_robot_step_cpu": statistics.median(ns[point]),
                            "all_ns_per_robot_step_cpu": ns[point]}
        report["controllers"][name] = entry
        print(f"{name}: {entry['small']['ns_per_robot_step_cpu']:.0f} -> "
              f"{entry['large']['ns_per_robot_step_cpu']:.0f} ns per robot-step; rounds "
              + ", ".join(f"{x:.2f}" for x in ratios) + f": {ratio:.2f}x", flush=True)
    report["load_average_end"] = load_average()
    args.out.write_text(json.dumps(report, indent=2) + "\n")
    return report


if __name__ == "__main__":
    main()
