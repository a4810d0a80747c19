// magnify.frag.glsl -- a frame drawn at the texel grid, magnified to the window and encoded there.
//
// surfacedisplay/app/presenter.py draws the surface pass and the final pass
// at exactly the surface's size; the final pass's second output holds each
// texel's float 11-bit counts. Here every window pixel fetches the counts of
// the texel the renderer's own rule gives it (texel_grid.glsl) and encodes
// them at its own position (display_encode.glsl: the same ordered dither,
// counted from the window's top row), so the window receives exactly the
// codes a direct draw at the window's size would give.

#include "texel_grid.glsl"
#include "display_encode.glsl"

uniform sampler2D u_counts;           // the texel grid's counts (GL order, row 0 at the bottom)

layout(location = 0) out vec4 out_code;

void main() {
    ivec2 pixel = ivec2(gl_FragCoord.xy);
    vec3 counts = texelFetch(u_counts, sd_grid_texel(pixel), 0).rgb;
    out_code = sd_encode_normalised(counts, pixel);
}
