"""Do foraging results converge as the time step falls? dt, dt/2, dt/4 on many seeds.

    python benchmarks/bench_dt_convergence.py --out benchmarks/bench_dt_convergence.json
    python benchmarks/bench_dt_convergence.py --quick          # smoke run, a few seconds
    python benchmarks/bench_dt_convergence.py --coupled ...    # control period = dt

For each controller (random_walk, concentration) and each integration step
dt, dt/2, dt/4 of the canonical scenario, the same seeds are run for a fixed
simulated time. The controllers' period (``time.control_period_s``) stays at the
coarsest dt, so what changes is the numerical integration alone (moves, contacts,
the swept scoop); ``--coupled`` lets the control period fall with dt instead,
which also changes the model (how often the robots sense and decide, and the
discrete tracking law). Per run we measure:

- pick-ups per simulated hour and drops per simulated hour;
- time to one cluster, as the restricted mean (a run that has not finished at
  the limit counts the limit; the number of such censored runs is reported);
- the number of clusters and the largest cluster at the limit (progress of
  runs that do not finish, e.g. random_walk within a few hours).

Each measure gets its mean and a 95 % confidence interval (Student t over
seeds), and the difference of every finer step to the coarsest gets a Welch
95 % interval. "agree" is true when every such interval contains 0. The
physics converges when the measures agree; a systematic drift with dt (the
gripper tested only at the end of each step) shows as intervals that exclude
0 in the same direction.

Runs are cached one JSON line each in ``--cache`` (resumable); same seed,
same result.
"""

from __future__ import annotations

import argparse
import json
import math
import time
from pathlib import Path

import numpy as np
from scipy import stats

import swarm
from swarm.provenance import code_version

CONTROLLERS = ("random_walk", "concentration")
DT_DIVISORS = (1, 2, 4)


def one_run(controller: str, dt: float, hours: float, seed: int,
            overrides: tuple[str, ...] = (), control_period: float | None = None) -> dict:
    period = [] if control_period is None else [f"time.control_period_s={control_period!r}"]
    s = swarm.apply_overrides(swarm.Scenario(), [f"time.dt={dt!r}",
                                                 f"time.limit_s={hours * 3600.0!r}",
                                                 *period, *overrides])
    res = swarm.run(s, controller, seed=seed)
    h = res.n_steps * dt / 3600.0
    rec = res.records
    return {"controller": controller, "dt": dt, "control_period": control_period,
            "seed": seed, "hours": hours,
            "pickups_per_h": res.events["pickups"] / h, "drops_per_h": res.events["drops"] / h,
            "time_to_one_cluster_min": (res.foraging_time_s if not res.censored
                                        else hours * 3600.0) / 60.0,
            "censored": bool(res.censored), "clusters_at_end": int(rec.n_clusters[-1]),
            "largest_at_end": int(rec.largest[-1])}


def mean_ci(x: np.ndarray) -> dict:
    n = len(x)
    m = float(np.mean(x))
    if n < 2:
        return {"mean": m, "lo": math.nan, "hi": math.nan, "n": n}
    half = float(stats.t.ppf(0.975, n - 1) * np.std(x, ddof=1) / math.sqrt(n))
    return {"mean": m, "lo": m - half, "hi": m + half, "n": n}


def welch_ci(a: np.ndarray, b: np.ndarray) -> dict:
    """95 % interval of mean(b) - mean(a), Welch-Satterthwaite degrees of freedom."""
    va, vb = np.var(a, ddof=1) / len(a), np.var(b, ddof=1) / len(b)
    d = float(np.mean(b) - np.mean(a))
    se = math.sqrt(va + vb)
    if se == 0.0:
        return {"diff": d, "lo": d, "hi": d, "relative": d / np.mean(a) if np.mean(a) else 0.0}
    df = (va + vb) ** 2 / (va ** 2 / (len(a) - 1) + vb ** 2 / (len(b) - 1))
    half = float(stats.t.ppf(0.975, df) * se)
    ma = float(np.mean(a))
    return {"diff": d, "lo": d - half, "hi": d + half,
            "relative": d / ma if ma else math.nan}


MEASURES = ("pickups_per_h", "drops_per_h", "time_to_one_cluster_min", "clusters_at_end",
            "largest_at_end")


def summarise(rows: list[dict], controllers: tuple[str, ...], dts: list[float]) -> dict:
    out: dict = {}
    for c in controllers:
        per_dt = {dt: sorted((r for r in rows if r["controller"] == c and r["dt"] == dt),
                             key=lambda r: r["seed"]) for dt in dts}
        entry: dict = {"by_dt": {}, "vs_coarsest": {}, "agree": True}
        for dt in dts:
            rs = per_dt[dt]
            entry["by_dt"][repr(dt)] = {
                m: mean_ci(np.array([r[m] for r in rs], float)) for m in MEASURES}
            entry["by_dt"][repr(dt)]["censored"] = sum(r["censored"] for r in rs)
        base = per_dt[dts[0]]
        for dt in dts[1:]:
            cmp: dict = {}
            for m in MEASURES:
                a = np.array([r[m] for r in base], float)
                b = np.array([r[m] for r in per_dt[dt]], float)
                if len(a) < 2 or len(b) < 2:
                    continue
                w = welch_ci(a, b)
                w["contains_0"] = bool(w["lo"] <= 0.0 <= w["hi"])
                cmp[m] = w
                if m in ("pickups_per_h", "drops_per_h", "time_to_one_cluster_min"):
                    entry["agree"] &= w["contains_0"]
            entry["vs_coarsest"][repr(dt)] = cmp
        out[c] = entry
    return out


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--seeds", type=int, default=24, help="runs per (controller, dt)")
    ap.add_argument("--first-seed", type=int, default=0)
    ap.add_argument("--hours", type=float, default=2.0, help="simulated hours per run")
    ap.add_argument("--dt", type=float, default=0.1, help="the coarsest step, s")
    ap.add_argument("--controllers", default=",".join(CONTROLLERS))
    ap.add_argument("--set", action="append", default=[], dest="overrides",
                    help="scenario override key=value (repeatable)")
    ap.add_argument("--cache", type=Path, default=None,
                    help="JSON-lines file of finished runs (resumable)")
    ap.add_argument("--out", type=Path, default=None)
    ap.add_argument("--coupled", action="store_true",
                    help="the control period falls with dt (default: held at the coarsest dt)")
    ap.add_argument("--quick", action="store_true", help="2 seeds, 0.1 h: a smoke run")
    a = ap.parse_args(argv)
    if a.quick:
        a.seeds, a.hours = 2, 0.1
    controllers = tuple(c.strip() for c in a.controllers.split(",") if c.strip())
    dts = [a.dt / k for k in DT_DIVISORS]
    period = None if a.coupled else a.dt
    done: dict = {}
    if a.cache is not None and a.cache.exists():
        for line in a.cache.read_text().splitlines():
            r = json.loads(line)
            done[(r["controller"], r["dt"], r.get("control_period"), r["seed"], r["hours"])] = r
    rows = []
    t0 = time.perf_counter()
    for c in controllers:
        for dt in dts:
            for seed in range(a.first_seed, a.first_seed + a.seeds):
                key = (c, dt, period, seed, a.hours)
                if key not in done:
                    done[key] = one_run(c, dt, a.hours, seed, tuple(a.overrides), period)
                    if a.cache is not None:
                        with a.cache.open("a") as f:
                            f.write(json.dumps(done[key]) + "\n")
                rows.append(done[key])
    result = {"command": "python benchmarks/bench_dt_convergence.py "
                         f"--seeds {a.seeds} --hours {a.hours} --dt {a.dt}"
                         + (" --coupled" if a.coupled else "")
                         + "".join(f" --set {o}" for o in a.overrides),
              "control_period_s": period, "commit": code_version()["commit"],
              "seeds": [a.first_seed, a.first_seed + a.seeds - 1], "hours": a.hours,
              "dts": dts, "overrides": a.overrides,
              "summary": summarise(rows, controllers, dts),
              "wall_time_s": time.perf_counter() - t0}
    result["agree"] = all(v["agree"] for v in result["summary"].values())
    for c, v in result["summary"].items():
        for dt, m in v["by_dt"].items():
            p, d, t = m["pickups_per_h"], m["drops_per_h"], m["time_to_one_cluster_min"]
            print(f"{c:14s} dt {float(dt):<7g} pickups/h {p['mean']:7.1f} "
                  f"[{p['lo']:.1f}, {p['hi']:.1f}]  drops/h {d['mean']:7.1f}  "
                  f"one cluster {t['mean']:6.1f} min ({m['censored']} censored)  "
                  f"clusters {m['clusters_at_end']['mean']:.2f}")
        for dt, cmp in v["vs_coarsest"].items():
            if "pickups_per_h" in cmp:
                print(f"{'':14s} dt {float(dt):<7g} vs {dts[0]:g}: pickups/h "
                      f"{100 * cmp['pickups_per_h']['relative']:+.1f} % "
                      f"(diff CI contains 0: {cmp['pickups_per_h']['contains_0']})")
        print(f"{c}: agree = {v['agree']}")
    if a.out is not None:
        a.out.write_text(json.dumps(result, indent=1) + "\n")
    return result


if __name__ == "__main__":
    main()
