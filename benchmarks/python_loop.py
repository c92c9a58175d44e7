"""The engine's own step loop run as plain Python (numba's JIT switched off): a pure-Python
loop of exactly the same model, for the speed comparison in ``bench_engine``.

    NUMBA_DISABLE_JIT=1 python benchmarks/python_loop.py --steps 2000 --seed 1

``swarm.step._advance_py`` and every kernel it calls run as the Python source they are
written in, on the same numpy arrays, element by element. Prints one JSON line: the CPU
seconds (``time.thread_time``) of the steps, the robot-steps, and a sha256 of the final
world (robot poses and velocities, puck positions, levels and holders), which
``bench_engine`` compares with the compiled engine's world after the same steps.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import sys
import time
import warnings
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402

import swarm  # noqa: E402
from controllers.api import params_to_array  # noqa: E402
from swarm.run import resolve_controller, senses_of  # noqa: E402
from swarm.step import STATUS_OK, _advance_py  # noqa: E402


def world_digest(world: swarm.World) -> str:
    """sha256 of the state a run carries from step to step."""
    h = hashlib.sha256()
    r, p = world.robots, world.pucks
    for a in (r.xy, r.theta, r.v, r.omega, r.holding, p.xy, p.level, p.holder):
        h.update(np.ascontiguousarray(a).tobytes())
    return h.hexdigest()


def step_world(world: swarm.World, controller: str, n_steps: int, loop=None) -> float:
    """Step ``world`` ``n_steps`` steps in chunks of one record interval, with ``loop``
    (default: ``_advance_py`` as it is, compiled or not); returns CPU seconds."""
    ctrl = resolve_controller(controller)
    params = ctrl.make_params()
    n = world.robots.xy.shape[0]
    memory = np.ascontiguousarray(ctrl.init_memory(params, n), dtype=np.float64)
    cparams = params_to_array(params)
    loop = loop or _advance_py
    chunk = int(world.wp.record_steps)
    step = 0
    c0 = time.thread_time()
    while step < n_steps:
        step += loop(ctrl.decide, step, min(chunk, n_steps - step), world.seed, world.wp,
                     world.robots, world.pucks, world.obst, world.pgrid, world.rgrid,
                     world.scratch, memory, cparams, world.mask_ones)
        if world.pgrid.shape[2] != 0:
            world.rebuild_puck_grid()
        if world.scratch.status[0] != STATUS_OK:
            raise RuntimeError(f"status {world.scratch.status.tolist()}")
    return time.thread_time() - c0


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--steps", type=int, default=2000)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--controller", default="random_walk")
    args = ap.parse_args(argv)
    if os.environ.get("NUMBA_DISABLE_JIT") != "1":
        raise SystemExit("run with NUMBA_DISABLE_JIT=1 (else this is the compiled engine)")
    # the random hash multiplies uint64s modulo 2**64 on purpose; numpy warns of it
    warnings.filterwarnings("ignore", "overflow encountered", RuntimeWarning)
    s = swarm.canonical_scenario()
    world = swarm.World(s, args.seed, senses_of(resolve_controller(args.controller)))
    cpu = step_world(world, args.controller, args.steps)
    out = {"cpu_s": cpu, "robot_steps": args.steps * s.robots.count,
           "final_world_sha256": world_digest(world)}
    print(json.dumps(out))
    return out


if __name__ == "__main__":
    main()
