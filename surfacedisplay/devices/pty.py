"""Pseudo-terminal transport for the simulated twins of serial devices.

A twin owns the *master* side of a pseudo-terminal and the real driver opens
the *slave* side with pyserial, exactly as it would open ``/dev/ttyACM0``.
The twin publishes a stable path (a symlink in a private temporary folder)
so that an unplug (the pty closed) and a replug (a new pty behind the same
path) look to the driver like the real cable being pulled and pushed back.

Only the POSIX ``os.openpty`` is used; nothing leaves the machine.
"""

from __future__ import annotations

import os
import select
import tempfile
import termios
import threading
import tty
from pathlib import Path


class PtyPort:
    """A pseudo-terminal with a stable device path.

    Parameters
    ----------
    name
        File name of the stable symlink (for example ``"pr655"``).

    Attributes
    ----------
    path : str
        The path a driver opens; it survives :meth:`replug`.
    """

    def __init__(self, name: str = "tty") -> None:
        self._dir = tempfile.TemporaryDirectory(prefix="sd-pty-")
        self.path = str(Path(self._dir.name) / name)
        self._lock = threading.Lock()
        self._master: int | None = None
        self._slave: int | None = None
        with self._lock:
            self._open()

    # -- lifecycle -----------------------------------------------------------------
    def _open(self) -> None:
        master, slave = os.openpty()
        tty.setraw(master)
        tty.setraw(slave)
        attrs = termios.tcgetattr(slave)
        attrs[3] &= ~termios.ECHO
        termios.tcsetattr(slave, termios.TCSANOW, attrs)
        slave_name = os.ttyname(slave)
        tmp_link = self.path + ".new"
        if os.path.lexists(tmp_link):
            os.unlink(tmp_link)
        os.symlink(slave_name, tmp_link)
        os.replace(tmp_link, self.path)
        self._master, self._slave = master, slave

    @property
    def connected(self) -> bool:
        """Whether the port is plugged in."""
        return self._master is not None

    def unplug(self) -> None:
        """Close the pty as a pulled cable would; the path is gone until :meth:`replug`.

        Unplug and replug are serialised by a lock, so an unplug from the
        twin's thread can never remove the link a later replug made.
        """
        with self._lock:
            master, slave = self._master, self._slave
            if master is None or slave is None:  # both are set together
                return
            self._master = self._slave = None
            if os.path.lexists(self.path):
                os.unlink(self.path)
            for fd in (master, slave):
                try:
                    os.close(fd)
                except OSError:
                    pass

    def replug(self) -> None:
        """Open a fresh pty behind the same :attr:`path`."""
        with self._lock:
            if self._master is None:
                self._open()

    def close(self) -> None:
        """Unplug and remove the temporary folder."""
        self.unplug()
        self._dir.cleanup()

    def __enter__(self) -> PtyPort:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # -- I/O on the master (twin) side --------------------------------------------
    def read(self, timeout_s: float = 0.05, max_bytes: int = 4096) -> bytes:
        """Read what the driver wrote, waiting at most ``timeout_s``.

        Returns
        -------
        bytes
            The bytes read; empty on timeout or when unplugged.
        """
        master = self._master
        if master is None:
            return b""
        try:
            ready, _, _ = select.select([master], [], [], timeout_s)
            if not ready:
                return b""
            return os.read(master, max_bytes)
        except OSError:
            return b""

    def write(self, data: bytes) -> bool:
        """Send bytes to the driver.

        Returns
        -------
        bool
            False when the port is unplugged (nothing is sent).
        """
        master = self._master
        if master is None:
            return False
        try:
            view = memoryview(data)
            while view:
                written = os.write(master, view)
                view = view[written:]
            return True
        except OSError:
            return False
