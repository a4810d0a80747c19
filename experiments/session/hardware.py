"""Hardware files (``--hardware HW.yaml``): which presenter and response device a session uses.

Example::

    presenter:
      kind: simulated          # the surface display registers its own kind
      settings: {}
    response:
      device: xid              # keypad | xid | keyboard
      port: /dev/ttyUSB0       # xid
      # vendor_id: 0x05a4      # keypad (or path: /dev/hidraw3)
      # product_id: 0x9759
    calibration_id: booth-2026-12-01

Read by the one reader and validated like protocols (:data:`HARDWARE`): one
line with file, line, column and field.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

from surfacedisplay.config.limits import YAML_LIMITS
from surfacedisplay.config.reader import Document, load_yaml
from surfacedisplay.config.spec import AnyOf, AnyValue, Field, Int, Obj, Str

#: The limits of a hardware file (bytes, nodes, depth).
HARDWARE_LIMITS = YAML_LIMITS

_USB_ID = AnyOf([Int(0, 0xFFFF), Str(pattern=r"0[xX][0-9a-fA-F]{1,4}")])

#: The ``presenter`` section: which presenter kind, and its settings.
PRESENTER = Obj({"kind": Field(Str(pattern=r"[a-z_][a-z0-9_]{0,39}"), required=True),
                 "settings": Field(AnyValue(), default={})},
                description="the presenter (a kind registered by a package) and its settings")

#: The ``response`` section: the response device and where it is.
RESPONSE = Obj(
    {
        "device": Field(Str(enum=["keypad", "xid", "keyboard"]), required=True),
        "vendor_id": Field(_USB_ID, description="USB vendor ID (keypad), 0x05a4 or 1444"),
        "product_id": Field(_USB_ID, description="USB product ID (keypad)"),
        "path": Field(Str(max_length=4096), description="hidraw path (keypad)"),
        "port": Field(Str(max_length=4096), description="serial port (xid)"),
    },
    description="the response device",
)

#: The fields of a session hardware file (a larger lab file can include them).
HARDWARE_FIELDS = {
    "presenter": Field(PRESENTER, required=True),
    "response": Field(RESPONSE, required=True),
    "calibration_id": Field(Str(max_length=200)),
}

#: The schema of a session hardware file.
HARDWARE = Obj(HARDWARE_FIELDS, description="SurfaceDisplay hardware set-up")


@dataclass(frozen=True)
class Hardware:
    """A loaded hardware file."""

    presenter_kind: str
    presenter_settings: dict[str, Any]
    response: dict[str, Any]
    calibration_id: str | None


def load_hardware(path: str | Path) -> Hardware:
    """Read and validate a hardware file.

    Raises
    ------
    ConfigError
        One line with the file position of the problem (exit code 2).
    """
    document = load_yaml(path, HARDWARE, limits=HARDWARE_LIMITS, empty="the hardware file is empty")
    return build_hardware(document)


def build_hardware(document: Document, at: tuple[str | int, ...] = ()) -> Hardware:
    """The :class:`Hardware` of a checked document whose :data:`HARDWARE_FIELDS` are at ``at``.

    Raises
    ------
    ConfigError
        For a USB ID out of range, at its position.
    """
    data = document.data
    for part in at:
        data = data[part]
    response = dict(data["response"])
    for key in ("vendor_id", "product_id"):
        value = response.get(key)
        if value is None:
            continue
        try:
            number = int(str(value), 0)
        except ValueError:
            number = -1
        if not 0 <= number <= 0xFFFF:
            raise document.error(at + ("response", key), f"expected a USB ID 0..0xffff, got {value!r}")
        response[key] = number
    return Hardware(data["presenter"]["kind"], dict(data["presenter"]["settings"] or {}), response,
                    data.get("calibration_id"))
