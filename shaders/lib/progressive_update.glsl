// The progressive per-hit-point update after a photon pass (Hachisuka et al. 2008, eq. 6-7, in
// the integer form of DESIGN.md §2 with N = alpha * C), run by photon_gather.comp once a hit
// point's sums of the pass are complete:
//   R'^2 = R^2 * alpha (C + M) / (alpha C + M),  tau' = (tau + Phi) * R'^2 / R^2,  C' = C + M.
// The shrink (1 - alpha) M / (alpha C + M) = 1 - R'^2/R^2 is applied as v - v * shrink: it stays
// accurate for huge C where 1 - shrink would round to a multiple of 2^-24 (long runs; CPU
// mirror in src/render/update_math.rs). Hit points with M = 0 are left unchanged (in SPPM and
// PM the hit points are the pixels; in PPM the K fixed hit points of each pixel).
// With error estimation (Hachisuka, Jarosz & Jensen 2010) it also accumulates the pass's
// Laplacian-weighted sum Lap_i like tau, and adds the per-pass estimate
// L_i = L_direct,i + Phi_i / (N_p pi R_i^2) and the per-pass bias estimate
// B_i = (R_i^2 / 2) k2 Lap_i / (N_p pi R_i^4) to Welford's running mean and M2 of each.
// Reads frame, direct_accum.last; writes pixel_stats, error_stats.
// Requires bindings.glsl and sampling.glsl.
#ifndef PROGRESSIVE_UPDATE_GLSL
#define PROGRESSIVE_UPDATE_GLSL

// Hit point `point`, whose statistics before this pass are `stats` (pixel_stats[point], read
// once by the caller), took `m` photons of this pass with flux sum `phi` (and, with error
// estimation, Laplacian-weighted sum `lap`).
void progressive_update(uint point, PixelStats stats, uint m, vec3 phi, vec3 lap) {

    if (ERROR_ESTIMATE) {
        float radius_sq = stats.radius_sq;
        vec3 estimate = direct_accum[point].last.rgb;
        float bias = 0.0;
        if (radius_sq > 0.0) {
            float photons = float(frame.photons_per_pass);
            estimate += phi / (photons * PI * radius_sq);
            bias = 0.5 * frame.kernel_second_moment * mean_component(lap) / (photons * PI * radius_sq);
            error_stats[point].laplacian += lap;  // scaled with tau below
        }
        // Welford (1962): mean += delta / n, M2 += delta * (x - new mean), for L_i and B_i.
        float n = float(push.iteration + 1u);
        vec2 x = vec2(mean_component(estimate), bias);
        vec2 mean = vec2(error_stats[point].estimate_mean, error_stats[point].bias_mean);
        vec2 m2 = vec2(error_stats[point].estimate_m2, error_stats[point].bias_m2);
        vec2 delta = x - mean;
        mean += delta / n;
        m2 += delta * (x - mean);
        error_stats[point].estimate_mean = mean.x;
        error_stats[point].estimate_m2 = m2.x;
        error_stats[point].bias_mean = mean.y;
        error_stats[point].bias_m2 = m2.y;
    }
    if (m == 0u) return;

    float alpha = frame.alpha;
    float c = float(stats.photon_count_hi) * 4294967296.0 + float(stats.photon_count_lo);
    float shrink = (1.0 - alpha) * float(m) / (alpha * c + float(m));
    vec3 tau = stats.tau + phi;
    stats.tau = tau - tau * shrink;
    stats.radius_sq -= stats.radius_sq * shrink;
    uint lo = stats.photon_count_lo + m;
    stats.photon_count_hi += lo < m ? 1u : 0u;
    stats.photon_count_lo = lo;
    pixel_stats[point] = stats;
    if (ERROR_ESTIMATE) {
        vec3 lap_tau = error_stats[point].laplacian;
        error_stats[point].laplacian = lap_tau - lap_tau * shrink;
    }
}

#endif
