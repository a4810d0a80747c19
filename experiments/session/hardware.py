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

Validated like protocols: one line with file, line, column and field.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

from surfacedisplay.config.errors import ConfigError
from surfacedisplay.config.nodes import Shared, Where, compose
from surfacedisplay.config.spec import AnyOf, AnyValue, Field, Int, Obj, Str


_USB_ID = AnyOf([Int(0, 0xFFFF), Str(pattern=r"0[xX][0-9a-fA-F]{1,4}")])


HARDWARE = Obj(
    {
        "presenter": Field(Obj({"kind": Field(Str(pattern=r"[a-z_][a-z0-9_]{0,39}"), required=True),
                                "settings": Field(AnyValue(), default={})}), required=True),
        "response": Field(
            Obj(
                {
                    "device": Field(Str(enum=["keypad", "xid", "keyboard"]), required=True),
                    "vendor_id": Field(_USB_ID, description="USB vendor ID (keypad), 0x05a4 or 1444"),
                    "product_id": Field(_USB_ID, description="USB product ID (keypad)"),
                    "path": Field(Str(max_length=4096), description="hidraw path (keypad)"),
                    "port": Field(Str(max_length=4096), description="serial port (xid)"),
                }
            ),
            required=True,
        ),
        "calibration_id": Field(Str(max_length=200)),
    },
    description="SurfaceDisplay hardware set-up",
)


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
    shown = str(path)
    try:
        text = Path(path).read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as error:
        raise ConfigError(shown, 0, 0, "", f"cannot read hardware file: {error}") from None
    node = compose(text, shown)
    if node is None:
        raise ConfigError(shown, 1, 1, "", "the hardware file is empty")
    top = Where(shown, (), node, Shared())
    data = HARDWARE.check(top)
    for key in ("vendor_id", "product_id"):
        value = data["response"].get(key)
        if value is None:
            continue
        try:
            number = int(str(value), 0)
        except ValueError:
            number = -1
        if not 0 <= number <= 0xFFFF:
            raise top.at(("response", key)).error(f"expected a USB ID 0..0xffff, got {value!r}")
        data["response"][key] = number
    return Hardware(data["presenter"]["kind"], dict(data["presenter"]["settings"] or {}), dict(data["response"]),
                    data.get("calibration_id"))
