// Shading normals: a mesh's NORMAL interpolated over each triangle with the hit's barycentrics
// and normalized (SPEC_HAS_SHADING_NORMALS). The BSDFs are evaluated and sampled about it; the
// geometric normal n_g still decides which side of the surface a direction is on (reflection
// or transmission), kills a sampled direction that leaves on the wrong side (a leak), and
// offsets rays.
//
// Such a BSDF is not symmetric (Veach 1997 §5.3): with f evaluated about n_s, the scattering
// equation of radiance, L_o(w_o) = integral of f(w_o, w_i) L_i(w_i) |w_i.n_s| dw_i, is that of a
// BSDF f |w_i.n_s| / |w_i.n_g| against the true (geometric) cosine, and the adjoint, which
// photon paths follow, is f(w_o, w_i) |w_o.n_s| / |w_o.n_g|, w_o the photon's incoming
// direction. Camera paths therefore weigh a sample by f |w_i.n_s| / pdf; photon paths by that
// times the adjoint correction |w_o.n_s| |w_i.n_g| / (|w_o.n_g| |w_i.n_s|) at every scattering;
// and a photon density estimate, which counts photons per unit of geometric area (irradiance
// through the true surface, |w_p.n_g|), takes |w_p.n_s| / |w_p.n_g| for its last segment so that
// it estimates the integral against |w_p.n_s| that NEE computes (the f_r of the flux sum Phi of
// Hachisuka et al. 2008 eq. 5-6 and Hachisuka & Jensen 2009 §4 is the shading-normal BSDF).
// Each ratio is capped at SHADING_RATIO_MAX (interface.glsl).
// Requires bindings.glsl.
#ifndef SHADING_NORMALS_GLSL
#define SHADING_NORMALS_GLSL

vec2 sign_not_zero(vec2 v) { return vec2(v.x >= 0.0 ? 1.0 : -1.0, v.y >= 0.0 ? 1.0 : -1.0); }

// The octahedral map of a unit vector onto [-1, 1]^2 and its inverse (Cigolle, Donow, Evangelakos,
// Mara, McGuire & Meyer 2014, "A Survey of Efficient Representations for Independent Unit
// Vectors", JCGT 3(2), §3.1): project onto the octahedron |x| + |y| + |z| = 1, fold the lower half
// over the upper one.
vec2 octahedral_encode(vec3 n) {
    vec2 p = n.xy / (abs(n.x) + abs(n.y) + abs(n.z));
    return n.z < 0.0 ? (1.0 - abs(p.yx)) * sign_not_zero(p) : p;
}

vec3 octahedral_decode(vec2 p) {
    vec3 n = vec3(p, 1.0 - abs(p.x) - abs(p.y));
    if (n.z < 0.0) n.xy = (1.0 - abs(n.yx)) * sign_not_zero(n.xy);
    return normalize(n);
}

// A GpuTriangleNormals word: two 16-bit snorms (x low), as src/render/scene_data/normal_packing.rs packs them.
vec3 unpack_triangle_normal(uint bits) {
    ivec2 q = ivec2(int(bits << 16u) >> 16, int(bits) >> 16);
    return octahedral_decode(max(vec2(q) * (1.0 / 32767.0), vec2(-1.0)));
}

// VisiblePoint.shading_normal: the octahedral coordinates as two 14-bit unorms (x in bits 0-13,
// y in 14-27; about 2e-4 rad) with bit 30 set. The bit dates from when the word was stored as a
// float (it kept that float normal and finite); it stays so checkpoints keep their bytes.
uint pack_visible_point_normal(vec3 n) {
    uvec2 q = uvec2(round(clamp(octahedral_encode(n) * 0.5 + 0.5, 0.0, 1.0) * 16383.0));
    return 0x40000000u | (q.y << 14u) | q.x;
}

vec3 unpack_visible_point_normal(uint bits) {
    vec2 q = vec2(uvec2(bits & 0x3fffu, (bits >> 14u) & 0x3fffu));
    return octahedral_decode(q * (2.0 / 16383.0) - 1.0);
}

#include "normal_maps.glsl"

// The shading normal at a hit of `triangle` (BVH order) with `barycentrics` (Hit's), on the side
// of `ng`, the triangle's unit counter-clockwise normal: the corners' NORMAL weighted by the
// barycentrics, normalized, and negated where it points away from ng (a mesh whose normals
// oppose its winding, or a normal bent past 90 degrees: the BSDF then works about a normal
// within 90 degrees of the true one, as pbrt-v4 face-forwards its shading normal). A normal map
// perturbs the interpolated normal before that (lib/normal_maps.glsl). ng itself without
// shading normals, or where the interpolation nearly cancels.
vec3 hit_shading_normal(uint triangle, vec2 barycentrics, vec3 ng) {
    if (HAS_SHADING_NORMALS) {
        GpuTriangleNormals corners = triangle_normals[triangle];
        vec2 b = barycentrics;
        vec3 n = (1.0 - b.x - b.y) * unpack_triangle_normal(corners.normal0)
               + b.x * unpack_triangle_normal(corners.normal1)
               + b.y * unpack_triangle_normal(corners.normal2);
        float length_sq = dot(n, n);
        if (length_sq > 1e-12) {
            n *= inversesqrt(length_sq);
            if (HAS_NORMAL_MAPS) n = normal_mapped(triangle, barycentrics, n);
            return dot(n, ng) < 0.0 ? -n : n;
        }
    }
    return ng;
}

// The shading normal `ns` (on ng's side, hit_shading_normal) turned to the side `n` (ng or -ng)
// faces; `n` itself without shading normals.
vec3 shading_normal_on_side(vec3 ns, vec3 ng, vec3 n) {
    if (HAS_SHADING_NORMALS) return dot(ng, n) >= 0.0 ? ns : -ns;
    return n;
}

// |w.ns| / |w.n|, capped: what a photon arriving along w (toward where it came from) is worth
// in the shading-normal BSDF's integral per unit of its density over the true surface.
float shading_over_geometric(vec3 w, vec3 n, vec3 ns) {
    return min(abs(dot(w, ns)) / max(abs(dot(w, n)), 1e-30), float(SHADING_RATIO_MAX));
}

// |w.n| / |w.ns|, capped.
float geometric_over_shading(vec3 w, vec3 n, vec3 ns) {
    return min(abs(dot(w, n)) / max(abs(dot(w, ns)), 1e-30), float(SHADING_RATIO_MAX));
}

// The adjoint correction |w_o.ns| |w_i.n| / (|w_o.n| |w_i.ns|) of a photon path's scattering
// from w_o (toward where the photon came from) to w_i (where it goes): Veach 1997 §5.3.
float photon_shading_correction(vec3 w_o, vec3 w_i, vec3 n, vec3 ns) {
    return shading_over_geometric(w_o, n, ns) * geometric_over_shading(w_i, n, ns);
}

// The cosine of the scattering integral at a camera vertex for a direction w_i toward a light:
// |w_i.ns| where w_i leaves on the side `n` (geometric, toward w_o), 0 where it would leave
// through the surface (a leak) or lies below the shading hemisphere. Without shading normals,
// w_i.n as before.
float shading_cosine(vec3 n, vec3 ns, vec3 w_i) {
    if (HAS_SHADING_NORMALS) return dot(n, w_i) > 0.0 ? dot(ns, w_i) : 0.0;
    return dot(n, w_i);
}

#endif
