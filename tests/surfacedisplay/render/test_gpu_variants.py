"""Shader variants: derived from Scene.effects(), cached, refusing unknown defines, skipping absent work."""

from __future__ import annotations

import re
from importlib import resources

import numpy as np
import pytest

from surfacedisplay.errors import InputError
from surfacedisplay.render.effects import Effect
from surfacedisplay.render.gpu import KNOWN_DEFINES, GpuRenderer, ShaderCompileError, Variant, all_effects_variant, variant_for
from surfacedisplay.render.gpu import source as glsl
from surfacedisplay.render.scene import RenderSettings
from surfacedisplay.render.scene import load_scene
from surfacedisplay.spectral import DEFAULT_CHANNELS

pytestmark = pytest.mark.gl

#: Surface-pass samplers and uniforms that only the named effects use.
EFFECT_INPUTS = {
    Effect.SPECULAR: ("u_rho_s", "u_alpha"),
    Effect.NARROW_LOBES: ("u_pyramid", "u_fis_samples"),
    Effect.SHADOWS: ("u_horizon",),
    Effect.TEXTURE_SHADING: ("u_normal",),
    Effect.TRACKED_VIEW: ("u_eye_rel_m",),
    Effect.DIFFUSE: ("u_rho_d",),
}


@pytest.fixture(scope="module")
def gpu():
    renderer = GpuRenderer()
    yield renderer
    renderer.release()


@pytest.fixture(scope="module")
def scenes():
    return {name: load_scene(name) for name in ("colorchecker", "gloss_sweep", "impasto")}


def test_variant_for_follows_scene_effects(scenes):
    matte = variant_for(scenes["colorchecker"])
    assert matte.effects == {Effect.LIGHT_ON, Effect.DIFFUSE}
    assert (matte.channels, matte.specular_channels) == (DEFAULT_CHANNELS, 1)
    gloss = variant_for(scenes["gloss_sweep"])
    assert Effect.SHADOWS not in gloss.effects and Effect.TEXTURE_SHADING not in gloss.effects
    assert {Effect.BROAD_LOBES, Effect.NARROW_LOBES, Effect.HYBRID} <= gloss.effects
    assert variant_for(scenes["impasto"]).effects == frozenset(Effect)
    for scene in scenes.values():
        assert variant_for(scene).effects == scene.effects()
        assert all_effects_variant(scene).effects == frozenset(Effect)


def test_variant_defines_and_validation():
    variant = Variant({Effect.LIGHT_ON, Effect.DIFFUSE}, 6)
    assert variant.defines == {"DIFFUSE": "1", "LIGHT_ON": "1", "SD_CHANNELS": "6", "SD_SPECULAR_CHANNELS": "1"}
    assert set(variant.defines) <= KNOWN_DEFINES
    with pytest.raises(InputError, match="SPECULAR needs LIGHT_ON"):
        Variant({Effect.SPECULAR, Effect.TRACKED_VIEW}, 6)
    with pytest.raises(InputError, match="HYBRID needs"):
        Variant({Effect.LIGHT_ON, Effect.SPECULAR, Effect.TRACKED_VIEW, Effect.HYBRID}, 6)
    with pytest.raises(InputError, match="specular_channels"):
        Variant({Effect.LIGHT_ON}, 6, 3)
    with pytest.raises(InputError, match="channels"):
        Variant({Effect.LIGHT_ON}, 0)
    with pytest.raises(InputError):
        Variant({"GLOW"}, 6)


def test_unknown_define_is_an_error():
    with pytest.raises(InputError, match="unknown define 'SPECULR'"):
        glsl.compose("surface.frag.glsl", {"SPECULR": "1", "SD_CHANNELS": "6"}, KNOWN_DEFINES)
    with pytest.raises(InputError, match="malformed define"):
        glsl.compose("surface.frag.glsl", {"SD_CHANNELS": "6; x"}, KNOWN_DEFINES)


def test_every_conditional_in_the_shaders_names_a_known_define():
    folder = resources.files("surfacedisplay.render") / "shaders"
    internal = {"SD_MAX_FLARE_LIGHTS"}  # display_inverse.glsl's own size define
    names = set()
    for entry in folder.iterdir():
        if entry.name.endswith(".glsl"):
            text = entry.read_text()
            names |= set(re.findall(r"#\s*if(?:n?def)?\s+(\w+)", text)) - {"defined"}
            names |= set(re.findall(r"defined\((\w+)\)", text))
    names.discard("SD_SPECULAR_CHANNELS")  # used in '#if SD_SPECULAR_CHANNELS == 1'
    assert names, "no conditionals found"
    assert names - internal <= KNOWN_DEFINES


def test_compile_error_shows_numbered_source(gpu):
    vertex = glsl.compose("fullscreen.vert.glsl")
    broken = "#version 430 core\nout vec4 colour;\nvoid main() {\n    colour = vec4(undeclared_name);\n}\n"
    with gpu.activate(), pytest.raises(ShaderCompileError) as caught:
        glsl.build_program(gpu.ctx, vertex, broken, "broken.glsl")
    message = str(caught.value)
    first, *listing = message.splitlines()
    assert first.startswith("shader broken.glsl: GLSL compile error at line 4")
    assert "undeclared_name" in first
    assert listing[3].startswith(">>") and "4 |" in listing[3]
    assert listing[0].startswith("  ") and "1 | #version 430 core" in listing[0]
    assert caught.value.lines == (4,)


def test_shader_refuses_inconsistent_effects_at_compile_time(gpu):
    # a define set that bypasses Variant's checks is still refused by the shader's #error
    source = glsl.compose("surface.frag.glsl", {"LIGHT_ON": "1", "SPECULAR": "1", "SD_CHANNELS": "6",
                                                "SD_SPECULAR_CHANNELS": "1"}, KNOWN_DEFINES)
    with gpu.activate(), pytest.raises(ShaderCompileError, match="SPECULAR needs TRACKED_VIEW"):
        glsl.build_program(gpu.ctx, glsl.compose("fullscreen.vert.glsl"), source, "surface")


def test_values_never_recompile(scenes):
    with GpuRenderer() as gpu:
        scene = scenes["gloss_sweep"]
        first = gpu.render(scene)
        program = gpu.program(variant_for(scene))
        changed = [
            scene.with_(observer_m=scene.observer_m + [0.05, -0.02, 0.1]),
            scene.with_(pose=scene.pose.__class__(scene.pose.pivot_world_m, scene.pose.screen_offset_m, 0.6, 0.1)),
            scene.with_(source_name="D50"),
            scene.with_(settings=RenderSettings(median_cut_lights=16, fis_samples=64, lod_bias=0.5)),
        ]
        frames = [gpu.render(s) for s in changed]
        assert gpu.compiled_variants == (variant_for(scene),)
        assert gpu.program(variant_for(scene)) is program
        for frame in frames:
            assert not np.array_equal(frame, first)
        doubled = gpu.render(scene, exposure=2.0)
        np.testing.assert_allclose(doubled, 2.0 * first, rtol=1e-6)
        assert gpu.compiled_variants == (variant_for(scene),)


def test_absent_effects_do_no_work(gpu, scenes):
    """What a variant lacks is not in its program: those samplers and uniforms are inactive."""
    cases = {
        "colorchecker": variant_for(scenes["colorchecker"]),
        "gloss_sweep": variant_for(scenes["gloss_sweep"]),
        "impasto": variant_for(scenes["impasto"]),
        "median_cut_only": variant_for(scenes["gloss_sweep"].with_(settings=RenderSettings(specular="median_cut"))),
    }
    assert Effect.NARROW_LOBES not in cases["median_cut_only"].effects
    for name, variant in cases.items():
        program = gpu.program(variant)
        for effect, inputs in EFFECT_INPUTS.items():
            for uniform in inputs:
                assert (uniform in program) == (effect in variant.effects), (name, effect, uniform)
    full = gpu.program(all_effects_variant(scenes["colorchecker"]))
    assert all(uniform in full for inputs in EFFECT_INPUTS.values() for uniform in inputs)


def test_variant_must_cover_the_scene(gpu, scenes):
    with pytest.raises(InputError, match="lacks effects the scene calls for: .*SPECULAR"):
        gpu.render(scenes["gloss_sweep"], variant=variant_for(scenes["colorchecker"]))
    with pytest.raises(InputError, match="does not fit"):
        gpu.render(scenes["colorchecker"], variant=Variant.all_effects(3))


def test_magnified_frame_repeats_texels(scenes):
    scene = scenes["impasto"]
    h, w = scene.shape
    with GpuRenderer(size=(2 * w, 3 * h)) as big:
        magnified = big.render(scene)
    with GpuRenderer() as gpu:
        one = gpu.render(scene)
    assert magnified.shape == (3 * h, 2 * w, 3)
    np.testing.assert_array_equal(magnified, np.repeat(np.repeat(one, 3, axis=0), 2, axis=1))


def test_draw_into_a_framebuffer_without_read_back(gpu, scenes):
    scene = scenes["gloss_sweep"]
    h, w = scene.shape
    with gpu.activate():  # the renderer's own context: make it current to create GL objects on it
        texture = gpu.ctx.texture((w, h), 4, dtype="f4")
        framebuffer = gpu.ctx.framebuffer(color_attachments=[texture])
        try:
            gpu.draw(scene, framebuffer)
            drawn = np.frombuffer(texture.read(), dtype=np.float32).reshape(h, w, 4)[::-1, :, :3]
            np.testing.assert_array_equal(drawn, gpu.render(scene))
        finally:
            framebuffer.release()
            texture.release()


def test_float16_maps_are_close_but_not_identical(scenes):
    from surfacedisplay.spectral import delta_e00, illuminant_xyz

    scene = scenes["impasto"]
    with GpuRenderer(map_dtype="f2") as half, GpuRenderer() as single:
        a, b = half.render(scene), single.render(scene)
    xyz = illuminant_xyz(scene.source.spectrum)
    white = xyz / xyz[1] * float(b[..., 1].max())
    delta = delta_e00(a.astype(float), b.astype(float), white)
    assert np.all(np.isfinite(a))
    assert 0.0 < delta.max() < 2.0
    with pytest.raises(InputError, match="dtype"):
        GpuRenderer(map_dtype="f8")


def test_size_must_be_two_positive_integers():
    with pytest.raises(InputError, match="size"):
        GpuRenderer(size=(0, 10))
    with pytest.raises(InputError, match="size"):
        GpuRenderer(size=(1.5, 10))
