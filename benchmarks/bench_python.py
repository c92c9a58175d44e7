"""Python controllers: the batch path beside the compiled loop and the per-robot Python path.

    python benchmarks/bench_python.py --out benchmarks/bench_python.json
    python benchmarks/bench_python.py --quick                      # smoke, seconds

random_walk's rules three ways, and two references, in one process, on the same worlds
and seeds:

- ``compiled``: the compiled ``random_walk`` in the compiled loop (``swarm.step``);
- ``batch_numpy``: ``random_walk_numpy``, one NumPy ``decide_batch`` per step between
  the compiled stages (``swarm.batch``); its runs are bit-identical to the compiled
  ones, which this benchmark checks again on the worlds it times;
- ``per_robot_python``: random_walk's ``decide`` source run as plain Python, called
  once per robot and step by the Python driver (``swarm.step.python_advance``);
- ``batch_floor``: a batch controller of four column writes (every robot cruises):
  the cost of the batch path around the Python call, for comparison (other
  dynamics than random_walk's, so no state comparison);
- ``batch_compiled_rows``: the compiled random_walk ``decide`` over every row in one
  compiled call, through the batch path (``swarm.batch.as_batch``): the batch path's
  cost with random_walk's own dynamics, so that the NumPy batch's excess over it is
  what its ``decide_batch`` costs (its runs are the compiled ones too, checked).

Beside them, the RL environments' steps per CPU second on the canonical scenario with a
fixed action (``ForagingEnv``: one learning robot, random_walk driving the other through
one compiled call a step; ``ForagingParallelEnv``: every robot an agent), when the ``rl``
extra is installed.

Worlds: the canonical one for 2 robots, ``swarm.constant_density_scenario`` for 100
and 1,000 (the robot density of the canonical arena). Each point steps a built world
the same number of steps (``STEPS``) on every path after ``WARMUP`` untimed ones,
without records; its rate is robot-steps per CPU second of this thread
(``time.thread_time``), the median of the repeats, in which the paths take turns. The
machine's load average is recorded beside the numbers, since the VM is shared: compare
the paths within one run.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402

import swarm  # noqa: E402
from benchmarks.machine import machine  # noqa: E402
from controllers import random_walk  # noqa: E402
from controllers.random_walk_numpy import CONTROLLER as RW_NUMPY  # noqa: E402
from swarm.batch import (  # noqa: E402
    BatchController,
    BatchStepper,
    as_batch,
    batch_advance,
    is_batch,
)
from swarm.controller import (  # noqa: E402
    CMD_GRIP,
    CMD_HEADING,
    CMD_MODE,
    CMD_SPEED,
    GRIP_PICK,
    MODE_HEADING,
    OBS_THETA,
    PythonController,
    params_to_array,
)
from swarm.params import steps_per  # noqa: E402
from swarm.run import senses_of  # noqa: E402
from swarm.step import STATUS_FAULT, STATUS_OK, compiled_advance, python_advance  # noqa: E402

ROBOTS = (2, 100, 1000)
WARMUP = 20
SEEDS = (11, 12, 13, 14, 15)
#: steps timed per repeat at each robot count, the same window for every path (the
#: per-robot Python path, ~50x slower than the compiled one, sets the budget)
STEPS = {2: 20_000, 100: 2_000, 1000: 400}
TARGETS = {"batch_numpy_at_100": 1e6, "batch_numpy_at_1000": 3e6,
           "batch_over_per_robot_at_100": 10.0}


class PerRobotRandomWalk(PythonController):
    """random_walk's rules as plain Python: its ``decide``'s source, one call per robot."""

    name = "random_walk (per-robot Python)"
    Params = random_walk.Params
    senses = frozenset()

    def init_memory(self, params: Any, n_robots: int) -> np.ndarray:
        return random_walk.init_memory(params, n_robots)

    def decide(self, obs, memory, params, seed, robot, step, out) -> None:  # noqa: ANN001
        random_walk.decide.py_func(obs, memory, params, seed, robot, step, out)


class StraightBatch(BatchController):
    """The floor of the batch path: a ``decide_batch`` of four column writes (every robot
    cruises along its heading, gripper ready): what the path costs around the Python call."""

    name = "straight_batch"
    senses = frozenset()

    def decide_batch(self, obs, memory, params, seed, step, out) -> None:  # noqa: ANN001
        out[:, CMD_MODE] = MODE_HEADING
        out[:, CMD_HEADING] = obs[:, OBS_THETA]
        out[:, CMD_SPEED] = 0.1
        out[:, CMD_GRIP] = GRIP_PICK


PATHS = {"compiled": random_walk.CONTROLLER, "batch_numpy": RW_NUMPY,
         "per_robot_python": PerRobotRandomWalk(), "batch_floor": StraightBatch(),
         "batch_compiled_rows": as_batch(random_walk.CONTROLLER)}


def scenario_for(n: int) -> swarm.Scenario:
    return swarm.canonical_scenario() if n == 2 else swarm.constant_density_scenario(n)


def step_world(world: swarm.World, ctrl: Any, n_steps: int, warmup: int) -> tuple[float, Any]:
    """(CPU s of ``n_steps`` steps after ``warmup`` untimed ones, the final memory), driven
    as ``swarm.run`` drives it (chunks of 60 s, an overflowed puck grid grown between them)
    without records."""
    params = ctrl.make_params()
    memory = np.ascontiguousarray(ctrl.init_memory(params, world.robots.xy.shape[0]),
                                  dtype=np.float64)
    cparams = params_to_array(params)
    batch = is_batch(ctrl)
    stepper = BatchStepper(world) if batch else None
    loop = compiled_advance(world.wp, world.robots, world.pucks, world.obst, world.pgrid,
                            world.rgrid, world.scratch) if ctrl.compiled else None
    chunk = steps_per(60.0, world.wp.dt)
    status = world.scratch.status
    step = 0
    c0 = time.thread_time()
    while step < warmup + n_steps:
        if step == warmup:
            c0 = time.thread_time()
        end = warmup if step < warmup else warmup + n_steps
        k = min(chunk - step % chunk, end - step)
        if batch:
            done, _ = batch_advance(ctrl, stepper, step, k, memory, cparams)
        else:
            args = (step, k, world.seed, world.wp, world.robots, world.pucks, world.obst,
                    world.pgrid, world.rgrid, world.scratch, memory, cparams, world.mask_ones)
            done = loop(ctrl.decide, *args) if loop is not None else \
                python_advance(ctrl.decide, *args)[0]
        step += done
        if status[0] == STATUS_FAULT:
            raise RuntimeError(f"{ctrl.name} faulted at robot {status[1]}, step {status[3]}")
        if world.pgrid.shape[2] != 0:
            world.rebuild_puck_grid()
        if status[0] != STATUS_OK:
            raise RuntimeError(f"{ctrl.name}: the run stopped early (status {status[0]})")
    return time.thread_time() - c0, memory


def measure(n: int, repeats: int, scale: float) -> dict:
    """Every path at ``n`` robots over the same steps of the same worlds: median
    robot-steps per CPU s, and whether the batch path's final state equals the compiled
    one's. The paths take turns within each repeat, so a change in the shared machine's
    speed falls on all of them alike (each repeat's rates, in turn order, are kept)."""
    scenario = scenario_for(n)
    pucks = swarm.World(scenario, SEEDS[0], frozenset()).pucks.xy.shape[0]
    steps = max(20, int(STEPS[n] * scale))
    out: dict[str, Any] = {"robots": n, "pucks": pucks, "steps": steps}
    rates: dict[str, list] = {name: [] for name in PATHS}
    finals: dict[str, list] = {name: [] for name in PATHS}
    for r in range(repeats):
        for name, ctrl in PATHS.items():
            world = swarm.World(scenario, SEEDS[r % len(SEEDS)], senses_of(ctrl))
            cpu, memory = step_world(world, ctrl, steps, WARMUP)
            rates[name].append(steps * n / cpu)
            finals[name].append((world.robots.xy.copy(), world.pucks.xy.copy(), memory))
    for name in PATHS:   # rates[k] of every path come from the same world, seed and steps
        out[name] = {"rates": rates[name],
                     "median_robot_steps_per_cpu_s": statistics.median(rates[name])}

    # the batch paths' final states against the compiled path's, same seed and steps
    def same(path: str) -> list[bool]:
        return [bool(np.array_equal(b[0], c[0]) and np.array_equal(b[1], c[1])
                     and np.array_equal(b[2], c[2]))
                for b, c in zip(finals[path], finals["compiled"], strict=True)]

    out["batch_equals_compiled"] = same("batch_numpy")
    out["compiled_rows_equal_compiled"] = same("batch_compiled_rows")
    med = {k: out[k]["median_robot_steps_per_cpu_s"] for k in PATHS}
    out["batch_over_per_robot"] = med["batch_numpy"] / med["per_robot_python"]
    out["batch_over_compiled"] = med["batch_numpy"] / med["compiled"]
    return out


ENV_STEPS = 3000   # environment steps timed per repeat (a tenth with --quick)


def measure_envs(repeats: int, scale: float) -> dict:
    """Environment steps per CPU second on the canonical scenario, a fixed action: the
    single-agent ``ForagingEnv`` (robot 0 learns, random_walk drives the other) and the
    ``ForagingParallelEnv`` (every robot an agent, one action dict built once). Skipped
    without the ``rl`` extra."""
    try:
        from swarm.envs import ForagingEnv, ForagingParallelEnv
    except ImportError as exc:
        return {"skipped": f"the rl extra is not installed ({exc})"}
    steps = max(50, int(ENV_STEPS * scale))
    scenario = swarm.canonical_scenario()
    n = scenario.robots.count
    cruise = np.array([0.1, 0.0, float(GRIP_PICK)])   # velocity mode: v, omega, grip

    def rate(env: Any, action: Any) -> float:   # env steps per CPU second
        env.reset(seed=SEEDS[0])
        for _ in range(WARMUP):
            env.step(action)
        c0 = time.thread_time()
        for _ in range(steps):
            env.step(action)
        return steps / (time.thread_time() - c0)

    def single() -> float:
        return rate(ForagingEnv(scenario, max_steps=steps + WARMUP + 1), cruise)

    def parallel() -> float:
        env = ForagingParallelEnv(scenario, max_steps=steps + WARMUP + 1)
        return rate(env, {a: cruise for a in env.possible_agents})

    out: dict[str, Any] = {"scenario": "canonical", "robots": n, "steps": steps}
    for name, fn in (("ForagingEnv", single), ("ForagingParallelEnv", parallel)):
        rates = [fn() for _ in range(repeats)]
        out[name] = {"env_steps_per_cpu_s": statistics.median(rates), "rates": rates,
                     "robot_steps_per_cpu_s": statistics.median(rates) * n}
    return out


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--quick", action="store_true", help="a tenth of the steps, one repeat")
    ap.add_argument("--out", default=None, help="JSON file (default: print only)")
    args = ap.parse_args(argv)
    repeats, scale = (1, 0.1) if args.quick else (args.repeats, 1.0)
    load0 = os.getloadavg()
    points = [measure(n, repeats, scale) for n in ROBOTS]
    by_n = {p["robots"]: p for p in points}
    b100 = by_n[100]["batch_numpy"]["median_robot_steps_per_cpu_s"]
    b1000 = by_n[1000]["batch_numpy"]["median_robot_steps_per_cpu_s"]
    report = {
        "benchmark": "bench_python", "repeats": repeats, "quick": args.quick,
        "warmup_steps": WARMUP,
        "machine": {**machine(), "load_average_start": load0,
                    "load_average_end": os.getloadavg()},
        "points": points,
        "environments": measure_envs(repeats, scale),
        "targets": TARGETS,
        "met": {"batch_numpy_at_100": b100 >= TARGETS["batch_numpy_at_100"],
                "batch_numpy_at_1000": b1000 >= TARGETS["batch_numpy_at_1000"],
                "batch_over_per_robot_at_100":
                    by_n[100]["batch_over_per_robot"] >= TARGETS["batch_over_per_robot_at_100"]},
    }
    print(f"{'robots':>7} {'compiled':>14} {'batch NumPy':>14} {'per-robot Py':>14} "
          f"{'batch floor':>14} {'batch rows':>14}  batch/per-robot  batch/compiled  "
          f"batch == compiled")
    for p in points:
        rates = [p[k]["median_robot_steps_per_cpu_s"] for k in PATHS]
        print(f"{p['robots']:>7} " + " ".join(f"{r / 1e6:>12.3f} M" for r in rates)
              + f"  {p['batch_over_per_robot']:>14.1f}x {p['batch_over_compiled']:>14.2f}x  "
              f"{all(p['batch_equals_compiled']) and all(p['compiled_rows_equal_compiled'])}")
    envs = report["environments"]
    if "skipped" in envs:
        print(f"environments: {envs['skipped']}")
    else:
        print("environments (canonical, " + ", ".join(
            f"{k} {envs[k]['env_steps_per_cpu_s']:,.0f} steps/s" for k in
            ("ForagingEnv", "ForagingParallelEnv")) + ")")
    print(f"load average {load0[0]:.2f} -> {report['machine']['load_average_end'][0]:.2f}; "
          f"targets met: {report['met']}")
    if args.out:
        Path(args.out).write_text(json.dumps(report, indent=2) + "\n")
        print(f"written {args.out}")
    return report


if __name__ == "__main__":
    main()
