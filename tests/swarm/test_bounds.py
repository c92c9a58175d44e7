"""Every kernel stays inside its arrays: short runs of every built-in controller on small
worlds that reach each code path (the whole-arena detectors by brute force and by the
grid method, a finite detector range, obstacles, Beckers' scoop, two threads), compiled
with numba's bounds checking in a fresh cache. The engine's kernels index without checks
for speed, so an index one past the end (an array allocated one row short, a loop bound off
by one) would otherwise read or write a neighbour's memory silently."""

import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]

SCRIPT = r"""
import swarm
from swarm import registry
from swarm.controller import Controller
base = swarm.apply_overrides(swarm.canonical_scenario(), [
    "arena.width=0.8", "arena.height=0.6", "robots.count=5", "pucks.grid_rows=5",
    "pucks.grid_cols=6", "time.limit_s=40", "time.record_every_s=10"])
worlds = {
    "brute force": base,
    "grid method": swarm.apply_overrides(base, ["engine.conc_grid_min_pucks=1"]),
    "finite range": swarm.apply_overrides(base, ["sensors.concentration_range=0.3"]),
    "obstacles": swarm.scenario.build_scenario({
        "arena": {"width": 0.8, "height": 0.6}, "robots": {"count": 5},
        "pucks": {"layout": "random", "count": 30},
        "time": {"limit_s": 40, "record_every_s": 10},
        "obstacles": [{"kind": "circle", "x": 0.15, "y": 0.5, "radius": 0.04},
                      {"kind": "rect", "x": 0.7, "y": 0.1, "width": 0.08, "height": 0.04,
                       "angle_deg": 30}]}),
    "threads": swarm.apply_overrides(base, ["engine.threads=2"]),
}
for name in registry.names():
    if not isinstance(registry.get(name), Controller):
        continue   # Python controllers run as Python: nothing compiled to check
    for label, s in worlds.items():
        swarm.run(s, name, seed=3)
beckers = swarm.apply_overrides(swarm.load_scenario("beckers1994"), ["time.limit_s=60"])
swarm.run(beckers, "random_walk", seed=3)
print("ok")
"""


def test_every_kernel_stays_inside_its_arrays(tmp_path):
    env = dict(os.environ, NUMBA_BOUNDSCHECK="1", NUMBA_CACHE_DIR=str(tmp_path / "numba"))
    out = subprocess.run([sys.executable, "-c", SCRIPT], capture_output=True, text=True,
                         env=env, cwd=ROOT, timeout=1200)
    assert out.returncode == 0, out.stderr[-3000:]
    assert out.stdout.strip().endswith("ok")
