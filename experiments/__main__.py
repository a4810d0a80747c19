"""``python -m experiments COMMAND ...``: the engine's subcommands without the rest of the CLI.

Same commands, options, one-line errors and exit codes as ``surfacedisplay``;
it loads only the experiment engine (quicker start for scripted sessions).
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from experiments.cli import register
from surfacedisplay.errors import SurfaceDisplayError


def main(argv: Sequence[str] | None = None) -> int:
    """Parse and run one engine subcommand."""
    argv = list(sys.argv[1:] if argv is None else argv)
    parser = argparse.ArgumentParser(prog="python -m experiments", description="SurfaceDisplay experiment engine")
    parser.add_argument("--debug", action="store_true", help="show tracebacks on errors")
    register(parser.add_subparsers(dest="command", metavar="COMMAND"))
    args = parser.parse_args(argv)
    if getattr(args, "func", None) is None:
        parser.print_help(sys.stderr)
        return 2
    try:
        return int(args.func(args) or 0)
    except SurfaceDisplayError as error:
        if args.debug:
            raise
        print(f"surfacedisplay: error: {' '.join(str(error).split())}", file=sys.stderr)
        return error.exit_code
    except KeyboardInterrupt:
        print("surfacedisplay: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
