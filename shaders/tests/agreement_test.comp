#version 460
// agreement_test: test-only kernel of tests/host_shader_agreement_device.rs (never part of a render).
// Case i runs one shader function the host also computes, on inputs the test gives, so the test
// can hold the two definitions together. The function is push.phase:
//   AGREEMENT_CAMERA_RAY:  camera_ray (lib/camera.glsl), in[0] = (ndc.xy, lens_u.xy);
//                          out[0].xyz origin, out[1].xyz direction;
//   AGREEMENT_RAY_EPSILON: ray_epsilon (lib/trace.glsl) at corner 0 of the triangle in[0..3].xyz,
//                          with its triangle_scale; out[0].x;
//   AGREEMENT_TEXTURE:     sample_texture (lib/textures.glsl), in[0] = the texture's TextureSlot
//                          (first_texel, width, height, wrap_srgb as float bits), in[1].xy =
//                          uv; out[0] the filtered texel.
//   AGREEMENT_EMISSION:    emit_photon_from_light (lib/photon_emission.glsl), in[0].x = the light
//                          (uint bits), in[1] = (u_pos, u_dir); out[0].xyz origin, out[1].xyz
//                          direction, out[2].rgb flux;
//   AGREEMENT_TRACE:       trace_ray (lib/trace.glsl), in[0] = (origin, t_max), in[1] = (dir,
//                          any_hit as 0 or 1); out[0] = (1 on a hit else 0, t, the triangle
//                          as float bits, 0).
// Reads: the inputs, AGREEMENT_INPUTS vec4s a case, in the vec4 buffer at BINDING_ERROR_OUTPUT;
//   frame (camera; scene sphere, lights and environment map for emission), atlas_texels
//   (texture), lights, environment_texels and environment_cdf (emission), bvh_texels (trace).
// Writes: AGREEMENT_OUTPUTS vec4s a case at BINDING_OUTPUT.
// Dispatch: one invocation per case, push.emitted_lo of them.
#extension GL_GOOGLE_include_directive : require
#include "lib/bindings.glsl"
#include "lib/rng.glsl"
#include "lib/sampling.glsl"
#include "lib/trace.glsl"
#include "lib/textures.glsl"
#include "lib/camera.glsl"
#include "lib/light_sampling.glsl"
#include "lib/lights.glsl"
#include "lib/photon_emission.glsl"

#define AGREEMENT_CAMERA_RAY  0u
#define AGREEMENT_RAY_EPSILON 1u
#define AGREEMENT_TEXTURE     2u
#define AGREEMENT_EMISSION    3u
#define AGREEMENT_TRACE       4u
#define AGREEMENT_INPUTS      3u
#define AGREEMENT_OUTPUTS     3u

void main() {
    uint i = gl_GlobalInvocationID.x;
    if (i >= push.emitted_lo) return;
    vec4 a = error_pixels[AGREEMENT_INPUTS * i];
    vec4 b = error_pixels[AGREEMENT_INPUTS * i + 1u];
    vec4 c = error_pixels[AGREEMENT_INPUTS * i + 2u];
    vec4 out0 = vec4(0.0);
    vec4 out1 = vec4(0.0);
    vec4 out2 = vec4(0.0);
    if (push.phase == AGREEMENT_CAMERA_RAY) {
        vec3 origin;
        vec3 dir;
        camera_ray(a.xy, a.zw, origin, dir);
        out0 = vec4(origin, 0.0);
        out1 = vec4(dir, 0.0);
    } else if (push.phase == AGREEMENT_RAY_EPSILON) {
        vec3 p0 = a.xyz;
        out0.x = ray_epsilon(p0, triangle_scale(p0, b.xyz - p0, c.xyz - p0));
    } else if (push.phase == AGREEMENT_TEXTURE) {
        uvec4 slot = floatBitsToUint(a);
        out0 = sample_texture(TextureSlot(slot.x, slot.y, slot.z, slot.w), b.xy);
    } else if (push.phase == AGREEMENT_EMISSION) {
        vec3 origin;
        vec3 dir;
        vec3 flux;
        emit_photon_from_light(floatBitsToUint(a.x), b.xy, b.zw, origin, dir, flux);
        out0 = vec4(origin, 0.0);
        out1 = vec4(dir, 0.0);
        out2 = vec4(flux, 0.0);
    } else if (push.phase == AGREEMENT_TRACE) {
        Hit hit;
        bool found = trace_ray(a.xyz, b.xyz, a.w, b.w != 0.0, hit);
        out0 = vec4(found ? 1.0 : 0.0, hit.t, uintBitsToFloat(hit.triangle), 0.0);
    }
    output_pixels[AGREEMENT_OUTPUTS * i] = out0;
    output_pixels[AGREEMENT_OUTPUTS * i + 1u] = out1;
    output_pixels[AGREEMENT_OUTPUTS * i + 2u] = out2;
}
