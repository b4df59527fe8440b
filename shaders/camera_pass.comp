#version 460
// camera_pass: one camera path per pixel (SPPM, Hachisuka & Jensen 2009 §4: new jittered sample
// each iteration) through specular and near-specular vertices to the first vertex rough
// enough for density estimation, the visible point (Lambert or glTF BRDF with GGX alpha >=
// CAMERA_SPECULAR_ALPHA): it keeps w_o and the textured material for f_r at deposit time.
// Reads: frame, triangles, bvh_texels, materials, lights, pixel_stats (R^2), triangle_uvs and
//        atlas_texels (textures).
// Writes: visible_points, direct_accum (emission seen + NEE), pixel_stats (initial R^2),
//         counters.max_radius_bits and camera_rays.
// Dispatch: one invocation per pixel, ceil(pixel_count / workgroup) x 1 x 1.
#extension GL_GOOGLE_include_directive : require
#include "lib/bindings.glsl"
#include "lib/rng.glsl"
#include "lib/sampling.glsl"
#include "lib/trace.glsl"
#include "lib/ggx.glsl"
#include "lib/textures.glsl"
#include "lib/materials.glsl"
#include "lib/lights.glsl"

// Direct light at a reflecting vertex (Lambert or the glTF BRDF; `n` faces w_o): one light
// sample and one BSDF sample combined with the power heuristic (Veach 1997 §9.2; pbrt-v4
// SampleLd), both weighted by the real BSDF value and pdf. Point lights have no BSDF strategy.
vec3 estimate_direct(vec3 x, vec3 n, vec3 w_o, Surface s, inout uvec4 rng, inout uint rays) {
    vec3 radiance = vec3(0.0);
    uint light = select_light(rng_next_bits(rng));
    float p_select = light_selection_pdf(light);
    vec2 u_light = rng_next2(rng);
    vec2 u_bsdf = rng_next2(rng);
    bool glossy = HAS_GLOSSY && s.kind == MATERIAL_METALLIC_ROUGHNESS;
    float u_lobe = glossy ? rng_next(rng) : 0.0;
    vec3 origin = offset_ray_origin(x, n, n);
    Hit hit;

    if (HAS_POINT_LIGHTS && light_kind(light) == LIGHT_POINT) {
        vec3 to_light = lights[light].p0_kind.xyz - origin;
        float dist_sq = dot(to_light, to_light);
        vec3 w_i = to_light * inversesqrt(dist_sq);
        float cos_x = dot(n, w_i);
        if (cos_x > 0.0 && dist_sq > 0.0) {
            rays += 1u;
            if (!trace_ray(origin, w_i, sqrt(dist_sq) * (1.0 - 1e-5), true, hit)) {
                // L = f I cos / d^2 (KHR_lights_punctual intensity in cd).
                vec3 f = reflection_f(s.kind, s, n, w_o, w_i);
                radiance += f * lights[light].emission.rgb * cos_x / (dist_sq * p_select);
            }
        }
    }

    if (HAS_AREA_LIGHTS) {
        if (light_kind(light) == LIGHT_TRIANGLE) {
            vec3 light_n;
            vec3 y = sample_triangle_light(light, u_light, light_n);
            vec3 to_light = y - origin;
            float dist_sq = dot(to_light, to_light);
            vec3 w_i = to_light * inversesqrt(dist_sq);
            float cos_x = dot(n, w_i);
            float cos_y = -dot(light_n, w_i);
            if (cos_x > 0.0 && cos_y > 0.0) {
                float pdf_light_w = p_select * dist_sq / (cos_y * lights[light].e1_area.w);
                float pdf_bsdf_w = reflection_pdf(s.kind, s, n, w_o, w_i);
                rays += 1u;
                if (!trace_ray(origin, w_i, sqrt(dist_sq) * (1.0 - 1e-4), true, hit)) {
                    float weight = power_heuristic(pdf_light_w, pdf_bsdf_w);
                    vec3 f = reflection_f(s.kind, s, n, w_o, w_i);
                    radiance += f * lights[light].emission.rgb * cos_x * weight / pdf_light_w;
                }
            }
        }
        // BSDF strategy: a BSDF-sampled direction that happens to hit an emitter's front.
        vec3 w_i;
        vec3 f_cos_over_pdf;
        float pdf_bsdf_w;
        bool sampled = true;
        if (glossy) {
            vec3 t, b;
            make_basis(n, t, b);
            vec3 w_o_local = to_local(w_o, t, b, n);
            vec3 w_i_local;
            sampled = gltf_brdf_sample(s, w_o_local, vec3(u_bsdf, u_lobe), w_i_local);
            pdf_bsdf_w = sampled ? gltf_brdf_pdf(s, w_o_local, w_i_local) : 0.0;
            sampled = sampled && pdf_bsdf_w > 0.0;
            f_cos_over_pdf = sampled ? gltf_brdf_f(s, w_o_local, w_i_local) * (w_i_local.z / pdf_bsdf_w) : vec3(0.0);
            w_i = normalize(from_local(w_i_local, t, b, n));
        } else {
            // f cos / pdf_w = albedo for a cosine-sampled Lambert direction.
            w_i = sample_cosine_hemisphere(n, u_bsdf);
            pdf_bsdf_w = max(dot(n, w_i), 0.0) * INV_PI;
            f_cos_over_pdf = s.base_color;
        }
        if (sampled) {
            rays += 1u;
            if (trace_ray(origin, w_i, RAY_T_MAX, false, hit)) {
                uint hit_light = triangle_light(hit.triangle);
                vec3 ng = triangle_normal(hit.triangle);
                float cos_y = -dot(normalize(ng), w_i);
                if (hit_light != 0u && cos_y > 0.0) {
                    uint l = hit_light - 1u;
                    float pdf_light_w = light_selection_pdf(l) * hit.t * hit.t / (cos_y * lights[l].e1_area.w);
                    float weight = power_heuristic(pdf_bsdf_w, pdf_light_w);
                    radiance += f_cos_over_pdf * lights[l].emission.rgb * weight;
                }
            }
        }
    }
    return radiance;
}

void main() {
    uint pixel = gl_GlobalInvocationID.x;
    if (pixel >= frame.image.z) return;
    uint width = frame.image.x;
    uvec4 rng = rng_seed(frame.seed.x, push.iteration, pixel, STREAM_CAMERA);

    // Pinhole ray through a jittered point of the pixel (box filter). Across iterations the
    // points follow the R2 sequence (Roberts 2018) with a per-pixel random rotation
    // (Cranley-Patterson), so each pixel's area is stratified: edges converge far faster
    // than with independent jitter, and the estimate stays unbiased. (The error estimate's
    // variance assumes independent passes, so it overstates the noise where the stratified
    // jitter matters most: pixels straddling a bright edge.)
    uvec4 pixel_rng = rng_seed(frame.seed.x, 0u, pixel, STREAM_JITTER);
    vec2 rotation = rng_next2(pixel_rng);
    // Step (1/phi_2, 1/phi_2^2) in 0.32 fixed point: exact modulo 1 for any iteration count.
    uvec2 r2 = push.iteration * uvec2(3242174890u, 2447445414u);
    vec2 jitter = fract(rotation + vec2(r2 >> 8u) * (1.0 / 16777216.0));
    vec2 film = (vec2(pixel % width, pixel / width) + jitter) / vec2(frame.image.xy);
    vec2 ndc = vec2(2.0 * film.x - 1.0, 1.0 - 2.0 * film.y);
    vec3 origin = frame.camera_origin.xyz;
    vec3 dir = normalize(frame.camera_forward.xyz + ndc.x * frame.camera_right.xyz + ndc.y * frame.camera_up.xyz);

    vec3 beta = vec3(1.0);
    vec3 radiance = vec3(0.0);
    float path_length = 0.0;
    uint rays = 0u;
    VisiblePoint vp;
    vp.position_valid = vec4(0.0);
    vp.normal_material = vec4(0.0);
    vp.beta = vec4(0.0);
    vp.w_o_alpha = vec4(0.0);
    vp.base_color_metallic = vec4(0.0);

    // Set after NEE at a near-specular glTF-BRDF vertex, whose estimate already covers the
    // emission the next hit could see (both MIS strategies): that emission is not added again.
    bool direct_done = false;
    for (uint depth = 0u; depth < frame.sizes.w; ++depth) {
        Hit hit;
        rays += 1u;
        if (!trace_ray(origin, dir, RAY_T_MAX, false, hit)) break;
        vec3 x = origin + hit.t * dir;
        path_length += hit.t;
        uint material = triangle_material(hit.triangle);
        vec3 ng = normalize(triangle_normal(hit.triangle));
        vec3 w_o = -dir;
        Surface s = surface_at(material, hit.triangle, hit.barycentrics);

        // Emission seen directly or through specular vertices (one-sided, CCW normal).
        if (HAS_AREA_LIGHTS && dot(ng, w_o) > 0.0 && !direct_done) radiance += beta * s.emission;
        direct_done = false;

        uint kind = s.kind;
        bool specular = HAS_SPECULAR && (kind == MATERIAL_MIRROR || kind == MATERIAL_DIELECTRIC);
        // Rough glass and near-specular glTF-BRDF vertices are sampled, not stored
        // (CAMERA_SPECULAR_ALPHA in materials.glsl).
        bool glossy_pass = HAS_GLOSSY && (kind == MATERIAL_ROUGH_DIELECTRIC
            || (kind == MATERIAL_METALLIC_ROUGHNESS && s.alpha < CAMERA_SPECULAR_ALPHA));
        vec3 n = dot(ng, w_o) >= 0.0 ? ng : -ng;
        if (!specular && !glossy_pass) {
            vp.position_valid = vec4(x, 1.0);
            vp.normal_material = vec4(n, uintBitsToFloat(material));
            vp.beta = vec4(beta, 0.0);
            vp.w_o_alpha = vec4(w_o, s.alpha);
            vp.base_color_metallic = vec4(s.base_color, s.metallic);
            if (DIRECT_PHOTONS) {
                // photons carry direct light too
            } else {
                radiance += beta * estimate_direct(x, n, w_o, s, rng, rays);
            }
            break;
        }
        if (specular) {
            dir = scatter_specular(material, s.base_color, ng, dir, rng_next(rng), true, beta);
        } else {
            if (kind == MATERIAL_METALLIC_ROUGHNESS) {
                if (DIRECT_PHOTONS) {
                    // photons carry direct light (camera paths see emitters only by hitting them)
                } else {
                    radiance += beta * estimate_direct(x, n, w_o, s, rng, rays);
                    direct_done = true;
                }
            }
            vec3 u = vec3(rng_next2(rng), rng_next(rng));
            vec3 scattered;
            if (!scatter_glossy(s, ng, dir, u, true, beta, scattered)) break;
            dir = scattered;
        }
        origin = offset_ray_origin(x, ng, dir);
        if (max_component(beta) <= 0.0) break;
    }
    visible_points[pixel] = vp;

    if (vp.position_valid.w > 0.0) {
        // Initial radius from the pixel footprint at the visible point (DESIGN.md §2), unless fixed.
        float radius_sq = pixel_stats[pixel].tau_radius_sq.a;
        if (radius_sq == 0.0) {
            float r0 = frame.radius.x > 0.0 ? frame.radius.x : frame.radius.y * frame.radius.w * path_length;
            radius_sq = max(r0 * r0, 1e-30);
            pixel_stats[pixel].tau_radius_sq.a = radius_sq;
        }
        atomicMax(counters.max_radius_bits, floatBitsToUint(sqrt(radius_sq)));
    }

    // L_direct summed with Kahan compensation (long runs add 1e5+ iterations). A non-finite
    // sample would poison the sum forever; it is dropped (and cannot arise from valid input).
    if (!all_finite(radiance)) radiance = vec3(0.0);
    DirectAccum acc = direct_accum[pixel];
    precise vec3 y = radiance - acc.compensation.rgb;
    precise vec3 t = acc.sum.rgb + y;
    precise vec3 c = (t - acc.sum.rgb) - y;
    acc.compensation.rgb = c;
    acc.sum.rgb = t;
    acc.last = vec4(radiance, 0.0);
    direct_accum[pixel] = acc;
    atomicAdd(counters.camera_rays, rays);
}
