// display_inverse.glsl -- the final pass of the surface display on the GPU.
//
// Target XYZ (Y in cd/m2) of a pixel -> screen flare subtracted -> Eq. 1 of
// ImpastoR inverted at the pixel's own view angles (black and fall-off),
// headroom and gamut policy -> 11-bit counts through the inverse LUTs ->
// framebuffer codes, 10 bit, or 8 bit with ordered dithering
// (display_encode.glsl). The numpy reference is
// surfacedisplay/display/final_pass.py; the two agree within one count
// (tests/surfacedisplay/display/test_final_pass_gl.py).
//
// Compose it (surfacedisplay.render.gpu.source.compose): the sizes and
// constants it shares with Python (SD_MAX_FLARE_LIGHTS, SD_LUT_SIZE,
// SD_COUNT_MAX, SD_QUADRIC_TERMS, ...) are #defines injected from
// surfacedisplay.render.gpu.constants. It declares only uniforms prefixed sd_
// and functions prefixed sd_. surfacedisplay.display.final_pass.shader_inputs(model, ...)
// gives every uniform value and the LUT texture below.
//
// Uniforms (set from the calibration's DisplayModel)
//   mat3  sd_xyz_to_scalars       M^-1: XYZ above black -> on-axis scalars
//   vec3  sd_luminance_weights    Y row of M (luminance of each primary at scalar 1)
//   float sd_falloff[5]           fall-off paraboloid 1 + c1 u + c2 v + c3 u^2 + c4 v^2
//   float sd_falloff_min          floor of the fall-off factor
//   vec3  sd_black[5]             black XYZ quadric, same terms, per component
//   float sd_headroom             on-axis peak fraction (0.8 = 320 of 400 cd/m2)
//   int   sd_gamut_policy         0 clip per channel, 1 scale keeping hue
//   sampler2D sd_lut              SD_LUT_SIZE x 1 RGB32F, NEAREST: the strictly increasing
//                                 forward LUTs (r, g, b channels), scalar at count i
//   sd_output_bits, sd_dither, sd_viewport_height   see display_encode.glsl
// Screen flare from the booth's light points (median cut), optional:
//   int   sd_flare_light_count    number of lights used (0 disables)
//   vec3  sd_flare_light_position[SD_MAX_FLARE_LIGHTS]   world, metres
//   vec3  sd_flare_light_normal[SD_MAX_FLARE_LIGHTS]     light-plane normal into the booth
//   float sd_flare_light_weight[SD_MAX_FLARE_LIGHTS]     L_n * (A/P): cd/m2 * m2
//   vec3  sd_flare_light_xyz[SD_MAX_FLARE_LIGHTS]        colour as XYZ / Y
//   float sd_flare_rho                                   diffuse reflectance (0.002)
//   float sd_flare_kernel_norm                           specular peak / lobe solid angle (sr^-1)
//   float sd_flare_sigma_rad, sd_flare_cutoff_rad        Gaussian lobe and its cut (10 deg)
//
// View angles: theta from the screen normal, phi in the screen plane from the
// screen's +x (landscape) axis towards +y; u = theta cos phi, v = theta sin phi.
//
// Functions
//   vec2  sd_view_angles(vec3 p, vec3 n, vec3 x_axis, vec3 eye)        -> (theta, phi)
//   float sd_falloff_factor(float theta, float phi)
//   vec3  sd_black_xyz(float theta, float phi)
//   vec3  sd_screen_flare(vec3 p, vec3 n, vec3 eye)                    -> flare XYZ
//   vec3  sd_display_counts(vec3 xyz, vec3 flare, float theta, float phi,
//                           out bool out_of_gamut, out vec3 deficit)   -> 11-bit counts
//   sd_encode, sd_encode_normalised                                    see display_encode.glsl

#if !defined(SD_MAX_FLARE_LIGHTS) || !defined(SD_LUT_SIZE) || !defined(SD_COUNT_MAX) || !defined(SD_QUADRIC_TERMS) || !defined(SD_GAMUT_TOLERANCE) || !defined(SD_PI)
#error "display_inverse.glsl needs the constants Python shares with it: compose it with surfacedisplay.render.gpu.source.compose"
#endif

#include "display_encode.glsl"

uniform mat3 sd_xyz_to_scalars;
uniform vec3 sd_luminance_weights;
uniform float sd_falloff[SD_QUADRIC_TERMS];
uniform float sd_falloff_min;
uniform vec3 sd_black[SD_QUADRIC_TERMS];
uniform float sd_headroom;
uniform int sd_gamut_policy;
uniform sampler2D sd_lut;

uniform int sd_flare_light_count;
uniform vec3 sd_flare_light_position[SD_MAX_FLARE_LIGHTS];
uniform vec3 sd_flare_light_normal[SD_MAX_FLARE_LIGHTS];
uniform float sd_flare_light_weight[SD_MAX_FLARE_LIGHTS];
uniform vec3 sd_flare_light_xyz[SD_MAX_FLARE_LIGHTS];
uniform float sd_flare_rho;
uniform float sd_flare_kernel_norm;
uniform float sd_flare_sigma_rad;
uniform float sd_flare_cutoff_rad;

vec2 sd_view_angles(vec3 p, vec3 n, vec3 x_axis, vec3 eye) {
    vec3 v = normalize(eye - p);
    vec3 y_axis = cross(n, x_axis);
    float theta = atan(length(cross(v, n)), dot(v, n));  // accurate near 0, unlike acos in float32
    float phi = atan(dot(v, y_axis), dot(v, x_axis));
    return vec2(theta, phi);
}

void sd_quadric_terms(float theta, float phi, out float u, out float v) {
    u = theta * cos(phi);
    v = theta * sin(phi);
}

float sd_falloff_factor(float theta, float phi) {
    float u, v;
    sd_quadric_terms(theta, phi, u, v);
    float q = sd_falloff[0] + sd_falloff[1] * u + sd_falloff[2] * v + sd_falloff[3] * u * u + sd_falloff[4] * v * v;
    return max(q, sd_falloff_min);
}

vec3 sd_black_xyz(float theta, float phi) {
    float u, v;
    sd_quadric_terms(theta, phi, u, v);
    return sd_black[0] + sd_black[1] * u + sd_black[2] * v + sd_black[3] * (u * u) + sd_black[4] * (v * v);
}

bool sd_outside(vec3 s, float limit) {
    return any(lessThan(s, vec3(-SD_GAMUT_TOLERANCE))) || any(greaterThan(s, vec3(limit + SD_GAMUT_TOLERANCE)));
}

// Same rules as surfacedisplay.display.gamut.map_into_gamut.
vec3 sd_map_into_gamut(vec3 s, float limit) {
    if (sd_gamut_policy == 0) {
        return clamp(s, vec3(0.0), vec3(limit));
    }
    float luminance = dot(s, sd_luminance_weights);
    float total = sd_luminance_weights.x + sd_luminance_weights.y + sd_luminance_weights.z;
    vec3 neutral = vec3(max(luminance, 0.0) / total);
    float t = 1.0;
    for (int c = 0; c < 3; ++c) {
        if (s[c] < 0.0) {
            t = min(t, neutral[c] / (neutral[c] - s[c]));
        }
    }
    t = clamp(t, 0.0, 1.0);
    vec3 mapped = max(neutral + t * (s - neutral), vec3(0.0));
    float peak = max(mapped.x, max(mapped.y, mapped.z));
    if (peak > limit) {
        mapped *= limit / peak;
    }
    return mapped;
}

float sd_lut_at(int index, int channel) {
    return texelFetch(sd_lut, ivec2(index, 0), 0)[channel];
}

// Exact inverse of linear interpolation in a strictly increasing LUT (numpy.interp).
float sd_lut_inverse(float s, int channel) {
    float first = sd_lut_at(0, channel);
    float last = sd_lut_at(SD_LUT_SIZE - 1, channel);
    if (s <= first) {
        return 0.0;
    }
    if (s >= last) {
        return SD_COUNT_MAX;
    }
    int lo = 0;
    int hi = SD_LUT_SIZE - 1;
    while (hi - lo > 1) {
        int mid = (lo + hi) / 2;
        if (sd_lut_at(mid, channel) <= s) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    float a = sd_lut_at(lo, channel);
    float b = sd_lut_at(hi, channel);
    float frac = b > a ? (s - a) / (b - a) : 0.0;
    return float(lo) + clamp(frac, 0.0, 1.0);
}

vec3 sd_screen_flare(vec3 p, vec3 n, vec3 eye) {
    vec3 view = normalize(eye - p);
    vec3 mirror = 2.0 * dot(n, view) * n - view;
    vec3 diffuse = vec3(0.0);
    vec3 specular = vec3(0.0);
    for (int i = 0; i < SD_MAX_FLARE_LIGHTS; ++i) {
        if (i >= sd_flare_light_count) {
            break;
        }
        vec3 offset = sd_flare_light_position[i] - p;
        float distance_sq = dot(offset, offset);
        vec3 dir = offset / sqrt(distance_sq);
        float cos_screen = dot(dir, n);
        float cos_light = -dot(dir, sd_flare_light_normal[i]);
        if (cos_screen <= 0.0 || cos_light <= 0.0) {
            continue;
        }
        float solid = sd_flare_light_weight[i] * cos_light / distance_sq;  // L_n * solid angle
        diffuse += solid * cos_screen * sd_flare_light_xyz[i];
        float delta = atan(length(cross(dir, mirror)), dot(dir, mirror));
        if (delta <= sd_flare_cutoff_rad) {
            float x = delta / sd_flare_sigma_rad;
            specular += sd_flare_kernel_norm * exp(-0.5 * x * x) * solid * sd_flare_light_xyz[i];
        }
    }
    return sd_flare_rho / SD_PI * diffuse + specular;
}

vec3 sd_display_counts(vec3 xyz, vec3 flare, float theta, float phi, out bool out_of_gamut, out vec3 deficit) {
    deficit = max(flare - xyz, vec3(0.0));
    vec3 equivalent = sd_xyz_to_scalars * (xyz - flare - sd_black_xyz(theta, phi));
    bool outside = sd_outside(equivalent, sd_headroom);
    vec3 mapped = sd_map_into_gamut(equivalent, sd_headroom);
    vec3 drive = mapped / sd_falloff_factor(theta, phi);
    bool too_oblique = sd_outside(drive, 1.0);
    if (too_oblique) {
        drive = sd_map_into_gamut(drive, 1.0);
    }
    out_of_gamut = outside || too_oblique;
    return vec3(sd_lut_inverse(drive.r, 0), sd_lut_inverse(drive.g, 1), sd_lut_inverse(drive.b, 2));
}
