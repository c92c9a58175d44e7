"""One way to run many independent tasks: serially, in local processes, or on Dask.

``map_tasks(fn, tasks, executor=..., workers=...)`` yields ``Outcome``s as
tasks finish, in completion order; every outcome carries the task's index so
callers can write results at once and sort later. A task that raises becomes
an outcome with ``error`` set (the traceback text) and the others go on; on the
process and Dask executors so does a task whose process dies or that runs past
its wall-clock limit (``swarm.worker``).

Results never depend on the executor: a task is a pure function of its
arguments (seeds included), so serial, process and Dask runs agree bit for bit.
``fn`` must be importable by name (a module-level function) for the process
and Dask executors; one defined in a module run with ``python -m`` is sent by
that module's importable name (``importable``), not as ``__main__``.
"""

from __future__ import annotations

import importlib
import math
import os
import sys
import threading
import time
import traceback
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass
from itertools import islice
from typing import Any

EXECUTORS = ("serial", "process", "dask")


@dataclass(frozen=True)
class Outcome:
    """What one task produced: ``value`` or ``error`` (a traceback string or the cause of a
    worker's death); ``timed_out`` when it ran past its wall-clock limit."""

    index: int
    value: Any = None
    error: str | None = None
    timed_out: bool = False

    @property
    def ok(self) -> bool:
        return self.error is None


#: A task's wall-clock limit: seconds, a function of the task, or None (no limit).
Timeout = float | Callable[[Any], float | None] | None


def _call(fn: Callable[[Any], Any], index: int, task: Any) -> Outcome:
    try:
        return Outcome(index, fn(task))
    except Exception:  # noqa: BLE001 - a failed task is data, the others go on
        return Outcome(index, error=traceback.format_exc())


def _limit(timeout: Timeout, task: Any) -> float | None:
    value = timeout(task) if callable(timeout) else timeout
    return None if value is None or value <= 0 else float(value)


def default_workers() -> int:
    """Cores available to this process."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


def importable(fn: Callable[[Any], Any]) -> Callable[[Any], Any]:
    """``fn``, or the same function reached through its module's importable name.

    A worker process cannot unpickle ``__main__.f``: its ``__main__`` is the
    worker, not the script. When the script was run with ``python -m pkg.mod``,
    ``f`` is also ``pkg.mod.f``, which any worker can import.
    """
    if getattr(fn, "__module__", None) != "__main__":
        return fn
    spec = getattr(sys.modules["__main__"], "__spec__", None)
    if spec is None or not spec.name or spec.name == "__main__":
        return fn   # a plain script: only the serial executor can run its functions
    found = importlib.import_module(spec.name)
    for part in fn.__qualname__.split("."):
        found = getattr(found, part)
    return found


def check_executor(executor: str, workers: int | None) -> None:
    """Refuse an unknown executor or a non-positive worker count."""
    if executor not in EXECUTORS:
        raise ValueError(f"executor must be one of {', '.join(EXECUTORS)}; got {executor!r}")
    if workers is not None and (isinstance(workers, bool) or workers < 1):
        raise ValueError(f"workers must be >= 1, got {workers}")


def map_tasks(
    fn: Callable[[Any], Any],
    tasks: Iterable[Any],
    executor: str = "process",
    workers: int | None = None,
    scheduler: str | None = None,
    timeout: Timeout = None,
) -> Iterator[Outcome]:
    """Run ``fn(task)`` for every task; yield an ``Outcome`` as each finishes.

    executor: ``serial`` (this process), ``process`` (``workers`` isolated worker
    processes, default all cores) or ``dask`` (``scheduler`` address, or an
    embedded local cluster of ``workers`` processes when it is None). On the
    process and Dask executors every task runs in an isolated worker process: a
    task that kills its process becomes a failed outcome naming the cause, and a
    fresh worker takes the next task. ``timeout`` (seconds, or a function of the
    task) stops a task that runs longer (``timed_out``), counted from when the
    task begins, or, if ``fn.reports_start`` is true, from when ``fn`` calls
    ``swarm.worker.report_start()`` (after its loading); the serial executor
    runs in this process and honours it by running the tasks in one isolated
    worker when it is given.
    """
    check_executor(executor, workers)
    indexed = list(enumerate(tasks))
    if not indexed:
        return
    if executor == "serial":
        if timeout is None:
            for i, task in indexed:
                yield _call(fn, i, task)
            return
        workers = 1
    n = workers or default_workers()
    fn = importable(fn)
    if executor == "dask":
        yield from _map_dask(fn, indexed, n, scheduler, timeout)
    else:
        yield from _map_process(fn, indexed, n, timeout)


def _window(n: int) -> int:
    """Tasks kept in flight: enough to keep ``n`` workers busy, few enough that
    memory does not grow with the number of tasks (results are yielded, not kept)."""
    return 2 * n + 2


def _map_process(fn: Callable[[Any], Any], indexed: list, n: int,
                 timeout: Timeout) -> Iterator[Outcome]:
    """A pool of ``n`` isolated workers; each one runs one task at a time."""
    import select

    from swarm.worker import Worker, WorkerDied, timeout_message

    todo = iter(indexed)
    pool: list[Worker] = []
    limits: dict[int, float | None] = {}
    try:
        running = 0
        exhausted = False
        while True:
            # give every idle worker a task (start workers lazily, at most n)
            while not exhausted and (running < len(pool) or len(pool) < n):
                nxt = next(todo, None)
                if nxt is None:
                    exhausted = True
                    break
                worker = next((w for w in pool if w.busy is None), None)
                if worker is None:
                    worker = Worker()
                    pool.append(worker)
                i, task = nxt
                limits[i] = _limit(timeout, task)
                worker.submit(i, _call, fn, i, task,
                              deferred_start=getattr(fn, "reports_start", False))
                running += 1
            if running == 0:
                return
            busy = [w for w in pool if w.busy is not None]
            first = min(w.deadline(limits[w.busy]) for w in busy)
            wait = None if first == math.inf else max(0.0, first - time.monotonic())
            ready, _, _ = select.select(busy, [], [], wait)
            for w in ready:
                i = w.busy
                try:
                    done, outcome = w.receive()
                except WorkerDied as exc:
                    done, outcome = True, Outcome(i, error=f"{exc} while running this task")
                    _replace(pool, w)
                if done:
                    running -= 1
                    limits.pop(i, None)
                    yield outcome
            now = time.monotonic()
            for w in [w for w in pool if w.overdue(limits.get(w.busy), now)]:
                i, limit = w.busy, limits.pop(w.busy)
                _replace(pool, w)
                running -= 1
                yield Outcome(i, error=timeout_message(limit), timed_out=True)
    finally:
        for w in pool:
            if w.busy is not None:
                w.kill()
            else:
                w.close()


def _replace(pool: list, dead: Any) -> None:
    """Drop a dead or killed worker; the loop starts a fresh one for the next task."""
    dead.kill()
    pool.remove(dead)


_thread_worker = threading.local()


def _call_isolated(fn: Callable[[Any], Any], index: int, task: Any,
                   limit: float | None) -> Outcome:
    """On a Dask worker: run the task in this thread's isolated child process, so a task
    that dies or hangs fails alone and the Dask worker lives on."""
    from swarm.worker import TaskTimeout, Worker, WorkerDied

    worker = getattr(_thread_worker, "worker", None)
    if worker is None or worker.proc.poll() is not None:
        worker = _thread_worker.worker = Worker()
    try:
        return worker.call(_call, fn, index, task, timeout=limit,
                           deferred_start=getattr(fn, "reports_start", False))
    except TaskTimeout as exc:
        _thread_worker.worker = None
        return Outcome(index, error=str(exc), timed_out=True)
    except WorkerDied as exc:
        worker.close()
        _thread_worker.worker = None
        return Outcome(index, error=f"{exc} while running this task")


def _map_dask(fn: Callable[[Any], Any], indexed: list, n: int,
              scheduler: str | None, timeout: Timeout) -> Iterator[Outcome]:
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

    def submit(i: int, task: Any) -> Any:
        return client.submit(_call_isolated, fn, i, task, _limit(timeout, task), pure=False,
                             key=f"swarm-task-{i}-{os.getpid()}-{id(indexed)}")

    try:
        # a bounded window of futures: the cluster holds at most that many results
        # a remote cluster may have more workers than this machine has cores
        slots = max(n, sum(client.nthreads().values()))
        window = as_completed([submit(i, task) for i, task in islice(todo, _window(slots))])
        for fut in window:
            for i, task in islice(todo, 1):
                window.add(submit(i, task))
            try:
                outcome = fut.result()
            except Exception as exc:  # noqa: BLE001 - e.g. KilledWorker: the task fails alone
                i = int(str(fut.key).split("-")[2])
                outcome = Outcome(i, error=f"the Dask worker running this task failed: "
                                  f"{type(exc).__name__}: {exc}")
            fut.release()
            yield outcome
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
