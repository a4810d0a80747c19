"""The three twins in a process of their own, as real devices outside the live process.

    python -m surfacedisplay.lab.twin_host OUT_DIR [--scene SCENE] [--motion demo] [--tracker-hz 250]

Used by ``surfacedisplay bench latency``: the booth spectrometer and the
accelerometer twins open pseudo-terminals, the opentrack twin sends to a
free UDP port on 127.0.0.1, they start at the scene's state and move with
the chosen motion (:mod:`surfacedisplay.lab.simulation`). The host writes

* ``OUT_DIR/hardware.yaml``: a hardware file naming those ports, for
  ``surfacedisplay live --hardware`` (the real drivers read the twins);
* ``OUT_DIR/references.csv``: the simulated booth's sources as its sensor
  sees them (the classifier's references, named in the hardware file);
* ``OUT_DIR/ready`` once the twins are running;

and, when its standard input closes (or on SIGTERM), ``OUT_DIR/sends.json``:
per device, the :func:`time.perf_counter_ns` of every message it sent and
the message's key (the sequence number; the six values for opentrack), for
:func:`surfacedisplay.app.latency.send_to_swap`. ``perf_counter_ns`` is
``CLOCK_MONOTONIC`` on Linux, one clock for every process of the machine.
"""

from __future__ import annotations

import argparse
import json
import signal
import socket
import struct
import sys
import threading
from pathlib import Path

import yaml

from surfacedisplay.devices.accelerometer import AccelerometerTwin
from surfacedisplay.devices.base import Rejected, split_checked_line
from surfacedisplay.devices.head_tracker import OpenTrackTwin
from surfacedisplay.devices.spectrometer import BoothSpectrometerTwin
from surfacedisplay.lab.booth_light import SimulatedBoothLight
from surfacedisplay.lab.hardware import DeviceSet
from surfacedisplay.lab.simulation import Choreography, place_twins
from surfacedisplay.lighting.classify import booth_sensor_spectra, save_reference_spectra
from surfacedisplay.render.scene import load_scene


def free_udp_port(host: str = "127.0.0.1") -> int:
    """A UDP port that nothing is bound to right now."""
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sock:
        sock.bind((host, 0))
        return int(sock.getsockname()[1])


def message_key(kind: str, message: bytes) -> int | tuple[float, ...] | None:
    """The key of a sent message: its sequence number, or the datagram's six values (None: neither can be read)."""
    if kind == "head_tracker":
        return struct.unpack("<6d", message)
    try:
        return int(split_checked_line(message.rstrip(b"\r\n"))[1])
    except (Rejected, ValueError, IndexError):
        return None


def write_hardware(
    out: Path, spectrometer_port: str, accelerometer_port: str, tracker_port: int, tracker_hz: float
) -> Path:
    """The hardware file naming the twins' ports."""
    path = out / "hardware.yaml"
    document = {
        "spectrometer": {"driver": "serial", "port": spectrometer_port, "references": "references.csv"},
        "head_tracker": {
            "driver": "opentrack", "host": "127.0.0.1", "port": tracker_port, "rate_hz": float(tracker_hz)
        },
        "accelerometer": {"driver": "serial", "port": accelerometer_port},
    }
    path.write_text(yaml.safe_dump(document, sort_keys=False), encoding="utf-8")
    return path


def main(argv: list[str] | None = None) -> int:
    """Run the twins until standard input closes (see the module docstring)."""
    parser = argparse.ArgumentParser(
        prog="python -m surfacedisplay.lab.twin_host", description=__doc__.split("\n\n")[0]
    )
    parser.add_argument("out", help="folder for hardware.yaml, references.csv, ready and sends.json")
    parser.add_argument("--scene", default="gloss_sweep", help="scene whose state the twins start at")
    parser.add_argument("--motion", choices=("static", "demo"), default="demo")
    parser.add_argument("--tracker-hz", type=float, default=250.0)
    args = parser.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    scene = load_scene(args.scene)

    light = SimulatedBoothLight(booth_sensor_spectra(scene.booth))
    devices = DeviceSet()
    devices.simulated = True
    devices.booth_light = light
    tracker_port = free_udp_port()
    devices.twins = {
        "spectrometer": BoothSpectrometerTwin(light),
        "head_tracker": OpenTrackTwin(("127.0.0.1", tracker_port), rate_hz=args.tracker_hz),
        "accelerometer": AccelerometerTwin(),
    }
    place_twins(devices, scene)
    save_reference_spectra(out / "references.csv", light.sources)
    spectrometer, accelerometer = devices.twins["spectrometer"], devices.twins["accelerometer"]
    write_hardware(out, spectrometer.path, accelerometer.path, tracker_port, args.tracker_hz)
    done = threading.Event()
    signal.signal(signal.SIGTERM, lambda *_: done.set())
    for twin in devices.twins.values():
        twin.record_sends()
        twin.start()
    choreography = Choreography(devices, scene, args.motion).start()
    (out / "ready").write_text("ready\n", encoding="utf-8")

    def wait_for_stdin() -> None:
        sys.stdin.read()
        done.set()

    threading.Thread(target=wait_for_stdin, daemon=True).start()
    try:
        done.wait()
    except KeyboardInterrupt:
        pass
    choreography.stop()
    for twin in devices.twins.values():
        twin.record_sends(False)
    sends = {
        kind: [[int(sent_ns), message_key(kind, message)] for sent_ns, message in list(twin.send_log)]
        for kind, twin in devices.twins.items()
    }
    for twin in devices.twins.values():
        twin.close()
    (out / "sends.json").write_text(json.dumps(sends), encoding="utf-8")
    return 0


if __name__ == "__main__":  # pragma: no cover - run as a process by the latency benchmark
    sys.exit(main())
