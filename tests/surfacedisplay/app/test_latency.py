"""Sensor-to-swap latency from frame records: first use of each sample, send times, frame times."""

from __future__ import annotations

import pytest

from surfacedisplay.app.latency import frame_times, send_index, send_to_swap, sensor_to_swap, summary_ms

MS = 1_000_000


def frame(number, latch_ms, swap_ms, sensors, frame_ms=None, dropped=0):
    return {
        "type": "frame", "frame": number, "latch_ns": int(latch_ms * MS), "swap_end_ns": int(swap_ms * MS),
        "latch_to_swap_ms": swap_ms - latch_ms, "frame_ms": frame_ms, "dropped": dropped,
        "render_ms": 1.0, "swap_ms": 0.5, "build_ms": 0.1, "sensors": sensors,
    }  # fmt: skip


def sample(index, arrival_ms, seq=None, raw=None):
    entry = {"index": index, "arrival_ns": int(arrival_ms * MS), "seq": seq}
    if raw is not None:
        entry["raw"] = raw
    return entry


FRAMES = [
    frame(0, 10.0, 20.0, {"accelerometer": sample(0, 5.0, seq=100), "head_tracker": sample(7, 9.0, raw=[1.0] * 6)}),
    frame(1, 30.0, 40.0, {"accelerometer": sample(0, 5.0, seq=100), "head_tracker": sample(9, 29.0, raw=[2.0] * 6)},
          20.0),
    frame(2, 50.0, 62.0, {"accelerometer": sample(1, 45.0, seq=101), "head_tracker": sample(12, 49.5, raw=[3.0] * 6)},
          22.0, 1),
    frame(3, 70.0, 80.0, {"accelerometer": {"index": None, "arrival_ns": None}}, 18.0),
]


def test_each_sample_counts_once_at_its_first_frame():
    accel = sensor_to_swap(FRAMES, "accelerometer")
    # sample 0: arrived 5, first shown by frame 0 (swap 20) -> 15; sample 1: 45 -> 62 -> 17
    assert accel["n"] == 2 and accel["median_ms"] == pytest.approx(16.0) and accel["max_ms"] == pytest.approx(17.0)
    assert accel["age_at_latch"]["median_ms"] == pytest.approx((5.0 + 5.0) / 2)
    tracker = sensor_to_swap(FRAMES, "head_tracker")
    assert tracker["n"] == 3 and tracker["median_ms"] == pytest.approx(11.0)  # 11, 11, 12.5
    assert sensor_to_swap(FRAMES, "spectrometer")["n"] == 0
    # from frame 1 on: accelerometer sample 0 was first shown by frame 0 and no longer counts
    later = sensor_to_swap(FRAMES, "accelerometer", from_frame=1)
    assert later["n"] == 1 and later["median_ms"] == pytest.approx(17.0)


def test_send_times_are_matched_by_sequence_number_or_raw_values():
    sends = send_index([(4 * MS, 100), (44 * MS, 101), (60 * MS, 102), (1, None)], "accelerometer")
    assert sends == {100: [4 * MS], 101: [44 * MS], 102: [60 * MS]}
    accel = send_to_swap(FRAMES, "accelerometer", sends)
    assert accel["n"] == 2 and accel["median_ms"] == pytest.approx(17.0)
    assert accel["send_to_arrival"]["median_ms"] == pytest.approx(1.0)
    # a tracker holding still sends the same values again: the last send before the arrival is the one
    tracker_sends = send_index(
        [(2 * MS, [1.0] * 6), (8 * MS, [1.0] * 6), (12 * MS, [1.0] * 6), (49 * MS, [3.0] * 6)], "head_tracker"
    )
    tracker = send_to_swap(FRAMES, "head_tracker", tracker_sends)
    assert tracker["n"] == 2 and tracker["max_ms"] == pytest.approx(13.0)  # frame 2: sent 49, swap 62
    assert tracker["send_to_arrival"]["max_ms"] == pytest.approx(1.0)  # frame 0: sent 8, arrived 9
    assert send_to_swap(FRAMES, "head_tracker", {(1.0,) * 6: [20 * MS]})["n"] == 0  # never sent before it arrived


def test_frame_times_summarise_the_log():
    times = frame_times(FRAMES)
    assert times["frames"] == 4 and times["dropped"] == 1
    assert times["frame"]["n"] == 3 and times["frame"]["median_ms"] == pytest.approx(20.0)
    assert times["latch_to_swap"]["median_ms"] == pytest.approx(10.0)
    assert frame_times(FRAMES, from_frame=1)["latch_to_swap"]["n"] == 3
    assert summary_ms([]) == {"n": 0, "median_ms": None, "p99_ms": None, "max_ms": None}
