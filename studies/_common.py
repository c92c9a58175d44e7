"""What every study shares: options, the manifest, executing tasks, verdict wording.

A study module defines its question, constants and scenarios, builds a list
of ``swarm.replicates.RunTask``, and hands them to ``execute``; then it
summarises and plots from the files of the study folder only, so that
``swarm plot DIR`` redraws the same figures and the summary's verdicts follow
from numbers that are in the folder.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field

from swarm import replicates
from swarm.parallel import EXECUTORS

#: Verdict words of the SPEC §7 claim lines.
SUPPORTED = "SUPPORTED"
NOT_SHOWN = "NOT SHOWN"          # the direction agrees, or not enough evidence either way
CONTRADICTED = "CONTRADICTED"    # the data show the opposite, significantly
ALPHA = 0.05                     # significance level after Holm correction [default]


class ExecOptions(BaseModel):
    """How to execute a study; never part of its results."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    executor: Literal["serial", "process", "dask"] = "process"
    workers: int | None = Field(None, ge=1)
    scheduler: str | None = None
    resume: bool = False
    progress: bool = True
    retry_failed: bool = False
    run_timeout: float | None = Field(None, ge=0, allow_inf_nan=False)


def controller_info(names: Sequence[str], overrides: dict[str, dict] | None = None) -> dict:
    """Name, description, parameters and package version of each controller (for the manifest).

    A name the registry does not know (a test's fake) is recorded as unknown.
    """
    info = {}
    try:
        from controllers import registry
    except ImportError:  # pragma: no cover - issue 3 not landed
        registry = None
    for name in dict.fromkeys(names):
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
    dists = metadata.packages_distributions().get(top) or []
    for d in dists:
        try:
            return f"{d} {metadata.version(d)}"
        except metadata.PackageNotFoundError:
            continue
    return None


def scenario_dict(scen: Any) -> dict:
    from swarm.scenario import scenario_to_dict

    return scenario_to_dict(scen)


def execute(study: str, out: str | Path, tasks: Sequence[replicates.RunTask], config: dict,
            opts: ExecOptions, extra: dict | None = None) -> Path:
    """Write the manifest, run every task (streaming), log the invocation, assemble tables."""
    out = Path(out)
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
        "git": replicates.git_commit(),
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
        "scheduler": opts.scheduler, "resume": opts.resume, "started_unix": round(started, 3),
        "wall_s": round(report.wall_s, 3), "runs_total": report.n_tasks,
        "runs_executed": report.n_done, "runs_skipped": report.n_skipped,
        "runs_failed": report.n_failed, "git": manifest["git"],
    })
    replicates.assemble(out, tasks)
    for group, index, err in report.failures:
        print(f"run {group}/{index} failed: {err}", file=sys.stderr)
    return out


def read_manifest(out: str | Path) -> dict:
    return json.loads((Path(out) / replicates.MANIFEST).read_text(encoding="utf-8"))


def fmt_min(x: float) -> str:
    """Minutes for a table: '> limit' for a censored statistic."""
    if x is None or math.isnan(x):
        return "n/a"
    if math.isinf(x):
        return "> limit"
    return f"{x:.1f}"


def fmt_p(p: float) -> str:
    if p is None or math.isnan(p):
        return "n/a"
    return f"{p:.2e}" if p < 1e-3 else f"{p:.3f}"


def faster_verdict(pairs: Sequence[dict], alpha: float = ALPHA) -> tuple[str, str]:
    """Verdict on "each A is faster than each B" from pairwise tests.

    pairs: dicts with ``fast``, ``slow`` (names), ``effect`` (P(fast's time
    < slow's time), ties half) and ``p_holm``. SUPPORTED when every pair
    points the claimed way (effect > 0.5) with p_holm < alpha; CONTRADICTED
    when some pair points the other way with p_holm < alpha; otherwise NOT
    SHOWN. Returns (verdict, reason).
    """
    if not pairs:
        return NOT_SHOWN, "no comparisons available"
    against = [p for p in pairs if p["effect"] < 0.5 and p["p_holm"] < alpha]
    agree = [p for p in pairs if p["effect"] > 0.5 and p["p_holm"] < alpha]

    def names(ps: Sequence[dict]) -> str:
        return ", ".join(f"{p['fast']} vs {p['slow']} (P={p['effect']:.2f}, "
                         f"p_Holm={fmt_p(p['p_holm'])})" for p in ps)

    if against:
        return CONTRADICTED, f"significantly the other way: {names(against)}"
    if len(agree) == len(pairs):
        return SUPPORTED, f"all {len(pairs)} comparisons faster and significant at " \
                          f"alpha={alpha} after Holm: {names(agree)}"
    missing = [p for p in pairs if p not in agree]
    return NOT_SHOWN, (f"{len(agree)} of {len(pairs)} comparisons significant the claimed way; "
                       f"not shown: {names(missing)}")


def add_exec_arguments(ap: argparse.ArgumentParser) -> None:
    """The options every study takes (``swarm study NAME`` and ``python -m studies.NAME``)."""
    ap.add_argument("--runs", type=int, default=None, help="runs per group (default: the "
                    "study's quick-start value; the chapter's protocol is 30)")
    ap.add_argument("--seed", type=int, default=None, help="root seed (default: the study's "
                    "reporting seed)")
    ap.add_argument("--out", type=Path, default=None, help="study folder (default: "
                    "out/<study>)")
    ap.add_argument("--executor", choices=EXECUTORS, default="process")
    ap.add_argument("--workers", type=int, default=None, help="worker processes (default: all "
                    "cores)")
    ap.add_argument("--scheduler", default=None, help="Dask scheduler address (implies "
                    "--executor dask); without it the dask executor starts a local cluster")
    ap.add_argument("--resume", action="store_true", help="continue an interrupted study in "
                    "--out, skipping finished runs")
    ap.add_argument("--retry-failed", action="store_true", help="with --resume, run again "
                    "the runs recorded as failed (error or timeout)")
    ap.add_argument("--run-timeout", type=float, default=None, metavar="S",
                    help="wall-clock limit of one run in seconds; a run past it is recorded as "
                    "status=timeout (default: derived from the scenario's step count on the "
                    "process and dask executors, none on serial; 0: no limit)")
    ap.add_argument("--smoke", action="store_true", help="tiny, fast version (for CI)")
    ap.add_argument("--no-progress", action="store_true", help="no progress bar")


def exec_options(args: argparse.Namespace) -> ExecOptions:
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
                       resume=args.resume, progress=not args.no_progress,
                       retry_failed=args.retry_failed, run_timeout=args.run_timeout)


def cli(study_module: Any, name: str, argv: Sequence[str] | None = None) -> int:
    """``python -m studies.NAME [options]``: parse, run ``main``, print where the files are."""
    ap = argparse.ArgumentParser(prog=f"python -m studies.{name}",
                                 description=(study_module.__doc__ or "").split("\n\n")[0])
    add_exec_arguments(ap)
    ap.add_argument("--debug", action="store_true", help="show the full traceback of an error")
    args = ap.parse_args(argv)
    from swarm.cli import run_command  # errors on one line, as under ``swarm study``

    return run_command(lambda a: run_from_args(study_module, name, a), args)


def run_from_args(study_module: Any, name: str, args: argparse.Namespace) -> int:
    """Run a study module's ``main`` with parsed command-line options."""
    out = args.out or Path("out") / name
    out = study_module.main(out, runs=args.runs, seed=args.seed, smoke=args.smoke,
                            opts=exec_options(args))
    print(f"wrote {out}/ (summary.md, results.csv, timeseries.csv, clusters.jsonl, "
          "manifest.json, *.png)")
    return 0


# ---- summaries from the folder's tables -------------------------------------------

def group_times(results: dict, group: str) -> tuple[Any, Any, int]:
    """(times in min, censored flags, failed runs) of one group, from results.csv columns."""
    import numpy as np

    sel = results["group"] == group
    ok = sel & (results["status"] == "ok")
    t = np.asarray(results["foraging_time_min"][ok], dtype=float)
    c = np.asarray(results["censored"][ok], dtype=bool)
    return t, c, int(sel.sum() - ok.sum())


def describe_rows(results: dict, groups: Sequence[str], limit_min: float,
                  baseline: str | None = None) -> tuple[list[str], dict]:
    """Markdown rows of the per-group table and the ``Describe`` of every group."""
    from swarm import stats

    desc = {}
    for g in groups:
        t, c, failed = group_times(results, g)
        desc[g] = (stats.describe(t, c, limit=limit_min), failed)
    head = ["| group | runs | failed | censored | mean ± sd (restricted) | "
            "mean ± sd (completed) | median | IQR (Q1–Q3) |"
            + (f" speed-up vs {baseline} |" if baseline else ""),
            "|---|---|---|---|---|---|---|---|" + ("---|" if baseline else "")]
    rows = []
    for g in groups:
        d, failed = desc[g]
        lower = " (lower bound)" if d.n_censored else ""
        row = (f"| {g} | {d.n} | {failed} | {d.n_censored} | {fmt_min(d.mean)} ± "
               f"{fmt_min(d.sd)}{lower} | {fmt_min(d.mean_completed)} ± "
               f"{fmt_min(d.sd_completed)} | {fmt_min(d.median)} | {fmt_min(d.iqr)} "
               f"({fmt_min(d.q1)}–{fmt_min(d.q3)}) |")
        if baseline:
            base = desc[baseline][0].median if baseline in desc else math.nan
            s = stats.speedup(base, d.median)
            if math.isinf(base) and math.isfinite(d.median) and d.median > 0:
                cell = f"> {limit_min / d.median:.2f}×"  # the baseline median is > the limit
            else:
                cell = "n/a" if math.isnan(s) else f"{s:.2f}×"
            row += f" {cell} |"
        rows.append(row)
    return head + rows, desc


def pairwise_rows(results: dict, groups: Sequence[str]) -> tuple[list[str], dict]:
    """Markdown rows of all pairwise Mann-Whitney tests (Holm-corrected) and the tests by pair."""
    from swarm import stats

    pairs = [(a, b) for i, a in enumerate(groups) for b in groups[i + 1:]]
    tests = {}
    for a, b in pairs:
        ta, ca, _ = group_times(results, a)
        tb, cb, _ = group_times(results, b)
        tests[(a, b)] = stats.mann_whitney(ta, tb, ca, cb)
    adj = stats.holm([tests[p].p for p in pairs])
    out = {}
    rows = ["| A | B | U | p | p (Holm) | P(A faster than B) |", "|---|---|---|---|---|---|"]
    for (a, b), pa in zip(pairs, adj, strict=True):
        t = tests[(a, b)]
        out[(a, b)] = {"u": t.u, "p": t.p, "p_holm": float(pa), "effect": t.effect}
        out[(b, a)] = {"u": math.nan, "p": t.p, "p_holm": float(pa), "effect": 1.0 - t.effect}
        rows.append(f"| {a} | {b} | {t.u:.1f} | {fmt_p(t.p)} | {fmt_p(float(pa))} | "
                    f"{t.effect:.2f} |")
    return rows, out


CENSORING_NOTE = (
    "Censored runs (time limit reached before one cluster) are not dropped. Medians and "
    "quartiles rank them above every completed run (with one common limit this is the "
    "Kaplan–Meier estimate); a statistic that falls among them shows as '> limit'. The "
    "restricted mean counts them at the limit and is then a lower bound. Mann–Whitney U "
    "ranks them tied with each other and above all completed runs. Failed runs (errors) are "
    "listed and excluded.")
