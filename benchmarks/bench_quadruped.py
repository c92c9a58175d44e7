"""Speed of the planar quadruped: simulation vs real time, and the study's wall time.

    python benchmarks/bench_quadruped.py [--out benchmarks/results/quadruped.json] [--repeats 5]

Measures on ONE core (this process, serial), medians over ``--repeats``:

* episode speed as a multiple of real time (simulated s / wall s) for a
  standing pose, a scripted trot on the ground, and the 24-IHU network driving
  the robot in the air and on the ground (the evolution's inner loop);
* ``robot.evaluate`` wall time per evaluation for each stage's task;
* the wall time of the full study protocol (``studies/quadruped_stages.py``:
  30 populations, GA population 100, staged + single-stage baseline) on 2
  cores, ESTIMATED as evaluations x measured time / 2 with full-length
  episodes (an upper bound: stage-4 episodes that fall stop early), and the
  same estimate for the committed reduced study.

Writes one JSON file and prints it.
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
from legged.quadruped import robot  # noqa: E402
from legged.quadruped.episode import ConstantPose, SineGait, simulate  # noqa: E402
from legged.quadruped.spec import N_JOINTS, QuadrupedSpec, stance_angle  # noqa: E402
from legged.quadruped.tasks import TROT, QuadrupedTask  # noqa: E402
from swarm.kernels import rng  # noqa: E402


def _median_time(fn, repeats: int) -> float:
    fn()                                   # warm-up (numba compile / caches)
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def _genome(scale: float) -> np.ndarray:
    n = robot.build_network().n_params
    return np.array([rng.uniform_range(1, rng.STREAM_PLUGIN, 0, i, 0, -scale, scale)
                     for i in range(n)])


def _study_evaluations(protocol: str, populations: int, pop_size: int) -> dict[str, int]:
    """Evaluations per task kind for ``populations`` runs of ``protocol``."""
    out: dict[str, int] = {}
    for st in robot.stages(protocol):
        key = st.task.kind
        out[key] = out.get(key, 0) + populations * pop_size * st.generations * st.episodes
    return out


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="benchmarks/results/quadruped.json")
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args(argv)
    spec = QuadrupedSpec()
    stance = np.array([stance_angle(spec, j) for j in range(N_JOINTS)])
    duration = 8.0
    act = np.ones(24, dtype=bool)
    g = _genome(0.3)      # small random weights: the robot keeps moving without falling

    cases = {
        "stand_ground": lambda: simulate(spec, ConstantPose(stance), duration, "ground"),
        "sine_trot_ground": lambda: simulate(spec, SineGait(spec, 1.2, 0.4, TROT), duration,
                                             "ground", stop_on_fall=False),
        "network_air": lambda: robot.run(g, act, QuadrupedTask("phase", duration=duration),
                                         0),
        "network_ground": lambda: robot.run(g, act, QuadrupedTask("walk", duration=duration),
                                            0, stop_on_fall=False),
    }
    realtime = {}
    for name, fn in cases.items():
        realtime[name] = duration / _median_time(fn, args.repeats)

    eval_time = {}
    for st in robot.stages("staged"):
        task = st.task
        eval_time[task.kind] = _median_time(
            lambda task=task: robot.evaluate(g, act, task, 0), args.repeats)

    def estimate(populations: int, pop_size: int, size: str, cores: int = 2) -> dict:
        total = 0.0
        evals = {}
        for design in ("staged", "single"):
            e = _study_evaluations(design + size, populations, pop_size)
            evals[design] = e
            total += sum(n * eval_time[k] for k, n in e.items())
        return {"populations": populations, "pop_size": pop_size,
                "protocols": [f"staged{size}", f"single{size}"], "evaluations": evals,
                "cores": cores, "wall_s_estimate": total / cores,
                "wall_h_estimate": total / cores / 3600}

    result = {
        "machine": machine(),
        "spec": {"physics_dt": spec.physics_dt, "servo_dt": spec.servo_dt,
                 "control_dt": spec.control_dt, "episode_s": duration},
        "repeats": args.repeats,
        "realtime_factor_one_core": realtime,
        "evaluate_s": eval_time,
        "full_study_estimate": estimate(30, 100, ""),
        "reduced_study_estimate": estimate(10, 30, "_reduced"),
        "note": "estimates use full-length episodes (upper bound) and assume 2 free cores",
    }
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(result, indent=1) + "\n")
    print(json.dumps(result, indent=1))
    return result


if __name__ == "__main__":
    main()
