"""Install the faulty controllers as plugins of a fake distribution, for every process."""

from __future__ import annotations

import os
import sys
from pathlib import Path

import pytest

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
DIST = "faulty_plugins-1.0.dist-info"


@pytest.fixture(scope="session")
def plugin_site(tmp_path_factory) -> Path:
    """A folder holding the dist-info of ``faulty-plugins`` (its entry points name the
    controllers of ``faulty_plugins``, and one broken module)."""
    sys.path.insert(0, str(HERE))
    from faulty_plugins import PLUGINS

    site = tmp_path_factory.mktemp("site")
    (site / "faulty_broken.py").write_text('"""A plugin module that fails at import."""\n'
                                           "import a_module_that_does_not_exist\n")
    info = site / DIST
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: faulty-plugins\n"
                                   "Version: 1.0\n")
    lines = [f"{name} = faulty_plugins:{attr}" for name, attr in PLUGINS.items()]
    lines.append("broken = faulty_broken:CONTROLLER")
    (info / "entry_points.txt").write_text("[swarm.controllers]\n" + "\n".join(lines) + "\n")
    return site


@pytest.fixture
def plugins(plugin_site, monkeypatch):
    """The plugins visible here and in worker processes; the registry's cache cleared."""
    from swarm import registry

    monkeypatch.syspath_prepend(str(plugin_site))
    monkeypatch.setenv("PYTHONPATH", os.pathsep.join(
        [str(plugin_site), str(HERE), str(ROOT), os.environ.get("PYTHONPATH", "")]))
    monkeypatch.setattr(registry, "_loaded", {})
    _warm_caches()
    yield plugin_site


_warm = []


def _warm_caches() -> None:
    """Compile (and cache on disk) the step loop and the plugins once, here, so that the
    short wall-clock limits of the tests time the runs, not a first compilation."""
    if _warm:
        return
    import swarm
    from swarm import registry

    scen = swarm.apply_overrides(swarm.canonical_scenario(), ["time.limit_s=1"])
    swarm.run(scen, registry.get("good"), seed=0)
    for name in ("raises", "nan", "bad_memory", "past_out"):
        registry.get(name)
    _warm.append(True)
