"""The ``swarm study``, ``swarm plot`` and ``swarm animate`` subcommands.

``swarm.cli`` calls ``add_subcommands(subparsers)``; every subcommand stores
its handler as ``args.func`` (called as ``args.func(args)``, returning an exit
code).

- ``swarm study NAME [--runs N] [--workers K] [--executor E] [--scheduler ADDR]
  [--seed S] [--out DIR] [--resume] [--smoke]`` runs a study of ``studies``.
- ``swarm plot DIR`` redraws a study's plots (and summary.md) from its files.
- ``swarm animate`` writes a GIF (and an MP4 where ffmpeg exists) of one run:
  either a run of a study folder (``--study DIR --group G --index I``, re-run
  from its manifest) or a fresh run (``--scenario FILE --controller NAME
  --seed S``).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any


def add_subcommands(subparsers: Any) -> None:
    """Add ``study``, ``plot`` and ``animate`` to an argparse subparsers object."""
    from studies import STUDIES, _common

    p = subparsers.add_parser("study", help="run a comparative study (SPEC §5-7)",
                              description="Run a study; writes results.csv, timeseries.csv, "
                              "clusters.jsonl, manifest.json, summary.md and PNGs into --out.")
    p.add_argument("name", choices=STUDIES, help="the study")
    _common.add_exec_arguments(p)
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
    fresh.add_argument("--controller", default="random_walk")
    fresh.add_argument("--seed", type=int, default=1)
    p.add_argument("--record-every", type=float, default=None, metavar="S",
                   help="record interval for the frames (s); default: the scenario's")
    p.add_argument("--out", type=Path, default=Path("run.gif"), help="output .gif")
    p.add_argument("--fps", type=int, default=10)
    p.add_argument("--max-frames", type=int, default=200)
    p.add_argument("--no-mp4", action="store_true", help="GIF only, even with ffmpeg")
    p.set_defaults(func=cmd_animate)


def cmd_study(args: argparse.Namespace) -> int:
    import studies
    from studies import _common

    return _common.run_from_args(studies.get(args.name), args.name, args)


def cmd_plot(args: argparse.Namespace) -> int:
    import studies

    man_path = Path(args.dir) / "manifest.json"
    if not man_path.exists():
        print(f"error: {args.dir} is not a study folder (no manifest.json)", file=sys.stderr)
        return 2
    name = json.loads(man_path.read_text(encoding="utf-8")).get("study")
    module = studies.get(name)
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
    res = resolve("swarm:run")(build_scenario(scen.model_dump()), controller, seed=seed,
                               controller_params=params)
    for path in animate(res.records, scen, args.out, fps=args.fps, max_frames=args.max_frames,
                        mp4=not args.no_mp4, title=label):
        print(path)
    return 0


def _study_scenario(man: dict, group: str) -> Any:
    """The scenario a study ran ``group`` with, rebuilt from its manifest by the study."""
    import studies

    return studies.get(man["study"]).group_scenario(man["config"], group)


def main(argv: list[str] | None = None) -> int:
    """Standalone entry (``python -m swarm.study_cli``) until ``swarm.cli`` wires it in."""
    ap = argparse.ArgumentParser(prog="swarm")
    add_subcommands(ap.add_subparsers(dest="command", required=True))
    args = ap.parse_args(argv)
    from swarm.cli import run_command

    return run_command(args.func, args)   # errors on one line, as under ``swarm``


if __name__ == "__main__":
    raise SystemExit(main())
