"""Where a step's time goes: ns per robot-step of each stage, at 2, 100 and 10,000 robots.

    python benchmarks/bench_stages.py --out benchmarks/bench_stages.json
    python benchmarks/bench_stages.py --quick --out /tmp/stages.json      # smoke, seconds

How the stages are timed: ``timed_advance`` is a benchmark-only copy of the engine's step
loop (``swarm.step._advance_py``) that calls the same stage kernels in the same order and
reads the CPU's time-stamp counter (``llvm.readcyclecounter``, an invariant TSC on this
machine; numba has no clock in nopython mode) between them, adding the ticks of each stage
to a counter. The world evolves exactly as in a real run (the copy gives bit-identical
runs: tested), so every stage sees real states and real caches. Ticks become ns from the
TSC rate measured against ``time.perf_counter`` over the same run; the cost of one counter
read (measured) is subtracted from each interval. The production loop is timed on the same
world and steps beside it, so the copy's own overhead is visible (``overhead``).

Stages: ``grid`` (robot cell list rebuild), ``sense``, ``decide`` (NaN pre-fill, the
controller's decide and the command check, per robot), ``track``, ``move``, ``grip``. The
record every record interval is timed from Python (``World.record_into``, cluster labelling
included; ``label`` alone as well) and spread over the interval's robot-steps.

Worlds: the canonical scenario scaled at constant density (``bench_scale.scale_scenario``:
2 robots and 49 pucks, 100 robots and 2,401 pucks, 10,000 robots and 100,000 pucks), for
random_walk and the heaviest built-in controller. Every point is the median of
``--repeats`` runs on fresh worlds (seeds 1, 2, ...), each after untimed warm-up steps.
The TSC counts wall time; on this shared machine a stage's ticks are scaled by the run's
CPU share (thread CPU time / wall time: preemption falls on every stage alike), so the
numbers are CPU ns per robot-step. The load average is in the JSON.

``threads``: wall time of the heaviest controller at 10,000 robots with one thread and
with ``--threads`` threads (``engine.threads``), the two alternating on the same worlds,
and whether their final states agree.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from pathlib import Path
from typing import Any

import numba
import numpy as np
from llvmlite import ir
from numba import njit, types
from numba.core import cgutils
from numba.extending import intrinsic

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

import swarm  # noqa: E402
from benchmarks.bench_scale import load_average, machine, resolve, scale_scenario  # noqa: E402
from controllers.api import params_to_array  # noqa: E402
from swarm.kernels.grip import grip_all  # noqa: E402
from swarm.kernels.sense import sense_all  # noqa: E402
from swarm.params import steps_per  # noqa: E402
from swarm.record import RecordBuffer  # noqa: E402
from swarm.run import senses_of  # noqa: E402
from swarm.step import (  # noqa: E402
    STATUS_FAULT,
    STATUS_OK,
    _loop_signature,
    build_robot_grid,
    check_command,
    compiled_advance,
    make_thread_scratch,
    move_all,
    prefill_command,
    track_all,
)

STAGES = ("grid", "sense", "decide", "track", "move", "grip")
N_STAGES = len(STAGES)
SIZES = (2, 100, 10_000)
HEAVY = "immune_amygdala_advisor"
WARMUP_STEPS = 10
#: robot-steps per timed repeat (fewer steps for larger swarms), at least MIN_STEPS steps
BUDGET = 2_000_000
MIN_STEPS = 50
#: steps between records in the canonical scenario (60 s at dt = 0.1 s): the record's cost is
#: spread over them (the scale worlds themselves record only at the start and the end)
RECORD_STEPS = steps_per(swarm.Scenario().time.record_every_s, swarm.Scenario().time.dt)


@intrinsic
def _rdtsc(typingctx):
    """The CPU's cycle counter (``llvm.readcyclecounter``: rdtsc on x86)."""
    def codegen(context, builder, signature, args):
        fn = cgutils.get_or_insert_function(builder.module, ir.FunctionType(ir.IntType(64), []),
                                            "llvm.readcyclecounter")
        return builder.call(fn, [])
    return types.int64(), codegen


@njit(cache=True)
def tsc_now():
    return _rdtsc()


@njit(cache=True)
def tsc_read_cost(n):
    """Mean ticks between two consecutive counter reads (subtracted from each interval)."""
    total = 0
    for _ in range(n):
        a = _rdtsc()
        b = _rdtsc()
        total += b - a
    return total / n


def _timed_advance_py(decide, step0, n_steps, seed, wp, robots, pucks, obst, pgrid, rgrid,
                      scratch, memory, cparams, mask_ones, ticks):
    """``swarm.step._advance_py`` with the ticks of each stage added to ``ticks[k]`` (one
    control period per step, as in the profiled scenarios)."""
    obs = scratch.obs
    cmd = scratch.cmd
    status = scratch.status
    n = robots.xy.shape[0]
    done = 0
    for s in range(n_steps):
        step = step0 + s
        t0 = _rdtsc()
        build_robot_grid(robots, rgrid, mask_ones)
        t1 = _rdtsc()
        sense_all(step, wp, scratch.sector_geom, scratch.sector_edges, scratch.sector_lookup,
                  robots, pucks, obst, pgrid, rgrid, obs, scratch.ws, scratch.near,
                  scratch.conc_dirs, scratch.conc_spans, scratch.conc_sums, cmd)
        t2 = _rdtsc()
        for i in range(n):
            prefill_command(cmd[i], wp.sense_mask)
            status[4] = i
            status[5] = step
            decide(obs[i], memory[i], cparams, seed, i, step, cmd[i])
            f = check_command(cmd[i], wp.v_max, wp.omega_max)
            if f != 0:
                status[0] = STATUS_FAULT
                status[1] = i
                status[2] = f
                status[3] = step
                return done
        t3 = _rdtsc()
        track_all(wp, robots, cmd)
        t4 = _rdtsc()
        move_all(wp, robots, obst, rgrid, scratch.cand, scratch.events, status, True)
        t5 = _rdtsc()
        grip_all(wp, robots, pucks, obst, pgrid, cmd, scratch.events, scratch.near,
                 scratch.settle, True)
        t6 = _rdtsc()
        ticks[0] += t1 - t0
        ticks[1] += t2 - t1
        ticks[2] += t3 - t2
        ticks[3] += t4 - t3
        ticks[4] += t5 - t4
        ticks[5] += t6 - t5
        done += 1
        if status[0] != STATUS_OK or pgrid.shape[2] != 0:
            return done
    return done


_timed: dict = {}


def timed_advance(world: swarm.World):
    """The compiled timing loop for this world's argument types (cached on disk)."""
    base = _loop_signature(world.wp, world.robots, world.pucks, world.obst, world.pgrid,
                           world.rgrid, world.scratch)
    sig = types.int64(*base.args, types.int64[::1])
    fn = _timed.get(sig)
    if fn is None:
        fn = njit(sig, cache=True, _nrt=False)(_timed_advance_py)
        _timed[sig] = fn
    return fn


def drive(world: swarm.World, ctrl: Any, params: Any, n_steps: int, warmup: int,
          ticks: np.ndarray | None) -> tuple[float, float, int]:
    """Step a built world like ``swarm.run`` (chunks of one record interval, the puck grid
    rebuilt on overflow, no records); the timing loop when ``ticks`` is given, else the
    production loop. Returns (wall s, cpu s, tsc ticks) of the steps after the warm-up."""
    n = world.robots.xy.shape[0]
    memory = np.ascontiguousarray(ctrl.init_memory(params, n), dtype=np.float64)
    cparams = params_to_array(params)
    prod = compiled_advance(world.wp, world.robots, world.pucks, world.obst, world.pgrid,
                            world.rgrid, world.scratch)
    timed = timed_advance(world)
    dummy = np.zeros(N_STAGES, np.int64)
    chunk = RECORD_STEPS
    status = world.scratch.status
    step = 0
    w0 = c0 = k0 = 0.0
    while step < warmup + n_steps:
        if step == warmup:
            if ticks is not None:
                ticks[:] = 0
            w0, c0, k0 = time.perf_counter(), time.thread_time(), tsc_now()
        end = warmup if step < warmup else warmup + n_steps
        k = min(chunk - step % chunk, end - step)
        args = (step, k, world.seed, world.wp, world.robots, world.pucks, world.obst,
                world.pgrid, world.rgrid, world.scratch, memory, cparams, world.mask_ones)
        if ticks is None:
            done = prod(ctrl.decide, *args)
        else:
            done = timed(ctrl.decide, *args, ticks if step >= warmup else dummy)
        step += done
        if status[0] == STATUS_FAULT:
            raise RuntimeError(f"{ctrl.name} faulted at robot {status[1]}, step {status[3]}")
        if world.pgrid.shape[2] != 0:
            world.rebuild_puck_grid()
        if status[0] != STATUS_OK:
            break
    return time.perf_counter() - w0, time.thread_time() - c0, tsc_now() - k0


def threaded_wall(world: swarm.World, ctrl: Any, params: Any, n_steps: int, warmup: int,
                  threads: int) -> float:
    """Wall seconds of ``n_steps`` steps of the production loop with ``threads`` threads
    (the one-thread loop for 1), after ``warmup`` untimed steps."""
    n = world.robots.xy.shape[0]
    memory = np.ascontiguousarray(ctrl.init_memory(params, n), dtype=np.float64)
    cparams = params_to_array(params)
    ts = make_thread_scratch(threads, world.scratch) if threads > 1 else None
    loop = compiled_advance(world.wp, world.robots, world.pucks, world.obst, world.pgrid,
                            world.rgrid, world.scratch, ts)
    extra = () if ts is None else (ts,)
    numba.set_num_threads(max(1, threads))
    step = 0
    w0 = 0.0
    while step < warmup + n_steps:
        if step == warmup:
            w0 = time.perf_counter()
        end = warmup if step < warmup else warmup + n_steps
        k = min(RECORD_STEPS - step % RECORD_STEPS, end - step)
        step += loop(ctrl.decide, step, k, world.seed, world.wp, world.robots, world.pucks,
                     world.obst, world.pgrid, world.rgrid, world.scratch, memory, cparams,
                     world.mask_ones, *extra)
        if world.pgrid.shape[2] != 0:
            world.rebuild_puck_grid()
        if world.scratch.status[0] != STATUS_OK:
            raise RuntimeError(f"{ctrl.name}: status {world.scratch.status.tolist()}")
    return time.perf_counter() - w0


def thread_speedup(name: str, n: int, threads: int, repeats: int, steps: int
                   ) -> dict[str, Any]:
    """Wall time of 1 and ``threads`` threads on the same worlds, alternating, medians."""
    ctrl, params = resolve(name)
    scen = scale_scenario(n)
    one, many, same = [], [], []
    for r in range(repeats):
        a = swarm.World(scen, 1 + r, senses_of(ctrl))
        b = swarm.World(scen, 1 + r, senses_of(ctrl))
        one.append(threaded_wall(a, ctrl, params, steps, WARMUP_STEPS, 1))
        many.append(threaded_wall(b, ctrl, params, steps, WARMUP_STEPS, threads))
        same.append(bool(np.array_equal(a.robots.xy, b.robots.xy)
                         and np.array_equal(a.pucks.xy, b.pucks.xy)))
    numba.set_num_threads(1)
    rs = n * steps
    m1, mt = statistics.median(one), statistics.median(many)
    return {"controller": name, "robots": n, "pucks": int(scen.pucks.grid_rows
                                                          * scen.pucks.grid_cols),
            "steps": steps, "repeats": repeats, "threads": threads,
            "wall_ns_per_robot_step_1": 1e9 * m1 / rs,
            f"wall_ns_per_robot_step_{threads}": 1e9 * mt / rs, "speedup": m1 / mt,
            "all_wall_s_1": one, f"all_wall_s_{threads}": many, "same_final_state": all(same),
            "load_average": load_average()}


def record_cost(world: swarm.World, repeats: int) -> tuple[float, float]:
    """Median seconds of one record (``record_into``: labelling, copies) and of ``label``."""
    buf = RecordBuffer(repeats, world.robots.xy.shape[0], world.pucks.xy.shape[0])
    rec, lab = [], []
    for _ in range(repeats):
        t0 = time.perf_counter()
        world.record_into(buf, 0)
        rec.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        world.label()
        lab.append(time.perf_counter() - t0)
    return statistics.median(rec), statistics.median(lab)


def profile_point(name: str, n: int, repeats: int, budget: int, read_cost: float
                  ) -> dict[str, Any]:
    ctrl, params = resolve(name)
    scen = scale_scenario(n)
    steps = max(MIN_STEPS, budget // n)
    rows = []
    for r in range(repeats):
        seed = 1 + r
        world = swarm.World(scen, seed, senses_of(ctrl))
        ticks = np.zeros(N_STAGES, np.int64)
        wall, cpu, tsc = drive(world, ctrl, params, steps, WARMUP_STEPS, ticks)
        # ticks -> ns of CPU time: the TSC rate over this run, times the share of the wall
        # time the thread was on a CPU (preemption falls on every stage alike)
        ns_per_tick = 1e9 * wall / tsc
        on_cpu = cpu / wall
        rs = n * steps
        stage_ns = {st: max(0.0, (int(ticks[k]) - read_cost * steps) * ns_per_tick * on_cpu
                            / rs) for k, st in enumerate(STAGES)}
        rec_s, lab_s = record_cost(world, 5 if n >= 10_000 else 21)
        per_record = n * RECORD_STEPS
        stage_ns["record"] = 1e9 * rec_s / per_record
        stage_ns["label"] = 1e9 * lab_s / per_record   # part of record
        world2 = swarm.World(scen, seed, senses_of(ctrl))
        pwall, pcpu, _ = drive(world2, ctrl, params, steps, WARMUP_STEPS, None)
        same = bool(np.array_equal(world.robots.xy, world2.robots.xy)
                    and np.array_equal(world.pucks.xy, world2.pucks.xy))
        rows.append({"seed": seed, "stage_ns": stage_ns, "timed_loop_wall_ns": 1e9 * wall / rs,
                     "production_wall_ns": 1e9 * pwall / rs,
                     "production_cpu_ns": 1e9 * pcpu / rs, "same_final_state": same,
                     "timed_loop_cpu_ns": 1e9 * cpu / rs, "on_cpu_share": on_cpu,
                     "ns_per_tick": ns_per_tick})
    med = {st: statistics.median(r["stage_ns"][st] for r in rows) for st in rows[0]["stage_ns"]}
    steps_sum = sum(med[st] for st in STAGES)
    prod = statistics.median(r["production_cpu_ns"] for r in rows)
    return {"controller": name, "robots": n, "pucks": int(scen.pucks.grid_rows
                                                          * scen.pucks.grid_cols),
            "steps": steps, "repeats": repeats,
            "ns_per_robot_step": med, "stages_sum_ns": steps_sum,
            "with_record_ns": steps_sum + med["record"],
            "record_steps": RECORD_STEPS,
            "timed_loop_cpu_ns": statistics.median(r["timed_loop_cpu_ns"] for r in rows),
            "production_cpu_ns": prod,
            "production_wall_ns": statistics.median(r["production_wall_ns"] for r in rows),
            "overhead": statistics.median(r["timed_loop_cpu_ns"] for r in rows) / prod,
            "same_final_state": all(r["same_final_state"] for r in rows), "runs": rows}


def main(argv: list[str] | None = None) -> dict[str, Any]:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", type=Path, default=Path("benchmarks/bench_stages.json"))
    ap.add_argument("--quick", action="store_true", help="2 and 100 robots, short runs")
    ap.add_argument("--repeats", type=int, default=None)
    ap.add_argument("--controllers", default=f"random_walk,{HEAVY}")
    ap.add_argument("--sizes", default=None, help="comma-separated robot counts")
    ap.add_argument("--threads", type=int, default=2,
                    help="threads of the speed-up measure (0: skip it)")
    ap.add_argument("--threads-robots", type=int, default=None,
                    help="robots of the speed-up measure (default 10,000; --quick: 100)")
    args = ap.parse_args(argv)
    sizes = tuple(int(v) for v in args.sizes.split(",")) if args.sizes else \
        ((2, 100) if args.quick else SIZES)
    repeats = args.repeats or (1 if args.quick else 3)
    budget = 20_000 if args.quick else BUDGET
    report: dict[str, Any] = {
        "machine": machine(), "load_average_start": load_average(),
        "command": " ".join(["python"] + [str(a) for a in (argv if argv is not None
                                                            else sys.argv)]),
        "method": "benchmark-only copy of the step loop reading the time-stamp counter "
                  "between stages (same kernels, same order, bit-identical runs); record and "
                  "label timed from Python and spread over a record interval",
        "stages": list(STAGES) + ["record", "label"],
        "unit": "CPU ns per robot-step (stage ticks scaled by the run's CPU / wall share)",
        "numba_threads": numba.get_num_threads()}
    names = args.controllers.split(",")
    for name in names:   # load the loops and controllers outside any timing
        w = swarm.World(scale_scenario(2), 0, senses_of(resolve(name)[0]))
        drive(w, resolve(name)[0], resolve(name)[1], 5, 1, np.zeros(N_STAGES, np.int64))
        drive(w, resolve(name)[0], resolve(name)[1], 5, 1, None)
    read_cost = tsc_read_cost(1_000_000)
    report["tsc_read_cost_ticks"] = read_cost
    report["points"] = []
    for name in names:
        for n in sizes:
            row = profile_point(name, n, repeats, budget, read_cost)
            report["points"].append(row)
            ns = row["ns_per_robot_step"]
            print(f"{name:26s} n={n:6d} " + " ".join(f"{k}={v:7.1f}" for k, v in ns.items())
                  + f" | sum={row['stages_sum_ns']:.0f} prod={row['production_cpu_ns']:.0f}"
                  f" ns", flush=True)
    if args.threads > 1:
        tn = args.threads_robots or (100 if args.quick else 10_000)
        report["threads"] = thread_speedup(names[-1], tn, args.threads, repeats,
                                           20 if args.quick else 40)
        t = report["threads"]
        print(f"threads: {t['controller']} n={tn} speed-up {t['speedup']:.2f}x with "
              f"{args.threads} threads (load {t['load_average']})", flush=True)
    report["load_average_end"] = load_average()
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(report, indent=2) + "\n")
    return report


if __name__ == "__main__":
    main()
