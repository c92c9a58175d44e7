"""Command line: ``legged evolve ROBOT ...``, ``legged replay FILE``, ``legged robots``.

    legged evolve khepera --protocol staged --runs 30 --workers 2 --out runs/k [--resume]
    legged replay runs/k/run_000/champion.json [--seed 3]

Robots come from ``legged.robots`` (loaded lazily), so a new robot needs no
change here. With ``--runs 1`` the workers evaluate the population in
parallel; with more runs, each worker runs whole evolutions.
"""

from __future__ import annotations

import argparse
import csv
import json
import sys
from pathlib import Path

from legged import robots
from legged.evolve import evolve, evolve_runs, run_dir
from legged.ga import GAParams, check_params
from legged.replay import replay_file
from swarm.kernels.rng import derive_seeds


def _ga_from(options: list[str]) -> GAParams:
    """GAParams from ``key=value`` strings (``--ga pop_size=50``)."""
    p = GAParams()
    for opt in options:
        key, _, val = opt.partition("=")
        if key not in p._fields or not val:
            raise SystemExit(f"--ga {opt!r}: expected key=value with key in {p._fields}")
        typ = type(getattr(p, key))
        try:
            p = p._replace(**{key: typ(val)})
        except ValueError as exc:
            raise SystemExit(f"--ga {key}: {exc}") from exc
    try:
        return check_params(p)
    except ValueError as exc:
        raise SystemExit(f"--ga: {exc}") from exc


def _stages_with(bot, protocol: str, generations: str | None, episodes: int | None):
    stages = bot.stages(protocol)
    if generations is not None:
        try:
            gens = [int(g) for g in generations.split(",")]
        except ValueError as exc:
            raise SystemExit(f"--generations: expected N or a comma list of integers, got "
                             f"{generations!r}") from exc
        if len(gens) == 1:
            gens = gens * len(stages)
        if len(gens) != len(stages):
            raise SystemExit(f"--generations needs 1 or {len(stages)} values for protocol "
                             f"{protocol!r} ({', '.join(s.name for s in stages)})")
        if min(gens) < 1:
            raise SystemExit(f"--generations must be >= 1, got {generations!r}")
        stages = tuple(s._replace(generations=g) for s, g in zip(stages, gens, strict=True))
    if episodes is not None:
        stages = tuple(s._replace(episodes=episodes) for s in stages)
    return stages


def cmd_evolve(a: argparse.Namespace) -> int:
    try:
        bot = robots.get(a.robot)
    except (ValueError, TypeError) as exc:
        raise SystemExit(str(exc)) from exc
    protocol = a.protocol or bot.PROTOCOLS[0]
    if protocol not in bot.PROTOCOLS:
        raise SystemExit(f"--protocol must be one of {bot.PROTOCOLS} for {a.robot}")
    if a.runs < 1 or a.workers < 1:
        raise SystemExit("--runs and --workers must be >= 1")
    ga = _ga_from(a.ga)
    stages = _stages_with(bot, protocol, a.generations, a.episodes)
    seeds = derive_seeds(a.seed, a.runs)
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "runs.json").write_text(json.dumps({
        "robot": a.robot, "protocol": protocol, "root_seed": a.seed, "seeds": seeds,
        "ga": ga._asdict(), "generations": [s.generations for s in stages],
        "episodes": [s.episodes for s in stages], "command": " ".join(sys.argv)},
        indent=1) + "\n")
    if a.runs == 1:
        res = evolve(a.robot, protocol, seeds[0], run_dir(out, 0), ga, a.executor, a.workers,
                     a.scheduler, a.resume, progress=not a.quiet, stages=stages)
        rows = [{"seed": seeds[0], "fitness": res.fitness}]
    else:
        rows = evolve_runs(a.robot, protocol, seeds, out, ga,
                           "serial" if a.workers == 1 else a.executor, a.workers,
                           a.scheduler, a.resume, stages, progress=not a.quiet)
    with open(out / "results.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["run", "seed", "fitness", "champion"])
        for i, r in enumerate(rows):
            w.writerow([i, r["seed"], repr(float(r["fitness"])),
                        run_dir(out, i) / "champion.json"])
    best = max(range(len(rows)), key=lambda i: rows[i]["fitness"])
    print(f"{a.robot}/{protocol}: {len(rows)} run(s) in {out}; best fitness "
          f"{rows[best]['fitness']:.4f} (run {best})")
    return 0


def cmd_replay(a: argparse.Namespace) -> int:
    try:
        res = replay_file(a.file, a.seed, a.out)
    except (ValueError, TypeError) as exc:
        raise SystemExit(str(exc)) from exc
    print(f"fitness {res['fitness']:.6f}")
    for k, v in res.items():
        if k not in ("fitness", "files"):
            print(f"{k} {v}")
    for f in res.get("files", []):
        print(f"wrote {f}")
    return 0


def cmd_robots(a: argparse.Namespace) -> int:
    for name in robots.names():
        print(f"{name:10s} {robots.ROBOTS[name]}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="legged", description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    ev = sub.add_parser("evolve", help="evolve controllers for a robot, stage by stage")
    ev.add_argument("robot", help=f"robot name ({', '.join(robots.names())})")
    ev.add_argument("--protocol", help="stage protocol (robot-defined, e.g. staged|single)")
    ev.add_argument("--runs", type=int, default=1, help="independent runs (default 1)")
    ev.add_argument("--workers", type=int, default=1, help="parallel workers (default 1)")
    ev.add_argument("--executor", default="process", choices=("process", "dask", "serial"))
    ev.add_argument("--scheduler", help="Dask scheduler address (executor dask)")
    ev.add_argument("--seed", type=int, default=0, help="root seed of the run seeds")
    ev.add_argument("--out", required=True, help="output folder")
    ev.add_argument("--resume", action="store_true", help="continue from checkpoints")
    ev.add_argument("--generations", help="N for every stage, or a comma list with one "
                    "value per stage (override)")
    ev.add_argument("--episodes", type=int, help="episodes per evaluation (override)")
    ev.add_argument("--ga", action="append", default=[], metavar="KEY=VALUE",
                    help="GA setting, e.g. --ga pop_size=50 (repeatable)")
    ev.add_argument("--quiet", action="store_true", help="no progress bar")
    ev.set_defaults(fn=cmd_evolve)
    rp = sub.add_parser("replay", help="replay a champion.json, draw it, print its fitness")
    rp.add_argument("file")
    rp.add_argument("--seed", type=int, default=0, help="episode seed (default 0)")
    rp.add_argument("--out", help="output prefix (default: next to FILE)")
    rp.set_defaults(fn=cmd_replay)
    lr = sub.add_parser("robots", help="list registered robots")
    lr.set_defaults(fn=cmd_robots)
    return ap


def main(argv: list[str] | None = None) -> int:
    a = build_parser().parse_args(argv)
    try:
        return a.fn(a)
    except (FileExistsError, RuntimeError) as exc:
        raise SystemExit(f"legged: {exc}") from exc


if __name__ == "__main__":
    sys.exit(main())
