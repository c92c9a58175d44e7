"""Before / after on this machine, in one run: full canonical runs of two source trees.

    git archive <old commit> | (mkdir -p /tmp/before && tar -x -C /tmp/before)
    python benchmarks/bench_ab.py --before /tmp/before --out benchmarks/bench_ab.json

For each controller, rounds alternate a fresh process of the old tree and one of this
tree (each with its own numba cache, warmed before timing); a process times full
``swarm.run``s of the canonical scenario (seeds 1..``--seeds``, CPU time of the thread)
and reports their median robot-steps/s. On a shared machine the load drifts, so only
the alternation makes the two comparable: the JSON keeps every round, the medians over
rounds and the load averages.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CONTROLLERS = ("random_walk", "immune_amygdala_advisor")

_CODE = """
import json, statistics, sys, time
import swarm
s = swarm.canonical_scenario()
swarm.run(swarm.apply_overrides(s, ['time.limit_s=60']), {ctrl!r}, seed=0)  # load the cache
rates = []
for seed in range(1, {seeds} + 1):
    c0 = time.thread_time()
    r = swarm.run(s, {ctrl!r}, seed=seed)
    rates.append(r.n_steps * s.robots.count / (time.thread_time() - c0))
print(json.dumps(statistics.median(rates)))
"""


def one(tree: Path, ctrl: str, seeds: int) -> float:
    env = dict(os.environ, PYTHONPATH=str(tree))
    out = subprocess.run([sys.executable, "-c", _CODE.format(ctrl=ctrl, seeds=seeds)],
                         capture_output=True, text=True, check=True, env=env, cwd=tree)
    return float(out.stdout.strip().splitlines()[-1])


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--before", type=Path, required=True, help="the old source tree")
    ap.add_argument("--after", type=Path, default=ROOT, help="default: this tree")
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--controllers", default=",".join(CONTROLLERS))
    ap.add_argument("--out", type=Path, default=None)
    args = ap.parse_args(argv)
    report: dict = {"before": str(args.before), "after": str(args.after),
                    "load_average_start": list(os.getloadavg()), "controllers": {}}
    for ctrl in args.controllers.split(","):
        one(args.before, ctrl, 1)   # compile or load each tree's cache outside the timing
        one(args.after, ctrl, 1)
        rows = [(one(args.before, ctrl, args.seeds), one(args.after, ctrl, args.seeds))
                for _ in range(args.rounds)]
        b = statistics.median(r[0] for r in rows)
        a = statistics.median(r[1] for r in rows)
        report["controllers"][ctrl] = {
            "before_robot_steps_per_s_cpu": b, "after_robot_steps_per_s_cpu": a,
            "speedup": a / b, "rounds": [{"before": r[0], "after": r[1]} for r in rows]}
        print(f"{ctrl}: before {b:,.0f} after {a:,.0f} robot-steps/s: {a / b:.2f}x", flush=True)
    report["load_average_end"] = list(os.getloadavg())
    if args.out:
        args.out.write_text(json.dumps(report, indent=2) + "\n")
    return report


if __name__ == "__main__":
    main()
