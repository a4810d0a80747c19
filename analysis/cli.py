"""``surfacedisplay analyze adaptation|gloss|validation|accuracy DATA -o OUT``.

Registered through the ``surfacedisplay.commands`` entry point ``analysis``.
Each analysis module defines ``add_arguments(parser)`` and ``run(args) -> int``;
the same pair drives ``python -m analysis.<module>`` through :func:`run_script`,
so the script and the subcommand take the same options and print the same
errors (one line, exit 2 for bad input).
"""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Callable, Sequence

#: Subcommand name -> (module, one-line help).
ANALYSES = {
    "adaptation": ("analysis.adaptation", "white points, degree of adaptation and Fig. 18 from neutral-point sessions"),
    "gloss": ("analysis.gloss", "gloss PSEs against physical gloss, monotone fit, Thurstone scale"),
    "validation": ("analysis.validation", "Table 1 from 'validate color --json', Fig. 15 gloss reproduction"),
    "accuracy": ("analysis.accuracy_cost", "error against time and the Pareto front from 'bench accuracy --json'"),
}


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``analyze`` and its four analyses."""
    parser = subparsers.add_parser("analyze", help="turn session data and reports into figures and numbers",
                                   description="Analyses of session data and validation reports.")
    kinds = parser.add_subparsers(dest="analysis", metavar="ANALYSIS", required=True)
    for name, (module_name, help_text) in ANALYSES.items():
        module = importlib.import_module(module_name)
        sub = kinds.add_parser(name, help=help_text, description=(module.__doc__ or help_text).splitlines()[0])
        module.add_arguments(sub)
        sub.set_defaults(func=module.run)


def run_script(prog: str, description: str, add_arguments: Callable[[argparse.ArgumentParser], None],
               run: Callable[[argparse.Namespace], int], argv: Sequence[str] | None = None) -> int:
    """Run one analysis as a script with the CLI's error handling.

    Parameters
    ----------
    prog
        Program name for usage lines (``analysis.adaptation``).
    description
        One-line description.
    add_arguments, run
        The module's option builder and handler.
    argv
        Arguments (``sys.argv[1:]`` when None).

    Returns
    -------
    int
        Exit status: 0, or the error's exit code (2 for bad input).
    """
    from surfacedisplay.errors import SurfaceDisplayError

    parser = argparse.ArgumentParser(prog=f"python -m {prog}", description=description)
    add_arguments(parser)
    parser.add_argument("--debug", action="store_true", help="show tracebacks on errors")
    args = parser.parse_args(list(sys.argv[1:] if argv is None else argv))
    try:
        return int(run(args) or 0)
    except SurfaceDisplayError as error:
        if args.debug:
            raise
        print(f"{prog}: error: {' '.join(str(error).split())}", file=sys.stderr)
        return error.exit_code
