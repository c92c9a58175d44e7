"""The argument parser of every ``swarm`` command: help that shows each default.

``Parser`` is an ``argparse.ArgumentParser`` whose help appends
``(default: ...)`` to every option with a meaningful default; subcommand
parsers inherit it. A default of None, False or an empty list is left out:
the option's own help says what its absence means.
"""

from __future__ import annotations

import argparse
from typing import Any


class DefaultsHelpFormatter(argparse.ArgumentDefaultsHelpFormatter):
    """``ArgumentDefaultsHelpFormatter`` without the uninformative defaults."""

    def _get_help_string(self, action: argparse.Action) -> str:
        default = action.default
        if default is None or default is False or default == [] or default == ():
            return action.help or ""
        return super()._get_help_string(action) or ""


class Parser(argparse.ArgumentParser):
    """An ``ArgumentParser`` that shows defaults in its help (and its subparsers' help)."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        kwargs.setdefault("formatter_class", DefaultsHelpFormatter)
        super().__init__(*args, **kwargs)
