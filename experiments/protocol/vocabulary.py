"""Fixed vocabularies of protocols: booth sources and the key names of each response device."""

from __future__ import annotations

from surfacedisplay.lighting.booth import BOOTH_SOURCE_NAMES

#: Sources of the light booth a block (or a factor) can switch to: the core's vocabulary
#: (:data:`surfacedisplay.lighting.booth.BOOTH_SOURCE_NAMES`), the sources the booth model renders.
BOOTH_SOURCES = tuple(BOOTH_SOURCE_NAMES)

#: Keys of a USB HID numeric keypad (usages 0x54-0x63, in usage order).
KEYPAD_KEYS = ("/", "*", "-", "+", "enter", "1", "2", "3", "4", "5", "6", "7", "8", "9", "0", ".")

#: Keys of a Cedrus XID response pad: the key number of its 6-byte packets.
XID_KEYS = ("0", "1", "2", "3", "4", "5", "6", "7")

#: Keys of the glfw keyboard fallback (lower-case glfw names).
KEYBOARD_KEYS = (
    tuple("abcdefghijklmnopqrstuvwxyz")
    + tuple("0123456789")
    + tuple(f"kp_{d}" for d in "0123456789")
    + ("kp_enter", "kp_add", "kp_subtract", "kp_multiply", "kp_divide", "kp_decimal")
    + ("left", "right", "up", "down", "enter", "space", "escape", "tab", "backspace")
    + tuple(f"f{n}" for n in range(1, 13))
)

DEVICE_KEYS = {"keypad": KEYPAD_KEYS, "xid": XID_KEYS, "keyboard": KEYBOARD_KEYS}

#: Actions every protocol may map besides its task's own.
ENGINE_ACTIONS = ("abort", "continue")
