"""The full-screen patch window on a virtual X server (Xvfb, as in CI).

The window runs in a child process: a GLX (glfw) context in the same process
as the EGL contexts of the other GL tests is not something Mesa supports.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

pytestmark = pytest.mark.windowed

CHILD = """
import json
from surfacedisplay.display.patch_window import PatchWindow
from surfacedisplay.errors import DeviceError
window = PatchWindow(bits=10)
shown = []
for drive in ((0.0, 0.0, 0.0), (1.0, 1.0, 1.0), (64 / 255, 128 / 255, 191 / 255)):
    window.show(drive)
    shown.append(window.last_codes)
bits = window.bits
window.close()
try:
    window.show((0.5, 0.5, 0.5))
    closed = "no error"
except DeviceError as error:
    closed = str(error)
print(json.dumps({"bits": bits, "shown": shown, "closed": closed}))
"""




def test_patches_reach_the_framebuffer(xvfb):
    env = dict(os.environ, DISPLAY=xvfb())
    proc = subprocess.run([sys.executable, "-c", CHILD], env=env, capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr
    result = json.loads(proc.stdout.strip().splitlines()[-1])
    assert result["bits"] in (8, 10)
    levels = (1 << result["bits"]) - 1
    drives = ((0, 0, 0), (1, 1, 1), (64 / 255, 128 / 255, 191 / 255))
    expected = [[round(v * levels) for v in drive] for drive in drives]
    assert result["shown"] == expected
    assert "closed" in result["closed"]
