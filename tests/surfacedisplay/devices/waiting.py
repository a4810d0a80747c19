"""Waiting in the device tests: one timeout for a driver against its twin, one wait that fails the test."""

from __future__ import annotations

from collections.abc import Callable

from surfacedisplay.devices.base import poll_until

#: How long a device test waits for its twin's traffic before it fails, s (generous: CI machines are loaded).
TIMEOUT_S = 15.0


def wait_until(predicate: Callable[[], bool], timeout_s: float = TIMEOUT_S) -> None:
    """Fail the test unless ``predicate`` holds within ``timeout_s``."""
    assert poll_until(predicate, timeout_s), "condition not reached in time"
