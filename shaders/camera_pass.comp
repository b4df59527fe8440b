#version 460
// camera_pass: one camera path per hit point (SPPM, Hachisuka & Jensen 2009 §4: one per pixel,
// a new jittered sample each iteration; PPM, Hachisuka et al. 2008 §3: run once, K fixed hit
// points per pixel at the first K samples of the same sequence) through specular vertices to
// the first diffuse vertex, the visible point.
// Reads: frame, triangles, bvh_texels, materials, lights, pixel_stats (R^2).
// Writes: visible_points, direct_accum (emission seen + NEE; PPM: visible_points.emitted only,
//         direct_pass adds L_direct every iteration), pixel_stats (initial R^2),
//         counters.max_radius_bits, camera_rays, camera_paths_cut and camera_paths_done.
// Dispatch: one invocation per hit point, ceil(hit_points / workgroup) x 1 x 1.
#extension GL_GOOGLE_include_directive : require
#include "lib/bindings.glsl"
#include "lib/rng.glsl"
#include "lib/sampling.glsl"
#include "lib/trace.glsl"
#include "lib/materials.glsl"
#include "lib/light_sampling.glsl"
#include "lib/lights.glsl"
#include "lib/camera.glsl"
#include "lib/direct_light.glsl"

void main() {
    uint point = gl_GlobalInvocationID.x;
    if (point >= frame.hit_points.x) return;
    uint hit_points_per_pixel = frame.hit_points.y;
    uint pixel = point / hit_points_per_pixel;
    // SPPM: sample `iteration` of the pixel; PPM: its K fixed hit points are samples 0 .. K-1.
    uint sample_index = FIXED_HIT_POINTS ? point % hit_points_per_pixel : push.iteration;
    uint width = frame.image.x;
    uvec4 rng = rng_seed(frame.seed.x, sample_index, pixel, STREAM_CAMERA);

    // Camera ray through a jittered point of the pixel (box filter). Across iterations the
    // points follow the R2 sequence (Roberts 2018) with a per-pixel random rotation
    // (Cranley-Patterson), so each pixel's area is stratified: edges converge far faster
    // than with independent jitter, and the estimate stays unbiased. (The error estimate's
    // variance assumes independent passes, so it overstates the noise where the stratified
    // jitter matters most: pixels straddling a bright edge.)
    uvec4 pixel_rng = rng_seed(frame.seed.x, 0u, pixel, STREAM_JITTER);
    vec2 rotation = rng_next2(pixel_rng);
    // Step (1/phi_2, 1/phi_2^2) in 0.32 fixed point: exact modulo 1 for any iteration count.
    uvec2 r2 = sample_index * uvec2(3242174890u, 2447445414u);
    vec2 jitter = fract(rotation + vec2(r2 >> 8u) * (1.0 / 16777216.0));
    vec2 film = (vec2(pixel % width, pixel / width) + jitter) / vec2(frame.image.xy);
    vec2 ndc = vec2(2.0 * film.x - 1.0, 1.0 - 2.0 * film.y);
    // The lens point: its own rotation from the same per-pixel stream (lib/camera.glsl).
    vec2 lens_u = HAS_LENS ? lens_sample(sample_index, rng_next2(pixel_rng)) : vec2(0.5);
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
    vp.emitted = vec4(0.0);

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
            vp.beta = vec4(beta, hit.scale);
            if (DIRECT_PHOTONS) {
                // photons carry direct light too
            } else if (FIXED_HIT_POINTS) {
                // PPM: direct_pass estimates it at the fixed hit point every iteration
            } else {
                radiance += beta * estimate_direct(x, hit.scale, n, material_base_color(material), rng, rays);
            }
            break;
        }
        dir = scatter_specular(material, ng, dir, rng_next(rng), true, beta);
        origin = offset_ray_origin(x, hit.scale, ng, dir);
        if (max_component(beta) <= 0.0) break;
    }
    if (FIXED_HIT_POINTS) vp.emitted = vec4(all_finite(radiance) ? radiance : vec3(0.0), 0.0);
    visible_points[point] = vp;
    // Every exit above breaks out before the increment: only the depth limit ends here.
    if (depth == frame.sizes.w) atomicAdd(counters.camera_paths_cut, 1u);
    atomicAdd(counters.camera_paths_done, 1u);

    if (vp.position_valid.w > 0.0) {
        // Initial radius from the pixel footprint at the visible point (DESIGN.md §2), unless fixed.
        // Through a lens the path starts on the lens disc: its length differs from the pinhole's
        // by at most the aperture radius, so the footprint stays that of one pixel's cone.
        float radius_sq = pixel_stats[point].tau_radius_sq.a;
        if (radius_sq == 0.0) {
            float r0 = frame.radius.x > 0.0 ? frame.radius.x : frame.radius.y * frame.radius.w * path_length;
            radius_sq = max(r0 * r0, 1e-30);
            pixel_stats[point].tau_radius_sq.a = radius_sq;
        }
        atomicMax(counters.max_radius_bits, floatBitsToUint(sqrt(radius_sq)));
    }

    if (FIXED_HIT_POINTS) {
        // PPM: direct_pass adds emission + NEE every iteration
    } else {
        accumulate_direct(point, radiance);
    }
    atomicAdd(counters.camera_rays, rays);
}
