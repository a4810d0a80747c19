"""The glfw keyboard as a fallback response device.

:class:`GlfwKeyboard` installs a key callback on the experiment's glfw
window and turns presses and releases into
:class:`~surfacedisplay.devices.key_event.KeyEvent` with lower-case glfw key
names (``left``, ``enter``, ``kp_4``, ``a``, ``f1``, ...), stamped with
``time.perf_counter_ns`` in the callback. glfw is imported only when a
keyboard is made (or a module with glfw's names is passed in, as the tests
do with a stand-in that calls the callback).
"""

from __future__ import annotations

import time
from collections import deque
from typing import Any, Protocol

from surfacedisplay.devices.key_event import KeyEvent

_SPECIAL = {
    "KEY_LEFT": "left", "KEY_RIGHT": "right", "KEY_UP": "up", "KEY_DOWN": "down",
    "KEY_ENTER": "enter", "KEY_SPACE": "space", "KEY_ESCAPE": "escape", "KEY_TAB": "tab",
    "KEY_BACKSPACE": "backspace", "KEY_KP_ENTER": "kp_enter", "KEY_KP_ADD": "kp_add",
    "KEY_KP_SUBTRACT": "kp_subtract", "KEY_KP_MULTIPLY": "kp_multiply", "KEY_KP_DIVIDE": "kp_divide",
    "KEY_KP_DECIMAL": "kp_decimal",
}


class GlfwKeys(Protocol):
    """What the keyboard uses of glfw: the module itself, or a stand-in with its names.

    :func:`key_names` also reads its ``KEY_*`` constants.
    """

    PRESS: int
    RELEASE: int

    def set_key_callback(self, window: Any, callback: Any, /) -> object:
        """Install the window's key callback, or remove it with None (``Any``: glfw's stub leaves None out)."""

    def wait_events_timeout(self, timeout: float, /) -> None:
        """Process window events, waiting at most ``timeout`` seconds for one."""

    def poll_events(self) -> None:
        """Process the pending window events."""


def key_names(glfw_module: object) -> dict[int, str]:
    """glfw key codes to the names protocols use."""
    names: dict[int, str] = {}
    for attribute, name in _SPECIAL.items():
        names[int(getattr(glfw_module, attribute))] = name
    for letter in "ABCDEFGHIJKLMNOPQRSTUVWXYZ":
        names[int(getattr(glfw_module, f"KEY_{letter}"))] = letter.lower()
    for digit in "0123456789":
        names[int(getattr(glfw_module, f"KEY_{digit}"))] = digit
        names[int(getattr(glfw_module, f"KEY_KP_{digit}"))] = f"kp_{digit}"
    for number in range(1, 13):
        names[int(getattr(glfw_module, f"KEY_F{number}"))] = f"f{number}"
    return names


class GlfwKeyboard:
    """Key presses on a glfw window.

    Parameters
    ----------
    window
        The glfw window that has the keyboard focus.
    glfw_module
        The glfw module (imported when omitted).
    name
        Device name used in events and logs.
    """

    def __init__(self, window: object, glfw_module: GlfwKeys | None = None, name: str = "keyboard") -> None:
        glfw: GlfwKeys
        if glfw_module is None:
            import glfw  # noqa: PLC0415 - optional heavy dependency (glfw)
        else:
            glfw = glfw_module
        self._glfw = glfw
        self._window = window
        self.name = name
        self._names = key_names(glfw)
        self._pending: deque[KeyEvent] = deque()
        self._press = int(glfw.PRESS)
        self._release = int(glfw.RELEASE)
        glfw.set_key_callback(window, self._on_key)

    def _on_key(self, window: object, key: int, scancode: int, action: int, mods: int) -> None:
        now = time.perf_counter_ns()
        if action not in (self._press, self._release):
            return  # auto-repeat
        name = self._names.get(int(key))
        if name is not None:
            self._pending.append(KeyEvent(name, action == self._press, now, None, self.name))

    def poll(self, timeout_s: float = 0.0) -> KeyEvent | None:
        """The next key event, processing window events for at most ``timeout_s``."""
        if not self._pending:
            if timeout_s > 0:
                self._glfw.wait_events_timeout(timeout_s)
            else:
                self._glfw.poll_events()
        return self._pending.popleft() if self._pending else None

    def reset_timer(self) -> None:
        """A keyboard has no clock of its own; nothing to reset."""

    def describe(self) -> dict[str, Any]:
        """What the session records about the device."""
        return {"kind": "glfw_keyboard", "name": self.name}

    def close(self) -> None:
        """Remove the key callback."""
        self._glfw.set_key_callback(self._window, None)
