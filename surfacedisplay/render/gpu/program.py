"""A full-screen pass: a composed fragment shader on one triangle, with strict uniform setting.

Every pass of the renderer and of the texel-grid presenter is a fragment
shader over the whole target (``fullscreen.vert.glsl``). :class:`FullscreenPass`
composes the entry file (:func:`~surfacedisplay.render.gpu.source.compose`),
compiles it, and knows two sets of uniform names:

* ``uniforms``: the uniforms this program's source declares once its
  defines are applied (:func:`~surfacedisplay.render.gpu.source.declared_uniforms`).
  The shaders declare each uniform under the conditions of the code that
  reads it, so the compiled program must use every one of them: one it does
  not use is an error at build time (the declaration is not guarded like
  its use);
* ``known``: the uniforms the entry file declares under any defines.

:meth:`FullscreenPass.set` sets the uniforms of ``uniforms``, skips those a
variant's defines compile out (in ``known``, not in ``uniforms``) and
refuses any other name, so a misspelt uniform is an error, never a silent
no-op.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from typing import Any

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
        Uniforms this program declares (and uses).
    known : frozenset of str
        Uniforms the entry file declares under any defines.

    Raises
    ------
    ShaderCompileError
        A compile or link error, or a declared uniform the program does not use.
    """

    def __init__(
        self,
        ctx: Any,
        entry: str,
        defines: Mapping[str, object] | None = None,
        allowed: Iterable[str] = (),
        *,
        label: str | None = None,
    ) -> None:
        import moderngl  # optional heavy dependency: only a GL pass needs it

        self.entry = entry
        self.label = label or entry
        self.source = compose(entry, defines, allowed)
        declared = declared_uniforms(self.source)
        self.uniforms = frozenset(declared)
        self.known = uniforms_anywhere(entry)
        self.program = build_program(ctx, compose(VERTEX_ENTRY), self.source, self.label)
        active = {name for name in self.program if isinstance(self.program[name], moderngl.Uniform)}
        unused = sorted(self.uniforms - active, key=declared.__getitem__)
        undeclared = sorted(active - self.uniforms)
        if unused or undeclared:
            self.program.release()
            if unused:
                lines = tuple(declared[name] for name in unused)
                message = (
                    f"shader {self.label}: uniform {unused[0]} (line {lines[0]}) is declared but the program does not use it "
                    "(declare it under the #if of the code that reads it)"
                )
            else:
                lines = ()
                message = f"shader {self.label}: the program uses uniform {undeclared[0]}, which declared_uniforms did not find"
            raise ShaderCompileError(f"{message}\n{numbered(self.source, lines)}", self.source, "", lines)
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
            raise InputError(f"shader {self.label}: {self.entry} declares no uniform {name!r}{did_you_mean(name, self.known)}")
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
            if self.uses(name):
                self.program[name].value = value

    def draw(self) -> None:
        """Draw the full-screen triangle into the bound framebuffer and viewport."""
        self.vao.render(vertices=3)

    def release(self) -> None:
        """Free the vertex array and the program."""
        self.vao.release()
        self.program.release()
