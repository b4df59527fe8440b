#version 460
// photon_gather: the density estimate of one photon pass at every hit point, without atomics
// (the gather of DESIGN.md §3 step 4): Phi = sum over the pass's photons within R of the hit
// point of pi K(d / R) * beta_vp * f_r(x, w_o, w_p) * Phi_p, and M their count (SPPM, Hachisuka &
// Jensen 2009 §4; Hachisuka et al. 2008 eq. 5-6), K the density kernel (pi K = 1 for the box).
// With error estimation, the same contributions weighted by pi R^4 times the biweight's
// Laplacian, 24 (2 t^2 - 1), give the Laplacian sums (Hachisuka, Jarosz & Jensen 2010, §4: the
// bias is estimated from the Laplacian of L). Sums are 64-bit fixed point, so they do not
// depend on the order the photons were stored or sorted in.
// Reads: frame, visible_points, pixel_stats (R^2), photons, grid_count, grid_end,
//        grid_entries, counters.grid_level_mask (or max_radius_bits).
// Writes: pass_accum (every field, every hit point), counters.grid_entries_scanned and
//         gather_points_done.
// Dispatch: one invocation per hit point.
#extension GL_GOOGLE_include_directive : require
#include "lib/bindings.glsl"
#include "lib/rng.glsl"
#include "lib/sampling.glsl"
#include "lib/trace.glsl"
#include "lib/ggx.glsl"
#include "lib/textures.glsl"
#include "lib/materials.glsl"
#include "lib/fixed_point.glsl"
#include "lib/grid.glsl"

// sum += value as 64-bit two's complement (the non-atomic twin of ATOMIC_ADD_FIXED64).
// (A comparison, not uaddCarry: naga's SPIR-V reader does not take OpIAddCarry.)
void add_fixed64(inout uvec2 sum, uvec2 value) {
    uint lo = sum.x + value.x;
    sum.y += value.y + (lo < value.x ? 1u : 0u);
    sum.x = lo;
}

void main() {
    uint point = gl_GlobalInvocationID.x;
    if (point >= frame.hit_points.x) return;
    uint m = 0u;
    uvec2 phi_r = uvec2(0u), phi_g = uvec2(0u), phi_b = uvec2(0u);
    uvec2 lap_r = uvec2(0u), lap_g = uvec2(0u), lap_b = uvec2(0u);
    uint scanned = 0u;
    VisiblePoint vp = visible_points[point];
    if (vp.position_valid.w > 0.0) {
        vec3 center = vp.position_valid.xyz;
        float radius_sq = pixel_stats[point].tau_radius_sq.a;
        float radius = sqrt(radius_sq);
        uint level = grid_level(radius);
        float cell_size = grid_cell_size(level);
        ivec3 lo, hi;
        grid_cell_range(center, radius, cell_size, lo, hi);
        Surface s = visible_point_surface(vp);
        uint capacity = frame.photon_grid.y;
        for (int z = lo.z; z <= hi.z; ++z)
        for (int y = lo.y; y <= hi.y; ++y)
        for (int x = lo.x; x <= hi.x; ++x) {
            ivec3 cell = ivec3(x, y, z);
            uint bucket = grid_hash(cell, level);
            uint end = grid_end[bucket];
            uint begin = end - grid_count[bucket];
            end = min(end, capacity);  // an overflowed pass is run again (photon_scatter.comp)
            scanned += end - min(begin, end);
            for (uint e = begin; e < end; ++e) {
                uint entry = grid_entries[e];
                if (grid_entry_level(entry) != level) continue;
                // The position first: most photons of the buckets lie outside the radius, and
                // every member read is a gather across the lanes.
                uint index = grid_entry_photon(entry);
                vec3 position = photon_position(index);
                vec3 d = position - center;
                float dist_sq = dot(d, d);
                if (dist_sq > radius_sq) continue;
                // Two of the cells may share a bucket: a photon counts only from its own cell,
                // so once (every photon within the radius lies in one of the cells).
                if (grid_cell(position, cell_size) != cell) continue;
                vec3 w_photon = vec3(photons[index].direction_x, photons[index].direction_y, photons[index].direction_z);
                vec3 flux_fixed = vec3(photons[index].flux_r, photons[index].flux_g, photons[index].flux_b);
                vec3 f = reflection_f(s.kind, s, vp.normal_material.xyz, vp.w_o_alpha.xyz, w_photon);
                vec3 phi = vp.beta.rgb * f * flux_fixed;
                if (max_component(phi) <= 0.0) continue;
                float t_sq = dist_sq / radius_sq;
                if (kernel_is_biweight()) {
                    float k = 1.0 - t_sq;
                    phi *= 3.0 * k * k;
                }
                m += 1u;
                add_fixed64(phi_r, to_fixed64(phi.r));
                add_fixed64(phi_g, to_fixed64(phi.g));
                add_fixed64(phi_b, to_fixed64(phi.b));
                if (ERROR_ESTIMATE) {
                    vec3 lap = vp.beta.rgb * f * flux_fixed * (24.0 * (2.0 * t_sq - 1.0));
                    add_fixed64(lap_r, to_fixed64_signed(lap.r));
                    add_fixed64(lap_g, to_fixed64_signed(lap.g));
                    add_fixed64(lap_b, to_fixed64_signed(lap.b));
                }
            }
        }
    }
    PassAccum acc;
    acc.photon_count = m;
    acc.phi_r_lo = phi_r.x;
    acc.phi_g_lo = phi_g.x;
    acc.phi_b_lo = phi_b.x;
    acc.pad = 0u;
    acc.phi_r_hi = phi_r.y;
    acc.phi_g_hi = phi_g.y;
    acc.phi_b_hi = phi_b.y;
    acc.lap_r_lo = lap_r.x;
    acc.lap_g_lo = lap_g.x;
    acc.lap_b_lo = lap_b.x;
    acc.pad1 = 0u;
    acc.lap_r_hi = lap_r.y;
    acc.lap_g_hi = lap_g.y;
    acc.lap_b_hi = lap_b.y;
    acc.pad2 = 0u;
    pass_accum[point] = acc;
    if (scanned != 0u) ATOMIC_ADD_FIXED64(counters.grid_entries_scanned_lo, counters.grid_entries_scanned_hi, uvec2(scanned, 0u));
    atomicAdd(counters.gather_points_done, 1u);
}
