"""The frame log: plain JSON Lines, non-finite numbers refused, read back with one-line errors."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from surfacedisplay.app.frame_log import FrameLog, encode_record, read_frame_log
from surfacedisplay.errors import InputError


def test_records_are_plain_json_with_non_finite_numbers_counted():
    line = encode_record(
        {"type": "frame", "a": np.float32(1.5), "v": np.array([1.0, math.nan]), "n": np.int64(3), "b": np.bool_(True),
         "x": math.inf}
    )
    record = json.loads(line)
    assert record == {"type": "frame", "a": 1.5, "v": [1.0, None], "n": 3, "b": True, "x": None, "nonfinite_values": 2}
    assert "NaN" not in line and "Infinity" not in line


def test_write_and_read_back(tmp_path):
    path = tmp_path / "logs" / "frames.jsonl"
    with FrameLog(path) as log:
        log.write({"type": "header", "version": 1})
        for k in range(3):
            log.write({"type": "frame", "frame": k, "eye": np.array([0.0, 0.2, 0.6 + k])})
        log.write({"type": "summary", "frames": 3})
    header, frames, summary = read_frame_log(path)
    assert header == {"type": "header", "version": 1} and summary == {"type": "summary", "frames": 3}
    assert [f["frame"] for f in frames] == [0, 1, 2] and frames[2]["eye"] == [0.0, 0.2, 2.6]
    with pytest.raises(InputError, match="closed"):
        log.write({"type": "frame"})


def test_a_killed_run_reads_without_summary(tmp_path):
    path = tmp_path / "f.jsonl"
    log = FrameLog(path)
    log.write({"type": "header"})
    log.write({"type": "frame", "frame": 0})
    log.close()
    header, frames, summary = read_frame_log(path)
    assert header is not None and len(frames) == 1 and summary is None


@pytest.mark.parametrize(
    "text, where",
    [('{"type": "frame"}\nnot json\n', ":2: not JSON"), ('{"type": "other"}\n', ":1: not a frame-log record")],
)
def test_bad_lines_name_file_and_line(tmp_path, text, where):
    path = tmp_path / "bad.jsonl"
    path.write_text(text)
    with pytest.raises(InputError, match=f"bad.jsonl{where}"):
        read_frame_log(path)


def test_unwritable_log_is_one_line(tmp_path):
    (tmp_path / "file").write_text("")
    with pytest.raises(InputError, match="cannot write the frame log"):
        FrameLog(tmp_path / "file" / "frames.jsonl")
