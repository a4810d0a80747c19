"""Safe YAML parsing into position-carrying nodes.

Only PyYAML's ``SafeLoader`` composer and constructor are used: no tag that
builds Python objects is accepted, so nothing in a protocol executes. The
document is kept as a tree of PyYAML nodes (each with its line and column)
for the validator; scalars are built one by one with the safe constructor.
Duplicate keys, aliases that would expand the document beyond
:data:`MAX_NODES` nodes, and documents over :data:`MAX_BYTES` are refused.
"""

from __future__ import annotations

from dataclasses import dataclass, field
import re
from typing import Any

import yaml

from surfacedisplay.config.errors import ConfigError

MAX_BYTES = 2_000_000
MAX_NODES = 200_000
MAX_DEPTH = 64


@dataclass
class Shared:
    """What every position of one document shares while it is checked.

    Attributes
    ----------
    budget
        Nodes still allowed (guards against alias bombs).
    positions
        Every visited field path and its node, for checks after the schema pass.
    base_dir, root
        The protocol's folder and its project folder (for path fields).
    """

    budget: int = MAX_NODES
    positions: dict[tuple[str | int, ...], yaml.Node] = field(default_factory=dict)
    base_dir: Any = None
    root: Any = None


@dataclass
class Where:
    """Where a node is: the file, the field path and the node (for its position)."""

    file: str
    path: tuple[str | int, ...] = ()
    node: yaml.Node | None = None
    shared: Shared = field(default_factory=Shared)

    @property
    def field_path(self) -> str:
        """``a.b[2].c`` for the path ``('a', 'b', 2, 'c')``."""
        text = ""
        for part in self.path:
            if isinstance(part, int):
                text += f"[{part}]"
            else:
                text += ("." if text else "") + str(part)
        return text

    def child(self, key: str | int, node: yaml.Node) -> "Where":
        """The position of a child node."""
        if len(self.path) >= MAX_DEPTH:
            raise self.error("nested too deeply")
        self.shared.budget -= 1
        if self.shared.budget < 0:
            raise self.error(f"more than {MAX_NODES} nodes (alias expansion?)")
        path = self.path + (key,)
        self.shared.positions[path] = node
        return Where(self.file, path, node, self.shared)

    def at(self, path: tuple[str | int, ...]) -> "Where":
        """The position of a field visited earlier (or the nearest visited parent)."""
        probe = tuple(path)
        while probe and probe not in self.shared.positions:
            probe = probe[:-1]
        node = self.shared.positions.get(probe, self.node if not probe else None)
        return Where(self.file, tuple(path), node, self.shared)

    def error(self, message: str) -> ConfigError:
        """A :class:`ConfigError` at this node."""
        line, column = (0, 0)
        if self.node is not None and self.node.start_mark is not None:
            line, column = self.node.start_mark.line + 1, self.node.start_mark.column + 1
        return ConfigError(self.file, line, column, self.field_path, message)


class ConfigLoader(yaml.SafeLoader):
    """PyYAML's safe loader with YAML 1.2 booleans: only ``true`` / ``false``.

    YAML 1.1 also reads ``yes``, ``no``, ``on`` and ``off`` as booleans, which
    would turn the booth source ``off`` into ``False``; here they stay strings.
    """


ConfigLoader.yaml_implicit_resolvers = {
    first: [(tag, regexp) for tag, regexp in resolvers if tag != "tag:yaml.org,2002:bool"]
    for first, resolvers in yaml.SafeLoader.yaml_implicit_resolvers.items()
}
ConfigLoader.add_implicit_resolver(
    "tag:yaml.org,2002:bool", re.compile(r"^(?:true|True|TRUE|false|False|FALSE)$"), list("tTfF"))

_SCALAR_TAGS = {
    "tag:yaml.org,2002:str",
    "tag:yaml.org,2002:int",
    "tag:yaml.org,2002:float",
    "tag:yaml.org,2002:bool",
    "tag:yaml.org,2002:null",
}


def compose(text: str, file: str) -> yaml.Node | None:
    """Parse YAML text to its node tree.

    Raises
    ------
    ConfigError
        On a YAML syntax error (with its position), a document too large, or
        more than one document.
    """
    if len(text.encode("utf-8", "surrogatepass")) > MAX_BYTES:
        raise ConfigError(file, 0, 0, "", f"file is larger than {MAX_BYTES} bytes")
    try:
        nodes = list(yaml.compose_all(text, Loader=ConfigLoader))
    except yaml.MarkedYAMLError as error:
        mark = error.problem_mark or error.context_mark
        line, column = (mark.line + 1, mark.column + 1) if mark is not None else (0, 0)
        problem = error.problem or error.context or "invalid YAML"
        raise ConfigError(file, line, column, "", f"YAML syntax error: {problem}") from None
    except yaml.YAMLError as error:
        raise ConfigError(file, 0, 0, "", f"YAML error: {error}") from None
    if len(nodes) > 1:
        mark = nodes[1].start_mark
        raise ConfigError(file, mark.line + 1, mark.column + 1, "", "only one YAML document is allowed")
    return nodes[0] if nodes else None


def scalar_value(where: Where) -> Any:
    """Build the Python value of a scalar node with the safe constructor.

    Raises
    ------
    ConfigError
        For a tag outside the safe scalar set, or a value it cannot build.
    """
    node = where.node
    assert isinstance(node, yaml.ScalarNode)
    if node.tag not in _SCALAR_TAGS:
        raise where.error(f"tag {node.tag!r} is not allowed")
    constructor = yaml.SafeLoader("")
    try:
        return constructor.construct_object(node, deep=True)
    except (yaml.YAMLError, ValueError, OverflowError) as error:
        raise where.error(f"bad value {node.value!r}: {error}") from None
    finally:
        constructor.dispose()


def mapping_items(where: Where) -> list[tuple[str, Where]]:
    """The ``(key, child position)`` pairs of a mapping node; keys must be unique strings.

    Raises
    ------
    ConfigError
        For merge keys, non-string or duplicate keys.
    """
    node = where.node
    assert isinstance(node, yaml.MappingNode)
    seen: dict[str, yaml.Node] = {}
    items = []
    for key_node, value_node in node.value:
        key_where = Where(where.file, where.path, key_node, where.shared)
        if key_node.tag == "tag:yaml.org,2002:merge":
            raise key_where.error("merge keys ('<<') are not allowed")
        if not isinstance(key_node, yaml.ScalarNode):
            raise key_where.error("keys must be plain strings")
        key = scalar_value(key_where)
        if not isinstance(key, (str, int)) or isinstance(key, bool):
            raise key_where.error(f"key {key_node.value!r} must be a string")
        key = str(key)
        if key in seen:
            line = seen[key].start_mark.line + 1
            raise Where(where.file, where.path + (key,), key_node, where.shared).error(
                f"duplicate key (first given on line {line})"
            )
        seen[key] = key_node
        items.append((key, where.child(key, value_node)))
    return items


def kind_of(node: yaml.Node | None) -> str:
    """``'mapping'``, ``'list'``, ``'null'`` or ``'scalar'``."""
    if isinstance(node, yaml.MappingNode):
        return "mapping"
    if isinstance(node, yaml.SequenceNode):
        return "list"
    if node is None or (isinstance(node, yaml.ScalarNode) and node.tag == "tag:yaml.org,2002:null"):
        return "null"
    return "scalar"
