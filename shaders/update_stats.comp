#version 460
// update_stats: the progressive per-pixel update after a photon pass (Hachisuka et al. 2008,
// eq. 6-7, in the integer form of DESIGN.md §2 with N = alpha * C):
//   R'^2 = R^2 * alpha (C + M) / (alpha C + M),  tau' = (tau + Phi) * R'^2 / R^2,  C' = C + M.
// The shrink (1 - alpha) M / (alpha C + M) = 1 - R'^2/R^2 is applied as v - v * shrink: it stays
// accurate for huge C where 1 - shrink would round to a multiple of 2^-24 (long runs; CPU
// mirror in src/render/update_math.rs). Pixels with M = 0 are left unchanged.
// With error estimation (Hachisuka, Jarosz & Jensen 2010) it also keeps, per pixel, the
// Laplacian flux (updated like tau) and Welford's running mean and M2 (Welford 1962) of the
// per-pass estimates L_i = L_direct,i + Phi_i / (N_p pi R_i^2), for every pass.
// Reads: frame, pass_accum, direct_accum.last. Writes: pixel_stats, error_stats; zeroes
// pass_accum for the next pass.
// Dispatch: one invocation per pixel.
#extension GL_GOOGLE_include_directive : require
#include "lib/bindings.glsl"
#include "lib/sampling.glsl"
#include "lib/fixed_point.glsl"

void main() {
    uint pixel = gl_GlobalInvocationID.x;
    if (pixel >= frame.image.z) return;
    PassAccum acc = pass_accum[pixel];
    uint m = acc.photon_count;
    float fixed_to_flux = frame.flux.y;
    vec3 phi = vec3(from_fixed64(acc.phi_r_lo, acc.phi_r_hi, fixed_to_flux),
                    from_fixed64(acc.phi_g_lo, acc.phi_g_hi, fixed_to_flux),
                    from_fixed64(acc.phi_b_lo, acc.phi_b_hi, fixed_to_flux));
    PixelStats stats = pixel_stats[pixel];

    if (ERROR_ESTIMATE) {
        ErrorStats err = error_stats[pixel];
        float radius_sq = stats.tau_radius_sq.a;
        vec3 pass_estimate = direct_accum[pixel].last.rgb;
        if (radius_sq > 0.0) pass_estimate += phi / (float(frame.sizes.z) * PI * radius_sq);
        float x = mean_component(pass_estimate);
        float n = err.welford.z + 1.0;
        float delta = x - err.welford.x;
        err.welford.x += delta / n;
        err.welford.y += delta * (x - err.welford.x);
        err.welford.z = n;
        if (m > 0u) {
            vec3 lap = vec3(from_fixed64_signed(acc.lap_r_lo, acc.lap_r_hi, fixed_to_flux),
                            from_fixed64_signed(acc.lap_g_lo, acc.lap_g_hi, fixed_to_flux),
                            from_fixed64_signed(acc.lap_b_lo, acc.lap_b_hi, fixed_to_flux));
            err.laplacian.rgb += lap;  // scaled with tau below
        }
        error_stats[pixel] = err;
    }
    if (m == 0u) return;

    float alpha = frame.radius.z;
    float c = float(stats.photon_count.y) * 4294967296.0 + float(stats.photon_count.x);
    float shrink = (1.0 - alpha) * float(m) / (alpha * c + float(m));
    vec3 tau = stats.tau_radius_sq.rgb + phi;
    stats.tau_radius_sq.rgb = tau - tau * shrink;
    stats.tau_radius_sq.a -= stats.tau_radius_sq.a * shrink;
    uint lo = stats.photon_count.x + m;
    stats.photon_count.y += lo < m ? 1u : 0u;
    stats.photon_count.x = lo;
    pixel_stats[pixel] = stats;
    if (ERROR_ESTIMATE) {
        vec3 lap = error_stats[pixel].laplacian.rgb;
        error_stats[pixel].laplacian.rgb = lap - lap * shrink;
    }

    pass_accum[pixel] = PassAccum(0u, 0u, 0u, 0u, 0u, 0u, 0u, 0u, 0u, 0u, 0u, 0u, 0u, 0u, 0u, 0u);
}
