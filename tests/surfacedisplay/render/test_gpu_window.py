"""The GPU renderer on a glfw window's context (virtual X server, as in CI).

The window lives in a child process: GLX (glfw) and EGL contexts do not mix
in one Mesa process, and the other GL tests use EGL.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest
from tolerances import GPU_MAX_DELTA_E00

pytestmark = pytest.mark.windowed

CHILD = """
import json
import glfw
import moderngl
import numpy as np
from surfacedisplay.render import reference
from surfacedisplay.render.gpu import GpuRenderer
from surfacedisplay.render.gpu.context import GL_MAJOR, GL_MINOR, REQUIRED_GL
from surfacedisplay.render.scene import load_scene
from surfacedisplay.spectral import delta_e00, illuminant_xyz

assert glfw.init()
glfw.window_hint(glfw.CONTEXT_VERSION_MAJOR, GL_MAJOR)
glfw.window_hint(glfw.CONTEXT_VERSION_MINOR, GL_MINOR)
glfw.window_hint(glfw.OPENGL_PROFILE, glfw.OPENGL_CORE_PROFILE)
glfw.window_hint(glfw.VISIBLE, glfw.FALSE)
scene = load_scene("impasto")
h, w = scene.shape
window = glfw.create_window(w, h, "gpu renderer", None, None)
glfw.make_context_current(window)
ctx = moderngl.create_context(require=REQUIRED_GL)
gpu = GpuRenderer(ctx=ctx)
xyz = gpu.render(scene)
parts = reference.render_components(scene)
white = illuminant_xyz(scene.source.spectrum)
white = white / white[1] * parts.illuminance_lx.max() / np.pi
# the live loop: straight into the window's framebuffer, no read-back needed (read here to check)
gpu.draw(scene, ctx.screen, exposure=1.0 / float(xyz[..., 1].max()))
ctx.finish()
screen = np.frombuffer(ctx.screen.read(components=3), dtype=np.uint8).reshape(ctx.screen.height, ctx.screen.width, 3)
gpu.release()
alive = ctx.info["GL_RENDERER"]  # the window's context is the caller's: the renderer leaves it alone
glfw.destroy_window(window)
glfw.terminate()
print(json.dumps({
    "max_delta_e": float(delta_e00(xyz.astype(float), parts.xyz, white).max()),
    "screen_max": int(screen.max()),
    "screen_shape": list(screen.shape),
    "renderer": alive,
}))
"""




def test_renderer_on_a_glfw_window_context(xvfb):
    env = {**os.environ, "DISPLAY": xvfb()}
    done = subprocess.run([sys.executable, "-c", CHILD], env=env, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr[-2000:]
    result = json.loads(done.stdout.strip().splitlines()[-1])
    assert result["max_delta_e"] <= GPU_MAX_DELTA_E00
    assert result["screen_shape"][:2] == [48, 64]
    assert result["screen_max"] > 200  # exposure maps the brightest pixel near full scale
    assert result["renderer"]
