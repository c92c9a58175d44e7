"""The engine's loop run as plain Python (numba's JIT off) steps the same world as the
compiled loop: the pure-Python peer of bench_engine, and a guard that every kernel still
runs as Python (a kernel that only works compiled breaks the JIT-off path)."""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


@pytest.mark.parametrize("controller", ["random_walk", "immune_amygdala_advisor"])
def test_the_loop_run_as_python_steps_the_same_world_as_the_compiled_loop(controller):
    from benchmarks.bench_engine import engine_steps
    from benchmarks.python_loop import world_digest
    env = dict(os.environ, NUMBA_DISABLE_JIT="1")
    out = subprocess.run([sys.executable, str(ROOT / "benchmarks" / "python_loop.py"),
                          "--steps", "300", "--seed", "1", "--controller", controller],
                         capture_output=True, text=True, env=env, cwd=ROOT, check=True)
    python = json.loads(out.stdout.strip().splitlines()[-1])
    _, world = engine_steps(1, 300, controller)
    assert python["robot_steps"] == 600
    assert python["final_world_sha256"] == world_digest(world)
