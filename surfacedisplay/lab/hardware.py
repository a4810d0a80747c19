"""The hardware file: which driver and port each sensor of the surface display uses.

A hardware file is YAML with up to three device sections and an optional
raw-traffic log folder; a device left out is not used::

    spectrometer:
      driver: ocean_optics        # ocean_optics | pr655 | serial
      serial_number: USB2+H01234  # ocean_optics: which one (first found if absent)
      integration_time_ms: 100    # ocean_optics
      calibration: cal.csv        # ocean_optics: wavelength_nm,factor (radiance per count/s)
      references: refs.csv        # all: each source's spectrum as this sensor reports it
      period_s: 0.2               # all (PR-655: its own pace, e.g. 5)
      port: /dev/ttyUSB0          # pr655, serial
    head_tracker:
      driver: opentrack
      host: 127.0.0.1             # bind address (loopback by default)
      port: 4242
      rate_hz: 120
      tracker_to_world:           # see head_tracker.TrackerTransform.from_config
        rotation_deg: [0, 180, 0]
        translation_m: [0.0, 0.45, 0.9]
        eye_offset_m: [0.0, -0.08, 0.0]
    accelerometer:
      driver: serial
      port: /dev/ttyACM0
      baudrate: 115200
      sensor_to_display_deg: [0, 0, 90]   # or sensor_to_display: 3x3 matrix
    raw_log_dir: logs/raw         # optional: one raw-traffic log per device

Relative paths are relative to the hardware file. :func:`open_devices` makes
the drivers; with ``simulate=True`` it also makes each device's twin and
points the driver at it (a pty for serial devices, the seabreeze boundary for
Ocean Optics, a UDP port on 127.0.0.1 for opentrack), so the same driver code
runs. The PR-655 cannot watch a simulated booth, so a simulated ``pr655``
spectrometer is the serial booth spectrometer twin. The file is read by the
one reader and checked against :data:`HARDWARE` (each device section
:class:`~surfacedisplay.config.spec.Tagged` by its driver; a larger file can
include :data:`HARDWARE_FIELDS`): every error is one
:class:`~surfacedisplay.config.errors.ConfigError` line naming the file, line,
column and field.
"""

from __future__ import annotations

import io
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TypeAlias

import numpy as np
from scipy.spatial.transform import Rotation

from surfacedisplay.config.errors import ConfigError
from surfacedisplay.config.limits import MAX_TABLE_BYTES, YAML_LIMITS
from surfacedisplay.config.reader import Document, load_yaml, read_text
from surfacedisplay.config.spec import (
    ByKind,
    Choice,
    Field,
    Int,
    ListOf,
    Num,
    Obj,
    Str,
    Tagged,
    Vector,
    key_position,
)
from surfacedisplay.devices import accelerometer as acc
from surfacedisplay.devices import head_tracker as ht
from surfacedisplay.devices import spectrometer as spm
from surfacedisplay.devices.base import RawTrafficLog, ThreadedDriver
from surfacedisplay.devices.head_tracker import TrackerTransform
from surfacedisplay.errors import InputError
from surfacedisplay.lab.booth_light import SimulatedBoothLight
from surfacedisplay.lighting.booth import LightBooth
from surfacedisplay.lighting.classify import BoothLightMonitor, SourceClassifier, load_reference_spectra
from surfacedisplay.spectral.basis import ChannelBasis

#: A device's raw-traffic log (None: the hardware file names no log folder).
_RawLog: TypeAlias = RawTrafficLog | None

#: The limits of a hardware file (bytes, nodes, depth).
HARDWARE_LIMITS = YAML_LIMITS

_DEVICE_PATH = Str(min_length=1, max_length=4096, description="serial device path (/dev/ttyUSB0, COM3)")
_PERIOD_S = Num(exclusive_minimum=0.0, description="seconds between readings")
_REFERENCES = Str(min_length=1, max_length=4096, description="CSV of each booth source's spectrum as this sensor "
                                                             "reports it (lighting.classify), relative to the file")

#: The ``spectrometer`` section, by driver.
SPECTROMETER = Tagged(
    {
        "ocean_optics": Obj({
            "serial_number": Field(Str(min_length=1, max_length=200, description="which one (first found if absent)")),
            "integration_time_ms": Field(Num(exclusive_minimum=0.0, description="integration time (milliseconds)")),
            "calibration": Field(Str(min_length=1, max_length=4096,
                                     description="CSV wavelength_nm,factor (radiance per count/s), relative to the "
                                                 "file")),
            "period_s": Field(_PERIOD_S),
            "references": Field(_REFERENCES),
        }, description="an Ocean Optics spectrometer (seabreeze)"),
        "pr655": Obj({"port": Field(_DEVICE_PATH, required=True), "period_s": Field(_PERIOD_S),
                      "references": Field(_REFERENCES)}, description="a PR-655 on a serial port"),
        "serial": Obj({"port": Field(_DEVICE_PATH, required=True), "period_s": Field(_PERIOD_S),
                       "baudrate": Field(Int(1, description="bits per second")), "references": Field(_REFERENCES)},
                      description="the serial booth spectrometer"),
    },
    tag="driver",
    description="the booth spectrometer",
)

_TRACKER_TO_WORLD = Obj(
    {
        "rotation_deg": Field(Vector(3, description="extrinsic x, y, z Euler angles (degrees)")),
        "matrix": Field(ListOf(Vector(3), 3, 3, description="3x3 rotation, columns the tracker axes in world axes")),
        "translation_m": Field(Vector(3, description="tracker origin in the world (metres)")),
        "eye_offset_m": Field(Vector(3, description="eye from the tracked point, tracker frame (metres)")),
    },
    description="the tracker frame in the world (devices.head_tracker.TrackerTransform.from_config)",
)

#: The ``head_tracker`` section, by driver.
HEAD_TRACKER = Tagged(
    {
        "opentrack": Obj({
            "host": Field(Str(min_length=1, max_length=200, description="bind address (default 127.0.0.1)")),
            "port": Field(Int(0, 65535, description="UDP port (default 4242)")),
            "rate_hz": Field(Num(exclusive_minimum=0.0, description="expected datagram rate (hertz)")),
            "tracker_to_world": Field(ByKind(_TRACKER_TO_WORLD.description, mapping=_TRACKER_TO_WORLD,
                                             null=Choice([None]))),
        }, description="opentrack's UDP output"),
    },
    tag="driver",
    description="the head tracker",
)

#: The ``accelerometer`` section, by driver.
ACCELEROMETER = Tagged(
    {
        "serial": Obj({
            "port": Field(_DEVICE_PATH, required=True),
            "baudrate": Field(Int(1, description="bits per second")),
            "sensor_to_display": Field(ListOf(Vector(3), 3, 3, description="3x3 rotation, sensor to display frame")),
            "sensor_to_display_deg": Field(Vector(3, description="x, y, z Euler angles, sensor to display frame "
                                                                 "(degrees)")),
        }, description="a serial accelerometer"),
    },
    tag="driver",
    description="the accelerometer on the display",
)

#: The fields of a sensors' hardware file (a larger lab file can include them).
HARDWARE_FIELDS = {
    "spectrometer": Field(SPECTROMETER),
    "head_tracker": Field(HEAD_TRACKER),
    "accelerometer": Field(ACCELEROMETER),
    "raw_log_dir": Field(Str(min_length=1, max_length=4096, description="folder of the raw-traffic logs, relative "
                                                                        "to the file")),
}

#: The schema of a sensors' hardware file.
HARDWARE = Obj(HARDWARE_FIELDS, description="SurfaceDisplay sensors: which driver and port each uses")

#: Device sections and the drivers each accepts.
DRIVERS: dict[str, tuple[str, ...]] = {
    kind: tuple(spec.variants) for kind, spec in
    (("spectrometer", SPECTROMETER), ("head_tracker", HEAD_TRACKER), ("accelerometer", ACCELEROMETER))
}

@dataclass(frozen=True)
class DeviceSpec:
    """One device section of the hardware file.

    Attributes
    ----------
    kind
        ``spectrometer``, ``head_tracker`` or ``accelerometer``.
    driver
        The driver name.
    options
        The section's other fields, checked.
    where
        ``file:line`` of the section, for messages.
    """

    kind: str
    driver: str
    options: dict[str, Any]
    where: str


@dataclass(frozen=True)
class HardwareConfig:
    """A loaded hardware file.

    Attributes
    ----------
    devices
        Kind to spec, for the devices the file names.
    raw_log_dir
        Where raw-traffic logs go; None for no logs.
    path
        The file (None for the built-in simulated set).
    """

    devices: dict[str, DeviceSpec] = field(default_factory=dict)
    raw_log_dir: Path | None = None
    path: Path | None = None

    @classmethod
    def all_simulated(cls) -> HardwareConfig:
        """All three devices with their default drivers (for ``--simulate`` without a file)."""
        return cls(
            devices={
                "spectrometer": DeviceSpec("spectrometer", "serial", {"port": "(twin)"}, "<built-in>"),
                "head_tracker": DeviceSpec("head_tracker", "opentrack", {}, "<built-in>"),
                "accelerometer": DeviceSpec("accelerometer", "serial", {"port": "(twin)"}, "<built-in>"),
            }
        )


# -- loading ----------------------------------------------------------------------------------------


def load_hardware(path: str | Path) -> HardwareConfig:
    """Read and check a hardware file.

    Parameters
    ----------
    path
        The YAML file.

    Returns
    -------
    HardwareConfig

    Raises
    ------
    ConfigError
        One line naming the file, line, column and field of the first problem.
    """
    document = load_yaml(path, HARDWARE, limits=HARDWARE_LIMITS, empty="empty hardware file")
    return build_hardware(document, Path(path))


def build_hardware(document: Document, path: Path, at: tuple[str | int, ...] = ()) -> HardwareConfig:
    """The :class:`HardwareConfig` of a checked document whose :data:`HARDWARE_FIELDS` are at ``at``.

    Parameters
    ----------
    document
        The checked document.
    path
        The file (relative paths in it resolve against its folder).
    at
        Where the device sections are in the document (``()``: at the top).

    Raises
    ------
    ConfigError
        At the field whose file cannot be read or whose value is refused.
    """
    data = document.data
    for part in at:
        data = data[part]
    base = path.parent
    devices: dict[str, DeviceSpec] = {}
    for kind in DRIVERS:
        if kind not in data:
            continue
        section = dict(data[kind])
        driver = section.pop("driver")
        options = _options(document, at + (kind,), section, base)
        devices[kind] = DeviceSpec(kind, driver, options, _section_where(document, at, kind))
    if not devices:
        raise document.error(at, f"names no device (sections: {', '.join(DRIVERS)})")
    raw_log_dir = data.get("raw_log_dir")
    return HardwareConfig(devices=devices, raw_log_dir=_relative(raw_log_dir, base) if raw_log_dir else None,
                          path=path)


def _section_where(document: Document, at: tuple[str | int, ...], kind: str) -> str:
    """``file:line`` of a section's key."""
    parent = document.at(at)
    line, _ = key_position(parent, kind)
    return f"{document.file}:{line}"


def _relative(text: str, base: Path) -> Path:
    return Path(text) if Path(text).is_absolute() else base / text


def _options(document: Document, at: tuple[str | int, ...], section: dict[str, Any], base: Path) -> dict[str, Any]:
    """A device section's options, files read and matrices built (the schema checked the rest)."""
    options = dict(section)
    if "calibration" in options:
        options["calibration"] = _read_calibration(document, at + ("calibration",), options["calibration"], base)
    if "references" in options:
        options["references"] = _read_references(document, at + ("references",), options["references"], base)
    if "tracker_to_world" in options:
        options["tracker_to_world"] = _tracker_transform(document, at + ("tracker_to_world",),
                                                         options["tracker_to_world"])
    if "sensor_to_display" in options and "sensor_to_display_deg" in options:
        raise document.error(at + ("sensor_to_display",), "give sensor_to_display or sensor_to_display_deg, not both")
    if "sensor_to_display_deg" in options:
        angles = np.asarray(options.pop("sensor_to_display_deg"), dtype=float)
        options["sensor_to_display"] = Rotation.from_euler("xyz", angles, degrees=True).as_matrix()
    elif "sensor_to_display" in options:
        matrix = np.asarray(options["sensor_to_display"], dtype=float)
        if not np.allclose(matrix @ matrix.T, np.eye(3), atol=1e-6) or not np.linalg.det(matrix) > 0:
            raise document.error(at + ("sensor_to_display",), "must be a 3x3 rotation matrix")
        options["sensor_to_display"] = matrix
    return options


def _tracker_transform(document: Document, at: tuple[str | int, ...], value: dict[str, Any] | None) -> TrackerTransform:
    name = ".".join(str(part) for part in at)
    if value is not None and "rotation_deg" in value and "matrix" in value:
        raise document.error(at + ("matrix",), "give rotation_deg or matrix, not both")
    try:
        return TrackerTransform.from_config(value, where=name)
    except InputError as error:  # a matrix that is no rotation (the schema checked the shapes)
        text = str(error)
        for key in value or {}:
            if text.startswith(f"{name}.{key}: "):
                raise document.error(at + (key,), text[len(f"{name}.{key}: "):]) from None
        raise document.error(at, text.removeprefix(f"{name}: ")) from None


def _read_calibration(document: Document, at: tuple[str | int, ...], value: str,
                      base: Path) -> tuple[np.ndarray, np.ndarray]:
    """An Ocean Optics calibration: CSV rows ``wavelength_nm,factor`` (``#`` comments)."""
    path = _relative(value, base)
    try:
        text = read_text(path, MAX_TABLE_BYTES)
        table = np.loadtxt(io.StringIO(text), delimiter=",", ndmin=2, comments="#")
    except ConfigError as error:
        raise document.error(at, f"cannot read calibration: {error}") from None
    except ValueError as error:
        raise document.error(at, f"cannot read calibration {path}: {error}") from None
    if table.shape[1] != 2 or table.shape[0] < 2 or not np.all(np.isfinite(table)):
        raise document.error(at, f"{path}: need rows of wavelength_nm,factor")
    if np.any(np.diff(table[:, 0]) <= 0) or np.any(table[:, 1] < 0):
        raise document.error(at, f"{path}: wavelengths must increase and factors be >= 0")
    return table[:, 0].copy(), table[:, 1].copy()


def _read_references(document: Document, at: tuple[str | int, ...], value: str, base: Path) -> dict[str, np.ndarray]:
    try:
        return load_reference_spectra(_relative(value, base))
    except InputError as error:
        raise document.error(at, f"cannot read reference spectra: {error}") from None

# -- opening -----------------------------------------------------------------------------------------


class DeviceSet:
    """The drivers of a hardware configuration (and their twins when simulated).

    Attributes
    ----------
    spectrometer, head_tracker, accelerometer
        The drivers (None for a device the configuration leaves out).
    twins
        Kind to twin, when simulated (each kind has its own twin class:
        :class:`~surfacedisplay.devices.spectrometer.BoothSpectrometerTwin` or
        :class:`~surfacedisplay.devices.spectrometer.SeabreezeTwin`,
        :class:`~surfacedisplay.devices.head_tracker.OpenTrackTwin`,
        :class:`~surfacedisplay.devices.accelerometer.AccelerometerTwin`).
    booth_light
        The simulated booth light the spectrometer twin watches (switch its
        source to simulate the booth); None unless simulated.
    simulated
        Whether twins are used.
    references
        Each booth source's spectrum as the spectrometer reports it (for the
        source classifier): the simulated booth's, or the hardware file's
        ``references``; None when neither is known.
    """

    def __init__(self) -> None:
        self.spectrometer: ThreadedDriver[spm.BoothSpectrum] | None = None
        self.head_tracker: ht.HeadTracker | None = None
        self.accelerometer: acc.Accelerometer | None = None
        self.twins: dict[str, Any] = {}
        self.booth_light: SimulatedBoothLight | None = None
        self.simulated = False
        self.references: dict[str, np.ndarray] | None = None
        self._logs: list[RawTrafficLog] = []

    @property
    def drivers(self) -> dict[str, ThreadedDriver[Any]]:
        """Kind to driver for the devices in use."""
        found: dict[str, ThreadedDriver[Any] | None] = {
            "spectrometer": self.spectrometer,
            "head_tracker": self.head_tracker,
            "accelerometer": self.accelerometer,
        }
        return {kind: driver for kind, driver in found.items() if driver is not None}

    def start(self) -> DeviceSet:
        """Start the twins, then the drivers (twins that send to a driver's UDP port start once it is bound)."""
        for kind, twin in self.twins.items():
            if kind != "head_tracker" and hasattr(twin, "start"):
                twin.start()
        for driver in self.drivers.values():
            driver.start()
        tracker, tracker_twin = self.head_tracker, self.twins.get("head_tracker")
        if tracker is not None and tracker_twin is not None:
            tracker.wait_connected(10.0)
            tracker_twin.target = tracker.address
            tracker_twin.start()
        return self

    def close(self) -> None:
        """Stop the drivers, then the twins, and close the logs."""
        for driver in self.drivers.values():
            driver.close()
        for twin in self.twins.values():
            close = getattr(twin, "close", None)
            if close is not None:
                close()
        for log in self._logs:
            log.close()

    def __enter__(self) -> DeviceSet:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.close()

    def status(self) -> dict[str, Any]:
        """Each driver's :meth:`~surfacedisplay.devices.base.ThreadedDriver.status`."""
        return {kind: driver.status() for kind, driver in self.drivers.items()}

    def booth_monitor(self, booth: LightBooth | None = None) -> BoothLightMonitor | None:
        """The source classifier running on the spectrometer's samples (None without a spectrometer).

        Parameters
        ----------
        booth
            Whose source spectra to classify against when :attr:`references`
            is None (None: the shipped booth's).
        """
        if self.spectrometer is None:
            return None
        classifier = SourceClassifier(self.references) if self.references else SourceClassifier.for_booth(booth)
        return BoothLightMonitor(self.spectrometer, classifier)


def open_devices(
    config: HardwareConfig | None, *, simulate: bool = False, basis: ChannelBasis | None = None
) -> DeviceSet:
    """Make the drivers of ``config`` (and twins with ``simulate``); call :meth:`DeviceSet.start`.

    Parameters
    ----------
    config
        A loaded hardware file; all three devices when None (requires ``simulate``).
    simulate
        Use each device's twin instead of the hardware.
    basis
        Channel basis the spectrometer projects on.

    Returns
    -------
    DeviceSet
        Not started.

    Raises
    ------
    InputError
        When no configuration is given without ``simulate``.
    """
    if config is None:
        if not simulate:
            raise InputError("no hardware file: give --hardware HW.yaml or --simulate")
        config = HardwareConfig.all_simulated()
    devices = DeviceSet()
    devices.simulated = simulate

    def log_for(kind: str) -> _RawLog:
        if config.raw_log_dir is None:
            return None
        log = RawTrafficLog(Path(config.raw_log_dir) / f"{kind}.log")
        devices._logs.append(log)
        return log

    # in the order of DRIVERS, the order of the sections in a loaded configuration
    specs = config.devices
    if "spectrometer" in specs:
        devices.spectrometer = _spectrometer(specs["spectrometer"], devices, simulate, basis, log_for("spectrometer"))
    if "head_tracker" in specs:
        devices.head_tracker = _head_tracker(specs["head_tracker"], devices, simulate, log_for("head_tracker"))
    if "accelerometer" in specs:
        devices.accelerometer = _accelerometer(specs["accelerometer"], devices, simulate, log_for("accelerometer"))
    return devices


def _spectrometer(
    spec: DeviceSpec, devices: DeviceSet, simulate: bool, basis: ChannelBasis | None, raw_log: _RawLog
) -> ThreadedDriver[spm.BoothSpectrum]:
    options = spec.options
    period_s = options.get("period_s")
    devices.references = options.get("references")
    if simulate:
        light = devices.booth_light = SimulatedBoothLight()
        devices.references = dict(light.sources)
        if spec.driver == "ocean_optics":
            seabreeze_twin = spm.SeabreezeTwin(light)
            devices.twins["spectrometer"] = seabreeze_twin
            return spm.OceanOpticsSpectrometer(
                integration_time_s=options.get("integration_time_ms", 100.0) * 1e-3,
                period_s=period_s or 1.0 / spm.RATE_HZ,
                calibration=seabreeze_twin.calibration(),
                basis=basis,
                open_device=seabreeze_twin.open,
                raw_log=raw_log,
            )
        serial_twin = spm.BoothSpectrometerTwin(light)
        devices.twins["spectrometer"] = serial_twin
        return spm.SerialBoothSpectrometer(
            serial_twin.path, period_s=period_s or 1.0 / spm.RATE_HZ, basis=basis, raw_log=raw_log
        )
    if spec.driver == "ocean_optics":
        return spm.OceanOpticsSpectrometer(
            options.get("serial_number"),
            integration_time_s=options.get("integration_time_ms", 100.0) * 1e-3,
            period_s=period_s or 1.0 / spm.RATE_HZ,
            calibration=options.get("calibration"),
            basis=basis,
            raw_log=raw_log,
        )
    if spec.driver == "pr655":
        return spm.PR655Spectrometer(options["port"], period_s=period_s or 5.0, basis=basis, raw_log=raw_log)
    return spm.SerialBoothSpectrometer(
        options["port"],
        period_s=period_s or 1.0 / spm.RATE_HZ,
        baudrate=options.get("baudrate", 115200),
        basis=basis,
        raw_log=raw_log,
    )


def _head_tracker(spec: DeviceSpec, devices: DeviceSet, simulate: bool, raw_log: _RawLog) -> ht.HeadTracker:
    options = spec.options
    rate_hz = options.get("rate_hz", 120.0)
    transform = options.get("tracker_to_world")
    if simulate:
        # The twin sends to whatever port the driver binds; a free loopback port, never 4242's owner.
        driver = ht.HeadTracker("127.0.0.1", 0, transform=transform, rate_hz=rate_hz, raw_log=raw_log)
        devices.twins["head_tracker"] = ht.OpenTrackTwin(
            ("127.0.0.1", 0), ht.HeadPath.constant([0.0, 0.0, 60.0, 0.0, 0.0, 0.0]), rate_hz=rate_hz
        )
        return driver
    return ht.HeadTracker(
        options.get("host", "127.0.0.1"),
        options.get("port", ht.DEFAULT_PORT),
        transform=transform,
        rate_hz=rate_hz,
        raw_log=raw_log,
    )


def _accelerometer(spec: DeviceSpec, devices: DeviceSet, simulate: bool, raw_log: _RawLog) -> acc.Accelerometer:
    options = spec.options
    mount = options.get("sensor_to_display")
    if simulate:
        twin = acc.AccelerometerTwin(math.radians(20.0), 0.0, sensor_to_display=mount)
        devices.twins["accelerometer"] = twin
        return acc.Accelerometer(twin.path, sensor_to_display=mount, raw_log=raw_log)
    return acc.Accelerometer(
        options["port"], baudrate=options.get("baudrate", 115200), sensor_to_display=mount, raw_log=raw_log
    )
