"""Paths inside a protocol: relative to it, and never outside its project folder.

The project folder of a protocol is the nearest folder above it (itself
included) that holds a ``pyproject.toml``, a ``.git`` or a
``surfacedisplay-project`` marker file; without one it is the protocol's own
folder. Symlinks are resolved before the check, so a link cannot escape either.
"""

from __future__ import annotations

from pathlib import Path

MARKERS = ("surfacedisplay-project", "pyproject.toml", ".git")


def project_root(protocol_path: Path) -> Path:
    """The project folder of a protocol file."""
    folder = protocol_path.resolve().parent
    for candidate in (folder, *folder.parents):
        if any((candidate / marker).exists() for marker in MARKERS):
            return candidate
    return folder


def resolve_inside(text: str, base_dir: Path, root: Path, *, must_exist: bool = True) -> Path:
    """Resolve ``text`` against ``base_dir`` and check that it stays under ``root``.

    Raises
    ------
    ValueError
        For an empty or absolute path, a path that leaves ``root``, or a
        missing file (or a folder) when ``must_exist``.
    """
    if not text.strip():
        raise ValueError("empty path")
    if "\x00" in text:
        raise ValueError("path contains a NUL byte")
    candidate = Path(text)
    if candidate.is_absolute() or text.startswith("~"):
        raise ValueError(f"path {text!r} must be relative to the protocol, not absolute")
    resolved = (Path(base_dir) / candidate).resolve()
    root = Path(root).resolve()
    if resolved != root and root not in resolved.parents:
        raise ValueError(f"path {text!r} leaves the project folder {root}")
    if must_exist and not resolved.exists():
        raise ValueError(f"file {text!r} not found (looked for {resolved})")
    if must_exist and not resolved.is_file():
        raise ValueError(f"path {text!r} is a folder, not a file")
    return resolved
