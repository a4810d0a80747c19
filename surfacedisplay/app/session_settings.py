"""What the ``surface_display`` presenter opens: display, calibration, sensors, and how the frames are paced.

:class:`SessionDisplaySettings` is built from the presenter's context
(:class:`experiments.session.presenter.PresenterContext`, duck-typed here:
the core never imports the engine) by :meth:`SessionDisplaySettings.from_context`:

* from a **lab hardware file** (``context.hardware`` with ``display``,
  ``sensors`` and ``simulate``, the ``LabHardware`` of
  :mod:`surfacedisplay.devices.lab_file`): :meth:`~SessionDisplaySettings.from_lab`
  takes ``display.monitor``, ``display.window_px``, ``display.calibration``,
  ``display.refresh_hz``, ``display.vsync``, ``sensors`` and ``simulate`` as
  they are;
* otherwise from the presenter's own settings (the ``presenter.settings`` of a
  session hardware file, ``context.settings``),
  :meth:`~SessionDisplaySettings.from_mapping`::

      presenter:
        kind: surface_display
        settings:
          window: [800, 600]        # or monitor: 0 for full screen
          simulate: true            # every sensor its twin
          calibration: cal.json     # absent + simulate: the simulated display
          sensors: sensors.yaml     # the sensors' hardware file (absent + simulate: all three twins)
          refresh_hz: 60
          vsync: true
          motion: sway              # simulated twins: static | sway | demo (default: sway when simulated)

The session's scene (:data:`DEFAULT_SCENE`, shipped in
``surfacedisplay/app/scenes``) gives the booth, the display's default pose and
the observer's default eye until the sensors deliver, the render settings and
the channel basis; a stimulus replaces its surface, and its surface's size is
the stimulus area the screens' cards cover.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any, Protocol

from surfacedisplay.config.suggest import did_you_mean
from surfacedisplay.errors import InputError
from surfacedisplay.lab.hardware import HardwareConfig, load_hardware
from surfacedisplay.lab.simulation import MOTIONS

#: The session display's scene file (package data).
DEFAULT_SCENE_FILE = "session_display.yaml"
#: How long :meth:`set_source` waits for the classifier to report a simulated booth switch, seconds.
SIMULATED_SOURCE_TIMEOUT_S = 10.0
#: How long it waits for the experimenter to switch a real booth, seconds.
REAL_SOURCE_TIMEOUT_S = 300.0


def default_scene() -> Path:
    """The shipped scene of the session display (``surfacedisplay/app/scenes/session_display.yaml``)."""
    return Path(str(resources.files("surfacedisplay.app").joinpath("scenes", DEFAULT_SCENE_FILE)))


class DisplaySection(Protocol):
    """The ``display`` section of a lab hardware file (``DisplaySettings``)."""

    monitor: int
    window_px: tuple[int, int] | None
    calibration: Path | None
    refresh_hz: float | None
    vsync: bool


class LabFile(Protocol):
    """What this module reads of a lab hardware file (``LabHardware``)."""

    simulate: bool
    display: DisplaySection
    sensors: HardwareConfig | None


@dataclass(frozen=True)
class SessionDisplaySettings:
    """What the session presenter opens (module docstring).

    Attributes
    ----------
    monitor
        Monitor for full screen (glfw's order).
    window_px
        (W, H) of a window instead of full screen.
    calibration
        The display's calibration file (None: the simulated display, calibrated on the spot).
    simulate
        Every sensor is its twin.
    sensors
        The sensors' configuration (None with ``simulate``: all three twins).
    refresh_hz
        Pacing and dropped frames (None: the monitor's; 60 Hz where it reports none).
    vsync
        Swap on the retrace.
    scene
        The session display's scene (:func:`default_scene`).
    motion
        What the simulated twins do (``static``, ``sway``, ``demo``); None: ``sway`` when simulated.
    late_latch
        Pace the loop to the refresh (latch each frame as late as it can): a
        frame is not drawn faster than it can be shown, which leaves the CPU
        to the session between frames.
    source_timeout_s
        Longest wait for the booth to show a block's source (None: 10 s
        simulated, 300 s for a person switching a real booth).
    warmup_s
        Longest wait for the sensors' first samples.
    """

    monitor: int = 0
    window_px: tuple[int, int] | None = None
    calibration: Path | None = None
    simulate: bool = False
    sensors: HardwareConfig | None = None
    refresh_hz: float | None = None
    vsync: bool = True
    scene: Path | str | None = None
    motion: str | None = None
    late_latch: bool = True
    source_timeout_s: float | None = None
    warmup_s: float = 3.0

    def __post_init__(self) -> None:
        if self.motion is not None and self.motion not in MOTIONS:
            raise InputError(f"surface_display presenter: motion {self.motion!r} is not one of "
                             f"{', '.join(MOTIONS)}{did_you_mean(self.motion, MOTIONS)}")
        if self.motion not in (None, "static") and not self.simulate:
            raise InputError("surface_display presenter: motion moves the simulated twins; it needs simulate")
        if not self.simulate and self.sensors is None:
            raise InputError("surface_display presenter: name the sensors (a lab hardware file's sensor "
                             "sections) or simulate them")

    @property
    def scene_file(self) -> Path | str:
        """The scene the display renders stimuli in."""
        return default_scene() if self.scene is None else self.scene

    @property
    def twin_motion(self) -> str:
        """The simulated twins' motion (``static`` without simulation)."""
        if not self.simulate:
            return "static"
        return "sway" if self.motion is None else self.motion

    @property
    def booth_timeout_s(self) -> float:
        """How long :meth:`set_source` waits for the booth."""
        if self.source_timeout_s is not None:
            return float(self.source_timeout_s)
        return SIMULATED_SOURCE_TIMEOUT_S if self.simulate else REAL_SOURCE_TIMEOUT_S

    @classmethod
    def from_lab(cls, lab: LabFile) -> SessionDisplaySettings:
        """The settings of a lab hardware file (``LabHardware``: its display section, sensors and ``simulate``)."""
        display = lab.display
        window = None if display.window_px is None else (int(display.window_px[0]), int(display.window_px[1]))
        return cls(monitor=int(display.monitor), window_px=window, calibration=display.calibration,
                   simulate=bool(lab.simulate), sensors=lab.sensors, refresh_hz=display.refresh_hz,
                   vsync=bool(display.vsync))

    @classmethod
    def from_mapping(cls, settings: Mapping[str, Any], base: Path | None = None) -> SessionDisplaySettings:
        """The settings of a session hardware file's ``presenter.settings`` (module docstring).

        Parameters
        ----------
        settings
            The mapping.
        base
            Folder that relative paths resolve against (the hardware file's).

        Raises
        ------
        InputError
            One line naming the bad key.
        """
        known = ("monitor", "window", "calibration", "simulate", "sensors", "refresh_hz", "vsync", "scene",
                 "motion", "late_latch", "source_timeout_s", "warmup_s")
        where = "surface_display presenter settings"
        for key in settings:
            if key not in known:
                raise InputError(f"{where}: unknown key {key!r}{did_you_mean(key, known)}; keys: {', '.join(known)}")
        values: dict[str, Any] = {}

        def path(key: str) -> Path | None:
            value = settings.get(key)
            if value is None:
                return None
            if not isinstance(value, str) or not value:
                raise InputError(f"{where}: {key}: expected a file name, got {value!r}")
            file = Path(value)
            return file if file.is_absolute() or base is None else base / file

        def flag(key: str) -> None:
            if key in settings:
                if not isinstance(settings[key], bool):
                    raise InputError(f"{where}: {key}: expected true or false, got {settings[key]!r}")
                values[key] = settings[key]

        def positive(key: str) -> None:
            value = settings.get(key)
            if value is not None:
                if isinstance(value, bool) or not isinstance(value, (int, float)) or not value > 0:
                    raise InputError(f"{where}: {key}: expected a positive number, got {value!r}")
                values[key] = float(value)

        monitor = settings.get("monitor", 0)
        if isinstance(monitor, bool) or not isinstance(monitor, int) or monitor < 0:
            raise InputError(f"{where}: monitor: expected a monitor number >= 0, got {monitor!r}")
        values["monitor"] = monitor
        window = settings.get("window")
        if window is not None:
            if (not isinstance(window, (list, tuple)) or len(window) != 2
                    or not all(isinstance(v, int) and not isinstance(v, bool) and v >= 1 for v in window)):
                raise InputError(f"{where}: window: expected [width, height] in pixels, got {window!r}")
            values["window_px"] = (int(window[0]), int(window[1]))
        values["calibration"] = path("calibration")
        scene = path("scene")
        if scene is not None:
            values["scene"] = scene
        sensors = path("sensors")
        if sensors is not None:
            values["sensors"] = load_hardware(sensors)
        for key in ("simulate", "vsync", "late_latch"):
            flag(key)
        for key in ("refresh_hz", "source_timeout_s", "warmup_s"):
            positive(key)
        if "motion" in settings:
            values["motion"] = str(settings["motion"])
        return cls(**values)

    @classmethod
    def from_context(cls, context: Any) -> SessionDisplaySettings:
        """The settings of a presenter context: its lab hardware file, else its presenter settings."""
        hardware = getattr(context, "hardware", None)
        if hardware is not None and hasattr(hardware, "display") and hasattr(hardware, "sensors"):
            return cls.from_lab(hardware)
        settings = getattr(context, "settings", None) or {}
        base = getattr(hardware, "path", None)
        return cls.from_mapping(settings, Path(base).parent if base is not None else None)
