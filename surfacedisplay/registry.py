"""One registry type for every named kind the project looks up by a string.

Tasks, adaptive procedures, psychometric functions, stimulus generators,
presenters, response devices, sensor readings and benchmarks are all named in
files or on the command line and found in a :class:`Registry`. A registry is a
module-level instance of the module that owns the kind, filled by decorators
when the modules that define the entries are imported (like colour-science's
dispatch tables); it holds no other global state.

Two optional sources are read once, lazily, on the first lookup (never at
import): ``package``, whose public modules are all imported (so that adding a
generator or a task is adding a module), and an ``entry_point_group`` of
:func:`importlib.metadata.entry_points`, whose entries are registered under
their entry-point names (so that a package above can plug into a package
below without an upward import).

An unknown name raises :class:`~surfacedisplay.errors.InputError` on one line,
with the closest known name and the list of known ones; the protocol loader
turns it into a ``file:line:col`` error.
"""

from __future__ import annotations

import importlib
import pkgutil
import re
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass, field
from importlib.metadata import entry_points
from types import BuiltinFunctionType, FunctionType, MappingProxyType, MethodType, ModuleType
from typing import Any, Generic, TypeVar, overload

from surfacedisplay.config.suggest import did_you_mean
from surfacedisplay.errors import InputError

T = TypeVar("T")
U = TypeVar("U")

#: What a registered name may look like.
NAME_PATTERN = re.compile(r"[A-Za-z][A-Za-z0-9_]*")


@dataclass(frozen=True)
class Entry(Generic[T]):
    """One registered object.

    Attributes
    ----------
    name
        The name files and the command line use.
    obj
        What is registered (a class, a function, a factory).
    description
        One line for ``--help`` and listings.
    meta
        Read-only metadata given at registration (for example a generator's
        JSON Schema under ``"schema"``).
    origin
        Where the entry came from (``module.qualname`` or the entry point).
    """

    name: str
    obj: T
    description: str = ""
    meta: Mapping[str, Any] = field(default_factory=lambda: MappingProxyType({}))
    origin: str = ""


def first_doc_line(obj: object) -> str:
    """The first line of the docstring of a function, method or class; ``""`` for anything else.

    Instances are skipped: their ``__doc__`` is their class's, which does not describe them.

    Examples
    --------
    >>> first_doc_line(first_doc_line)
    'The first line of the docstring of a function, method or class; ``""`` for anything else.'
    >>> first_doc_line(4)
    ''
    """
    if not isinstance(obj, (type, FunctionType, MethodType, BuiltinFunctionType)):
        return ""
    lines = (obj.__doc__ or "").strip().splitlines()
    return lines[0].strip() if lines else ""


def import_modules(package: str) -> list[ModuleType]:
    """Import every public module of ``package`` (names not starting with ``_``), in name order.

    Parameters
    ----------
    package
        Dotted name of the package.

    Returns
    -------
    list of module
        The imported modules (their decorators have run).
    """
    path = importlib.import_module(package).__path__
    return [importlib.import_module(f"{package}.{info.name}")
            for info in sorted(pkgutil.iter_modules(path), key=lambda m: m.name) if not info.name.startswith("_")]


def _origin(obj: object) -> str:
    module = getattr(obj, "__module__", None)
    qualname = getattr(obj, "__qualname__", None)
    if module and qualname:
        return f"{module}.{qualname}"
    return f"a {type(obj).__qualname__}"


class Registry(Generic[T]):
    """Named objects of one kind, with did-you-mean lookups and listings.

    Parameters
    ----------
    kind
        What the entries are, singular, for messages (``"stimulus generator"``).
    package
        Import every public module (name not starting with ``_``) of this
        package on the first lookup, so that their decorators register.
    entry_point_group
        Register every entry point of this group (its loaded object under its
        name) on the first lookup.

    Examples
    --------
    >>> shapes = Registry("shape")
    >>> @shapes.register("square", sides=4)
    ... def square(size_m):
    ...     '''A square of side size_m.'''
    ...     return size_m**2
    >>> shapes.names()
    ['square']
    >>> shapes.get("square")(2.0)
    4.0
    >>> shapes.entry("square").description, shapes.entry("square").meta["sides"]
    ('A square of side size_m.', 4)
    >>> shapes.get("sqare")
    Traceback (most recent call last):
    ...
    surfacedisplay.errors.InputError: unknown shape 'sqare' (did you mean 'square'?); known: square
    """

    def __init__(self, kind: str, *, package: str | None = None, entry_point_group: str | None = None) -> None:
        self.kind = kind
        self.package = package
        self.entry_point_group = entry_point_group
        self._entries: dict[str, Entry[T]] = {}
        self._loaded = package is None and entry_point_group is None

    @overload
    def register(self, name: str, obj: None = None, *, description: str | None = None, replace: bool = False,
                 **meta: Any) -> Callable[[U], U]: ...

    @overload
    def register(self, name: str, obj: T, *, description: str | None = None, replace: bool = False,
                 **meta: Any) -> T: ...

    def register(self, name: str, obj: Any = None, *, description: str | None = None, replace: bool = False,
                 **meta: Any) -> Any:
        """Register ``obj`` under ``name``; without ``obj``, a decorator that registers what it decorates.

        Parameters
        ----------
        name
            Letters, digits and underscores, starting with a letter.
        obj
            What to register; None to use the call as a decorator.
        description
            One line for listings (default: the first line of ``obj``'s
            docstring when it is a function or class).
        replace
            Replace an entry already registered under ``name`` (otherwise refused).
        **meta
            Metadata kept with the entry (:attr:`Entry.meta`).

        Returns
        -------
        object
            ``obj`` itself, or the decorator (which returns what it decorates).

        Raises
        ------
        InputError
            When the name is malformed, or taken by another object and ``replace`` is false.
        """
        if not isinstance(name, str) or not NAME_PATTERN.fullmatch(name):
            raise InputError(f"{self.kind} name {name!r} must start with a letter and hold only letters, digits "
                             f"and underscores")

        def add(target: Any) -> Any:
            self._add(name, target, description, replace, meta, _origin(target))
            return target

        return add if obj is None else add(obj)

    def _add(self, name: str, obj: Any, description: str | None, replace: bool, meta: Mapping[str, Any],
             origin: str) -> None:
        existing = self._entries.get(name)
        if existing is not None and existing.obj is not obj and not replace:
            raise InputError(f"{self.kind} {name!r} is already registered ({existing.origin}); "
                             f"pass replace=True to replace it")
        text = first_doc_line(obj) if description is None else description
        self._entries[name] = Entry(name, obj, text, MappingProxyType(dict(meta)), origin)

    def _load(self) -> None:
        """Import the package's modules and register the entry points, once."""
        if self._loaded:
            return
        self._loaded = True  # before importing: a module may look names up while it registers
        try:
            if self.package is not None:
                import_modules(self.package)
            if self.entry_point_group is not None:
                for point in sorted(entry_points(group=self.entry_point_group), key=lambda p: p.name):
                    self._add(point.name, point.load(), None, False, {}, f"entry point {point.value}")
        except BaseException:
            self._loaded = False
            raise

    def entry(self, name: object) -> Entry[T]:
        """The :class:`Entry` registered under ``name``.

        Raises
        ------
        InputError
            For an unknown name: one line with the closest known name and the known ones.
        """
        self._load()
        found = self._entries.get(name) if isinstance(name, str) else None
        if found is None:
            known = ", ".join(sorted(self._entries)) or "none"
            raise InputError(f"unknown {self.kind} {name!r}{did_you_mean(name, self._entries)}; known: {known}")
        return found

    def get(self, name: object) -> T:
        """The object registered under ``name`` (see :meth:`entry` for the error)."""
        return self.entry(name).obj

    def names(self) -> list[str]:
        """Every registered name, sorted."""
        self._load()
        return sorted(self._entries)

    def entries(self) -> list[Entry[T]]:
        """Every entry, sorted by name."""
        return [self._entries[name] for name in self.names()]

    def items(self) -> list[tuple[str, T]]:
        """``(name, object)`` pairs, sorted by name."""
        return [(entry.name, entry.obj) for entry in self.entries()]

    def __contains__(self, name: object) -> bool:
        self._load()
        return isinstance(name, str) and name in self._entries

    def __iter__(self) -> Iterator[str]:
        return iter(self.names())

    def __len__(self) -> int:
        self._load()
        return len(self._entries)

    @property
    def choices(self) -> tuple[str, ...]:
        """The names, for ``argparse``'s ``choices``."""
        return tuple(self.names())

    def enum(self) -> list[str]:
        """The names, for a JSON Schema ``enum``."""
        return self.names()

    def help_text(self, heading: str | None = None) -> str:
        """A listing for a ``--help`` epilog: a heading, then one ``name  description`` line per entry.

        Parameters
        ----------
        heading
            First line (default: ``"<kind>s:"``).

        Returns
        -------
        str
            The listing (use it with ``argparse.RawDescriptionHelpFormatter``).
        """
        entries = self.entries()
        width = max((len(entry.name) for entry in entries), default=0)
        lines = [heading if heading is not None else f"{self.kind}s:"]
        lines += [f"  {entry.name:<{width}}  {entry.description}".rstrip() for entry in entries]
        return "\n".join(lines)

    def __repr__(self) -> str:
        state = ", ".join(sorted(self._entries)) if self._loaded else "not loaded yet"
        return f"Registry({self.kind!r}: {state})"
