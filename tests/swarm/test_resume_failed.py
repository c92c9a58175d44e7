"""Resuming a study retries a failed run only when asked (``retry_failed``).

A failed run is deterministic data (its file records the error), so a plain resume
must leave it alone; ``retry_failed=True`` runs it again, e.g. after a fix.
"""

import json
import os
from pathlib import Path

import pytest

import swarm
from swarm import replicates
from swarm.replicates import RunTask

FAKE_DIR = str(Path(__file__).resolve().parents[1] / "studies")
BROKEN_FLAG = "SWARM_TEST_BROKEN_FLAG"


def flaky_run(scenario, controller, seed=0, controller_params=None):  # noqa: ANN001
    """The fake engine, but it raises while the file named by $SWARM_TEST_BROKEN_FLAG exists
    (the "bug" is fixed by deleting it)."""
    import fake_engine

    if os.path.exists(os.environ[BROKEN_FLAG]):
        raise RuntimeError("the engine is broken")
    return fake_engine.run(scenario, controller, seed=seed, controller_params=controller_params)


@pytest.fixture
def fake_engine_importable(monkeypatch):
    monkeypatch.syspath_prepend(FAKE_DIR)


def tasks(run_fn):
    scen = swarm.apply_overrides(swarm.canonical_scenario(), [
        "arena.width=0.5", "arena.height=0.5", "pucks.grid_rows=2", "pucks.grid_cols=2",
        "time.limit_s=40.0", "time.record_every_s=10.0"])
    return [RunTask(group="g", index=i, seed=100 + i, scenario=scen, controller="random_walk",
                    run_fn=run_fn) for i in range(3)]


def _write(out, task, status):
    replicates.write_run(out, {"group": task.group, "index": task.index, "status": status})


def test_pending_tasks_are_the_missing_and_unreadable_runs_and_failed_only_if_asked(tmp_path):
    ts = [RunTask(group="g", index=i, seed=i, scenario=None, controller="c") for i in range(5)]
    _write(tmp_path, ts[0], "ok")
    _write(tmp_path, ts[1], "error")
    replicates.run_path(tmp_path, "g", 2).write_text('{"status": "ok", "res')   # cut short
    _write(tmp_path, ts[3], "ok")
    # ts[4]: no file
    assert replicates.pending_tasks(tmp_path, ts) == [ts[2], ts[4]]
    assert replicates.pending_tasks(tmp_path, ts, retry_failed=False) == [ts[2], ts[4]]
    assert replicates.pending_tasks(tmp_path, ts, retry_failed=True) == [ts[1], ts[2], ts[4]]


def test_resume_keeps_failed_runs_and_retry_failed_reruns_them(tmp_path, monkeypatch,
                                                               fake_engine_importable):
    flag = tmp_path / "broken"
    flag.write_text("")
    monkeypatch.setenv(BROKEN_FLAG, str(flag))
    ts = tasks(f"{__name__}:flaky_run")
    out = tmp_path / "study"
    rep = replicates.run_replicates(out, ts, executor="serial", progress=False)
    assert rep.n_done == 3 and rep.n_failed == 3
    files = [replicates.run_path(out, t.group, t.index) for t in ts]
    before = [f.read_bytes() for f in files]
    assert all(json.loads(b)["status"] == "error" for b in before)

    flag.unlink()   # the "fix"
    rep = replicates.run_replicates(out, ts, executor="serial", resume=True, progress=False)
    assert (rep.n_skipped, rep.n_done, rep.n_failed) == (3, 0, 0)
    assert [f.read_bytes() for f in files] == before      # not run again

    rep = replicates.run_replicates(out, ts, executor="serial", resume=True, retry_failed=True,
                                    progress=False)
    assert (rep.n_skipped, rep.n_done, rep.n_failed) == (0, 3, 0)
    assert all(json.loads(f.read_text())["status"] == "ok" for f in files)

    # and once they succeeded, a retry has nothing left to do
    rep = replicates.run_replicates(out, ts, executor="serial", resume=True, retry_failed=True,
                                    progress=False)
    assert (rep.n_skipped, rep.n_done) == (3, 0)
