"""A 30 s run of ``surfacedisplay live`` under Xvfb with all three twins moving and misbehaving.

One run (CI time): the gloss sweep with the demo motion (head sway, display
rocking, booth switched every 5 s) and the demo faults (NaN, truncated and
garbage datagrams, bad checksums, partial lines, shaken readings, NaN
spectra, tracker dropouts, an accelerometer unplug and replug). It must
render without a NaN (every 10th frame is read back and checked), without an
exception, and leave a complete frame log that says which frames used a
stale device's last good value.
"""

from __future__ import annotations

import math
import os
import subprocess
import sys

import numpy as np
import pytest

from surfacedisplay.app.frame_log import read_frame_log
from surfacedisplay.app.latency import frame_times, sensor_to_swap

pytestmark = [pytest.mark.windowed, pytest.mark.slow]

RUN_S = 30.0


def finite(value) -> bool:
    if isinstance(value, dict):
        return all(finite(v) for v in value.values())
    if isinstance(value, list):
        return all(finite(v) for v in value)
    if isinstance(value, float):
        return math.isfinite(value)
    return True


def test_thirty_seconds_live_with_all_three_twins(xvfb, calibration_file, tmp_path):
    display = xvfb(240, 160)
    log = tmp_path / "frames.jsonl"
    command = [
        sys.executable, "-m", "surfacedisplay.cli.main", "live", "gloss_sweep", "--simulate",
        "--calibration", str(calibration_file), "--seconds", str(RUN_S), "--log", str(log),
        "--motion", "demo", "--faults", "--check-every", "10", "--sync-latch", "--json",
    ]  # fmt: skip
    proc = subprocess.run(
        command, env=dict(os.environ, DISPLAY=display), capture_output=True, text=True, timeout=RUN_S + 60
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert "Traceback" not in proc.stderr and "error" not in proc.stderr.lower(), proc.stderr

    header, frames, summary = read_frame_log(log)
    assert header is not None and summary is not None, "the log lacks its header or summary"
    assert header["size"] == [240, 160] and header["simulated"] and set(header["devices"]) == {
        "spectrometer", "head_tracker", "accelerometer"
    }
    assert summary["stop"] == "seconds" and summary["frames"] == len(frames) >= 30
    assert frames[-1]["swap_end_ns"] - frames[0]["latch_ns"] >= (RUN_S - 1.0) * 1e9
    assert [f["frame"] for f in frames] == list(range(len(frames)))

    # no NaN anywhere: not in the log, not in what was rendered
    for frame in frames:
        assert "nonfinite_values" not in frame and finite(frame), frame["frame"]
    checks = [f["check"] for f in frames if "check" in f]
    assert len(checks) == summary["checks"] >= 3
    assert all(c["nonfinite_xyz"] == 0 and c["nonfinite_counts"] == 0 and c["pixels"] > 0 for c in checks)
    assert summary["nonfinite_check_frames"] == 0

    # the booth was switched and followed; the head and the display moved
    shown = {f["scene"]["map_source"] for f in frames}
    assert {"A", "D50", "D65"} <= shown, shown
    eyes = np.array([f["scene"]["observer_m"] for f in frames])
    pitches = np.array([f["scene"]["pitch_rad"] for f in frames])
    assert np.ptp(eyes[:, 0]) > 0.05 and np.ptp(pitches) > math.radians(5.0)

    # the faults were seen, counted and dropped by the drivers
    counters = summary["counters"]
    assert counters["head_tracker"]["dropped"]["non_finite"] > 0
    assert counters["head_tracker"]["dropped"]["partial"] > 0 and counters["head_tracker"]["dropped"]["garbage"] > 0
    accel = counters["accelerometer"]
    dropped = accel["dropped"]
    assert dropped["bad_checksum"] > 0 and dropped["non_finite"] > 0 and dropped["out_of_range"] > 0
    assert accel["connects"] >= 2 and accel["disconnects"] >= 1  # unplugged and reconnected
    assert counters["spectrometer"]["dropped"]["non_finite"] > 0

    # stale devices: the log says so, and the frame keeps the last good value
    for kind in ("head_tracker", "accelerometer"):
        stale = [f for f in frames if f["sensors"][kind]["used"] == "last_good"]
        assert stale, f"no frame used a stale {kind}"
        assert summary["stale_frames"][kind] >= len(stale)
        assert all(f["sensors"][kind]["stale"] for f in stale)
    by_number = {f["frame"]: f for f in frames}
    for frame in frames:
        entry = frame["sensors"]["head_tracker"]
        previous = by_number.get(frame["frame"] - 1)
        same_sample = previous is not None and previous["sensors"]["head_tracker"]["index"] == entry["index"]
        if entry["used"] == "last_good" and same_sample:
            assert frame["scene"]["observer_m"] == previous["scene"]["observer_m"]
    # the sample-synchronised latch waited for the slow devices' samples, and never for a stale device
    assert header["sync_latch"]
    waits = [f for f in frames if "sync" in f]
    assert any(f["sync"]["arrived"].get(kind) for f in waits for kind in ("accelerometer", "spectrometer"))
    for frame in waits:
        for kind in frame["sync"]["arrived"]:
            assert not frame["sensors"][kind]["stale"] or frame["sync"]["arrived"][kind], (frame["frame"], kind)
    # every frame used a sample of every device (after the warm-up none was absent)
    assert all(f["sensors"][kind]["used"] != "scene" for f in frames for kind in header["devices"])

    # the numbers the latency benchmark reads are all there
    times = frame_times(frames)
    assert times["frame"]["n"] == len(frames) - 1 and times["frame"]["median_ms"] > 0
    for kind in header["devices"]:
        latency = sensor_to_swap(frames, kind)
        assert latency["n"] > 0 and latency["median_ms"] > 0
