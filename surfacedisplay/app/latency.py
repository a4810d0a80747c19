"""Sensor-to-swap latency from a frame log.

For every sample a device delivered and some frame used, its latency is the
time from the sample's arrival (the driver's :func:`time.perf_counter_ns`
stamp) to the swap of the *first* frame that used it. A sample that was
superseded before any frame latched (a 250 Hz tracker under a 30 Hz
renderer) was never shown and has no latency; a sample a stale device kept
being shown counts once, at its first frame.

With the send times of the devices (the twins' send logs, the same clock
when they run on this machine: ``perf_counter_ns`` is ``CLOCK_MONOTONIC``),
:func:`send_to_swap` measures from the moment the device put the sample on
the wire instead, which also counts the time the bytes waited for the
driver's thread.
"""

from __future__ import annotations

import bisect
from collections.abc import Iterable, Mapping, Sequence
from typing import Any

import numpy as np


def summary_ms(values_ms: Iterable[float]) -> dict[str, float | int | None]:
    """Median, 99th percentile, maximum and count of a list of milliseconds."""
    array = np.asarray(list(values_ms), dtype=float)
    if array.size == 0:
        return {"n": 0, "median_ms": None, "p99_ms": None, "max_ms": None}
    return {
        "n": int(array.size),
        "median_ms": float(np.median(array)),
        "p99_ms": float(np.percentile(array, 99)),
        "max_ms": float(array.max()),
    }


def first_uses(
    frames: Iterable[Mapping[str, Any]], kind: str, from_frame: int = 0
) -> list[tuple[Mapping[str, Any], Mapping[str, Any]]]:
    """(sensor entry, frame) of the first frame that used each sample of ``kind``.

    Parameters
    ----------
    frames
        Frame records of a frame log, in order.
    kind
        Device kind.
    from_frame
        Leave out samples first used by an earlier frame number (frame 0's
        samples waited through the start, not for a frame).
    """
    seen: set[int] = set()
    uses = []
    for frame in frames:
        entry = frame.get("sensors", {}).get(kind)
        if not entry or entry.get("index") is None or entry.get("arrival_ns") is None:
            continue
        index = int(entry["index"])
        if index in seen:
            continue
        seen.add(index)
        if int(frame.get("frame", 0)) >= from_frame:
            uses.append((entry, frame))
    return uses


def sensor_to_swap(frames: Sequence[Mapping[str, Any]], kind: str, from_frame: int = 0) -> dict[str, Any]:
    """Arrival-to-swap latency of the samples of ``kind`` (see the module docstring).

    ``from_frame`` as for :func:`first_uses`.

    Returns
    -------
    dict
        ``n`` (samples shown), ``median_ms``, ``p99_ms``, ``max_ms``, and
        ``age_at_latch`` (the same summary of the samples' age when their
        first frame latched).
    """
    latencies, ages = [], []
    for entry, frame in first_uses(frames, kind, from_frame):
        latencies.append((int(frame["swap_end_ns"]) - int(entry["arrival_ns"])) * 1e-6)
        ages.append((int(frame["latch_ns"]) - int(entry["arrival_ns"])) * 1e-6)
    result: dict[str, Any] = {**summary_ms(latencies), "age_at_latch": summary_ms(ages)}
    return result


def sample_key(kind: str, entry: Mapping[str, Any]) -> Any:
    """The key that matches a logged sample to a device's send: ``seq``, or the tracker's raw values."""
    if kind == "head_tracker":
        raw = entry.get("raw")
        return None if raw is None else tuple(float(v) for v in raw)
    seq = entry.get("seq")
    return None if seq is None else int(seq)


def send_to_swap(
    frames: Sequence[Mapping[str, Any]], kind: str, sends: Mapping[Any, Sequence[int]], from_frame: int = 0
) -> dict[str, Any]:
    """Send-to-swap latency of the samples of ``kind``.

    Parameters
    ----------
    frames
        Frame records.
    kind
        Device kind.
    sends
        Sample key (:func:`sample_key`) to the device's send times, ns,
        increasing. A key sent more than once (a tracker holding still sends
        the same six values; a sequence number wraps) is matched to its last
        send at or before the sample's arrival: the one whose bytes arrived.

    Returns
    -------
    dict
        ``n`` (samples matched), ``median_ms``, ``p99_ms``, ``max_ms``, and
        ``send_to_arrival`` (the part before the driver's stamp).
    """
    latencies, transport = [], []
    for entry, frame in first_uses(frames, kind, from_frame):
        times = sends.get(sample_key(kind, entry))
        if not times:
            continue
        arrival_ns = int(entry["arrival_ns"])
        position = bisect.bisect_right(times, arrival_ns)
        if position == 0:
            continue
        sent_ns = int(times[position - 1])
        latencies.append((int(frame["swap_end_ns"]) - sent_ns) * 1e-6)
        transport.append((arrival_ns - sent_ns) * 1e-6)
    result: dict[str, Any] = {**summary_ms(latencies), "send_to_arrival": summary_ms(transport)}
    return result


def send_index(sends: Iterable[tuple[int, Any]], kind: str) -> dict[Any, list[int]]:
    """Key to increasing send times, from ``(send_ns, key)`` pairs (a twin's send log)."""
    index: dict[Any, list[int]] = {}
    for sent_ns, key in sends:
        if key is None:
            continue
        if kind == "head_tracker":
            key = tuple(float(v) for v in key)
        index.setdefault(key, []).append(int(sent_ns))
    for times in index.values():
        times.sort()
    return index


def frame_times(frames: Sequence[Mapping[str, Any]], from_frame: int = 0) -> dict[str, Any]:
    """Frame time (swap to swap) and the parts of a frame, each summarised.

    Only frames numbered ``from_frame`` or later count.

    Returns
    -------
    dict
        ``frame``, ``latch_to_swap``, ``render``, ``swap``, ``build``
        summaries, ``frames`` and ``dropped`` (refreshes without a new frame).
    """
    frames = [f for f in frames if int(f.get("frame", 0)) >= from_frame]

    def values(name: str) -> list[float]:
        return [float(f[name]) for f in frames if f.get(name) is not None]

    return {
        "frames": len(frames),
        "dropped": int(sum(int(f.get("dropped", 0)) for f in frames)),
        "frame": summary_ms(values("frame_ms")),
        "latch_to_swap": summary_ms(values("latch_to_swap_ms")),
        "build": summary_ms(values("build_ms")),
        "render": summary_ms(values("render_ms")),
        "swap": summary_ms(values("swap_ms")),
    }
