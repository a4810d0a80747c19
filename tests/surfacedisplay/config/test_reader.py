"""The one reader: every bad file is one line naming it, refused quickly, never read whole, never a hang."""

from __future__ import annotations

import json
import os
import socket
import stat
import time
from pathlib import Path

import pytest

from surfacedisplay.config import reader
from surfacedisplay.config.errors import ConfigError
from surfacedisplay.config.limits import YAML_LIMITS, Limits
from surfacedisplay.config.spec import AnyValue, Field, Num, Obj

#: Seconds any refusal may take (the issue's bound is 5 s for a whole command).
QUICK_S = 2.0

LIST_BOMB = ("a: &a [1,1,1,1,1,1,1,1,1,1]\nb: &b [*a,*a,*a,*a,*a,*a,*a,*a,*a,*a]\n"
             "c: &c [*b,*b,*b,*b,*b,*b,*b,*b,*b,*b]\nd: &d [*c,*c,*c,*c,*c,*c,*c,*c,*c,*c]\n"
             "e: &e [*d,*d,*d,*d,*d,*d,*d,*d,*d,*d]\nf: [*e,*e,*e,*e,*e,*e]\n")
MAPPING_BOMB = "a: &a {x: 1, y: 1}\n" + "".join(
    f"{name}: &{name} {{" + ", ".join(f"k{i}: *{previous}" for i in range(9)) + "}\n"
    for previous, name in zip("abcdef", "bcdefg"))

#: Bad YAML documents: (id, text, what the message says).
BAD_YAML = [
    ("flow-1000-deep", "[" * 1000 + "]" * 1000, "nested too deeply"),
    ("block-1000-deep", "".join("  " * i + "k:\n" for i in range(1000)) + "  " * 1000 + "k: 1\n", "nested too deeply"),
    ("flow-mapping-1000-deep", "{a: " * 1000 + "1" + "}" * 1000, "nested too deeply"),
    ("list-alias-bomb", LIST_BOMB, "alias expansion"),
    ("mapping-alias-bomb", MAPPING_BOMB, "alias expansion"),
    ("recursive-alias", "a: &a [1, *a]\n", "recursive alias"),
    ("tag-on-scalar", "a: !!python/name:os.system x\n", "tag '!!python/name:os.system' is not allowed"),
    ("tag-on-mapping", "a: !!python/object:os.system {x: 1}\n", "tag '!!python/object:os.system' is not allowed"),
    ("tag-on-sequence", "a: !!python/tuple [1, 2]\n", "tag '!!python/tuple' is not allowed"),
    ("tag-on-root", "!!python/object/apply:os.system [\"true\"]\n", "is not allowed"),
    ("custom-tag", "a: !secret [1]\n", "tag '!secret' is not allowed"),
    ("binary-tag", "a: !!binary AAAA\n", "tag '!!binary' is not allowed"),
    ("set-tag", "a: !!set {x: null}\n", "tag '!!set' is not allowed"),
    ("duplicate-key", "a: 1\nb: 2\na: 3\n", "duplicate key (first given on line 1)"),
    ("merge-key", "base: &b {x: 1}\nother:\n  <<: *b\n", "merge keys ('<<') are not allowed"),
    ("two-documents", "a: 1\n---\nb: 2\n", "only one YAML document is allowed"),
    ("syntax", "a: [1, 2\n", "YAML syntax error"),
    ("control-character", "a: \x07\n", "character #x0007 is not allowed"),
    ("empty", "", "the file is empty"),
]


def one_line(error: ConfigError, path: Path | str) -> str:
    message = str(error)
    assert "\n" not in message and "Traceback" not in message
    assert message.startswith(f"{path}:") or message.startswith(f"{path} "), message
    return message


@pytest.mark.parametrize("case", BAD_YAML, ids=[c[0] for c in BAD_YAML])
def test_bad_yaml_is_one_line_naming_the_file_and_position(tmp_path, case):
    _, text, expected = case
    path = tmp_path / "bad.yaml"
    path.write_text(text, encoding="utf-8")
    start = time.perf_counter()
    with pytest.raises(ConfigError) as info:
        reader.load_yaml(path, AnyValue())
    assert time.perf_counter() - start < QUICK_S
    message = one_line(info.value, path)
    assert expected in message, message
    if case[0] != "empty":
        assert info.value.line >= 1 and info.value.column >= 1, message


def test_deep_nesting_within_the_limit_loads(tmp_path):
    depth = YAML_LIMITS.max_depth
    path = tmp_path / "deep.yaml"
    path.write_text("[" * depth + "1" + "]" * depth)
    value = reader.load_yaml(path, AnyValue()).data
    for _ in range(depth):
        value = value[0]
    assert value == 1


def test_aliases_within_the_limit_are_expanded(tmp_path):
    path = tmp_path / "ok.yaml"
    path.write_text("a: &x [1, 2]\nb: *x\nc: [*x, *x]\n")
    assert reader.load_yaml(path, AnyValue()).data == {"a": [1, 2], "b": [1, 2], "c": [[1, 2], [1, 2]]}


def test_a_fifo_is_refused_without_blocking(tmp_path):
    fifo = tmp_path / "pipe.yaml"
    os.mkfifo(fifo)
    start = time.perf_counter()
    with pytest.raises(ConfigError) as info:
        reader.load_yaml(fifo, AnyValue())
    assert time.perf_counter() - start < QUICK_S
    assert "FIFO" in one_line(info.value, fifo)


def test_dev_zero_is_refused_without_reading(monkeypatch):
    read = counting_reads(monkeypatch)
    with pytest.raises(ConfigError) as info:
        reader.read_text("/dev/zero", YAML_LIMITS.max_bytes)
    assert "character device" in one_line(info.value, "/dev/zero")
    assert read["bytes"] == 0


def test_a_folder_and_a_socket_are_refused(tmp_path):
    with pytest.raises(ConfigError, match="is a folder, not a file"):
        reader.read_text(tmp_path, 100)
    path = tmp_path / "s.sock"
    server = socket.socket(socket.AF_UNIX)
    try:
        server.bind(str(path))
        assert stat.S_ISSOCK(os.stat(path).st_mode)
        with pytest.raises(ConfigError) as info:
            reader.read_text(path, 100)
        assert "socket" in one_line(info.value, path)
    finally:
        server.close()


def test_missing_file_and_nul_in_path(tmp_path):
    with pytest.raises(ConfigError, match="absent.yaml: file not found"):
        reader.read_text(tmp_path / "absent.yaml", 100)
    with pytest.raises(ConfigError, match="NUL byte"):
        reader.read_text(str(tmp_path / "a\x00b"), 100)


def test_unreadable_file(tmp_path, monkeypatch):
    """A file the user may not read (EACCES from open; simulated, since CI runs as root, who may read anything)."""
    path = tmp_path / "secret.yaml"
    path.write_text("a: 1\n")
    real_open = os.open

    def denied(file, flags, *args, **kwargs):
        if str(file) == str(path):
            raise PermissionError(13, "Permission denied", str(file))
        return real_open(file, flags, *args, **kwargs)

    monkeypatch.setattr(os, "open", denied)
    with pytest.raises(ConfigError, match="permission denied"):
        reader.read_text(path, 100)


def counting_reads(monkeypatch) -> dict[str, int]:
    """Count the bytes the reader reads (it reads with os.read only)."""
    counter = {"bytes": 0}
    real = os.read

    def read(descriptor: int, size: int) -> bytes:
        data = real(descriptor, size)
        counter["bytes"] += len(data)
        return data

    monkeypatch.setattr(reader.os, "read", read)
    return counter


def test_a_1_gb_sparse_file_is_refused_at_once_and_not_read(tmp_path, monkeypatch):
    path = tmp_path / "huge.yaml"
    with open(path, "wb") as handle:
        handle.truncate(10**9)
    read = counting_reads(monkeypatch)
    start = time.perf_counter()
    with pytest.raises(ConfigError) as info:
        reader.load_yaml(path, AnyValue())
    assert time.perf_counter() - start < 0.5
    assert f"larger than {YAML_LIMITS.max_bytes} bytes" in one_line(info.value, path)
    assert read["bytes"] == 0


@pytest.mark.skipif(not Path("/proc/self/maps").exists(), reason="needs /proc (a regular file whose size reads 0)")
def test_the_read_is_bounded_even_when_the_size_lies(monkeypatch):
    # /proc files report size 0 but hold more: the reader must stop at limit + 1 bytes.
    assert os.stat("/proc/self/maps").st_size == 0
    read = counting_reads(monkeypatch)
    with pytest.raises(ConfigError, match="larger than 16 bytes"):
        reader.read_bytes("/proc/self/maps", 16)
    assert read["bytes"] == 17


def test_binary_garbage_names_the_byte_and_its_position(tmp_path):
    path = tmp_path / "garbage.yaml"
    path.write_bytes(b"name: x\nsource: \xff\xfe\x00\x01garbage")
    with pytest.raises(ConfigError) as info:
        reader.load_yaml(path, AnyValue())
    message = one_line(info.value, path)
    assert message.startswith(f"{path}:2:9: not UTF-8 text (byte 16")
    assert reader.read_bytes(path, 100).startswith(b"name")


def test_urandom_bytes_are_one_line(tmp_path):
    path = tmp_path / "random.yaml"
    path.write_bytes(os.urandom(64 * 1024))
    with pytest.raises(ConfigError) as info:
        reader.load_yaml(path, AnyValue())
    one_line(info.value, path)


def test_limits_are_per_kind_of_file(tmp_path):
    path = tmp_path / "small.yaml"
    path.write_text("a: [1, 2, 3, 4]\n")
    tight = Limits(max_bytes=1000, max_nodes=4, max_depth=5)
    with pytest.raises(ConfigError, match="more than 4 nodes"):
        reader.load_yaml(path, AnyValue(), limits=tight)
    with pytest.raises(ConfigError, match="nested too deeply"):
        reader.load_yaml(path, AnyValue(), limits=Limits(1000, 100, 1))
    with pytest.raises(ConfigError, match="larger than 10 bytes"):
        reader.load_yaml(path, AnyValue(), limits=Limits(10, 100, 5))
    assert reader.load_yaml(path, AnyValue(), limits=Limits(1000, 100, 2)).data == {"a": [1, 2, 3, 4]}


def test_document_positions_for_later_cross_checks(tmp_path):
    path = tmp_path / "doc.yaml"
    path.write_text("a:\n  b: [1, 2,\n      3]\n")
    document = reader.load_yaml(path, Obj({"a": Field(Obj({"b": Field(AnyValue())}))}))
    assert str(document.error(("a", "b", 2), "too big")) == f"{path}:3:7: a.b[2]: too big"
    assert str(document.error(("a", "missing"), "absent")) == f"{path}:2:3: a.missing: absent"


# -- JSON ---------------------------------------------------------------------------------------------

BAD_JSON = [
    ("syntax", '{\n "a": 1,\n}', "3:1: JSON syntax error"),
    ("duplicate", '{\n "a": 1,\n "a": 2\n}', "3:2: a: duplicate key (first given on line 2)"),
    ("nan", '{"a": NaN}', "1:7: not JSON: 'NaN'"),
    ("infinity", '{"a": [-Infinity]}', "1:8: not JSON: '-Infinity'"),
    ("deep", "[" * 1000 + "]" * 1000, "nested too deeply"),
    ("very-deep", "[" * 100_000 + "]" * 100_000, "nested too deeply"),
    ("empty", "  \n", "the file is empty"),
    ("huge-integer", "[" + "9" * 5000 + "]", "not strict JSON"),
]


@pytest.mark.parametrize("case", BAD_JSON, ids=[c[0] for c in BAD_JSON])
def test_bad_json_is_one_line_naming_the_file_and_position(tmp_path, case):
    _, text, expected = case
    path = tmp_path / "bad.json"
    path.write_text(text)
    start = time.perf_counter()
    with pytest.raises(ConfigError) as info:
        reader.load_json(path)
    assert time.perf_counter() - start < QUICK_S
    assert expected in one_line(info.value, path)


def test_json_as_our_writers_write_it(tmp_path):
    data = {"lut": [[-6.5e-07, 1e-07, 1.5e+20, 0.25, -0.0, 3]], "name": "é \u2028 \"q\" \\ /", "ok": True,
            "none": None, "nested": {"k": [{"x": 1}]}, "big": 10**20}
    path = tmp_path / "written.json"
    path.write_text(json.dumps(data, indent=1, allow_nan=False))
    assert reader.load_json(path).data == data
    # Through the YAML composer (positions and a spec) the values are the same.
    del data["big"]  # AnyValue bounds free-form numbers (|x| <= 1e12)
    path.write_text(json.dumps(data, indent=1, allow_nan=False))
    assert reader.load_json(path, AnyValue()).data == data
    document = reader.load_json(path)
    assert str(document.error(("lut", 0, 2), "bad")) == f"{path}:6:4: lut[0][2]: bad"


def test_json_validated_by_a_spec_has_positions(tmp_path):
    path = tmp_path / "spec.json"
    path.write_text('{\n "gain": "high"\n}\n')
    with pytest.raises(ConfigError) as info:
        reader.load_json(path, Obj({"gain": Field(Num())}))
    assert str(info.value) == f"{path}:2:10: gain: expected a number, got str 'high'"


def test_a_fifo_and_dev_zero_are_refused_as_json(tmp_path):
    fifo = tmp_path / "cal.json"
    os.mkfifo(fifo)
    with pytest.raises(ConfigError, match="FIFO"):
        reader.load_json(fifo)
    with pytest.raises(ConfigError, match="character device"):
        reader.load_json("/dev/zero")
