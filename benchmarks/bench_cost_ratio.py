"""Cost per robot-step at scale over the small reference point, for every built-in controller.

    python benchmarks/bench_cost_ratio.py --out benchmarks/bench_cost_ratio.json

The two named points of ``bench_scale`` (10 robots and 490 pucks; 10,000 robots and
100,000 pucks, canonical density) measured for each built-in controller with
``bench_scale.measure_point`` (a built world stepped a fixed number of steps after
warm-up steps, CPU time). The two points alternate, one repeat each (seeds 1, 2, ...),
so that each pair of repeats sees the machine in the same state: on a shared machine
whose speed drifts over minutes, the small point measured first and the large one
minutes later gave ratios off by up to 2x. The ratio is the median of the pairs'
ratios of the large point's CPU ns per robot-step to the small one's. Target: <= 2x for
every controller.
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

from benchmarks.bench_scale import (  # noqa: E402
    NAMED_LARGE,
    NAMED_SMALL,
    load_average,
    machine,
    measure_point,
    scale_scenario,
    warm_up,
)

CONTROLLERS = ("random_walk", "concentration", "immune", "immune_amygdala",
               "immune_amygdala_advisor")
TARGET = 2.0


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", type=Path, default=Path("benchmarks/bench_cost_ratio.json"))
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--max-s", type=float, default=3.0, help="CPU seconds cap per repeat")
    ap.add_argument("--controllers", default=",".join(CONTROLLERS))
    args = ap.parse_args(argv)
    n, p, rows, cols = NAMED_SMALL
    small = scale_scenario(n, p, (rows, cols))
    large = scale_scenario(NAMED_LARGE[0])
    report: dict = {"machine": machine(), "load_average_start": load_average(),
                    "target": TARGET, "controllers": {}}
    for name in args.controllers.split(","):
        warm_up(name)
        runs: dict[str, list] = {"small": [], "large": []}
        for r in range(args.repeats):   # alternating: each pair sees the same machine
            runs["small"].append(measure_point(small, name, 2_000_000, args.max_s, 200, 1,
                                               first_seed=1 + r))
            runs["large"].append(measure_point(large, name, 2_000_000, args.max_s, 20, 1,
                                               first_seed=1 + r))
        ratios = [b["ns_per_robot_step_cpu"] / a["ns_per_robot_step_cpu"]
                  for a, b in zip(runs["small"], runs["large"], strict=True)]
        ratio = statistics.median(ratios)
        entry: dict = {"ratio_cpu": ratio, "pair_ratios_cpu": ratios, "met": ratio <= TARGET}
        for point, rs in runs.items():
            ns = [x["ns_per_robot_step_cpu"] for x in rs]
            entry[point] = {"robots": rs[0]["robots"], "pucks": rs[0]["pucks"],
                            "ns_per_robot_step_cpu": statistics.median(ns),
                            "all_ns_per_robot_step_cpu": ns, "repeats": rs}
        report["controllers"][name] = entry
        print(f"{name}: {entry['small']['ns_per_robot_step_cpu']:.0f} -> "
              f"{entry['large']['ns_per_robot_step_cpu']:.0f} ns per robot-step; pairs "
              + ", ".join(f"{x:.2f}" for x in ratios) + f": {ratio:.2f}x", flush=True)
    report["load_average_end"] = load_average()
    args.out.write_text(json.dumps(report, indent=2) + "\n")
    return report


if __name__ == "__main__":
    main()
