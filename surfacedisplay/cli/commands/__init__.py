"""Subcommands of the surface display core.

Every module in this package is one subcommand and defines
``register(subparsers)``. They are all imported
(:func:`surfacedisplay.registry.import_modules`), so adding a command is adding
a module; nothing else has to change.
"""

from __future__ import annotations

import argparse

from surfacedisplay.registry import import_modules


def register(subparsers: argparse._SubParsersAction) -> None:
    """Register every core subcommand.

    Parameters
    ----------
    subparsers
        The top-level parser's subparsers.
    """
    for module in import_modules(__name__):
        module.register(subparsers)
