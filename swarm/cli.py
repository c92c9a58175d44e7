"""The ``swarm`` command: run one simulation, list controllers, show the config,
and (through ``swarm.study_cli``) run studies, redraw plots, animate runs.

    swarm run [SCENARIO.toml] --controller NAME --seed N [--set k=v ...] --out DIR
    swarm controllers
    swarm show-config [SCENARIO.toml] [--set k=v ...]
    swarm study NAME [options] | swarm plot DIR | swarm animate ...
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from swarm.cli_help import Parser


def _add_scenario_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("scenario", nargs="?", type=Path, default=None,
                   help="scenario TOML file (default: the canonical task of SPEC §1)")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                   help="override a scenario value, e.g. --set robots.count=3 (repeatable)")


def cmd_run(args: argparse.Namespace) -> int:
    import swarm

    scenario = swarm.load_scenario(args.scenario, args.overrides)
    params = dict(_parse_kv(args.param)) if args.param else None
    source = str(args.scenario) if args.scenario else "the canonical scenario (built in)"
    print(f"controller {args.controller}"
          + (f" ({', '.join(f'{k}={v:g}' for k, v in params.items())})" if params else "")
          + f", seed {args.seed}, scenario {source}"
          + (f" with {', '.join(args.overrides)}" if args.overrides else ""))
    result = swarm.run(scenario, args.controller, seed=args.seed, controller_params=params)
    if result.goal_reached:
        print(f"goal reached after {result.goal_time_s:.1f} s")
    elif result.censored:
        print(f"censored: not one cluster after {scenario.time.limit_s / 60:.1f} min "
              f"({int(result.records.n_clusters[-1])} clusters at the end)")
    elif result.scenario.goal is not None:
        print("goal not reached within the time limit")
    else:
        print(f"foraging time: {result.foraging_time_min:.1f} min")
    if args.out is not None:
        swarm.save_trace(result, args.out)
        print(f"trace written to {args.out}")
    return 0


def _parse_kv(items: list[str]) -> list[tuple[str, float]]:
    out = []
    for item in items:
        key, sep, value = item.partition("=")
        if not sep:
            raise ValueError(f"--param {item!r} must look like name=value")
        out.append((key.strip(), float(value)))
    return out


def cmd_controllers(args: argparse.Namespace) -> int:
    from controllers import registry

    desc = registry.describe()
    width = max(map(len, desc), default=0)
    for name, text in desc.items():
        print(f"{name:<{width}}  {text}")
    return 0


def cmd_show_config(args: argparse.Namespace) -> int:
    import swarm
    from swarm.scenario_toml import scenario_to_commented_toml

    scenario = swarm.load_scenario(args.scenario, args.overrides)
    sys.stdout.write(scenario_to_commented_toml(scenario))
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = Parser(prog="swarm", description=__doc__.split("\n\n")[0])
    sub = parser.add_subparsers(dest="command", required=True)

    p = sub.add_parser("run", help="simulate one run and print the foraging time")
    _add_scenario_args(p)
    p.add_argument("--controller", default="random_walk", help="controller name")
    p.add_argument("--seed", type=int, default=0, help="run seed (>= 0)")
    p.add_argument("--param", action="append", default=[], metavar="NAME=VALUE",
                   help="controller parameter override (repeatable)")
    p.add_argument("--out", type=Path, default=None, help="write the trace to this folder")
    p.set_defaults(func=cmd_run)

    p = sub.add_parser("controllers", help="list the available controllers")
    p.set_defaults(func=cmd_controllers)

    p = sub.add_parser("show-config", help="print the full scenario as TOML, every value "
                       "commented with its unit and provenance")
    _add_scenario_args(p)
    p.set_defaults(func=cmd_show_config)

    from swarm.study_cli import add_subcommands

    add_subcommands(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except (ValueError, KeyError, FileNotFoundError) as exc:
        # scenario, parameter and name errors carry their own clear messages
        print(f"swarm: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    raise SystemExit(main())
