// final_pass.frag.glsl -- the surface pass's XYZ image to display codes.
//
// Wraps display_inverse.glsl (the display engineer's pass; its numpy twin is
// surfacedisplay/display/final_pass.py): for every pixel it takes the XYZ the
// surface pass wrote, the screen point under the pixel (its surface texel's
// centre on the screen plane, texel_grid.glsl and surface_placement.glsl,
// relief not included: the LCD pixel is there), its view angles and the
// predicted screen flare from the booth's median-cut lights, inverts Eq. 1 to
// 11-bit counts and encodes them.
// Outputs: location 0 the codes normalised to [0, 1] (what a window's
// framebuffer expects), location 1 (counts, out-of-gamut flag) for read-back.

#include "texel_grid.glsl"
#include "surface_placement.glsl"
#include "display_inverse.glsl"

uniform sampler2D u_xyz;
uniform vec3 u_screen_centre_m;
uniform vec3 u_eye_m;

layout(location = 0) out vec4 out_code;
layout(location = 1) out vec4 out_counts;

void main() {
    ivec2 pixel = ivec2(gl_FragCoord.xy);
    vec3 xyz = texelFetch(u_xyz, pixel, 0).rgb;
    vec2 st = sd_texel_centre_st(sd_texel_of_pixel(pixel));
    vec3 p = u_screen_centre_m + u_screen_rotation * vec3(st, 0.0);
    vec3 normal = u_screen_rotation[2];
    vec3 x_axis = u_screen_rotation[0];
    vec2 angles = sd_view_angles(p, normal, x_axis, u_eye_m);
    vec3 flare = sd_screen_flare(p, normal, u_eye_m);
    bool out_of_gamut;
    vec3 deficit;
    vec3 counts = sd_display_counts(xyz, flare, angles.x, angles.y, out_of_gamut, deficit);
    out_code = sd_encode_normalised(counts, pixel);
    out_counts = vec4(counts, out_of_gamut ? 1.0 : 0.0);
}
