"""The ``swarm study``, ``swarm plot`` and ``swarm animate`` subcommands.

``swarm.cli`` calls ``add_subcommands(subparsers)``; every subcommand stores
its handler as ``args.func`` (called as ``args.func(args)``, returning an exit
code). Errors are raised (``swarm.study.StudyError`` and other ``ValueError``)
for the command's dispatcher to print as one line.

- ``swarm study NAME [--controllers A,B] [--set K=V] [--param C.P=V] [--runs N]
  [--workers K] [--executor E] [--scheduler ADDR] [--seed S] [--out DIR]
  [--resume | --force] [--smoke]`` runs a study registered under the
  ``swarm.studies`` entry points (``swarm.study``).
- ``swarm plot DIR`` redraws a study's plots (and summary.md) from its files.
- ``swarm animate`` writes a GIF (and an MP4 where ffmpeg exists) of one run:
  either a run of a study folder (``--study DIR --group G --index I``, re-run
  from its manifest) or a fresh run (``--scenario FILE --controller NAME
  --seed S``).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path
from typing import Any

from swarm.cli_help import Parser


def add_study_arguments(p: argparse.ArgumentParser) -> None:
    """The options of ``swarm study NAME`` (also ``python -m studies.NAME``)."""
    from swarm.parallel import EXECUTORS

    what = p.add_argument_group("what to run (each must be offered by the study)")
    what.add_argument("--controllers", default=None, metavar="A,B,...",
                      help="comma-separated controller names, built-in or plugin (default: "
                      "the study's own)")
    what.add_argument("--set", dest="overrides", action="append", default=[],
                      metavar="KEY=VALUE", help="scenario override for every run, e.g. "
                      "robots.count=3 (repeatable)")
    what.add_argument("--param", dest="params", action="append", default=[],
                      metavar="CONTROLLER.NAME=VALUE", help="controller parameter override, "
                      "e.g. concentration.steer_period_s=2 (repeatable)")
    what.add_argument("--runs", type=int, default=None, help="runs per group (default: the "
                      "study's quick-start value; the chapter's protocol is 30)")
    what.add_argument("--seed", type=int, default=None, help="root seed (default: the "
                      "study's reporting seed)")
    what.add_argument("--smoke", action="store_true", help="tiny, fast version (for CI)")
    how = p.add_argument_group("where and how")
    how.add_argument("--out", type=Path, default=None, help="study folder (default: "
                     "out/<study>)")
    how.add_argument("--resume", action="store_true", help="continue an interrupted study in "
                     "--out, skipping finished runs")
    how.add_argument("--force", action="store_true", help="replace a study already in --out "
                     "(deletes its runs)")
    how.add_argument("--retry-failed", action="store_true", help="with --resume, run again "
                     "the runs recorded as failed (error or timeout)")
    how.add_argument("--run-timeout", type=float, default=None, metavar="S",
                     help="wall-clock limit of one run in seconds; a run past it is recorded as "
                     "status=timeout (default: derived from the scenario's step count on the "
                     "process and dask executors, none on serial; 0: no limit)")
    how.add_argument("--executor", choices=EXECUTORS, default="process",
                     help="how runs are executed")
    how.add_argument("--workers", type=int, default=None, help="worker processes (default: "
                     "all cores)")
    how.add_argument("--scheduler", default=None, help="Dask scheduler address (implies "
                     "--executor dask); without it the dask executor starts a local cluster")
    how.add_argument("--no-progress", action="store_true", help="no progress bar")


def add_subcommands(subparsers: Any) -> None:
    """Add ``study``, ``plot`` and ``animate`` to an argparse subparsers object."""
    from swarm import study

    known = study.names()
    p = subparsers.add_parser(
        "study", help="run a comparative study",
        description="Run a study; writes results.csv, timeseries.csv, clusters.jsonl, "
        "manifest.json, summary.md and PNGs into --out. Studies: " + ", ".join(known) + ".",
        epilog="Your own study package appears here once it registers a module under the "
        "'swarm.studies' entry-point group (docs/plugins.md).")
    p.add_argument("name", metavar="NAME", help="the study: " + ", ".join(known))
    add_study_arguments(p)
    p.set_defaults(func=cmd_study)

    p = subparsers.add_parser("plot", help="redraw a study's plots and summary from its files")
    p.add_argument("dir", type=Path, help="a study folder")
    p.add_argument("--no-summary", action="store_true", help="plots only, keep summary.md")
    p.set_defaults(func=cmd_plot)

    p = subparsers.add_parser("animate", help="GIF (and MP4 with ffmpeg) of one run")
    src = p.add_argument_group("a run of a study folder")
    src.add_argument("--study", type=Path, default=None, help="study folder")
    src.add_argument("--group", default=None, help="group (controller) in the study; default "
                     "the first")
    src.add_argument("--index", type=int, default=0, help="run index in the group")
    fresh = p.add_argument_group("or a fresh run")
    fresh.add_argument("--scenario", type=Path, default=None, help="scenario TOML (default: "
                       "the canonical task)")
    fresh.add_argument("--set", dest="overrides", action="append", default=[],
                       metavar="KEY=VALUE", help="scenario override, repeatable")
    fresh.add_argument("--controller", default="random_walk", help="controller name")
    fresh.add_argument("--seed", type=int, default=1, help="run seed")
    p.add_argument("--record-every", type=float, default=None, metavar="S",
                   help="record interval for the frames (s); default: the scenario's")
    p.add_argument("--out", type=Path, default=Path("run.gif"), help="output .gif")
    p.add_argument("--fps", type=int, default=10, help="frames per second")
    p.add_argument("--max-frames", type=int, default=200, help="at most this many frames "
                   "(evenly spaced records)")
    p.add_argument("--no-mp4", action="store_true", help="GIF only, even with ffmpeg")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=cmd_animate)


def exec_options(args: argparse.Namespace) -> Any:
    """The ``swarm.study.ExecOptions`` of parsed ``swarm study`` options."""
    from swarm.study import ExecOptions

    executor = "dask" if args.scheduler else args.executor
    if args.run_timeout is not None and not 0 <= args.run_timeout < math.inf:
        raise ValueError(f"--run-timeout: {args.run_timeout} is not a number of seconds >= 0 "
                         "(0: no limit)")
    if args.workers is not None and args.workers < 1:
        raise ValueError(f"--workers: {args.workers} is not a whole number >= 1")
    if args.retry_failed and not args.resume:
        raise ValueError("--retry-failed needs --resume (it retries the failed runs of an "
                         "existing study folder)")
    return ExecOptions(executor=executor, workers=args.workers, scheduler=args.scheduler,
                       resume=args.resume, force=args.force, progress=not args.no_progress,
                       retry_failed=args.retry_failed, run_timeout=args.run_timeout)


def cmd_study(args: argparse.Namespace) -> int:
    from swarm import study

    controllers = args.controllers.split(",") if args.controllers is not None else None
    out = study.run_study(args.name, args.out, runs=args.runs, seed=args.seed, smoke=args.smoke,
                          controllers=controllers, overrides=args.overrides,
                          params=study.parse_params(args.params), opts=exec_options(args))
    print(f"wrote {out}/ (summary.md, results.csv, timeseries.csv, clusters.jsonl, "
          "manifest.json, *.png)")
    return 0


def cmd_plot(args: argparse.Namespace) -> int:
    from swarm import study

    module = study.get(study.read_manifest(args.dir).get("study"))
    if not args.no_summary:
        module.summarize(args.dir)
    for path in module.plot(args.dir):
        print(path)
    return 0


def cmd_animate(args: argparse.Namespace) -> int:
    from swarm.animate import animate
    from swarm.replicates import resolve
    from swarm.scenario import apply_overrides, build_scenario, load_scenario

    if args.study is not None:
        man = json.loads((Path(args.study) / "manifest.json").read_text(encoding="utf-8"))
        group = args.group or man["groups"][0]
        if group not in man["seeds"]:
            print(f"error: no group {group!r} in {args.study}; groups: "
                  f"{', '.join(man['groups'])}", file=sys.stderr)
            return 2
        run_file = Path(args.study) / "runs" / group / f"{args.index:05d}.json"
        if not run_file.exists():
            print(f"error: no run {group}/{args.index} in {args.study}", file=sys.stderr)
            return 2
        meta = json.loads(run_file.read_text(encoding="utf-8"))
        scen = _study_scenario(man, group)
        controller, seed = meta["controller"], int(meta["seed"])
        params = (man.get("controllers", {}).get(controller, {}) or {}).get("overrides") or None
        label = f"{group} run {args.index}"
    else:
        scen = load_scenario(args.scenario, args.overrides)
        controller, seed, params = args.controller, args.seed, None
        label = f"{controller} seed {seed}"
    if args.record_every is not None:
        scen = apply_overrides(scen, [f"time.record_every_s={args.record_every}"])
    say = (lambda text: print(text, file=sys.stderr, flush=True)) if not args.no_progress \
        else (lambda text: None)
    say(f"simulating {label} ({scen.time.limit_s / 60:.0f} simulated min at most; the first "
        "run of a session also compiles the engine) ...")
    started = time.perf_counter()
    res = resolve("swarm:run")(build_scenario(scen.model_dump()), controller, seed=seed,
                               controller_params=params)
    say(f"simulated in {time.perf_counter() - started:.1f} s; drawing frames")
    for path in animate(res.records, scen, args.out, fps=args.fps, max_frames=args.max_frames,
                        mp4=not args.no_mp4, title=label, progress=not args.no_progress):
        print(path)
    return 0


def _study_scenario(man: dict, group: str) -> Any:
    """The scenario a study ran ``group`` with, rebuilt from its manifest by the study."""
    from swarm import study

    return study.get(man["study"]).group_scenario(man["config"], group)


def main(argv: list[str] | None = None) -> int:
    """Standalone entry (``python -m swarm.study_cli``): these subcommands without the rest."""
    ap = Parser(prog="swarm")
    add_subcommands(ap.add_subparsers(dest="command", required=True))
    args = ap.parse_args(argv)
    from swarm.cli import run_command

    return run_command(args.func, args)   # errors on one line, as under ``swarm``


if __name__ == "__main__":
    raise SystemExit(main())
