"""``surfacedisplay export DIR``: write the Psych-DS dataset of a data folder."""

from __future__ import annotations

import argparse
import json


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``export`` subcommand."""
    parser = subparsers.add_parser("export", help="export session data to Psych-DS",
                                   description="Write DIR/psychds/ (dataset_description.json and one CSV a session).")
    parser.add_argument("data", help="data folder holding sessions.sqlite")
    parser.add_argument("--json", action="store_true", help="print the result as JSON")
    parser.set_defaults(func=handle)


def handle(args: argparse.Namespace) -> int:
    """Export and say where."""
    from experiments.storage.psychds import export  # noqa: PLC0415 - loaded when the command runs

    out = export(args.data)
    files = sorted(str(p) for p in (out / "data").glob("*_data.csv"))
    if args.json:
        print(json.dumps({"psychds": str(out), "files": files}, indent=2))
    else:
        print(f"Psych-DS dataset in {out} ({len(files)} session file{'s' if len(files) != 1 else ''})")
    return 0
