#version 460
// camera_pass: one camera path per hit point (SPPM, Hachisuka & Jensen 2009 §4: one per pixel,
// a new jittered sample each iteration; PPM, Hachisuka et al. 2008 §3: run once, K fixed hit
// points per pixel at the first K samples of the same sequence) through specular and
// near-specular vertices to the first vertex rough enough for density estimation, the visible
// point (Lambert or glTF BRDF with GGX alpha >= CAMERA_SPECULAR_ALPHA): it keeps w_o and the
// textured material for f_r at deposit time, and its shading normal (lib/shading_normals.glsl:
// BSDFs about it, sides, leaks and ray offsets by the geometric normal). Inside an absorbing
// dielectric the throughput falls by Beer-Lambert (lib/volume.glsl).
// Reads: frame, triangles, bvh_texels, materials, lights, pixel_stats (R^2), triangle_uvs and
//        atlas_texels (textures), triangle_normals (shading normals), triangle_tangents (normal
//        maps).
// Writes: visible_points, direct_accum (emission seen + NEE; PPM: visible_points.emitted only,
//         direct_pass adds L_direct every iteration), pixel_stats (initial R^2),
//         error_stats.*_branch_* (the Fresnel choices, with error estimation; not PPM),
//         counters.grid_level_mask (or max_radius_bits), camera_rays, camera_paths_cut and camera_paths_done.
// Dispatch: camera_paths_per_invocation hit points an invocation (src/render/camera_pass.rs;
//           several on a CPU device, one on a GPU), each invocation tracing every stride-th.
#extension GL_GOOGLE_include_directive : require
#include "lib/bindings.glsl"
#include "lib/rng.glsl"
#include "lib/sampling.glsl"
#include "lib/trace.glsl"
#include "lib/ggx.glsl"
#include "lib/textures.glsl"
#include "lib/shading_normals.glsl"
#include "lib/materials.glsl"
#include "lib/volume.glsl"
#include "lib/light_sampling.glsl"
#include "lib/lights.glsl"
#include "lib/camera.glsl"
#include "lib/direct_light.glsl"
#include "lib/grid.glsl"

// The emission a ray from `origin` along `dir` sees at its first hit: a front-facing emitter's, or
// the environment's where it escapes; absorbed on the way by the volume of `sigma_a` (lib/volume.glsl).
vec3 emission_seen(vec3 origin, vec3 dir, vec3 sigma_a, inout uint rays) {
    Hit hit;
    rays += 1u;
    if (!trace_ray(origin, dir, RAY_T_MAX, false, hit)) return has_environment() ? environment_radiance(dir) : vec3(0.0);
    vec3 emission = vec3(0.0);
    if (HAS_AREA_LIGHTS) {
        if (dot(triangle_normal(hit.triangle), dir) < 0.0) emission = surface_at(triangle_material(hit.triangle), hit.triangle, hit.barycentrics).emission;
    }
    if (HAS_VOLUME) emission *= volume_transmittance(sigma_a, hit.t);
    return emission;
}

// The camera path of hit point `point`; adds its rays to `rays`.
void camera_path(uint point, inout uint rays) {
    uint hit_points_per_pixel = frame.hit_points_per_pixel;
    uint pixel = point / hit_points_per_pixel;
    // SPPM: sample `iteration` of the pixel; PPM: its K fixed hit points are samples 0 .. K-1.
    uint sample_index = FIXED_HIT_POINTS ? point % hit_points_per_pixel : push.iteration;
    uint width = frame.width;
    uvec4 rng = rng_seed(frame.seed, sample_index, pixel, STREAM_CAMERA);

    // Camera ray through a jittered point of the pixel (box filter). Across iterations the
    // points follow the R2 sequence (Roberts 2018) with a per-pixel random rotation
    // (Cranley-Patterson), so each pixel's area is stratified: edges converge far faster
    // than with independent jitter, and the estimate stays unbiased. (The error estimate's
    // variance assumes independent passes, so it overstates the noise where the stratified
    // jitter matters most: pixels straddling a bright edge.)
    uvec4 pixel_rng = rng_seed(frame.seed, 0u, pixel, STREAM_JITTER);
    vec2 rotation = rng_next2(pixel_rng);
    // Step (1/phi_2, 1/phi_2^2) in 0.32 fixed point: exact modulo 1 for any iteration count.
    uvec2 r2 = sample_index * uvec2(3242174890u, 2447445414u);
    vec2 jitter = fract(rotation + vec2(r2 >> 8u) * (1.0 / 16777216.0));
    vec2 film = (vec2(pixel % width, pixel / width) + jitter) / vec2(uvec2(frame.width, frame.height));
    vec2 ndc = vec2(2.0 * film.x - 1.0, 1.0 - 2.0 * film.y);
    // The lens point: its own rotation from the same per-pixel stream (lib/camera.glsl).
    vec2 lens_u = HAS_LENS ? lens_sample(sample_index, rng_next2(pixel_rng)) : vec2(0.5);
    vec3 origin;
    vec3 dir;
    camera_ray(ndc, lens_u, origin, dir);

    vec3 beta = vec3(1.0);
    vec3 radiance = vec3(0.0);
    float path_length = 0.0;
    VisiblePoint vp;
    vp.position = vec3(0.0);
    vp.valid = 0.0;
    vp.normal = vec3(0.0);
    vp.material = 0u;
    vp.beta = vec3(0.0);
    vp.hit_scale = 0.0;
    vp.emitted = vec3(0.0);
    vp.shading_normal = 0u;
    vp.w_o = vec3(0.0);
    vp.alpha = 0.0;
    vp.base_color = vec3(0.0);
    vp.metallic = 0.0;

    // Set after NEE at a near-specular glTF-BRDF vertex, whose estimate already covers the
    // emission the next hit could see (both MIS strategies): that emission is not added again.
    bool direct_done = false;
    // The share of the next vertex's emission the path itself carries: after a smooth dielectric
    // vertex, the probability of the branch it took (the other branch's is added at the vertex).
    float emission_share = 1.0;
    // Fresnel-choice evidence of this pass (ErrorStats.*_branch_*): per level (the first branching
    // vertex, the later ones) the probability that one of its vertices takes its less likely
    // branch, 1 - prod(1 - m), and whether one did.
    vec2 no_minority = vec2(1.0);
    vec2 drew_minority = vec2(0.0);
    uint branching_vertices = 0u;
    // KHR_materials_volume: the absorption coefficient of the medium the path is in.
    vec3 sigma_a = vec3(0.0);
    uint depth = 0u;
    for (; depth < frame.max_path_depth; ++depth) {
        Hit hit;
        rays += 1u;
        if (!trace_ray(origin, dir, RAY_T_MAX, false, hit)) {
            // Escaped: the environment seen directly or through specular vertices (after NEE at
            // a near-specular vertex, that NEE's MIS already counted it).
            if (has_environment() && !direct_done) radiance += beta * (emission_share * environment_radiance(dir));
            break;
        }
        vec3 x = hit_position(hit);
        path_length += hit.t;
        if (HAS_VOLUME) beta *= volume_transmittance(sigma_a, hit.t);
        uint material = triangle_material(hit.triangle);
        vec3 ng = normalize(triangle_normal(hit.triangle));
        vec3 w_o = -dir;
        Surface s = surface_at(material, hit.triangle, hit.barycentrics);

        // Emission seen directly or through specular vertices (one-sided, CCW normal).
        if (HAS_AREA_LIGHTS && dot(ng, w_o) > 0.0 && !direct_done) radiance += beta * (emission_share * s.emission);
        direct_done = false;
        emission_share = 1.0;

        uint kind = s.kind;
        bool specular = HAS_SPECULAR && (kind == MATERIAL_MIRROR || kind == MATERIAL_DIELECTRIC);
        // Rough glass and near-specular glTF-BRDF vertices are sampled, not stored
        // (CAMERA_SPECULAR_ALPHA in materials.glsl).
        bool glossy_pass = HAS_GLOSSY && (kind == MATERIAL_ROUGH_DIELECTRIC
            || (kind == MATERIAL_METALLIC_ROUGHNESS && s.alpha < CAMERA_SPECULAR_ALPHA));
        vec3 n = dot(ng, w_o) >= 0.0 ? ng : -ng;
        // The shading normal on ng's side and on w_o's (ng and n without shading normals).
        vec3 ns_ng = hit_shading_normal(hit.triangle, hit.barycentrics, ng);
        vec3 ns = shading_normal_on_side(ns_ng, ng, n);
        if (!specular && !glossy_pass) {
            vp.position = x;
            vp.valid = 1.0;
            vp.normal = n;
            vp.material = material;
            vp.beta = beta;
            vp.hit_scale = hit.scale;
            vp.w_o = w_o;
            vp.alpha = s.alpha;
            vp.base_color = s.base_color;
            vp.metallic = s.metallic;
            if (HAS_SHADING_NORMALS) vp.shading_normal = pack_visible_point_normal(ns);
            if (DIRECT_PHOTONS) {
                // photons carry direct light too
            } else if (FIXED_HIT_POINTS) {
                // PPM: direct_pass estimates it at the fixed hit point every iteration
            } else {
                radiance += beta * estimate_direct(x, hit.scale, n, ns, w_o, s, rng, rays);
            }
            break;
        }
        vec2 branch = vec2(0.0);
        vec3 dir_in = dir;
        if (specular && kind == MATERIAL_DIELECTRIC) {
            // Splitting (Arvo & Kirk 1990, §4) of the next vertex's emission over both Fresnel
            // branches: the branch not taken is traced to its first hit only and adds its
            // emission times its probability; the path goes on along the branch drawn (with
            // probability p) and counts the emission it meets next times p. The expectation is
            // unchanged, and a light seen in glass (a highlight, its 4% reflection, a lamp
            // behind a pane) is no longer a rare event among the passes.
            vec3 beta_in = beta;
            float u = rng_next(rng);
            DielectricBranches b = dielectric_branches(material, s.base_color, ng, ns_ng, dir, true);
            dir = choose_dielectric_branch(b, u, beta, branch);
            if (dielectric_refracts(b)) {
                bool reflected = u < b.reflectance;
                float p_other = reflected ? 1.0 - b.reflectance : b.reflectance;
                vec3 other = reflected ? b.refracted : b.reflected;
                vec3 other_weight = reflected ? b.refracted_weight : b.reflected_weight;
                vec3 sigma_other = HAS_VOLUME ? medium_after_scattering(material, ng, dir_in, other, sigma_a) : vec3(0.0);
                vec3 seen = emission_seen(offset_ray_origin(x, hit.scale, ng, other), other, sigma_other, rays);
                radiance += beta_in * other_weight * (p_other * seen);
                emission_share = 1.0 - p_other;
            }
        } else if (specular) {
            dir = scatter_specular(material, s.base_color, ng, ns_ng, dir, rng_next(rng), true, beta, branch);
        } else {
            if (kind == MATERIAL_METALLIC_ROUGHNESS) {
                if (DIRECT_PHOTONS) {
                    // photons carry direct light (camera paths see emitters only by hitting them)
                } else {
                    radiance += beta * estimate_direct(x, hit.scale, n, ns, w_o, s, rng, rays);
                    direct_done = true;
                }
            }
            vec3 u = vec3(rng_next2(rng), rng_next(rng));
            vec3 scattered;
            bool goes_on = scatter_glossy(s, ng, ns_ng, dir, u, true, beta, scattered, branch);
            dir = scattered;
            if (!goes_on) break;
        }
        if (HAS_VOLUME) sigma_a = medium_after_scattering(material, ng, dir_in, dir, sigma_a);
        if (branch.x > 0.0) {
            uint level = min(branching_vertices, 1u);
            no_minority[level] *= 1.0 - branch.x;
            drew_minority[level] = max(drew_minority[level], branch.y);
            branching_vertices += 1u;
        }
        origin = offset_ray_origin(x, hit.scale, ng, dir);
        if (max_component(beta) <= 0.0) break;
    }
    if (FIXED_HIT_POINTS) vp.emitted = all_finite(radiance) ? radiance : vec3(0.0);
    if (ERROR_ESTIMATE) {
        if (FIXED_HIT_POINTS) {
            // PPM: the hit points are traced once; their branches are not re-drawn per pass
        } else if (branching_vertices > 0u) {
            error_stats[point].first_branch_exposure += 1.0 - no_minority.x;
            error_stats[point].first_branch_draws += drew_minority.x;
            error_stats[point].later_branch_exposure += 1.0 - no_minority.y;
            error_stats[point].later_branch_draws += drew_minority.y;
        }
    }
    visible_points[point] = vp;
    // Every exit above breaks out before the increment: only the depth limit ends here.
    if (depth == frame.max_path_depth) atomicAdd(counters.camera_paths_cut, 1u);

    if (vp.valid > 0.0) {
        // Initial radius from the pixel footprint at the visible point (DESIGN.md §2), unless fixed.
        // Through a lens the path starts on the lens disc: its length differs from the pinhole's
        // by at most the aperture radius, so the footprint stays that of one pixel's cone.
        float radius_sq = pixel_stats[point].radius_sq;
        if (radius_sq == 0.0) {
            float r0 = frame.initial_radius > 0.0 ? frame.initial_radius : frame.initial_radius_pixels * frame.pixel_angle * path_length;
            radius_sq = max(r0 * r0, 1e-30);
            pixel_stats[point].radius_sq = radius_sq;
        }
        grid_note_radius(sqrt(radius_sq));
    }

    if (FIXED_HIT_POINTS) {
        // PPM: direct_pass adds emission + NEE every iteration
    } else {
        accumulate_direct(point, radiance);
    }
}

void main() {
    // Path regeneration, as in photon_pass.comp: an invocation that finishes a hit point's path
    // starts the next of its fixed sequence (id, id + stride, ...). Each path's random numbers
    // depend only on its hit point, so the image is the same for any count.
    // The counters once an invocation: atomics run lane by lane on lavapipe. A loop cut short
    // does not get to them, so the host sees the paths missing (camera_paths_cut_short).
    uint stride = push.invocation_count;
    uint first = push.first_invocation + gl_GlobalInvocationID.x;
    uint rays = 0u;
    uint paths_done = 0u;
    for (uint point = first; point < frame.hit_point_count; point += stride) {
        camera_path(point, rays);
        paths_done += 1u;
    }
    if (paths_done == 0u) return;
    atomicAdd(counters.camera_rays, rays);
    atomicAdd(counters.camera_paths_done, paths_done);
}
