#version 460
// sampling_test: test-only kernel of tests/sampling_device.rs (never part of a render). It runs one
// sampling routine of shaders/lib, chosen by the specialization constant SAMPLING_ROUTINE
// (SPEC_SAMPLING_ROUTINE), in one of two modes (push.phase):
//   SAMPLING_MODE_SAMPLE: invocation i draws sample i from RNG stream (seed push.iteration, i);
//   SAMPLING_MODE_PDF:    invocation i evaluates the routine's pdf at query point i.
// The test bins the samples and integrates the pdf over each bin (a chi-square test).
// Reads: sampling_params[0 .. SAMPLING_PARAMS) the routine's parameters, then the query points
//   (the vec4 buffer at BINDING_ERROR_OUTPUT); lights and frame.light_count (light count) for the
//   light routines; frame.environment_map_width/_height, environment_texels and environment_cdf for the
//   environment routines (specialized with ENVIRONMENT = ENVIRONMENT_MAP).
// Writes: sampling_out[i] (the vec4 buffer at BINDING_OUTPUT): the sample, or the pdf in x.
// Dispatch: one invocation per sample or query point, push.emitted_lo of them.
//
// Adding a routine `sample_X(params, u)` with its `X_pdf(params, x)`: one ROUTINE_* number
// below, one case in each of `draw` and `pdf`, and one call in tests/sampling_device.rs.
#extension GL_GOOGLE_include_directive : require
#include "lib/bindings.glsl"
#include "lib/rng.glsl"
#include "lib/sampling.glsl"
#include "lib/light_sampling.glsl"
#include "lib/lights.glsl"
#include "lib/ggx.glsl"
#include "lib/textures.glsl"
#include "lib/shading_normals.glsl"
#include "lib/materials.glsl"
#include "lib/camera.glsl"

#define SAMPLING_MODE_SAMPLE 0u
#define SAMPLING_MODE_PDF    1u
#define SAMPLING_PARAMS      2u
#define STREAM_SAMPLING_TEST 0x9b05688cu

// Routines (mirrored by `Routine` in tests/sampling_device.rs). Directions are unit vec3s, 2-D points
// are (x, y) in xy, a light index is in x (as a float).
#define ROUTINE_COSINE_HEMISPHERE            0u  // params[0].xyz: normal n
#define ROUTINE_UNIFORM_SPHERE               1u
#define ROUTINE_TRIANGLE_BARYCENTRICS        2u  // (b1, b2)
#define ROUTINE_TRIANGLE_LIGHT               3u  // params[0].x: light index; a point, pdf_a
#define ROUTINE_SELECT_LIGHT                 4u  // a light index, its selection probability
#define ROUTINE_UNIFORM_HEMISPHERE_AS_COSINE 5u  // deliberately wrong: uniform hemisphere
                                                 // samples against the cosine pdf
#define ROUTINE_RNG_NEXT2                    6u  // rng_next2, uniform on [0, 1)^2: pdf 1
// params[0].xyz: w_o (local, z > 0), params[0].w: GGX alpha.
#define ROUTINE_GGX_VNDF                     7u  // h, pdf ggx_vndf_pdf
#define ROUTINE_GGX_VNDF_REFLECTED           8u  // reflect(-w_o, h) in the mirror frame (its +z
                                                 // the mirror direction of w_o), pdf / (4 w_o.h)
// params[0] as above; params[1].rgb: base colour, params[1].a: metallic.
#define ROUTINE_GLTF_BRDF                    9u  // w_i of gltf_brdf_sample, kept below the
                                                 // horizon too (where gltf_brdf_pdf is 0 and the
                                                 // VNDF lobe's share stands in)
// params[0] as above; params[1].x: eta. Returns (w_i, weight), weight -1 where the path ends;
// there is no pdf (a moment test).
#define ROUTINE_ROUGH_DIELECTRIC            10u
#define ROUTINE_SPOT_CONE                   11u  // params[0].x: cos_outer
#define ROUTINE_UNIFORM_DISC                12u  // a point of the unit disc, pdf_a 1 / pi
#define ROUTINE_CONCENTRIC_DISC             13u  // the same, by sample_concentric_disc
#define ROUTINE_LENS_POINTS                 14u  // concentric map of lens_sample(i, params[0].xy)
// params[0]: centre, radius; params[1].xyz: dir. The point in unit-disc coordinates of a basis of
// this kernel's own; (2, 2) when it is off the disc's plane (1.01 radius behind the centre).
#define ROUTINE_BOUNDING_DISC               15u
#define ROUTINE_ENVIRONMENT_UV              16u  // equirect (u, v) of sample_environment, its
                                                 // pdf_w and environment_sample_pdf_w in zw; pdf
                                                 // over the unit square: pdf_w 2 pi^2 sin(pi v)
#define ROUTINE_ENVIRONMENT_DIRECTION       17u  // (no test yet) its direction with the map's +Y on +z and
                                                 // -Z on +x (phi 0 at the map's centre column)
#define ROUTINE_GGX_VNDF_WRONG_ALPHA        18u  // deliberately wrong: sample_ggx_vndf at 1.1 alpha
                                                 // against ggx_vndf_pdf at alpha (params as 7)

layout(constant_id = SPEC_SAMPLING_ROUTINE) const uint SAMPLING_ROUTINE = 0u;

#define sampling_params error_pixels
#define sampling_out output_pixels

vec4 param(uint k) { return sampling_params[k]; }

// The frame of ROUTINE_GGX_VNDF_REFLECTED: +z is w_o mirrored about the normal.
void mirror_frame(vec3 w_o, out vec3 t, out vec3 b, out vec3 m) {
    m = vec3(-w_o.x, -w_o.y, w_o.z);
    make_basis(m, t, b);
}

Surface test_surface() {
    Surface s;
    s.kind = MATERIAL_METALLIC_ROUGHNESS;
    s.base_color = param(1u).rgb;
    s.metallic = param(1u).a;
    s.alpha = param(0u).w;
    s.ior = 1.5;
    s.emission = vec3(0.0);
    return s;
}

// The reflected direction's pdf_w through the VNDF: D_{w_o}(h) / (4 w_o . h), h the half vector.
float reflected_vndf_pdf(vec3 w_o, vec3 w_i, float alpha) {
    vec3 sum = w_o + w_i;
    if (dot(sum, sum) == 0.0) return 0.0;
    vec3 h = normalize(sum);
    float cos_oh = dot(w_o, h);
    return cos_oh > 0.0 ? ggx_vndf_pdf(w_o, h, alpha) / (4.0 * cos_oh) : 0.0;
}

// Environment directions with the map's +Y on +z and -Z on +x, and back.
vec3 from_map_axes(vec3 d) { return vec3(-d.z, d.x, d.y); }
vec3 to_map_axes(vec3 x) { return vec3(x.y, x.z, -x.x); }

// Unit-disc coordinates of a sample_bounding_disc point in a basis built here (not make_basis).
vec2 bounding_disc_coordinates(vec3 p, vec3 center, float radius, vec3 dir) {
    vec3 q = p - (center - dir * (1.01 * radius));
    vec3 helper = abs(dir.x) < 0.5 ? vec3(1.0, 0.0, 0.0) : vec3(0.0, 1.0, 0.0);
    vec3 e1 = normalize(cross(dir, helper));
    vec3 e2 = cross(dir, e1);
    float off_plane = abs(dot(q, dir));
    // Off the plane: a point outside the unit disc, which the test counts as outside its domain
    // (no NaN literal: naga rejects it).
    if (!(off_plane <= 1e-4 * radius)) return vec2(2.0);
    return vec2(dot(q, e1), dot(q, e2)) / radius;
}

uint sample_index;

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
    case ROUTINE_GGX_VNDF:
        return vec4(sample_ggx_vndf(param(0u).xyz, param(0u).w, rng_next2(rng)), 0.0);
    case ROUTINE_GGX_VNDF_WRONG_ALPHA:
        return vec4(sample_ggx_vndf(param(0u).xyz, 1.1 * param(0u).w, rng_next2(rng)), 0.0);
    case ROUTINE_GGX_VNDF_REFLECTED: {
        vec3 w_o = param(0u).xyz;
        vec3 w_i = reflect(-w_o, sample_ggx_vndf(w_o, param(0u).w, rng_next2(rng)));
        vec3 t, b, m;
        mirror_frame(w_o, t, b, m);
        return vec4(dot(w_i, t), dot(w_i, b), dot(w_i, m), 0.0);
    }
    case ROUTINE_GLTF_BRDF: {
        vec3 w_i;
        vec2 u = rng_next2(rng);
        bool above = gltf_brdf_sample(test_surface(), param(0u).xyz, vec3(u, rng_next(rng)), w_i);
        return vec4(w_i, above ? 1.0 : 0.0);
    }
    case ROUTINE_ROUGH_DIELECTRIC: {
        vec3 w_i;
        float weight;
        bool refracted;
        vec2 branch;
        vec2 u = rng_next2(rng);
        bool goes_on = rough_dielectric_sample(param(0u).w, param(1u).x, param(0u).xyz, vec3(u, rng_next(rng)), w_i, weight, refracted, branch);
        return vec4(w_i, goes_on ? weight : -1.0);
    }
    case ROUTINE_SPOT_CONE:
        return vec4(sample_spot_cone(param(0u).x, rng_next2(rng)), 0.0);
    case ROUTINE_UNIFORM_DISC:
        return vec4(sample_uniform_disc(rng_next2(rng)), 0.0, 0.0);
    case ROUTINE_CONCENTRIC_DISC:
        return vec4(sample_concentric_disc(rng_next2(rng)), 0.0, 0.0);
    case ROUTINE_LENS_POINTS:
        return vec4(sample_concentric_disc(lens_sample(sample_index, param(0u).xy)), 0.0, 0.0);
    case ROUTINE_BOUNDING_DISC: {
        vec3 center = param(0u).xyz;
        float radius = param(0u).w;
        vec3 dir = param(1u).xyz;
        vec3 p = sample_bounding_disc(center, radius, dir, rng_next2(rng));
        return vec4(bounding_disc_coordinates(p, center, radius, dir), 0.0, 0.0);
    }
    case ROUTINE_ENVIRONMENT_UV: {
        float pdf_w;
        vec3 dir = sample_environment(rng_next2(rng), pdf_w);
        return vec4(equirect_uv(dir), pdf_w, environment_sample_pdf_w(dir));
    }
    case ROUTINE_ENVIRONMENT_DIRECTION: {
        float pdf_w;
        return vec4(from_map_axes(sample_environment(rng_next2(rng), pdf_w)), 0.0);
    }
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
    case ROUTINE_GGX_VNDF:
    case ROUTINE_GGX_VNDF_WRONG_ALPHA:
        return ggx_vndf_pdf(param(0u).xyz, x.xyz, param(0u).w);
    case ROUTINE_GGX_VNDF_REFLECTED: {
        vec3 t, b, m;
        mirror_frame(param(0u).xyz, t, b, m);
        return reflected_vndf_pdf(param(0u).xyz, x.x * t + x.y * b + x.z * m, param(0u).w);
    }
    case ROUTINE_GLTF_BRDF: {
        Surface s = test_surface();
        vec3 w_o = param(0u).xyz;
        if (x.z > 0.0) return gltf_brdf_pdf(s, w_o, x.xyz);
        return gltf_specular_probability(s, w_o) * reflected_vndf_pdf(w_o, x.xyz, s.alpha);
    }
    case ROUTINE_SPOT_CONE:
        return x.z >= param(0u).x ? spot_cone_pdf(param(0u).x) : 0.0;
    case ROUTINE_UNIFORM_DISC:
    case ROUTINE_CONCENTRIC_DISC:
    case ROUTINE_LENS_POINTS:
        return dot(x.xy, x.xy) <= 1.0 ? INV_PI : 0.0;
    case ROUTINE_BOUNDING_DISC: {
        // pdf_a = 1 / (pi radius^2) (light_sampling.glsl), times radius^2 on the unit disc.
        float radius = param(0u).w;
        return dot(x.xy, x.xy) <= 1.0 ? 1.0 / (PI * radius * radius) * (radius * radius) : 0.0;
    }
    case ROUTINE_ENVIRONMENT_UV:
        return environment_sample_pdf_w(equirect_direction(x.xy)) * (2.0 * PI * PI) * sin(PI * x.y);
    case ROUTINE_ENVIRONMENT_DIRECTION:
        return environment_sample_pdf_w(to_map_axes(x.xyz));
    default:
        return 0.0;
    }
}

void main() {
    uint i = gl_GlobalInvocationID.x;
    if (i >= push.emitted_lo) return;
    // Through a local: naga cannot read arithmetic on a specialization constant (bindings.glsl).
    uint routine = SAMPLING_ROUTINE;
    sample_index = i;
    if (push.phase == SAMPLING_MODE_SAMPLE) {
        uvec4 rng = rng_seed(push.iteration, 0u, i, STREAM_SAMPLING_TEST);
        sampling_out[i] = draw(routine, rng);
    } else {
        sampling_out[i] = vec4(pdf(routine, sampling_params[SAMPLING_PARAMS + i]), 0.0, 0.0, 0.0);
    }
}
