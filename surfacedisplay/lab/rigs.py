"""Measurement rigs: a display with a PR-655 in front of it.

:class:`SimulatedRig`
    The simulated panel measured by the PR-655 twin, read by the real
    driver over the twin's pseudo-terminal (so calibration runs the same
    code path as with the instrument).
:class:`InstrumentRig`
    A real PR-655/PR-670 on a serial port and a full-screen patch window on
    the display; view changes are asked of the operator (the display is
    turned on its stand, as in the paper's goniometric measurements).
"""

from __future__ import annotations

import abc
import math
import sys
import time
from collections.abc import Callable
from typing import Any, Protocol, Self

import numpy as np

from surfacedisplay.devices.pr655 import PR655
from surfacedisplay.errors import DeviceError
from surfacedisplay.lab.pr655_twin import InstrumentNoise, PR655Twin, TwinRoom
from surfacedisplay.lab.simulated_panel import SimulatedPanel


class PatchDisplay(Protocol):
    """Something that shows a full-screen patch."""

    bits: int

    def show(self, drive: tuple[float, float, float]) -> None:
        """Show normalised drive levels."""

    def close(self) -> None:
        """Release the display."""


class _PR655Rig(abc.ABC):
    """What both rigs share: the PR-655 driver's measurement, and closing the driver before the display."""

    driver: PR655

    def measure(self) -> tuple[np.ndarray, int]:
        """One M5 measurement: XYZ from the spectrum and its stamp."""
        measurement = self.driver.measure_spectrum()
        return measurement.xyz, measurement.t_ns

    @abc.abstractmethod
    def _close_display(self) -> None:
        """Release what shows the patches."""

    def close(self) -> None:
        """Close the driver, then the display (the twin or the window)."""
        try:
            self.driver.close()
        finally:
            self._close_display()

    def __enter__(self) -> Self:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


class SimulatedRig(_PR655Rig):
    """The simulated display and the PR-655 twin behind the real driver.

    Parameters
    ----------
    panel
        The simulated panel; :meth:`SimulatedPanel.default` when None.
    noise
        Instrument noise of the twin.
    room
        Booth lights for flare (None: a dark room, as for calibration).
    exposure_ms
        Fixed exposure sent with ``SE`` (a fast simulated exposure by default).
    seed
        Seed of the twin's noise.
    model
        ``"PR-655"`` or ``"PR-670"``.
    """

    def __init__(
        self,
        panel: SimulatedPanel | None = None,
        *,
        noise: InstrumentNoise | None = None,
        room: TwinRoom | None = None,
        exposure_ms: int = 5,
        seed: int = 0,
        model: str = "PR-655",
    ) -> None:
        self.panel = panel if panel is not None else SimulatedPanel.default()
        self.twin = PR655Twin(self.panel, model=model, noise=noise, room=room, seed=seed).start()
        try:
            self.driver = PR655(self.twin.path, measurement_overhead_s=5.0).open()
            self.driver.set_exposure_ms(exposure_ms)
        except DeviceError:
            self.twin.close()
            raise
        self.description = f"simulated {self.driver.model} on {self.twin.path}"
        self.input_bits = int(self.panel.input_bits)

    def set_view(self, theta_rad: float, phi_rad: float) -> None:
        """Move the simulated instrument."""
        self.twin.set_view(theta_rad, phi_rad)

    def show(self, drive: tuple[float, float, float]) -> None:
        """Show a patch on the simulated panel."""
        self.twin.show(np.asarray(drive, dtype=float))

    def instrument_info(self) -> dict[str, Any]:
        """What measured, for the calibration file."""
        return {
            "kind": "simulated",
            "model": self.driver.model,
            "port": self.twin.path,
            "exposure_ms": self.driver.exposure_ms,
            "panel_primaries": "colour.MSDS_DISPLAY_PRIMARIES['Apple Studio Display']",
        }

    def _close_display(self) -> None:
        self.twin.close()


class InstrumentRig(_PR655Rig):
    """A real PR-655/PR-670 and a patch window.

    Parameters
    ----------
    port
        Serial device of the instrument (``/dev/ttyACM0``).
    display
        The full-screen patch display.
    exposure_ms
        Exposure (0: adaptive).
    settle_s
        Wait after a patch change before measuring (LCD response and backlight).
    prompt
        Asks the operator to move the instrument; returns when done.
    """

    def __init__(
        self,
        port: str,
        display: PatchDisplay,
        *,
        exposure_ms: int = 0,
        settle_s: float = 1.0,
        prompt: Callable[[str], object] | None = None,
    ) -> None:
        self.display = display
        self.settle_s = settle_s
        self.prompt = prompt or _ask_operator
        self.driver = PR655(port).open()
        self.driver.set_exposure_ms(exposure_ms)
        self.description = f"{self.driver.model} on {port}"
        self.input_bits = int(display.bits)
        self._port = port

    def set_view(self, theta_rad: float, phi_rad: float) -> None:
        """Ask the operator to place the instrument at the view."""
        if theta_rad == 0.0:
            text = "Place the instrument on the screen normal (0°)"
        else:
            orientation = "landscape" if abs(math.sin(phi_rad)) < 0.5 else "portrait"
            sign = 1 if (math.cos(phi_rad) > 0.5 or math.sin(phi_rad) > 0.5) else -1
            text = f"Turn the display to {sign * math.degrees(theta_rad):+.0f}° in {orientation}"
        self.prompt(f"{text}, then press Enter")

    def show(self, drive: tuple[float, float, float]) -> None:
        """Show a patch and wait for it to settle."""
        self.display.show(drive)
        time.sleep(self.settle_s)

    def instrument_info(self) -> dict[str, Any]:
        """What measured, for the calibration file."""
        return {"kind": "pr655", "model": self.driver.model, "port": self._port, "exposure_ms": self.driver.exposure_ms}

    def _close_display(self) -> None:
        self.display.close()


def _ask_operator(text: str) -> None:
    print(text, file=sys.stderr, flush=True)
    sys.stdin.readline()
