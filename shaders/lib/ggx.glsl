// GGX (Trowbridge-Reitz) microfacet distribution, Smith masking-shadowing and visible-normal
// sampling: pure functions in the local shading frame (z = surface normal), unit vectors.
// Requires sampling.glsl (PI).
#ifndef GGX_GLSL
#define GGX_GLSL

// GGX normal distribution D(h) of a unit h (Walter et al. 2007 eq. 33; glTF 2.0 Appendix B
// "Specular BRDF"). Its denominator h.z^2 (a^2 - 1) + 1 = a^2 h.z^2 + (h.x^2 + h.y^2): the sine
// from h.x, h.y keeps f32 precision near the normal, where 1 - h.z^2 (steps of 1.2e-7) would
// swamp a^2 = 1e-6 at the narrowest lobe (D off by 11% at alpha 1e-3).
float ggx_d(vec3 h, float alpha) {
    if (h.z <= 0.0) return 0.0;
    float a2 = alpha * alpha;
    float d = a2 * h.z * h.z + dot(h.xy, h.xy);
    return a2 / (PI * d * d);
}

// Smith Lambda for GGX (Heitz 2014, "Understanding the Masking-Shadowing Function", eq. 86).
float ggx_lambda(vec3 w, float alpha) {
    float cos2 = w.z * w.z;
    if (cos2 <= 0.0) return 0.0;
    float root = sqrt(alpha * alpha + (1.0 - alpha * alpha) * cos2);
    return (root / abs(w.z) - 1.0) * 0.5;
}

// Smith masking G1(w) = 1 / (1 + Lambda(w)) (Heitz 2014 eq. 43).
float ggx_g1(vec3 w, float alpha) { return 1.0 / (1.0 + ggx_lambda(w, alpha)); }

// Height-correlated masking-shadowing G2 = 1 / (1 + Lambda(w_o) + Lambda(w_i)) (Heitz 2014
// eq. 99), used for reflection and transmission alike (as pbrt-v4 does).
float ggx_g2(vec3 w_o, vec3 w_i, float alpha) {
    return 1.0 / (1.0 + ggx_lambda(w_o, alpha) + ggx_lambda(w_i, alpha));
}

// Visibility term V = G2 / (4 |n.l| |n.v|) in glTF 2.0 Appendix B's closed form:
// 0.5 / (|n.l| sqrt(a^2 + (1 - a^2) (n.v)^2) + |n.v| sqrt(a^2 + (1 - a^2) (n.l)^2)).
float ggx_visibility(float cos_o, float cos_i, float alpha) {
    float a2 = alpha * alpha;
    float denominator = cos_i * sqrt(a2 + (1.0 - a2) * cos_o * cos_o) + cos_o * sqrt(a2 + (1.0 - a2) * cos_i * cos_i);
    return denominator > 0.0 ? 0.5 / denominator : 0.0;
}

// A microfacet normal h distributed as the visible normals D_{w_o}(h) seen from w_o
// (Heitz 2018, "Sampling the GGX Distribution of Visible Normals", JCGT 7(4), listing 1).
// w_o_local.z > 0; u in [0, 1)^2. Returns h with h.z >= 0.
vec3 sample_ggx_vndf(vec3 w_o_local, float alpha, vec2 u) {
    // §3.2: stretch the view direction to the hemisphere configuration.
    vec3 v = normalize(vec3(alpha * w_o_local.x, alpha * w_o_local.y, w_o_local.z));
    // §4.1: orthonormal basis around v (t1 = e_x when v is the normal).
    float len_sq = v.x * v.x + v.y * v.y;
    vec3 t1 = len_sq > 0.0 ? vec3(-v.y, v.x, 0.0) * inversesqrt(len_sq) : vec3(1.0, 0.0, 0.0);
    vec3 t2 = cross(v, t1);
    // §4.2: a point of the projected area: a disk, its lower half squashed by (1 + v.z) / 2.
    float r = sqrt(u.x);
    float phi = 2.0 * PI * u.y;
    float p1 = r * cos(phi);
    float p2 = r * sin(phi);
    float s = 0.5 * (1.0 + v.z);
    p2 = (1.0 - s) * sqrt(max(0.0, 1.0 - p1 * p1)) + s * p2;
    // §4.3: reproject onto the hemisphere; §3.4: unstretch to the ellipsoid.
    vec3 n_h = p1 * t1 + p2 * t2 + sqrt(max(0.0, 1.0 - p1 * p1 - p2 * p2)) * v;
    return normalize(vec3(alpha * n_h.x, alpha * n_h.y, max(1e-7, n_h.z)));
}

// Density of sample_ggx_vndf over microfacet normals (solid angle of h):
// D_{w_o}(h) = G1(w_o) max(0, w_o . h) D(h) / w_o.z (Heitz 2018 eq. 3). The reflected direction
// 2 (w_o . h) h - w_o then has pdf_w = D_{w_o}(h) / (4 w_o . h) (Walter et al. 2007 eq. 14).
float ggx_vndf_pdf(vec3 w_o_local, vec3 h, float alpha) {
    if (w_o_local.z <= 0.0) return 0.0;
    return ggx_g1(w_o_local, alpha) * max(0.0, dot(w_o_local, h)) * ggx_d(h, alpha) / w_o_local.z;
}

#endif
