#version 460
// resolve: radiance estimate L = L_direct / iterations + tau / (N_e pi R^2)
// (Hachisuka & Jensen 2009 eq. 9 with N_e emitted photon paths).
// With error estimation (Hachisuka, Jarosz & Jensen 2010 §4) also, on the channel mean:
//   bias  B = (R^2 / 2) k2 Laplacian(L), Laplacian(L) = laplacian / (N_e pi R^4), k2 the kernel's
//         second moment (box 1/4, biweight 1/8);
//   noise t_{1-beta/2, i-1} sqrt(V / i), V the sample variance of the i per-pass estimates;
//   bound |B| + noise.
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
        float k2 = KERNEL == KERNEL_BIWEIGHT ? 0.125 : 0.25;
        float bias = 0.0;
        if (radius_sq > 0.0 && emitted > 0.0) {
            float laplacian = mean_component(err.laplacian.rgb) / (emitted * PI * radius_sq * radius_sq);
            bias = 0.5 * radius_sq * k2 * laplacian;
        }
        float passes = err.welford.z;
        float variance = passes > 1.0 ? err.welford.y / (passes - 1.0) : 0.0;
        float noise = uintBitsToFloat(push.t_factor_bits) * sqrt(max(variance, 0.0) / max(passes, 1.0));
        vec4 e = vec4(bias, noise, abs(bias) + noise, 0.0);
        error_pixels[pixel] = mix(e, vec4(0.0), isnan(e));
    }
}
