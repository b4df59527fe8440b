// BSDFs of DESIGN.md §5 for this milestone: Lambert, perfect mirror, smooth dielectric.
// Requires bindings.glsl and sampling.glsl.
#ifndef MATERIALS_GLSL
#define MATERIALS_GLSL

uint material_kind(uint material) { return floatBitsToUint(materials[material].base_color_kind.w); }
vec3 material_base_color(uint material) { return materials[material].base_color_kind.rgb; }
vec3 material_emission(uint material) { return materials[material].emission_ior.rgb; }

// Lambert: f = albedo / pi for w_o, w_i on the same side of the surface (the side `n` points to),
// 0 for transmission. Diffuse surfaces reflect on both sides (n is flipped to face w_o).
vec3 lambert_f(vec3 albedo, vec3 n, vec3 w_i) {
    return dot(n, w_i) > 0.0 ? albedo * INV_PI : vec3(0.0);
}

// Unpolarized Fresnel reflectance of a smooth dielectric interface; cos_i >= 0 on the incident
// side, eta = eta_t / eta_i. Returns 1 under total internal reflection (Born & Wolf; pbrt-v4 9.3).
float fresnel_dielectric(float cos_i, float eta) {
    float sin2_t = (1.0 - cos_i * cos_i) / (eta * eta);
    if (sin2_t >= 1.0) return 1.0;
    float cos_t = sqrt(1.0 - sin2_t);
    float r_parl = (eta * cos_i - cos_t) / (eta * cos_i + cos_t);
    float r_perp = (cos_i - eta * cos_t) / (cos_i + eta * cos_t);
    return 0.5 * (r_parl * r_parl + r_perp * r_perp);
}

// Specular scattering for mirror and dielectric. `dir_in` points toward the surface.
// Camera paths carry radiance: at a refraction beta is scaled by (eta_i / eta_t)^2, photon flux
// is not (Veach 1997, §5.2, non-symmetric scattering due to refraction). The outside medium is air.
vec3 scatter_specular(uint material, vec3 ng, vec3 dir_in, float u, bool carries_radiance, inout vec3 beta) {
    uint kind = material_kind(material);
    vec3 base_color = material_base_color(material);
    if (kind == MATERIAL_MIRROR) {
        beta *= base_color;
        return reflect(dir_in, ng);
    }
    float ior = materials[material].emission_ior.a;
    bool entering = dot(dir_in, ng) < 0.0;
    vec3 n = entering ? ng : -ng;
    float eta = entering ? ior : 1.0 / ior;
    float cos_i = min(1.0, -dot(dir_in, n));
    float reflectance = fresnel_dielectric(cos_i, eta);
    if (u < reflectance) {
        return reflect(dir_in, n);
    }
    vec3 dir_out = refract(dir_in, n, 1.0 / eta);
    // At the critical angle refract() may round to total internal reflection (returns 0)
    // where fresnel_dielectric() did not.
    if (dot(dir_out, dir_out) == 0.0) return reflect(dir_in, n);
    beta *= base_color;
    if (carries_radiance) beta *= 1.0 / (eta * eta);
    return normalize(dir_out);
}

#endif
