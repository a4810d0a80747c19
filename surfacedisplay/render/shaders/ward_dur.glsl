// ward_dur.glsl -- the Ward-Dur lobe and its half-vector sampling (paper Eq. 4).
//
// Mirrors surfacedisplay/materials/ward_dur.py, its conventions included:
//   * below the surface (cos_i <= 0, cos_o <= 0 or n.h <= 0) the lobe is 0;
//   * the cosine product of the denominator is floored at SD_COS_PRODUCT_MIN;
//   * alpha is floored at SD_ALPHA_MIN;
//   * tan^2(theta_h) = |n x h|^2 / max((n.h)^2, SD_C2_MIN). This equals the
//     reference's (1 - c^2) / max(c^2, 1e-12) for unit vectors, but in float32
//     1 - c^2 cancels catastrophically for narrow lobes while |n x h| does not.
// Sampling (in surface.frag.glsl): tan(theta_h) = alpha sqrt(-ln(1 - u1)),
// phi_h = 2 pi u2 in the Duff et al. (2017) tangent frame of the normal, with
// (u1, u2) the Hammersley points; exp(-tan^2 / alpha^2) = 1 - u1 exactly,
// which the pdf uses. The per-point terms are the same for every pixel and
// come from the CPU in float64 (uniforms.fis_sample_terms).

// SD_PI and the floors are surfacedisplay.materials.ward_dur's, injected by the composer.
#if !defined(SD_PI) || !defined(SD_ALPHA_MIN) || !defined(SD_COS_PRODUCT_MIN) || !defined(SD_C2_MIN)
#error "ward_dur.glsl needs the constants Python shares with it: compose it with surfacedisplay.render.gpu.source.compose"
#endif

// Tangents completing a unit normal (same construction as geometry.frames.orthonormal_basis).
void sd_orthonormal_basis(vec3 n, out vec3 tangent, out vec3 bitangent) {
    float sgn = n.z >= 0.0 ? 1.0 : -1.0;
    float a = -1.0 / (sgn + n.z);
    float b = n.x * n.y * a;
    tangent = vec3(1.0 + sgn * n.x * n.x * a, sgn * b, -sgn * n.x);
    bitangent = vec3(b, sgn + n.y * n.y * a, -n.y);
}

// exp(-tan^2 theta_h / alpha^2), 0 below the surface, with the half vector
// h = (wi + wo) / |wi + wo| never normalised: tan^2 = |n x s|^2 / (n.s)^2 for
// any multiple s of h. The caller has checked cos_i > 0 and cos_o > 0.
// inv_alpha2 = 1 / max(alpha, SD_ALPHA_MIN)^2.
float sd_ward_exponential(vec3 n, vec3 wi, vec3 wo, float inv_alpha2) {
    vec3 s = wi + wo;
    float s2 = dot(s, s);
    float cos_h = dot(n, s);                       // |s| cos(theta_h)
    if (s2 <= 1e-24 || cos_h <= 0.0) {
        return 0.0;
    }
    vec3 c = cross(n, s);
    float tan2 = dot(c, c) / max(cos_h * cos_h, SD_C2_MIN * s2);
    return exp(-tan2 * inv_alpha2);
}
