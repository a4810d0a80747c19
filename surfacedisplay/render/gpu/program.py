"""A full-screen pass: a composed fragment shader on one triangle, with strict uniform setting.

Every pass of the renderer and of the texel-grid presenter is a fragment
shader over the whole target (``fullscreen.vert.glsl``). :class:`FullscreenPass`
composes the entry file (:func:`~surfacedisplay.render.gpu.source.compose`),
compiles it, and knows two sets of uniform names:

* ``uniforms``: the uniforms this program's source declares once its
  defines are applied (:func:`~surfacedisplay.render.gpu.source.declared_uniforms`).
  The shaders declare each uniform under the conditions of the code that
  reads it, so the compiled program should use every one of them. A driver
  may still drop a declared uniform it proves dead (constant folding); such
  names are kept in ``optimised_out`` and skipped when set, never an error
  at run time. On llvmpipe no variant has any (a test checks every variant,
  so a declaration not guarded like its use is caught in CI);
* ``known``: the uniforms the entry file declares under any defines.

:meth:`FullscreenPass.set` sets the uniforms the program uses, skips those a
variant's defines compile out (in ``known``, not in ``uniforms``) or the
driver optimised out, and refuses any other name, so a misspelt uniform is an
error, never a silent no-op.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from typing import TYPE_CHECKING, Any

from surfacedisplay.config.suggest import did_you_mean
from surfacedisplay.errors import InputError
from surfacedisplay.render.gpu.source import (
    ShaderCompileError,
    build_program,
    compose,
    declared_uniforms,
    numbered,
    uniforms_anywhere,
)

if TYPE_CHECKING:  # pragma: no cover
    import moderngl

#: The vertex shader of every pass: one triangle over the viewport.
VERTEX_ENTRY = "fullscreen.vert.glsl"


class FullscreenPass:
    """A compiled full-screen fragment shader and its empty vertex array.

    Parameters
    ----------
    ctx
        The moderngl context (current).
    entry
        Fragment shader file in ``surfacedisplay/render/shaders``.
    defines, allowed
        As for :func:`~surfacedisplay.render.gpu.source.compose`.
    label
        What the messages call it (default: ``entry``).

    Attributes
    ----------
    program : moderngl.Program
        The linked program.
    source : str
        The composed fragment source.
    uniforms : frozenset of str
        Uniforms this program's source declares.
    optimised_out : frozenset of str
        Declared uniforms the driver dropped as dead (empty on llvmpipe).
    known : frozenset of str
        Uniforms the entry file declares under any defines.

    Raises
    ------
    ShaderCompileError
        A compile or link error, or a uniform the program uses that the source scan did not find.
    """

    def __init__(
        self,
        ctx: moderngl.Context,
        entry: str,
        defines: Mapping[str, object] | None = None,
        allowed: Iterable[str] = (),
        *,
        label: str | None = None,
    ) -> None:
        import moderngl  # noqa: PLC0415 - optional heavy dependency (moderngl): only a GL pass needs it

        self.entry = entry
        self.label = label or entry
        self.source = compose(entry, defines, allowed)
        declared = declared_uniforms(self.source)
        self.uniforms = frozenset(declared)
        self.known = uniforms_anywhere(entry) | self.uniforms
        self.program = build_program(ctx, compose(VERTEX_ENTRY), self.source, self.label)
        members = {name: self.program[name] for name in self.program}
        self._active = {name: member for name, member in members.items() if isinstance(member, moderngl.Uniform)}
        active = set(self._active)
        undeclared = sorted(active - self.uniforms)
        if undeclared:
            self.program.release()
            raise ShaderCompileError(
                f"shader {self.label}: the program uses uniform {undeclared[0]}, which declared_uniforms did not find\n"
                f"{numbered(self.source, ())}", self.source, "", ())
        self.optimised_out = frozenset(self.uniforms - active)
        self.vao = ctx.vertex_array(self.program, [])

    def __contains__(self, name: object) -> bool:
        """Whether the program declares (and uses) a uniform."""
        return name in self.uniforms

    def uses(self, name: str) -> bool:
        """Whether the program uses a uniform; an error for a name the entry file never declares.

        Parameters
        ----------
        name
            Uniform or sampler name.

        Returns
        -------
        bool
            False when this variant's defines compile it out.

        Raises
        ------
        InputError
            No variant of the entry file declares ``name``.
        """
        if name not in self.known:
            raise InputError(
                f"shader {self.label}: {self.entry} declares no uniform {name!r}{did_you_mean(name, self.known)}"
            )
        return name in self.uniforms

    def set(self, values: Mapping[str, Any]) -> None:
        """Set uniforms (and sampler units); skip those this variant compiles out.

        Parameters
        ----------
        values
            Uniform name -> value.

        Raises
        ------
        InputError
            A name the entry file never declares (a misspelt uniform).
        """
        for name, value in values.items():
            if self.uses(name) and name not in self.optimised_out:
                self._active[name].value = value

    def draw(self) -> None:
        """Draw the full-screen triangle into the bound framebuffer and viewport."""
        self.vao.render(vertices=3)

    def release(self) -> None:
        """Free the vertex array and the program."""
        self.vao.release()
        self.program.release()
