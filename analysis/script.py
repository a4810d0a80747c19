"""Every analysis module is also a script: ``python -m analysis.<module> DATA -o OUT``.

An analysis module (:class:`AnalysisModule`) defines ``add_arguments(parser)``
and ``run(args) -> int``; :func:`run_script` builds the script's parser from
them and runs it with the command line's error handling, so the script and
``surfacedisplay analyze NAME`` take the same options and print the same errors
(one line, exit 2 for bad input).
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from typing import Protocol

from surfacedisplay.errors import run_command


class AnalysisModule(Protocol):
    """What an analysis module provides (a module satisfies it by its functions)."""

    __name__: str
    __doc__: str | None

    def add_arguments(self, parser: argparse.ArgumentParser) -> None:
        """Add the analysis' options."""

    def run(self, args: argparse.Namespace) -> int:
        """Run the analysis; the exit status."""


def script_name(module: AnalysisModule) -> str:
    """The dotted name ``python -m`` runs ``module`` by (``analysis.adaptation``, also when it is ``__main__``)."""
    spec = getattr(module, "__spec__", None)
    return spec.name if spec is not None else module.__name__


def summary(module: AnalysisModule) -> str:
    """The first line of the module's docstring."""
    return (module.__doc__ or script_name(module)).splitlines()[0]


def add_session_data_arguments(parser: argparse.ArgumentParser) -> None:
    """``DATA`` and ``-o FIG.png``: the options every analysis of session data starts with.

    ``DATA`` is what :func:`analysis.loader.load_trials` reads; ``-o`` is the
    figure path that :func:`analysis.figures.output_paths` checks.
    """
    parser.add_argument("data", metavar="DATA",
                        help="data folder (sessions.sqlite or psychds/), Psych-DS folder or *_data.csv")
    parser.add_argument("-o", "--output", required=True, metavar="FIG.png",
                        help="figure path (PNG; PDF and JSON beside it)")


def run_script(module: AnalysisModule, argv: Sequence[str] | None = None, *, prog: str | None = None) -> int:
    """Run one analysis as a script with the command line's error handling.

    Parameters
    ----------
    module
        The analysis module (``sys.modules[__name__]`` in its ``__main__`` block).
    argv
        Arguments (``sys.argv[1:]`` when None).
    prog
        Program name in usage and error lines (``python -m analysis.<module>`` when None).

    Returns
    -------
    int
        Exit status: 0, or the error's exit code (2 for bad input).
    """
    name = script_name(module)

    def build_parser() -> argparse.ArgumentParser:
        parser = argparse.ArgumentParser(prog=prog or f"python -m {name}", description=summary(module))
        module.add_arguments(parser)
        parser.add_argument("--debug", action="store_true", help="show tracebacks on errors")
        parser.set_defaults(func=module.run)
        return parser

    return run_command(build_parser, list(sys.argv[1:] if argv is None else argv), program=prog or name)
