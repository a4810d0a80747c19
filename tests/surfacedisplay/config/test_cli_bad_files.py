"""Bad files through the command line: ``protocol check`` and ``render`` exit 2 with one line, no traceback.

Every case runs in-process through :func:`surfacedisplay.cli.main.main` (the
same code path as the console script); the FIFO and ``/dev/zero`` also run as
a real subprocess, which shows that they neither hang nor fill the memory.
"""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

from surfacedisplay.cli.main import main

#: Seconds a refused command may take (the issue's bound).
LIMIT_S = 5.0

TEXTS = {
    "garbage": b"\x89PNG\r\n\x1a\n\x00\x00\xff\xfe" + bytes(range(256)) * 4,
    "deep-flow": ("a: " + "[" * 1000 + "]" * 1000 + "\n").encode(),
    "deep-block": ("".join("  " * i + "k:\n" for i in range(1000)) + "  " * 1000 + "k: 1\n").encode(),
    "alias-bomb": ("a: &a [1,1,1,1,1,1,1,1,1,1]\n" + "".join(
        f"{n}: &{n} [" + ",".join([f"*{p}"] * 10) + "]\n" for p, n in zip("abcdef", "bcdefg"))).encode(),
    "tag-scalar": b"name: !!python/name:os.system x\n",
    "tag-mapping": b"surface: !!python/object:os.system {kind: uniform}\n",
    "tag-sequence": b"observer_m: !!python/tuple [0, 0.2, 0.65]\n",
    "duplicate-keys": b"name: a\nname: b\n",
    "merge-key": b"base: &b {kind: uniform}\nsurface:\n  <<: *b\n",
    "two-documents": b"name: a\n---\nname: b\n",
}
CASES = ["fifo", "dev-zero", "folder", "sparse-1GB", *TEXTS]


def make(case: str, folder: Path) -> str:
    """The path of one bad input."""
    if case == "dev-zero":
        return "/dev/zero"
    path = folder / f"{case}.yaml"
    if case == "fifo":
        os.mkfifo(path)
    elif case == "folder":
        path.mkdir()
    elif case == "sparse-1GB":
        with open(path, "wb") as handle:
            handle.truncate(10**9)
    else:
        path.write_bytes(TEXTS[case])
    return str(path)


def commands(path: str, out: Path) -> dict[str, list[str]]:
    return {"protocol check": ["protocol", "check", path], "render": ["render", path, "-o", str(out / "img")]}


@pytest.mark.parametrize("command", ["protocol check", "render"])
@pytest.mark.parametrize("case", CASES)
def test_bad_file_exits_2_with_one_line(tmp_path, capsys, case, command):
    path = make(case, tmp_path)
    start = time.perf_counter()
    code = main(commands(path, tmp_path)[command])
    elapsed = time.perf_counter() - start
    captured = capsys.readouterr()
    lines = [line for line in captured.err.splitlines() if line.strip()]
    assert code == 2, captured.err
    assert len(lines) == 1 and "Traceback" not in captured.err, captured.err
    assert lines[0].startswith(f"surfacedisplay: error: {path}"), lines[0]
    assert captured.out == ""
    assert elapsed < LIMIT_S
    assert not (tmp_path / "img.npy").exists()


@pytest.mark.parametrize("case", ["fifo", "dev-zero"])
def test_console_script_does_not_hang_on_a_fifo_or_dev_zero(tmp_path, case):
    path = make(case, tmp_path)
    for argv in commands(path, tmp_path).values():
        proc = subprocess.run([sys.executable, "-m", "surfacedisplay.cli.main", *argv], capture_output=True,
                              text=True, timeout=120)
        assert proc.returncode == 2, proc.stderr
        lines = [line for line in proc.stderr.splitlines() if line.strip()]
        assert len(lines) == 1 and "Traceback" not in proc.stderr, proc.stderr
        assert path in lines[0]
