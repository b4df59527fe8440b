#version 460
// direct_pass (PPM only): the camera pass ran once, so L_direct at the fixed hit points is
// re-estimated every iteration with new light samples at the same points (converging to the
// hit point's direct light as the photon part converges to its indirect light): the emission
// the camera path saw (constant, stored by camera_pass) plus one NEE sample with MIS. It also
// reports each hit point's grid level, which camera_pass does in SPPM (lib/grid.glsl).
// Reads: frame, triangles, bvh_texels, materials, lights, visible_points (with the textured
//        surface and shading normal camera_pass stored), pixel_stats (R^2).
// Writes: direct_accum, counters.grid_level_mask (or max_radius_bits) and camera_rays.
// Dispatch: one invocation per hit point.
#extension GL_GOOGLE_include_directive : require
#include "lib/bindings.glsl"
#include "lib/rng.glsl"
#include "lib/sampling.glsl"
#include "lib/trace.glsl"
#include "lib/ggx.glsl"
#include "lib/textures.glsl"
#include "lib/shading_normals.glsl"
#include "lib/materials.glsl"
#include "lib/light_sampling.glsl"
#include "lib/lights.glsl"
#include "lib/direct_light.glsl"
#include "lib/grid.glsl"

void main() {
    uint point = push.first_invocation + gl_GlobalInvocationID.x;
    if (point >= frame.hit_point_count) return;
    VisiblePoint vp = visible_points[point];
    vec3 radiance = vp.emitted;
    uint rays = 0u;
    if (vp.valid > 0.0) {
        if (DIRECT_PHOTONS) {
            // photons carry direct light too
        } else {
            uvec4 rng = rng_seed(frame.seed, push.iteration, point, STREAM_DIRECT);
            vec3 n = vp.normal;
            vec3 ns = n;
            if (HAS_SHADING_NORMALS) ns = unpack_visible_point_normal(vp.shading_normal);
            radiance += vp.beta * estimate_direct(vp.position, vp.hit_scale, n, ns, vp.w_o,
                                                  visible_point_surface(vp), rng, rays);
        }
        grid_note_radius(sqrt(pixel_stats[point].radius_sq));
    }
    accumulate_direct(point, radiance);
    atomicAdd(counters.camera_rays, rays);
}
