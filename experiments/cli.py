"""Subcommands of the experiment engine (``run``, ``protocol``, ``export``).

Registered through the ``surfacedisplay.commands`` entry point ``experiments``.
Every module in :mod:`experiments.commands` is one subcommand with a
``register(subparsers)`` function.
"""

from __future__ import annotations

import argparse

from surfacedisplay.registry import import_modules


def register(subparsers: argparse._SubParsersAction) -> None:
    """Register the experiment engine's subcommands."""
    for module in import_modules("experiments.commands"):
        module.register(subparsers)
