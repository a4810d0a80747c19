"""``surfacedisplay analyze NAME DATA -o OUT``: the analyses of :data:`ANALYSES`.

Registered through the ``surfacedisplay.commands`` entry point ``analysis``.
Every analysis is a module (:class:`analysis.script.AnalysisModule`: its
``add_arguments(parser)`` and ``run(args) -> int``), registered in
:data:`ANALYSES` under its subcommand name; the same pair drives
``python -m analysis.<module>`` through :func:`analysis.script.run_script`, so
the script and the subcommand take the same options and print the same errors
(one line, exit 2 for bad input).
"""

from __future__ import annotations

import argparse

from analysis import accuracy_cost, adaptation, gloss, validation
from analysis.script import AnalysisModule, summary
from surfacedisplay.registry import Registry

#: The analysis modules by subcommand name; the description is the subcommand's help line.
ANALYSES: Registry[AnalysisModule] = Registry("analysis")
ANALYSES.register("adaptation", adaptation,
                  description="white points, degree of adaptation and Fig. 18 from neutral-point sessions")
ANALYSES.register("gloss", gloss, description="gloss PSEs against physical gloss, monotone fit, Thurstone scale")
ANALYSES.register("validation", validation,
                  description="Table 1 from 'validate color --json', Fig. 15 gloss reproduction")
ANALYSES.register("accuracy", accuracy_cost,
                  description="error against time and the Pareto front from 'bench accuracy --json'")


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``analyze`` and a subcommand for every analysis in :data:`ANALYSES`."""
    parser = subparsers.add_parser("analyze", help="turn session data and reports into figures and numbers",
                                   description="Analyses of session data and validation reports.")
    kinds = parser.add_subparsers(dest="analysis", metavar="ANALYSIS", required=True)
    for entry in ANALYSES.entries():
        sub = kinds.add_parser(entry.name, help=entry.description, description=summary(entry.obj))
        entry.obj.add_arguments(sub)
        sub.set_defaults(func=entry.obj.run)
