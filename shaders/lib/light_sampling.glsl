// Pure sampling routines of the spot, directional and environment lights (no bindings), so a
// test kernel can call them alone. Requires sampling.glsl. Directions are unit vectors; pdfs are
// with respect to solid angle (pdf_w) or area (pdf_a).
#ifndef LIGHT_SAMPLING_GLSL
#define LIGHT_SAMPLING_GLSL

// Uniform direction in the cone of directions within acos(cos_outer) of the local +Z axis:
// cos(theta) uniform in [cos_outer, 1] (pbrt-v4 SampleUniformCone). pdf_w = spot_cone_pdf.
vec3 sample_spot_cone(float cos_outer, vec2 u) {
    float cos_theta = 1.0 - u.x * (1.0 - cos_outer);
    float sin_theta = sqrt(max(0.0, 1.0 - cos_theta * cos_theta));
    float phi = 2.0 * PI * u.y;
    return vec3(sin_theta * cos(phi), sin_theta * sin(phi), cos_theta);
}

// 1 / (the cone's solid angle 2 pi (1 - cos_outer)), for directions inside the cone.
float spot_cone_pdf(float cos_outer) {
    return 1.0 / (2.0 * PI * (1.0 - cos_outer));
}

// KHR_lights_punctual's recommended spot falloff: clamp(cos * scale + offset, 0, 1)^2 with
// scale = 1 / max(0.001, cos_inner - cos_outer) and offset = -cos_outer * scale.
float spot_falloff(float cos_theta, float scale, float offset) {
    float a = clamp(cos_theta * scale + offset, 0.0, 1.0);
    return a * a;
}

// Local direction `local` (about +Z) rotated into the frame whose +Z is the unit `axis`.
vec3 to_world_frame(vec3 axis, vec3 local) {
    vec3 t, b;
    make_basis(axis, t, b);
    return normalize(t * local.x + b * local.y + axis * local.z);
}

// Uniform point on the unit disc (polar map, exact): pdf_a = 1 / pi.
vec2 sample_uniform_disc(vec2 u) {
    float r = sqrt(u.x);
    float phi = 2.0 * PI * u.y;
    return vec2(r * cos(phi), r * sin(phi));
}

// Start of a photon travelling along the unit `dir` from a light at infinity (sun, environment):
// a uniform point on the disc of radius `radius` perpendicular to `dir`, centred on the line
// through `center` and placed outside the sphere (center, radius), so the photons' parallel
// beam covers everything in the sphere. pdf_a = 1 / (pi radius^2).
vec3 sample_bounding_disc(vec3 center, float radius, vec3 dir, vec2 u) {
    vec3 t, b;
    make_basis(dir, t, b);
    vec2 d = sample_uniform_disc(u) * radius;
    return center - dir * (1.01 * radius) + t * d.x + b * d.y;
}

// Uniform direction over the sphere for a constant environment: pdf_w = 1 / (4 pi).
float environment_pdf_w() {
    return 1.0 / (4.0 * PI);
}

// Equirectangular map (src/scene/mod.rs EnvironmentMap): (u, v) in the unit square, v = 0 at
// +Y, to the direction (sin theta sin phi, cos theta, -sin theta cos phi) with theta = pi v and
// phi = 2 pi u - pi (the centre of the map is the horizon toward -Z).
vec3 equirect_direction(vec2 uv) {
    float theta = PI * uv.y;
    float phi = 2.0 * PI * uv.x - PI;
    float sin_theta = sin(theta);
    return vec3(sin_theta * sin(phi), cos(theta), -sin_theta * cos(phi));
}

// The inverse of equirect_direction for a unit direction. theta by atan of (sin, cos): the
// device's acos moved texel row edges by up to 1.4e-4 rad on lavapipe (the direction pdf's
// integral 1.00011 with it, 1.0000008 with atan).
vec2 equirect_uv(vec3 dir) {
    float theta = atan(length(dir.xz), dir.y);
    float phi = atan(dir.x, -dir.z);
    return vec2((phi + PI) * (0.5 * INV_PI), theta * INV_PI);
}

// Solid-angle pdf of a direction from its pdf over the map's unit square:
// d omega = 2 pi^2 sin(theta) du dv (pbrt-v4 ImageInfiniteLight, equirectangular form).
// sin(theta) from dir.xz of the unit `dir`: exact near the poles, where 1 - dir.y^2 in f32 is
// not (the (u, v) test's pdf integral 1.0000006 with it, 0.999999996 without).
float equirect_pdf_w(float pdf_uv, vec3 dir) {
    float sin_theta = length(dir.xz);
    return sin_theta > 0.0 ? pdf_uv / (2.0 * PI * PI * sin_theta) : 0.0;
}

#endif
