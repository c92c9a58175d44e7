"""The ``swarm`` command: run one simulation, list controllers, show the config,
and (through ``swarm.study_cli``) run studies, redraw plots, animate runs.

    swarm run [SCENARIO.toml] --controller NAME --seed N [--set k=v ...] --out DIR
    swarm controllers
    swarm check-controller NAME
    swarm show-config [SCENARIO.toml] [--set k=v ...]
    swarm study NAME [options] | swarm plot DIR | swarm animate ...
"""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

from swarm.cli_help import Parser

#: Run seeds are unsigned 63-bit integers: [0, 2**63).
SEED_LIMIT = 2 ** 63   # = swarm.run.SEED_LIMIT (not imported: the engine loads slowly)


def seed_arg(text: str) -> int:
    """An argparse type: a whole number in [0, 2**63)."""
    try:
        value = int(text, 0)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a whole number") from None
    if not 0 <= value < SEED_LIMIT:
        raise argparse.ArgumentTypeError(f"{text} is outside [0, 2**63)")
    return value


def _add_scenario_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("scenario", nargs="?", type=Path, default=None,
                   help="scenario TOML file (default: the canonical task, docs/models.md)")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                   help="override a scenario value, e.g. --set robots.count=3 (repeatable)")


def check_out_dir(out: Path, force: bool) -> None:
    """Refuse an ``--out`` that names a file, or a folder that already holds files
    (unless ``force``), before any work is done."""
    if out.exists() and not out.is_dir():
        raise ValueError(f"--out {out}: is an existing file, not a folder")
    if out.is_dir() and not force and any(out.iterdir()):
        raise ValueError(f"--out {out}: the folder is not empty; choose a new folder or pass "
                         "--force to overwrite the trace in it")


def cmd_run(args: argparse.Namespace) -> int:
    import swarm

    if args.out is not None:
        check_out_dir(args.out, args.force)
    scenario = swarm.load_scenario(args.scenario, args.overrides)
    params = dict(_parse_kv(args.param)) if args.param else None
    source = str(args.scenario) if args.scenario else "the canonical scenario (built in)"
    print(f"controller {args.controller}"
          + (f" ({', '.join(f'{k}={v:g}' for k, v in params.items())})" if params else "")
          + f", seed {args.seed}, scenario {source}"
          + (f" with {', '.join(args.overrides)}" if args.overrides else ""))
    if args.run_timeout is None:
        result = swarm.run(scenario, args.controller, seed=args.seed, controller_params=params)
    else:
        result = isolated_run(scenario, args.controller, args.seed, params, args.run_timeout)
    if result.records.puck_xy.shape[1] == 0 and result.scenario.goal is None:
        print(f"no pucks and no goal: nothing to forage; ran to the time limit "
              f"({scenario.time.limit_s / 60:.1f} min)")
    elif result.goal_reached:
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


def isolated_run(scenario: Any, controller: str, seed: int, params: dict | None,
                 timeout: float) -> Any:
    """``swarm.run`` in an isolated worker process: a controller that kills its process
    or runs past ``timeout`` seconds (0: no limit) becomes a one-line ``ControllerError``."""
    import math

    from swarm.run import ControllerError, run_outcome
    from swarm.worker import TaskTimeout, Worker, WorkerDied

    if not 0 <= timeout < math.inf:
        raise ValueError(f"--run-timeout: {timeout} is not a number of seconds >= 0")
    worker = Worker()
    try:
        outcome = worker.call(run_outcome, scenario, controller, seed, params,
                              timeout=timeout or None, deferred_start=True)
    except (WorkerDied, TaskTimeout) as exc:
        raise ControllerError(f"controller {controller!r}, seed {seed}: {exc}") from None
    finally:
        worker.close()
    if isinstance(outcome, BaseException):
        raise outcome
    return outcome


def _parse_kv(items: list[str]) -> list[tuple[str, float]]:
    out = []
    for item in items:
        key, sep, value = item.partition("=")
        if not sep or not key.strip():
            raise ValueError(f"--param {item!r} must look like name=value")
        try:
            number = float(value)
        except ValueError:
            raise ValueError(f"--param {key.strip()}: {value.strip()!r} is not a number") from None
        if number != number or number in (float("inf"), float("-inf")):
            raise ValueError(f"--param {key.strip()}: {value.strip()} is not a finite number")
        out.append((key.strip(), number))
    return out


def cmd_controllers(args: argparse.Namespace) -> int:
    from swarm import registry

    desc = registry.describe()
    width = max(map(len, desc), default=0)
    for name, text in desc.items():
        print(f"{name:<{width}}  {text}")
    return 0


def cmd_check_controller(args: argparse.Namespace) -> int:
    from swarm import registry
    from swarm.controller import check_controller

    ctrl = registry.get(args.name)
    try:
        check_controller(ctrl)
    except AssertionError as exc:
        print(f"swarm: check failed: {one_line(exc)}", file=sys.stderr)
        return 2
    print(f"{args.name}: passes the controller checks (shapes, finite commands and memory, "
          "valid modes, determinism, senses, bounds)")
    return 0


def cmd_show_config(args: argparse.Namespace) -> int:
    import swarm
    from swarm.scenario_toml import scenario_to_commented_toml

    scenario = swarm.load_scenario(args.scenario, args.overrides)
    sys.stdout.write(scenario_to_commented_toml(scenario))
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = Parser(prog="swarm", description=__doc__.split("\n\n")[0])
    parser.add_argument("--debug", action="store_true", help="show the full traceback of an "
                        "error (also: environment SWARM_DEBUG=1)")
    sub = parser.add_subparsers(dest="command", required=True)

    p = sub.add_parser("run", help="simulate one run and print the foraging time")
    _add_scenario_args(p)
    p.add_argument("--controller", default="random_walk", help="controller name")
    p.add_argument("--seed", type=seed_arg, default=0, help="run seed, in [0, 2**63)")
    p.add_argument("--param", action="append", default=[], metavar="NAME=VALUE",
                   help="controller parameter override (repeatable)")
    p.add_argument("--out", type=Path, default=None, help="write the trace to this folder "
                   "(new or empty)")
    p.add_argument("--force", action="store_true", help="overwrite the trace in a non-empty "
                   "--out folder")
    p.add_argument("--run-timeout", type=float, default=None, metavar="S",
                   help="run in an isolated worker process, stopped after S seconds (0: no "
                   "limit): a controller that crashes or hangs its process is reported")
    p.set_defaults(func=cmd_run)

    p = sub.add_parser("controllers", help="list the available controllers")
    p.set_defaults(func=cmd_controllers)

    p = sub.add_parser("check-controller", help="run the conformance checks of a controller "
                       "(docs/plugins.md), numba bounds checking included")
    p.add_argument("name", help="controller name (built-in or plugin)")
    p.set_defaults(func=cmd_check_controller)

    p = sub.add_parser("show-config", help="print the full scenario as TOML, every value "
                       "commented with its unit and provenance")
    _add_scenario_args(p)
    p.set_defaults(func=cmd_show_config)

    from swarm.study_cli import add_subcommands

    add_subcommands(sub)
    for p in sub.choices.values():   # --debug also after the subcommand
        p.add_argument("--debug", action="store_true", default=argparse.SUPPRESS,
                       help="show the full traceback of an error")
    return parser


#: Errors of the user's input (scenario, parameters, names, files): exit code 2.
USER_ERRORS: tuple[type[BaseException], ...] = (ValueError, KeyError, LookupError, OSError)


def debug_wanted(args: argparse.Namespace | None = None) -> bool:
    """``--debug`` given, or ``SWARM_DEBUG`` set to anything but empty or 0."""
    return bool(getattr(args, "debug", False)) or os.environ.get("SWARM_DEBUG", "") not in ("", "0")


def one_line(exc: BaseException) -> str:
    """An exception's message on one line (whitespace runs collapsed)."""
    text = " ".join(str(exc).split())
    return text or type(exc).__name__


def run_command(func: Callable[[Any], Any], args: argparse.Namespace) -> int:
    """Call a subcommand; any error becomes one line on stderr, no traceback unless
    debugging. Exit codes: 0 done, 2 bad input or a faulty controller, 1 an internal
    error, 130 interrupted."""
    from swarm.registry import PluginError
    from swarm.run import ControllerError

    try:
        return int(func(args) or 0)
    except KeyboardInterrupt:
        if debug_wanted(args):
            raise
        print("swarm: interrupted", file=sys.stderr)
        return 130
    except Exception as exc:  # noqa: BLE001 - every error is reported, on one line
        if debug_wanted(args):
            raise
        if isinstance(exc, (*USER_ERRORS, ControllerError, PluginError)):
            print(f"swarm: error: {one_line(exc)}", file=sys.stderr)
            return 2
        print(f"swarm: internal error: {type(exc).__name__}: {one_line(exc)} (run with "
              "--debug for the traceback)", file=sys.stderr)
        return 1


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    return run_command(args.func, args)


if __name__ == "__main__":
    raise SystemExit(main())
