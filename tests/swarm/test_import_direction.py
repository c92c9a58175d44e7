"""The engine does not depend on its controllers or studies; the old contract names alias.

``swarm`` owns the controller contract (``swarm.controller``) and the registry
(``swarm.registry``); ``controllers`` and ``studies`` import ``swarm``, never
the other way. Checked two ways: no ``import`` statement in ``swarm/`` names
them, and importing every ``swarm`` module leaves them out of ``sys.modules``.
"""

from __future__ import annotations

import ast
import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
FORBIDDEN = ("controllers", "studies")


def _imported_roots(path: Path) -> set[str]:
    roots = set()
    for node in ast.walk(ast.parse(path.read_text(), filename=str(path))):
        if isinstance(node, ast.Import):
            roots.update(a.name.split(".")[0] for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            roots.add(node.module.split(".")[0])
    return roots


def test_no_swarm_module_imports_controllers_or_studies():
    offenders = {str(p.relative_to(ROOT)): sorted(_imported_roots(p) & set(FORBIDDEN))
                 for p in sorted((ROOT / "swarm").rglob("*.py"))}
    assert {k: v for k, v in offenders.items() if v} == {}


def test_importing_every_swarm_module_loads_no_controller_or_study():
    modules = sorted(".".join(p.relative_to(ROOT).with_suffix("").parts)
                     for p in (ROOT / "swarm").rglob("*.py")
                     if p.name not in ("__main__.py",))
    modules = [m.removesuffix(".__init__") for m in modules]
    code = ("import importlib, json, sys\n"
            f"for m in {modules!r}: importlib.import_module(m)\n"
            "print(json.dumps(sorted(m for m in sys.modules "
            f"if m.split('.')[0] in {FORBIDDEN!r})))")
    out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True,
                         text=True, check=True)
    assert json.loads(out.stdout.strip().splitlines()[-1]) == []


def test_old_contract_names_give_the_engine_objects():
    import controllers.api as old_api
    import controllers.registry as old_registry
    from controllers.api import DECIDE_SIG, OBS_SIZE, Controller, check_controller
    from controllers.registry import PluginError
    from swarm import controller, registry

    assert (Controller, check_controller, DECIDE_SIG, OBS_SIZE) == (
        controller.Controller, controller.check_controller, controller.DECIDE_SIG,
        controller.OBS_SIZE)
    assert Controller is controller.Controller and PluginError is registry.PluginError
    assert old_api.MODE_HEADING == controller.MODE_HEADING
    # a controller found through the old registry name is the engine's object
    assert old_registry.get("random_walk") is registry.get("random_walk")
    assert "Controller" in dir(old_api)
