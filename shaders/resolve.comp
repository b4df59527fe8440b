#version 460
// resolve: radiance estimate L = L_direct / iterations + tau / (N_e pi R^2)
// (Hachisuka & Jensen 2009 eq. 9 with N_e emitted photon paths).
// Reads: frame, pixel_stats, direct_accum, push (N_e, iterations). Writes: output_pixels.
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
}
