"""Benchmark of the replicate runner: parallel speed-up and flat memory.

    python benchmarks/bench_study.py --out benchmarks/bench_study.json

1. Speed: the same ``--runs`` full-length canonical runs (random_walk, 8 h
   limit; nearly all censored, so every run costs the same) serially and with
   the process executor and 2 workers; wall times include pool start-up and
   writing the files. Target: speed-up >= 1.7.
2. Memory: a ``--memory-runs`` study (default 1,000) of tiny runs with 2
   workers, sampling the main process's resident set size while it runs and
   while the tables are assembled. Target: flat (the RSS after the first 10 %
   of the runs and at the end differ by a few MB, not by something
   proportional to the runs).
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import sys
import tempfile
import threading
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

import swarm  # noqa: E402
from benchmarks.machine import machine  # noqa: E402
from swarm import replicates  # noqa: E402
from swarm.replicates import RunTask  # noqa: E402

TINY = ["arena.width=0.5", "arena.height=0.5", "pucks.grid_rows=2", "pucks.grid_cols=2",
        "time.limit_s=20.0", "time.record_every_s=5.0"]


def rss_mb() -> float:
    with open("/proc/self/statm") as fh:
        return int(fh.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 2**20


def tasks_for(scen: swarm.Scenario, n: int, root: int) -> list[RunTask]:
    seeds = replicates.group_seeds(root, 1, n)[0]
    return [RunTask(group="random_walk", index=i, seed=s, scenario=scen,
                    controller="random_walk") for i, s in enumerate(seeds)]


def timed_study(out: Path, tasks: list[RunTask], executor: str, workers: int | None) -> float:
    t0 = time.perf_counter()
    replicates.run_replicates(out, tasks, executor=executor, workers=workers, progress=False)
    replicates.assemble(out, tasks)
    return time.perf_counter() - t0


def bench_speed(tmp: Path, runs: int, limit_s: float) -> dict:
    scen = swarm.apply_overrides(swarm.canonical_scenario(), [f"time.limit_s={limit_s}"])
    tasks = tasks_for(scen, runs, 77)
    swarm.run(scen, "random_walk", seed=0)  # compile / load the cache once, outside the timing
    serial = timed_study(tmp / "serial", tasks, "serial", None)
    proc = timed_study(tmp / "process", tasks, "process", 2)
    same = (tmp / "serial" / "results.csv").read_bytes() == \
        (tmp / "process" / "results.csv").read_bytes()
    return {"runs": runs, "limit_s": limit_s, "load_avg_after": os.getloadavg(),
            "note": "other processes on this 2-core machine lower the speed-up; compare the "
                    "load averages", "serial_s": round(serial, 3),
            "process_2_workers_s": round(proc, 3), "speedup": round(serial / proc, 3),
            "target": 1.7, "results_identical": same}


def bench_memory(tmp: Path, runs: int) -> dict:
    scen = swarm.apply_overrides(swarm.canonical_scenario(), TINY)
    tasks = tasks_for(scen, runs, 78)
    out = tmp / "memory"
    samples: list[tuple[float, int, float]] = []
    stop = threading.Event()
    run_dir = out / replicates.RUNS_DIR / "random_walk"

    def sample() -> None:
        t0 = time.perf_counter()
        while not stop.is_set():
            done = len(os.listdir(run_dir)) if run_dir.exists() else 0
            samples.append((round(time.perf_counter() - t0, 2), done, round(rss_mb(), 2)))
            stop.wait(0.25)

    th = threading.Thread(target=sample, daemon=True)
    start_rss = rss_mb()
    th.start()
    t0 = time.perf_counter()
    replicates.run_replicates(out, tasks, executor="process", workers=2, progress=False)
    run_s = time.perf_counter() - t0
    after_runs = rss_mb()
    replicates.assemble(out, tasks)
    stop.set()
    th.join()
    end_rss = rss_mb()
    early = [s for s in samples if s[1] >= runs // 10]
    early_rss = early[0][2] if early else start_rss
    peak = max(s[2] for s in samples) if samples else end_rss
    return {"runs": runs, "wall_s": round(run_s, 2), "rss_mb_start": round(start_rss, 2),
            "rss_mb_after_10pct": early_rss, "rss_mb_after_runs": round(after_runs, 2),
            "rss_mb_after_assemble": round(end_rss, 2), "rss_mb_peak": peak,
            "growth_mb_10pct_to_end": round(end_rss - early_rss, 2),
            "results_csv_rows": sum(1 for _ in open(out / replicates.RESULTS_CSV)) - 1,
            "samples_(t_s,runs_done,rss_mb)": samples[:: max(1, len(samples) // 40)]}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--runs", type=int, default=100,
                    help="runs of the speed benchmark (a study-sized batch amortises pool "
                    "start-up)")
    ap.add_argument("--limit-s", type=float, default=8 * 3600.0, help="time limit of those runs")
    ap.add_argument("--memory-runs", type=int, default=1000)
    ap.add_argument("--out", type=Path, default=None, help="JSON file (default: stdout only)")
    args = ap.parse_args()
    tmp = Path(tempfile.mkdtemp(prefix="bench_study_"))
    try:
        report = {
            "machine": {**machine(), "affinity": len(os.sched_getaffinity(0)),
                        "load_avg_at_start": os.getloadavg()},
            "git": replicates.git_commit(),
            "speed": bench_speed(tmp, args.runs, args.limit_s),
            "memory": bench_memory(tmp, args.memory_runs),
        }
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    text = json.dumps(report, indent=2)
    print(text)
    if args.out:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(text + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
