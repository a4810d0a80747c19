"""``surfacedisplay bench latency`` end to end, briefly: twins in their own process, ``live --hardware`` reading them.

Not a timing test: it checks that the benchmark's path works (the hardware
file of the twin host, the real drivers across processes, the frame log, the
matching of logged samples to the twins' sends) and that what it reports is
consistent (causal, every device shown). The numbers themselves are in
benchmarks/RESULTS.md.
"""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

pytestmark = [pytest.mark.windowed, pytest.mark.slow]


def test_bench_latency_runs_the_live_loop_on_the_twins(calibration_file, tmp_path):
    command = [
        sys.executable, "-m", "surfacedisplay.cli.main", "bench", "latency", "--sizes", "160x120", "--seconds", "3",
        "--modes", "late-latch,sync-latch", "--calibration", str(calibration_file), "--keep", str(tmp_path), "--json",
    ]  # fmt: skip
    proc = subprocess.run(command, capture_output=True, text=True, timeout=180)
    assert proc.returncode == 0, proc.stderr[-3000:]
    result = json.loads(proc.stdout)
    assert [entry["mode"] for entry in result["sizes"]] == ["late-latch", "sync-latch"]
    for entry in result["sizes"]:
        _check_entry(entry)
    for mode in ("late-latch", "sync-latch"):
        run_dir = tmp_path / f"160x120-{mode}"
        assert (run_dir / "frames.jsonl").is_file() and (run_dir / "twins" / "sends.json").is_file()
    # the sample-synchronised latch did wait for slow samples, and they came
    frames = [json.loads(line) for line in (tmp_path / "160x120-sync-latch" / "frames.jsonl").read_text().splitlines()]
    waits = [frame["sync"] for frame in frames if frame.get("type") == "frame" and "sync" in frame]
    assert any(wait["arrived"].get(kind) for wait in waits for kind in ("accelerometer", "spectrometer"))
    late = [json.loads(line) for line in (tmp_path / "160x120-late-latch" / "frames.jsonl").read_text().splitlines()]
    assert not any("sync" in frame for frame in late)


def _check_entry(entry):
    assert entry["size"] == [160, 120] and entry["present"] == "grid"
    assert entry["gl_renderer"] and entry["frames"] >= 5
    frame_median_ms = entry["frame_time"]["median_ms"]
    assert frame_median_ms > 0 and entry["target_ms"] == pytest.approx(frame_median_ms + 2.0)
    for kind in ("head_tracker", "accelerometer", "spectrometer"):
        device = entry["devices"][kind]
        arrival, sent = device["arrival_to_swap"], device["send_to_swap"]
        assert arrival["n"] > 0 and sent["n"] > 0, kind
        # causal: sent before it arrived, arrived before the swap that showed it
        assert sent["send_to_arrival"]["median_ms"] >= 0.0 and arrival["median_ms"] > 0.0
        assert sent["median_ms"] >= arrival["age_at_latch"]["median_ms"]
        assert isinstance(device["meets_target"], bool) and isinstance(device["meets_target_from_send"], bool)
    # the drivers read the twins over their real transports, from another process, and dropped nothing
    for kind, counters in entry["counters"].items():
        assert counters["accepted"] > 0 and sum(counters["dropped"].values()) == 0, kind
