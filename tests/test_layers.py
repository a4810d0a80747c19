"""The import contracts catch an upward import (the same check ``make test`` runs on the tree).

A copy of the packages with one deliberate upward import (the spectral core importing the
live display) must break the core-layers contract; the unchanged copy keeps every contract.
"""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("surfacedisplay", "experiments", "stimuli", "analysis", "surfacedisplay_demo")
LINT_IMPORTS = Path(sys.executable).with_name("lint-imports")


def _copy_tree(destination: Path) -> None:
    for package in PACKAGES:
        shutil.copytree(ROOT / package, destination / package,
                        ignore=shutil.ignore_patterns("__pycache__", "*.pyc", "*.npz", "*.ttf", "*.npy"))
    shutil.copy(ROOT / "pyproject.toml", destination / "pyproject.toml")


def _lint(tree: Path) -> subprocess.CompletedProcess:
    environment = {"PYTHONPATH": str(tree), "PATH": "/usr/bin:/bin"}
    return subprocess.run([str(LINT_IMPORTS), "--no-cache"], cwd=tree, env=environment, capture_output=True,
                          text=True, timeout=300)


@pytest.fixture(scope="module")
def tree(tmp_path_factory) -> Path:
    if not LINT_IMPORTS.exists():
        pytest.fail(f"lint-imports is not installed next to {sys.executable} (pip install -e '.[test]')")
    destination = tmp_path_factory.mktemp("layers")
    _copy_tree(destination)
    return destination


def test_the_tree_keeps_every_contract(tree):
    result = _lint(tree)
    assert result.returncode == 0, result.stdout[-3000:]
    assert "0 broken" in result.stdout


def test_an_upward_import_breaks_the_core_layers(tree):
    upward = tree / "surfacedisplay" / "spectral" / "upward.py"
    upward.write_text('"""A deliberate upward import."""\n\nfrom surfacedisplay.app import loop  # noqa: F401\n',
                      encoding="utf-8")
    try:
        result = _lint(tree)
    finally:
        upward.unlink()
    assert result.returncode != 0
    assert "surfacedisplay.spectral is not allowed to import surfacedisplay.app" in result.stdout
    assert "surfacedisplay.spectral.upward -> surfacedisplay.app.loop" in result.stdout
