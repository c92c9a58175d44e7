"""Scale benchmark: robot-steps/s from 2 to 10,000 robots, and the NumPy baseline.

    python benchmarks/bench_scale.py --out benchmarks/bench_scale.json
    python benchmarks/bench_scale.py --quick --out /tmp/scale.json     # < 1 minute

Measured, all in one process unless said otherwise:

- ``scale``: for each controller (random_walk and the heaviest registered
  one, the latter also with concentration detectors of ``RANGED_M`` m range),
  robots n in (2, 10, 100, 1000, 10000) at the canonical robot density
  (arena side 1.5 m * sqrt(n / 2), ``swarm.constant_density_scenario``, grid
  of about 49 * n / 2 pucks), the 10,000-robot point with 100,000 pucks (a
  250 x 400 grid), plus the named point (10 robots, 490 pucks: 14 x 35 grid).
  Each point steps a built world a fixed number of steps after
  ``WARMUP_STEPS`` untimed ones (world construction is timed separately and
  excluded; there is no recording); median of the repeats, in CPU time of
  this thread (``time.thread_time``) and wall time.
- ``canonical``: full ``swarm.run`` of the canonical scenario (2 robots, 49
  pucks, until one cluster or 8 h), median robot-steps/s over seeds.
- ``numpy_baseline``: ``benchmarks/numpy_baseline.py`` against the engine on
  the canonical scenario, same seeds and steps, in this process; the final
  states are compared (they are bit-identical) and the speed ratio reported.
- ``compile``: seconds from a new interpreter to the end of a 1-s run with an
  empty ``NUMBA_CACHE_DIR`` (cold compile), and with the cache warm.
- ``memory``: a subprocess runs 10,000 robots and 100,000 pucks through
  ``swarm.run``; peak resident set (``ru_maxrss``), the resident set after
  imports and warm-up, and the tracemalloc peak of the run (numpy arrays).

The machine is shared: load averages at start and end are in the JSON, and
every ratio is computed from numbers of this one run.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402

import swarm  # noqa: E402
from benchmarks import numpy_baseline as nb  # noqa: E402
from benchmarks.machine import machine  # noqa: E402
from swarm import registry  # noqa: E402
from swarm.controller import params_to_array  # noqa: E402
from swarm.params import steps_per  # noqa: E402
from swarm.run import senses_of  # noqa: E402
from swarm.step import STATUS_FAULT, STATUS_OK, compiled_advance, python_advance  # noqa: E402

SIZES = (2, 10, 100, 1000, 10000)
PUCK_CAP = 100_000
CAP_GRID = (250, 400)            # rows x cols = 100,000 pucks exactly, for n = 10,000
NAMED_SMALL = (10, 490, 14, 35)  # robots, pucks, rows, cols: the reference point
NAMED_LARGE = (10000, 100_000)
HEAVY = "immune_amygdala_advisor"
HEAVY_FALLBACK = ("immune_amygdala", "immune")  # measured instead, with a note, if absent
RANGED_M = 1.5                   # m, the optional concentration range of the ranged series

WARMUP_STEPS = 10                # untimed steps before each timed repeat of a scale point
REBUILD_EVERY_S = 60.0           # s, swarm.run's default record interval (grid rebuild cadence)
TARGET_COST_RATIO = 2.0          # cost/robot-step at (10k, 100k) over (10, 490)
TARGET_CANONICAL = 5_000_000     # robot-steps/s on one core
TARGET_BASELINE_RATIO = 20.0     # engine over NumPy on the canonical scenario
TARGET_MEMORY_MB = 200.0         # peak memory for 10k robots, 100k pucks


# ---- machine -------------------------------------------------------------------

def load_average() -> list[float] | None:
    try:
        return list(os.getloadavg())
    except OSError:
        return None


# ---- scenarios -------------------------------------------------------------------

def scale_scenario(n: int, pucks: int | None = None, grid: tuple[int, int] | None = None,
                   steps: int = 1) -> swarm.Scenario:
    """``n`` robots at canonical density; the grid of pucks given, or ~49 n / 2 (capped)."""
    s = swarm.constant_density_scenario(n)
    over = [f"time.limit_s={steps * s.time.dt!r}", "time.record_every_s=1e7"]
    if grid is None and s.pucks.grid_rows * s.pucks.grid_cols > PUCK_CAP:
        grid = CAP_GRID
    if grid is not None:
        over += [f"pucks.grid_rows={grid[0]}", f"pucks.grid_cols={grid[1]}"]
    s = swarm.apply_overrides(s, over)
    if pucks is not None and s.pucks.grid_rows * s.pucks.grid_cols != pucks:
        raise ValueError(f"grid {grid} does not give {pucks} pucks")
    return s


def scale_points(sizes: tuple[int, ...], quick: bool) -> list[dict[str, Any]]:
    """(label, scenario) of every point: the size series and the two named points."""
    points = []
    for n in sizes:
        points.append({"label": f"n={n}", "scenario": scale_scenario(n)})
    if not quick or 10 in sizes:
        n, p, r, c = NAMED_SMALL
        points.append({"label": "named_small", "scenario": scale_scenario(n, p, (r, c))})
    return points


# ---- timing the engine -------------------------------------------------------------

def resolve(name: str) -> Any:
    ctrl = registry.get(name)
    return ctrl, ctrl.make_params()


class WorldDriver:
    """A built world stepped on from call to call (``run(n)``: cpu s, wall s and
    overflowed-grid rebuilds of the next n steps), driven like ``swarm.run`` (chunks of
    one default record interval, the puck grid rebuilt between chunks on overflow) but
    without recording."""

    def __init__(self, world: swarm.World, ctrl: Any, params: Any) -> None:
        n = world.robots.xy.shape[0]
        self.world, self.ctrl = world, ctrl
        self.memory = np.ascontiguousarray(ctrl.init_memory(params, n), dtype=np.float64)
        self.cparams = params_to_array(params)
        self.loop = compiled_advance(world.wp, world.robots, world.pucks, world.obst,
                                     world.pgrid, world.rgrid, world.scratch) \
            if ctrl.compiled else None
        # swarm.run rebuilds an overflowed puck grid between record intervals; keep that
        # cadence (the default 60 s) even though this driver records nothing
        self.chunk = steps_per(REBUILD_EVERY_S, world.wp.dt)
        self.step = 0

    def run(self, n_steps: int) -> tuple[float, float, int]:
        world, ctrl = self.world, self.ctrl
        status = world.scratch.status
        rebuilds = 0
        end = self.step + n_steps
        c0, w0 = time.thread_time(), time.perf_counter()
        while self.step < end:
            k = min(self.chunk - self.step % self.chunk, end - self.step)
            args = (self.step, k, world.seed, world.wp, world.robots, world.pucks, world.obst,
                    world.pgrid, world.rgrid, world.scratch, self.memory, self.cparams,
                    world.mask_ones)
            done = self.loop(ctrl.decide, *args) if self.loop is not None else \
                python_advance(ctrl.decide, *args)[0]
            self.step += done
            if status[0] == STATUS_FAULT:
                raise RuntimeError(f"controller {ctrl.name} faulted at robot {status[1]}, "
                                   f"step {status[3]} (code {status[2]})")
            if world.pgrid.shape[2] != 0:
                world.rebuild_puck_grid()
                rebuilds += 1
            if status[0] != STATUS_OK:
                break
        return time.thread_time() - c0, time.perf_counter() - w0, rebuilds


def step_world(world: swarm.World, ctrl: Any, params: Any, n_steps: int, warmup: int = 0
               ) -> tuple[float, float, int]:
    """(cpu s, wall s, overflowed-grid rebuilds) of ``n_steps`` steps of a built world,
    timed after ``warmup`` untimed steps (``WorldDriver``).

    The warm-up keeps the first touches of freshly allocated arrays (page faults, cold
    caches: a cost of construction, which is excluded too) out of the per-step cost."""
    driver = WorldDriver(world, ctrl, params)
    _, _, early = driver.run(warmup)
    cpu, wall, rebuilds = driver.run(n_steps)
    return cpu, wall, early + rebuilds


def warm_up(name: str) -> None:
    """Load the compiled loop and the controller from the cache (outside any timing)."""
    s = swarm.apply_overrides(swarm.Scenario(), ["time.limit_s=1"])
    swarm.run(s, name, seed=0)


def measure_point(scenario: swarm.Scenario, name: str, budget: int, max_s: float,
                  min_steps: int, repeats: int) -> dict[str, Any]:
    """Median robot-steps/s of one scale point; steps fixed per point from a probe."""
    ctrl, params = resolve(name)
    n = scenario.robots.count
    c0 = time.perf_counter()
    world = swarm.World(scenario, 1, senses_of(ctrl))
    construct_s = time.perf_counter() - c0
    p = int(world.pucks.xy.shape[0])
    # a probe as long as a steering period, after the warm-up: controllers that ask for the
    # concentration detectors only when they steer (every 3 s) cost more at some steps
    probe_steps = 30
    probe_cpu, _, _ = step_world(world, ctrl, params, probe_steps, WARMUP_STEPS)
    per_step = max(probe_cpu / probe_steps, 1e-9)
    steps = int(max(min_steps, min(budget // n, max_s / per_step)))
    cpu, wall, builds, rebuilt = [], [], [], []
    for r in range(repeats):
        b0 = time.perf_counter()
        world = swarm.World(scenario, 1 + r, senses_of(ctrl))
        builds.append(time.perf_counter() - b0)
        c, w, nr = step_world(world, ctrl, params, steps, WARMUP_STEPS)
        cpu.append(c)
        wall.append(w)
        rebuilt.append(nr)
    mc, mw = statistics.median(cpu), statistics.median(wall)
    rs = n * steps
    return {"robots": n, "pucks": p, "grid_rows": scenario.pucks.grid_rows,
            "grid_cols": scenario.pucks.grid_cols, "arena_side_m": scenario.arena.width,
            "steps": steps, "repeats": repeats, "robot_steps": rs,
            "puck_grid_overflow_rebuilds": rebuilt, "final_puck_cell_capacity": world.capacity,
            "construct_s": statistics.median([construct_s] + builds),
            "median_cpu_s": mc, "median_wall_s": mw, "all_cpu_s": cpu, "all_wall_s": wall,
            "robot_steps_per_s_cpu": rs / mc, "robot_steps_per_s_wall": rs / mw,
            "ns_per_robot_step_cpu": 1e9 * mc / rs, "ns_per_robot_step_wall": 1e9 * mw / rs}


def heavy_controller() -> tuple[str | None, str]:
    """The heaviest registered controller that loads, and a note on what was measured."""
    try:
        registry.get(HEAVY)
        return HEAVY, f"{HEAVY} is registered and measured"
    except Exception as exc:  # noqa: BLE001 - report why and fall back
        why = f"{HEAVY} could not be loaded ({type(exc).__name__}: {exc})"
    for name in HEAVY_FALLBACK:
        try:
            registry.get(name)
            return name, f"{why}; measured the heaviest available instead: {name}"
        except Exception:  # noqa: BLE001
            continue
    return None, f"{why}; no immune controller available, heavy controller skipped"


# ---- canonical and the NumPy baseline -----------------------------------------------

def canonical_runs(repeats: int, limit_s: float | None) -> dict[str, Any]:
    s = swarm.canonical_scenario()
    if limit_s is not None:
        s = swarm.apply_overrides(s, [f"time.limit_s={limit_s!r}"])
    rows = []
    for seed in range(1, repeats + 1):
        c0, w0 = time.thread_time(), time.perf_counter()
        res = swarm.run(s, "random_walk", seed=seed)
        rows.append((time.thread_time() - c0, time.perf_counter() - w0,
                     res.n_steps * s.robots.count, res.censored))
    cpu = statistics.median(r[0] for r in rows)
    wall = statistics.median(r[1] for r in rows)
    rates = [r[2] / r[0] for r in rows]
    return {"controller": "random_walk", "robots": 2, "pucks": 49,
            "seeds": list(range(1, repeats + 1)),
            "time_limit_s": s.time.limit_s, "robot_steps": [r[2] for r in rows],
            "censored": [r[3] for r in rows], "median_cpu_s": cpu, "median_wall_s": wall,
            "robot_steps_per_s_cpu": statistics.median(rates),
            "robot_steps_per_s_wall": statistics.median(r[2] / r[1] for r in rows),
            "all_robot_steps_per_s_cpu": rates,
            "note": "full swarm.run (construction, records, cluster labelling included)"}


def baseline_compare(scenario: swarm.Scenario, steps: int, seeds: list[int]) -> dict[str, Any]:
    """Engine and NumPy baseline on the same scenario, seeds and steps; ratio of medians."""
    ctrl, params = resolve("random_walk")
    n = scenario.robots.count
    eng, npy, same = [], [], []
    for seed in seeds:
        w = swarm.World(scenario, seed, senses_of(ctrl))
        eng.append(step_world(w, ctrl, params, steps)[:2])
        bw = nb.NumpyWorld(scenario, seed, senses_of(ctrl))
        c0, w0 = time.thread_time(), time.perf_counter()
        nb.run_steps(bw, ctrl, steps)
        npy.append((time.thread_time() - c0, time.perf_counter() - w0))
        same.append(bool(np.array_equal(w.robots.xy, bw.xy)
                         and np.array_equal(w.robots.theta, bw.theta)
                         and np.array_equal(w.pucks.xy, bw.puck_xy)
                         and np.array_equal(w.pucks.holder, bw.puck_holder)
                         and np.array_equal(w.pucks.level, bw.puck_level)))
    rs = n * steps
    e_cpu = statistics.median(e[0] for e in eng)
    b_cpu = statistics.median(b[0] for b in npy)
    e_wall = statistics.median(e[1] for e in eng)
    b_wall = statistics.median(b[1] for b in npy)
    return {"robots": n, "pucks": int(scenario.pucks.grid_rows * scenario.pucks.grid_cols),
            "steps": steps, "seeds": seeds, "controller": "random_walk",
            "engine_robot_steps_per_s_cpu": rs / e_cpu, "numpy_robot_steps_per_s_cpu": rs / b_cpu,
            "engine_robot_steps_per_s_wall": rs / e_wall,
            "numpy_robot_steps_per_s_wall": rs / b_wall,
            "ratio_cpu": b_cpu / e_cpu, "ratio_wall": b_wall / e_wall,
            "final_states_identical": same}


# ---- subprocesses: compile time, cached start, memory --------------------------------

_START_CODE = (
    "import time; t0 = time.perf_counter(); import swarm; "
    "s = swarm.apply_overrides(swarm.Scenario(), ['time.limit_s=1']); "
    "swarm.run(s, {name!r}, seed=0); print(time.perf_counter() - t0)")


def _start_seconds(name: str, env: dict[str, str] | None = None) -> float:
    out = subprocess.run([sys.executable, "-c", _START_CODE.format(name=name)],
                         capture_output=True, text=True, check=True, env=env, cwd=ROOT)
    return float(out.stdout.strip().splitlines()[-1])


def compile_times(names: list[str], repeats: int, cold: bool) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for name in names:
        row: dict[str, Any] = {}
        if cold:
            with tempfile.TemporaryDirectory() as d:
                row["cold_compile_s"] = _start_seconds(name, dict(os.environ, NUMBA_CACHE_DIR=d))
        else:
            row["cold_compile_s"] = None
            row["note"] = "cold compile skipped in --quick mode"
        warm = [_start_seconds(name) for _ in range(repeats)]
        row["cached_start_s"] = statistics.median(warm)
        row["cached_start_all_s"] = warm
        out[name] = row
    return out


_MEMORY_CODE = """
import json, resource, sys, time, tracemalloc
def rss_kb():
    with open('/proc/self/status') as fh:
        return {{k: int(v.split()[0]) for k, v in (ln.split(':', 1) for ln in fh)
                if k in ('VmRSS', 'VmHWM')}}
import swarm
sys.path.insert(0, {root!r})
from benchmarks.bench_scale import scale_scenario
swarm.run(swarm.apply_overrides(swarm.Scenario(), ['time.limit_s=1']), {controller!r}, seed=0)
base = rss_kb()
base_peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
try:  # reset the high-water mark (Linux >= 4.0) so VmHWM is the run's own peak
    with open('/proc/self/clear_refs', 'w') as fh:
        fh.write('5')
    hwm_reset = True
except OSError:
    hwm_reset = False
s = scale_scenario({n}, steps={steps}, grid={grid!r})
tracemalloc.start()
t0 = time.perf_counter()
res = swarm.run(s, {controller!r}, seed=1)
wall = time.perf_counter() - t0
cur, peak = tracemalloc.get_traced_memory()
tracemalloc.stop()
end = rss_kb()
print(json.dumps({{"controller": {controller!r}, "robots": s.robots.count,
    "pucks": s.pucks.grid_rows * s.pucks.grid_cols,
    "steps": res.n_steps, "run_wall_s": wall,
    "rss_after_imports_mb": base['VmRSS'] / 1024, "ru_maxrss_before_run_mb": base_peak / 1024,
    "ru_maxrss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
    "rss_end_mb": end['VmRSS'] / 1024, "tracemalloc_peak_mb": peak / 2**20,
    "run_peak_rss_mb": end['VmHWM'] / 1024 if hwm_reset else None}}))
"""


def memory_run(n: int, steps: int, grid: tuple[int, int] | None,
               controller: str = "random_walk") -> dict[str, Any]:
    code = _MEMORY_CODE.format(root=str(ROOT), n=n, steps=steps, grid=grid,
                               controller=controller)
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, cwd=ROOT)
    row = json.loads(out.stdout.strip().splitlines()[-1])
    # ru_maxrss survives execve, so it can report the parent's peak; VmHWM after a
    # clear_refs reset is this process's own peak during the run
    peak = row["run_peak_rss_mb"] if row["run_peak_rss_mb"] is not None else row["ru_maxrss_mb"]
    row["peak_rss_mb"] = peak
    row["run_delta_mb"] = peak - row["rss_after_imports_mb"]
    return row


# ---- the suite -------------------------------------------------------------------------

def _target(name: str, value: float | None, target: float, better: str, note: str = ""
            ) -> dict[str, Any]:
    met = None if value is None or not math.isfinite(value) else \
        (value <= target if better == "lower" else value >= target)
    return {"name": name, "value": value, "target": target, "better": better, "met": met,
            "note": note}


def main(argv: list[str] | None = None) -> dict[str, Any]:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", type=Path, default=Path("benchmarks/bench_scale.json"))
    ap.add_argument("--quick", action="store_true", help="small sizes, short runs (< 1 min)")
    ap.add_argument("--sizes", default=None, help="comma-separated robot counts")
    ap.add_argument("--repeats", type=int, default=None)
    ap.add_argument("--budget", type=int, default=None,
                    help="robot-steps per scale point (fewer if a point would exceed --max-s)")
    ap.add_argument("--max-s", type=float, default=None, help="CPU seconds cap per repeat")
    ap.add_argument("--baseline-steps", type=int, default=None)
    ap.add_argument("--memory-robots", type=int, default=None)
    ap.add_argument("--controllers", default=None,
                    help="comma-separated; default random_walk and the heaviest registered")
    args = ap.parse_args(argv)

    quick = args.quick
    sizes = tuple(int(v) for v in args.sizes.split(",")) if args.sizes else \
        ((2, 10, 100) if quick else SIZES)
    repeats = args.repeats or (1 if quick else 3)
    budget = args.budget or (20_000 if quick else 5_000_000)
    max_s = args.max_s or (1.0 if quick else 20.0)
    min_steps = 5 if quick else 20
    baseline_steps = args.baseline_steps or (200 if quick else 3000)
    mem_n = args.memory_robots or (100 if quick else NAMED_LARGE[0])

    t_start = time.perf_counter()
    report: dict[str, Any] = {
        "machine": machine(), "load_average_start": load_average(),
        "command": " ".join(["python"] + [str(a) for a in (argv if argv is not None
                                                            else sys.argv)]),
        "quick": quick, "time_unit": "cpu = time.thread_time of this thread; wall = perf_counter",
        "config": {"sizes": list(sizes), "repeats": repeats, "budget_robot_steps": budget,
                   "max_cpu_s_per_repeat": max_s, "min_steps": min_steps,
                   "warmup_steps": WARMUP_STEPS,
                   "baseline_steps": baseline_steps, "memory_robots": mem_n,
                   "density": "arena side 1.5 m * sqrt(n / 2); grid ~49 n / 2 pucks "
                              f"(constant_density_scenario), capped at {PUCK_CAP} "
                              f"({CAP_GRID[0]} x {CAP_GRID[1]} grid)"},
    }
    if args.controllers:
        names = args.controllers.split(",")
        report["heavy_note"] = "controllers given on the command line"
    else:
        heavy, note = heavy_controller()
        names = ["random_walk"] + ([heavy] if heavy else [])
        report["heavy_note"] = note
    report["controllers"] = names
    # series: (label, controller, scenario overrides). The heaviest controller is measured
    # twice: with the chapter's whole-arena detectors and with the optional finite range.
    series = [(name, name, []) for name in names]
    if not args.controllers and len(names) > 1:
        series.append((f"{names[-1]} (range {RANGED_M:g} m)", names[-1],
                       [f"sensors.concentration_range={RANGED_M!r}"]))
    report["series"] = {label: {"controller": name, "overrides": over}
                        for label, name, over in series}

    for name in names:
        warm_up(name)

    points = scale_points(sizes, quick)
    report["scale"] = {}
    for label, name, over in series:
        rows = []
        for pt in points:
            scen = swarm.apply_overrides(pt["scenario"], over) if over else pt["scenario"]
            row = measure_point(scen, name, budget, max_s, min_steps, repeats)
            row["label"] = pt["label"]
            rows.append(row)
            print(f"{label:36s} {pt['label']:12s} n={row['robots']:6d} p={row['pucks']:7d} "
                  f"steps={row['steps']:7d} {row['robot_steps_per_s_cpu']:12.0f} robot-steps/s "
                  f"({row['ns_per_robot_step_cpu']:.0f} ns)", flush=True)
        report["scale"][label] = rows

    # the cost ratio: (10,000 robots, 100,000 pucks) over (10 robots, 490 pucks)
    report["cost_ratio"] = {}
    for name, rows in report["scale"].items():
        small = next((r for r in rows if r["label"] == "named_small"), None)
        large = next((r for r in rows if (r["robots"], r["pucks"]) == NAMED_LARGE), None)
        if small and large:
            report["cost_ratio"][name] = {
                "small": [small["robots"], small["pucks"]],
                "large": [large["robots"], large["pucks"]],
                "ratio_cpu": large["ns_per_robot_step_cpu"] / small["ns_per_robot_step_cpu"],
                "ratio_wall": large["ns_per_robot_step_wall"] / small["ns_per_robot_step_wall"]}

    report["canonical"] = canonical_runs(repeats, 60.0 if quick else None)
    seeds = list(range(1, repeats + 1))
    report["numpy_baseline"] = baseline_compare(swarm.canonical_scenario(), baseline_steps, seeds)
    if not quick:  # the baseline's own scaling, a few steps per size, for the plot
        report["numpy_baseline_scale"] = []
        ctrl, _ = resolve("random_walk")
        for pt in points:
            s = pt["scenario"]
            if s.robots.count > 1000:
                continue
            bw = nb.NumpyWorld(s, 1, senses_of(ctrl))
            mem = nb.run_steps(bw, ctrl, 2)
            c0 = time.thread_time()
            k = 0
            while k < 5 or (time.thread_time() - c0 < 5.0 and k < baseline_steps):
                nb.run_steps(bw, ctrl, 1, step0=2 + k, memory=mem)
                k += 1
            cpu = time.thread_time() - c0
            report["numpy_baseline_scale"].append({
                "label": pt["label"], "robots": s.robots.count, "pucks": bw.puck_xy.shape[0],
                "steps": k, "cpu_s": cpu, "ns_per_robot_step_cpu": 1e9 * cpu / (k * bw.n_robots)})
    report["compile"] = compile_times(names, 1 if quick else 3, cold=not quick)
    grid = CAP_GRID if mem_n == NAMED_LARGE[0] else None
    report["memory_by_controller"] = {name: memory_run(mem_n, 5 if quick else 20, grid, name)
                                      for name in names}
    # the target is the engine's footprint: random_walk keeps no per-robot state to speak
    # of; the heavier controllers' own memory rows are reported beside it
    report["memory"] = report["memory_by_controller"].get(
        "random_walk", next(iter(report["memory_by_controller"].values())))

    rw = report["scale"].get("random_walk", [])
    cr = report["cost_ratio"].get("random_walk", {}).get("ratio_cpu")
    mem = report["memory"]
    report["targets"] = [
        _target("cost per robot-step (10,000 robots, 100,000 pucks) / (10 robots, 490 pucks), "
                "random_walk, CPU", cr, TARGET_COST_RATIO, "lower",
                "" if cr is not None else "named points not both measured (use the full mode)"),
        _target("canonical scenario robot-steps/s (CPU, one core, full runs)",
                report["canonical"]["robot_steps_per_s_cpu"], TARGET_CANONICAL, "higher"),
        _target("engine / NumPy baseline speed, canonical scenario, same run (CPU)",
                report["numpy_baseline"]["ratio_cpu"], TARGET_BASELINE_RATIO, "higher"),
    ]
    report["targets"].append(_target(
        f"peak resident set (MB), {mem['robots']} robots, {mem['pucks']} pucks, whole process, "
        f"{mem['controller']}", mem["peak_rss_mb"], TARGET_MEMORY_MB, "lower",
        f"of which {mem['rss_after_imports_mb']:.0f} MB is the interpreter with numpy, "
        f"numba and the loaded engine before the world is built"))
    for name, c in report["cost_ratio"].items():
        if name != "random_walk":
            report["targets"].append(_target(
                f"cost ratio as above, {name}, CPU", c["ratio_cpu"], TARGET_COST_RATIO, "lower"))
    if quick:
        for t in report["targets"]:
            t["note"] = ("--quick: short runs, not the reported numbers; " + t["note"]).rstrip("; ")
    report["load_average_end"] = load_average()
    report["suite_wall_s"] = time.perf_counter() - t_start
    if rw:
        report["scale_summary"] = {
            name: [[r["robots"], r["pucks"], round(r["ns_per_robot_step_cpu"], 1)] for r in rows]
            for name, rows in report["scale"].items()}
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(report, indent=2) + "\n")
    for t in report["targets"]:
        print(f"{'MET ' if t['met'] else 'MISS' if t['met'] is False else 'n/a '} {t['name']}: "
              f"{t['value']} (target {'<=' if t['better'] == 'lower' else '>='} {t['target']})")
    print(f"wrote {args.out} in {report['suite_wall_s']:.0f} s")
    return report


if __name__ == "__main__":
    main()
