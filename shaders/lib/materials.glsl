// BSDFs of DESIGN.md §5: Lambert, perfect mirror, smooth dielectric, the glTF 2.0 reference
// BRDF (Appendix B) and the GGX rough dielectric (Walter et al. 2007).
// Requires bindings.glsl, sampling.glsl, ggx.glsl, textures.glsl, vertex_colors.glsl and
// shading_normals.glsl.
// With shading normals (lib/shading_normals.glsl) every BSDF works about the shading normal n_s,
// while the geometric normal decides the side: a direction sampled about n_s that leaves on the
// wrong side of the true surface ends the path (a leak: energy lost, never gained).
#ifndef MATERIALS_GLSL
#define MATERIALS_GLSL

#include "vertex_colors.glsl"

// Texel `k` of material `material` (GpuMaterial: texel 0 base_color | kind, 1 emission | ior,
// 2 roughness, metallic): an image load is one vector load per lane on lavapipe.
vec4 material_texel(uint material, uint k) { return imageLoad(material_texels, int(material * MATERIAL_TEXELS + k)); }

uint material_kind(uint material) { return floatBitsToUint(material_texel(material, 0u).w); }
vec3 material_base_color(uint material) { return material_texel(material, 0u).xyz; }
vec3 material_emission(uint material) { return material_texel(material, 1u).xyz; }

// Lambert: f = albedo / pi for w_o, w_i on the same side of the surface (the side `n` points to),
// 0 for transmission. Diffuse surfaces reflect on both sides (n is flipped to face w_o). With
// shading normals `n` is n_s and the test is on the light's side (w_i toward it in radiance
// terms) only: f does not depend on w_o, so a viewer below the shading hemisphere (near a smooth
// mesh's silhouette) still sees it lit, and the geometric side is the caller's test.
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

// The two branches of a smooth dielectric vertex (`dir_in` toward the surface): the Fresnel
// reflectance F, the probability of reflecting; the mirror direction; the refracted direction
// (vec3(0) where refract() rounds to total internal reflection, which fresnel_dielectric() may
// not have) and its weight, the tint and, for radiance, (eta_i / eta_t)^2.
// With shading normals the interface is the plane of n_s (`ns`, on ng's side; ng itself without
// them) and the side is ng's: a branch whose direction leaves on the wrong side of the true
// surface gets weight 0 (a leak), and photons (!carries_radiance) take the adjoint correction
// (photon_shading_correction) in each branch's weight.
struct DielectricBranches {
    float reflectance;
    vec3 reflected;
    vec3 refracted;
    vec3 reflected_weight;
    vec3 refracted_weight;
};

DielectricBranches dielectric_branches(uint material, vec3 base_color, vec3 ng, vec3 ns, vec3 dir_in, bool carries_radiance) {
    float ior = material_texel(material, 1u).w;
    bool entering = dot(dir_in, ng) < 0.0;
    vec3 n = entering ? ng : -ng;
    vec3 m = entering ? ns : -ns;  // the interface's normal on the incident side
    float eta = entering ? ior : 1.0 / ior;
    float cos_i = min(1.0, -dot(dir_in, m));
    // A direction below the shading plane though above the true one meets the interface at grazing.
    if (HAS_SHADING_NORMALS) cos_i = max(cos_i, 0.0);
    DielectricBranches b;
    b.reflectance = fresnel_dielectric(cos_i, eta);
    b.reflected = reflect(dir_in, m);
    vec3 refracted = refract(dir_in, m, 1.0 / eta);
    b.refracted = dot(refracted, refracted) == 0.0 ? vec3(0.0) : normalize(refracted);
    b.reflected_weight = vec3(1.0);
    b.refracted_weight = carries_radiance ? base_color * (1.0 / (eta * eta)) : base_color;
    if (HAS_SHADING_NORMALS) {
        if (dot(b.reflected, n) <= 0.0) b.reflected_weight = vec3(0.0);
        if (dot(b.refracted, n) >= 0.0) b.refracted_weight = vec3(0.0);
        if (!carries_radiance) {
            b.reflected_weight *= photon_shading_correction(-dir_in, b.reflected, n, m);
            b.refracted_weight *= photon_shading_correction(-dir_in, b.refracted, n, m);
        }
    }
    return b;
}

bool dielectric_refracts(DielectricBranches b) { return dot(b.refracted, b.refracted) > 0.0; }

// Reflects when u < F (or under total internal reflection), else refracts with beta *= its
// weight; `branch` as in scatter_specular.
vec3 choose_dielectric_branch(DielectricBranches b, float u, inout vec3 beta, out vec2 branch) {
    bool reflects = u < b.reflectance;
    branch = vec2(min(b.reflectance, 1.0 - b.reflectance), reflects == (b.reflectance < 0.5) ? 1.0 : 0.0);
    if (reflects || !dielectric_refracts(b)) {
        beta *= b.reflected_weight;
        return b.reflected;
    }
    beta *= b.refracted_weight;
    return b.refracted;
}

// Specular scattering for mirror and dielectric. `dir_in` points toward the surface;
// `base_color` is the reflectance / tint at the hit (textures applied, surface_at).
// `branch` = (probability of the less likely of reflection and refraction, 1 if that one was
// drawn): the evidence the error estimate needs before it trusts a camera path's variance
// (Fresnel's discrete choice, src/stats.rs unseen_branch_variance); (0, 0) for a mirror.
// Camera paths carry radiance: at a refraction beta is scaled by (eta_i / eta_t)^2, photon flux
// is not (Veach 1997, §5.2, non-symmetric scattering due to refraction). The outside medium is air.
// `ns`: the shading normal on ng's side (ng without shading normals); a leak leaves beta 0.
vec3 scatter_specular(uint material, vec3 base_color, vec3 ng, vec3 ns, vec3 dir_in, float u, bool carries_radiance, inout vec3 beta, out vec2 branch) {
    uint kind = material_kind(material);
    branch = vec2(0.0);
    if (kind == MATERIAL_MIRROR) {
        beta *= base_color;
        vec3 dir_out = reflect(dir_in, ns);
        if (HAS_SHADING_NORMALS) {
            vec3 n = dot(dir_in, ng) < 0.0 ? ng : -ng;
            if (dot(dir_out, n) <= 0.0) beta = vec3(0.0);
            if (!carries_radiance) beta *= photon_shading_correction(-dir_in, dir_out, n, ns);
        }
        return dir_out;
    }
    return choose_dielectric_branch(dielectric_branches(material, base_color, ng, ns, dir_in, carries_radiance), u, beta, branch);
}

// ---- glossy materials ----

// Camera paths treat a glTF-BRDF vertex with GGX alpha below this as specular: they sample it
// and go on instead of storing the visible point there. Half of D's projected mass lies within
// atan(alpha) of the normal, 5.7 degrees at alpha 0.1 (roughness 0.32): a density estimate
// there weights the few photons inside the lobe by up to 1 / (4 pi alpha^2) and shows them as
// fireflies, while the camera path resolves the lobe with NEE (and MIS) at the vertex itself
// and a new sample every iteration. (At 0.04 the gold sphere of scenes/textured-environment,
// alpha 0.09, was a field of fireflies after 24 iterations; passed through, it is clean.)
const float CAMERA_SPECULAR_ALPHA = 0.1;
// Smallest GGX alpha used: roughness 0 of a non-mirror material is evaluated as alpha 1e-3,
// which keeps D finite in float.
const float MIN_GGX_ALPHA = 1e-3;

// A material at a surface point, textures applied.
struct Surface {
    uint kind;
    vec3 base_color;
    float metallic;
    float alpha;       // GGX alpha = roughness^2 (glTF Appendix B)
    float ior;
    vec3 emission;
};

// The surface a visible point stored (textures already applied at camera_pass): what f_r at a
// photon deposit and NEE at a PPM hit point need. Emission and ior are not stored.
Surface visible_point_surface(VisiblePoint vp) {
    Surface s;
    s.kind = material_kind(vp.material);
    s.base_color = vp.base_color;
    s.metallic = vp.metallic;
    s.alpha = vp.alpha;
    s.ior = 1.5;
    s.emission = vec3(0.0);
    return s;
}

Surface surface_at(uint material, uint triangle, vec2 barycentrics) {
    vec4 colour_kind = material_texel(material, 0u);
    vec4 emission_ior = material_texel(material, 1u);
    vec4 roughness_metallic = material_texel(material, 2u);
    Surface s;
    s.kind = floatBitsToUint(colour_kind.w);
    s.base_color = colour_kind.xyz;
    s.emission = emission_ior.xyz;
    s.ior = emission_ior.w;
    float roughness = roughness_metallic.x;
    s.metallic = roughness_metallic.y;
    if (HAS_TEXTURES) {
        GpuMaterial m = materials[material];
        bool textured = m.base_color_texture.width != 0u || m.metallic_roughness_texture.width != 0u
            || m.emissive_texture.width != 0u;
        if (textured) {
            // Each texture at its own TEXCOORD set and KHR_texture_transform (textures.glsl).
            if (m.base_color_texture.width != 0u) {
                vec2 uv = texture_uv(m.base_color_texture, m.base_color_uv_u, m.base_color_uv_v, triangle, barycentrics);
                s.base_color *= sample_texture(m.base_color_texture, uv).rgb;
            }
            if (m.metallic_roughness_texture.width != 0u) {
                vec2 uv = texture_uv(m.metallic_roughness_texture, m.metallic_roughness_uv_u, m.metallic_roughness_uv_v, triangle, barycentrics);
                vec4 mr = sample_texture(m.metallic_roughness_texture, uv);
                roughness *= mr.g;
                s.metallic *= mr.b;
            }
            if (m.emissive_texture.width != 0u) {
                vec2 uv = texture_uv(m.emissive_texture, m.emissive_uv_u, m.emissive_uv_v, triangle, barycentrics);
                s.emission *= sample_texture(m.emissive_texture, uv).rgb;
            }
        }
    }
    // COLOR_0 multiplies the base colour (glTF 2.0 §3.9.2), on camera and photon paths alike.
    if (HAS_VERTEX_COLORS) s.base_color *= vertex_color(triangle, barycentrics).rgb;
    s.alpha = max(roughness * roughness, MIN_GGX_ALPHA);
    return s;
}

// Schlick's (1 - cos)^5 (Schlick 1994 eq. 24).
float schlick_weight(float cos_theta) {
    float m = clamp(1.0 - cos_theta, 0.0, 1.0);
    float m2 = m * m;
    return m2 * m2 * m;
}

// f0 of the dielectric layer: ((1 - ior) / (1 + ior))^2 with glTF's ior 1.5.
const float GLTF_DIELECTRIC_F0 = 0.04;

// glTF 2.0 Appendix B, local frame (z = normal, w_o.z > 0):
//   specular = V * D;  metal = conductor_fresnel(baseColor, specular);
//   dielectric = fresnel_mix(1.5, diffuse(baseColor) = baseColor / pi, specular);
//   f = mix(dielectric, metal, metallic); both Fresnel terms at v . h.
vec3 gltf_brdf_f(Surface s, vec3 w_o, vec3 w_i) {
    if (w_o.z <= 0.0 || w_i.z <= 0.0) return vec3(0.0);
    vec3 h = normalize(w_o + w_i);
    float w = schlick_weight(dot(w_o, h));
    float f_dielectric = GLTF_DIELECTRIC_F0 + (1.0 - GLTF_DIELECTRIC_F0) * w;
    vec3 f_metal = s.base_color + (1.0 - s.base_color) * w;
    float specular = ggx_visibility(w_o.z, w_i.z, s.alpha) * ggx_d(h, s.alpha);
    vec3 dielectric = (1.0 - f_dielectric) * s.base_color * INV_PI + f_dielectric * specular;
    return mix(dielectric, f_metal * specular, s.metallic);
}

// Probability of sampling the specular lobe: the lobes' albedo estimates, kept within
// [0.1, 0.9] while both lobes exist so neither is starved. The specular lobe reflects about
// F(n . v) (its half vectors lie near n); the diffuse lobe's (1 - F(v . h)) is taken at f0, since
// its half vectors sit between v and cosine-distributed directions, where v . h >= ~0.7 and F is
// close to f0 even at grazing views (F(n . v) there would starve the diffuse lobe, and photon
// weights f cos / pdf would exceed 1 and be capped).
float gltf_specular_probability(Surface s, vec3 w_o) {
    float w = schlick_weight(w_o.z);
    float f_dielectric = GLTF_DIELECTRIC_F0 + (1.0 - GLTF_DIELECTRIC_F0) * w;
    float specular = (1.0 - s.metallic) * f_dielectric + s.metallic * max_component(s.base_color + (1.0 - s.base_color) * w);
    float diffuse = (1.0 - s.metallic) * (1.0 - GLTF_DIELECTRIC_F0) * max_component(s.base_color);
    if (diffuse <= 0.0) return 1.0;
    return clamp(specular / (specular + diffuse), 0.1, 0.9);
}

// Mixture pdf_w of gltf_brdf_sample: VNDF-sampled reflection and cosine-weighted diffuse.
float gltf_brdf_pdf(Surface s, vec3 w_o, vec3 w_i) {
    if (w_o.z <= 0.0 || w_i.z <= 0.0) return 0.0;
    float p_specular = gltf_specular_probability(s, w_o);
    vec3 h = normalize(w_o + w_i);
    float pdf_specular = ggx_vndf_pdf(w_o, h, s.alpha) / (4.0 * max(dot(w_o, h), 1e-8));
    return p_specular * pdf_specular + (1.0 - p_specular) * w_i.z * INV_PI;
}

// Samples w_i (local); false when the sample leaves below the surface (the path ends).
bool gltf_brdf_sample(Surface s, vec3 w_o, vec3 u, out vec3 w_i) {
    if (u.z < gltf_specular_probability(s, w_o)) {
        vec3 h = sample_ggx_vndf(w_o, s.alpha, u.xy);
        w_i = reflect(-w_o, h);
    } else {
        w_i = sample_cosine_hemisphere(vec3(0.0, 0.0, 1.0), u.xy);
    }
    return w_i.z > 0.0;
}

vec3 to_local(vec3 v, vec3 t, vec3 b, vec3 n) { return vec3(dot(v, t), dot(v, b), dot(v, n)); }
vec3 from_local(vec3 v, vec3 t, vec3 b, vec3 n) { return v.x * t + v.y * b + v.z * n; }

// A local w_o lifted to just above the horizon when it is at or below it: what the glossy
// sampling always does (scatter_glossy), and, with shading normals, the evaluation too, where a
// viewer on the true surface's side may be below the shading hemisphere.
vec3 above_horizon(vec3 w_local) {
    w_local.z = max(w_local.z, 1e-7);
    return normalize(w_local);
}

// w_o in the local frame of a BSDF evaluation.
vec3 evaluation_w_o(vec3 w_o_local) {
    if (HAS_SHADING_NORMALS) return above_horizon(w_o_local);
    return w_o_local;
}

// Reflection-only BSDF of a visible point (Lambert or the glTF BRDF), world space; `n` faces w_o
// (with shading normals, n_s; the geometric side is the caller's test).
vec3 reflection_f(uint kind, Surface s, vec3 n, vec3 w_o, vec3 w_i) {
    if (!(HAS_GLOSSY && kind == MATERIAL_METALLIC_ROUGHNESS)) return lambert_f(s.base_color, n, w_i);
    vec3 t, b;
    make_basis(n, t, b);
    return gltf_brdf_f(s, evaluation_w_o(to_local(w_o, t, b, n)), to_local(w_i, t, b, n));
}

float reflection_pdf(uint kind, Surface s, vec3 n, vec3 w_o, vec3 w_i) {
    if (!(HAS_GLOSSY && kind == MATERIAL_METALLIC_ROUGHNESS)) return max(dot(n, w_i), 0.0) * INV_PI;
    vec3 t, b;
    make_basis(n, t, b);
    return gltf_brdf_pdf(s, evaluation_w_o(to_local(w_o, t, b, n)), to_local(w_i, t, b, n));
}

// Rough dielectric (Walter et al. 2007) sampled through the visible normals: pick h from
// D_{w_o}, then reflection with probability F(w_o . h), else refraction through h. Both give
// f |cos| / pdf = G2 / G1(w_o) (Heitz 2018 §2 with Walter eq. 38-41), at most 1, times the
// tint on refraction. `eta` = eta_t / eta_i on the side of w_o (local, w_o.z > 0). `branch` as
// in scatter_specular, for the choice given h.
bool rough_dielectric_sample(float alpha, float eta, vec3 w_o, vec3 u, out vec3 w_i, out float weight, out bool refracted, out vec2 branch) {
    vec3 h = sample_ggx_vndf(w_o, alpha, u.xy);
    float cos_oh = dot(w_o, h);
    refracted = false;
    float reflectance = fresnel_dielectric(cos_oh, eta);
    bool reflects = u.z < reflectance;
    branch = vec2(min(reflectance, 1.0 - reflectance), reflects == (reflectance < 0.5) ? 1.0 : 0.0);
    if (reflects) {
        w_i = reflect(-w_o, h);
    } else {
        w_i = refract(-w_o, h, 1.0 / eta);
        if (dot(w_i, w_i) == 0.0) {
            w_i = reflect(-w_o, h);  // refract() rounded to total internal reflection
        } else {
            w_i = normalize(w_i);
            refracted = true;
        }
    }
    weight = ggx_g2(w_o, w_i, alpha) / ggx_g1(w_o, alpha);
    return refracted ? w_i.z < 0.0 : w_i.z > 0.0;
}

// BSDF sampling at a glTF-BRDF or rough-dielectric vertex. `dir_in` points toward the surface;
// returns false when the path ends. beta *= f |cos| / pdf; camera paths (carries_radiance)
// also take (eta_i / eta_t)^2 on refraction, photon flux does not (Veach 1997 §5.2). `branch` as
// in scatter_specular (rough dielectric; (0, 0) for the glTF BRDF, whose lobes are continuous).
// `ns`: the shading normal on ng's side (ng without shading normals), about which the lobes are
// sampled; a direction leaving on the wrong side of the true surface ends the path, and photons
// take the adjoint correction (photon_shading_correction).
bool scatter_glossy(Surface s, vec3 ng, vec3 ns, vec3 dir_in, vec3 u, bool carries_radiance, inout vec3 beta, out vec3 dir_out, out vec2 branch) {
    bool entering = dot(dir_in, ng) < 0.0;
    vec3 n = entering ? ng : -ng;
    vec3 m = entering ? ns : -ns;
    vec3 t, b;
    make_basis(m, t, b);
    vec3 w_o = above_horizon(to_local(-dir_in, t, b, m));
    vec3 w_i;
    dir_out = vec3(0.0);
    branch = vec2(0.0);
    bool refracted = false;
    if (s.kind == MATERIAL_ROUGH_DIELECTRIC) {
        float eta = entering ? s.ior : 1.0 / s.ior;
        float weight;
        if (!rough_dielectric_sample(s.alpha, eta, w_o, u, w_i, weight, refracted, branch)) return false;
        beta *= weight;
        if (refracted) {
            beta *= s.base_color;
            if (carries_radiance) beta *= 1.0 / (eta * eta);
        }
    } else {
        if (!gltf_brdf_sample(s, w_o, u, w_i)) return false;
        float pdf = gltf_brdf_pdf(s, w_o, w_i);
        if (!(pdf > 0.0)) return false;
        beta *= gltf_brdf_f(s, w_o, w_i) * (w_i.z / pdf);
    }
    dir_out = normalize(from_local(w_i, t, b, m));
    if (HAS_SHADING_NORMALS) {
        if ((dot(dir_out, n) > 0.0) == refracted) return false;  // a leak
        if (!carries_radiance) beta *= photon_shading_correction(-dir_in, dir_out, n, m);
    }
    return true;
}

#endif
