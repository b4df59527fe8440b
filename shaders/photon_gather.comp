#version 460
// photon_gather: the density estimate of one photon pass at every hit point, without atomics
// (the gather of DESIGN.md §3 step 4): Phi = sum over the pass's photons within R of the hit
// point of pi K(d / R) * beta_vp * f_r(x, w_o, w_p) * Phi_p, and M their count (SPPM, Hachisuka &
// Jensen 2009 §4; Hachisuka et al. 2008 eq. 5-6), K the density kernel (pi K = 1 for the box).
// With error estimation, the same contributions weighted by pi R^4 times the biweight's
// Laplacian, 24 (2 t^2 - 1), give the Laplacian sums (Hachisuka, Jarosz & Jensen 2010, §4: the
// bias is estimated from the Laplacian of L). Sums are 64-bit fixed point, so they do not
// depend on the order the photons were stored or sorted in. Each hit point then takes its
// progressive update (lib/progressive_update.glsl) in the same invocation; with several devices
// (push.phase: GATHER_*) each writes the sums of its photons to pass_sums, the host adds them
// across the devices, and a second dispatch takes the update from the added sums. With shading
// normals f_r is the BSDF about the visible point's shading normal and each photon also takes
// |w_p.n_s| / |w_p.n_g|: the photons' density per unit of true surface measures the irradiance
// through it (|w_p.n_g|), the shading-normal BSDF integrates against |w_p.n_s| (as NEE does;
// lib/shading_normals.glsl, Veach 1997 §5.3).
// Reads: frame, visible_points, pixel_stats, direct_accum.last, grid_count, grid_end,
//        grid_entry_texels (the grid entries, each a copy of its photon), counters.grid_level_mask
//        (or max_radius_bits), error_stats.
// Writes: pixel_stats, error_stats (with error estimation), counters.grid_entries_scanned and
//         gather_points_done; pass_sums (several devices: read by the update phase).
// Dispatch: one invocation per hit point.
#extension GL_GOOGLE_include_directive : require
#include "lib/bindings.glsl"
#include "lib/rng.glsl"
#include "lib/sampling.glsl"
#include "lib/trace.glsl"
#include "lib/ggx.glsl"
#include "lib/textures.glsl"
#include "lib/shading_normals.glsl"
#include "lib/materials.glsl"
#include "lib/fixed_point.glsl"
#include "lib/grid.glsl"
#include "lib/progressive_update.glsl"

// sum += value as 64-bit two's complement (the non-atomic twin of ATOMIC_ADD_FIXED64).
// (A comparison, not uaddCarry: naga's SPIR-V reader does not take OpIAddCarry.)
void add_fixed64(inout uvec2 sum, uvec2 value) {
    uint lo = sum.x + value.x;
    sum.y += value.y + (lo < value.x ? 1u : 0u);
    sum.x = lo;
}

// The progressive update of hit point `point` (statistics `stats` before the pass) from its
// pass's fixed-point sums.
void update_from_sums(uint point, PixelStats stats, uint m, uvec2 phi_r, uvec2 phi_g, uvec2 phi_b,
                      uvec2 lap_r, uvec2 lap_g, uvec2 lap_b) {
    float fixed_to_flux = frame.fixed_to_flux;
    vec3 phi = vec3(from_fixed64(phi_r.x, phi_r.y, fixed_to_flux),
                    from_fixed64(phi_g.x, phi_g.y, fixed_to_flux),
                    from_fixed64(phi_b.x, phi_b.y, fixed_to_flux));
    vec3 lap = vec3(0.0);
    if (ERROR_ESTIMATE) {
        lap = vec3(from_fixed64_signed(lap_r.x, lap_r.y, fixed_to_flux),
                   from_fixed64_signed(lap_g.x, lap_g.y, fixed_to_flux),
                   from_fixed64_signed(lap_b.x, lap_b.y, fixed_to_flux));
    }
    progressive_update(point, stats, m, phi, lap);
}

void main() {
    uint point = push.first_invocation + gl_GlobalInvocationID.x;
    if (point >= frame.hit_point_count) return;
    if (push.phase == GATHER_UPDATE_FROM_SUMS) {
        // Several devices: the update from the sums the host added across them.
        PassSums sums = pass_sums[point];
        update_from_sums(point, pixel_stats[point], sums.photons, sums.phi_r, sums.phi_g, sums.phi_b,
                         sums.laplacian_r, sums.laplacian_g, sums.laplacian_b);
        return;
    }
    uint m = 0u;
    uvec2 phi_r = uvec2(0u), phi_g = uvec2(0u), phi_b = uvec2(0u);
    uvec2 lap_r = uvec2(0u), lap_g = uvec2(0u), lap_b = uvec2(0u);
    uint scanned = 0u;
    VisiblePoint vp = visible_points[point];
    PixelStats stats = pixel_stats[point];
    if (vp.valid > 0.0) {
        vec3 center = vp.position;
        float radius_sq = stats.radius_sq;
        float radius = sqrt(radius_sq);
        uint level = grid_level(radius);
        float cell_size = grid_cell_size(level);
        ivec3 lo, hi;
        grid_cell_range(center, radius, cell_size, lo, hi);
        Surface s = visible_point_surface(vp);
        vec3 n = vp.normal;
        vec3 ns = n;
        if (HAS_SHADING_NORMALS) ns = unpack_visible_point_normal(vp.shading_normal);
        uint capacity = frame.grid_entry_capacity;
        uint hash_cells = frame.hash_cells;  // read once: a storage-buffer load inside the loop loops over the lanes
        // One loop over the rows of cells along x (y fastest) rather than nested ones: lavapipe
        // runs every loop level as its own masked SIMD loop, at least one pass per iteration of
        // the level above. A row's cells lie in consecutive buckets (grid_hash), so its photons
        // are one range of entries; a row whose buckets wrap past the table's end takes a second
        // iteration for the rest.
        uint last_bucket = hash_cells - 1u;
        ivec2 row = lo.yz;
        int row_x = lo.x;  // the row's first cell not yet scanned
        float culled_sq = radius_sq * 1.001;  // the cull's margin (below)
        for (bool more = true; more; ) {
            ivec2 this_row = row;
            // A cell whose box lies farther than R from the hit point holds no photon within R
            // (the corners and edges of a 3 x 3 x 3 block, mostly): whole rows, and the cells at
            // a row's ends. Cell bounds are exact (powers of two), and the margin keeps the test
            // conservative under rounding, so no photon the distance test below would take is
            // skipped.
            vec2 row_lo = vec2(this_row) * cell_size;
            vec2 row_gap = center.yz - clamp(center.yz, row_lo, row_lo + vec2(cell_size));
            float row_gap_sq = dot(row_gap, row_gap);
            int x_first = row_x;
            float gap_first = center.x - clamp(center.x, float(x_first) * cell_size, float(x_first + 1) * cell_size);
            if (x_first < hi.x && row_gap_sq + gap_first * gap_first > culled_sq) x_first += 1;
            int x_last = hi.x;
            float gap_last = center.x - clamp(center.x, float(x_last) * cell_size, float(x_last + 1) * cell_size);
            if (x_last > x_first && row_gap_sq + gap_last * gap_last > culled_sq) x_last -= 1;
            uint row_hash = grid_row_hash(this_row, level);
            uint first_bucket = (row_hash + uint(x_first)) & last_bucket;
            // Up to the table's last bucket; the rest of the row, if any, in the next iteration
            // (a row has at most 3 cells, so the room is taken at most 2: no int overflow).
            int x_row_last = x_last;
            x_last = min(x_last, x_first + int(min(last_bucket - first_bucket, 2u)));
            if (x_last == x_row_last) {
                row_x = lo.x;
                row.x += 1;
                if (row.x > hi.y) {
                    row.x = lo.y;
                    row.y += 1;
                    more = row.y <= hi.z;
                }
            } else {
                row_x = x_last + 1;
            }
            if (row_gap_sq > culled_sq) continue;
            uint last = first_bucket + uint(x_last - x_first);
            uint end = imageLoad(grid_end_texels, int(last)).x;
            uint begin = imageLoad(grid_end_texels, int(first_bucket)).x - imageLoad(grid_count_texels, int(first_bucket)).x;
            end = min(end, capacity);  // an overflowed pass is run again (photon_scatter.comp)
            begin = min(begin, end);
            scanned += end - begin;
            for (uint e = begin; e < end; ++e) {
                // The entry's first texel: the photon's position and its index with the level.
                // Most photons of the buckets lie outside the radius and need nothing more.
                int texel = int(e * GRID_ENTRY_TEXELS);
                uvec4 entry_texel = imageLoad(grid_entry_texels, texel);
                uint entry = entry_texel.w;
                if (grid_entry_level(entry) != level) continue;
                vec3 position = uintBitsToFloat(entry_texel.xyz);
                vec3 d = position - center;
                float dist_sq = dot(d, d);
                if (dist_sq > radius_sq) continue;
                // Cells may share a bucket: a photon counts only from its own row and cells, so
                // once (every photon within the radius lies in one of the cells).
                ivec3 photon_cell = grid_cell(position, cell_size);
                if (photon_cell.yz != this_row || photon_cell.x < x_first || photon_cell.x > x_last) continue;
                // The rest of the photon, next to its position in the bucket (GridEntry).
                vec4 direction_and_red = uintBitsToFloat(imageLoad(grid_entry_texels, texel + 1));
                vec2 green_blue = uintBitsToFloat(imageLoad(grid_entry_texels, texel + 2).xy);
                vec3 w_photon = direction_and_red.xyz;
                vec3 flux_fixed = vec3(direction_and_red.w, green_blue);
                vec3 f = reflection_f(s.kind, s, ns, vp.w_o, w_photon);
                // A photon from the other side of the true surface does not count.
                if (HAS_SHADING_NORMALS) f *= dot(n, w_photon) > 0.0 ? shading_over_geometric(w_photon, n, ns) : 0.0;
                vec3 phi = vp.beta * f * flux_fixed;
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
                    vec3 lap = vp.beta * f * flux_fixed * (24.0 * (2.0 * t_sq - 1.0));
                    add_fixed64(lap_r, to_fixed64_signed(lap.r));
                    add_fixed64(lap_g, to_fixed64_signed(lap.g));
                    add_fixed64(lap_b, to_fixed64_signed(lap.b));
                }
            }
        }
    }
    if (push.phase == GATHER_SUMS_ONLY) {
        // Several devices: the host adds every device's sums, then runs the update.
        pass_sums[point] = PassSums(m, 0u, phi_r, phi_g, phi_b, lap_r, lap_g, lap_b, uvec2(0u));
    } else {
        // The pass is complete for this hit point: the progressive update follows at once.
        update_from_sums(point, stats, m, phi_r, phi_g, phi_b, lap_r, lap_g, lap_b);
    }
    if (scanned != 0u) ATOMIC_ADD_FIXED64(counters.grid_entries_scanned_lo, counters.grid_entries_scanned_hi, uvec2(scanned, 0u));
    atomicAdd(counters.gather_points_done, 1u);
}
