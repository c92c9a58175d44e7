"""Engine speed: robot-steps per second, full canonical run, cached start-up.

    python benchmarks/bench_engine.py --out benchmarks/bench_engine.json

- Canonical scenario (2 robots, 49 pucks, random_walk): robot-steps/s as the
  median of ``--repeats`` full 8-hour runs after compilation, measured in CPU
  time of this thread (the machine is shared; wall time is reported too).
  Target: >= 5,000,000 robot-steps/s on one core (it was 2,000,000).
- The same density with 10, 100 and 1000 robots (arena and pucks scaled),
  for a fixed number of steps.
- Start-up: a fresh process that imports swarm and starts simulating from the
  numba cache (target: within 3 s), and the cold compile time of the loop.
- Peers, same scenario, seeds and steps, in this run: the plain NumPy step
  (``benchmarks/numpy_baseline.py``) and the engine's own loop run as pure Python
  (``benchmarks/python_loop.py``, numba's JIT off, in a subprocess); each against the
  compiled engine over the same steps from the start, final states compared.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

import swarm

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from benchmarks import numpy_baseline as nb  # noqa: E402
from benchmarks.machine import machine  # noqa: E402
from benchmarks.python_loop import step_world, world_digest  # noqa: E402
from swarm.run import resolve_controller, senses_of  # noqa: E402
from swarm.step import compiled_advance  # noqa: E402


def timed_run(scenario: swarm.Scenario, controller: str, seed: int) -> tuple[float, float, int]:
    """(cpu seconds, wall seconds, robot-steps) of one run."""
    c0, w0 = time.thread_time(), time.perf_counter()
    res = swarm.run(scenario, controller, seed=seed)
    return time.thread_time() - c0, time.perf_counter() - w0, res.n_steps * scenario.robots.count


def rate(scenario: swarm.Scenario, controller: str, repeats: int) -> dict:
    swarm.run(swarm.apply_overrides(scenario, ["time.limit_s=1"]), controller, seed=0)  # compile
    rows = [timed_run(scenario, controller, seed) for seed in range(1, repeats + 1)]
    cpu = statistics.median(r[0] for r in rows)
    wall = statistics.median(r[1] for r in rows)
    steps = statistics.median(r[2] for r in rows)
    return {"robots": scenario.robots.count, "pucks": len(swarm.World(scenario, 0).pucks.holder),
            "robot_steps": steps, "median_cpu_s": cpu, "median_wall_s": wall,
            "robot_steps_per_s_cpu": steps / cpu, "robot_steps_per_s_wall": steps / wall,
            "repeats": repeats}


def engine_steps(seed: int, steps: int, controller: str) -> tuple[float, swarm.World]:
    """CPU seconds of the compiled engine's first ``steps`` steps of the canonical world."""
    w = swarm.World(swarm.canonical_scenario(), seed, senses_of(resolve_controller(controller)))
    loop = compiled_advance(w.wp, w.robots, w.pucks, w.obst, w.pgrid, w.rgrid, w.scratch)
    return step_world(w, controller, steps, loop), w


def peers(seeds: list[int], numpy_steps: int, python_steps: int, controller: str) -> dict:
    """The NumPy step and the pure-Python loop against the engine, same seeds and steps."""
    robots = swarm.canonical_scenario().robots.count
    eng_np, npy, np_same, eng_py, py, py_same = [], [], [], [], [], []
    ctrl = resolve_controller(controller)
    for seed in seeds:
        cpu, w = engine_steps(seed, numpy_steps, controller)
        eng_np.append(cpu)
        bw = nb.NumpyWorld(swarm.canonical_scenario(), seed, senses_of(ctrl))
        c0 = time.thread_time()
        nb.run_steps(bw, ctrl, numpy_steps)
        npy.append(time.thread_time() - c0)
        np_same.append(bool(all(np.array_equal(a, b) for a, b in (
            (w.robots.xy, bw.xy), (w.robots.theta, bw.theta), (w.pucks.xy, bw.puck_xy),
            (w.pucks.holder, bw.puck_holder), (w.pucks.level, bw.puck_level)))))
        cpu, w = engine_steps(seed, python_steps, controller)
        eng_py.append(cpu)
        out = subprocess.run([sys.executable, str(ROOT / "benchmarks" / "python_loop.py"),
                              "--steps", str(python_steps), "--seed", str(seed),
                              "--controller", controller], capture_output=True, text=True,
                             check=True, env=dict(os.environ, NUMBA_DISABLE_JIT="1"), cwd=ROOT)
        row = json.loads(out.stdout.strip().splitlines()[-1])
        py.append(row["cpu_s"])
        py_same.append(row["final_world_sha256"] == world_digest(w))
    med = statistics.median
    rs_np, rs_py = numpy_steps * robots, python_steps * robots
    return {"controller": controller, "seeds": seeds, "robots": robots,
            "numpy": {"steps": numpy_steps, "engine_robot_steps_per_s_cpu": rs_np / med(eng_np),
                      "peer_robot_steps_per_s_cpu": rs_np / med(npy),
                      "ratio_cpu": med(npy) / med(eng_np), "final_states_identical": np_same},
            "python_loop": {"steps": python_steps,
                            "engine_robot_steps_per_s_cpu": rs_py / med(eng_py),
                            "peer_robot_steps_per_s_cpu": rs_py / med(py),
                            "ratio_cpu": med(py) / med(eng_py),
                            "final_states_identical": py_same},
            "note": "engine, NumPy and pure-Python loop timed over the same first steps of "
                    "the canonical world (CPU time of the measuring thread; the pure-Python "
                    "loop's in its own process)"}


def startup(controller: str) -> dict:
    """Seconds from a new interpreter to the end of a one-record run (numba cache warm)."""
    code = ("import time; t0 = time.perf_counter(); import swarm; "
            "s = swarm.apply_overrides(swarm.Scenario(), ['time.limit_s=1']); "
            f"swarm.run(s, {controller!r}, seed=0); print(time.perf_counter() - t0)")
    times = []
    for _ in range(3):
        out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                             check=True)
        times.append(float(out.stdout.strip().splitlines()[-1]))
    return {"median_s": statistics.median(times), "all_s": times}


def cold_compile(controller: str) -> float:
    """Seconds to import and run once with an empty numba cache (a fresh cache dir)."""
    with tempfile.TemporaryDirectory() as d:
        env = dict(os.environ, NUMBA_CACHE_DIR=d)
        code = ("import time; t0 = time.perf_counter(); import swarm; "
                "s = swarm.apply_overrides(swarm.Scenario(), ['time.limit_s=1']); "
                f"swarm.run(s, {controller!r}, seed=0); print(time.perf_counter() - t0)")
        out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                             check=True, env=env)
        return float(out.stdout.strip().splitlines()[-1])


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", type=Path, default=Path("benchmarks/bench_engine.json"))
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--controller", default="random_walk")
    ap.add_argument("--quick", action="store_true", help="short runs (smoke test)")
    args = ap.parse_args(argv)

    canonical = swarm.canonical_scenario()
    if args.quick:
        canonical = swarm.apply_overrides(canonical, ["time.limit_s=60"])
    report: dict = {"machine": machine(), "controller": args.controller,
                    "command": " ".join(["python"] + sys.argv)}
    report["canonical"] = rate(canonical, args.controller, 1 if args.quick else args.repeats)
    report["canonical"]["target_robot_steps_per_s"] = 5_000_000
    report["canonical_full_run_wall_s"] = report["canonical"]["median_wall_s"]
    report["density"] = []
    for n in (10, 100, 1000):
        steps = 60 if args.quick else max(100, 400_000 // n)
        s = swarm.apply_overrides(swarm.constant_density_scenario(n, canonical),
                                  [f"time.limit_s={steps * canonical.time.dt!r}",
                                   "time.record_every_s=1e7"])
        report["density"].append(rate(s, args.controller, 1 if args.quick else 3))
    report["peers"] = peers([1, 2, 3] if not args.quick else [1], 60 if args.quick else 3000,
                            30 if args.quick else 1500, args.controller)
    report["startup_cached"] = startup(args.controller)
    report["startup_cached"]["target_s"] = 3.0
    if not args.quick:
        report["cold_compile_s"] = cold_compile(args.controller)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(report, indent=2) + "\n")
    print(json.dumps(report, indent=2))
    return report


if __name__ == "__main__":
    main()
