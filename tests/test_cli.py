"""The console script: --help, --version, one-line errors (:func:`surfacedisplay.errors.run_command`)."""

from __future__ import annotations

import argparse
import subprocess
import sys

import pytest

from surfacedisplay import __version__
from surfacedisplay.cli.main import main
from surfacedisplay.errors import InputError, run_command


def test_version(capsys):
    try:
        main(["--version"])
    except SystemExit as exit_:
        assert exit_.code == 0
    assert __version__ in capsys.readouterr().out


def test_help_lists_subcommands(capsys):
    try:
        main(["--help"])
    except SystemExit as exit_:
        assert exit_.code == 0
    out = capsys.readouterr().out
    assert "validate" in out


def test_console_script_error_is_one_line():
    proc = subprocess.run(
        [sys.executable, "-m", "surfacedisplay.cli.main", "validate", "color", "--channels", "-4"],
        capture_output=True,
        text=True,
    )
    assert proc.returncode != 0
    lines = [line for line in proc.stderr.splitlines() if line.strip()]
    assert len(lines) == 1, proc.stderr
    assert "Traceback" not in proc.stderr


def _parser_with(handler):
    """A parser like the console script's: ``--debug`` and one subcommand ``go`` whose handler is ``handler``."""
    parser = argparse.ArgumentParser(prog="tool")
    parser.add_argument("--debug", action="store_true")
    parser.add_subparsers(dest="command").add_parser("go").set_defaults(func=handler)
    return parser


def _raises(error):
    def handler(args):
        raise error

    return handler


def test_run_command_reports_each_failure_on_one_line(capsys):
    assert run_command(lambda: _parser_with(lambda args: None), ["go"]) == 0
    assert run_command(lambda: _parser_with(lambda args: 5), ["go"]) == 5
    assert run_command(lambda: _parser_with(lambda args: 0), []) == 2
    assert "usage: tool" in capsys.readouterr().err
    bad_input = _raises(InputError("scene.yaml:3:7: surface.pixels: must be\n  positive"))
    assert run_command(lambda: _parser_with(bad_input), ["go"], program="tool") == 2
    assert capsys.readouterr().err == "tool: error: scene.yaml:3:7: surface.pixels: must be positive\n"
    assert run_command(lambda: _parser_with(_raises(RuntimeError("boom"))), ["go"], program="tool") == 1
    assert capsys.readouterr().err == "tool: error: RuntimeError: boom (run with --debug for the traceback)\n"
    assert run_command(lambda: _parser_with(_raises(KeyboardInterrupt())), ["go"], program="tool") == 130
    assert capsys.readouterr().err == "tool: interrupted\n"


def test_run_command_with_debug_raises():
    with pytest.raises(InputError):
        run_command(lambda: _parser_with(_raises(InputError("bad"))), ["--debug", "go"])
