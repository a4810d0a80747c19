"""The sensor state a frame takes: a non-blocking snapshot of every device.

The live loop calls :meth:`SensorHub.snapshot` once per frame, at the *latch*
(just before the frame's scene is built). A snapshot copies each driver's
latest good sample (:meth:`~surfacedisplay.devices.base.ThreadedDriver.latest`,
which only takes the driver's lock for a copy) and the booth state the source
classifier keeps (:class:`~surfacedisplay.lighting.classify.BoothLightMonitor`,
updated in the spectrometer's reader thread). Nothing here waits for a device:
a device with no new sample gives its last good one, marked stale once it is
older than the driver's stale limit; a device that never sent one gives None.
"""

from __future__ import annotations

import time
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from surfacedisplay.devices.base import ThreadedDriver
from surfacedisplay.lighting.classify import BoothLightMonitor

#: Device kinds in a snapshot (the sections of a hardware file).
KINDS = ("spectrometer", "head_tracker", "accelerometer")


@dataclass(frozen=True)
class DeviceReading:
    """The sample of one device a frame uses.

    Attributes
    ----------
    kind
        ``spectrometer``, ``head_tracker`` or ``accelerometer``.
    value
        The sample's value (:class:`~surfacedisplay.devices.head_tracker.HeadPose`,
        :class:`~surfacedisplay.devices.accelerometer.Tilt`, or for the
        spectrometer the :class:`~surfacedisplay.lighting.classify.BoothLightState`);
        None when the device never delivered a good sample (typed by the
        reading's ``kind``, hence ``Any``).
    index
        The driver's running number of the sample (None without one).
    arrival_ns
        :func:`time.perf_counter_ns` when the sample arrived (None without one).
    age_s
        Age of the sample at the snapshot (None without one).
    stale
        True when the sample is older than the driver's stale limit, or absent.
    connected
        Whether the driver's transport is open.
    seq
        The device's own sequence number of the sample, where it numbers
        them (accelerometer, booth spectrometer); None otherwise.
    """

    kind: str
    value: Any
    index: int | None
    arrival_ns: int | None
    age_s: float | None
    stale: bool
    connected: bool
    seq: int | None = None

    @property
    def present(self) -> bool:
        """Whether there is a sample at all."""
        return self.value is not None


@dataclass(frozen=True)
class SensorSnapshot:
    """All devices at one instant.

    Attributes
    ----------
    taken_ns
        :func:`time.perf_counter_ns` of the snapshot (the frame's latch).
    readings
        Kind to reading, for the devices in use.
    """

    taken_ns: int
    readings: dict[str, DeviceReading]

    def get(self, kind: str) -> DeviceReading | None:
        """The reading of ``kind``, None when that device is not in use."""
        return self.readings.get(kind)


class SensorHub:
    """Take non-blocking snapshots of a set of drivers.

    Parameters
    ----------
    drivers
        Kind to driver (:attr:`surfacedisplay.lab.hardware.DeviceSet.drivers`).
    booth_monitor
        The classifier running on the spectrometer's samples; its state is
        the spectrometer's reading. Required when a spectrometer is given.
    """

    def __init__(
        self, drivers: Mapping[str, ThreadedDriver[Any]], booth_monitor: BoothLightMonitor | None = None
    ) -> None:
        unknown = set(drivers) - set(KINDS)
        if unknown:
            raise ValueError(f"sensor hub: unknown device kind {sorted(unknown)[0]!r} (known: {', '.join(KINDS)})")
        if "spectrometer" in drivers and booth_monitor is None:
            raise ValueError("sensor hub: a spectrometer needs its booth monitor (the source classifier)")
        self.drivers = dict(drivers)
        self.booth_monitor = booth_monitor

    def snapshot(self) -> SensorSnapshot:
        """Copy every device's latest good sample (never waits for a device)."""
        now_ns = time.perf_counter_ns()
        readings = {}
        for kind, driver in self.drivers.items():
            if kind == "spectrometer" and self.booth_monitor is not None:  # the constructor checked it is there
                readings[kind] = self._booth_reading(self.booth_monitor, driver, now_ns)
            else:
                readings[kind] = self._driver_reading(kind, driver, now_ns)
        return SensorSnapshot(taken_ns=now_ns, readings=readings)

    @staticmethod
    def _driver_reading(kind: str, driver: ThreadedDriver[Any], now_ns: int) -> DeviceReading:
        reading = driver.latest()
        if reading is None:
            return DeviceReading(kind, None, None, None, None, True, bool(driver.connected))
        sample = reading.sample
        age_s = max(0.0, (now_ns - sample.arrival_ns) * 1e-9)
        seq = getattr(sample.value, "seq", None)
        return DeviceReading(
            kind,
            sample.value,
            sample.index,
            sample.arrival_ns,
            age_s,
            age_s > driver.stale_limit_s,
            bool(driver.connected),
            None if seq is None else int(seq),
        )

    @staticmethod
    def _booth_reading(monitor: BoothLightMonitor, driver: ThreadedDriver[Any], now_ns: int) -> DeviceReading:
        state = monitor.state()
        if state is None:
            return DeviceReading("spectrometer", None, None, None, None, True, bool(driver.connected))
        age_s = max(0.0, (now_ns - state.sample_arrival_ns) * 1e-9)
        latest = driver.latest()
        seq = None
        if latest is not None and latest.sample.index == state.sample_index:
            seq = getattr(latest.sample.value, "seq", None)
        return DeviceReading(
            "spectrometer",
            state,
            state.sample_index,
            state.sample_arrival_ns,
            age_s,
            age_s > driver.stale_limit_s,
            bool(driver.connected),
            None if seq is None else int(seq),
        )
