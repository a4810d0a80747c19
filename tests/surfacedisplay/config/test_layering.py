"""The builders and the classes that use them import one way only (no module circles)."""

from __future__ import annotations

import ast
import importlib.util
from pathlib import Path

import pytest


def imported_modules(module: str) -> set[str]:
    """Every module ``module`` imports anywhere in its source (top level, functions, TYPE_CHECKING)."""
    spec = importlib.util.find_spec(module)
    assert spec is not None and spec.origin is not None
    tree = ast.parse(Path(spec.origin).read_text(encoding="utf-8"))
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module:
            names.add(node.module)
            names.update(f"{node.module}.{alias.name}" for alias in node.names)
    return names


@pytest.mark.parametrize(
    ("module", "forbidden"),
    [
        ("surfacedisplay.render.scene_yaml", "surfacedisplay.render.scene"),
        ("surfacedisplay.render.effects", "surfacedisplay.render.scene"),
        ("surfacedisplay.render.settings", "surfacedisplay.render.scene"),
        ("experiments.protocol.loader", "experiments.protocol.protocol"),
        ("experiments.protocol.model", "experiments.protocol.protocol"),
        ("experiments.protocol.model", "experiments.protocol.loader"),
        ("surfacedisplay.config.reader", "surfacedisplay.render"),
        ("surfacedisplay.config.spec", "surfacedisplay.config.reader"),
        ("surfacedisplay.config.nodes", "surfacedisplay.config.spec"),
    ],
)
def test_no_import_back(module, forbidden):
    imports = imported_modules(module)
    assert not any(name == forbidden or name.startswith(forbidden + ".") for name in imports), sorted(imports)


def test_the_users_import_their_builders_at_the_top():
    assert "surfacedisplay.render.scene_yaml" in imported_modules("surfacedisplay.render.scene")
    assert "surfacedisplay.render.effects" in imported_modules("surfacedisplay.render.scene")
    assert "experiments.protocol.loader" in imported_modules("experiments.protocol.protocol") or (
        "experiments.protocol" in imported_modules("experiments.protocol.protocol"))


def test_the_config_layer_imports_only_the_bottom_layer():
    for module in ("reader", "nodes", "spec", "arrays", "limits", "errors", "paths", "suggest"):
        for name in imported_modules(f"surfacedisplay.config.{module}"):
            if name.startswith("surfacedisplay."):
                assert name.startswith(("surfacedisplay.config", "surfacedisplay.errors")), (module, name)
