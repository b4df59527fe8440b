#version 460
// resolve: radiance estimate L = L_direct / iterations + tau / (N_e pi R^2)
// (Hachisuka & Jensen 2009 eq. 9 with N_e emitted photon paths), per hit point; a pixel is the
// mean of its hit points (PPM: K of them, Hachisuka et al. 2008 §3; SPPM and PM: one).
// With error estimation (Hachisuka, Jarosz & Jensen 2010 §4), on the channel mean:
//   bias   B = (R^2 / 2) k2 Laplacian(L), Laplacian(L) = lap / (N_e pi R^4) from the Laplacian
//          flux accumulated like tau; only its part beyond its own noise bound (from the
//          per-pass bias estimates B_i) counts toward the error: noise is not bias;
//   noise  t_{1-beta/2, i-1} sqrt(V / i), V the sample variance of the per-pass estimates L_i;
//   bound  max(|B| - noise_B, 0) + noise.
// The host then widens the noise where the passes have not shown enough (src/render/error_bound.rs:
// neighbourhood pooling, Fresnel branches never drawn) and recomputes the bound.
// Reads: frame, pixel_stats, direct_accum, error_stats, push (N_e, iterations, t factor).
// Writes: output_pixels, error_pixels.
// Dispatch: one invocation per pixel.
// Output: per pixel, radiance and the mean radius of its hit points.
#extension GL_GOOGLE_include_directive : require
#include "lib/bindings.glsl"
#include "lib/sampling.glsl"

void main() {
    uint pixel = gl_GlobalInvocationID.x;
    if (pixel >= frame.pixel_count) return;
    float emitted = float(push.emitted_hi) * 4294967296.0 + float(push.emitted_lo);
    float passes = float(push.iterations_done);
    float t_factor = uintBitsToFloat(push.t_factor_bits);
    // The pixel is the mean of its K hit points (SPPM, PM: K = 1, the pixel itself).
    uint hit_points_per_pixel = frame.hit_points_per_pixel;
    vec3 radiance_sum = vec3(0.0);
    float radius_sum = 0.0;
    vec2 variance_sum = vec2(0.0);
    float bias_sum = 0.0;
    for (uint k = 0u; k < hit_points_per_pixel; ++k) {
        uint point = pixel * hit_points_per_pixel + k;
        PixelStats stats = pixel_stats[point];
        float radius_sq = stats.radius_sq;
        vec3 photon_radiance = vec3(0.0);
        if (radius_sq > 0.0 && emitted > 0.0) {
            photon_radiance = stats.tau / (emitted * PI * radius_sq);
        }
        vec3 direct = direct_accum[point].sum.rgb / float(max(push.iterations_done, 1u));
        radiance_sum += direct + photon_radiance;
        radius_sum += sqrt(max(radius_sq, 0.0));

        if (ERROR_ESTIMATE) {
            ErrorStats err = error_stats[point];
            vec2 m2 = vec2(err.estimate_m2, err.bias_m2);
            variance_sum += passes > 1.0 ? m2 / (passes - 1.0) : vec2(0.0);
            if (radius_sq > 0.0 && emitted > 0.0) {
                float laplacian = mean_component(err.laplacian) / (emitted * PI * radius_sq * radius_sq);
                bias_sum += 0.5 * radius_sq * frame.kernel_second_moment * laplacian;
            }
        }
    }
    float k_count = float(hit_points_per_pixel);
    vec3 radiance = radiance_sum / k_count;
    // The estimate is finite by construction; never let a NaN reach an output file.
    radiance = mix(radiance, vec3(0.0), isnan(radiance));
    output_pixels[pixel] = vec4(radiance, radius_sum / k_count);

    if (ERROR_ESTIMATE) {
        // The mean of K estimates taken as independent: Var = sum Var_k / K^2 (PPM with K > 1
        // ignores the correlation of neighbouring hit points, which share photons).
        vec2 variance = variance_sum / (k_count * k_count);
        vec2 bound = t_factor * sqrt(max(variance, vec2(0.0)) / max(passes, 1.0));
        float bias = bias_sum / k_count;
        float noise = bound.x;
        float bias_excess = max(abs(bias) - bound.y, 0.0);
        vec4 e = vec4(bias, noise, bias_excess + noise, bias_excess);
        error_pixels[pixel] = mix(e, vec4(0.0), isnan(e));
    }
}
