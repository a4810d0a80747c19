"""Driver for the PhotoResearch PR-655 / PR-670 spectroradiometer over pyserial.

The wire protocol (remote mode of the instrument's USB serial port):

* ``PHOTO`` (no terminator) enters remote mode; the instrument answers
  ``" REMOTE MODE"``. Every other command ends with CR (``\\r``); ``Q``
  leaves remote mode (sent on close).
* Every answer starts with a status code (``0000`` for success, negative for
  a failure) and lines end with CR LF. A failed command answers only its
  status line.
* ``M5`` measures and returns the spectrum: ``status,units,peak_nm,
  integrated_radiance,integrated_photon_radiance`` then one ``wavelength,
  value`` line per sample (380–780 nm every 4 nm on the PR-655, 2 nm on the
  PR-670), spectral radiance in W sr⁻¹ m⁻² nm⁻¹.
* ``M2`` measures and returns ``status,units,X,Y,Z`` (Y in cd/m²).
* ``SE<ms>`` sets the exposure in milliseconds (0: adaptive); ``D111``
  answers ``status,<model>``.

Status codes become typed errors: −1 :class:`LightNotConstantError`, −8
:class:`WeakLightError`, −1000 :class:`IllegalCommandError`, others
:class:`PR655Error`. The driver flushes the input before each command (stray
bytes are dropped), skips unparseable lines before a status line (garbage),
retries a measurement whose data lines arrive garbled, scales its timeouts with
the exposure, retries a failed handshake and turns a lost port (the cable
pulled mid-measurement) into a :class:`DeviceError`; :meth:`PR655.reconnect`
opens it again. Every measurement is stamped with :func:`time.perf_counter_ns`
on arrival of its last line.

Only the port named is opened; nothing else is reached.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

import numpy as np
import serial

from surfacedisplay.devices.base import close_quietly
from surfacedisplay.errors import DeviceError
from surfacedisplay.spectral.radiometry import radiance_to_xyz

#: Wavelength sampling (start, end, step) in nm of each supported model.
MODEL_SAMPLING_NM: dict[str, tuple[float, float, float]] = {
    "PR-655": (380.0, 780.0, 4.0),
    "PR-670": (380.0, 780.0, 2.0),
}
#: Texts of the status codes the driver knows.
STATUS_TEXT: dict[int, str] = {
    -1: "light source not constant",
    -8: "weak light",
    -1000: "illegal command",
}
REMOTE_MODE_REPLY = b"REMOTE MODE"


class PR655Error(DeviceError):
    """The instrument answered a failure status.

    Attributes
    ----------
    code : int
        The status code.
    command : str
        The command that failed.
    """

    def __init__(self, message: str, *, code: int, command: str) -> None:
        super().__init__(message)
        self.code = code
        self.command = command


class LightNotConstantError(PR655Error):
    """Status −1: the light changed during the measurement (flicker, movement)."""


class WeakLightError(PR655Error):
    """Status −8: too little light for a measurement."""


class IllegalCommandError(PR655Error):
    """Status −1000: the instrument did not understand the command."""


_ERROR_CLASSES: dict[int, type[PR655Error]] = {
    -1: LightNotConstantError,
    -8: WeakLightError,
    -1000: IllegalCommandError,
}


def error_for_status(code: int, command: str, port: str) -> PR655Error:
    """The typed error for a failure status.

    Parameters
    ----------
    code
        Negative status code.
    command
        Command that failed.
    port
        Port, for the message.
    """
    text = STATUS_TEXT.get(code, "instrument error")
    cls = _ERROR_CLASSES.get(code, PR655Error)
    return cls(f"PR-655 on {port}: {command} failed with status {code} ({text})", code=code, command=command)


def wavelengths_for(model: str) -> np.ndarray:
    """Sampling of a model's spectra in nm.

    Raises
    ------
    DeviceError
        For a model the driver does not know.
    """
    try:
        start, end, step = MODEL_SAMPLING_NM[model]
    except KeyError:
        known = ", ".join(MODEL_SAMPLING_NM)
        raise DeviceError(f"PR-655 driver: unknown model {model!r} (known: {known})") from None
    return np.arange(start, end + 0.5 * step, step)


def spectrum_xyz(wavelengths_nm: np.ndarray, radiance: np.ndarray) -> np.ndarray:
    """Absolute XYZ (Y in cd/m²) of a measured spectrum (colour-science integration).

    See :func:`surfacedisplay.spectral.radiometry.radiance_to_xyz`.
    """
    return radiance_to_xyz(wavelengths_nm, radiance)


def format_status(code: int) -> str:
    """A status code as the instrument writes it (``0000``, ``-0008``, ``-1000``)."""
    return f"{code:05d}" if code < 0 else f"{code:04d}"


@dataclass(frozen=True)
class SpectralMeasurement:
    """One ``M5`` measurement.

    Attributes
    ----------
    wavelengths_nm : numpy.ndarray
        (L,) sampling in nm.
    radiance : numpy.ndarray
        (L,) spectral radiance, W sr⁻¹ m⁻² nm⁻¹.
    xyz : numpy.ndarray
        (3,) absolute XYZ integrated from the spectrum (Y in cd/m²).
    t_ns : int
        :func:`time.perf_counter_ns` when the last line arrived.
    peak_nm : float
        Peak wavelength reported in the header.
    """

    wavelengths_nm: np.ndarray
    radiance: np.ndarray
    xyz: np.ndarray
    t_ns: int
    peak_nm: float

    @property
    def luminance_cd_m2(self) -> float:
        """Y of :attr:`xyz`."""
        return float(self.xyz[1])


@dataclass(frozen=True)
class TristimulusMeasurement:
    """One ``M2`` measurement: the instrument's own XYZ and its arrival stamp."""

    xyz: np.ndarray
    t_ns: int


class _Garbled(Exception):
    """A data line that does not parse (retried)."""


class PR655:
    """A PR-655 or PR-670 on a serial port.

    Parameters
    ----------
    port
        Device path (``/dev/ttyACM0``, a twin's pty path) or a pyserial URL.
    baudrate
        Line speed (the USB port ignores it; 9600 is the instrument's default).
    handshake_timeout_s
        Wait for ``REMOTE MODE`` after each ``PHOTO``.
    handshake_tries
        ``PHOTO`` attempts before giving up.
    command_timeout_s
        Wait for the answer to a command that does not measure.
    measurement_overhead_s
        Time a measurement takes besides the exposure.
    adaptive_exposure_max_s
        Longest exposure the instrument picks in adaptive mode.
    measurement_tries
        Attempts of a measurement whose data arrive garbled.
    """

    def __init__(
        self,
        port: str,
        *,
        baudrate: int = 9600,
        handshake_timeout_s: float = 2.0,
        handshake_tries: int = 3,
        command_timeout_s: float = 2.0,
        measurement_overhead_s: float = 3.0,
        adaptive_exposure_max_s: float = 6.0,
        measurement_tries: int = 2,
    ) -> None:
        if handshake_tries < 1 or measurement_tries < 1:
            raise DeviceError("PR-655 driver: tries must be at least 1")
        self.port = port
        self.baudrate = baudrate
        self.handshake_timeout_s = handshake_timeout_s
        self.handshake_tries = handshake_tries
        self.command_timeout_s = command_timeout_s
        self.measurement_overhead_s = measurement_overhead_s
        self.adaptive_exposure_max_s = adaptive_exposure_max_s
        self.measurement_tries = measurement_tries
        self.exposure_ms = 0
        self.model: str | None = None
        self.wavelengths_nm: np.ndarray | None = None
        self.garbage_lines = 0
        self.retried_measurements = 0
        self._serial: Any = None
        self._buffer = bytearray()

    # -- lifecycle ---------------------------------------------------------------------
    def open(self) -> PR655:
        """Open the port, enter remote mode and ask the model.

        Raises
        ------
        DeviceError
            When the port cannot be opened or the instrument does not answer.
        """
        self._close_port()
        try:
            self._serial = serial.serial_for_url(
                self.port, baudrate=self.baudrate, timeout=0.05, write_timeout=2.0
            )
        except (serial.SerialException, OSError, ValueError) as error:
            raise DeviceError(f"PR-655: cannot open {self.port}: {error}") from None
        self._handshake()
        fields = self._command("D111", self.command_timeout_s)
        model = fields[1].strip() if len(fields) > 1 else ""
        self.model = model
        self.wavelengths_nm = wavelengths_for(model)
        if self.exposure_ms:
            self.set_exposure_ms(self.exposure_ms)
        return self

    def close(self) -> None:
        """Leave remote mode (``Q``) and close the port; safe to call twice."""
        if self._serial is not None:
            try:
                self._write(b"Q\r")
            except DeviceError:
                pass
        self._close_port()

    def reconnect(self) -> PR655:
        """Open the port again after an unplug (same settings, same exposure)."""
        return self.open()

    def __enter__(self) -> PR655:
        return self.open()

    def __exit__(self, *exc: object) -> None:
        self.close()

    # -- commands ------------------------------------------------------------------------
    def set_exposure_ms(self, exposure_ms: int) -> None:
        """Set a fixed exposure (``SE``), 0 for adaptive."""
        exposure_ms = int(exposure_ms)
        if exposure_ms < 0:
            raise DeviceError(f"PR-655: exposure must be ≥ 0 ms, got {exposure_ms}")
        self._command(f"SE{exposure_ms}", self.command_timeout_s)
        self.exposure_ms = exposure_ms

    def send_command(self, command: str, timeout_s: float | None = None) -> list[str]:
        """Send any command and return the fields of its status line.

        Raises
        ------
        PR655Error
            On a failure status (for example −1000 for an unknown command).
        """
        return self._command(command, self.command_timeout_s if timeout_s is None else timeout_s)

    def measurement_timeout_s(self) -> float:
        """How long a measurement may take with the current exposure."""
        exposure_s = self.adaptive_exposure_max_s if self.exposure_ms == 0 else self.exposure_ms / 1000.0
        # A measurement exposes the light and the dark reference.
        return self.measurement_overhead_s + 2.0 * exposure_s

    def measure_spectrum(self) -> SpectralMeasurement:
        """Measure (``M5``) and read the spectrum.

        Raises
        ------
        PR655Error
            On a failure status (typed by code).
        DeviceError
            On a timeout, a lost port, or data garbled on every try.
        """
        last_error = ""
        for attempt in range(self.measurement_tries):
            if attempt:
                self.retried_measurements += 1
            try:
                return self._measure_spectrum_once()
            except _Garbled as error:
                last_error = str(error)
        raise DeviceError(f"PR-655 on {self.port}: M5 data garbled on {self.measurement_tries} tries ({last_error})")

    def measure_xyz(self) -> TristimulusMeasurement:
        """Measure (``M2``) and read the instrument's XYZ."""
        fields = self._command("M2", self.measurement_timeout_s())
        t_ns = time.perf_counter_ns()
        try:
            xyz = np.array([float(value) for value in fields[2:5]])
        except ValueError:
            raise DeviceError(f"PR-655 on {self.port}: M2 answered {','.join(fields)!r}") from None
        if xyz.shape != (3,) or not np.all(np.isfinite(xyz)):
            raise DeviceError(f"PR-655 on {self.port}: M2 answered {','.join(fields)!r}")
        return TristimulusMeasurement(xyz=xyz, t_ns=t_ns)

    # -- internals -----------------------------------------------------------------------
    def _measure_spectrum_once(self) -> SpectralMeasurement:
        if self.wavelengths_nm is None:
            raise DeviceError(f"PR-655 on {self.port}: not open")
        deadline = time.monotonic() + self.measurement_timeout_s()
        header = self._command("M5", self.measurement_timeout_s())
        try:
            peak_nm = float(header[2]) if len(header) > 2 else float("nan")
        except ValueError:
            raise _Garbled(f"header {','.join(header)!r}") from None
        expected = self.wavelengths_nm
        values = np.empty(expected.size)
        for index, wavelength in enumerate(expected):
            line = self._read_line(deadline, "M5")
            try:
                text = line.decode("ascii")
                wl_text, value_text = text.split(",")
                wl, value = float(wl_text), float(value_text)
            except (UnicodeDecodeError, ValueError):
                raise _Garbled(f"line {index + 1}: {line[:40]!r}") from None
            if abs(wl - wavelength) > 1e-6 or not np.isfinite(value):
                raise _Garbled(f"line {index + 1}: {line[:40]!r}, expected {wavelength:g} nm")
            values[index] = value
        t_ns = time.perf_counter_ns()
        return SpectralMeasurement(
            wavelengths_nm=expected.copy(),
            radiance=values,
            xyz=spectrum_xyz(expected, values),
            t_ns=t_ns,
            peak_nm=peak_nm,
        )

    def _handshake(self) -> None:
        for _ in range(self.handshake_tries):
            self._flush()
            self._write(b"PHOTO")
            deadline = time.monotonic() + self.handshake_timeout_s
            while time.monotonic() < deadline:
                try:
                    line = self._read_line(deadline, "PHOTO")
                except DeviceError as error:
                    if "timed out" in str(error):
                        break
                    raise
                if REMOTE_MODE_REPLY in line:
                    return
                self.garbage_lines += 1
        raise DeviceError(
            f"PR-655 on {self.port}: no {REMOTE_MODE_REPLY.decode()!r} answer to PHOTO "
            f"after {self.handshake_tries} tries"
        )

    def _command(self, command: str, timeout_s: float) -> list[str]:
        """Send a command and return the fields of its status line (status ≥ 0)."""
        self._flush()
        self._write(command.encode("ascii") + b"\r")
        deadline = time.monotonic() + timeout_s
        while True:
            line = self._read_line(deadline, command)
            fields = _status_fields(line)
            if fields is None:
                self.garbage_lines += 1
                continue
            code = int(fields[0])
            if code < 0:
                raise error_for_status(code, command, self.port)
            return fields

    def _flush(self) -> None:
        self._buffer.clear()
        port = self._require_port()
        try:
            port.reset_input_buffer()
        except (serial.SerialException, OSError) as error:
            self._lost(error, "flush")

    def _write(self, data: bytes) -> None:
        port = self._require_port()
        try:
            port.write(data)
            port.flush()
        except (serial.SerialException, OSError) as error:
            self._lost(error, data.decode("ascii", "replace").strip())

    def _read_line(self, deadline: float, command: str) -> bytes:
        """One line without its CR LF; raises DeviceError on timeout or a lost port."""
        port = self._require_port()
        while True:
            end = self._buffer.find(b"\n")
            if end >= 0:
                line = bytes(self._buffer[:end]).rstrip(b"\r").strip(b"\x00")
                del self._buffer[: end + 1]
                return line
            if time.monotonic() >= deadline:
                raise DeviceError(f"PR-655 on {self.port}: {command} timed out")
            try:
                chunk = port.read(max(1, port.in_waiting))
            except (serial.SerialException, OSError, TypeError) as error:
                self._lost(error, command)
            self._buffer.extend(chunk)

    def _require_port(self) -> Any:
        if self._serial is None:
            raise DeviceError(f"PR-655 on {self.port}: not open (unplugged?); call reconnect()")
        return self._serial

    def _lost(self, error: BaseException, command: str) -> None:
        self._close_port()
        raise DeviceError(f"PR-655 on {self.port}: connection lost during {command} ({error})")

    def _close_port(self) -> None:
        port, self._serial = self._serial, None
        self._buffer.clear()
        if port is not None:
            close_quietly(port)


def _status_fields(line: bytes) -> list[str] | None:
    """Fields of a status line, None when the line is not one."""
    try:
        text = line.decode("ascii").strip()
    except UnicodeDecodeError:
        return None
    fields = text.split(",")
    head = fields[0]
    digits = head[1:] if head.startswith("-") else head
    if not digits.isdigit() or len(digits) < 4:
        return None
    return fields
