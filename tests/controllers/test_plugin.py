"""The example plugin (examples/swarm_plugin_example) found through its entry point."""

import json
import subprocess
import sys
from importlib.metadata import entry_points
from pathlib import Path

import pytest

import swarm
from controllers import registry
from controllers.api import check_controller

INSTALLED = any(ep.name == "bouncer" for ep in entry_points(group=registry.GROUP))
needs_plugin = pytest.mark.skipif(
    not INSTALLED,
    reason="example plugin not installed (pip install ./examples/swarm_plugin_example)")


@needs_plugin
def test_registry_lists_and_runs_the_plugin():
    assert "bouncer" in registry.names()
    ctrl = registry.get("bouncer")
    check_controller(ctrl)
    scen = swarm.apply_overrides(swarm.canonical_scenario(), ["time.limit_s=60"])
    assert swarm.run(scen, "bouncer", seed=1).n_steps == 600


@needs_plugin
def test_cli_lists_and_runs_the_plugin(tmp_path: Path):
    cli = [sys.executable, "-m", "swarm.cli"]
    listed = subprocess.run(cli + ["controllers"], capture_output=True, text=True, check=True)
    assert any(line.split()[0] == "bouncer" for line in listed.stdout.splitlines() if line)
    out = tmp_path / "run"
    subprocess.run(cli + ["run", "--controller", "bouncer", "--seed", "2", "--set",
                          "time.limit_s=30", "--out", str(out)], capture_output=True, text=True,
                   check=True)
    manifest = json.loads((out / "manifest.json").read_text())
    assert "bouncer" in json.dumps(manifest)
