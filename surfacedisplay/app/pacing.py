"""Frame pacing: refresh deadlines, dropped frames, and the late latch.

The display refreshes every ``V = 1 / refresh_hz`` seconds. A frame whose
swap comes ``k·V`` after the previous one (rounded to whole refreshes) left
the previous frame on the screen for ``k`` refreshes: ``k − 1`` refreshes had
no new frame, and each counts as a *dropped frame*. Where the monitor does not
report its rate (Xvfb reports 0) :data:`DEFAULT_REFRESH_HZ` is assumed.

Late latch (optional): a frame takes its sensor snapshot as late as it can
while still making the next refresh, i.e. at ``next_deadline − R − margin``
with ``R`` a high percentile of the recent latch-to-swap durations. When the
renderer is faster than the refresh this cuts the age of the samples a frame
shows by the idle part of the refresh period; when it is slower, or that
moment has passed, there is nothing to wait for and the frame latches at once.

Sample-synchronised latch (optional, for a loop that runs as fast as it
renders): a frame whose latch would come shortly before a slow device's next
sample waits for that sample (:mod:`surfacedisplay.app.arrivals`) instead of
showing it one frame later. With ``L`` the latch-to-swap time, a sample due
``w`` after the previous swap is, without a wait, latched by the next frame
at age ``L − w``; waiting for it latches it at once but delays that frame,
and every device, by ``w`` — a cost paid once per period ``P`` of that
device. :meth:`FramePacer.sync_window_s` therefore waits for samples due
within ``L / 2`` (every slow sample is then latched at most half a frame time
after its arrival, about half of them at once, for at most half a frame of
waiting), and within up to ``L`` where the device is so slow that the wait
costs at most :data:`SYNC_COST_FRACTION` of its period (a 5 Hz spectrometer:
one frame in 200 ms). Waiting longer than ``L`` never pays.
Devices faster than :data:`SYNC_MIN_PERIOD_S` are fresh at any latch and are
never waited for.
"""

from __future__ import annotations

import math
from collections import deque

import numpy as np

#: Refresh rate assumed when the monitor reports none (Xvfb), Hz.
DEFAULT_REFRESH_HZ = 60.0
#: Percentile of the recent latch-to-swap durations the late latch plans for.
LATE_LATCH_PERCENTILE = 90.0
#: Frames of history the late latch plans from.
HISTORY_FRAMES = 30
#: Devices whose period is shorter than this are never waited for by the sample-synchronised latch, s.
SYNC_MIN_PERIOD_S = 0.005
#: The sample-synchronised latch waits at least up to this fraction of the median latch-to-swap time ...
SYNC_WINDOW_FRACTION = 0.5
#: ... and up to the whole latch-to-swap time where that is at most this fraction of the device's period.
SYNC_COST_FRACTION = 0.05


class FramePacer:
    """Count dropped frames and, optionally, schedule the late latch.

    Parameters
    ----------
    refresh_hz
        The display's refresh rate; ``DEFAULT_REFRESH_HZ`` when 0 or None.
    late_latch
        Delay each frame's latch to just before the next refresh deadline.
    margin_s
        Safety margin of the late latch, seconds.
    sync_latch
        Let frames wait (at most :meth:`sync_window_s`) for a slow device's
        sample that is about to arrive; not with ``late_latch``.
    """

    def __init__(
        self,
        refresh_hz: float | None,
        *,
        late_latch: bool = False,
        margin_s: float = 0.002,
        sync_latch: bool = False,
    ) -> None:
        if late_latch and sync_latch:
            raise ValueError("frame pacer: choose the late latch or the sample-synchronised latch, not both")
        rate = float(refresh_hz or 0.0)
        if not math.isfinite(rate) or rate < 0:
            raise ValueError(f"frame pacer: refresh rate must be a non-negative number, got {refresh_hz}")
        self.refresh_hz = rate if rate > 0 else DEFAULT_REFRESH_HZ
        self.refresh_assumed = rate <= 0
        self.period_s = 1.0 / self.refresh_hz
        self.late_latch = bool(late_latch)
        self.margin_s = float(margin_s)
        self.sync_latch = bool(sync_latch)
        self._last_swap_s: float | None = None
        self._durations: deque[float] = deque(maxlen=HISTORY_FRAMES)
        self.dropped_frames = 0
        self.frames = 0

    def latch_delay_s(self, now_s: float) -> float:
        """How long to wait before latching the next frame (0 without the late latch).

        Parameters
        ----------
        now_s
            The current time, seconds (``time.perf_counter()``).
        """
        if not self.late_latch or self._last_swap_s is None or len(self._durations) < 3:
            return 0.0
        budget = float(np.percentile(np.asarray(self._durations), LATE_LATCH_PERCENTILE)) + self.margin_s
        if budget >= self.period_s:
            return 0.0
        latch_at = self._last_swap_s + self.period_s - budget
        return max(0.0, latch_at - now_s)

    def sync_window_s(self, period_s: float) -> float:
        """The longest wait of the sample-synchronised latch for a device of period ``period_s``.

        0 when the latch is off or before 3 frames; otherwise

        ``min(L, max(SYNC_WINDOW_FRACTION · L, SYNC_COST_FRACTION · period_s))``
        with ``L`` the median recent latch-to-swap time (module docstring).
        """
        if not self.sync_latch or len(self._durations) < 3:
            return 0.0
        latch_to_swap_s = float(np.median(np.asarray(self._durations)))
        return min(latch_to_swap_s, max(SYNC_WINDOW_FRACTION * latch_to_swap_s, SYNC_COST_FRACTION * float(period_s)))

    def on_swap(self, latch_s: float, swap_end_s: float) -> int:
        """Record a frame; return how many refreshes it dropped.

        Parameters
        ----------
        latch_s
            When the frame took its sensor snapshot, seconds.
        swap_end_s
            When its swap returned, seconds.

        Returns
        -------
        int
            Refreshes since the previous frame with no new frame (0 for the first).
        """
        dropped = 0
        if self._last_swap_s is not None:
            refreshes = int(round((swap_end_s - self._last_swap_s) / self.period_s))
            dropped = max(0, refreshes - 1)
        self._durations.append(max(0.0, swap_end_s - latch_s))
        self._last_swap_s = swap_end_s
        self.dropped_frames += dropped
        self.frames += 1
        return dropped
