"""Head tracker: opentrack's "UDP over network" output, its driver and its twin.

The observer's head is tracked (ImpastoR section 3.3.1 used a TrackIR at
120 Hz); here any tracker that opentrack supports, at up to 250 Hz.

Wire protocol
-------------
opentrack's *UDP over network* output sends one datagram per frame to a UDP
port (4242 by default): 48 bytes, six IEEE-754 doubles in little-endian order::

    x, y, z            head position in centimetres (tracker frame)
    yaw, pitch, roll   head orientation in degrees

The driver binds ``127.0.0.1`` by default (opentrack on the same machine);
bind another address only for a tracker PC on a private link. A datagram of
the wrong size (shorter: partial, longer: garbage), with a non-finite value,
or with a position beyond ``max_position_cm`` or an angle beyond 360° is
counted and dropped.

Frames
------
The configured :class:`TrackerTransform` places the tracker's frame in the
booth's world frame (a :class:`surfacedisplay.geometry.Frame`); the eye
position is :func:`surfacedisplay.geometry.observer_from_tracker` of the
tracked point plus ``eye_offset_m`` (in the tracker frame: the offset between
the tracked headband and the eyes, the paper's "offsets"). The head
orientation is ``R · R_head`` with ``R_head`` built from yaw about y, then
pitch about x, then roll about z (intrinsic, opentrack's order).
"""

from __future__ import annotations

import math
import struct
import threading
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike
from scipy.spatial.transform import Rotation

from surfacedisplay.devices.base import (
    Backoff,
    DatagramFramer,
    DropReason,
    RawTrafficLog,
    Rejected,
    ThreadedDriver,
    UdpTransport,
    require_finite,
)
from surfacedisplay.devices.twin import UdpTwin
from surfacedisplay.errors import DeviceError, InputError
from surfacedisplay.geometry import Frame, observer_from_tracker

#: opentrack's default UDP port.
DEFAULT_PORT = 4242
#: Bytes of one datagram.
DATAGRAM_BYTES = 48
_FORMAT = struct.Struct("<6d")


def pack_pose(values: Iterable[float]) -> bytes:
    """One opentrack datagram from ``(x, y, z) cm, (yaw, pitch, roll) deg``."""
    return _FORMAT.pack(*(float(v) for v in values))


def _rotation_from_euler_deg(yaw_deg: float, pitch_deg: float, roll_deg: float) -> np.ndarray:
    return Rotation.from_euler("YXZ", [yaw_deg, pitch_deg, roll_deg], degrees=True).as_matrix()


@dataclass(frozen=True)
class TrackerTransform:
    """Where the tracker is in the booth's world frame.

    Attributes
    ----------
    frame
        The tracker's frame in world coordinates (origin in metres, axes).
    eye_offset_m
        From the tracked point to the eye, in the tracker frame, metres.
    """

    frame: Frame = field(default_factory=Frame.world)
    eye_offset_m: np.ndarray = field(default_factory=lambda: np.zeros(3))

    @classmethod
    def from_config(cls, config: Mapping[str, Any] | None, where: str = "tracker_to_world") -> TrackerTransform:
        """Build from a mapping (the hardware YAML's ``tracker_to_world``).

        Keys: ``rotation_deg`` (extrinsic x, y, z Euler angles in degrees) or
        ``matrix`` (3×3, columns the tracker axes in world axes),
        ``translation_m`` (3, the tracker origin in the world) and
        ``eye_offset_m`` (3, tracker frame); all optional.

        Raises
        ------
        InputError
            Naming ``where`` and the field when a value is malformed.
        """
        if config is None:
            return cls()
        if not isinstance(config, Mapping):
            raise InputError(f"{where}: expected a mapping, got {type(config).__name__}")
        unknown = set(config) - {"rotation_deg", "matrix", "translation_m", "eye_offset_m"}
        if unknown:
            raise InputError(f"{where}: unknown field {sorted(unknown)[0]!r}")
        if "rotation_deg" in config and "matrix" in config:
            raise InputError(f"{where}: give rotation_deg or matrix, not both")
        rotation = np.eye(3)
        if "rotation_deg" in config:
            angles = _vector(config["rotation_deg"], 3, f"{where}.rotation_deg")
            rotation = Rotation.from_euler("xyz", angles, degrees=True).as_matrix()
        if "matrix" in config:
            try:
                rotation = np.asarray(config["matrix"], dtype=float)
            except (TypeError, ValueError):
                raise InputError(f"{where}.matrix: not a 3x3 matrix of numbers") from None
            if rotation.shape != (3, 3) or not np.allclose(rotation @ rotation.T, np.eye(3), atol=1e-6) or not (
                np.linalg.det(rotation) > 0
            ):
                raise InputError(f"{where}.matrix: not a 3x3 rotation matrix")
            rotation = _orthonormalised(rotation)
        translation = _vector(config.get("translation_m", [0, 0, 0]), 3, f"{where}.translation_m")
        return cls(
            frame=Frame(translation, rotation),
            eye_offset_m=_vector(config.get("eye_offset_m", [0, 0, 0]), 3, f"{where}.eye_offset_m"),
        )

    def apply(self, values: Sequence[float]) -> tuple[np.ndarray, np.ndarray]:
        """World eye position (m) and head rotation for one datagram's values."""
        x, y, z, yaw, pitch, roll = (float(v) for v in values)
        eye = observer_from_tracker(np.array([x, y, z]) * 0.01, self.frame, self.eye_offset_m)
        head = self.frame.rotation @ _rotation_from_euler_deg(yaw, pitch, roll)
        return eye, head


def _orthonormalised(rotation: np.ndarray) -> np.ndarray:
    u, _, vt = np.linalg.svd(rotation)
    return u @ vt


def _vector(value: Any, size: int, where: str) -> np.ndarray:
    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"{where}: expected {size} numbers") from None
    if array.shape != (size,) or not np.all(np.isfinite(array)):
        raise InputError(f"{where}: expected {size} finite numbers, got {value!r}")
    return array


@dataclass(frozen=True)
class HeadPose:
    """One head-tracker sample in the booth's world frame.

    Attributes
    ----------
    eye_m
        Eye position in world coordinates, metres.
    rotation
        Head orientation, head axes to world axes.
    raw
        The datagram's six values (x, y, z cm; yaw, pitch, roll deg).
    """

    eye_m: np.ndarray
    rotation: np.ndarray
    raw: tuple[float, ...]


class HeadTracker(ThreadedDriver[HeadPose]):
    """Driver of opentrack's UDP output.

    Parameters
    ----------
    host
        Address to bind (``127.0.0.1`` by default).
    port
        UDP port; 0 binds a free port (tests), see :attr:`address`.
    transform
        Tracker-to-world transform.
    rate_hz
        Nominal datagram rate, for staleness.
    max_position_cm
        Larger positions are rejected.
    stale_after_periods, backoff, raw_log
        See :class:`~surfacedisplay.devices.base.ThreadedDriver`.
    """

    def __init__(
        self,
        host: str = "127.0.0.1",
        port: int = DEFAULT_PORT,
        *,
        transform: TrackerTransform | None = None,
        rate_hz: float = 120.0,
        max_position_cm: float = 1000.0,
        stale_after_periods: float = 10.0,
        backoff: Backoff | None = None,
        raw_log: RawTrafficLog | str | Path | None = None,
    ) -> None:
        if not rate_hz > 0:
            raise DeviceError(f"head tracker: rate must be positive, got {rate_hz}")
        self._udp = UdpTransport(host, port, max_datagram_bytes=512)
        super().__init__(
            "head_tracker",
            self._udp,
            DatagramFramer(),
            nominal_period_s=1.0 / rate_hz,
            stale_after_periods=stale_after_periods,
            backoff=backoff,
            raw_log=raw_log,
        )
        self.transform = transform if transform is not None else TrackerTransform()
        self.max_position_cm = float(max_position_cm)

    @property
    def address(self) -> tuple[str, int] | None:
        """The bound ``(host, port)`` once connected."""
        return self._udp.address

    def _decode(self, frame: bytes, arrival_ns: int) -> HeadPose:
        if len(frame) < DATAGRAM_BYTES:
            raise Rejected(DropReason.PARTIAL, f"{len(frame)} bytes")
        if len(frame) > DATAGRAM_BYTES:
            raise Rejected(DropReason.GARBAGE, f"{len(frame)} bytes")
        values = _FORMAT.unpack(frame)
        require_finite(values, "pose")
        if max(abs(v) for v in values[:3]) > self.max_position_cm or max(abs(v) for v in values[3:]) > 360.0:
            raise Rejected(DropReason.OUT_OF_RANGE, "position or angle out of range")
        eye, rotation = self.transform.apply(values)
        return HeadPose(eye_m=eye, rotation=rotation, raw=tuple(values))


class HeadPath:
    """A scripted head path: tracker values as a function of time.

    Parameters
    ----------
    times_s
        Increasing key times.
    poses
        (N, 6) tracker values at the key times (x, y, z cm; yaw, pitch, roll deg),
        interpolated linearly in between.
    loop
        Repeat after the last key time (else hold the last pose).
    """

    def __init__(self, times_s: ArrayLike, poses: ArrayLike, loop: bool = False) -> None:
        self.times_s = np.asarray(times_s, dtype=float)
        self.poses = np.asarray(poses, dtype=float)
        if self.times_s.ndim != 1 or self.poses.shape != (self.times_s.size, 6) or self.times_s.size == 0:
            raise InputError("head path: need N key times and an (N, 6) array of poses")
        if np.any(np.diff(self.times_s) <= 0):
            raise InputError("head path: key times must increase")
        self.loop = loop

    @classmethod
    def constant(cls, pose: ArrayLike) -> HeadPath:
        """A head that stays at ``pose``."""
        return cls([0.0], [np.asarray(pose, dtype=float)])

    @classmethod
    def sway(
        cls, centre: ArrayLike, amplitude_cm: ArrayLike, period_s: float, steps: int = 64
    ) -> HeadPath:
        """A sinusoidal sway of the position about ``centre`` (6 values)."""
        t = np.linspace(0.0, period_s, steps + 1)
        poses = np.tile(np.asarray(centre, dtype=float), (t.size, 1))
        poses[:, :3] += np.outer(np.sin(2 * math.pi * t / period_s), np.asarray(amplitude_cm, dtype=float))
        return cls(t, poses, loop=True)

    def __call__(self, t_s: float) -> np.ndarray:
        """Tracker values at time ``t_s`` since the path started."""
        t = float(t_s)
        if self.loop and self.times_s[-1] > 0:
            t = self.times_s[0] + (t - self.times_s[0]) % (self.times_s[-1] - self.times_s[0])
        return np.array([np.interp(t, self.times_s, self.poses[:, k]) for k in range(6)])


#: A head path: the six tracker values at a time in seconds (a :class:`HeadPath` is one).
PathFunction = Callable[[float], ArrayLike]


class OpenTrackTwin(UdpTwin):
    """Simulated tracker: sends opentrack datagrams from a scripted head path.

    Parameters
    ----------
    target
        ``(host, port)`` the driver listens on.
    path
        Head path; a head at the tracker origin when None.
    rate_hz
        Datagram rate (opentrack sends at the tracker's frame rate, up to 250 Hz).
    """

    def __init__(
        self,
        target: tuple[str, int],
        path: PathFunction | None = None,
        *,
        rate_hz: float = 250.0,
    ) -> None:
        super().__init__("opentrack", 1.0 / rate_hz, target)
        self._path_lock = threading.Lock()
        self._path: PathFunction = path if path is not None else HeadPath.constant([0.0] * 6)
        self._path_t0 = 0.0

    def set_path(self, path: PathFunction) -> None:
        """Follow ``path`` from now on (its time 0 is now)."""
        with self._path_lock:
            self._path = path
            self._path_t0 = self.device_time_s

    def move_to(self, pose: ArrayLike) -> None:
        """Hold the head at ``pose`` (x, y, z cm; yaw, pitch, roll deg)."""
        self.set_path(HeadPath.constant(pose))

    def pose_at(self, t_s: float) -> np.ndarray:
        """The path's tracker values at device time ``t_s``."""
        with self._path_lock:
            path, t0 = self._path, self._path_t0
        return np.asarray(path(t_s - t0), dtype=float)

    def _message(self, t_s: float) -> bytes:
        return pack_pose(self.pose_at(t_s))

    # -- faults ------------------------------------------------------------------------------
    def send_non_finite(self, count: int = 1) -> None:
        """Send ``count`` datagrams with a NaN in them."""
        for k in range(count):
            self.inject(pack_pose([math.nan if i == k % 6 else 0.0 for i in range(6)]))

    def send_truncated(self) -> None:
        """Send a datagram cut short."""
        self.inject(lambda: pack_pose(self.pose_at(self.device_time_s))[:30])

    def send_garbage(self, data: bytes = b"\xde\xad\xbe\xef" * 13) -> None:
        """Send a datagram of the wrong size."""
        self.inject(data)
