"""The example plugin (examples/swarm_plugin_example) found through its entry point.

The plugin is made discoverable by ``tests/plugin_shim.py`` (its package and
entry points on ``sys.path``), so these tests need no pip install of it.
"""

import json
import os
import subprocess
import sys
from importlib.metadata import entry_points
from pathlib import Path

import pytest

import swarm
from swarm import registry
from swarm.controller import check_controller
from tests import plugin_shim


@pytest.fixture(scope="module")
def plugin_env(tmp_path_factory):
    """The plugin importable here and in subprocesses; yields the subprocess environment."""
    installed = any(ep.name == "bouncer" for ep in entry_points(group=registry.GROUP))
    site = None if installed else plugin_shim.install(tmp_path_factory.mktemp("site"))
    root = str(Path(swarm.__file__).resolve().parents[1])
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(p for p in (str(site) if site else "", root,
                                                    env.get("PYTHONPATH", "")) if p)
    yield env
    if site is not None:
        sys.path.remove(str(site))


def test_registry_lists_and_runs_the_plugin(plugin_env):
    assert "bouncer" in registry.names()
    ctrl = registry.get("bouncer")
    check_controller(ctrl)
    scen = swarm.apply_overrides(swarm.canonical_scenario(), ["time.limit_s=60"])
    assert swarm.run(scen, "bouncer", seed=1).n_steps == 600


def test_cli_lists_and_runs_the_plugin(tmp_path: Path, plugin_env):
    cli = [sys.executable, "-m", "swarm.cli"]
    listed = subprocess.run(cli + ["controllers"], capture_output=True, text=True, check=True,
                            env=plugin_env)
    assert any(line.split()[0] == "bouncer" for line in listed.stdout.splitlines() if line)
    out = tmp_path / "run"
    subprocess.run(cli + ["run", "--controller", "bouncer", "--seed", "2", "--set",
                          "time.limit_s=30", "--out", str(out)], capture_output=True, text=True,
                   check=True, env=plugin_env)
    manifest = json.loads((out / "manifest.json").read_text())
    assert "bouncer" in json.dumps(manifest)
