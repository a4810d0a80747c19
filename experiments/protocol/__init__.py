"""Declarative YAML protocols: safe loading, validation with file positions, JSON Schema.

``Protocol.load(path)`` returns a validated :class:`Protocol` or raises a
one-line :class:`ConfigError` (``file:line:col: field.path: message``,
exit code 2). :func:`json_schema` describes the format for editors.
"""

from surfacedisplay.config.errors import ConfigError
from experiments.protocol.model import Block, Design, Factor, Metadata, ProcedureSpec, Protocol, ResponseSpec
from experiments.protocol.schema import json_schema

__all__ = ["Block", "Design", "Factor", "Metadata", "ProcedureSpec", "Protocol", "ConfigError",
           "ResponseSpec", "json_schema"]
