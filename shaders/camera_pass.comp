#version 460
// camera_pass: one camera path per pixel (SPPM, Hachisuka & Jensen 2009 §4: new jittered sample
// each iteration) through specular vertices to the first diffuse vertex, the visible point.
// Reads: frame, triangles, bvh_texels, materials, lights, pixel_stats (R^2).
// Writes: visible_points, direct_accum (emission seen + NEE), pixel_stats (initial R^2),
//         counters.max_radius_bits, camera_rays and camera_paths_cut.
// Dispatch: one invocation per pixel, ceil(pixel_count / workgroup) x 1 x 1.
#extension GL_GOOGLE_include_directive : require
#include "lib/bindings.glsl"
#include "lib/rng.glsl"
#include "lib/sampling.glsl"
#include "lib/trace.glsl"
#include "lib/materials.glsl"
#include "lib/light_sampling.glsl"
#include "lib/lights.glsl"
#include "lib/camera.glsl"

// Direct light at a diffuse vertex: one light sample and one BSDF sample combined with the power
// heuristic (Veach 1997 §9.2; pbrt-v4 SampleLd). Point, spot and directional lights have no BSDF
// strategy; a BSDF-sampled ray that escapes sees the environment.
vec3 estimate_direct(vec3 x, float scale, vec3 n, vec3 albedo, inout uvec4 rng, inout uint rays) {
    vec3 radiance = vec3(0.0);
    uint light = select_light_for_nee(rng_next_bits(rng));
    float p_select = light_nee_selection_pdf(light);
    vec2 u_light = rng_next2(rng);
    vec2 u_bsdf = rng_next2(rng);
    vec3 origin = offset_ray_origin(x, scale, n, n);
    Hit hit;

    if (HAS_POINT_LIGHTS && light_kind(light) == LIGHT_POINT) {
        vec3 to_light = lights[light].p0_kind.xyz - origin;
        float dist_sq = dot(to_light, to_light);
        vec3 w_i = to_light * inversesqrt(dist_sq);
        float cos_x = dot(n, w_i);
        if (cos_x > 0.0 && dist_sq > 0.0) {
            rays += 1u;
            if (!trace_ray(origin, w_i, sqrt(dist_sq) * (1.0 - 1e-5), true, hit)) {
                // L = I cos / d^2 (KHR_lights_punctual intensity in cd).
                radiance += albedo * INV_PI * lights[light].emission.rgb * cos_x / (dist_sq * p_select);
            }
        }
    }

    if (HAS_SPOT_LIGHTS && light_kind(light) == LIGHT_SPOT) {
        GpuLight l = lights[light];
        vec3 to_light = l.p0_kind.xyz - origin;
        float dist_sq = dot(to_light, to_light);
        vec3 w_i = to_light * inversesqrt(dist_sq);
        float cos_x = dot(n, w_i);
        // Falloff at the angle between the cone's axis and the direction to x.
        float falloff = spot_falloff(-dot(l.e1_area.xyz, w_i), l.e2.x, l.e2.y);
        if (cos_x > 0.0 && dist_sq > 0.0 && falloff > 0.0) {
            rays += 1u;
            if (!trace_ray(origin, w_i, sqrt(dist_sq) * (1.0 - 1e-5), true, hit)) {
                // L = I att cos / d^2 (KHR_lights_punctual intensity in cd).
                radiance += albedo * INV_PI * l.emission.rgb * (falloff * cos_x / (dist_sq * p_select));
            }
        }
    }

    if (HAS_DIRECTIONAL_LIGHTS && light_kind(light) == LIGHT_DIRECTIONAL) {
        vec3 w_i = -lights[light].p0_kind.xyz;
        float cos_x = dot(n, w_i);
        if (cos_x > 0.0) {
            rays += 1u;
            if (!trace_ray(origin, w_i, RAY_T_MAX, true, hit)) {
                // E in lux on a surface facing the light: L = f E cos.
                radiance += albedo * INV_PI * lights[light].emission.rgb * (cos_x / p_select);
            }
        }
    }

    if (has_environment() && light_kind(light) == LIGHT_ENVIRONMENT) {
        // Light strategy of the environment: uniform directions, or the map's importance sampling.
        float pdf_env_w;
        vec3 w_i = sample_environment(u_light, pdf_env_w);
        float cos_x = dot(n, w_i);
        if (cos_x > 0.0 && pdf_env_w > 0.0) {
            float pdf_light_w = p_select * pdf_env_w;
            float pdf_bsdf_w = cos_x * INV_PI;
            rays += 1u;
            if (!trace_ray(origin, w_i, RAY_T_MAX, true, hit)) {
                float weight = power_heuristic(pdf_light_w, pdf_bsdf_w);
                radiance += albedo * INV_PI * environment_radiance(w_i) * (cos_x * weight / pdf_light_w);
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
                float pdf_bsdf_w = cos_x * INV_PI;
                rays += 1u;
                if (!trace_ray(origin, w_i, sqrt(dist_sq) * (1.0 - 1e-4), true, hit)) {
                    float weight = power_heuristic(pdf_light_w, pdf_bsdf_w);
                    radiance += albedo * INV_PI * lights[light].emission.rgb * cos_x * weight / pdf_light_w;
                }
            }
        }
    }
    // BSDF strategy: a cosine-sampled direction that hits an emitter's front or escapes to the
    // environment. (Spec constants copied to locals: see kernel_is_biweight().)
    bool area_lights = HAS_AREA_LIGHTS;
    if (area_lights || has_environment()) {
        vec3 w_i = sample_cosine_hemisphere(n, u_bsdf);
        rays += 1u;
        bool hit_any = trace_ray(origin, w_i, RAY_T_MAX, false, hit);
        if (HAS_AREA_LIGHTS && hit_any) {
            uint hit_light = triangle_light(hit.triangle);
            vec3 ng = triangle_normal(hit.triangle);
            float cos_y = -dot(normalize(ng), w_i);
            if (hit_light != 0u && cos_y > 0.0) {
                uint l = hit_light - 1u;
                float pdf_bsdf_w = max(dot(n, w_i), 0.0) * INV_PI;
                float pdf_light_w = light_nee_selection_pdf(l) * hit.t * hit.t / (cos_y * lights[l].e1_area.w);
                float weight = power_heuristic(pdf_bsdf_w, pdf_light_w);
                // f cos / pdf_w = albedo for a cosine-sampled Lambert direction.
                radiance += albedo * lights[l].emission.rgb * weight;
            }
        }
        if (has_environment() && !hit_any) {
            uint l = floatBitsToUint(frame.environment.w);
            float pdf_bsdf_w = max(dot(n, w_i), 0.0) * INV_PI;
            float pdf_light_w = light_nee_selection_pdf(l) * environment_sample_pdf_w(w_i);
            radiance += albedo * environment_radiance(w_i) * power_heuristic(pdf_bsdf_w, pdf_light_w);
        }
    }
    return radiance;
}

void main() {
    uint pixel = gl_GlobalInvocationID.x;
    if (pixel >= frame.image.z) return;
    uint width = frame.image.x;
    uvec4 rng = rng_seed(frame.seed.x, push.iteration, pixel, STREAM_CAMERA);

    // Camera ray through a jittered point of the pixel (box filter). Across iterations the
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
    // The lens point: its own rotation from the same per-pixel stream (lib/camera.glsl).
    vec2 lens_u = HAS_LENS ? lens_sample(push.iteration, rng_next2(pixel_rng)) : vec2(0.5);
    vec3 origin;
    vec3 dir;
    camera_ray(ndc, lens_u, origin, dir);

    vec3 beta = vec3(1.0);
    vec3 radiance = vec3(0.0);
    float path_length = 0.0;
    uint rays = 0u;
    VisiblePoint vp;
    vp.position_valid = vec4(0.0);
    vp.normal_material = vec4(0.0);
    vp.beta = vec4(0.0);

    uint depth = 0u;
    for (; depth < frame.sizes.w; ++depth) {
        Hit hit;
        rays += 1u;
        if (!trace_ray(origin, dir, RAY_T_MAX, false, hit)) {
            // Escaped: the environment seen directly or through specular vertices.
            if (has_environment()) radiance += beta * environment_radiance(dir);
            break;
        }
        vec3 x = hit_position(hit);
        path_length += hit.t;
        uint material = triangle_material(hit.triangle);
        vec3 ng = normalize(triangle_normal(hit.triangle));
        vec3 w_o = -dir;

        // Emission seen directly or through specular vertices (one-sided, CCW normal).
        if (HAS_AREA_LIGHTS && dot(ng, w_o) > 0.0) radiance += beta * material_emission(material);

        uint kind = material_kind(material);
        if (!(HAS_SPECULAR && kind != MATERIAL_LAMBERT)) {
            vec3 n = dot(ng, w_o) >= 0.0 ? ng : -ng;
            vp.position_valid = vec4(x, 1.0);
            vp.normal_material = vec4(n, uintBitsToFloat(material));
            vp.beta = vec4(beta, 0.0);
            if (DIRECT_PHOTONS) {
                // photons carry direct light too
            } else {
                radiance += beta * estimate_direct(x, hit.scale, n, material_base_color(material), rng, rays);
            }
            break;
        }
        dir = scatter_specular(material, ng, dir, rng_next(rng), true, beta);
        origin = offset_ray_origin(x, hit.scale, ng, dir);
        if (max_component(beta) <= 0.0) break;
    }
    visible_points[pixel] = vp;
    // Every exit above breaks out before the increment: only the depth limit ends here.
    if (depth == frame.sizes.w) atomicAdd(counters.camera_paths_cut, 1u);
    atomicAdd(counters.camera_paths_done, 1u);

    if (vp.position_valid.w > 0.0) {
        // Initial radius from the pixel footprint at the visible point (DESIGN.md §2), unless fixed.
        // Through a lens the path starts on the lens disc: its length differs from the pinhole's
        // by at most the aperture radius, so the footprint stays that of one pixel's cone.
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
