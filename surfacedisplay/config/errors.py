"""The one-line error of a bad file: ``file:line:col: field.path: message``."""

from __future__ import annotations

from surfacedisplay.errors import InputError


class ConfigError(InputError):
    """A file (protocol, scene, hardware, calibration, ...) that does not load or does not validate (exit code 2).

    Parameters
    ----------
    file
        The file's path as the user gave it.
    line, column
        1-based position of the offending node (0 when unknown).
    field
        Dotted path of the field (``design.blocks[1].source``); empty for the
        whole document.
    message
        What is wrong, on one line.
    """

    def __init__(self, file: str, line: int, column: int, field: str, message: str) -> None:
        self.file = file
        self.line = line
        self.column = column
        self.field = field
        self.message = " ".join(str(message).split())
        where = f"{file}:{line}:{column}" if line else file
        text = f"{where}: {field}: {self.message}" if field else f"{where}: {self.message}"
        super().__init__(text)
