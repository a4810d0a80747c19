"""``surfacedisplay devices``: open the sensors of a hardware file (or their twins) and report them."""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from surfacedisplay.errors import DeviceError, InputError

if TYPE_CHECKING:
    from surfacedisplay.lighting.classify import BoothLightMonitor


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``devices`` subcommand."""
    parser = subparsers.add_parser(
        "devices",
        help="check the sensors: connection, staleness, sample age, drop counters, latest values",
        description="Open the devices of a hardware file (or, with --simulate, their simulated twins), "
        "read them for a while and report each one's state. Exits 3 when a device has no fresh sample.",
    )
    source = parser.add_mutually_exclusive_group(required=True)
    source.add_argument("--hardware", metavar="HW.yaml", help="hardware file naming each device's driver and port")
    source.add_argument("--simulate", action="store_true", help="use the simulated twins")
    parser.add_argument("--seconds", type=float, default=2.0, help="how long to read (default 2)")
    parser.add_argument(
        "--record",
        metavar="SOURCE",
        help="average the spectrometer's spectra over --seconds as the reference of SOURCE (that source on)",
    )
    parser.add_argument(
        "--booth-source", metavar="SOURCE", help="with --simulate: the simulated booth's source (A, D50, D65, off)"
    )
    parser.add_argument("--out", metavar="REFS.csv", help="reference file --record writes (its other sources are kept)")
    parser.add_argument("--json", action="store_true", help="machine-readable output")
    parser.set_defaults(func=run)


def _latest_value(kind: str, driver: Any, monitor: BoothLightMonitor | None) -> dict[str, Any]:
    reading = driver.latest()
    if reading is None:
        return {}
    value = reading.value
    if kind == "accelerometer":
        return {
            "pitch_deg": math.degrees(value.pitch_rad),
            "roll_deg": math.degrees(value.roll_rad),
            "roll_defined": value.roll_defined,
        }
    if kind == "head_tracker":
        return {"eye_m": [float(v) for v in value.eye_m]}
    from surfacedisplay.spectral import luminance_cd_m2  # noqa: PLC0415 - loaded when the command runs

    state = monitor.state() if monitor is not None else None
    return {
        "luminance": float(luminance_cd_m2(value.spectrum)),
        "source": None if state is None else state.source,
    }


def run(args: argparse.Namespace) -> int:
    """Handler of ``surfacedisplay devices``."""
    from surfacedisplay.lab import hardware  # noqa: PLC0415 - loaded when the command runs

    if not (args.seconds >= 0 and math.isfinite(args.seconds)):
        raise InputError(f"--seconds must be a non-negative number, got {args.seconds}")
    if (args.record is None) != (args.out is None):
        raise InputError("--record SOURCE and --out REFS.csv go together")
    config = hardware.load_hardware(args.hardware) if args.hardware else None
    devices = hardware.open_devices(config, simulate=args.simulate)
    if args.record is not None and devices.spectrometer is None:
        raise InputError("--record needs a spectrometer in the hardware file")
    if args.booth_source is not None:
        if devices.booth_light is None:
            raise InputError("--booth-source needs --simulate and a spectrometer")
        devices.booth_light.switch(args.booth_source)
    monitor = devices.booth_monitor()
    recorded: list[np.ndarray] = []
    if devices.spectrometer is not None and args.record is not None:
        devices.spectrometer.add_listener(lambda sample: recorded.append(sample.value.spectrum))
    with devices:
        time.sleep(args.seconds)
        report = {}
        for kind, driver in devices.drivers.items():
            entry = driver.status()
            entry["latest"] = _latest_value(kind, driver, monitor)
            report[kind] = entry
    if args.record is not None:
        _write_reference(args.record, args.out, recorded)
    if args.json:
        print(json.dumps({"simulated": devices.simulated, "devices": report}, indent=2))
    else:
        for kind, entry in report.items():
            counters = entry["counters"]
            age = "never" if entry["age_s"] is None else f"{entry['age_s'] * 1000:.0f} ms"
            state = "stale" if entry["stale"] else "fresh"
            link = "connected" if entry["connected"] else "disconnected"
            latest = ", ".join(f"{k}={_short(v)}" for k, v in entry["latest"].items())
            print(
                f"{kind:14s} {link:12s} {state:5s} age {age:>7s}  accepted {counters['accepted']:5d}  "
                f"dropped {sum(counters['dropped'].values()):3d}  {latest}"
            )
            if entry["last_error"] and not entry["connected"]:
                print(f"{'':14s} last error: {entry['last_error']}", file=sys.stderr)
    # Exit 3 (a device problem) when any device has no fresh sample at the end.
    return 3 if any(entry["stale"] for entry in report.values()) else 0


def _write_reference(source: str, out: str, spectra: list[np.ndarray]) -> None:
    from surfacedisplay.lighting import classify  # noqa: PLC0415 - loaded when the command runs

    if not spectra:
        raise DeviceError(f"--record {source}: the spectrometer sent no spectrum; nothing written to {out}")
    path = Path(out)
    existing = classify.load_reference_spectra(path) if path.exists() else {}
    existing[source] = np.mean(np.asarray(spectra), axis=0)
    classify.save_reference_spectra(path, existing)
    print(f"recorded {source} from {len(spectra)} spectra into {path}", file=sys.stderr)


def _short(value: Any) -> str:
    if isinstance(value, float):
        return f"{value:.3g}"
    if isinstance(value, list):
        return "[" + ", ".join(f"{v:.3f}" for v in value) + "]"
    return str(value)
