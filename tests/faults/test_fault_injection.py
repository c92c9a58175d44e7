"""Faulty plugins (raise, NaN, no command, bad memory, die, segfault, hang, write past
``out``, fail at import) are contained and named: through ``swarm run`` and through
studies on the serial, process and Dask executors."""

from __future__ import annotations

import json

import pytest

import swarm
from swarm import replicates
from swarm.cli import main
from swarm.replicates import RunTask

TINY = ["arena.width=0.5", "arena.height=0.5", "pucks.grid_rows=2", "pucks.grid_cols=2",
        "time.limit_s=20.0", "time.record_every_s=1.0"]
RUN = ["run", "--set", "time.limit_s=20", "--set", "time.record_every_s=1"]

# controller -> what its one-line error must say (robot 1, step 5 is the planned fault)
IN_PROCESS = {
    "raises": r"'raises', robot 1, step 5 \(t = 0\.5 s\) raised an exception: "
              r"ZeroDivisionError: planned fault",
    "nan": r"'nan', robot 1, step 5 \(t = 0\.5 s\) returned a non-finite command",
    "writes_nothing": r"'writes_nothing', robot 0, step 0 \(t = 0\.0 s\) wrote no command",
    "bad_memory": r"'bad_memory', robot 1: memory slot 0 is inf at the record of step 10",
}
ISOLATED = {
    "dies": r"'dies', seed 3: the worker process exited with code 7",
    "segfaults": r"'segfaults', seed 3: the worker process was killed by SIGSEGV",
    "hangs": r"'hangs', seed 3: the run exceeded its wall-clock limit of 10 s",
}


def _one_line_error(capsys) -> str:
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "Traceback" not in err, err
    return err


@pytest.mark.parametrize("name", sorted(IN_PROCESS))
def test_swarm_run_names_the_faulty_plugin_robot_and_step(plugins, capsys, name):
    import re

    assert main(RUN + ["--controller", name, "--seed", "3"]) == 2
    err = _one_line_error(capsys)
    assert re.search(IN_PROCESS[name], err), err


@pytest.mark.parametrize("name", sorted(ISOLATED))
def test_swarm_run_contains_a_plugin_that_kills_or_hangs_its_process(plugins, capsys, name):
    import re

    assert main(RUN + ["--controller", name, "--seed", "3", "--run-timeout", "10"]) == 2
    err = _one_line_error(capsys)
    assert re.search(ISOLATED[name], err), err


def test_a_plugin_that_fails_to_import_names_entry_point_and_distribution(plugins, capsys):
    assert main(RUN + ["--controller", "broken"]) == 2
    err = _one_line_error(capsys)
    assert "plugin 'broken' (entry point 'faulty_broken:CONTROLLER'" in err
    assert "from faulty-plugins 1.0" in err
    assert "ModuleNotFoundError" in err and "a_module_that_does_not_exist" in err


def test_check_controller_catches_a_write_past_the_command_row(plugins, capsys):
    assert main(["check-controller", "past_out"]) == 2
    err = _one_line_error(capsys)
    assert "past_out: decide indexes past an array at robot 0, step 5" in err
    assert main(["check-controller", "good"]) == 0


STUDY = ("good", "raises", "nan", "writes_nothing", "dies", "segfaults", "hangs")
EXPECTED = {   # controller -> (status, a phrase of its recorded error)
    "good": ("ok", None),
    "raises": ("error", "ZeroDivisionError: planned fault"),
    "nan": ("error", "robot 1, step 5"),
    "writes_nothing": ("error", "wrote no command"),
    "dies": ("error", "the worker process exited with code 7"),
    "segfaults": ("error", "killed by SIGSEGV"),
    "hangs": ("timeout", "wall-clock limit of 10 s"),
}


@pytest.mark.parametrize("executor", ["serial", "process", "dask"])
def test_a_study_records_every_faulty_run_and_finishes(plugins, tmp_path, executor):
    scen = swarm.apply_overrides(swarm.canonical_scenario(), TINY)
    tasks = [RunTask(group=name, index=0, seed=3, scenario=scen, controller=name)
             for name in STUDY]
    report = replicates.run_replicates(tmp_path, tasks, executor=executor, workers=2,
                                       run_timeout=10.0, progress=False)
    assert report.n_done == len(STUDY) and report.n_failed == len(STUDY) - 1, report
    for name, (status, phrase) in EXPECTED.items():
        payload = json.loads(replicates.run_path(tmp_path, name, 0).read_text())
        assert payload["status"] == status, (name, payload["error"], report)
        if phrase:
            assert phrase in payload["error"], (name, payload["error"])
    replicates.assemble(tmp_path, tasks)   # the tables are written with the failures in them
    rows = (tmp_path / replicates.RESULTS_CSV).read_text().splitlines()
    assert len(rows) == 1 + len(STUDY)
    # resume skips the failed runs; --retry-failed runs them again
    again = replicates.run_replicates(tmp_path, tasks, executor="serial", resume=True,
                                      progress=False)
    assert again.n_skipped == len(STUDY) and again.n_done == 0
    if executor == "serial":
        retry = replicates.run_replicates(tmp_path, tasks[:2], executor="serial", resume=True,
                                          retry_failed=True, progress=False)
        assert retry.n_done == 1 and retry.n_failed == 1
