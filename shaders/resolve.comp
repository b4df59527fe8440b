#version 460
// resolve: radiance estimate L = L_direct / iterations + tau / (N_e pi R^2)
// (Hachisuka & Jensen 2009 eq. 9 with N_e emitted photon paths).
// With error estimation (Hachisuka, Jarosz & Jensen 2010 §4), on the channel mean:
//   bias   B = (R^2 / 2) k2 Laplacian(L), Laplacian(L) = lap / (N_e pi R^4) from the Laplacian
//          flux accumulated like tau; only its part beyond its own noise bound (from the
//          per-pass bias estimates B_i) counts toward the error: noise is not bias;
//   noise  t_{1-beta/2, i-1} sqrt(V / i), V the sample variance of the per-pass estimates L_i;
//   bound  max(|B| - noise_B, 0) + noise.
// Reads: frame, pixel_stats, direct_accum, error_stats, push (N_e, iterations, t factor).
// Writes: output_pixels, error_pixels.
// Dispatch: one invocation per pixel.
#extension GL_GOOGLE_include_directive : require
#include "lib/bindings.glsl"
#include "lib/sampling.glsl"

void main() {
    uint pixel = gl_GlobalInvocationID.x;
    if (pixel >= frame.image.z) return;
    PixelStats stats = pixel_stats[pixel];
    float emitted = float(push.emitted_hi) * 4294967296.0 + float(push.emitted_lo);
    float radius_sq = stats.tau_radius_sq.a;
    vec3 photon_radiance = vec3(0.0);
    if (radius_sq > 0.0 && emitted > 0.0) {
        photon_radiance = stats.tau_radius_sq.rgb / (emitted * PI * radius_sq);
    }
    vec3 direct = direct_accum[pixel].sum.rgb / float(max(push.iterations_done, 1u));
    vec3 radiance = direct + photon_radiance;
    // The estimate is finite by construction; never let a NaN reach an output file.
    radiance = mix(radiance, vec3(0.0), isnan(radiance));
    output_pixels[pixel] = vec4(radiance, sqrt(max(radius_sq, 0.0)));

    if (ERROR_ESTIMATE) {
        ErrorStats err = error_stats[pixel];
        vec4 w = err.welford;
        float passes = float(push.iterations_done);
        float t_factor = uintBitsToFloat(push.t_factor_bits);
        vec2 variance = passes > 1.0 ? w.yw / (passes - 1.0) : vec2(0.0);
        vec2 bound = t_factor * sqrt(max(variance, vec2(0.0)) / max(passes, 1.0));
        float bias = 0.0;
        if (radius_sq > 0.0 && emitted > 0.0) {
            float laplacian = mean_component(err.laplacian.rgb) / (emitted * PI * radius_sq * radius_sq);
            bias = 0.5 * radius_sq * frame.flux.w * laplacian;
        }
        float noise = bound.x;
        vec4 e = vec4(bias, noise, max(abs(bias) - bound.y, 0.0) + noise, bound.y);
        error_pixels[pixel] = mix(e, vec4(0.0), isnan(e));
    }
}
