"""A task function of a module run with ``python -m`` reaches the worker processes.

Study scripts are run as ``python -m studies.NAME``; their task functions then
live in ``__main__``, which a worker process cannot import. ``map_tasks`` must
send them by the module's importable name.
"""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from pathlib import Path

from swarm import parallel

ROOT = Path(__file__).resolve().parents[2]

SCRIPT = textwrap.dedent("""
    from swarm import parallel

    def square(x):
        return x * x

    if __name__ == "__main__":
        outs = list(parallel.map_tasks(square, [1, 2, 3], executor="process", workers=1))
        print([o.error for o in outs if not o.ok])
        print(sorted(o.value for o in outs if o.ok))
""")


def test_a_task_function_of_a_module_run_with_dash_m_runs_in_a_worker(tmp_path):
    (tmp_path / "mainpkg").mkdir()
    (tmp_path / "mainpkg" / "__init__.py").write_text("")
    (tmp_path / "mainpkg" / "tasks.py").write_text(SCRIPT)
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(tmp_path), str(ROOT)])}
    out = subprocess.run([sys.executable, "-m", "mainpkg.tasks"], cwd=tmp_path, env=env,
                         capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split("\n")[-3:-1] == ["[]", "[1, 4, 9]"]


def test_an_importable_function_is_sent_unchanged():
    assert parallel.importable(parallel.default_workers) is parallel.default_workers
