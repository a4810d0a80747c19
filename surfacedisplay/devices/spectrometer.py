"""Booth spectrometer: drivers that stream the booth's source spectrum, and twins.

ImpastoR (section 3.2.1) watched the booth with an Ocean Optics USB2000+
sampling at 5 Hz; its spectra were resampled to the renderer's representation
so the display followed a source switch. Every driver here is a
:class:`~surfacedisplay.devices.base.ThreadedDriver` whose samples are
:class:`BoothSpectrum`: the raw spectrum, the same on the 5 nm grid
(:data:`surfacedisplay.spectral.WAVELENGTHS`) and projected on the C channels
of a :class:`~surfacedisplay.spectral.ChannelBasis`.

Drivers
-------
:class:`OceanOpticsSpectrometer`
    Through python-seabreeze (the optional extra ``seabreeze``; imported only
    when the driver opens). Counts are dark-corrected by seabreeze, divided by
    the integration time, and multiplied by an optional per-wavelength
    radiometric calibration (W sr⁻¹ m⁻² nm⁻¹ per count/s); without one the
    spectrum is in counts/s, and the classifier's references must be recorded
    in the same units.
:class:`PR655Spectrometer`
    A thin adapter that polls :class:`surfacedisplay.devices.pr655.PR655`
    (``M5``, spectral radiance) as a booth spectrometer; slow (seconds per
    sample), so its nominal period is the instrument's.
:class:`SerialBoothSpectrometer`
    The line protocol below, spoken by :class:`BoothSpectrometerTwin` over a
    pseudo-terminal (and by any microcontroller spectrometer that adopts it).

Resampling
----------
Values below zero (dark-corrected noise) are clipped to zero. Spectra sampled
finer than 5 nm are averaged in 5 nm bins centred on the grid
(:func:`scipy.stats.binned_statistic`), coarser ones (10 nm) are
interpolated by :func:`surfacedisplay.spectral.as_spectrum` (colour-science);
outside the measured range the end values are held.

Serial line protocol (``SerialBoothSpectrometer`` / ``BoothSpectrometerTwin``)
-------------------------------------------------------------------------------
ASCII at 115200 bit/s. The host sends commands ending in ``\\n``:

``START <period_ms>``
    Stream one spectrum every ``period_ms`` (the driver sends it on every
    connect); the device answers ``$ACK,START,<period_ms>*XX``.
``STOP``
    Stop streaming; answered ``$ACK,STOP*XX``.

The device sends one line per spectrum::

    $SPC,<seq>,<t_ms>,<integration_us>,<wl0_nm>,<step_nm>,<n>,<v1>,...,<vn>*XX\\r\\n

``seq`` 0..65535 wrapping, ``t_ms`` device clock in ms, ``integration_us``
the integration time, then the sampling (first wavelength, step, count) and
``n`` spectral radiances in W sr⁻¹ m⁻² nm⁻¹ (``%.6g``, dark-corrected, so
small negative values occur). ``XX`` is the XOR of the bytes between ``$``
and ``*``. Lines that are garbage, partial, carry a wrong checksum, the wrong
number of values or a non-finite value are counted and dropped.
"""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol

import numpy as np
from scipy.stats import binned_statistic

from surfacedisplay.devices.base import (
    Backoff,
    DropReason,
    Framer,
    LineFramer,
    RawTrafficLog,
    Rejected,
    SequenceNumbers,
    SerialTransport,
    ThreadedDriver,
    Transport,
    checked_line,
    close_quietly,
    require_finite,
    split_checked_line,
    with_wrong_checksum,
)
from surfacedisplay.devices.pr655 import PR655, PR655Error, WeakLightError
from surfacedisplay.devices.twin import SerialTwin
from surfacedisplay.errors import DeviceError, InputError
from surfacedisplay.spectral.basis import ChannelBasis
from surfacedisplay.spectral.grid import WAVELENGTH_STEP_NM as GRID_STEP_NM
from surfacedisplay.spectral.grid import WAVELENGTHS, GridResampler, as_spectrum

#: The booth spectrometer's sample rate (ImpastoR: 5 Hz).
RATE_HZ = 5.0
#: Sequence numbers wrap at this value.
SEQ_MODULUS = 65536
#: Name of the dark booth.
OFF = "off"


class BoothLight(Protocol):
    """What a spectrometer twin watches: the booth's light now.

    :class:`surfacedisplay.lab.booth_light.SimulatedBoothLight` is the one the
    simulated lab uses.
    """

    def state(self) -> tuple[str, np.ndarray]:
        """The source on now and its (81,) spectral radiance at the sensor (zeros when off)."""
        ...
#: Wavelength sampling of the simulated spectrometer (first, step, count): 380–780 nm every 10 nm.
TWIN_SAMPLING_NM = (380.0, 10.0, 41)


@dataclass(frozen=True)
class BoothSpectrum:
    """One booth spectrometer sample.

    Attributes
    ----------
    spectrum
        (81,) on the 5 nm grid, non-negative (radiance, or counts/s uncalibrated).
    channels
        (C,) the spectrum projected by the driver's channel basis, None without one.
    raw_wavelengths_nm, raw_values
        The spectrum as the instrument gave it.
    integration_time_s
        Exposure of the sample.
    seq
        Device sequence number (a running count where the device has none).
    device_time_s
        Device clock (the host clock where the device has none).
    """

    spectrum: np.ndarray
    channels: np.ndarray | None
    raw_wavelengths_nm: np.ndarray
    raw_values: np.ndarray
    integration_time_s: float
    seq: int
    device_time_s: float


def resample_to_grid(
    wavelengths_nm: np.ndarray, values: np.ndarray, resampler: GridResampler | None = None
) -> np.ndarray:
    """A measured spectrum on the 5 nm grid (see the module docstring).

    Parameters
    ----------
    wavelengths_nm
        (L,) strictly increasing sampling of the instrument.
    values
        (L,) dark-corrected values; negatives are clipped to 0.
    resampler
        A :class:`~surfacedisplay.spectral.GridResampler` built for
        ``wavelengths_nm`` (a driver keeps one per sampling); used for
        samplings no finer than the grid, where it equals
        :func:`~surfacedisplay.spectral.as_spectrum` within round-off.

    Returns
    -------
    numpy.ndarray
        (81,) on :data:`surfacedisplay.spectral.WAVELENGTHS`.

    Raises
    ------
    InputError
        When the sampling is not increasing, does not overlap the grid, or the
        values are not finite.
    """
    wl = np.asarray(wavelengths_nm, dtype=float)
    v = np.asarray(values, dtype=float)
    if wl.ndim != 1 or wl.shape != v.shape or wl.size < 2:
        raise InputError(f"spectrometer: {wl.size} wavelengths for {v.size} values")
    if not (np.all(np.isfinite(v)) and np.all(np.isfinite(wl))):
        raise InputError("spectrometer: spectrum contains NaN or Inf")
    if np.any(np.diff(wl) <= 0):
        raise InputError("spectrometer: wavelengths must increase")
    step = float(WAVELENGTHS[1] - WAVELENGTHS[0])
    if wl[-1] < WAVELENGTHS[0] - step / 2 or wl[0] > WAVELENGTHS[-1] + step / 2:
        raise InputError(f"spectrometer: sampling {wl[0]:.1f}-{wl[-1]:.1f} nm misses 380-780 nm")
    v = np.clip(v, 0.0, None)
    if float(np.median(np.diff(wl))) < step:
        edges = np.append(WAVELENGTHS - step / 2, WAVELENGTHS[-1] + step / 2)
        means, _, _ = binned_statistic(wl, v, statistic="mean", bins=edges)
        filled = np.isfinite(means)
        if filled.sum() < 2:
            raise InputError("spectrometer: fewer than two 5 nm bins measured")
        if filled.all():
            return as_spectrum(means, name="booth spectrum")
        return as_spectrum(means[filled], WAVELENGTHS[filled], name="booth spectrum")
    if resampler is not None:
        return resampler(v)
    return as_spectrum(v, wl, name="booth spectrum")


# -- the serial protocol ------------------------------------------------------------------------


def format_spc_line(
    seq: int, t_ms: int, integration_us: int, first_nm: float, step_nm: float, values: np.ndarray
) -> bytes:
    """One ``$SPC`` line of the serial protocol."""
    numbers = ",".join(f"{float(v):.6g}" for v in values)
    return checked_line(
        f"SPC,{int(seq) % SEQ_MODULUS},{int(t_ms)},{int(integration_us)},"
        f"{first_nm:g},{step_nm:g},{len(values)},{numbers}"
    )


class _SpectrumDriver(ThreadedDriver[BoothSpectrum]):
    """What every booth-spectrometer driver shares: resampling and channel projection."""

    def __init__(self, name: str, transport: Transport | None, framer: Framer | None, *,
                 basis: ChannelBasis | None = None, **kwargs: Any) -> None:
        super().__init__(name, transport, framer, **kwargs)
        self.basis = basis
        self._resampler: GridResampler | None = None

    def _resampler_for(self, wavelengths_nm: np.ndarray) -> GridResampler | None:
        """The resampler of this sampling (rebuilt when the instrument's sampling changes).

        None where none is used or it cannot be built.
        """
        wl = np.asarray(wavelengths_nm, dtype=float)
        if wl.ndim != 1 or wl.size < 2 or not float(np.median(np.diff(wl))) >= GRID_STEP_NM:
            return None  # finer than the grid: binned, not interpolated (resample_to_grid)
        current = self._resampler
        if current is not None and current.wavelengths.shape == wl.shape and np.array_equal(current.wavelengths, wl):
            return current
        try:
            self._resampler = GridResampler(wl, name="booth spectrum")
        except InputError:
            return None
        return self._resampler

    def _make_sample(
        self, wavelengths_nm: np.ndarray, values: np.ndarray, integration_time_s: float, seq: int, device_time_s: float
    ) -> BoothSpectrum:
        require_finite(np.asarray(values, dtype=float).ravel(), "spectrum")
        try:
            spectrum = resample_to_grid(wavelengths_nm, values, self._resampler_for(wavelengths_nm))
        except InputError as error:
            raise Rejected(DropReason.GARBAGE, str(error)) from None
        channels = None if self.basis is None else np.asarray(self.basis.illuminant_to_channels(spectrum))
        return BoothSpectrum(
            spectrum=spectrum,
            channels=channels,
            raw_wavelengths_nm=np.asarray(wavelengths_nm, dtype=float),
            raw_values=np.asarray(values, dtype=float),
            integration_time_s=float(integration_time_s),
            seq=int(seq),
            device_time_s=float(device_time_s),
        )


class SerialBoothSpectrometer(_SpectrumDriver):
    """Driver of the serial line protocol (module docstring).

    Parameters
    ----------
    port
        Serial port path (or a twin's :attr:`BoothSpectrometerTwin.path`).
    period_s
        Streaming period requested with ``START``.
    basis
        Channel basis for :attr:`BoothSpectrum.channels`; None for no projection.
    baudrate, stale_after_periods, backoff, raw_log
        See :class:`~surfacedisplay.devices.base.ThreadedDriver`.
    """

    def __init__(
        self,
        port: str,
        *,
        period_s: float = 1.0 / RATE_HZ,
        basis: ChannelBasis | None = None,
        baudrate: int = 115200,
        stale_after_periods: float = 3.0,
        backoff: Backoff | None = None,
        raw_log: RawTrafficLog | str | Path | None = None,
    ) -> None:
        super().__init__(
            "spectrometer",
            SerialTransport(port, baudrate),
            LineFramer(start=b"$", max_line_bytes=16384),
            basis=basis,
            nominal_period_s=period_s,
            stale_after_periods=stale_after_periods,
            backoff=backoff,
            raw_log=raw_log,
        )
        self._sequence = SequenceNumbers(SEQ_MODULUS)
        self.acknowledged: list[str] = []

    def _on_connect(self) -> None:
        self._sequence.reset()
        self.write(f"START {round(self.nominal_period_s * 1000)}\n".encode("ascii"))

    def _decode(self, frame: bytes, arrival_ns: int) -> BoothSpectrum | None:
        fields = split_checked_line(frame)
        if fields[0] == "ACK":
            self.acknowledged.append(",".join(fields[1:]))
            return None
        if fields[0] != "SPC" or len(fields) < 8:
            raise Rejected(DropReason.GARBAGE, f"not an SPC line: {fields[0]!r}")
        try:
            seq, t_ms, integration_us = int(fields[1]), int(fields[2]), int(fields[3])
            first_nm, step_nm, count = float(fields[4]), float(fields[5]), int(fields[6])
            values = np.array([float(v) for v in fields[7:]])
        except ValueError:
            raise Rejected(DropReason.GARBAGE, "unreadable number") from None
        if count != values.size or count < 2 or not step_nm > 0:
            raise Rejected(DropReason.GARBAGE, f"{values.size} values for n={count}")
        step = self._sequence.step(seq)
        if step > 1:
            self.count_sequence_gap(step - 1)
        wavelengths = first_nm + step_nm * np.arange(count)
        return self._make_sample(wavelengths, values, integration_us * 1e-6, seq, t_ms * 1e-3)


class BoothSpectrometerTwin(SerialTwin):
    """Simulated booth spectrometer on a pseudo-terminal.

    Each spectrum is the simulated booth's current source (sampled every
    10 nm) plus Gaussian dark noise; switch the source through :attr:`light`.
    The twin streams only after ``START`` (as the protocol says) and reports
    each change of source it emits in :attr:`source_changes`.

    Parameters
    ----------
    light
        The booth light it watches (:class:`surfacedisplay.lab.booth_light.SimulatedBoothLight`).
    dark_noise
        Standard deviation of the dark noise, W sr⁻¹ m⁻² nm⁻¹.
    integration_time_s
        Reported integration time.
    seed
        Seed of the noise.
    name
        File name of the pty symlink.
    """

    def __init__(
        self,
        light: BoothLight,
        *,
        dark_noise: float = 2e-5,
        integration_time_s: float = 0.1,
        seed: int = 0,
        name: str = "spectrometer",
    ) -> None:
        super().__init__(name, 1.0 / RATE_HZ)
        self.light = light
        self.dark_noise = float(dark_noise)
        self.integration_time_s = float(integration_time_s)
        self._rng = np.random.default_rng(seed)
        self._seq = 0
        self._streaming = False
        self._last_source: str | None = None
        self.source_changes: list[tuple[int, str]] = []
        self._emit_lock = threading.Lock()

    def _on_command(self, line: bytes) -> None:
        words = line.decode("ascii", "replace").split()
        if words[:1] == ["START"] and len(words) == 2 and words[1].isdigit() and int(words[1]) > 0:
            self.period_s = int(words[1]) / 1000.0
            self._streaming = True
            self._send(checked_line(f"ACK,START,{words[1]}"))
        elif words == ["STOP"]:
            self._streaming = False
            self._send(checked_line("ACK,STOP"))
        else:
            self._send(checked_line("NAK"))

    def unplug(self) -> None:
        super().unplug()
        self._streaming = False

    def _message(self, t_s: float) -> bytes | None:
        if not self._streaming:
            return None
        return self.spectrum_line(t_s)

    def spectrum_line(self, t_s: float, values: np.ndarray | None = None) -> bytes:
        """The next ``$SPC`` line (the current source, or ``values`` on the twin's sampling)."""
        first, step, count = TWIN_SAMPLING_NM
        with self._emit_lock:
            seq = self._seq
            self._seq = (self._seq + 1) % SEQ_MODULUS
            if values is None:
                name, spectrum = self.light.state()
                if name != self._last_source:
                    self.source_changes.append((seq, name))
                    self._last_source = name
                values = spectrum[::2][:count] + self._rng.normal(0.0, self.dark_noise, count)
        return format_spc_line(seq, int(t_s * 1000), int(self.integration_time_s * 1e6), first, step, values)

    # -- faults ------------------------------------------------------------------------------
    def send_non_finite(self) -> None:
        """Send one well-formed spectrum with a NaN in it."""
        count = TWIN_SAMPLING_NM[2]
        self.inject(lambda: self.spectrum_line(self.device_time_s, np.where(np.arange(count) == 7, math.nan, 0.01)))

    def send_bad_checksum(self) -> None:
        """Send one spectrum whose checksum is wrong."""
        self.inject(lambda: with_wrong_checksum(self.spectrum_line(self.device_time_s), 0x33))

    def send_partial(self) -> None:
        """Send the first part of a spectrum line without its end."""
        self.inject(lambda: self.spectrum_line(self.device_time_s)[:120])


# -- polled instruments -------------------------------------------------------------------------------


class _PolledSpectrumDriver(_SpectrumDriver):
    """A booth spectrometer the reader thread polls (a device object, no byte stream).

    Subclasses open :attr:`_device` in ``_open_transport`` (and set
    ``_next_t`` there), poll it when :meth:`_due`, and number their samples
    with :meth:`_polled_sample`.
    """

    def __init__(self, *, period_s: float, basis: ChannelBasis | None, stale_after_periods: float,
                 backoff: Backoff | None, raw_log: RawTrafficLog | str | Path | None) -> None:
        super().__init__(
            "spectrometer",
            None,
            None,
            basis=basis,
            nominal_period_s=period_s,
            stale_after_periods=stale_after_periods,
            backoff=backoff,
            raw_log=raw_log,
        )
        self._device: Any = None
        self._next_t = 0.0
        self._count = 0

    def _due(self, timeout_s: float) -> bool:
        """True when the next acquisition is due (else wait a little)."""
        now = time.perf_counter()
        if now < self._next_t:
            self._reader.stopping.wait(min(timeout_s, self._next_t - now))
            return False
        self._next_t = max(self._next_t + self.nominal_period_s, now)
        return True

    def _close_transport(self) -> None:
        device, self._device = self._device, None
        if device is not None:
            close_quietly(device)

    def _polled_sample(self, wavelengths_nm: np.ndarray, values: np.ndarray, integration_time_s: float,
                       arrival_ns: int) -> BoothSpectrum:
        """The next sample: numbered in polling order, its device time the arrival time."""
        seq = self._count
        self._count += 1
        return self._make_sample(wavelengths_nm, values, integration_time_s, seq, arrival_ns * 1e-9)


# -- Ocean Optics through python-seabreeze --------------------------------------------------------


def _open_seabreeze(serial_number: str | None) -> Any:
    try:
        from seabreeze.spectrometers import Spectrometer  # noqa: PLC0415 - optional heavy dependency (seabreeze)
    except ImportError:
        raise DeviceError(
            "Ocean Optics driver needs python-seabreeze: pip install 'surfacedisplay[seabreeze]'"
        ) from None
    try:
        if serial_number:
            return Spectrometer.from_serial_number(serial_number)
        return Spectrometer.from_first_available()
    except Exception as error:  # noqa: BLE001 - seabreeze raises its own SeaBreezeError family
        raise DeviceError(f"Ocean Optics spectrometer {serial_number or '(first)'}: {error}") from None


class OceanOpticsSpectrometer(_PolledSpectrumDriver):
    """Ocean Optics spectrometer through python-seabreeze, polled in the reader thread.

    Parameters
    ----------
    serial_number
        Which spectrometer; the first one found when None.
    integration_time_s
        Exposure of each spectrum (must fit in the period).
    period_s
        Time between spectra (5 Hz by default).
    calibration
        ``(wavelengths_nm, factors)``: radiance per count/s at each
        wavelength; None for spectra in counts/s.
    basis
        Channel basis for :attr:`BoothSpectrum.channels`.
    open_device
        ``open_device(serial_number)`` returns an object with seabreeze's
        ``Spectrometer`` methods (``integration_time_micros``, ``wavelengths``,
        ``intensities``, ``close``); python-seabreeze's when None.
    stale_after_periods, backoff, raw_log
        See :class:`~surfacedisplay.devices.base.ThreadedDriver`; the raw log
        records each spectrum's values as text.
    """

    def __init__(
        self,
        serial_number: str | None = None,
        *,
        integration_time_s: float = 0.1,
        period_s: float = 1.0 / RATE_HZ,
        calibration: tuple[np.ndarray, np.ndarray] | None = None,
        basis: ChannelBasis | None = None,
        open_device: Callable[[str | None], Any] | None = None,
        stale_after_periods: float = 3.0,
        backoff: Backoff | None = None,
        raw_log: RawTrafficLog | str | Path | None = None,
    ) -> None:
        super().__init__(period_s=period_s, basis=basis, stale_after_periods=stale_after_periods, backoff=backoff,
                         raw_log=raw_log)
        if not 0 < integration_time_s <= period_s:
            raise DeviceError(
                f"Ocean Optics: integration time {integration_time_s} s must be positive "
                f"and fit in the period {period_s} s"
            )
        self.serial_number = serial_number
        self.integration_time_s = float(integration_time_s)
        self.calibration = calibration
        self._open_device = open_device if open_device is not None else _open_seabreeze
        self._wavelengths: np.ndarray | None = None
        self._factors: np.ndarray | None = None

    def _description(self) -> str:
        return f"Ocean Optics {self.serial_number or '(first)'}"

    def _open_transport(self) -> None:
        device = self._open_device(self.serial_number)
        try:
            device.integration_time_micros(int(round(self.integration_time_s * 1e6)))
            wavelengths = np.asarray(device.wavelengths(), dtype=float)
        except Exception as error:  # noqa: BLE001 - the device went away during setup
            close_quietly(device)
            raise DeviceError(f"Ocean Optics: setup failed: {error}") from None
        self._device = device
        self._wavelengths = wavelengths
        self._factors = None
        if self.calibration is not None:
            cal_wl, cal_factor = (np.asarray(a, dtype=float) for a in self.calibration)
            self._factors = np.interp(wavelengths, cal_wl, cal_factor)
        self._next_t = time.perf_counter()

    def _read_frames(self, timeout_s: float) -> tuple[list[Any], int]:
        if not self._due(timeout_s):
            return [], time.perf_counter_ns()
        device = self._device
        if device is None:
            raise DeviceError("Ocean Optics: not open")
        try:
            counts = np.asarray(device.intensities(correct_dark_counts=True, correct_nonlinearity=True), dtype=float)
        except Exception as error:  # noqa: BLE001 - USB errors surface as seabreeze's own types
            raise DeviceError(f"Ocean Optics: read failed: {error}") from None
        arrival_ns = time.perf_counter_ns()
        if self.raw_log is not None:
            self.raw_log.record("rx", ",".join(f"{c:.6g}" for c in counts).encode("ascii"), arrival_ns)
        return [counts], arrival_ns

    def _decode(self, frame: np.ndarray, arrival_ns: int) -> BoothSpectrum:
        if self._wavelengths is None:
            raise DeviceError("Ocean Optics: not open")
        if frame.shape != self._wavelengths.shape:
            raise Rejected(DropReason.PARTIAL, f"{frame.size} pixels for {self._wavelengths.size} wavelengths")
        require_finite(frame.ravel(), "spectrum")
        values = frame / self.integration_time_s
        if self._factors is not None:
            values = values * self._factors
        return self._polled_sample(self._wavelengths, values, self.integration_time_s, arrival_ns)


class SeabreezeTwin:
    """The simulated booth seen through python-seabreeze's ``Spectrometer`` interface.

    It stands at the seabreeze boundary (as a fake HID handle stands at the
    hidapi boundary): :class:`OceanOpticsSpectrometer` opens it with
    ``open_device=twin.open`` and runs its own code against it. Its pixels
    sample 340–1020 nm every ~0.33 nm like a USB2000+, in counts:
    radiance × integration time / ``counts_per_radiance_s`` plus dark noise.

    Parameters
    ----------
    light
        The booth light it watches.
    counts_per_radiance_s
        Counts per (W sr⁻¹ m⁻² nm⁻¹ · s); the calibration that undoes it is
        :meth:`calibration`.
    dark_noise_counts
        Standard deviation of the dark noise per pixel.
    seed
        Seed of the noise.
    """

    def __init__(
        self,
        light: BoothLight,
        *,
        counts_per_radiance_s: float = 2.0e7,
        dark_noise_counts: float = 8.0,
        seed: int = 0,
    ) -> None:
        self.light = light
        self.pixel_wavelengths_nm = np.linspace(340.0, 1020.0, 2048)
        self.counts_per_radiance_s = float(counts_per_radiance_s)
        self.dark_noise_counts = float(dark_noise_counts)
        self._rng = np.random.default_rng(seed)
        self._grid = WAVELENGTHS
        self._lock = threading.Lock()
        self._plugged = True
        self._integration_us = 100_000
        self.opened = 0

    def calibration(self) -> tuple[np.ndarray, np.ndarray]:
        """``(wavelengths_nm, factors)`` turning counts/s into radiance."""
        wl = self.pixel_wavelengths_nm
        return wl, np.full(wl.shape, 1.0 / self.counts_per_radiance_s)

    def unplug(self) -> None:
        """Pull the USB cable."""
        with self._lock:
            self._plugged = False

    def replug(self) -> None:
        """Push it back."""
        with self._lock:
            self._plugged = True

    def open(self, serial_number: str | None = None) -> SeabreezeTwin:
        """What ``Spectrometer.from_serial_number`` does (raises when unplugged)."""
        self._require()
        self.opened += 1
        return self

    def _require(self) -> None:
        with self._lock:
            if not self._plugged:
                raise DeviceError("no Ocean Optics spectrometer found")

    # -- seabreeze's Spectrometer methods ------------------------------------------------------
    def integration_time_micros(self, micros: int) -> None:
        """Set the integration time."""
        self._require()
        self._integration_us = int(micros)

    def wavelengths(self) -> np.ndarray:
        """Pixel wavelengths in nm."""
        self._require()
        return self.pixel_wavelengths_nm.copy()

    def intensities(self, correct_dark_counts: bool = False, correct_nonlinearity: bool = False) -> np.ndarray:
        """One exposure in counts (blocks for the integration time, as the device does)."""
        self._require()
        time.sleep(self._integration_us * 1e-6)
        self._require()
        _, spectrum = self.light.state()
        radiance = np.interp(self.pixel_wavelengths_nm, self._grid, spectrum)
        counts = radiance * self.counts_per_radiance_s * self._integration_us * 1e-6
        return counts + self._rng.normal(0.0, self.dark_noise_counts, counts.shape)

    def close(self) -> None:
        """Release the device."""


# -- the PR-655 as a booth spectrometer ----------------------------------------------------------------


class PR655Spectrometer(_PolledSpectrumDriver):
    """The PR-655 (or PR-670) polled as a booth spectrometer.

    A thin adapter: it opens :class:`surfacedisplay.devices.pr655.PR655` on
    ``port`` and turns each ``M5`` measurement into a :class:`BoothSpectrum`.
    A failed measurement (weak light when the booth is dark, light not
    constant during a switch) is dropped as out of range, except "weak
    light", which is the dark booth and becomes a zero spectrum; a lost port
    reconnects with back-off.

    Parameters
    ----------
    port
        Serial port of the instrument.
    period_s
        Nominal time between measurements (the instrument's own pace).
    basis
        Channel basis for :attr:`BoothSpectrum.channels`.
    pr655_options
        Keyword arguments for :class:`~surfacedisplay.devices.pr655.PR655`.
    stale_after_periods, backoff, raw_log
        See :class:`~surfacedisplay.devices.base.ThreadedDriver`.
    """

    def __init__(
        self,
        port: str,
        *,
        period_s: float = 5.0,
        basis: ChannelBasis | None = None,
        pr655_options: Mapping[str, Any] | None = None,
        stale_after_periods: float = 3.0,
        backoff: Backoff | None = None,
        raw_log: RawTrafficLog | str | Path | None = None,
    ) -> None:
        super().__init__(period_s=period_s, basis=basis, stale_after_periods=stale_after_periods, backoff=backoff,
                         raw_log=raw_log)
        self.port = port
        self.pr655_options = dict(pr655_options or {})

    def _description(self) -> str:
        return f"PR-655 {self.port}"

    def _open_transport(self) -> None:
        self._device = PR655(self.port, **self.pr655_options).open()
        self._next_t = time.perf_counter()

    def _read_frames(self, timeout_s: float) -> tuple[list[Any], int]:
        instrument = self._device
        if instrument is None:
            raise DeviceError(f"PR-655 {self.port}: not open")
        if not self._due(timeout_s):
            return [], time.perf_counter_ns()
        try:
            measurement = instrument.measure_spectrum()
        except WeakLightError:
            # Too little light to measure: the booth is dark, which is a sample.
            arrival_ns = time.perf_counter_ns()
            wavelengths = np.asarray(instrument.wavelengths_nm, dtype=float)
            return [(wavelengths, np.zeros(wavelengths.shape))], arrival_ns
        except PR655Error as error:
            self._count_drops([(DropReason.OUT_OF_RANGE, str(error).encode("utf-8", "replace"))])
            return [], time.perf_counter_ns()
        if self.raw_log is not None:
            text = ",".join(f"{w:g}:{v:.6g}" for w, v in zip(measurement.wavelengths_nm, measurement.radiance))
            self.raw_log.record("rx", text.encode("ascii"), measurement.t_ns)
        return [(measurement.wavelengths_nm, measurement.radiance)], measurement.t_ns

    def _decode(self, frame: Any, arrival_ns: int) -> BoothSpectrum:
        wavelengths, radiance = frame
        return self._polled_sample(wavelengths, radiance, 0.0, arrival_ns)
