"""Fixtures shared by the engine's tests: a simulated subject pressing the keys of a device twin."""

from __future__ import annotations

import threading
import time
from collections.abc import Callable

import pytest

#: How often a simulated subject looks for a new trial, s.
_LOOK_S = 0.001


@pytest.fixture
def simulated_subject():
    """``start(events, act, delay_s)``: a subject in its own thread who, each time the count
    ``events()`` grows (a new trial shown, the pad's clock reset), waits ``delay_s`` and calls
    ``act(count)``; every subject started stops when the test ends."""
    running: list[tuple[threading.Event, threading.Thread]] = []

    def start(events: Callable[[], int], act: Callable[[int], None], delay_s: float) -> None:
        stop = threading.Event()

        def respond() -> None:
            seen = 0
            while not stop.is_set():
                count = events()
                if count > seen:
                    seen = count
                    time.sleep(delay_s)
                    act(count)
                time.sleep(_LOOK_S)

        thread = threading.Thread(target=respond, daemon=True)
        thread.start()
        running.append((stop, thread))

    yield start
    for stop, thread in running:
        stop.set()
        thread.join(timeout=5)
