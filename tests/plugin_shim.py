"""Make the example plugin (examples/swarm_plugin_example) importable and discoverable.

A test that needs the plugin calls ``install(tmp_dir)``: the plugin's package is
put on ``sys.path`` beside a minimal ``.dist-info`` holding its entry points
(read from the plugin's own setup.cfg), which is all ``importlib.metadata``
needs to list it. Nothing is installed into the environment, so the suite runs
the same on a machine where the plugin was never pip-installed. Returns the
folder to prepend to ``PYTHONPATH`` for subprocesses.
"""

from __future__ import annotations

import configparser
import shutil
import sys
from pathlib import Path

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "swarm_plugin_example"


def install(where: Path) -> Path:
    cfg = configparser.ConfigParser()
    cfg.read(EXAMPLE / "setup.cfg", encoding="utf-8")
    name, version = cfg["metadata"]["name"], cfg["metadata"]["version"]
    site = Path(where)
    shutil.copytree(EXAMPLE / "swarm_plugin_example", site / "swarm_plugin_example",
                    dirs_exist_ok=True)
    info = site / f"{name.replace('-', '_')}-{version}.dist-info"
    info.mkdir(parents=True, exist_ok=True)
    (info / "METADATA").write_text(f"Metadata-Version: 2.1\nName: {name}\nVersion: {version}\n",
                                   encoding="utf-8")
    # setup.cfg's [options.entry_points]: group = multi-line "name = module:attr"
    groups = cfg["options.entry_points"]
    text = "".join(f"[{group}]\n{groups[group].strip()}\n\n" for group in groups)
    (info / "entry_points.txt").write_text(text, encoding="utf-8")
    if str(site) not in sys.path:
        sys.path.insert(0, str(site))
    return site
