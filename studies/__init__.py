"""Comparative studies (SPEC §5-7): one script per question, each a readable methods section.

``STUDIES`` maps a study name (``swarm study NAME``) to its module; every module
has ``main(out, runs=, seed=, smoke=, opts=)``, ``summarize(out)`` and ``plot(out)``.
"""

from __future__ import annotations

import importlib
from types import ModuleType

STUDIES = ("compare_controllers", "group_size", "navigation", "sensitivity")


def get(name: str) -> ModuleType:
    """The study module called ``name``; an unknown name fails with the valid ones."""
    if name not in STUDIES:
        import difflib

        close = difflib.get_close_matches(name, STUDIES, n=1)
        hint = f" (did you mean {close[0]!r}?)" if close else ""
        raise ValueError(f"unknown study {name!r}{hint}; studies: {', '.join(STUDIES)}")
    return importlib.import_module(f"studies.{name}")
