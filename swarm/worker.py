"""An isolated worker process: runs tasks sent over a pipe, so that a task which
dies (``os._exit``, a segfault, the out-of-memory killer) or hangs costs only
itself. The parent sees the death or enforces a wall-clock limit, records the
task as failed, and starts a fresh worker.

The child is a plain ``subprocess`` (``python swarm/worker.py IN OUT``), not a
``multiprocessing`` child, so it can be started from anywhere, daemonic Dask
workers included. Messages are pickles prefixed by their length, on two pipes
of their own (the task's prints still reach the terminal).
"""

from __future__ import annotations

import math
import os
import pickle
import select
import signal
import struct
import subprocess
import sys
import time
from collections.abc import Callable
from typing import Any

_HEADER = struct.Struct("<Q")
_STARTED, _DONE, _FAILED = "started", "done", "failed"
#: s a fresh worker may take to import what a task needs before the task's clock starts.
STARTUP_LIMIT_S = 300.0


def _write_msg(fd: int, obj: Any) -> None:
    data = pickle.dumps(obj, protocol=pickle.HIGHEST_PROTOCOL)
    view = memoryview(_HEADER.pack(len(data)) + data)
    while view:
        view = view[os.write(fd, view):]


def _read_exact(fd: int, n: int) -> bytes:
    chunks, got = [], 0
    while got < n:
        chunk = os.read(fd, min(n - got, 1 << 20))
        if not chunk:
            raise EOFError("the pipe closed")
        chunks.append(chunk)
        got += len(chunk)
    return b"".join(chunks)


def _read_msg(fd: int) -> Any:
    (n,) = _HEADER.unpack(_read_exact(fd, _HEADER.size))
    return pickle.loads(_read_exact(fd, n))


def death_cause(returncode: int | None) -> str:
    """Why a worker process ended, in words."""
    if returncode is None:
        return "the worker process stopped answering"
    if returncode < 0:
        try:
            name = signal.Signals(-returncode).name
        except ValueError:
            name = f"signal {-returncode}"
        hint = " (the system's out-of-memory killer sends it)" if name == "SIGKILL" else ""
        return f"the worker process was killed by {name}{hint}"
    return f"the worker process exited with code {returncode} (os._exit or sys.exit in the task)"


class WorkerDied(RuntimeError):
    """The worker process ended while it ran a task."""


class TaskTimeout(RuntimeError):
    """A task ran past its wall-clock limit; its worker was killed."""


class Worker:
    """One child process that runs ``fn(*args)`` calls, one at a time."""

    def __init__(self) -> None:
        to_child_r, self._to_child = os.pipe()
        self._from_child, from_child_w = os.pipe()
        self.proc = subprocess.Popen(
            # by file, not ``-m``: the child must not import a different ``swarm`` before it
            # has the parent's sys.path
            [sys.executable, os.path.abspath(__file__), str(to_child_r), str(from_child_w)],
            pass_fds=(to_child_r, from_child_w), stdin=subprocess.DEVNULL)
        os.close(to_child_r)
        os.close(from_child_w)
        _write_msg(self._to_child, list(sys.path))   # the child imports what we can
        self.busy: Any = None          # what the caller is waiting for (its own tag)
        self.started = 0.0             # when the call began (sent; then: running)
        self.running = False           # the child has started the call (a limit applies)

    def fileno(self) -> int:
        return self._from_child

    def submit(self, tag: Any, fn: Callable[..., Any], *args: Any,
               deferred_start: bool = False) -> None:
        """Send a call; its messages come back through ``receive``. With
        ``deferred_start`` the call's clock starts when it calls ``report_start``
        (after its own imports and loading), else when the child begins it."""
        self.busy, self.started, self.running = tag, time.monotonic(), False
        try:
            _write_msg(self._to_child, (fn, args, deferred_start))
        except (BrokenPipeError, OSError):
            pass   # the child is gone: ``result`` reports it

    def receive(self) -> tuple[bool, Any]:
        """The next message of the pending call (call when ``fileno`` is readable):
        ``(False, None)`` when the child has started it (its clock starts then, after
        the child's imports), ``(True, value)`` when it is done. Raises ``WorkerDied``
        if the child ended instead."""
        try:
            kind, value = _read_msg(self._from_child)
        except (EOFError, OSError, pickle.UnpicklingError, ValueError):
            raise WorkerDied(death_cause(self._reap())) from None
        if kind == _STARTED:
            self.started, self.running = time.monotonic(), True
            return False, None
        if kind == _FAILED:
            self.busy, self.running = None, False
            raise WorkerDied(f"the worker process could not load the task ({value})")
        self.busy, self.running = None, False
        return True, value

    def overdue(self, limit: float | None, now: float) -> bool:
        """Whether the pending call has run past ``limit`` seconds (or never started
        within ``STARTUP_LIMIT_S``)."""
        if self.busy is None:
            return False
        if not self.running:
            return now - self.started >= max(STARTUP_LIMIT_S, limit or 0.0)
        return limit is not None and now - self.started >= limit

    def deadline(self, limit: float | None) -> float:
        """Monotonic time at which ``overdue`` becomes true."""
        if not self.running:
            return self.started + max(STARTUP_LIMIT_S, limit or 0.0)
        return math.inf if limit is None else self.started + limit

    def _reap(self) -> int | None:
        try:
            return self.proc.wait(timeout=5)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            return self.proc.wait()

    def kill(self) -> None:
        """End the child now (a hung task) and release its pipes."""
        if self.proc.poll() is None:
            self.proc.kill()
        self.proc.wait()
        self.close()

    def close(self) -> None:
        for fd in (self._to_child, self._from_child):
            try:
                os.close(fd)
            except OSError:
                pass
        self._to_child = self._from_child = -1
        if self.proc.poll() is None:
            try:
                self.proc.wait(timeout=10)   # EOF on its input ends the child
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()

    def call(self, fn: Callable[..., Any], *args: Any, timeout: float | None = None,
             deferred_start: bool = False) -> Any:
        """``fn(*args)`` in the child, waiting at most ``timeout`` seconds; raises
        ``WorkerDied`` or ``TaskTimeout`` (the worker is then unusable)."""
        self.submit(None, fn, *args, deferred_start=deferred_start)
        while True:
            wait = self.deadline(timeout) - time.monotonic()
            ready, _, _ = select.select([self._from_child], [], [],
                                        None if wait == math.inf else max(0.0, wait))
            if not ready:
                self.kill()
                raise TaskTimeout(timeout_message(timeout))
            done, value = self.receive()
            if done:
                return value


def timeout_message(limit: float | None) -> str:
    return f"the run exceeded its wall-clock limit of {limit:g} s and was stopped"


#: In a worker process: the pipe on which the running task's start is still to be
#: reported (empty once reported, and outside workers).
_start_pending: list[int] = []


def report_start() -> None:
    """Start the running task's wall-clock limit now: a task submitted with
    ``deferred_start`` calls it once its imports and loading are done. Does nothing
    outside a worker process or when already reported."""
    if _start_pending:
        _write_msg(_start_pending.pop(), (_STARTED, None))


def _child(fd_in: int, fd_out: int) -> None:
    sys.path[:] = _read_msg(fd_in)
    import importlib

    module = importlib.import_module("swarm.worker")   # the one tasks see (not __main__)
    while True:
        try:
            fn, args, deferred = _read_msg(fd_in)
        except EOFError:
            return
        except Exception as exc:  # noqa: BLE001 - e.g. the task's module cannot be imported
            _write_msg(fd_out, (_FAILED, f"{type(exc).__name__}: {exc}"))
            continue
        module._start_pending[:] = [fd_out]
        if not deferred:
            module.report_start()
        value = fn(*args)
        module.report_start()   # a task that never reported it
        _write_msg(fd_out, (_DONE, value))


if __name__ == "__main__":
    _child(int(sys.argv[1]), int(sys.argv[2]))
