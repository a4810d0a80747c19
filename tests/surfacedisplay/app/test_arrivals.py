"""The arrival clock of the sample-synchronised latch: period, next arrival, and a bounded wait.

Waits here are bounded by construction (give-up times of a few tens of ms);
the assertions are on what was waited for and whether it came, not on speed.
"""

from __future__ import annotations

import threading
import time
from types import SimpleNamespace

import pytest

from surfacedisplay.app.arrivals import MIN_INTERVALS, MIN_TOLERANCE_S, ArrivalClock


class FakeDriver:
    """Only what the clock uses: listeners that receive samples."""

    def __init__(self) -> None:
        self.listeners = []
        self.index = 0

    def add_listener(self, callback) -> None:
        self.listeners.append(callback)

    def emit(self, arrival_ns: int | None = None) -> None:
        arrival_ns = time.perf_counter_ns() if arrival_ns is None else arrival_ns
        sample = SimpleNamespace(index=self.index, arrival_ns=arrival_ns)
        self.index += 1
        for listener in self.listeners:
            listener(sample)


def _clock_with_history(period_s: float, last_s: float, count: int = MIN_INTERVALS + 2):
    drivers = {"accelerometer": FakeDriver(), "head_tracker": FakeDriver()}
    clock = ArrivalClock(drivers)
    for k in range(count):
        drivers["accelerometer"].emit(int((last_s - (count - 1 - k) * period_s) * 1e9))
        drivers["head_tracker"].emit(int((last_s - (count - 1 - k) * 0.004) * 1e9))
    return clock, drivers


def test_period_and_next_arrival_come_from_the_recent_intervals():
    clock, _ = _clock_with_history(0.02, last_s=100.0)
    expected = clock.expected("accelerometer")
    assert expected.period_s == pytest.approx(0.02, abs=1e-9)
    assert expected.next_s == pytest.approx(100.02, abs=1e-6)
    assert expected.tolerance_s == MIN_TOLERANCE_S  # regular intervals: the least slack
    assert expected.index == MIN_INTERVALS + 1


def test_no_prediction_before_enough_samples():
    clock, _ = _clock_with_history(0.02, last_s=100.0, count=MIN_INTERVALS)
    assert clock.expected("accelerometer") is None
    assert clock.due(100.01, lambda period: 0.01, min_period_s=0.005) == {}


def test_a_lost_sample_does_not_move_the_period():
    drivers = {"accelerometer": FakeDriver()}
    clock = ArrivalClock(drivers)
    for t_s in (0.0, 0.02, 0.04, 0.08, 0.10, 0.12, 0.14):  # 0.06 lost
        drivers["accelerometer"].emit(int(t_s * 1e9))
    assert clock.expected("accelerometer").period_s == pytest.approx(0.02, abs=1e-9)


def test_due_only_for_slow_devices_expected_within_their_window():
    clock, _ = _clock_with_history(0.02, last_s=100.0)
    window = lambda period_s: 0.005  # noqa: E731
    due = clock.due(100.017, window, min_period_s=0.005)
    assert set(due) == {"accelerometer"}  # the 250 Hz tracker is fresh at any latch
    index, give_up_s = due["accelerometer"]
    assert index == MIN_INTERVALS + 1 and give_up_s == pytest.approx(100.02 + MIN_TOLERANCE_S, abs=1e-6)
    assert clock.due(100.005, window, min_period_s=0.005) == {}  # due in 15 ms: beyond the window
    assert clock.due(100.0225, window, min_period_s=0.005) == {}  # overdue by more than its slack: not waited for
    assert clock.due(100.017, lambda period_s: 0.0, min_period_s=0.005) == {}  # no window
    # the give-up time never passes the window's end
    (_, give_up_s), = clock.due(100.0165, lambda period_s: 0.004, min_period_s=0.005).values()
    assert give_up_s == pytest.approx(100.0205, abs=1e-6)


def test_wait_returns_when_the_sample_arrives():
    drivers = {"accelerometer": FakeDriver()}
    clock = ArrivalClock(drivers)
    drivers["accelerometer"].emit()
    index = clock.index("accelerometer")
    started_s = time.perf_counter()
    timer = threading.Timer(0.01, drivers["accelerometer"].emit)
    timer.start()
    try:
        arrived = clock.wait({"accelerometer": (index, started_s + 5.0)})
    finally:
        timer.cancel()
    assert arrived == {"accelerometer": True}
    assert clock.index("accelerometer") == index + 1
    assert time.perf_counter() - started_s < 5.0  # woken by the sample, not by the give-up time


def test_wait_gives_up_on_a_silent_device():
    drivers = {"accelerometer": FakeDriver(), "spectrometer": FakeDriver()}
    clock = ArrivalClock(drivers)
    started_s = time.perf_counter()
    arrived = clock.wait({"accelerometer": (-1, started_s + 0.02), "spectrometer": (-1, started_s + 0.03)})
    assert arrived == {"accelerometer": False, "spectrometer": False}
    assert time.perf_counter() - started_s >= 0.03
    assert clock.wait({}) == {}


def test_unknown_kind_is_refused():
    clock = ArrivalClock({"accelerometer": FakeDriver()})
    with pytest.raises(KeyError):
        clock.record("thermometer", 0, 0)
