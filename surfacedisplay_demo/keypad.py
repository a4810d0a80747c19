"""A simulated observer on the keypad: its key presses travel as HID reports through the real driver.

:class:`KeypadObserver` is a :class:`~experiments.responses.base.ResponseSource`.
At every poll of an open response window it asks its policy (the task's
model observer through the protocol's key map,
:func:`experiments.responses.simulated.task_observer`) for a key, taps that
key on the keypad twin (:class:`surfacedisplay.devices.hid_keypad.SimulatedHidKeypad`:
USB HID boot-protocol reports) and reads it back with the real driver
(:class:`~surfacedisplay.devices.hid_keypad.HidKeypad`, polling inline)
behind the same :class:`~experiments.responses.devices.KeyDeviceSource` a
real keypad uses. So a simulated session exercises the report parsing,
release filtering and pre-swap flushing of the real response path. Response
times are the real (sub-millisecond) delays of that path.
"""

from __future__ import annotations

from typing import Any

from experiments.responses.base import Query, Response
from experiments.responses.devices import KeyDeviceSource
from experiments.responses.simulated import Policy
from surfacedisplay.devices.hid_keypad import HidKeypad, SimulatedHidKeypad


class KeypadObserver:
    """A policy pressing keys on the HID keypad twin (see the module docstring).

    Parameters
    ----------
    policy
        ``policy(query) -> key | (key, rt_s) | None``.
    """

    name = "keypad"
    #: A poll that returns nothing means the policy has no answer (the runner does not wait).
    answers_at_once = True

    def __init__(self, policy: Policy) -> None:
        self.policy = policy
        self.twin = SimulatedHidKeypad()
        self.driver = HidKeypad(self.twin, name="keypad", threaded=False)
        self.source = KeyDeviceSource(self.driver)
        self._query: Query | None = None
        self.presses = 0

    def attach_log(self, log: Any) -> None:
        """Pass the session's device log to the keypad source."""
        self.source.attach_log(log)

    def arm(self, swap_time_ns: int, query: Query) -> None:
        """Open a response window (the driver flushes what came before)."""
        self._query = query
        self.source.arm(swap_time_ns, query)

    def poll(self, timeout_s: float) -> Response | None:
        """Ask the policy, tap its key on the twin, and read the press back through the driver."""
        if self._query is None:
            return None
        answer = self.policy(self._query)
        if answer is None:
            return None
        key = answer if isinstance(answer, str) else answer[0]
        self.twin.tap(str(key))
        self.presses += 1
        return self.source.poll(max(float(timeout_s), 0.05))

    def describe(self) -> dict[str, Any]:
        """The device as the session records it."""
        return {**self.source.describe(), "twin": "SimulatedHidKeypad", "observer": "simulated"}

    def close(self) -> None:
        """Close the driver and the twin."""
        self.source.close()
