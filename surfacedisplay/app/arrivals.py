"""When each device's samples arrive, when the next one is due, and a bounded wait for it.

The *sample-synchronised latch* (``surfacedisplay live --sync-latch``) uses
this to take a frame's sensor snapshot just after a slow device's sample
lands instead of up to one frame before it. :class:`ArrivalClock` listens to
every driver (in the drivers' reader threads, after any earlier listener —
for the spectrometer that is the source classifier, so a "new" spectrometer
sample is a new booth state), keeps each device's recent arrival stamps, and
estimates its period (median of the recent intervals, robust to a lost or
late sample) and the arrival of its next sample.

:meth:`ArrivalClock.wait` blocks until every named device has delivered a
sample newer than a given index or its own deadline has passed, whichever is
first: a device that falls silent costs at most its deadline once, and a
device whose next sample is overdue is never waited for
(:meth:`ArrivalClock.due`), so an unplugged or stale device never holds a
frame.
"""

from __future__ import annotations

import threading
import time
from collections import deque
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from surfacedisplay.devices.base import Sample

#: Arrival intervals a period estimate is taken from.
HISTORY_SAMPLES = 16
#: Intervals needed before a device's next arrival is predicted.
MIN_INTERVALS = 4
#: Least slack around a predicted arrival, seconds.
MIN_TOLERANCE_S = 0.001


class SampleSource(Protocol):
    """A driver, as far as the clock needs it: it calls listeners with each sample (``index``, ``arrival_ns``)."""

    def add_listener(self, callback: Callable[[Sample[Any]], None]) -> None:
        """Call ``callback`` with every sample accepted from now on."""


@dataclass(frozen=True)
class Expected:
    """A device's next sample, as predicted from its recent arrivals.

    Attributes
    ----------
    kind
        The device kind.
    index
        Running index of its latest sample (a newer one has a larger index).
    period_s
        Median interval between its recent samples.
    next_s
        Predicted arrival of the next sample (``perf_counter`` seconds).
    tolerance_s
        Slack around ``next_s``: three median absolute deviations of the
        intervals, at least :data:`MIN_TOLERANCE_S`.
    """

    kind: str
    index: int
    period_s: float
    next_s: float
    tolerance_s: float


class ArrivalClock:
    """Track sample arrivals of a set of drivers and wait for the next ones.

    Parameters
    ----------
    drivers
        Kind to driver (any :class:`SampleSource`).
    """

    def __init__(self, drivers: Mapping[str, SampleSource]) -> None:
        self._condition = threading.Condition()
        self._arrivals_ns: dict[str, deque[int]] = {kind: deque(maxlen=HISTORY_SAMPLES + 1) for kind in drivers}
        self._index: dict[str, int] = {kind: -1 for kind in drivers}
        for kind, driver in drivers.items():
            driver.add_listener(self._listener(kind))

    def _listener(self, kind: str) -> Callable[[Sample[Any]], None]:
        def on_sample(sample: Sample[Any]) -> None:
            self.record(kind, int(sample.index), int(sample.arrival_ns))

        return on_sample

    def record(self, kind: str, index: int, arrival_ns: int) -> None:
        """Note that ``kind`` delivered sample ``index`` that arrived at ``arrival_ns`` (wakes waiters)."""
        with self._condition:
            if kind not in self._index:
                raise KeyError(f"arrival clock: unknown device kind {kind!r}")
            self._index[kind] = max(self._index[kind], index)
            self._arrivals_ns[kind].append(arrival_ns)
            self._condition.notify_all()

    def index(self, kind: str) -> int:
        """Running index of the latest sample of ``kind`` (-1 before the first)."""
        with self._condition:
            return self._index[kind]

    def expected(self, kind: str) -> Expected | None:
        """The predicted next sample of ``kind``; None until :data:`MIN_INTERVALS` intervals are known."""
        with self._condition:
            arrivals = np.asarray(self._arrivals_ns[kind], dtype=np.int64)
            index = self._index[kind]
        if arrivals.size < MIN_INTERVALS + 1:
            return None
        intervals_s = np.diff(arrivals) * 1e-9
        period_s = float(np.median(intervals_s))
        if not period_s > 0:
            return None
        deviation_s = float(np.median(np.abs(intervals_s - period_s)))
        return Expected(
            kind=kind,
            index=index,
            period_s=period_s,
            next_s=arrivals[-1] * 1e-9 + period_s,
            tolerance_s=max(MIN_TOLERANCE_S, 3.0 * deviation_s),
        )

    def due(
        self,
        now_s: float,
        window_s: Callable[[float], float],
        *,
        min_period_s: float,
        kinds: Iterable[str] | None = None,
    ) -> dict[str, tuple[int, float]]:
        """Devices worth waiting for now: kind to (latest index, give-up time).

        A device is due when its period is at least ``min_period_s`` (faster
        ones are always fresh) and its next sample is predicted within its
        window ``window_s(period_s)`` from ``now_s`` (or is at most its
        tolerance late). Its give-up time is the predicted arrival plus the
        tolerance, but never later than the end of its window.

        Parameters
        ----------
        now_s
            The current time, ``perf_counter`` seconds.
        window_s
            A device's period (s) to the longest wait worth its cost (s);
            :meth:`surfacedisplay.app.pacing.FramePacer.sync_window_s`.
        min_period_s
            Devices with a shorter period are never waited for.
        kinds
            The devices to consider (default: all).
        """
        result: dict[str, tuple[int, float]] = {}
        for kind in self._index if kinds is None else kinds:
            expected = self.expected(kind)
            if expected is None or expected.period_s < min_period_s:
                continue
            window = float(window_s(expected.period_s))
            if not window > 0:
                continue
            if expected.next_s + expected.tolerance_s <= now_s or expected.next_s > now_s + window:
                continue
            result[kind] = (expected.index, min(expected.next_s + expected.tolerance_s, now_s + window))
        return result

    def wait(self, pending: dict[str, tuple[int, float]]) -> dict[str, bool]:
        """Wait until each device in ``pending`` has a sample newer than its index, or its give-up time.

        Parameters
        ----------
        pending
            Kind to (index, give-up ``perf_counter`` seconds), as :meth:`due` gives.

        Returns
        -------
        dict
            Kind to whether its new sample arrived.
        """
        arrived = {kind: False for kind in pending}
        with self._condition:
            while True:
                now_s = time.perf_counter()
                waiting_until = []
                for kind, (index, give_up_s) in pending.items():
                    if self._index[kind] > index:
                        arrived[kind] = True
                    elif give_up_s > now_s:
                        waiting_until.append(give_up_s)
                if not waiting_until:
                    return arrived
                self._condition.wait(min(waiting_until) - now_s)
