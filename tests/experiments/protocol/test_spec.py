"""The schema language: JSON Schema subset import, positions, defaults."""

from __future__ import annotations

import pytest

from experiments.protocol import ConfigError
from surfacedisplay.config.nodes import Shared, Where, compose
from surfacedisplay.config.spec import from_json_schema


def check(spec, text):
    node = compose(text, "t.yaml")
    return spec.check(Where("t.yaml", (), node, Shared()))


SCHEMA = {
    "type": "object",
    "properties": {
        "n": {"type": "integer", "minimum": 1, "maximum": 5},
        "mode": {"enum": [1, 2, "auto"]},
        "fixed": {"const": "yes"},
        "maybe": {"type": ["number", "null"]},
        "pair": {"type": "array", "items": {"type": "number"}, "minItems": 2, "maxItems": 2},
        "either": {"oneOf": [{"type": "boolean"}, {"type": "string", "enum": ["x"]}]},
    },
    "required": ["n"],
    "additionalProperties": False,
}


def test_valid_document_round_trips():
    value = check(from_json_schema(SCHEMA), "n: 3\nmode: 2\nfixed: yes\nmaybe: null\npair: [1, 2.5]\neither: x\n")
    assert value == {"n": 3, "mode": 2, "fixed": "yes", "maybe": None, "pair": [1.0, 2.5], "either": "x"}


@pytest.mark.parametrize(
    "text, expected",
    [
        ("n: 9\n", "t.yaml:1:4: n: 9 is above the maximum 5"),
        ("n: 1\nmode: 3\n", "t.yaml:2:7: mode: unknown value 3"),
        ("n: 1\nfixed: no\n", "t.yaml:2:8: fixed: unknown value 'no'"),
        ("n: 1\npair: [1]\n", "t.yaml:2:7: pair: needs at least 2 items"),
        ("mode: 1\n", "t.yaml:1:1: missing required key 'n'"),
        ("n: 1\nextra: 2\n", "t.yaml:2:1: extra: unknown key"),
        ("n: 1\nmaybe: many\n", "t.yaml:2:8: maybe: expected a number"),
    ],
)
def test_errors_carry_positions(text, expected):
    with pytest.raises(ConfigError) as info:
        check(from_json_schema(SCHEMA), text)
    assert str(info.value).startswith(expected), str(info.value)


def test_open_objects_check_extra_values():
    spec = from_json_schema({"type": "object", "properties": {}, "additionalProperties": {"type": "number"}})
    assert check(spec, "a: 1\nb: 2\n") == {"a": 1.0, "b": 2.0}
    with pytest.raises(ConfigError, match="b: expected a number"):
        check(spec, "a: 1\nb: x\n")


def test_path_format_resolves_inside_the_project(tmp_path):
    root = tmp_path / "project"
    (root / "maps").mkdir(parents=True)
    (root / "maps" / "h.png").write_bytes(b"x")
    spec = from_json_schema({"type": "object", "properties": {"image": {"type": "string", "format": "path"}}})
    shared = Shared(base_dir=root, root=root)
    node = compose("image: maps/h.png\n", "t.yaml")
    assert spec.check(Where("t.yaml", (), node, shared)) == {"image": str(root / "maps" / "h.png")}
    node = compose("image: ../outside.png\n", "t.yaml")
    with pytest.raises(ConfigError, match="t.yaml:1:8: image: path '../outside.png' leaves the project folder"):
        spec.check(Where("t.yaml", (), node, Shared(base_dir=root, root=root)))
