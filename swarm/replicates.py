"""Many runs of (scenario, controller, seed), streamed to disk as they finish.

A study is a list of ``RunTask``s. ``run_replicates`` executes them through
``swarm.parallel.map_tasks`` (serial, local processes or Dask) and writes each
finished run at once, atomically, to ``runs/<group>/<index>.json`` in the
study folder. ``assemble`` then reads those files one at a time, in the fixed
order (group order of the study, then run index), and writes the tidy tables
of docs/studies.md:

- ``results.csv``     one row per run
- ``timeseries.csv``  one row per run and record
- ``clusters.jsonl``  every cluster of every record, one JSON line per record

Layout and why:

- Per-run files, not one growing file: a run is finished exactly when its file
  exists and parses, which makes ``resume`` a directory listing, and a killed
  study loses at most the runs in flight. The tables are assembled from the
  per-run files in a fixed order, never in completion order, so every executor
  and worker count gives byte-identical files. Floats are written with
  ``repr`` (shortest round-trip form).
- Nothing grows with the number of runs: the runner keeps a bounded window of
  tasks in flight, and ``assemble`` streams file by file.
- A run that raises is data: its file records ``status = "error"`` and the
  traceback, the other runs go on, and ``resume`` does not retry it (it is
  deterministic; use ``retry_failed=True`` to try again after a fix). So is a
  run whose worker process dies (the cause is recorded) or that runs past its
  wall-clock limit (``status = "timeout"``).
- The worker resolves the run function and optional metrics function from
  ``"module:name"`` strings, so a task pickles to any process or Dask worker.

Seeds: ``group_seeds(root_seed, n_groups, n_runs)`` gives every group its own
stream of run seeds derived from one root seed (``swarm.derive_seeds``), so run
``i`` of a group keeps its seed when more runs or groups are added.
"""

from __future__ import annotations

import importlib
import json
import math
import os
import platform
import subprocess
import time
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from swarm.kernels.rng import derive_seeds
from swarm.parallel import check_executor, map_tasks

RUNS_DIR = "runs"
TRACES_DIR = "traces"
MANIFEST = "manifest.json"
INVOCATIONS = "invocations.jsonl"
RESULTS_CSV = "results.csv"
TIMESERIES_CSV = "timeseries.csv"
CLUSTERS_JSONL = "clusters.jsonl"

#: Columns every results.csv row has, in this order; metric columns follow, sorted.
RESULT_COLUMNS = ("group", "controller", "index", "seed", "status", "foraging_time_s",
                  "foraging_time_min", "censored", "n_steps", "n_records")
TIMESERIES_COLUMNS = ("group", "controller", "index", "record", "time_s", "n_clusters",
                      "largest", "n_held")


class RunTask(NamedTuple):
    """One run of a study.

    group: the label the run is filed under (a method name, "robots_3", ...),
        used as a folder name, so letters, digits, ``_``, ``-`` and ``.`` only.
    index: the run's index within its group (0-based).
    seed: the run seed.
    scenario: a ``swarm.Scenario``.
    controller: the registered controller name passed to the run function.
    controller_params: parameter overrides for the controller, or None.
    run_fn: ``"module:function"`` called as ``fn(scenario, controller, seed=,
        controller_params=)``; defaults to ``swarm.run``.
    metrics_fn: optional ``"module:function"`` called as ``fn(result,
        scenario)`` returning a dict of extra scalar per-run metrics.
    keep_trace: also store the run's full records (poses, pucks) under
        ``traces/<group>/<index>.npz`` (for snapshots, trajectories, animation).
    """

    group: str
    index: int
    seed: int
    scenario: Any
    controller: str
    controller_params: dict | None = None
    run_fn: str = "swarm:run"
    metrics_fn: str | None = None
    keep_trace: bool = False


def group_seeds(root_seed: int, n_groups: int, n_runs: int) -> list[list[int]]:
    """``n_runs`` run seeds for each of ``n_groups`` groups, from one root seed.

    Group ``g`` draws its runs from its own sub-root ``derive_seeds(root, G)[g]``,
    so the seeds of a group depend only on (root, g, i).
    """
    if n_groups < 0 or n_runs < 0:
        raise ValueError(f"n_groups and n_runs must be >= 0, got {n_groups}, {n_runs}")
    return [derive_seeds(sub, n_runs) for sub in derive_seeds(root_seed, n_groups)]


# ---- the worker -------------------------------------------------------------

def resolve(ref: str) -> Callable[..., Any]:
    """The object named by ``"package.module:attribute"``."""
    module, _, name = ref.partition(":")
    if not module or not name:
        raise ValueError(f"expected 'module:function', got {ref!r}")
    obj: Any = importlib.import_module(module)
    for part in name.split("."):
        obj = getattr(obj, part)
    return obj


def _json_float(x: Any) -> float | None:
    x = float(x)
    return x if math.isfinite(x) else None


def execute_task(task: RunTask) -> dict:
    """Run one task and return its JSON-ready payload (what ``runs/*.json`` holds).

    Module-level so every executor can pickle it; exceptions propagate and
    become a failed ``Outcome`` in ``map_tasks``.
    """
    from swarm.worker import report_start

    run = resolve(task.run_fn)
    if task.run_fn == "swarm:run":
        from swarm import registry

        registry.get(task.controller)   # a plugin's import is loading, not the run
    report_start()                      # the run's wall-clock limit starts here
    res = run(task.scenario, task.controller, seed=task.seed,
              controller_params=task.controller_params)
    rec = res.records
    n_rec = len(rec.time_s)
    clusters = [[[int(c.size), float(c.cx), float(c.cy)] for c in rec.clusters(i)]
                for i in range(n_rec)]
    result = {
        "foraging_time_s": _json_float(res.foraging_time_s),
        "censored": bool(res.censored),
        "n_steps": int(res.n_steps),
        "n_records": n_rec,
    }
    metrics = {f"events_{k}": int(v) for k, v in sorted(dict(res.events).items())}
    if task.metrics_fn:
        for k, v in resolve(task.metrics_fn)(res, task.scenario).items():
            metrics[k] = v if isinstance(v, (bool, int, str)) else _json_float(v)
    payload = {
        "group": task.group, "controller": task.controller, "index": task.index,
        "seed": task.seed, "status": "ok", "error": None,
        "result": result, "metrics": metrics,
        "timeseries": {
            "time_s": [float(t) for t in rec.time_s],
            "n_clusters": [int(v) for v in rec.n_clusters],
            "largest": [int(v) for v in rec.largest],
            "n_held": [int(v) for v in rec.n_held],
        },
        "clusters": clusters,
    }
    if task.keep_trace:
        payload["trace"] = {name: np.asarray(getattr(rec, name)) for name in TRACE_FIELDS}
    return payload


execute_task.reports_start = True   # type: ignore[attr-defined] - see map_tasks


TRACE_FIELDS = ("time_s", "n_clusters", "largest", "n_held", "robot_xy", "robot_theta",
                "puck_xy", "puck_level", "puck_holder", "puck_cluster")


def _error_payload(task: RunTask, error: str, status: str = "error") -> dict:
    return {"group": task.group, "controller": task.controller, "index": task.index,
            "seed": task.seed, "status": status, "error": error,
            "result": None, "metrics": {}, "timeseries": None, "clusters": None}


#: s, the part of the default wall-clock limit of a run that does not grow with it
#: (process start, imports, a first compilation of the loop or a plugin) [default].
TIMEOUT_BASE_S = 600.0
#: s per robot-step and per puck in the default limit: ~50 times the measured cost of
#: a canonical step (~0.36 us per robot-step) [default].
TIMEOUT_PER_ROBOT_STEP_S = 20e-6
TIMEOUT_PER_ROBOT_STEP_PUCK_S = 20e-9


def default_run_timeout(task: RunTask) -> float:
    """The default wall-clock limit of one run, from its scenario's step count: a generous
    bound (a run that takes longer hangs), never a tight one."""
    from swarm.scenario import estimate_cost, puck_count

    if not hasattr(task.scenario, "robots"):
        return TIMEOUT_BASE_S * 6   # not a Scenario (a test's stand-in): one hour
    cost = estimate_cost(task.scenario)
    return TIMEOUT_BASE_S + cost.robot_steps * (
        TIMEOUT_PER_ROBOT_STEP_S + puck_count(task.scenario) * TIMEOUT_PER_ROBOT_STEP_PUCK_S)


# ---- files -------------------------------------------------------------------

def atomic_write_text(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` so readers see the old file or the new one, never half."""
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    with open(tmp, "w", encoding="utf-8", newline="\n") as fh:
        fh.write(text)
        fh.flush()
        os.fsync(fh.fileno())
    os.replace(tmp, path)


def atomic_write_npz(path: Path, arrays: dict[str, np.ndarray]) -> None:
    """``np.savez_compressed`` through a temporary file and ``os.replace``."""
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}.npz")
    np.savez_compressed(tmp, **arrays)
    os.replace(tmp, path)


def run_path(out: Path, group: str, index: int) -> Path:
    return Path(out) / RUNS_DIR / group / f"{index:05d}.json"


def trace_path(out: Path, group: str, index: int) -> Path:
    return Path(out) / TRACES_DIR / group / f"{index:05d}.npz"


def read_run(path: Path) -> dict | None:
    """A run file's payload, or None if it is missing or does not parse."""
    try:
        with open(path, encoding="utf-8") as fh:
            payload = json.load(fh)
    except (OSError, ValueError):
        return None
    return payload if isinstance(payload, dict) and "status" in payload else None


def write_run(out: Path, payload: dict) -> None:
    """Store one finished run: its trace first (if any), then its JSON file.

    The JSON file is the "finished" mark, so it is written last.
    """
    trace = payload.pop("trace", None)
    if trace is not None:
        atomic_write_npz(trace_path(out, payload["group"], payload["index"]), trace)
    text = json.dumps(payload, separators=(",", ":"), allow_nan=False)
    atomic_write_text(run_path(out, payload["group"], payload["index"]), text)


# ---- the runner --------------------------------------------------------------

@dataclass
class ReplicateReport:
    """What ``run_replicates`` did."""

    n_tasks: int
    n_skipped: int = 0
    n_done: int = 0
    n_failed: int = 0
    wall_s: float = 0.0
    failures: list[tuple[str, int, str]] = field(default_factory=list)


def _check_tasks(tasks: Sequence[RunTask]) -> None:
    seen = set()
    for t in tasks:
        if not t.group or any(not (c.isalnum() or c in "_-.") for c in t.group):
            raise ValueError(f"task group must be letters, digits, '_', '-', '.'; got {t.group!r}")
        if t.index < 0:
            raise ValueError(f"task index must be >= 0, got {t.index} in group {t.group!r}")
        key = (t.group, t.index)
        if key in seen:
            raise ValueError(f"duplicate task {key}")
        seen.add(key)


def pending_tasks(out: Path, tasks: Sequence[RunTask], retry_failed: bool = False
                  ) -> list[RunTask]:
    """The tasks whose run file is missing or unreadable, whose kept trace is missing or
    unreadable (the run is redone: it is deterministic), or, with ``retry_failed``,
    whose run failed (error or timeout)."""
    todo = []
    for t in tasks:
        payload = read_run(run_path(out, t.group, t.index))
        if payload is None or (retry_failed and payload["status"] != "ok") or \
                (payload["status"] == "ok" and t.keep_trace and not _trace_ok(out, t)):
            todo.append(t)
    return todo


def _trace_ok(out: Path, t: RunTask) -> bool:
    import zipfile

    try:
        with np.load(trace_path(out, t.group, t.index)) as z:
            return all(name in z.files for name in TRACE_FIELDS)
    except (OSError, ValueError, EOFError, zipfile.BadZipFile):
        return False


def remove_stray_temp_files(out: Path) -> int:
    """Delete the temporary files a killed study left behind (``.NAME.tmp-PID...``);
    returns how many."""
    n = 0
    for folder in (out, out / RUNS_DIR, out / TRACES_DIR):
        if not folder.is_dir():
            continue
        paths = folder.glob(".*.tmp-*") if folder == out else folder.rglob(".*.tmp-*")
        for path in paths:
            if path.is_file():
                path.unlink(missing_ok=True)
                n += 1
    return n


def run_replicates(
    out: str | Path,
    tasks: Sequence[RunTask],
    *,
    executor: str = "process",
    workers: int | None = None,
    scheduler: str | None = None,
    resume: bool = False,
    retry_failed: bool = False,
    progress: bool = True,
    run_timeout: float | None = None,
) -> ReplicateReport:
    """Execute ``tasks``, writing each finished run to ``out/runs/`` at once.

    resume: skip runs already on disk (failed ones too, unless ``retry_failed``),
    delete stray temporary files and redo runs whose kept trace is missing;
    without it an existing ``runs/`` folder with any run in it is refused (use a
    new folder or resume). A failed run is written with its error and the others
    continue: on the process and Dask executors that includes a run whose worker
    process dies (``status = "error"`` with the cause) and one that runs past
    its wall-clock limit (``status = "timeout"``). run_timeout: seconds per run;
    None: ``default_run_timeout`` on the process and Dask executors and no limit
    on the serial one; 0: no limit. A limit on the serial executor runs the
    tasks one at a time in an isolated worker process. ``progress`` shows a
    tqdm bar (runs done, ETA, failures) on stderr.
    """
    check_executor(executor, workers)
    _check_tasks(tasks)
    out = Path(out)
    runs_dir = out / RUNS_DIR
    if not resume and runs_dir.exists() and any(runs_dir.rglob("*.json")):
        raise FileExistsError(f"{runs_dir} already holds runs; pass resume=True (--resume) "
                              "to continue that study, or choose a new output folder")
    if run_timeout is not None and (isinstance(run_timeout, bool) or
                                    not 0 <= run_timeout < math.inf):
        raise ValueError(f"run_timeout must be a number of seconds >= 0 (0: no limit), got "
                         f"{run_timeout!r}")
    if resume:
        remove_stray_temp_files(out)
    todo = pending_tasks(out, tasks, retry_failed) if resume else list(tasks)
    if run_timeout is None:
        timeout = None if executor == "serial" else default_run_timeout
    else:
        timeout = run_timeout or None
    report = ReplicateReport(n_tasks=len(tasks), n_skipped=len(tasks) - len(todo))
    t0 = time.perf_counter()
    bar = _progress_bar(len(tasks), report.n_skipped, progress)
    try:
        for outcome in map_tasks(execute_task, todo, executor=executor, workers=workers,
                                 scheduler=scheduler, timeout=timeout):
            task = todo[outcome.index]
            if outcome.ok:
                payload = outcome.value
            else:
                payload = _error_payload(task, outcome.error,
                                         "timeout" if outcome.timed_out else "error")
                report.n_failed += 1
                report.failures.append((task.group, task.index,
                                        _last_line(outcome.error)))
            write_run(out, payload)
            report.n_done += 1
            if bar is not None:
                bar.update(1)
                bar.set_postfix(failed=report.n_failed, refresh=False)
    finally:
        if bar is not None:
            bar.close()
    report.wall_s = time.perf_counter() - t0
    return report


def _last_line(text: str | None) -> str:
    lines = [ln for ln in (text or "").strip().splitlines() if ln.strip()]
    return lines[-1].strip() if lines else ""


def _progress_bar(total: int, initial: int, enabled: bool):  # noqa: ANN202 - tqdm or None
    if not enabled:
        return None
    from tqdm import tqdm

    bar = tqdm(total=total, initial=initial, unit="run", dynamic_ncols=True,
               desc="runs", smoothing=0.1)
    bar.set_postfix(failed=0, refresh=False)
    return bar


# ---- assembling the tables ------------------------------------------------------

def format_value(v: Any) -> str:
    """A CSV cell: floats by ``repr`` (``nan`` for a NaN value), bools as true/false,
    an empty cell for a value that does not exist (the columns of a failed run)."""
    if v is None:
        return ""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return repr(v) if math.isfinite(v) else "nan"
    if isinstance(v, str):
        return _csv_quote(v)
    return str(v)


def _csv_quote(s: str) -> str:
    if any(c in s for c in ',"\n\r'):
        return '"' + s.replace('"', '""') + '"'
    return s


def iter_runs(out: Path, tasks: Sequence[RunTask]) -> Iterator[dict]:
    """Payloads of ``tasks`` in the fixed order (group order, then index), one at a time."""
    order = _ordered(tasks)
    for t in order:
        payload = read_run(run_path(out, t.group, t.index))
        if payload is None:
            raise FileNotFoundError(f"run {t.group}/{t.index} has no result file; "
                                    "the study is incomplete (rerun with --resume)")
        yield payload


def _ordered(tasks: Sequence[RunTask]) -> list[RunTask]:
    rank = {}
    for t in tasks:
        rank.setdefault(t.group, len(rank))
    return sorted(tasks, key=lambda t: (rank[t.group], t.index))


def assemble(out: str | Path, tasks: Sequence[RunTask]) -> None:
    """Write results.csv, timeseries.csv and clusters.jsonl from the run files.

    Streams: one run file in memory at a time (two passes: the first collects
    the metric column names, the second writes).
    """
    out = Path(out)
    metric_cols: set[str] = set()
    for p in iter_runs(out, tasks):
        metric_cols.update(p["metrics"])
    cols = list(RESULT_COLUMNS) + sorted(metric_cols) + ["error"]

    tmp = {name: out / f".{name}.tmp-{os.getpid()}"
           for name in (RESULTS_CSV, TIMESERIES_CSV, CLUSTERS_JSONL)}
    with open(tmp[RESULTS_CSV], "w", encoding="utf-8", newline="\n") as fr, \
            open(tmp[TIMESERIES_CSV], "w", encoding="utf-8", newline="\n") as ft, \
            open(tmp[CLUSTERS_JSONL], "w", encoding="utf-8", newline="\n") as fc:
        fr.write(",".join(cols) + "\n")
        ft.write(",".join(TIMESERIES_COLUMNS) + "\n")
        for p in iter_runs(out, tasks):
            row = _result_row(p)
            fr.write(",".join(format_value(row.get(c)) for c in cols) + "\n")
            if p["status"] != "ok":
                continue
            ts = p["timeseries"]
            head = f"{_csv_quote(p['group'])},{_csv_quote(p['controller'])},{p['index']}"
            for k, t in enumerate(ts["time_s"]):
                ft.write(f"{head},{k},{format_value(t)},{ts['n_clusters'][k]},"
                         f"{ts['largest'][k]},{ts['n_held'][k]}\n")
            for k, (t, cl) in enumerate(zip(ts["time_s"], p["clusters"], strict=True)):
                line = {"group": p["group"], "controller": p["controller"],
                        "index": p["index"], "record": k, "time_s": t,
                        "clusters": cl}
                fc.write(json.dumps(line, separators=(",", ":")) + "\n")
    for name, path in tmp.items():
        os.replace(path, out / name)


def _result_row(p: dict) -> dict:
    row = {"group": p["group"], "controller": p["controller"], "index": p["index"],
           "seed": p["seed"], "status": p["status"]}
    if p["status"] == "ok":
        r = p["result"]
        t = r["foraging_time_s"]
        t = math.nan if t is None else t    # censored: NaN, a value, not a missing cell
        row.update(foraging_time_s=t, foraging_time_min=t / 60.0,
                   censored=r["censored"], n_steps=r["n_steps"], n_records=r["n_records"])
        # a metric stored as null is a NaN value of a finished run, not a missing cell
        row.update({k: math.nan if v is None else v for k, v in p["metrics"].items()})
        row["error"] = ""
    else:
        row["error"] = _last_line(p["error"])
    return row


# ---- the manifest ----------------------------------------------------------------

def git_commit(path: str | Path | None = None) -> dict:
    """The git commit of the source tree (and whether it has uncommitted changes)."""
    where = Path(path) if path else Path(__file__).resolve().parent
    try:
        commit = subprocess.run(["git", "rev-parse", "HEAD"], cwd=where, capture_output=True,
                                text=True, timeout=10, check=True).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"],
                               cwd=where, capture_output=True, text=True, timeout=10,
                               check=True).stdout.strip() != ""
    except (OSError, subprocess.SubprocessError):
        return {"commit": None, "dirty": None}
    return {"commit": commit, "dirty": dirty}


def versions() -> dict:
    """Versions of Python and of the packages a run depends on."""
    from importlib import metadata

    out = {"python": platform.python_version()}
    for dist in ("swarm-foraging", "numpy", "numba", "scipy", "matplotlib", "pydantic"):
        try:
            out[dist] = metadata.version(dist)
        except metadata.PackageNotFoundError:
            out[dist] = None
    return out


def write_manifest(out: str | Path, manifest: dict, resume: bool = False) -> None:
    """Write ``manifest.json``; on resume, refuse if the stored study config differs.

    The manifest holds only what determines the results (config, seeds,
    versions, commit), so a resumed study's manifest equals an uninterrupted
    one's. When and how a study was executed goes to ``invocations.jsonl``.
    """
    out = Path(out)
    path = out / MANIFEST
    if path.exists():
        old = json.loads(path.read_text(encoding="utf-8"))
        for key in ("study", "config", "seeds"):
            if old.get(key) != manifest.get(key):
                if not resume:
                    break
                raise ValueError(f"{path}: the stored study {key!r} differs from this one; "
                                 "resume only with the same options, or use a new folder")
    atomic_write_text(path, json.dumps(manifest, indent=2, sort_keys=True) + "\n")


def log_invocation(out: str | Path, entry: dict) -> None:
    """Append one line describing an execution (executor, workers, wall time) to the log."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    with open(out / INVOCATIONS, "a", encoding="utf-8") as fh:
        fh.write(json.dumps(entry, sort_keys=True) + "\n")
