"""Simulated PR-655 / PR-670 that measures a simulated display over a pseudo-terminal.

The twin answers the instrument's bytes (see :mod:`surfacedisplay.devices.pr655`)
on the master side of a :class:`~surfacedisplay.devices.pty.PtyPort`, so the
real driver opens :attr:`PR655Twin.path` with pyserial. What it measures is a
:class:`~surfacedisplay.lab.simulated_panel.SimulatedPanel` showing the
patch last set with :meth:`PR655Twin.show`, seen from the view set with
:meth:`PR655Twin.set_view`, plus — when a :class:`TwinRoom` is given — the
light the screen reflects from the booth's lights (the flare physics of
:mod:`surfacedisplay.display.flare`, spectrally).

Measurement noise: a gain common to the whole spectrum (σ 0.2 %), independent
noise per sample (σ 0.3 %) and an additive floor; too little light gives
status −8. Exposure: ``SE<ms>`` sets a fixed exposure that the twin waits
(times ``time_scale``); 0 is adaptive (longer for dimmer light, up to 6 s).

Faults for tests: :meth:`inject_status` (the next measurements answer a
status code), :meth:`inject_garbage` (bytes before the next answer),
:meth:`garble_next_spectrum` (a corrupt data line), :meth:`unplug_during_next_measurement`
(the pty is closed after some lines), :meth:`unplug` / :meth:`replug`, and
:meth:`mute` (the twin stops answering).
"""

from __future__ import annotations

import threading
from collections import deque
from dataclasses import dataclass

import numpy as np

from surfacedisplay.devices.base import StoppableThread
from surfacedisplay.devices.pr655 import format_status, spectrum_xyz, wavelengths_for
from surfacedisplay.devices.pty import PtyPort
from surfacedisplay.display.flare import FlareLights, ScreenReflectance, diffuse_flare, specular_flare_from_lights
from surfacedisplay.errors import InputError
from surfacedisplay.lab.simulated_panel import SimulatedPanel

#: Planck constant times the speed of light, J m (photon radiance in the M5 header).
PLANCK_TIMES_C_J_M = 6.62607015e-34 * 299792458.0


@dataclass(frozen=True)
class InstrumentNoise:
    """Measurement noise of the simulated instrument.

    Parameters
    ----------
    gain_sigma
        Relative σ of a gain common to one spectrum.
    sample_sigma
        Relative σ of each spectral sample.
    floor_w_sr_m2_nm
        σ of the additive noise per sample.
    weak_light_cd_m2
        Below this luminance a measurement answers status −8.
    """

    gain_sigma: float = 0.002
    sample_sigma: float = 0.003
    floor_w_sr_m2_nm: float = 2e-8
    weak_light_cd_m2: float = 0.02

    @classmethod
    def none(cls) -> InstrumentNoise:
        """A noiseless instrument (for tests of exact arithmetic)."""
        return cls(0.0, 0.0, 0.0, 0.0)


@dataclass(frozen=True)
class TwinRoom:
    """The booth around the simulated display, for the flare the instrument sees.

    Parameters
    ----------
    lights
        Booth light points whose ``colour`` is each light's spectral radiance
        divided by its luminance, sampled on the panel's 5 nm wavelengths (K = 81).
    screen_centre_m
        (3,) world position of the measured spot (the screen centre).
    screen_normal
        (3,) unit screen normal towards the viewer.
    screen_x_axis
        (3,) unit landscape axis of the screen (φ = 0).
    instrument_distance_m
        Distance from the spot to the instrument's lens.
    reflectance
        The screen's front-surface reflectance.
    """

    lights: FlareLights
    screen_centre_m: np.ndarray
    screen_normal: np.ndarray
    screen_x_axis: np.ndarray
    instrument_distance_m: float = 0.6
    reflectance: ScreenReflectance = ScreenReflectance()

    def eye_position(self, theta_rad: float, phi_rad: float) -> np.ndarray:
        """Instrument position for the view angles."""
        normal = np.asarray(self.screen_normal, dtype=float)
        x_axis = np.asarray(self.screen_x_axis, dtype=float)
        y_axis = np.cross(normal, x_axis)
        direction = (
            np.sin(theta_rad) * (np.cos(phi_rad) * x_axis + np.sin(phi_rad) * y_axis) + np.cos(theta_rad) * normal
        )
        return np.asarray(self.screen_centre_m, dtype=float) + self.instrument_distance_m * direction

    def flare_radiance(self, theta_rad: float, phi_rad: float) -> np.ndarray:
        """Spectral radiance (81,) the screen reflects towards the instrument."""
        eye = self.eye_position(theta_rad, phi_rad)
        centre = np.asarray(self.screen_centre_m, dtype=float)
        diffuse = diffuse_flare(self.lights, centre, self.screen_normal, self.reflectance)
        specular = specular_flare_from_lights(self.lights, centre, self.screen_normal, eye, self.reflectance)
        return diffuse + specular


class PR655Twin:
    """A simulated PR-655 (or PR-670) answering over a pseudo-terminal.

    Parameters
    ----------
    panel
        The simulated display it measures.
    model
        ``"PR-655"`` (4 nm) or ``"PR-670"`` (2 nm).
    noise
        Measurement noise.
    room
        Booth lights for screen flare; None for a dark room.
    time_scale
        Factor on every simulated exposure wait (1 is real time).
    seed
        Seed of the noise generator.
    name
        File name of the pty's stable path.
    """

    def __init__(
        self,
        panel: SimulatedPanel,
        *,
        model: str = "PR-655",
        noise: InstrumentNoise | None = None,
        room: TwinRoom | None = None,
        time_scale: float = 1.0,
        seed: int = 0,
        name: str = "pr655",
    ) -> None:
        self.model = model
        self.wavelengths_nm = wavelengths_for(model)
        self.panel = panel
        self._panel_on_grid = panel.resampled(self.wavelengths_nm)
        self.noise = noise or InstrumentNoise()
        self._lock = threading.Lock()
        self.room: TwinRoom | None = None
        self.set_room(room)
        self.time_scale = float(time_scale)
        self._rng = np.random.default_rng(seed)
        self.port = PtyPort(name)
        self._answering = StoppableThread(self._run, "twin-pr655")
        self._input = bytearray()
        self._remote = False
        self._exposure_ms = 0
        self._drive = np.zeros(3)
        self._theta_rad = 0.0
        self._phi_rad = 0.0
        self._statuses: deque[int] = deque()
        self._garbage: deque[bytes] = deque()
        self._garble_next = False
        self._unplug_after_lines: int | None = None
        self._muted = False
        self.commands: list[str] = []
        self.measurements = 0

    # -- lifecycle -------------------------------------------------------------------
    @property
    def path(self) -> str:
        """The path the driver opens."""
        return self.port.path

    def start(self) -> PR655Twin:
        """Start answering in a thread."""
        self._answering.start()
        return self

    def stop(self) -> None:
        """Stop answering."""
        self._answering.stop()

    def close(self) -> None:
        """Stop and remove the pty."""
        self.stop()
        self.port.close()

    def __enter__(self) -> PR655Twin:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.close()

    # -- the scene -------------------------------------------------------------------
    def show(self, drive: np.ndarray) -> None:
        """Put a full-screen patch of (3,) drive levels in [0, 1] on the simulated display."""
        drive = np.asarray(drive, dtype=float).reshape(3)
        if np.any(drive < 0) or np.any(drive > 1) or not np.all(np.isfinite(drive)):
            raise InputError(f"PR-655 twin: drive must be in [0, 1], got {drive.tolist()}")
        with self._lock:
            self._drive = drive

    def set_view(self, theta_rad: float, phi_rad: float) -> None:
        """Place the instrument at zenith θ and azimuth φ from the screen normal."""
        with self._lock:
            self._theta_rad = float(theta_rad)
            self._phi_rad = float(phi_rad)

    def set_room(self, room: TwinRoom | None) -> None:
        """Change the booth around the display (None: a dark room)."""
        if room is not None and room.lights.n_components != self.panel.wavelengths_nm.size:
            raise InputError("PR-655 twin: room lights' colour must be spectra on the panel's wavelengths")
        with self._lock:
            self.room = room

    def true_radiance(self) -> np.ndarray:
        """Noise-free spectral radiance now in front of the lens, on the instrument's sampling."""
        with self._lock:
            drive, theta, phi, room = self._drive.copy(), self._theta_rad, self._phi_rad, self.room
        radiance = self._panel_on_grid.radiance(drive, theta, phi)
        if room is not None:
            flare = room.flare_radiance(theta, phi)
            radiance = radiance + np.interp(self.wavelengths_nm, self.panel.wavelengths_nm, flare)
        return radiance

    # -- faults ------------------------------------------------------------------------
    def inject_status(self, code: int, count: int = 1) -> None:
        """The next ``count`` measurements answer status ``code``."""
        with self._lock:
            self._statuses.extend([int(code)] * count)

    def inject_garbage(self, data: bytes) -> None:
        """Send ``data`` before the next answer."""
        with self._lock:
            self._garbage.append(bytes(data))

    def garble_next_spectrum(self) -> None:
        """Corrupt one data line of the next ``M5`` answer."""
        with self._lock:
            self._garble_next = True

    def unplug_during_next_measurement(self, after_lines: int = 10) -> None:
        """Close the pty after sending ``after_lines`` lines of the next measurement."""
        with self._lock:
            self._unplug_after_lines = int(after_lines)

    def unplug(self) -> None:
        """Pull the cable."""
        self.port.unplug()
        with self._lock:
            self._input.clear()
            self._remote = False

    def replug(self) -> None:
        """Push the cable back (the instrument restarts out of remote mode)."""
        self.port.replug()

    def mute(self, muted: bool = True) -> None:
        """Stop (or resume) answering anything."""
        with self._lock:
            self._muted = muted

    # -- the protocol -------------------------------------------------------------------
    def _run(self) -> None:
        while not self._answering.stopping.is_set():
            if not self.port.connected:
                self._answering.stopping.wait(0.01)
                continue
            data = self.port.read(timeout_s=0.02)
            if data:
                self._receive(data)

    def _receive(self, data: bytes) -> None:
        with self._lock:
            muted = self._muted
        if muted:
            return
        self._input.extend(data)
        while True:
            if not self._remote:
                index = self._input.find(b"PHOTO")
                if index < 0:
                    del self._input[: max(0, len(self._input) - 4)]
                    return
                del self._input[: index + 5]
                if self._input[:1] == b"\r":
                    del self._input[:1]
                self._remote = True
                self.commands.append("PHOTO")
                self._send_lines([" REMOTE MODE"])
                continue
            end = self._input.find(b"\r")
            if end < 0:
                return
            command = bytes(self._input[:end]).decode("ascii", "replace").strip().upper()
            del self._input[: end + 1]
            if command:
                self.commands.append(command)
                self._answer(command)

    def _answer(self, command: str) -> None:
        if command == "Q":
            self._remote = False
            return
        if command == "PHOTO":
            self._send_lines([" REMOTE MODE"])
        elif command == "D111":
            self._send_lines([f"{format_status(0)},{self.model}"])
        elif command.startswith("SE"):
            argument = command[2:]
            if not argument.isdigit() or int(argument) > 6000:
                self._send_lines([format_status(-1000)])
            else:
                self._exposure_ms = int(argument)
                self._send_lines([format_status(0)])
        elif command in ("M5", "M2"):
            self._measure(command)
        else:
            self._send_lines([format_status(-1000)])

    def _measure(self, command: str) -> None:
        radiance = self.true_radiance()
        luminance = float(spectrum_xyz(self.wavelengths_nm, radiance)[1])
        self._wait_exposure(luminance)
        with self._lock:
            status = self._statuses.popleft() if self._statuses else 0
            unplug_after, self._unplug_after_lines = self._unplug_after_lines, None
            garble, self._garble_next = self._garble_next, False
            self.measurements += 1
        if status == 0 and luminance < self.noise.weak_light_cd_m2:
            status = -8
        if status != 0:
            self._send_lines([format_status(status)], unplug_after=unplug_after)
            return
        measured = self._noisy(radiance)
        if command == "M2":
            xyz = spectrum_xyz(self.wavelengths_nm, measured)
            line = f"{format_status(0)},1,{xyz[0]:.5e},{xyz[1]:.5e},{xyz[2]:.5e}"
            self._send_lines([line], unplug_after=unplug_after)
            return
        peak = float(self.wavelengths_nm[int(np.argmax(measured))])
        step_nm = float(self.wavelengths_nm[1] - self.wavelengths_nm[0])
        integrated = float(np.sum(measured) * step_nm)
        photons = float(np.sum(measured * self.wavelengths_nm * 1e-9) * step_nm / PLANCK_TIMES_C_J_M)
        lines = [f"{format_status(0)},1,{peak:.0f},{integrated:.5e},{photons:.5e}"]
        lines += [f"{wl:.0f},{value:.5e}" for wl, value in zip(self.wavelengths_nm, measured)]
        if garble:
            lines[len(lines) // 2] = "5#0,x.yz!"
        self._send_lines(lines, unplug_after=unplug_after)

    def _wait_exposure(self, luminance_cd_m2: float) -> None:
        if self._exposure_ms > 0:
            exposure_s = self._exposure_ms / 1000.0
        else:
            exposure_s = float(np.clip(2.0 / max(luminance_cd_m2, 1e-6), 0.005, 6.0))
        self._answering.stopping.wait(exposure_s * self.time_scale)

    def _noisy(self, radiance: np.ndarray) -> np.ndarray:
        noise = self.noise
        with self._lock:
            gain = 1.0 + noise.gain_sigma * self._rng.standard_normal()
            per_sample = 1.0 + noise.sample_sigma * self._rng.standard_normal(radiance.shape)
            floor = noise.floor_w_sr_m2_nm * self._rng.standard_normal(radiance.shape)
        return np.clip(radiance * gain * per_sample + floor, 0.0, None)

    def _send_lines(self, lines: list[str], *, unplug_after: int | None = None) -> None:
        with self._lock:
            garbage = b"".join(self._garbage)
            self._garbage.clear()
        if garbage:
            self.port.write(garbage)
        for index, line in enumerate(lines):
            if unplug_after is not None and index >= unplug_after:
                self.unplug()
                return
            if not self.port.write(line.encode("ascii") + b"\r\n"):
                return
