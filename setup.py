"""Build hook: stamp the commit of the source tree into the built package.

Everything else is declared in setup.cfg. A wheel built from a git checkout
(``pip install .``) carries ``swarm/build_info.json`` with the commit, so an
install that has no git checkout still records which code ran
(``swarm.provenance``).
"""

import importlib.util
import json
from pathlib import Path

from setuptools import setup
from setuptools.command.build_py import build_py

HERE = Path(__file__).resolve().parent


def _provenance():  # noqa: ANN202 - the module, loaded by path (importing swarm needs numba)
    spec = importlib.util.spec_from_file_location("_swarm_provenance",
                                                  HERE / "swarm" / "provenance.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


class BuildPyWithCommit(build_py):
    """build_py, then write the source tree's commit beside the built ``swarm`` package."""

    def run(self) -> None:
        super().run()
        prov = _provenance()
        info = prov.git_version(HERE, HERE / "swarm" / "__init__.py")
        if info is not None and not self.dry_run:
            target = Path(self.build_lib) / "swarm" / prov.BUILD_INFO
            target.write_text(json.dumps(info, sort_keys=True) + "\n", encoding="utf-8")


setup(cmdclass={"build_py": BuildPyWithCommit})
