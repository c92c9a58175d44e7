import os
import sys
from pathlib import Path

import pytest

HERE = str(Path(__file__).resolve().parent)
if HERE not in sys.path:
    sys.path.insert(0, HERE)


@pytest.fixture
def fake_path(monkeypatch):
    """Make the fake engine importable in worker processes too."""
    root = str(Path(__file__).resolve().parents[2])
    monkeypatch.setenv("PYTHONPATH", os.pathsep.join([HERE, root,
                                                     os.environ.get("PYTHONPATH", "")]))
