"""Resume repairs what a killed study leaves behind: stray temporary files are removed
and a kept trace that is missing or broken is regenerated (identical to the first)."""

from __future__ import annotations

import swarm
from swarm import replicates
from swarm.replicates import RunTask

TINY = ["arena.width=0.5", "arena.height=0.5", "pucks.grid_rows=2", "pucks.grid_cols=2",
        "time.limit_s=20.0", "time.record_every_s=5.0"]


def _tasks() -> list[RunTask]:
    scen = swarm.apply_overrides(swarm.canonical_scenario(), TINY)
    return [RunTask(group="g", index=i, seed=10 + i, scenario=scen, controller="random_walk",
                    keep_trace=True) for i in range(3)]


def test_resume_removes_stray_temp_files_and_regenerates_missing_traces(tmp_path):
    tasks = _tasks()
    replicates.run_replicates(tmp_path, tasks, executor="serial", progress=False)
    first = replicates.trace_path(tmp_path, "g", 1).read_bytes()
    run0 = replicates.run_path(tmp_path, "g", 0).read_bytes()
    # what a kill leaves: temp files of a run file, a trace and a table; a lost trace;
    # a truncated trace
    strays = [tmp_path / "runs" / "g" / ".00002.json.tmp-999",
              tmp_path / "traces" / "g" / ".00002.npz.tmp-999.npz",
              tmp_path / ".results.csv.tmp-999"]
    for p in strays:
        p.write_text("partial")
    replicates.trace_path(tmp_path, "g", 1).unlink()
    broken = replicates.trace_path(tmp_path, "g", 2)
    broken.write_bytes(broken.read_bytes()[:40])
    report = replicates.run_replicates(tmp_path, tasks, executor="serial", resume=True,
                                       progress=False)
    assert not any(p.exists() for p in strays)
    assert report.n_skipped == 1 and report.n_done == 2   # runs 1 and 2 were redone
    assert replicates.trace_path(tmp_path, "g", 1).read_bytes() == first
    with __import__("numpy").load(broken) as z:
        assert set(replicates.TRACE_FIELDS) <= set(z.files)
    assert replicates.run_path(tmp_path, "g", 0).read_bytes() == run0   # untouched
