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
spectrometer is the serial booth spectrometer twin. Every error in the file is
one :class:`~surfacedisplay.errors.InputError` line naming the file, line and
field.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from surfacedisplay.lab.booth_light import SimulatedBoothLight
from surfacedisplay.errors import InputError

#: Device sections and the drivers each accepts.
DRIVERS: dict[str, tuple[str, ...]] = {
    "spectrometer": ("ocean_optics", "pr655", "serial"),
    "head_tracker": ("opentrack",),
    "accelerometer": ("serial",),
}
#: Options each driver accepts besides ``driver``.
OPTIONS: dict[tuple[str, str], frozenset[str]] = {
    ("spectrometer", "ocean_optics"): frozenset(
        {"serial_number", "integration_time_ms", "calibration", "period_s", "references"}
    ),
    ("spectrometer", "pr655"): frozenset({"port", "period_s", "references"}),
    ("spectrometer", "serial"): frozenset({"port", "period_s", "baudrate", "references"}),
    ("head_tracker", "opentrack"): frozenset({"host", "port", "rate_hz", "tracker_to_world"}),
    ("accelerometer", "serial"): frozenset({"port", "baudrate", "sensor_to_display", "sensor_to_display_deg"}),
}
#: Options that must be given.
REQUIRED: dict[tuple[str, str], frozenset[str]] = {
    ("spectrometer", "pr655"): frozenset({"port"}),
    ("spectrometer", "serial"): frozenset({"port"}),
    ("accelerometer", "serial"): frozenset({"port"}),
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
    def all_simulated(cls) -> "HardwareConfig":
        """All three devices with their default drivers (for ``--simulate`` without a file)."""
        return cls(
            devices={
                "spectrometer": DeviceSpec("spectrometer", "serial", {"port": "(twin)"}, "<built-in>"),
                "head_tracker": DeviceSpec("head_tracker", "opentrack", {}, "<built-in>"),
                "accelerometer": DeviceSpec("accelerometer", "serial", {"port": "(twin)"}, "<built-in>"),
            }
        )


# -- loading ----------------------------------------------------------------------------------------


def _load_with_lines(path: Path) -> tuple[Any, dict[str, int]]:
    import yaml

    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as error:
        raise InputError(f"{path}: cannot read hardware file: {error}") from None
    try:
        data = yaml.safe_load(text)
        node = yaml.compose(text, Loader=yaml.SafeLoader)
    except yaml.MarkedYAMLError as error:
        mark = error.problem_mark
        line = f":{mark.line + 1}" if mark is not None else ""
        raise InputError(f"{path}{line}: not valid YAML: {error.problem}") from None
    except yaml.YAMLError as error:
        raise InputError(f"{path}: not valid YAML: {error}") from None
    lines: dict[str, int] = {}

    def walk(current: Any, prefix: str) -> None:
        if isinstance(current, yaml.MappingNode):
            for key, value in current.value:
                name = f"{prefix}{key.value}"
                lines[name] = key.start_mark.line + 1
                walk(value, name + ".")

    walk(node, "")
    return data, lines


class _Where:
    def __init__(self, path: Path, lines: dict[str, int]) -> None:
        self.path = path
        self.lines = lines

    def at(self, field_name: str) -> str:
        line = self.lines.get(field_name)
        if line is None and "." in field_name:
            line = self.lines.get(field_name.rsplit(".", 1)[0])
        return f"{self.path}:{line}" if line is not None else str(self.path)

    def error(self, field_name: str, message: str) -> InputError:
        return InputError(f"{self.at(field_name)}: {field_name}: {message}")


def _positive(value: Any, field_name: str, where: _Where) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) or value <= 0:
        raise where.error(field_name, f"must be a positive number, got {value!r}")
    return float(value)


def _check_options(kind: str, driver: str, section: Mapping[str, Any], where: _Where, base: Path) -> dict[str, Any]:
    options = {key: value for key, value in section.items() if key != "driver"}
    allowed = OPTIONS[(kind, driver)]
    for key in options:
        if key not in allowed:
            raise where.error(f"{kind}.{key}", f"unknown field for driver {driver!r} (known: {', '.join(sorted(allowed))})")
    for key in REQUIRED.get((kind, driver), frozenset()):
        if key not in options:
            raise where.error(f"{kind}.driver", f"driver {driver!r} needs {key!r}")
    checked: dict[str, Any] = {}
    for key, value in options.items():
        name = f"{kind}.{key}"
        if key in ("port",) and kind != "head_tracker":
            if not isinstance(value, str) or not value:
                raise where.error(name, f"must be a device path, got {value!r}")
            checked[key] = value
        elif key == "port":
            if isinstance(value, bool) or not isinstance(value, int) or not 0 <= value <= 65535:
                raise where.error(name, f"must be a UDP port 0..65535, got {value!r}")
            checked[key] = value
        elif key in ("host", "serial_number"):
            if not isinstance(value, str) or not value:
                raise where.error(name, f"must be a non-empty string, got {value!r}")
            checked[key] = value
        elif key == "baudrate":
            if isinstance(value, bool) or not isinstance(value, int) or value <= 0:
                raise where.error(name, f"must be a positive integer, got {value!r}")
            checked[key] = value
        elif key in ("period_s", "rate_hz", "integration_time_ms"):
            checked[key] = _positive(value, name, where)
        elif key == "calibration":
            checked[key] = _load_calibration(value, name, where, base)
        elif key == "references":
            checked[key] = _load_references(value, name, where, base)
        elif key == "tracker_to_world":
            from surfacedisplay.devices.head_tracker import TrackerTransform

            try:
                checked[key] = TrackerTransform.from_config(value, where=name)
            except InputError as error:
                raise InputError(f"{where.at(name)}: {error}") from None
        elif key in ("sensor_to_display", "sensor_to_display_deg"):
            checked["sensor_to_display"] = _mount(key, value, name, where)
    if "sensor_to_display" in options and "sensor_to_display_deg" in options:
        raise where.error(f"{kind}.sensor_to_display", "give sensor_to_display or sensor_to_display_deg, not both")
    return checked


def _mount(key: str, value: Any, name: str, where: _Where) -> np.ndarray:
    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise where.error(name, "must be numbers") from None
    if key == "sensor_to_display_deg":
        if array.shape != (3,) or not np.all(np.isfinite(array)):
            raise where.error(name, f"must be 3 angles in degrees, got {value!r}")
        from scipy.spatial.transform import Rotation

        return Rotation.from_euler("xyz", array, degrees=True).as_matrix()
    if array.shape != (3, 3) or not np.allclose(array @ array.T, np.eye(3), atol=1e-6) or not np.linalg.det(array) > 0:
        raise where.error(name, "must be a 3x3 rotation matrix")
    return array


def _load_calibration(value: Any, name: str, where: _Where, base: Path) -> tuple[np.ndarray, np.ndarray]:
    if not isinstance(value, str) or not value:
        raise where.error(name, f"must be a file name, got {value!r}")
    path = Path(value) if Path(value).is_absolute() else base / value
    try:
        table = np.loadtxt(path, delimiter=",", ndmin=2, comments="#")
    except (OSError, ValueError) as error:
        raise where.error(name, f"cannot read calibration {path}: {error}") from None
    if table.shape[1] != 2 or table.shape[0] < 2 or not np.all(np.isfinite(table)):
        raise where.error(name, f"{path}: need rows of wavelength_nm,factor")
    if np.any(np.diff(table[:, 0]) <= 0) or np.any(table[:, 1] < 0):
        raise where.error(name, f"{path}: wavelengths must increase and factors be >= 0")
    return table[:, 0].copy(), table[:, 1].copy()


def _load_references(value: Any, name: str, where: _Where, base: Path) -> dict[str, np.ndarray]:
    from surfacedisplay.lighting.classify import load_reference_spectra

    if not isinstance(value, str) or not value:
        raise where.error(name, f"must be a file name, got {value!r}")
    path = Path(value) if Path(value).is_absolute() else base / value
    try:
        return load_reference_spectra(path)
    except InputError as error:
        raise where.error(name, str(error)) from None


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
    InputError
        One line naming the file, line and field of the first problem.
    """
    path = Path(path)
    data, lines = _load_with_lines(path)
    where = _Where(path, lines)
    if data is None:
        raise InputError(f"{path}: empty hardware file")
    if not isinstance(data, dict):
        raise InputError(f"{path}:1: a hardware file is a mapping of device sections, got {type(data).__name__}")
    devices: dict[str, DeviceSpec] = {}
    raw_log_dir = None
    for key, section in data.items():
        if key == "raw_log_dir":
            if not isinstance(section, str) or not section:
                raise where.error(key, f"must be a folder name, got {section!r}")
            raw_log_dir = Path(section) if Path(section).is_absolute() else path.parent / section
            continue
        if key not in DRIVERS:
            known = ", ".join([*DRIVERS, "raw_log_dir"])
            raise where.error(str(key), f"unknown section (known: {known})")
        if not isinstance(section, dict):
            raise where.error(key, f"must be a mapping with a driver, got {section!r}")
        driver = section.get("driver")
        if driver is None:
            raise where.error(key, "missing 'driver'")
        if driver not in DRIVERS[key]:
            raise where.error(f"{key}.driver", f"unknown driver {driver!r} (known: {', '.join(DRIVERS[key])})")
        options = _check_options(key, driver, section, where, path.parent)
        devices[key] = DeviceSpec(key, driver, options, where.at(key))
    if not devices:
        raise InputError(f"{path}: names no device (sections: {', '.join(DRIVERS)})")
    return HardwareConfig(devices=devices, raw_log_dir=raw_log_dir, path=path)


# -- opening -----------------------------------------------------------------------------------------


class DeviceSet:
    """The drivers of a hardware configuration (and their twins when simulated).

    Attributes
    ----------
    spectrometer, head_tracker, accelerometer
        The drivers (None for a device the configuration leaves out).
    twins
        Kind to twin, when simulated.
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
        self.spectrometer: Any = None
        self.head_tracker: Any = None
        self.accelerometer: Any = None
        self.twins: dict[str, Any] = {}
        self.booth_light: Any = None
        self.simulated = False
        self.references: dict[str, np.ndarray] | None = None
        self._logs: list[Any] = []

    @property
    def drivers(self) -> dict[str, Any]:
        """Kind to driver for the devices in use."""
        found = {
            "spectrometer": self.spectrometer,
            "head_tracker": self.head_tracker,
            "accelerometer": self.accelerometer,
        }
        return {kind: driver for kind, driver in found.items() if driver is not None}

    def start(self) -> "DeviceSet":
        """Start the twins, then the drivers (twins that send to a driver's UDP port start once it is bound)."""
        for kind, twin in self.twins.items():
            if kind != "head_tracker" and hasattr(twin, "start"):
                twin.start()
        for driver in self.drivers.values():
            driver.start()
        if "head_tracker" in self.twins:
            tracker = self.head_tracker
            tracker.wait_connected(10.0)
            twin = self.twins["head_tracker"]
            twin.target = tracker.address
            twin.start()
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

    def __enter__(self) -> "DeviceSet":
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.close()

    def status(self) -> dict[str, Any]:
        """Each driver's :meth:`~surfacedisplay.devices.base.ThreadedDriver.status`."""
        return {kind: driver.status() for kind, driver in self.drivers.items()}


def open_devices(config: HardwareConfig | None, *, simulate: bool = False, basis: Any = None) -> DeviceSet:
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
    from surfacedisplay.devices.base import RawTrafficLog

    if config is None:
        if not simulate:
            raise InputError("no hardware file: give --hardware HW.yaml or --simulate")
        config = HardwareConfig.all_simulated()
    devices = DeviceSet()
    devices.simulated = simulate

    def log_for(kind: str) -> Any:
        if config.raw_log_dir is None:
            return None
        log = RawTrafficLog(Path(config.raw_log_dir) / f"{kind}.log")
        devices._logs.append(log)
        return log

    for kind, spec in config.devices.items():
        maker = {"spectrometer": _spectrometer, "head_tracker": _head_tracker, "accelerometer": _accelerometer}[kind]
        driver = maker(spec, devices, simulate, basis, log_for(kind))
        setattr(devices, kind, driver)
    return devices


def _spectrometer(spec: DeviceSpec, devices: DeviceSet, simulate: bool, basis: Any, raw_log: Any) -> Any:
    from surfacedisplay.devices import spectrometer as spm

    options = spec.options
    period_s = options.get("period_s")
    devices.references = options.get("references")
    if simulate:
        devices.booth_light = SimulatedBoothLight()
        devices.references = dict(devices.booth_light.sources)
        if spec.driver == "ocean_optics":
            twin = spm.SeabreezeTwin(devices.booth_light)
            devices.twins["spectrometer"] = twin
            return spm.OceanOpticsSpectrometer(
                integration_time_s=options.get("integration_time_ms", 100.0) * 1e-3,
                period_s=period_s or 1.0 / spm.RATE_HZ,
                calibration=twin.calibration(),
                basis=basis,
                open_device=twin.open,
                raw_log=raw_log,
            )
        twin = spm.BoothSpectrometerTwin(devices.booth_light)
        devices.twins["spectrometer"] = twin
        return spm.SerialBoothSpectrometer(
            twin.path, period_s=period_s or 1.0 / spm.RATE_HZ, basis=basis, raw_log=raw_log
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


def _head_tracker(spec: DeviceSpec, devices: DeviceSet, simulate: bool, basis: Any, raw_log: Any) -> Any:
    from surfacedisplay.devices import head_tracker as ht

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


def _accelerometer(spec: DeviceSpec, devices: DeviceSet, simulate: bool, basis: Any, raw_log: Any) -> Any:
    from surfacedisplay.devices import accelerometer as acc

    options = spec.options
    mount = options.get("sensor_to_display")
    if simulate:
        twin = acc.AccelerometerTwin(math.radians(20.0), 0.0, sensor_to_display=mount)
        devices.twins["accelerometer"] = twin
        return acc.Accelerometer(twin.path, sensor_to_display=mount, raw_log=raw_log)
    return acc.Accelerometer(
        options["port"], baudrate=options.get("baudrate", 115200), sensor_to_display=mount, raw_log=raw_log
    )
