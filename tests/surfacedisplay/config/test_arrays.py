"""Array files through the reader: headers checked before anything is allocated, no pickles, no zip bombs."""

from __future__ import annotations

import io
import zipfile

import numpy as np
import pytest
from numpy.lib import format as npy_format

from surfacedisplay.config.arrays import read_npy, read_npz
from surfacedisplay.config.errors import ConfigError
from surfacedisplay.lighting import load_luminance_image


def test_round_trip(tmp_path):
    image = np.arange(12.0).reshape(3, 4)
    np.save(tmp_path / "a.npy", image)
    np.testing.assert_array_equal(read_npy(tmp_path / "a.npy", 10_000), image)
    np.savez_compressed(tmp_path / "b.npz", luminance=image, other=np.ones(2))
    arrays = read_npz(tmp_path / "b.npz", 10_000)
    assert set(arrays) == {"luminance", "other"}
    np.testing.assert_array_equal(arrays["luminance"], image)


def header_only(shape: tuple[int, ...]) -> bytes:
    stream = io.BytesIO()
    npy_format.write_array_header_1_0(stream, {"descr": "<f8", "fortran_order": False, "shape": shape})
    return stream.getvalue()  # the magic, the length and the header


def test_a_header_claiming_a_huge_array_is_refused_before_allocating(tmp_path):
    path = tmp_path / "lie.npy"
    path.write_bytes(header_only((100_000, 100_000)) + b"\x00" * 64)
    with pytest.raises(ConfigError, match=r"lie.npy: not a .npy array file \(the header claims 80000000000 bytes"):
        read_npy(path, 10_000)


def test_an_npz_member_claiming_more_than_it_holds_is_refused(tmp_path):
    path = tmp_path / "lie.npz"
    with zipfile.ZipFile(path, "w") as archive:
        archive.writestr("luminance.npy", header_only((50_000, 50_000)) + b"\x00" * 64)
    with pytest.raises(ConfigError, match="claims 20000000000 bytes"):
        read_npz(path, 10_000)


def test_a_zip_bomb_is_refused_from_its_uncompressed_size(tmp_path):
    path = tmp_path / "bomb.npz"
    np.savez_compressed(path, luminance=np.zeros((2000, 2000)))  # 32 MB of zeros, a few kB compressed
    assert path.stat().st_size < 100_000
    with pytest.raises(ConfigError, match="expand to more than 1000000 bytes"):
        read_npz(path, 1_000_000)


def test_object_arrays_and_foreign_files_are_refused(tmp_path):
    np.save(tmp_path / "objects.npy", np.array([{"a": 1}], dtype=object), allow_pickle=True)
    with pytest.raises(ConfigError, match="object arrays are not allowed"):
        read_npy(tmp_path / "objects.npy", 10_000)
    (tmp_path / "text.npz").write_text("not a zip")
    with pytest.raises(ConfigError, match="text.npz: not a .npz array archive"):
        read_npz(tmp_path / "text.npz", 10_000)
    (tmp_path / "text.npy").write_text("not an array")
    with pytest.raises(ConfigError, match="text.npy: not a .npy array file"):
        read_npy(tmp_path / "text.npy", 10_000)


def test_light_images_are_bounded_and_regular_files_only(tmp_path):
    import os

    os.mkfifo(tmp_path / "pipe.npy")
    with pytest.raises(ConfigError, match="pipe.npy: is a FIFO"):
        load_luminance_image(tmp_path / "pipe.npy")
    with open(tmp_path / "huge.npy", "wb") as handle:
        handle.truncate(10**9)
    with pytest.raises(ConfigError, match="huge.npy: file is larger than"):
        load_luminance_image(tmp_path / "huge.npy")
