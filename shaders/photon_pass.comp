#version 460
// photon_pass: emit one photon path per invocation from a light chosen by power, trace it with
// Russian roulette, and at every non-specular hit (Lambert or glTF BRDF) store the photon for
// the gather (SPPM, Hachisuka & Jensen 2009 §4: photon_gather.comp sums them into the per-pass
// M and Phi of Hachisuka et al. 2008 eq. 5-6). Depth-0 hits are skipped when NEE handles
// direct light, and nothing is stored when no camera path found a surface. With shading normals
// every scattering takes the adjoint correction of Veach 1997 §5.3 (lib/shading_normals.glsl);
// inside an absorbing dielectric the flux falls by Beer-Lambert (lib/volume.glsl).
// Reads: frame, triangles, bvh_texels, materials, lights, triangle_uvs and atlas_texels
//        (textures), triangle_normals (shading normals), triangle_tangents (normal maps),
//        counters.grid_level_mask (or max_radius_bits).
// Writes: photon_texels (the photons), counters.photons_stored, photon_rays, photon_paths_done,
//         and the paths and flux cut by the depth limit; the SECTION_CLOCKS build (sppm bench)
//         also counters.photon_section_cycles.
// Dispatch: photon_invocations (src/render/photon_pass.rs) invocations, each tracing every
//           stride-th photon path.
#extension GL_GOOGLE_include_directive : require
#ifdef SECTION_CLOCKS
#extension GL_ARB_shader_clock : require
#endif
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
#include "lib/photon_emission.glsl"
#include "lib/fixed_point.glsl"
#include "lib/grid.glsl"

#ifdef SECTION_CLOCKS
// Section timing (`sppm bench` on a device with VK_KHR_shader_clock): SECTION(s) reads the
// subgroup clock, adds the cycles since the last SECTION to the section then running and makes
// s the running one; the 64-bit sums of each invocation go to Counters.photon_section_cycles at
// its end. Only this build reads clocks; the image is the same.
// Named sums, not an array: a private array indexed by a per-lane value is a gather and a
// scatter per access on a SIMD device.
uvec2 emission_cycles = uvec2(0u), traversal_cycles = uvec2(0u), shading_cycles = uvec2(0u),
      deposit_cycles = uvec2(0u);
uvec2 section_start = uvec2(0u);
uint section_running = PHOTON_SECTIONS;  // none yet
uvec2 add64(uvec2 sum, uvec2 value) {
    uint lo = sum.x + value.x;
    return uvec2(lo, sum.y + value.y + (lo < value.x ? 1u : 0u));
}
void section_switch(uint next) {
    uvec2 now = clock2x32ARB();
    uint lo = now.x - section_start.x;
    uint hi = now.y - section_start.y - (now.x < section_start.x ? 1u : 0u);
    // A clock that went back (another core's counter, on a CPU device) gives no sample.
    uvec2 delta = (hi & 0x80000000u) == 0u ? uvec2(lo, hi) : uvec2(0u);
    uint running = section_running;
    emission_cycles = add64(emission_cycles, running == PHOTON_SECTION_EMISSION ? delta : uvec2(0u));
    traversal_cycles = add64(traversal_cycles, running == PHOTON_SECTION_TRAVERSAL ? delta : uvec2(0u));
    shading_cycles = add64(shading_cycles, running == PHOTON_SECTION_SHADING ? delta : uvec2(0u));
    deposit_cycles = add64(deposit_cycles, running == PHOTON_SECTION_DEPOSIT ? delta : uvec2(0u));
    section_start = now;
    section_running = next;
}
void sections_record() {
    section_switch(PHOTON_SECTIONS);
    ATOMIC_ADD_FIXED64(counters.photon_section_cycles[2u * PHOTON_SECTION_EMISSION],
                       counters.photon_section_cycles[2u * PHOTON_SECTION_EMISSION + 1u], emission_cycles);
    ATOMIC_ADD_FIXED64(counters.photon_section_cycles[2u * PHOTON_SECTION_TRAVERSAL],
                       counters.photon_section_cycles[2u * PHOTON_SECTION_TRAVERSAL + 1u], traversal_cycles);
    ATOMIC_ADD_FIXED64(counters.photon_section_cycles[2u * PHOTON_SECTION_SHADING],
                       counters.photon_section_cycles[2u * PHOTON_SECTION_SHADING + 1u], shading_cycles);
    ATOMIC_ADD_FIXED64(counters.photon_section_cycles[2u * PHOTON_SECTION_DEPOSIT],
                       counters.photon_section_cycles[2u * PHOTON_SECTION_DEPOSIT + 1u], deposit_cycles);
}
#define SECTION(section) section_switch(section)
#else
#define SECTION(section)
void sections_record() {}
#endif

// Stores the photon (x, w_p, Phi_p) for photon_gather.comp. Past the buffer's capacity the
// photon is only counted; the host sees photons_peak above the capacity, grows the buffers and
// runs the submission again (Renderer::run_batch), so no photon is ever lost.
void store_photon(vec3 x, vec3 w_photon, vec3 flux) {
    uint slot = atomicAdd(counters.photons_stored, 1u);
    if (slot >= frame.photon_capacity) return;
    vec3 flux_fixed = flux * frame.flux_to_fixed;  // Phi_p in fixed-point units
    int texel = int(slot * PHOTON_TEXELS);         // PhotonHit's three texels
    imageStore(photon_texels, texel, uvec4(floatBitsToUint(x), 0u));
    imageStore(photon_texels, texel + 1, floatBitsToUint(vec4(w_photon, flux_fixed.r)));
    imageStore(photon_texels, texel + 2, uvec4(floatBitsToUint(flux_fixed.gb), 0u, 0u));
}

// Starts photon path `photon`: its random numbers (the light by power, then the position and
// direction samples) and the photon they give (lib/photon_emission.glsl).
void emit_photon(uint photon, out uvec4 rng, out vec3 origin, out vec3 dir, out vec3 flux) {
    rng = rng_seed(frame.seed, push.iteration, photon, STREAM_PHOTON);
    uint light = select_light(rng_next_bits(rng));
    vec2 u_pos = rng_next2(rng);
    vec2 u_dir = rng_next2(rng);
    emit_photon_from_light(light, u_pos, u_dir, origin, dir, flux);
}

void main() {
    // Path regeneration: an invocation that finishes a path starts the next photon of its
    // fixed sequence (id, id + stride, ...) at once, so SIMD lanes stay busy despite Russian
    // roulette's uneven path lengths. The assignment is static, hence still deterministic, and
    // the image does not depend on it. The host gives each invocation
    // FrameConstants.photon_paths_per_invocation paths (src/render/photon_pass.rs: 32 on a CPU
    // device, 1 on a GPU; fewer after llvmpipe's loop limit cut a submission short).
    uint stride = push.invocation_count;
    uint next_photon = push.first_invocation + gl_GlobalInvocationID.x;
    bool any_visible_point = grid_any_level();

    uvec4 rng;
    vec3 origin;
    vec3 dir;
    vec3 flux;
    vec3 emitted_flux = vec3(0.0);
    uint depth = 0u;
    // KHR_materials_volume: the absorption coefficient of the medium the photon is in.
    vec3 sigma_a = vec3(0.0);
    bool alive = false;
    uint rays = 0u;
    uint paths_done = 0u;
    bool started = false;
    while (true) {
        if (!alive) {
            if (started) paths_done += 1u;  // the previous path ended (a loop cut short does not get here)
            started = false;
            if (next_photon >= frame.photons_per_pass) break;
            started = true;
            SECTION(PHOTON_SECTION_EMISSION);
            emit_photon(next_photon, rng, origin, dir, flux);
            emitted_flux = flux;
            next_photon += stride;
            depth = 0u;
            sigma_a = vec3(0.0);
            alive = true;
        }
        Hit hit;
        rays += 1u;
        SECTION(PHOTON_SECTION_TRAVERSAL);
        bool found = trace_ray(origin, dir, RAY_T_MAX, false, hit);
        SECTION(PHOTON_SECTION_SHADING);
        if (!found) {
            alive = false;
            continue;
        }
        vec3 x = hit_position(hit);
        uint material = triangle_material(hit.triangle);
        vec3 ng = normalize(triangle_normal(hit.triangle));
        if (HAS_VOLUME) flux *= volume_transmittance(sigma_a, hit.t);
        Surface s = surface_at(material, hit.triangle, hit.barycentrics);
        uint kind = s.kind;
        bool specular = HAS_SPECULAR && (kind == MATERIAL_MIRROR || kind == MATERIAL_DIELECTRIC);
        bool rough_glass = HAS_GLOSSY && kind == MATERIAL_ROUGH_DIELECTRIC;
        // The shading normal on ng's side (ng without shading normals).
        vec3 ns_ng = hit_shading_normal(hit.triangle, hit.barycentrics, ng);
        if (!specular && !rough_glass) {
            if (any_visible_point && (DIRECT_PHOTONS || depth > 0u)) {
                SECTION(PHOTON_SECTION_DEPOSIT);
                store_photon(x, -dir, flux);
                SECTION(PHOTON_SECTION_SHADING);
            }
            vec3 n = dot(ng, dir) < 0.0 ? ng : -ng;
            if (!(HAS_GLOSSY && kind == MATERIAL_METALLIC_ROUGHNESS)) {
                // Russian roulette with survival q = max albedo keeps every channel's flux <= its
                // emitted value (the fixed-point headroom relies on this).
                vec3 albedo = s.base_color;
                if (HAS_SHADING_NORMALS) {
                    // The adjoint of Lambert about ns (lambert_f: albedo / pi where the light's
                    // direction, here the photon's w_o = -dir, is above the shading hemisphere)
                    // times the correction, f |w_o.ns| |w_i.n| / |w_o.n|, is proportional to
                    // |w_i.n|: cosine sampling about the geometric normal samples it exactly, and
                    // the weight is albedo |w_o.ns| / |w_o.n| (capped), independent of w_i. It may
                    // exceed 1: the flux is capped at GLOSSY_FLUX_HEADROOM times its emitted value.
                    vec3 ns = shading_normal_on_side(ns_ng, ng, n);
                    albedo *= dot(-dir, ns) > 0.0 ? shading_over_geometric(-dir, n, ns) : 0.0;
                }
                float q = min(1.0, max_component(albedo));
                if (rng_next(rng) >= q) {
                    alive = false;
                    continue;
                }
                flux *= albedo / q;
                if (HAS_SHADING_NORMALS) flux = min(flux, emitted_flux * float(GLOSSY_FLUX_HEADROOM));
                dir = sample_cosine_hemisphere(n, rng_next2(rng));
            } else {
                // glTF BRDF: BSDF sampling, then Russian roulette on the sample's weight
                // w = f cos / pdf with survival q = min(1, max w): flux * w / q keeps every channel
                // at or below its value before the bounce whenever max w <= 1 (the metal and
                // diffuse lobes). The dielectric-base mix can give w > 1 (its mixture pdf does
                // not bound f cos everywhere, though its albedo stays below 1); the flux may
                // then grow, up to GLOSSY_FLUX_HEADROOM times its emitted value (the host
                // leaves that headroom), where it is capped.
                vec3 throughput = vec3(1.0);
                vec3 u = vec3(rng_next2(rng), rng_next(rng));
                vec3 scattered;
                vec2 branch;
                bool ok = scatter_glossy(s, ng, ns_ng, dir, u, false, throughput, scattered, branch);
                float q = ok ? min(1.0, max_component(throughput)) : 0.0;
                if (!(q > 0.0) || rng_next(rng) >= q) {
                    alive = false;
                    continue;
                }
                flux = min(flux * (throughput / q), emitted_flux * float(GLOSSY_FLUX_HEADROOM));
                dir = scattered;
            }
            origin = offset_ray_origin(x, hit.scale, n, n);
        } else if (specular) {
            vec3 throughput = vec3(1.0);
            vec2 branch;
            vec3 dir_in = dir;
            dir = scatter_specular(material, s.base_color, ng, ns_ng, dir, rng_next(rng), false, throughput, branch);
            flux *= throughput;
            // The adjoint correction may raise it (a specular chain has no roulette).
            if (HAS_SHADING_NORMALS) flux = min(flux, emitted_flux * float(GLOSSY_FLUX_HEADROOM));
            if (HAS_VOLUME) sigma_a = medium_after_scattering(material, ng, dir_in, dir, sigma_a);
            origin = offset_ray_origin(x, hit.scale, ng, dir);
        } else {
            // Rough glass: f |cos| / pdf = G2 / G1 <= 1 times the tint, so no roulette is needed
            // for the headroom (like smooth glass, the depth limit ends the path); with shading
            // normals the adjoint correction may raise the flux, up to the cap.
            vec3 throughput = vec3(1.0);
            vec3 u = vec3(rng_next2(rng), rng_next(rng));
            vec3 scattered;
            vec2 branch;
            if (!scatter_glossy(s, ng, ns_ng, dir, u, false, throughput, scattered, branch)) {
                alive = false;
                continue;
            }
            flux *= throughput;
            if (HAS_SHADING_NORMALS) flux = min(flux, emitted_flux * float(GLOSSY_FLUX_HEADROOM));
            if (HAS_VOLUME) sigma_a = medium_after_scattering(material, ng, dir, scattered, sigma_a);
            dir = scattered;
            origin = offset_ray_origin(x, hit.scale, ng, dir);
        }
        depth += 1u;
        alive = max_component(flux) > 0.0;
        if (alive && depth == frame.max_path_depth) {
            // The depth limit ends a path that still carries flux: count the energy lost.
            alive = false;
            atomicAdd(counters.photon_paths_cut, 1u);
            ATOMIC_ADD_FIXED64(counters.photon_flux_cut_lo, counters.photon_flux_cut_hi,
                               to_fixed64(mean_component(flux) * frame.flux_to_fixed));
        }
    }
    atomicAdd(counters.photon_rays, rays);
    atomicAdd(counters.photon_paths_done, paths_done);
    sections_record();
}
