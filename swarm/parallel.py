"""One way to run many independent tasks: serially, in local processes, or on Dask.

``map_tasks(fn, tasks, executor=..., workers=...)`` yields ``Outcome``s as
tasks finish, in completion order; every outcome carries the task's index so
callers can write results at once and sort later. A task that raises becomes
an outcome with ``error`` set (the traceback text) and the others go on.

Results never depend on the executor: a task is a pure function of its
arguments (seeds included), so serial, process and Dask runs agree bit for bit.
``fn`` must be importable by name (a module-level function) for the process
and Dask executors.
"""

from __future__ import annotations

import os
import traceback
from collections.abc import Callable, Iterable, Iterator
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from dataclasses import dataclass
from itertools import islice
from typing import Any

EXECUTORS = ("serial", "process", "dask")


@dataclass(frozen=True)
class Outcome:
    """What one task produced: ``value`` or ``error`` (a traceback string)."""

    index: int
    value: Any = None
    error: str | None = None

    @property
    def ok(self) -> bool:
        return self.error is None


def _call(fn: Callable[[Any], Any], index: int, task: Any) -> Outcome:
    try:
        return Outcome(index, fn(task))
    except Exception:  # noqa: BLE001 - a failed task is data, the others go on
        return Outcome(index, error=traceback.format_exc())


def default_workers() -> int:
    """Cores available to this process."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


def check_executor(executor: str, workers: int | None) -> None:
    """Refuse an unknown executor or a non-positive worker count."""
    if executor not in EXECUTORS:
        raise ValueError(f"executor must be one of {', '.join(EXECUTORS)}; got {executor!r}")
    if workers is not None and workers < 1:
        raise ValueError(f"workers must be >= 1, got {workers}")


def map_tasks(
    fn: Callable[[Any], Any],
    tasks: Iterable[Any],
    executor: str = "process",
    workers: int | None = None,
    scheduler: str | None = None,
) -> Iterator[Outcome]:
    """Run ``fn(task)`` for every task; yield an ``Outcome`` as each finishes.

    executor: ``serial`` (this process), ``process`` (a local process pool of
    ``workers``, default all cores) or ``dask`` (``scheduler`` address, or an
    embedded local cluster of ``workers`` processes when it is None).
    """
    check_executor(executor, workers)
    indexed = list(enumerate(tasks))
    if not indexed:
        return
    if executor == "serial" or (executor == "process" and workers == 1):
        for i, task in indexed:
            yield _call(fn, i, task)
        return
    n = workers or default_workers()
    if executor == "process":
        yield from _map_process(fn, indexed, n)
    else:
        yield from _map_dask(fn, indexed, n, scheduler)


def _window(n: int) -> int:
    """Tasks kept in flight: enough to keep ``n`` workers busy, few enough that
    memory does not grow with the number of tasks (results are yielded, not kept)."""
    return 2 * n + 2


def _map_process(fn: Callable[[Any], Any], indexed: list, n: int) -> Iterator[Outcome]:
    import multiprocessing as mp

    # forkserver/spawn keep numba's threading layer and open files out of the children
    ctx = mp.get_context("forkserver" if "forkserver" in mp.get_all_start_methods() else "spawn")
    todo = iter(indexed)
    with ProcessPoolExecutor(max_workers=n, mp_context=ctx) as pool:
        pending = {pool.submit(_call, fn, i, task) for i, task in islice(todo, _window(n))}
        try:
            while pending:
                done, pending = wait(pending, return_when=FIRST_COMPLETED)
                for i, task in islice(todo, len(done)):
                    pending.add(pool.submit(_call, fn, i, task))
                for fut in done:
                    yield fut.result()
        finally:
            for fut in pending:
                fut.cancel()


def _map_dask(fn: Callable[[Any], Any], indexed: list, n: int,
              scheduler: str | None) -> Iterator[Outcome]:
    try:
        from dask.distributed import Client, LocalCluster, as_completed
    except ImportError as exc:  # pragma: no cover - depends on the extra
        raise RuntimeError("the dask executor needs the 'dask' extra: "
                           "pip install 'swarm-foraging[dask]'") from exc
    cluster = None
    if scheduler is None:
        cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                               dashboard_address=None)
        client = Client(cluster)
    else:
        client = Client(scheduler)
    todo = iter(indexed)
    try:
        # a bounded window of futures: the cluster holds at most that many results
        # a remote cluster may have more workers than this machine has cores
        slots = max(n, sum(client.nthreads().values()))
        window = as_completed([client.submit(_call, fn, i, task, pure=False)
                               for i, task in islice(todo, _window(slots))])
        for fut in window:
            for i, task in islice(todo, 1):
                window.add(client.submit(_call, fn, i, task, pure=False))
            outcome = fut.result()
            fut.release()
            yield outcome
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
