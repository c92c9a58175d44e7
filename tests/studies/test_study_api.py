"""swarm.study: studies by entry point, the user's choices (controllers, --set, --param),
refusal of a folder that holds runs, and the manifest's record of what was asked."""

import json
import os
import subprocess
import sys
from pathlib import Path
from types import SimpleNamespace

import pytest

import swarm
from studies import compare_controllers, group_size
from swarm import study

SERIAL = study.ExecOptions(executor="serial", progress=False)
FAKE = "fake_engine:run"
ROOT = Path(swarm.__file__).resolve().parents[1]


def _manifest(out):
    return json.loads((out / "manifest.json").read_text())


def test_parse_params_splits_controller_and_parameter():
    assert study.parse_params(["a.x=2", "a.y=-0.5", "b.z=1e3"]) == {
        "a": {"x": 2.0, "y": -0.5}, "b": {"z": 1000.0}}
    for bad in ("a=2", "a.x", ".x=1", "a.=1", "a.x=fast"):
        with pytest.raises(study.StudyError, match="--param"):
            study.parse_params([bad])


def test_the_projects_studies_are_found_by_name_with_did_you_mean():
    assert {"compare_controllers", "group_size", "navigation"} <= set(study.names())
    assert study.get("group_size") is group_size
    with pytest.raises(study.StudyError, match="did you mean 'group_size'"):
        study.get("group_sise")


def test_controllers_set_and_param_reach_the_runs_and_the_manifest(tmp_path):
    out = compare_controllers.main(
        tmp_path / "mine", smoke=True, runs=2, opts=SERIAL, run_fn=FAKE,
        controllers=("concentration", "random_walk"), overrides=["robots.count=3"],
        params={"concentration": {"steer_period_s": 2.0}})
    man = _manifest(out)
    assert man["groups"] == ["concentration", "random_walk"]
    assert man["config"]["scenario"]["robots"]["count"] == 3
    assert man["choices"] == {"controllers": ["concentration", "random_walk"],
                              "set": ["robots.count=3"],
                              "param": {"concentration": {"steer_period_s": 2.0}}}
    assert man["controllers"]["concentration"]["params"]["steer_period_s"] == 2.0
    # the runs were made with 3 robots (the run files hold the scenario's robot count)
    run = json.loads((out / "runs" / "concentration" / "00000.json").read_text())
    assert run["controller"] == "concentration"
    assert "robots 3" in (out / "summary.md").read_text()


@pytest.mark.parametrize("kwargs, message", [
    ({"controllers": ["random_walk", "concentraton"]}, "did you mean 'concentration'"),
    ({"controllers": ["random_walk", "random_walk"]}, "given twice"),
    ({"params": {"immune": {"alpha": 1.0}}}, "'immune' is not a controller of this study"),
    ({"params": {"random_walk": {"cruise_sped": 1.0}}}, "did you mean 'cruise_speed'"),
    ({"overrides": ["robots.cont=3"]}, "did you mean 'robots.count'"),
])
def test_bad_choices_fail_before_anything_runs(tmp_path, kwargs, message):
    kwargs.setdefault("controllers", ["random_walk"])
    with pytest.raises(ValueError, match=message):
        study.run_study("compare_controllers", tmp_path / "x", smoke=True, opts=SERIAL, **kwargs)
    assert not (tmp_path / "x").exists()


def test_a_choice_the_study_does_not_offer_is_refused(tmp_path, monkeypatch):
    def main(out, *, runs, seed, smoke, opts, controllers=None):
        raise AssertionError("must not run")

    monkeypatch.setattr(study, "get", lambda name: SimpleNamespace(main=main))
    assert study.choices_of(SimpleNamespace(main=main)) == ("controllers",)
    with pytest.raises(study.StudyError, match="does not take --param .*--controllers"):
        study.run_study("x", tmp_path, params={"random_walk": {"cruise_speed": 0.05}})
    with pytest.raises(study.StudyError, match="does not take --set"):
        study.run_study("x", tmp_path, overrides=["robots.count=3"])


def test_group_size_refuses_to_override_its_own_factor(tmp_path):
    with pytest.raises(study.StudyError, match="robots.count"):
        group_size.main(tmp_path, smoke=True, opts=SERIAL, run_fn=FAKE,
                        overrides=["robots.count=3"])
    with pytest.raises(study.StudyError, match="one controller"):
        group_size.main(tmp_path, smoke=True, opts=SERIAL, run_fn=FAKE,
                        controllers=("random_walk", "concentration"))


def test_a_folder_with_runs_is_refused_then_resumed_or_replaced(tmp_path):
    out = tmp_path / "s"
    compare_controllers.main(out, smoke=True, runs=2, opts=SERIAL, run_fn=FAKE,
                             controllers=("random_walk", "concentration"))
    before = (out / "results.csv").read_bytes()
    with pytest.raises(study.StudyExistsError, match="--resume .* --force"):
        compare_controllers.main(out, smoke=True, runs=2, opts=SERIAL, run_fn=FAKE)
    assert (out / "results.csv").read_bytes() == before          # nothing was touched
    assert _manifest(out)["groups"] == ["random_walk", "concentration"]
    resumed = study.ExecOptions(executor="serial", progress=False, resume=True)
    compare_controllers.main(out, smoke=True, runs=2, opts=resumed, run_fn=FAKE,
                             controllers=("random_walk", "concentration"))
    assert (out / "results.csv").read_bytes() == before
    forced = study.ExecOptions(executor="serial", progress=False, force=True)
    compare_controllers.main(out, smoke=True, runs=1, opts=forced, run_fn=FAKE,
                             controllers=("immune",))
    assert sorted(p.name for p in (out / "runs").iterdir()) == ["immune"]
    assert not (out / "snapshots_random_walk.png").exists()
    assert _manifest(out)["groups"] == ["immune"]
    with pytest.raises(study.StudyError, match="exclude each other"):
        study.prepare_folder(out, study.ExecOptions(resume=True, force=True))


def test_force_never_clears_a_folder_that_is_not_a_study(tmp_path):
    (tmp_path / "runs" / "g").mkdir(parents=True)
    (tmp_path / "runs" / "g" / "00000.json").write_text("{}")
    with pytest.raises(study.StudyError, match="not a study folder"):
        study.prepare_folder(tmp_path, study.ExecOptions(force=True))
    assert (tmp_path / "runs" / "g" / "00000.json").exists()


def test_cli_study_refuses_a_used_folder_in_one_line(tmp_path):
    out = tmp_path / "s"
    (out / "runs" / "g").mkdir(parents=True)
    (out / "runs" / "g" / "00000.json").write_text("{}")
    res = subprocess.run([sys.executable, "-m", "swarm.cli", "study", "compare_controllers",
                          "--smoke", "--out", str(out)], capture_output=True, text=True,
                         cwd=tmp_path, env={**os.environ, "PYTHONPATH": str(ROOT)})
    assert res.returncode == 2
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and "--resume" in lines[0] and "--force" in lines[0]


def test_a_users_own_study_package_is_found_through_the_entry_point(tmp_path):
    """A study registered under swarm.studies appears in `swarm study --help` and runs."""
    site = tmp_path / "site"
    pkg = site / "my_study_pkg"
    pkg.mkdir(parents=True)
    (pkg / "__init__.py").write_text(
        '"""A user\'s study."""\n'
        "from pathlib import Path\n\n"
        "def main(out, *, runs, seed, smoke, opts, controllers=None):\n"
        "    Path(out).mkdir(parents=True, exist_ok=True)\n"
        "    (Path(out) / 'ran.txt').write_text(','.join(controllers or ['none']))\n"
        "    return Path(out)\n")
    info = site / "my_study_pkg-0.1.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: my-study-pkg\nVersion: 0.1\n")
    (info / "entry_points.txt").write_text("[swarm.studies]\nmy_study = my_study_pkg\n")
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(site), str(ROOT)])}
    cli = [sys.executable, "-m", "swarm.cli", "study"]
    helped = subprocess.run(cli + ["--help"], capture_output=True, text=True, env=env,
                            check=True)
    assert "my_study" in helped.stdout and "compare_controllers" in helped.stdout
    ran = subprocess.run(cli + ["my_study", "--controllers", "random_walk", "--out",
                                str(tmp_path / "o")], capture_output=True, text=True, env=env)
    assert ran.returncode == 0, ran.stderr
    assert (tmp_path / "o" / "ran.txt").read_text() == "random_walk"
    refused = subprocess.run(cli + ["my_study", "--set", "robots.count=3", "--out",
                                    str(tmp_path / "p")], capture_output=True, text=True,
                             env=env)
    assert refused.returncode == 2 and "does not take --set" in refused.stderr


def test_run_study_runs_the_real_engine_with_the_users_choices(tmp_path):
    out = study.run_study("compare_controllers", tmp_path / "real", runs=1, smoke=True,
                          controllers=["random_walk", "concentration"],
                          overrides=["robots.count=3", "time.limit_s=60"],
                          params={"random_walk": {"cruise_speed": 0.05}}, opts=SERIAL)
    man = _manifest(out)
    assert man["config"]["scenario"]["robots"]["count"] == 3
    assert man["config"]["controller_params"] == {"random_walk": {"cruise_speed": 0.05}}
    assert man["code"]["source"] in ("git", "build", "files") and man["code"]["files_sha256"]
    # the trace kept for run 0 holds 3 robots
    import numpy as np

    with np.load(out / "traces" / "random_walk" / "00000.npz") as z:
        assert z["robot_xy"].shape[1] == 3
