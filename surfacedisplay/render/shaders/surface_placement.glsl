// surface_placement.glsl -- where a surface texel lies on the screen (surfacedisplay/render/gpu/uniforms.py).
//
// Texel (column, row from the top) has its centre at
// (s, t) = origin + ((column + 0.5) dx, -(row + 0.5) dy) in the screen plane,
// metres from the screen centre (numpy: MaterialMaps.texel_centres_m plus the
// scene's surface offset); u_screen_rotation turns screen-frame vectors into
// world ones.

uniform vec2 u_texel_size_m;          // (dx, dy)
uniform vec2 u_surface_origin_m;      // (s, t) of texel (0, 0)'s corner: offset - size / 2 (s), offset + size / 2 (t)
uniform mat3 u_screen_rotation;       // columns: screen x, y, normal in the world

// (s, t) of a texel's centre in the screen plane, metres from the screen centre.
vec2 sd_texel_centre_st(ivec2 texel) {
    return u_surface_origin_m + vec2((float(texel.x) + 0.5) * u_texel_size_m.x, -(float(texel.y) + 0.5) * u_texel_size_m.y);
}
