#version 460
// update_test: test-only kernel of tests/progressive_update_device.rs (never part of a render). Hit
// point i takes the progressive update of lib/progressive_update.glsl with the pass sums the
// test gives it, so the test can hold the GPU's update against src/render/update_math.rs.
// Reads: frame.alpha (alpha), pixel_stats, and per hit point (M as uint bits, Phi) in the vec4
//   buffer at BINDING_ERROR_OUTPUT. Writes: pixel_stats.
// Dispatch: one invocation per hit point, push.emitted_lo of them.
#extension GL_GOOGLE_include_directive : require
#include "lib/bindings.glsl"
#include "lib/sampling.glsl"
#include "lib/progressive_update.glsl"

void main() {
    uint point = gl_GlobalInvocationID.x;
    if (point >= push.emitted_lo) return;
    vec4 pass_sums = error_pixels[point];
    progressive_update(point, pixel_stats[point], floatBitsToUint(pass_sums.x), pass_sums.yzw, vec3(0.0));
}
