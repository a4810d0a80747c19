"""Machinery shared by the simulated twins of streaming devices.

A twin is not a mock: it produces the device's real wire traffic (serial lines
on a pseudo-terminal, UDP datagrams to 127.0.0.1) on the device's own clock,
so the real driver reads it. :class:`PeriodicTwin` runs the clock in a thread
and offers the faults tests need: raw bytes injected between messages
(:meth:`PeriodicTwin.inject`), dropouts (:meth:`PeriodicTwin.drop_out`), and,
for serial twins, unplugging the cable (:meth:`SerialTwin.unplug`).
"""

from __future__ import annotations

import abc
import socket
import threading
import time
from collections import deque
from collections.abc import Callable

from surfacedisplay.devices.base import StoppableThread
from surfacedisplay.devices.pty import PtyPort


class PeriodicTwin(abc.ABC):
    """A simulated device that emits one message every period, in its own thread.

    Subclasses implement :meth:`_message` and :meth:`_send`; serial twins also
    receive the driver's commands through :meth:`_on_command`.

    Parameters
    ----------
    name
        Name of the thread.
    period_s
        Time between messages.
    """

    def __init__(self, name: str, period_s: float) -> None:
        if not period_s > 0:
            raise ValueError(f"{name}: period must be positive, got {period_s}")
        self.name = name
        self.period_s = float(period_s)
        self._clock = StoppableThread(self._run, f"twin-{name}")
        self._lock = threading.Lock()
        self._injected: deque[bytes | Callable[[], bytes]] = deque()
        self._silent_until = 0.0
        self._t0 = time.perf_counter()
        self.sent = 0
        self.failed_sends = 0
        #: ``(perf_counter_ns, message)`` of each message sent, when recording (see :meth:`record_sends`).
        self.send_log: deque[tuple[int, bytes]] = deque(maxlen=100_000)
        self._recording = False

    # -- lifecycle ---------------------------------------------------------------------
    def start(self) -> PeriodicTwin:
        """Start emitting."""
        self._clock.start()
        return self

    def stop(self) -> None:
        """Stop emitting (the port stays as it is)."""
        self._clock.stop()

    def close(self) -> None:
        """Stop and release the transport."""
        self.stop()

    def __enter__(self) -> PeriodicTwin:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.close()

    @property
    def device_time_s(self) -> float:
        """Seconds since the twin was made (its device clock)."""
        return time.perf_counter() - self._t0

    # -- faults ----------------------------------------------------------------------------
    def inject(self, data: bytes | Callable[[], bytes]) -> None:
        """Send ``data`` verbatim before the next message.

        A callable is called in the twin's thread when the bytes go out, so a
        fault that consumes a sequence number keeps the stream in order.
        """
        with self._lock:
            self._injected.append(data if callable(data) else bytes(data))

    def drop_out(self, duration_s: float) -> None:
        """Send nothing for ``duration_s`` from now."""
        with self._lock:
            self._silent_until = time.perf_counter() + duration_s

    def record_sends(self, on: bool = True) -> None:
        """Keep the send time of every regular message in :attr:`send_log` (for latency benchmarks)."""
        self._recording = on

    @property
    def silent(self) -> bool:
        """Whether a dropout is in progress."""
        return time.perf_counter() < self._silent_until

    # -- hooks -------------------------------------------------------------------------------
    @abc.abstractmethod
    def _message(self, t_s: float) -> bytes | None:
        """The message due at device time ``t_s``; None to send nothing."""

    @abc.abstractmethod
    def _send(self, data: bytes) -> bool:
        """Put bytes on the wire; False when they could not be sent."""

    def _wait(self, timeout_s: float) -> None:
        """Wait until the next tick (serial twins read commands meanwhile)."""
        self._clock.stopping.wait(timeout_s)

    # -- the clock ---------------------------------------------------------------------------
    def _run(self) -> None:
        next_t = time.perf_counter()
        while not self._clock.stopping.is_set():
            now = time.perf_counter()
            if now < next_t:
                self._wait(next_t - now)
                continue
            next_t += self.period_s
            if next_t < now - self.period_s:
                next_t = now + self.period_s
            self._tick()

    def _tick(self) -> None:
        with self._lock:
            injected = list(self._injected)
            self._injected.clear()
        for data in injected:
            self._count(self._send(data() if callable(data) else data), count_message=False)
        if self.silent:
            return
        message = self._message(self.device_time_s)
        if message is not None:
            sent_ns = time.perf_counter_ns()
            ok = self._send(message)
            self._count(ok, count_message=True)
            if ok and self._recording:
                self.send_log.append((sent_ns, message))

    def _count(self, ok: bool, count_message: bool) -> None:
        if not ok:
            self.failed_sends += 1
        elif count_message:
            self.sent += 1


class SerialTwin(PeriodicTwin):
    """A periodic twin on a pseudo-terminal: the driver opens :attr:`path`.

    Parameters
    ----------
    name
        File name of the stable pty symlink.
    period_s
        Time between messages.
    """

    def __init__(self, name: str, period_s: float) -> None:
        super().__init__(name, period_s)
        self.port = PtyPort(name)
        self._command_buffer = bytearray()
        self.received = bytearray()

    @property
    def path(self) -> str:
        """The path the driver opens."""
        return self.port.path

    def unplug(self) -> None:
        """Pull the cable: the pty closes and the path disappears."""
        self.port.unplug()
        self._command_buffer.clear()

    def replug(self) -> None:
        """Push the cable back: a new pty behind the same path."""
        self.port.replug()

    def close(self) -> None:
        self.stop()
        self.port.close()

    def _send(self, data: bytes) -> bool:
        return self.port.write(data)

    def _wait(self, timeout_s: float) -> None:
        if not self.port.connected:
            self._clock.stopping.wait(timeout_s)
            return
        data = self.port.read(timeout_s)
        if not data:
            return
        self.received.extend(data)
        self._command_buffer.extend(data)
        while True:
            end = self._command_buffer.find(b"\n")
            if end < 0:
                break
            line = bytes(self._command_buffer[:end]).strip()
            del self._command_buffer[: end + 1]
            if line:
                self._on_command(line)

    def _on_command(self, line: bytes) -> None:
        """Handle one command line from the driver (default: ignore it)."""


class UdpTwin(PeriodicTwin):
    """A periodic twin that sends datagrams to a UDP address.

    Parameters
    ----------
    name
        Name of the thread.
    period_s
        Time between datagrams.
    target
        ``(host, port)`` the driver listens on (127.0.0.1 in tests).
    """

    def __init__(self, name: str, period_s: float, target: tuple[str, int]) -> None:
        super().__init__(name, period_s)
        self.target = (str(target[0]), int(target[1]))
        self._socket = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)

    def close(self) -> None:
        self.stop()
        self._socket.close()

    def _send(self, data: bytes) -> bool:
        try:
            self._socket.sendto(data, self.target)
            return True
        except OSError:
            return False
