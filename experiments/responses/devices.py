"""Response sources over the device drivers of :mod:`surfacedisplay.devices`.

:data:`RESPONSE_DEVICES` holds the opener of every ``response.device`` a
hardware file may name: ``opener(settings, window) -> KeyDeviceSource``.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any

from experiments.responses.base import Query, Response
from surfacedisplay.devices.hid_keypad import HidKeypad
from surfacedisplay.devices.keyboard import GlfwKeyboard
from surfacedisplay.devices.xid import XidPad
from surfacedisplay.errors import DeviceError, InputError
from surfacedisplay.registry import Registry


class KeyDeviceSource:
    """Presses from a key driver (HID keypad, XID pad, glfw keyboard).

    Parameters
    ----------
    driver
        Anything with ``poll(timeout_s) -> KeyEvent | None``, ``reset_timer()``,
        ``describe()`` and ``close()``.
    log
        Optional ``log(device, message)`` callable for the device log.
    """

    def __init__(self, driver: Any, log: Any = None) -> None:
        self.driver = driver
        self.name = getattr(driver, "name", "device")
        self._log = log
        self._armed_at_ns = 0
        self._connected = True

    def attach_log(self, log: Any) -> None:
        """Send device-log lines to ``log(device, message)`` (the session store's device log)."""
        self._log = log
        if log is not None:
            log(self.name, f"opened: {self.driver.describe()}")

    def _watch_connection(self) -> None:
        connected = bool(getattr(self.driver, "connected", True))
        if connected != self._connected:
            self._connected = connected
            if self._log is not None:
                self._log(self.name, "reconnected" if connected else "disconnected")

    def arm(self, swap_time_ns: int, query: Query) -> None:
        """Reset the device timer and drop every event already buffered.

        ``arm`` runs right after the swap, so whatever the driver holds then was
        pressed before the stimulus (or within the microseconds since).
        """
        self.driver.reset_timer()
        self._armed_at_ns = swap_time_ns
        while (event := self.driver.poll(0.0)) is not None:
            if event.pressed and self._log is not None:
                self._log(self.name, f"press of {event.key!r} before the swap ignored")

    def poll(self, timeout_s: float) -> Response | None:
        """The next press after the swap (releases are skipped)."""
        event = self.driver.poll(timeout_s)
        while event is not None and (not event.pressed or event.host_time_ns < self._armed_at_ns):
            event = self.driver.poll(0.0)
        self._watch_connection()
        if event is None:
            return None
        return Response(event.key, event.host_time_ns, event.device_time_ns, event.device)

    def describe(self) -> dict[str, Any]:
        """The driver's description."""
        return dict(self.driver.describe())

    def close(self) -> None:
        """Close the driver."""
        self.driver.close()


#: ``opener(settings, window) -> KeyDeviceSource`` by the device name of hardware files and protocols.
RESPONSE_DEVICES: Registry[Callable[[Mapping[str, Any], Any], KeyDeviceSource]] = Registry("response device")


def _integer(value: Any) -> int | None:
    """A USB id written as a number or a string (``0x05f3``)."""
    return None if value is None else int(str(value), 0)


@RESPONSE_DEVICES.register("keypad")
def _open_keypad(settings: Mapping[str, Any], window: Any) -> KeyDeviceSource:
    """USB HID numeric keypad (by vendor_id and product_id, or path)."""
    return KeyDeviceSource(HidKeypad.open(_integer(settings.get("vendor_id")), _integer(settings.get("product_id")),
                                          settings.get("path")))


@RESPONSE_DEVICES.register("xid")
def _open_xid(settings: Mapping[str, Any], window: Any) -> KeyDeviceSource:
    """Cedrus XID response pad on a serial port."""
    if "port" not in settings:
        raise InputError("hardware: an xid device needs 'port' (for example /dev/ttyUSB0)")
    return KeyDeviceSource(XidPad(str(settings["port"])))


@RESPONSE_DEVICES.register("keyboard")
def _open_keyboard(settings: Mapping[str, Any], window: Any) -> KeyDeviceSource:
    """The keyboard of the presenter's glfw window (a fallback)."""
    if window is None:
        raise DeviceError("the keyboard needs a display window; this presenter has none")
    return KeyDeviceSource(GlfwKeyboard(window))


def open_device(kind: str, settings: Mapping[str, Any], window: Any = None) -> KeyDeviceSource:
    """Open a real response device described in a hardware file.

    Parameters
    ----------
    kind
        A name in :data:`RESPONSE_DEVICES`: ``keypad`` (``vendor_id``,
        ``product_id`` or ``path``), ``xid`` (``port``) or ``keyboard`` (needs
        the presenter's glfw ``window``).
    settings
        The device's settings.
    window
        The glfw window for the keyboard.

    Raises
    ------
    InputError
        For an unknown kind or missing settings.
    DeviceError
        When the device cannot be opened.
    """
    return RESPONSE_DEVICES.get(kind)(settings, window)
