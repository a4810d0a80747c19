"""Fixtures of the live-loop tests: a calibration of the simulated display and the child process.

The window runs in child processes (on the ``xvfb`` server of tests/conftest.py):
glfw's GLX context and the EGL contexts of other GL tests do not mix in one
process (Mesa).
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

HERE = Path(__file__).parent


@pytest.fixture(scope="session")
def calibration_file(tmp_path_factory) -> Path:
    """A calibration of the simulated display (PR-655 twin), 320 cd/m² peak, as ``surfacedisplay calibrate`` writes."""
    import contextlib
    import io

    from surfacedisplay.cli.main import main

    path = tmp_path_factory.mktemp("calibration") / "simulated.json"
    with contextlib.redirect_stdout(io.StringIO()):
        code = main(["calibrate", "--instrument", "simulated", "--out", str(path), "--peak-cd-m2", "320",
                     "--no-progress", "--json"])
    assert code == 0 and path.is_file()
    return path


@pytest.fixture
def live_child():
    """Run ``live_child.py`` with arguments on a display: ``live_child(display, args, timeout_s)``."""

    def run(display: str, args: list[str], timeout_s: float) -> subprocess.CompletedProcess:
        env = dict(os.environ, DISPLAY=display)
        return subprocess.run(
            [sys.executable, str(HERE / "live_child.py"), *args],
            env=env,
            capture_output=True,
            text=True,
            timeout=timeout_s,
        )

    return run
