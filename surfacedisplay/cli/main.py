"""Entry point of the ``surfacedisplay`` console script.

Subcommands are not listed here: every package registers its own through the
``surfacedisplay.commands`` entry-point group, whose entries are callables
``register(subparsers)``. Each subcommand sets ``func(args) -> int`` as its
handler with ``parser.set_defaults(func=...)``.

Errors print one line on stderr and exit non-zero; ``--debug`` shows the
traceback instead.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from importlib.metadata import entry_points

from surfacedisplay import __version__
from surfacedisplay.errors import SurfaceDisplayError

ENTRY_POINT_GROUP = "surfacedisplay.commands"


def build_parser() -> argparse.ArgumentParser:
    """Build the parser with every registered subcommand.

    Returns
    -------
    argparse.ArgumentParser
        The top-level parser.
    """
    parser = argparse.ArgumentParser(
        prog="surfacedisplay",
        description="SurfaceDisplay: render, calibrate, run and analyse "
        "experiments on a photometrically calibrated surface display.",
    )
    parser.add_argument("--version", action="version", version=f"surfacedisplay {__version__}")
    parser.add_argument("--debug", action="store_true", help="show tracebacks on errors")
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND")
    for entry in sorted(entry_points(group=ENTRY_POINT_GROUP), key=lambda e: e.name):
        register = entry.load()
        register(subparsers)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line.

    Parameters
    ----------
    argv
        Arguments without the program name; ``sys.argv[1:]`` when None.

    Returns
    -------
    int
        Exit status.
    """
    argv = list(sys.argv[1:] if argv is None else argv)
    debug = "--debug" in argv
    try:
        parser = build_parser()
        args = parser.parse_args(argv)
        if getattr(args, "func", None) is None:
            parser.print_help(sys.stderr)
            return 2
        return int(args.func(args) or 0)
    except SurfaceDisplayError as error:
        if debug:
            raise
        print(f"surfacedisplay: error: {_one_line(error)}", file=sys.stderr)
        return error.exit_code
    except KeyboardInterrupt:
        print("surfacedisplay: interrupted", file=sys.stderr)
        return 130
    except Exception as error:  # noqa: BLE001 - last line of defence for the CLI
        if debug:
            raise
        print(
            f"surfacedisplay: error: {type(error).__name__}: {_one_line(error)} "
            "(run with --debug for the traceback)",
            file=sys.stderr,
        )
        return 1


def _one_line(error: BaseException) -> str:
    text = str(error).strip() or type(error).__name__
    return " ".join(text.split())


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
