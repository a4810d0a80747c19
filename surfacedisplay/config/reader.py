"""The one reader of files from outside: regular files only, bounded reads, one-line errors.

Every file the project reads from outside goes through here: protocols,
scenes and hardware files (:func:`load_yaml`), calibrations and reports
(:func:`load_json`), CSV tables (:func:`read_text`), captured light images
and channel bases (:func:`read_bytes`, and :mod:`surfacedisplay.config.arrays`
on top of it). Whatever is wrong -- a missing file, no permission, a folder,
a FIFO, a device such as ``/dev/zero``, a socket, a file over its size limit,
bytes that are not UTF-8, a YAML or JSON syntax error, nesting too deep, too
many nodes or an alias bomb, a duplicate or merge key, a tag, a second
document -- ends as one :class:`~surfacedisplay.config.errors.ConfigError`
line naming the file and, where there is one, the line and column.

How a file is read
    The path is opened with ``O_NONBLOCK`` (so a FIFO never blocks the open)
    and the open descriptor is checked with ``fstat``: anything but a regular
    file is refused before a byte is read. A file whose size is over the limit
    is refused from its size alone; otherwise at most ``limit + 1`` bytes are
    read, so a file that grows while it is read is refused too and a large
    file is never read whole.

JSON
    JSON is decoded with :func:`json.loads` (duplicate keys, ``NaN`` and
    ``Infinity`` refused; depth and value count checked on the result, and
    Python's own recursion guard stops a decoder that goes deeper) and the YAML
    composer (:class:`~surfacedisplay.config.nodes.JsonLoader`) is used only
    where positions are needed: to place an error the fast decoder found
    without a position, to place later cross-check errors
    (:meth:`Document.error`), and to validate against a spec when one is
    given. Measured on the largest calibration the default plan writes
    (0.3 MB, 448 measurements): ``json.loads`` 13 ms, the C YAML composer
    155 ms, the pure-Python composer the strict checks need 2.1 s -- so a
    calibration is decoded by ``json`` and stays as fast to load as before.
"""

from __future__ import annotations

import errno
import json
import os
import re
import stat
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from surfacedisplay.config.errors import ConfigError
from surfacedisplay.config.limits import REPORT_LIMITS, YAML_LIMITS, Limits
from surfacedisplay.config.nodes import (
    JsonLoader,
    Shared,
    Where,
    compose,
    kind_of,
    line_column,
    list_nodes,
    mapping_items,
)
from surfacedisplay.config.paths import project_root
from surfacedisplay.config.spec import Spec

_CHUNK_BYTES = 1 << 20
_FILE_TYPES = (
    (stat.S_ISDIR, "is a folder, not a file"),
    (stat.S_ISFIFO, "is a FIFO (named pipe), not a regular file"),
    (stat.S_ISCHR, "is a character device, not a regular file"),
    (stat.S_ISBLK, "is a block device, not a regular file"),
    (stat.S_ISSOCK, "is a socket, not a regular file"),
)


def _kind_problem(mode: int) -> str:
    for test, message in _FILE_TYPES:
        if test(mode):
            return message
    return "is not a regular file"


def read_bytes(path: str | Path, max_bytes: int, *, shown: str | None = None) -> bytes:
    """The bytes of a regular file of at most ``max_bytes`` bytes.

    Parameters
    ----------
    path
        The file.
    max_bytes
        Largest size accepted, bytes (a named constant of
        :mod:`surfacedisplay.config.limits`).
    shown
        Name used in errors (default: ``path`` as given).

    Returns
    -------
    bytes

    Raises
    ------
    ConfigError
        When the file is missing, unreadable, not a regular file, or larger
        than ``max_bytes`` (found from its size, or after reading at most
        ``max_bytes + 1`` bytes).
    """
    name = str(path) if shown is None else shown
    flags = os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_NOCTTY", 0) | getattr(os, "O_CLOEXEC", 0)
    flags |= getattr(os, "O_BINARY", 0)
    try:
        descriptor = os.open(os.fspath(path), flags)
    except OSError as error:
        raise _open_error(name, path, error) from None
    except ValueError:  # a NUL byte in the path
        raise ConfigError(name, 0, 0, "", "the path contains a NUL byte") from None
    try:
        info = os.fstat(descriptor)
        if not stat.S_ISREG(info.st_mode):
            raise ConfigError(name, 0, 0, "", _kind_problem(info.st_mode))
        if info.st_size > max_bytes:
            raise ConfigError(name, 0, 0, "", f"file is larger than {max_bytes} bytes ({info.st_size} bytes)")
        chunks = []
        remaining = max_bytes + 1
        while remaining > 0:
            chunk = os.read(descriptor, min(remaining, _CHUNK_BYTES))
            if not chunk:
                break
            chunks.append(chunk)
            remaining -= len(chunk)
    except OSError as error:
        raise ConfigError(name, 0, 0, "", f"cannot read: {error.strerror or error}") from None
    finally:
        os.close(descriptor)
    if remaining <= 0:
        raise ConfigError(name, 0, 0, "", f"file is larger than {max_bytes} bytes")
    return b"".join(chunks)


def _open_error(name: str, path: str | Path, error: OSError) -> ConfigError:
    if isinstance(error, FileNotFoundError):
        return ConfigError(name, 0, 0, "", "file not found")
    if isinstance(error, PermissionError):
        return ConfigError(name, 0, 0, "", "cannot read: permission denied")
    if error.errno == errno.ENXIO:  # opening a socket (or a FIFO's absent writer on some systems)
        try:
            return ConfigError(name, 0, 0, "", _kind_problem(os.stat(path).st_mode))
        except OSError:
            pass
    return ConfigError(name, 0, 0, "", f"cannot open: {error.strerror or error}")


def decode_text(raw: bytes, shown: str, encoding: str = "utf-8") -> str:
    """The text of ``raw``; an invalid byte is one error with its line, column and byte offset.

    Parameters
    ----------
    raw
        The bytes.
    shown
        Name used in errors.
    encoding
        ``utf-8`` (every text file but the ASCII tables) or ``ascii``.

    Raises
    ------
    ConfigError
        ``file:line:col: not UTF-8 text (byte N: ...)``.
    """
    try:
        return raw.decode(encoding)
    except UnicodeDecodeError as error:
        line = raw.count(b"\n", 0, error.start) + 1
        column = error.start - (raw.rfind(b"\n", 0, error.start) + 1) + 1
        label = "UTF-8" if encoding.replace("-", "").lower() == "utf8" else encoding.upper()
        raise ConfigError(shown, line, column, "",
                          f"not {label} text (byte {error.start}: {error.reason})") from None


def read_text(path: str | Path, max_bytes: int, *, shown: str | None = None, encoding: str = "utf-8") -> str:
    """The text of a regular file of at most ``max_bytes`` bytes (see :func:`read_bytes`).

    Raises
    ------
    ConfigError
        As :func:`read_bytes`, and for bytes that are not ``encoding`` text
        (with their position).
    """
    name = str(path) if shown is None else shown
    return decode_text(read_bytes(path, max_bytes, shown=name), name, encoding)


@dataclass
class Document:
    """A loaded and validated file, with the position of every field for later cross-checks.

    Attributes
    ----------
    file
        The name shown in errors.
    text
        The file's text.
    data
        The validated data (plain dicts, lists and values).
    top
        The root position (YAML; JSON when validated against a spec or once a
        position was asked for): ``top.at(path)`` is a field's position.
    limits
        The limits the file was read with.
    """

    file: str
    text: str
    data: Any
    top: Where | None = field(default=None, repr=False)
    limits: Limits = YAML_LIMITS

    def at(self, path: tuple[str | int, ...]) -> Where:
        """The position of the field at ``path`` (or of its nearest parent that has one).

        For JSON the positions are composed on the first call; JSON the YAML
        composer cannot read (tabs between tokens) has none, and the error
        then names the file and field only.
        """
        if self.top is None:
            try:
                self.top = _positions(self.text, self.file, self.limits)
            except ConfigError:
                self.top = Where(self.file, (), None, Shared.within(self.limits))
        return self.top.at(tuple(path))

    def error(self, path: tuple[str | int, ...], message: str) -> ConfigError:
        """A one-line :class:`ConfigError` at the field ``path``."""
        return self.at(path).error(message)


def parse_yaml(text: str, shown: str, spec: Spec, *, limits: Limits = YAML_LIMITS, empty: str = "the file is empty",
               base_dir: str | Path | None = None, root: str | Path | None = None) -> Document:
    """Validate YAML text against ``spec``.

    Parameters
    ----------
    text
        The document.
    shown
        Name used in errors.
    spec
        The schema of the document.
    limits
        Size, node and depth limits.
    empty
        Message for an empty document.
    base_dir, root
        Folder that relative paths resolve against, and the project folder
        they may not leave (for :class:`~surfacedisplay.config.spec.RelPath`).

    Raises
    ------
    ConfigError
        One line, ``file:line:col: field: message``.
    """
    node = compose(text, shown, limits)
    if node is None:
        raise ConfigError(shown, 1, 1, "", empty)
    base = Path(base_dir).resolve() if base_dir is not None else None
    shared = Shared.within(limits, base_dir=base, root=Path(root).resolve() if root is not None else base)
    top = Where(shown, (), node, shared)
    shared.positions[()] = node
    data = _checked(spec, top)
    return Document(shown, text, data, top, limits=limits)


def _checked(spec: Spec, top: Where) -> Any:
    try:
        return spec.check(top)
    except RecursionError:  # a guard only: composing stops at the depth limit first
        raise top.error("nested too deeply") from None


def load_yaml(path: str | Path, spec: Spec, *, limits: Limits = YAML_LIMITS, empty: str = "the file is empty",
              shown: str | None = None, paths_inside_project: bool = False) -> Document:
    """Read a YAML file and validate it against ``spec``.

    Parameters
    ----------
    path
        The file.
    spec
        The schema of the document.
    limits
        Size, node and depth limits of this kind of file.
    empty
        Message for an empty document.
    shown
        Name used in errors (default: ``path`` as given).
    paths_inside_project
        Resolve relative paths against the file's folder and keep them inside
        its project folder (:func:`~surfacedisplay.config.paths.project_root`);
        otherwise they resolve against the file's folder and may not leave it.

    Returns
    -------
    Document

    Raises
    ------
    ConfigError
        One line naming the file (and the line, column and field) of the
        first problem.
    """
    name = str(path) if shown is None else shown
    text = read_text(path, limits.max_bytes, shown=name)
    folder = Path(path).resolve().parent
    root = project_root(Path(path)) if paths_inside_project else None
    return parse_yaml(text, name, spec, limits=limits, empty=empty, base_dir=folder, root=root)


_JSON_TOKENS = re.compile(r'"[^"\\]*(?:\\.[^"\\]*)*"|[\[\]{}]')


def _size_of(data: Any) -> tuple[int, int]:
    """``(depth, nodes)`` of decoded JSON: the deepest nesting of lists and objects, and the values in all."""
    deepest = 0
    nodes = 1
    stack = [(data, 1)] if type(data) in (dict, list) else []
    while stack:
        value, depth = stack.pop()
        deepest = max(deepest, depth)
        items = value.values() if type(value) is dict else value
        nodes += len(items)
        inner = [item for item in items if type(item) is dict or type(item) is list]
        if inner:
            stack.extend([(item, depth + 1) for item in inner])
    return deepest, nodes


def _check_json_depth(text: str, shown: str, limits: Limits) -> None:
    """Refuse JSON nested deeper than ``limits.max_depth``, at the bracket that goes too deep."""
    depth = 0
    for token in _JSON_TOKENS.finditer(text):
        symbol = token.group()
        if symbol in "[{":
            depth += 1
            if depth > limits.max_depth:
                line, column = line_column(text, token.start())
                raise ConfigError(shown, line, column, "", f"nested too deeply (more than {limits.max_depth} levels)")
        elif symbol in "]}":
            depth -= 1


class _NotStrictJson(ValueError):
    """Something :func:`json.loads` accepts that a strict reader does not (the position is found afterwards)."""


def _unique_pairs(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    result = dict(pairs)
    if len(result) != len(pairs):
        seen: set[str] = set()
        for key, _ in pairs:
            if key in seen:
                raise _NotStrictJson(f"duplicate key {key!r}")
            seen.add(key)
    return result


def _no_constant(name: str) -> Any:
    raise _NotStrictJson(f"{name} is not a number JSON allows")


def _positions(text: str, shown: str, limits: Limits) -> Where:
    """The root position of JSON text composed with positions (duplicate keys refused with theirs)."""
    node = compose(text, shown, limits, JsonLoader)
    shared = Shared.within(limits)
    top = Where(shown, (), node, shared)
    shared.positions[()] = node
    _visit(top)
    return top


def _visit(where: Where) -> None:
    """Record every field's position (refusing duplicate keys); values are not built."""
    kind = kind_of(where.node)
    if kind == "mapping":
        for _, child in mapping_items(where):
            _visit(child)
    elif kind == "list":
        for index, node in enumerate(list_nodes(where)):
            _visit(where.child(index, node))


def _placed(text: str, shown: str, limits: Limits, problem: str) -> ConfigError:
    """The error :func:`json.loads` found without a position, placed by the strict composer where it can."""
    try:
        _positions(text, shown, limits)
    except ConfigError as error:
        if "duplicate key" in error.message or "not JSON" in error.message:
            return error
    return ConfigError(shown, 0, 0, "", f"not strict JSON: {problem}")


def parse_json(text: str, shown: str, spec: Spec | None = None, *, limits: Limits = REPORT_LIMITS,
               empty: str = "the file is empty") -> Document:
    """Decode JSON text strictly (and validate it against ``spec`` when given); see the module notes.

    Raises
    ------
    ConfigError
        One line naming the file, line and column: a syntax error, nesting
        too deep, a duplicate key, ``NaN`` / ``Infinity``, or a spec error.
    """
    if len(text.encode("utf-8", "surrogatepass")) > limits.max_bytes:
        raise ConfigError(shown, 0, 0, "", f"file is larger than {limits.max_bytes} bytes")
    if not text.strip():
        raise ConfigError(shown, 1, 1, "", empty)
    try:
        data = json.loads(text, object_pairs_hook=_unique_pairs, parse_constant=_no_constant)
    except json.JSONDecodeError as error:
        raise ConfigError(shown, error.lineno, error.colno, "", f"JSON syntax error: {error.msg}") from None
    except (_NotStrictJson, ValueError) as error:  # ValueError: an integer with more digits than Python converts
        raise _placed(text, shown, limits, str(error)) from None
    except RecursionError:  # deeper than Python's recursion limit: far over any max_depth
        _check_json_depth(text, shown, limits)
        raise ConfigError(shown, 0, 0, "", "nested too deeply") from None
    depth, nodes = _size_of(data)
    if depth > limits.max_depth:
        _check_json_depth(text, shown, limits)
        raise ConfigError(shown, 0, 0, "", f"nested too deeply (more than {limits.max_depth} levels)")
    if nodes > limits.max_nodes:
        raise ConfigError(shown, 0, 0, "", f"more than {limits.max_nodes} values")
    document = Document(shown, text, data, limits=limits)
    if spec is not None:
        document.data = _checked(spec, document.at(()))
    return document


def load_json(path: str | Path, spec: Spec | None = None, *, limits: Limits = REPORT_LIMITS,
              empty: str = "the file is empty", shown: str | None = None) -> Document:
    """Read a JSON file strictly (see :func:`parse_json`).

    Parameters
    ----------
    path
        The file.
    spec
        Schema to validate against (through the YAML composer, for positions);
        None to decode only (fast: :func:`json.loads`).
    limits
        Size, node and depth limits of this kind of file.
    empty
        Message for an empty file.
    shown
        Name used in errors (default: ``path`` as given).

    Returns
    -------
    Document
        Its :meth:`Document.error` places later cross-check errors at their field.

    Raises
    ------
    ConfigError
        One line naming the file (and line and column) of the first problem.
    """
    name = str(path) if shown is None else shown
    return parse_json(read_text(path, limits.max_bytes, shown=name), name, spec, limits=limits, empty=empty)
