"""A full-screen patch window for measuring a real display.

One glfw window, full screen on the chosen monitor, asking for a 10-bit
framebuffer (8 bits where the driver offers no more; :attr:`PatchWindow.bits`
says what was granted, and the calibration plan is made on that grid, so
every planned drive is shown exactly). :meth:`PatchWindow.show` clears the
window to the drive levels, reads back the codes the framebuffer holds
(:attr:`PatchWindow.last_codes`) and presents it.
"""

from __future__ import annotations

from surfacedisplay.errors import DeviceError


class PatchWindow:
    """Full-screen solid colour patches (glfw + moderngl).

    Parameters
    ----------
    monitor_index
        Which monitor (glfw's order) to cover.
    bits
        Bits per channel requested for the framebuffer.
    """

    def __init__(self, monitor_index: int = 0, bits: int = 10) -> None:
        import glfw  # noqa: PLC0415 - optional heavy dependency (glfw)
        import moderngl  # noqa: PLC0415 - optional heavy dependency (moderngl)

        if not glfw.init():
            raise DeviceError("patch window: glfw cannot initialise (no display?)")
        monitors = glfw.get_monitors()
        if not monitors or not 0 <= monitor_index < len(monitors):
            glfw.terminate()
            raise DeviceError(f"patch window: no monitor {monitor_index} (found {len(monitors)})")
        monitor = monitors[monitor_index]
        mode = glfw.get_video_mode(monitor)
        for hint, value in ((glfw.RED_BITS, bits), (glfw.GREEN_BITS, bits), (glfw.BLUE_BITS, bits)):
            glfw.window_hint(hint, value)
        glfw.window_hint(glfw.CONTEXT_VERSION_MAJOR, 3)
        glfw.window_hint(glfw.CONTEXT_VERSION_MINOR, 3)
        glfw.window_hint(glfw.OPENGL_PROFILE, glfw.OPENGL_CORE_PROFILE)
        window = glfw.create_window(mode.size.width, mode.size.height, "SurfaceDisplay calibration", monitor, None)
        if not window:
            glfw.terminate()
            raise DeviceError("patch window: glfw could not create the window")
        glfw.make_context_current(window)
        glfw.swap_interval(1)
        self._glfw = glfw
        self._window = window
        self._open = True
        self._context = moderngl.create_context()
        granted = self._context.screen.bits
        self.bits = int(min(granted["red"], granted["green"], granted["blue"]))
        self.last_codes: tuple[int, int, int] | None = None

    def show(self, drive: tuple[float, float, float]) -> None:
        """Fill the screen with the drive levels (normalised) and present it."""
        if not self._open:
            raise DeviceError("patch window: already closed")
        red, green, blue = (float(v) for v in drive)
        self._context.screen.use()
        self._context.clear(red, green, blue, 1.0)
        pixel = self._context.screen.read(viewport=(0, 0, 1, 1), components=3, dtype="f4")
        levels = (1 << self.bits) - 1
        values = [round(v * levels) for v in memoryview(pixel).cast("f")]
        self.last_codes = (int(values[0]), int(values[1]), int(values[2]))
        self._glfw.swap_buffers(self._window)
        self._glfw.poll_events()

    def close(self) -> None:
        """Close the window."""
        if self._open:
            self._glfw.destroy_window(self._window)
            self._open = False
            self._glfw.terminate()
