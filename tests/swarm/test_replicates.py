"""The replicate runner: identical files across executors, resume after a kill, failures as data."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

import swarm
from swarm import replicates
from swarm.replicates import RunTask

FAKE_DIR = str(Path(__file__).resolve().parents[1] / "studies")
sys.path.insert(0, FAKE_DIR)

TINY = ["arena.width=0.5", "arena.height=0.5", "pucks.grid_rows=2", "pucks.grid_cols=2",
        "time.limit_s=40.0", "time.record_every_s=10.0"]
TABLES = (replicates.RESULTS_CSV, replicates.TIMESERIES_CSV, replicates.CLUSTERS_JSONL)


@pytest.fixture
def fake_path(monkeypatch):
    """Make the fake engine importable in worker processes too."""
    monkeypatch.setenv("PYTHONPATH", os.pathsep.join(
        [FAKE_DIR, str(Path(swarm.__file__).parents[1]), os.environ.get("PYTHONPATH", "")]))


def tiny_tasks(run_fn="swarm:run", controllers=("random_walk",), runs=3, keep=False):
    scen = swarm.apply_overrides(swarm.canonical_scenario(), TINY)
    seeds = replicates.group_seeds(11, len(controllers), runs)
    return [RunTask(group=f"{c}_g{g}", index=i, seed=seeds[g][i], scenario=scen, controller=c,
                    run_fn=run_fn, keep_trace=keep and i == 0)
            for g, c in enumerate(controllers) for i in range(runs)]


def run_and_assemble(out, tasks, **kw):
    replicates.run_replicates(out, tasks, progress=False, **kw)
    replicates.assemble(out, tasks)
    return {name: (out / name).read_bytes() for name in TABLES}


def test_group_seeds_are_distinct_and_stable_when_the_study_grows():
    a = replicates.group_seeds(5, 2, 3)
    b = replicates.group_seeds(5, 3, 6)
    flat = [s for g in b for s in g]
    assert len(set(flat)) == len(flat)
    assert all(b[g][:3] == a[g] for g in range(2))
    assert replicates.group_seeds(6, 2, 3) != a


def test_serial_process_and_dask_give_byte_identical_tables(tmp_path, fake_path):
    tasks = tiny_tasks(controllers=("random_walk", "random_walk"), runs=3, keep=True)
    serial = run_and_assemble(tmp_path / "s", tasks, executor="serial")
    process = run_and_assemble(tmp_path / "p", tasks, executor="process", workers=2)
    dask = run_and_assemble(tmp_path / "d", tasks, executor="dask", workers=2)
    assert serial == process == dask
    rows = serial[replicates.RESULTS_CSV].decode().strip().splitlines()
    assert len(rows) == 1 + len(tasks)
    # rows in (group, index) order whatever the completion order
    keys = [tuple(r.split(",")[:3:2]) for r in rows[1:]]
    assert keys == [(t.group, str(t.index)) for t in tasks]
    # the runs really differ (seeds matter), so identity is not trivial
    assert len({r.split(",", 4)[4] for r in rows[1:]}) > 1


def test_a_run_that_raises_is_recorded_and_the_others_complete(tmp_path, fake_path):
    tasks = tiny_tasks("fake_engine:run", controllers=("random_walk", "explode",
                                                      "slow_explode"), runs=2)
    rep = replicates.run_replicates(tmp_path, tasks, executor="process", workers=2,
                                    progress=False)
    replicates.assemble(tmp_path, tasks)
    assert rep.n_done == 6
    failed = {(g, i) for g, i, _ in rep.failures}
    odd = {(t.group, t.index) for t in tasks if t.controller == "slow_explode" and t.seed % 2}
    assert failed == {("explode_g1", 0), ("explode_g1", 1)} | odd
    lines = (tmp_path / "results.csv").read_text().splitlines()
    bad = [ln for ln in lines if ",error," in ln]
    assert len(bad) == len(failed) and all("RuntimeError" in ln for ln in bad)
    payload = json.loads((tmp_path / "runs" / "explode_g1" / "00000.json").read_text())
    assert payload["status"] == "error" and "Traceback" in payload["error"]


def test_resume_skips_finished_runs_and_redoes_broken_files(tmp_path, fake_path):
    tasks = tiny_tasks("fake_engine:run", controllers=("random_walk", "immune"), runs=3)
    straight = run_and_assemble(tmp_path / "a", tasks, executor="serial")
    out = tmp_path / "b"
    replicates.run_replicates(out, tasks[:2], executor="serial", progress=False)
    # a half-written file (a kill during a write without the atomic rename) is redone
    broken = replicates.run_path(out, tasks[2].group, tasks[2].index)
    broken.write_text('{"status": "ok", "res')
    rep = replicates.run_replicates(out, tasks, executor="serial", resume=True, progress=False)
    assert rep.n_skipped == 2 and rep.n_done == len(tasks) - 2
    replicates.assemble(out, tasks)
    assert {n: (out / n).read_bytes() for n in TABLES} == straight


def test_an_existing_study_is_not_overwritten_without_resume(tmp_path):
    tasks = tiny_tasks("fake_engine:run", runs=1)
    replicates.run_replicates(tmp_path, tasks, executor="serial", progress=False)
    with pytest.raises(FileExistsError, match="resume"):
        replicates.run_replicates(tmp_path, tasks, executor="serial", progress=False)


def test_resume_refuses_a_different_study_config(tmp_path):
    replicates.write_manifest(tmp_path, {"study": "x", "config": {"runs": 3}, "seeds": {}})
    with pytest.raises(ValueError, match="config"):
        replicates.write_manifest(tmp_path, {"study": "x", "config": {"runs": 4}, "seeds": {}},
                                  resume=True)


def test_bad_tasks_are_refused():
    t = tiny_tasks("fake_engine:run", runs=1)[0]
    with pytest.raises(ValueError, match="duplicate"):
        replicates._check_tasks([t, t])
    with pytest.raises(ValueError, match="group"):
        replicates._check_tasks([t._replace(group="a/b")])


KILL_DRIVER = """
import sys
sys.path.insert(0, {fake!r})
from studies import compare_controllers as cc, _common
cc.main({out!r}, smoke=True, opts=_common.ExecOptions(executor="serial", progress=False,
        resume={resume}), run_fn={fn!r})
"""


def _driver(out, resume, fn):
    return [sys.executable, "-c", KILL_DRIVER.format(fake=FAKE_DIR, out=str(out),
                                                     resume=resume, fn=fn)]


def test_a_study_killed_midway_and_resumed_equals_one_run_straight_through(tmp_path,
                                                                          fake_path):
    straight, killed = tmp_path / "straight", tmp_path / "killed"
    subprocess.run(_driver(straight, False, "fake_engine:run"), check=True, timeout=120)
    proc = subprocess.Popen(_driver(killed, False, "fake_engine:slow_run"))
    deadline = time.time() + 60
    while time.time() < deadline:
        done = list((killed / "runs").rglob("*.json")) if (killed / "runs").exists() else []
        if len(done) >= 3:
            break
        time.sleep(0.05)
    proc.send_signal(signal.SIGKILL)
    proc.wait(timeout=30)
    n_before = len(list((killed / "runs").rglob("*.json")))
    assert 3 <= n_before < 10, "the kill must land mid-study"
    assert not (killed / "results.csv").exists()
    subprocess.run(_driver(killed, True, "fake_engine:run"), check=True, timeout=120)
    for name in TABLES + ("manifest.json", "summary.md"):
        assert (killed / name).read_bytes() == (straight / name).read_bytes(), name
    log = (killed / "invocations.jsonl").read_text().splitlines()
    assert json.loads(log[-1])["runs_skipped"] == n_before
