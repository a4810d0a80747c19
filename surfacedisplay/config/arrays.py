"""NumPy array files (``.npy``, ``.npz``) read through the one reader, bounded in bytes and memory.

A file is read whole into memory by :func:`~surfacedisplay.config.reader.read_bytes`
(regular files only, at most its limit) and decoded with :func:`numpy.load`
from that buffer with ``allow_pickle=False``. Before an array is decoded its
header is checked: the bytes its shape and type need must be in the file
(``.npy``) or in the archive member (``.npz``, whose uncompressed sizes are
summed against the limit too), so a small file claiming a huge array, or a
zip bomb, is refused before anything is allocated.
"""

from __future__ import annotations

import io
import math
import zipfile
from pathlib import Path
from typing import IO

import numpy as np
from numpy.lib import format as npy_format

from surfacedisplay.config.errors import ConfigError
from surfacedisplay.config.reader import read_bytes


def _array_bytes(stream: IO[bytes]) -> int:
    """Bytes the array whose ``.npy`` header starts ``stream`` needs (after the header).

    Raises
    ------
    ValueError
        For a stream that is not ``.npy``, an object array, or an unknown version.
    """
    version = npy_format.read_magic(stream)
    if version == (1, 0):
        shape, _, dtype = npy_format.read_array_header_1_0(stream)
    elif version in ((2, 0), (3, 0)):
        shape, _, dtype = npy_format.read_array_header_2_0(stream)
    else:  # pragma: no cover - read_magic refuses other versions first
        raise ValueError(f"unsupported .npy version {version}")
    if dtype.hasobject:
        raise ValueError("object arrays are not allowed")
    return math.prod(shape) * dtype.itemsize


def read_npy(path: str | Path, max_bytes: int, *, shown: str | None = None) -> np.ndarray:
    """The array of a ``.npy`` file of at most ``max_bytes`` bytes.

    Raises
    ------
    ConfigError
        One line naming the file: unreadable (see :func:`read_bytes`), not
        ``.npy``, an object array, or an array larger than the file holds.
    """
    name = str(path) if shown is None else shown
    raw = read_bytes(path, max_bytes, shown=name)
    stream = io.BytesIO(raw)
    try:
        needed = _array_bytes(stream)
        if needed > len(raw) - stream.tell():
            raise ValueError(f"the header claims {needed} bytes of data; the file holds {len(raw) - stream.tell()}")
        stream.seek(0)
        return np.load(stream, allow_pickle=False)
    except (ValueError, OSError, EOFError) as error:
        raise ConfigError(name, 0, 0, "", f"not a .npy array file ({error})") from None


def read_npz(path: str | Path, max_bytes: int, *, shown: str | None = None) -> dict[str, np.ndarray]:
    """Every array of a ``.npz`` file of at most ``max_bytes`` bytes, compressed or not.

    Returns
    -------
    dict of str to numpy.ndarray
        Array name (without ``.npy``) to array.

    Raises
    ------
    ConfigError
        One line naming the file: unreadable (see :func:`read_bytes`), not a
        ``.npz`` archive, members that expand to more than ``max_bytes``, or a
        member whose header claims more data than it holds.
    """
    name = str(path) if shown is None else shown
    raw = read_bytes(path, max_bytes, shown=name)
    try:
        with zipfile.ZipFile(io.BytesIO(raw)) as archive:
            expanded = 0
            for info in archive.infolist():
                expanded += info.file_size
                if expanded > max_bytes:
                    raise ValueError(f"its arrays expand to more than {max_bytes} bytes")
                if not info.filename.endswith(".npy"):
                    continue
                with archive.open(info) as member:
                    needed = _array_bytes(member)
                    if needed > info.file_size:
                        raise ValueError(f"member {info.filename!r} claims {needed} bytes of data; it holds "
                                         f"{info.file_size}")
        with np.load(io.BytesIO(raw), allow_pickle=False) as data:
            return {key: data[key] for key in data.files}
    except (ValueError, OSError, EOFError, KeyError, zipfile.BadZipFile, zipfile.LargeZipFile) as error:
        raise ConfigError(name, 0, 0, "", f"not a .npz array archive ({error})") from None
