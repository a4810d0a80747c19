"""How a benchmark prints its result: JSON, Markdown or a plain table (``--json`` / ``--markdown``)."""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Callable
from typing import Any


def print_result(
    result: dict[str, Any],
    args: argparse.Namespace,
    format_markdown: Callable[[dict[str, Any]], str],
    format_table: Callable[[dict[str, Any]], str],
) -> int:
    """Print ``result`` as ``--json`` (indented JSON), ``--markdown`` or the plain table; return 0.

    Parameters
    ----------
    result
        The benchmark's measurements.
    args
        Parsed options with ``json`` and ``markdown`` flags.
    format_markdown, format_table
        The benchmark's two text forms.

    Returns
    -------
    int
        0, the handler's exit status.
    """
    if args.json:
        json.dump(result, sys.stdout, indent=2)
        sys.stdout.write("\n")
    else:
        print(format_markdown(result) if args.markdown else format_table(result))
    return 0


def gl_renderer_line(result: dict[str, Any]) -> str:
    """The first line of a GPU benchmark's plain table: the ``GL_RENDERER`` it ran on."""
    return f"GL_RENDERER: {result['gl']['GL_RENDERER']}"
