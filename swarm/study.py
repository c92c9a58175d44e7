"""Studies: find them by name, run them with your own controllers, scenario and parameters.

A study is a module with ``main(out, *, runs, seed, smoke, opts, ...)``,
``summarize(out)``, ``plot(out)`` and ``group_scenario(config, group)``.
Studies are registered under the entry-point group ``swarm.studies``
(``name = package.module``), so a study package of your own appears in
``swarm study --help`` once installed. The project's own studies are declared
the same way in its setup.cfg.

>>> from swarm import study
>>> "compare_controllers" in study.names()
True

``run_study`` is the Python route of ``swarm study``::

    study.run_study("compare_controllers", "out/mine",
                    controllers=["random_walk", "my_plugin"],
                    overrides=["robots.count=3"], params={"my_plugin": {"gain": 2.0}})

A study takes the choices it supports as keyword arguments of its ``main``:
``controllers`` (the controllers to compare), ``overrides`` (``section.key=
value`` applied to its scenarios) and ``params`` (controller parameters by
controller). Asking a study for a choice it does not offer is an error, never
silently ignored. This module also writes the study folder (``execute``):
manifest, runs, invocation log and tables.
"""

from __future__ import annotations

import configparser
import difflib
import importlib
import inspect
import json
import shutil
import sys
import time
from collections.abc import Mapping, Sequence
from importlib.metadata import entry_points
from pathlib import Path
from types import ModuleType
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field

from swarm import provenance, replicates

GROUP = "swarm.studies"
#: The choices a study may offer, as keyword arguments of its ``main``, and their options.
CHOICES = {"controllers": "--controllers", "overrides": "--set", "params": "--param"}


class StudyError(ValueError):
    """A study cannot be run as asked (the message is one line for the command line)."""


class StudyExistsError(StudyError):
    """The study folder already holds runs, and neither resume nor force was asked for."""


class ExecOptions(BaseModel):
    """How to execute a study; never part of its results."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    executor: Literal["serial", "process", "dask"] = "process"
    workers: int | None = Field(None, ge=1)
    scheduler: str | None = None
    resume: bool = False
    force: bool = False
    progress: bool = True
    retry_failed: bool = False
    run_timeout: float | None = Field(None, ge=0, allow_inf_nan=False)


# ---- finding studies --------------------------------------------------------------------

def _source_tree_targets() -> dict[str, str]:
    """Studies declared in the setup.cfg of the source tree this package runs from, if any.

    Lets a checkout (or an editable install whose metadata predates a new
    study) list the studies its setup.cfg declares without reinstalling.
    """
    cfg_path = Path(__file__).resolve().parents[1] / "setup.cfg"
    if not cfg_path.is_file():
        return {}
    cfg = configparser.ConfigParser()
    try:
        cfg.read(cfg_path, encoding="utf-8")
        block = cfg.get("options.entry_points", GROUP, fallback="")
    except configparser.Error:
        return {}
    targets = {}
    for line in block.strip().splitlines():
        name, sep, target = line.partition("=")
        if sep:
            targets[name.strip()] = target.strip()
    return targets


def _targets() -> dict[str, str]:
    targets = {ep.name: ep.value for ep in entry_points(group=GROUP)}
    targets.update(_source_tree_targets())
    return targets


def names() -> list[str]:
    """Every available study name, sorted."""
    return sorted(_targets())


def get(name: str) -> ModuleType:
    """The study module registered as ``name``; an unknown name fails with the closest match."""
    targets = _targets()
    if name not in targets:
        close = difflib.get_close_matches(name, targets, n=1)
        hint = f"did you mean {close[0]!r}? " if close else ""
        raise StudyError(f"unknown study {name!r}; {hint}studies: {', '.join(sorted(targets))}")
    module, _, attr = targets[name].partition(":")
    loaded = importlib.import_module(module)
    return getattr(loaded, attr) if attr else loaded


def choices_of(module: Any) -> tuple[str, ...]:
    """The choices of ``CHOICES`` that a study module's ``main`` accepts."""
    params = inspect.signature(module.main).parameters
    return tuple(c for c in CHOICES if c in params)


# ---- the user's choices --------------------------------------------------------------

def parse_params(items: Sequence[str]) -> dict[str, dict[str, float]]:
    """``["ctrl.name=2", ...]`` -> ``{"ctrl": {"name": 2.0}}`` (the ``--param`` option)."""
    out: dict[str, dict[str, float]] = {}
    for item in items:
        key, sep, value = item.partition("=")
        ctrl, dot, name = key.strip().partition(".")
        if not sep or not dot or not ctrl or not name:
            raise StudyError(f"--param {item!r} must look like controller.parameter=value")
        try:
            out.setdefault(ctrl, {})[name] = float(value)
        except ValueError:
            raise StudyError(f"--param {item!r}: value {value!r} is not a number") from None
    return out


def check_controllers(names_: Sequence[str]) -> tuple[str, ...]:
    """The names, each checked against the registry (unknown -> error with the closest match)."""
    from swarm import registry

    names_ = tuple(n.strip() for n in names_ if n.strip())
    if not names_:
        raise StudyError("--controllers: give at least one controller name")
    dup = sorted({n for n in names_ if names_.count(n) > 1})
    if dup:
        raise StudyError(f"--controllers: {', '.join(dup)} given twice")
    for n in names_:
        try:
            registry.get(n)
        except KeyError as exc:
            raise StudyError(str(exc)) from None
    return names_


def check_params(params: Mapping[str, Mapping[str, float]] | None,
                 controllers: Sequence[str]) -> dict[str, dict[str, float]]:
    """Parameter overrides by controller, each a controller of the study with valid values."""
    from swarm import registry

    params = {c: dict(p) for c, p in (params or {}).items()}
    for ctrl, values in params.items():
        if ctrl not in controllers:
            close = difflib.get_close_matches(ctrl, controllers, n=1)
            hint = f"did you mean {close[0]!r}? " if close else ""
            raise StudyError(f"--param {ctrl}.*: {ctrl!r} is not a controller of this study; "
                             f"{hint}controllers: {', '.join(controllers)}")
        try:
            registry.get(ctrl).make_params(**values)
        except (TypeError, ValueError) as exc:
            raise StudyError(f"--param {ctrl}.*: {exc}") from None
    return params


# ---- running a study -----------------------------------------------------------------

def run_study(name: str, out: str | Path | None = None, *, runs: int | None = None,
              seed: int | None = None, smoke: bool = False,
              controllers: Sequence[str] | None = None, overrides: Sequence[str] = (),
              params: Mapping[str, Mapping[str, float]] | None = None,
              opts: ExecOptions | None = None) -> Path:
    """Run study ``name`` into ``out`` (default ``out/<name>``); return the folder.

    controllers, overrides and params are the study's choices (see the module);
    each must be offered by the study. ``opts`` says how to execute it.
    """
    module = get(name)
    offered = choices_of(module)
    given = {"controllers": controllers, "overrides": tuple(overrides) or None,
             "params": dict(params) if params else None}
    kwargs: dict[str, Any] = {}
    for choice, value in given.items():
        if value is None:
            continue
        if choice not in offered:
            accepted = ", ".join(CHOICES[c] for c in offered) or "none"
            raise StudyError(f"study {name!r} does not take {CHOICES[choice]} "
                             f"(its choices: {accepted})")
        kwargs[choice] = value
    if controllers is not None:
        kwargs["controllers"] = check_controllers(controllers)
    out = Path(out) if out is not None else Path("out") / name
    return Path(module.main(out, runs=runs, seed=seed, smoke=smoke,
                            opts=opts or ExecOptions(), **kwargs))


# ---- the study folder -------------------------------------------------------------------

#: Files a study writes at the top of its folder (``--force`` removes them, and ``*.png``).
STUDY_FILES = (replicates.MANIFEST, replicates.RESULTS_CSV, replicates.TIMESERIES_CSV,
               replicates.CLUSTERS_JSONL, "invocations.jsonl", "summary.md")


def holds_runs(out: Path) -> bool:
    runs = out / replicates.RUNS_DIR
    return runs.is_dir() and any(runs.rglob("*.json"))


def prepare_folder(out: Path, opts: ExecOptions) -> None:
    """Refuse a folder that holds runs unless resuming; with ``force``, clear it first."""
    if opts.resume and opts.force:
        raise StudyError("--resume and --force exclude each other")
    if not holds_runs(out) or opts.resume:
        return
    if not opts.force:
        raise StudyExistsError(f"{out} already holds the runs of a study; add --resume to "
                               "continue it or --force to replace it (or choose another --out)")
    if not (out / replicates.MANIFEST).is_file():
        raise StudyError(f"{out} holds runs but no {replicates.MANIFEST}; not clearing a folder "
                         "that is not a study folder")
    for sub in (replicates.RUNS_DIR, replicates.TRACES_DIR):
        shutil.rmtree(out / sub, ignore_errors=True)
    for path in [out / f for f in STUDY_FILES] + sorted(out.glob("*.png")):
        path.unlink(missing_ok=True)


def controller_info(names_: Sequence[str], overrides: dict[str, dict] | None = None) -> dict:
    """Name, description, parameters and package version of each controller (for the manifest).

    A name the registry does not know (a test's fake) is recorded as unknown.
    """
    from swarm import registry

    info = {}
    for name in dict.fromkeys(names_):
        entry: dict[str, Any] = {"name": name, "overrides": (overrides or {}).get(name) or {}}
        try:
            ctrl = registry.get(name)
        except Exception as exc:  # noqa: BLE001 - unknown names are recorded, not fatal here
            entry["error"] = f"{type(exc).__name__}: {exc}"
            info[name] = entry
            continue
        try:
            params = ctrl.make_params(**entry["overrides"])
            entry["params"] = {k: _plain(v) for k, v in params._asdict().items()}
        except Exception as exc:  # noqa: BLE001
            entry["params_error"] = str(exc)
        entry["description"] = getattr(ctrl, "description", "")
        fn = getattr(ctrl, "decide", None)
        module = getattr(getattr(fn, "py_func", fn), "__module__", None) or type(ctrl).__module__
        entry["module"] = module
        entry["package_version"] = _package_version(module)
        info[name] = entry
    return info


def _plain(v: Any) -> Any:
    if isinstance(v, (bool, int, str)) or v is None:
        return v
    try:
        return float(v)
    except (TypeError, ValueError):
        return repr(v)


def _package_version(module: str | None) -> str | None:
    if not module:
        return None
    from importlib import metadata

    top = module.split(".")[0]
    for d in metadata.packages_distributions().get(top) or []:
        try:
            return f"{d} {metadata.version(d)}"
        except metadata.PackageNotFoundError:
            continue
    return None


def execute(study: str, out: str | Path, tasks: Sequence[replicates.RunTask], config: dict,
            opts: ExecOptions, extra: dict | None = None) -> Path:
    """Write the manifest, run every task (streaming), log the invocation, assemble tables.

    A folder that already holds runs is refused unless ``opts.resume`` (continue)
    or ``opts.force`` (start over) is set.
    """
    out = Path(out)
    prepare_folder(out, opts)
    out.mkdir(parents=True, exist_ok=True)
    seeds: dict[str, list[int]] = {}
    for t in tasks:
        seeds.setdefault(t.group, []).append(t.seed)
    manifest = {
        "study": study,
        "config": config,
        "seeds": seeds,
        "groups": list(seeds),
        "controllers": controller_info([t.controller for t in tasks],
                                       {t.controller: t.controller_params for t in tasks
                                        if t.controller_params}),
        "versions": replicates.versions(),
        "code": provenance.code_version(),
        "files": {"results": replicates.RESULTS_CSV, "timeseries": replicates.TIMESERIES_CSV,
                  "clusters": replicates.CLUSTERS_JSONL, "runs": replicates.RUNS_DIR + "/",
                  "traces": replicates.TRACES_DIR + "/"},
    }
    manifest.update(extra or {})
    replicates.write_manifest(out, manifest, resume=opts.resume)
    started = time.time()
    report = replicates.run_replicates(out, tasks, executor=opts.executor, workers=opts.workers,
                                       scheduler=opts.scheduler, resume=opts.resume,
                                       progress=opts.progress, retry_failed=opts.retry_failed,
                                       run_timeout=opts.run_timeout)
    replicates.log_invocation(out, {
        "argv": sys.argv, "executor": opts.executor, "workers": opts.workers,
        "scheduler": opts.scheduler, "resume": opts.resume, "force": opts.force,
        "started_unix": round(started, 3), "wall_s": round(report.wall_s, 3),
        "runs_total": report.n_tasks, "runs_executed": report.n_done,
        "runs_skipped": report.n_skipped, "runs_failed": report.n_failed,
        "code": manifest["code"],
    })
    replicates.assemble(out, tasks)
    for group, index, err in report.failures:
        print(f"run {group}/{index} failed: {err}", file=sys.stderr)
    return out


def read_manifest(out: str | Path) -> dict:
    """The manifest of a study folder."""
    path = Path(out) / replicates.MANIFEST
    if not path.is_file():
        raise StudyError(f"{out} is not a study folder (no {replicates.MANIFEST})")
    return json.loads(path.read_text(encoding="utf-8"))


def code_line(manifest: dict) -> str:
    """The summary line saying which code made a study (older manifests hold ``git``)."""
    return provenance.describe(manifest.get("code") or manifest.get("git"))
