// display_encode.glsl -- 11-bit counts to framebuffer codes (numpy: surfacedisplay.display.final_pass.encode_counts).
//
// 10 bit by rounding, or 8 bit (any 1..16) with an ordered 8x8 Bayer dither
// added before truncation. `pixel` is ivec2(gl_FragCoord.xy); dithering
// counts rows from the top of the target (row = sd_viewport_height - 1 -
// pixel.y) so it matches the numpy image.
//
// Uniforms (surfacedisplay.display.final_pass.shader_inputs gives them)
//   int   sd_output_bits          10 or 8 (any 1..16)
//   int   sd_dither               1: ordered 8x8 Bayer dither before truncation
//   int   sd_viewport_height      rows of the target, to count dither rows from the top
//
// Functions
//   uvec3 sd_encode(vec3 counts, ivec2 pixel)              -> framebuffer codes
//   vec4  sd_encode_normalised(vec3 counts, ivec2 pixel)   -> the codes / (2^bits - 1), alpha 1 (a window's framebuffer)

#ifndef SD_COUNT_MAX
#error "display_encode.glsl needs SD_COUNT_MAX from Python: compose it with surfacedisplay.render.gpu.source.compose"
#endif

uniform int sd_output_bits;
uniform int sd_dither;
uniform int sd_viewport_height;

// Bayer 8x8 index: bit-reverse of the interleaved bits of (x ^ y) and y.
int sd_bayer8(ivec2 pixel) {
    int x = pixel.x & 7;
    int y = pixel.y & 7;
    int xc = x ^ y;
    return ((xc & 1) << 5) | ((y & 1) << 4) | ((xc & 2) << 2) | ((y & 2) << 1) | ((xc & 4) >> 1) | ((y & 4) >> 2);
}

uvec3 sd_encode(vec3 counts, ivec2 pixel) {
    float levels = float((1 << sd_output_bits) - 1);
    vec3 value = counts / SD_COUNT_MAX * levels;
    vec3 code;
    if (sd_dither != 0) {
        ivec2 from_top = ivec2(pixel.x, sd_viewport_height - 1 - pixel.y);
        float threshold = (float(sd_bayer8(from_top)) + 0.5) / 64.0;
        code = floor(value + threshold);
    } else {
        code = floor(value + 0.5);
    }
    return uvec3(clamp(code, vec3(0.0), vec3(levels)));
}

vec4 sd_encode_normalised(vec3 counts, ivec2 pixel) {
    uvec3 codes = sd_encode(counts, pixel);
    float levels = float((1 << sd_output_bits) - 1);
    return vec4(vec3(codes) / levels, 1.0);
}
