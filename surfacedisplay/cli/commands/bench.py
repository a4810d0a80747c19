"""``surfacedisplay bench NAME``: benchmarks (accuracy against cost), never tests.

The sub-benchmarks are the entries of :data:`surfacedisplay.bench.BENCHES`:
one parser each, with the entry's description as its help line, its options
from the entry's ``arguments`` and the entry's handler as ``func``.
"""

from __future__ import annotations

import argparse

from surfacedisplay.bench import BENCHES


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``bench`` and a sub-command for every benchmark in :data:`~surfacedisplay.bench.BENCHES`."""
    parser = subparsers.add_parser("bench", help="run a benchmark (accuracy and seconds per frame)")
    benches = parser.add_subparsers(dest="bench_name", metavar="BENCH", required=True)
    for entry in BENCHES.entries():
        bench = benches.add_parser(entry.name, help=entry.description)
        entry.meta["arguments"](bench)
        bench.set_defaults(func=entry.obj)
