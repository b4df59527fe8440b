#version 460
// sampling_test: test-only kernel of tests/sampling.rs (never part of a render). It runs one
// sampling routine of shaders/lib, chosen by the specialization constant SAMPLING_ROUTINE
// (SPEC_SAMPLING_ROUTINE), in one of two modes (push.phase):
//   SAMPLING_MODE_SAMPLE: invocation i draws sample i from RNG stream (seed push.iteration, i);
//   SAMPLING_MODE_PDF:    invocation i evaluates the routine's pdf at query point i.
// The test bins the samples and integrates the pdf over each bin (a chi-square test).
// Reads: sampling_params[0 .. SAMPLING_PARAMS) the routine's parameters, then the query points
//   (the vec4 buffer at BINDING_ERROR_OUTPUT); lights and frame.sizes.y (light count) for the
//   light routines.
// Writes: sampling_out[i] (the vec4 buffer at BINDING_OUTPUT): the sample, or the pdf in x.
// Dispatch: one invocation per sample or query point, push.emitted_lo of them.
//
// Adding a routine `sample_X(params, u)` with its `X_pdf(params, x)`: one ROUTINE_* number
// below, one case in each of `draw` and `pdf`, and one call in tests/sampling.rs.
#extension GL_GOOGLE_include_directive : require
#include "lib/bindings.glsl"
#include "lib/rng.glsl"
#include "lib/sampling.glsl"
#include "lib/light_sampling.glsl"
#include "lib/lights.glsl"

#define SAMPLING_MODE_SAMPLE 0u
#define SAMPLING_MODE_PDF    1u
#define SAMPLING_PARAMS      2u
#define STREAM_SAMPLING_TEST 0x9b05688cu

// Routines (mirrored by `Routine` in tests/sampling.rs). Directions are unit vec3s, 2-D points
// are (x, y) in xy, a light index is in x (as a float).
#define ROUTINE_COSINE_HEMISPHERE            0u  // params[0].xyz: normal n
#define ROUTINE_UNIFORM_SPHERE               1u
#define ROUTINE_TRIANGLE_BARYCENTRICS        2u  // (b1, b2)
#define ROUTINE_TRIANGLE_LIGHT               3u  // params[0].x: light index; a point, pdf_a
#define ROUTINE_SELECT_LIGHT                 4u  // a light index, its selection probability
#define ROUTINE_UNIFORM_HEMISPHERE_AS_COSINE 5u  // deliberately wrong: uniform hemisphere
                                                 // samples against the cosine pdf
#define ROUTINE_RNG_NEXT2                    6u  // rng_next2, uniform on [0, 1)^2: pdf 1

layout(constant_id = SPEC_SAMPLING_ROUTINE) const uint SAMPLING_ROUTINE = 0u;

#define sampling_params error_pixels
#define sampling_out output_pixels

vec4 param(uint k) { return sampling_params[k]; }

vec4 draw(uint routine, inout uvec4 rng) {
    switch (routine) {
    case ROUTINE_COSINE_HEMISPHERE:
        return vec4(sample_cosine_hemisphere(param(0u).xyz, rng_next2(rng)), 0.0);
    case ROUTINE_UNIFORM_SPHERE:
        return vec4(sample_uniform_sphere(rng_next2(rng)), 0.0);
    case ROUTINE_TRIANGLE_BARYCENTRICS:
        return vec4(sample_triangle_barycentrics(rng_next2(rng)), 0.0, 0.0);
    case ROUTINE_TRIANGLE_LIGHT: {
        vec3 normal;
        return vec4(sample_triangle_light(uint(param(0u).x), rng_next2(rng), normal), 0.0);
    }
    case ROUTINE_SELECT_LIGHT:
        return vec4(float(select_light(rng_next_bits(rng))), 0.0, 0.0, 0.0);
    case ROUTINE_UNIFORM_HEMISPHERE_AS_COSINE: {
        vec3 n = param(0u).xyz;
        vec3 w = sample_uniform_sphere(rng_next2(rng));
        return vec4(dot(w, n) < 0.0 ? -w : w, 0.0);
    }
    case ROUTINE_RNG_NEXT2:
        return vec4(rng_next2(rng), 0.0, 0.0);
    default:
        return vec4(0.0);
    }
}

float pdf(uint routine, vec4 x) {
    switch (routine) {
    case ROUTINE_COSINE_HEMISPHERE:
    case ROUTINE_UNIFORM_HEMISPHERE_AS_COSINE:
        return cosine_hemisphere_pdf(param(0u).xyz, x.xyz);
    case ROUTINE_UNIFORM_SPHERE:
        return uniform_sphere_pdf();
    case ROUTINE_TRIANGLE_BARYCENTRICS:
        return triangle_barycentrics_pdf(x.xy);
    case ROUTINE_TRIANGLE_LIGHT:
        return triangle_light_pdf_a(uint(param(0u).x), x.xyz);
    case ROUTINE_SELECT_LIGHT:
        return light_selection_pdf(uint(x.x));
    case ROUTINE_RNG_NEXT2:
        return 1.0;
    default:
        return 0.0;
    }
}

void main() {
    uint i = gl_GlobalInvocationID.x;
    if (i >= push.emitted_lo) return;
    // Through a local: naga cannot read arithmetic on a specialization constant (bindings.glsl).
    uint routine = SAMPLING_ROUTINE;
    if (push.phase == SAMPLING_MODE_SAMPLE) {
        uvec4 rng = rng_seed(push.iteration, 0u, i, STREAM_SAMPLING_TEST);
        sampling_out[i] = draw(routine, rng);
    } else {
        sampling_out[i] = vec4(pdf(routine, sampling_params[SAMPLING_PARAMS + i]), 0.0, 0.0, 0.0);
    }
}
