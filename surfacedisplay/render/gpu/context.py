"""OpenGL contexts for the GPU renderer."""

from __future__ import annotations

from typing import TYPE_CHECKING

from surfacedisplay.errors import DeviceError

if TYPE_CHECKING:  # pragma: no cover
    import moderngl

#: The OpenGL version the shaders are written for (SSBOs, bitfieldReverse, texelFetch): 4.3 core.
GL_MAJOR, GL_MINOR = 4, 3
#: That version as moderngl's ``require`` code (and the GLSL ``#version`` number).
REQUIRED_GL = GL_MAJOR * 100 + GL_MINOR * 10


def create_headless_context() -> moderngl.Context:
    """A standalone EGL context (OpenGL 4.3 core or later), no window.

    Works on Mesa's llvmpipe (software) and on GPU drivers that ship EGL
    (NVIDIA, Mesa).

    Returns
    -------
    moderngl.Context

    Raises
    ------
    DeviceError
        When no such context can be made.
    """
    import moderngl  # noqa: PLC0415 - optional heavy dependency (moderngl)

    try:
        # moderngl's stub types each **settings value as a dict; backend is a string in its documentation
        return moderngl.create_standalone_context(backend="egl", require=REQUIRED_GL)  # type: ignore[arg-type]
    except Exception as error:  # noqa: BLE001 - glcontext raises plain Exceptions
        raise DeviceError(
            f"cannot create a headless OpenGL {GL_MAJOR}.{GL_MINOR} context through EGL ({error})"
        ) from None


def describe(ctx: moderngl.Context) -> dict[str, str]:
    """``GL_RENDERER``, ``GL_VENDOR`` and ``GL_VERSION`` of a context."""
    info = ctx.info
    return {key: str(info.get(key, "")) for key in ("GL_RENDERER", "GL_VENDOR", "GL_VERSION")}
