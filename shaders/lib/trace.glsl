// Ray casting against the BVH (binary, both child boxes in each node; built by obvhs and repacked
// in src/scene/bvh.rs).
// Requires bindings.glsl. Triangles are intersected with Moeller-Trumbore (1997); with HAS_ALPHA
// a candidate hit counts only where the surface's alpha admits it (lib/alpha_test.glsl).
// Traversal reads nodes and triangles as texels of one RGBA32F image (as Aila and Laine 2009
// fetch them through the texture path): on lavapipe an image load fetches each lane's 16 bytes
// with one vector load, where a divergent storage-buffer load loops over the lanes per component.
#ifndef TRACE_GLSL
#define TRACE_GLSL

#include "rng.glsl"
#include "textures.glsl"
#include "vertex_colors.glsl"
#include "alpha_test.glsl"

// Largest finite float: "no limit" for ray lengths and the miss value of intersect_aabb
// (a finite sentinel keeps every constant expression finite).
const float RAY_T_MAX = 3.40282347e38;

struct Hit {
    float t;
    uint triangle;
    vec2 barycentrics;
    float scale;  // largest vertex coordinate magnitude of the hit triangle (triangle_scale)
};

float max_abs_component(vec3 v) {
    vec3 a = abs(v);
    return max(a.x, max(a.y, a.z));
}

// Magnitude that bounds the rounding error of a point computed on the triangle (p0, p0 + e1,
// p0 + e2) from its barycentrics (pbrt-v4 6.8.6 bounds it by gamma_n times the vertex magnitudes).
float triangle_scale(vec3 p0, vec3 e1, vec3 e2) {
    return max(max_abs_component(p0), max(max_abs_component(p0 + e1), max_abs_component(p0 + e2)));
}

// Relative ray epsilon: 64 float ulps of the larger of the point's and its triangle's vertex
// magnitudes. Nothing absolute and nothing scene-wide: it follows the scene's scale, and one
// vertex far from the origin does not push every other ray off its surface (DESIGN.md §7
// stability cases; tests/stress_device.rs).
float ray_epsilon(vec3 p, float scale) {
    return 7.62939453e-6 * max(max_abs_component(p), scale);
}

// Origin pushed off the surface to the side `toward` points to; `scale` is the surface's
// triangle_scale (Hit.scale).
vec3 offset_ray_origin(vec3 p, float scale, vec3 geometric_normal, vec3 toward) {
    float side = dot(geometric_normal, toward) >= 0.0 ? 1.0 : -1.0;
    return p + geometric_normal * (side * ray_epsilon(p, scale));
}

vec4 bvh_texel(uint texel) {
    return imageLoad(bvh_texels, ivec2(texel & ((1u << BVH_TEXELS_ROW_SHIFT) - 1u), texel >> BVH_TEXELS_ROW_SHIFT));
}

// A child slot of a BvhNode from its two texels: the box, index and count.
BvhChild bvh_child(vec4 lo, vec4 hi) {
    BvhChild c;
    c.aabb_min = lo.xyz;
    c.index = floatBitsToUint(lo.w);
    c.aabb_max = hi.xyz;
    c.count = floatBitsToUint(hi.w);
    return c;
}

// Moeller-Trumbore against the triangle (p0, p0 + e1, p0 + e2) (GpuTriangle's p0, e1, e2).
bool intersect_triangle(vec3 origin, vec3 dir, vec3 p0, vec3 e1, vec3 e2, float t_max, out float t, out vec2 bary) {
    vec3 pvec = cross(dir, e2);
    float det = dot(e1, pvec);
    if (det == 0.0) return false;
    float inv_det = 1.0 / det;
    vec3 tvec = origin - p0;
    float u = dot(tvec, pvec) * inv_det;
    if (u < 0.0 || u > 1.0) return false;
    vec3 qvec = cross(tvec, e1);
    float v = dot(dir, qvec) * inv_det;
    if (v < 0.0 || u + v > 1.0) return false;
    t = dot(e2, qvec) * inv_det;
    bary = vec2(u, v);
    return t > 0.0 && t < t_max;
}

// Slab test; returns the entry distance or RAY_T_MAX on a miss.
float intersect_aabb(vec3 origin, vec3 inv_dir, vec3 lo, vec3 hi, float t_max) {
    vec3 t0 = (lo - origin) * inv_dir;
    vec3 t1 = (hi - origin) * inv_dir;
    vec3 tn = min(t0, t1);
    vec3 tf = max(t0, t1);
    float t_enter = max(max(tn.x, tn.y), max(tn.z, 0.0));
    float t_exit = min(min(tf.x, tf.y), min(tf.z, t_max));
    return t_enter <= t_exit ? t_enter : RAY_T_MAX;
}

// What ended a run of traversal steps on the register stack (trace_ray).
const uint TRAVERSAL_DONE = 0u;
const uint TRAVERSAL_SPILL = 1u;  // a push with the four registers full
const uint TRAVERSAL_FILL = 2u;   // a pop with the registers empty and entries in the array

// Closest hit (any_hit = false) or first hit found (any_hit = true, for shadow rays) in (0, t_max).
// A node step fetches one BvhNode and slab-tests both children (boxes stored in the parent, Aila
// and Laine 2009); the triangles of its hit leaf children are then intersected one per step, in
// order, and only after the last of them does the ray descend into the nearer hit inner child
// (pushing the farther one), so that the inner children are culled against the closest hit so far.
// Node steps and triangle steps are steps of one loop that share its four texel loads: a SIMD CPU
// device runs every branch for all lanes, so a separate loop over a leaf's triangles would cost a
// masked triangle test at every node step, and each lane would wait at every leaf for the
// longest leaf of its batch.
bool trace_ray(vec3 origin, vec3 dir, float t_max, bool any_hit, out Hit hit) {
    // Replace zero direction components so inv_dir stays finite and the slab test NaN-free.
    vec3 safe_dir = mix(dir, vec3(1e-30), equal(dir, vec3(0.0)));
    vec3 inv_dir = 1.0 / safe_dir;
    // The traversal stack: its top four entries in registers (top0 the last pushed, `held` of
    // them), older ones in the array (`spilled` of them). The steps run in an inner loop on the
    // registers alone, and the array is reached in the outer loop only, when a push finds the
    // registers full or a pop finds them empty: an array access in the steps' loop would cost
    // every step (a private array at a per-lane index is a loop over the lanes), though most
    // rays never push more than four.
    uint stack[BVH_STACK_SIZE];
    uint top0 = 0u, top1 = 0u, top2 = 0u, top3 = 0u;
    int held = 0;
    int spilled = 0;
    uint node_index = 0u;
    uint pending = 0u;  // the entry a push moved out of the four registers, for the array
    // The last node's hit leaf triangles still to test (next_triangle .. end_triangle), and its
    // children, for the descent once they are tested.
    uint next_triangle = 0u, end_triangle = 0u;
    float t_left = RAY_T_MAX, t_right = RAY_T_MAX;
    uint left_index = 0u, left_count = 0u, right_index = 0u, right_count = 0u;
    bool found = false;
    hit.t = t_max;
    hit.triangle = 0u;
    hit.barycentrics = vec2(0.0);
    hit.scale = 0.0;
    // Read once: the frame constants are a storage buffer (bindings.glsl), loaded per access.
    uint triangle_count = frame.triangle_count;
    if (triangle_count == 0u) return false;  // no triangles, no nodes
    uint nodes_base = triangle_count * BVH_TRIANGLE_TEXELS;
    while (true) {
        uint ended = TRAVERSAL_DONE;
        while (true) {
            // A triangle step reads the triangle's three texels (and the next one's first, or
            // the first node's: always in the image), a node step the node's four.
            bool triangle_step = next_triangle < end_triangle;
            uint texel = triangle_step ? next_triangle * BVH_TRIANGLE_TEXELS : nodes_base + node_index * BVH_NODE_TEXELS;
            vec4 texel0 = bvh_texel(texel);
            vec4 texel1 = bvh_texel(texel + 1u);
            vec4 texel2 = bvh_texel(texel + 2u);
            vec4 texel3 = bvh_texel(texel + 3u);
            if (triangle_step) {
                float t;
                vec2 bary;
                uint i = next_triangle;
                bool closer = intersect_triangle(origin, dir, texel0.xyz, texel1.xyz, texel2.xyz, hit.t, t, bary);
                // (Not `!HAS_ALPHA || ...`: a spec-constant expression of its own is an
                // OpSpecConstantOp, which naga's SPIR-V reader does not take.)
                if (HAS_ALPHA && closer && !alpha_admits_hit(i, bary, origin, dir)) closer = false;
                if (closer) {
                    hit.t = t;
                    hit.triangle = i;
                    hit.barycentrics = bary;
                    found = true;
                    if (any_hit) return true;
                }
                next_triangle = i + 1u;
            } else {
                BvhNode node;
                node.left = bvh_child(texel0, texel1);
                node.right = bvh_child(texel2, texel3);
                t_left = intersect_aabb(origin, inv_dir, node.left.aabb_min, node.left.aabb_max, hit.t);
                t_right = intersect_aabb(origin, inv_dir, node.right.aabb_min, node.right.aabb_max, hit.t);
                left_index = node.left.index;
                left_count = node.left.count;
                right_index = node.right.index;
                right_count = node.right.count;
                // The hit leaves as one triangle range: sibling leaves are adjacent (src/scene/bvh.rs).
                bool left_leaf = t_left != RAY_T_MAX && left_count > 0u;
                bool right_leaf = t_right != RAY_T_MAX && right_count > 0u;
                next_triangle = left_leaf ? left_index : right_index;
                end_triangle = right_leaf ? right_index + right_count : (left_leaf ? left_index + left_count : next_triangle);
            }
            // The descent once the node's triangles, if any, are tested.
            if (next_triangle != end_triangle) continue;

            // Inner children still in front of the closest hit (a box entered at t >= hit.t
            // holds no nearer hit).
            bool left_inner = left_count == 0u && t_left < hit.t;
            bool right_inner = right_count == 0u && t_right < hit.t;
            if (left_inner && right_inner) {
                // Visit the nearer child first; the farther one waits on the stack.
                bool left_first = t_left <= t_right;
                node_index = left_first ? left_index : right_index;
                uint evicted = top3;
                top3 = top2;
                top2 = top1;
                top1 = top0;
                top0 = left_first ? right_index : left_index;
                if (held == 4) {
                    // The oldest register entry goes to the array.
                    pending = evicted;
                    ended = TRAVERSAL_SPILL;
                    break;
                }
                held += 1;
            } else if (left_inner) {
                node_index = left_index;
            } else if (right_inner) {
                node_index = right_index;
            } else {
                if (held == 0) {
                    ended = spilled > 0 ? TRAVERSAL_FILL : TRAVERSAL_DONE;
                    break;
                }
                node_index = top0;
                top0 = top1;
                top1 = top2;
                top2 = top3;
                held -= 1;
            }
        }
        if (ended == TRAVERSAL_DONE) break;
        if (ended == TRAVERSAL_SPILL) {
            // The BVH's depth bounds the stack (src/render/scene_data.rs refuses a deeper one).
            if (spilled < BVH_STACK_SIZE - 4) {
                stack[spilled] = pending;
                spilled += 1;
            }
        } else {
            // The pop from the array.
            spilled -= 1;
            node_index = stack[spilled];
        }
    }
    if (found) {
        uint texel = hit.triangle * BVH_TRIANGLE_TEXELS;
        hit.scale = triangle_scale(bvh_texel(texel).xyz, bvh_texel(texel + 1u).xyz, bvh_texel(texel + 2u).xyz);
    }
    return found;
}

// The hit point from its barycentrics rather than origin + t * dir: its error is then bounded
// by the triangle's vertex magnitudes (Hit.scale), however far the ray came from.
// The triangle accessors read the BVH image's copy of `triangles` (texels p0 | material,
// e1 | light_ref, e2 | 0): an image load is one vector load per lane on lavapipe, a
// storage-buffer load a loop over the lanes per component.
vec3 hit_position(Hit hit) {
    uint texel = hit.triangle * BVH_TRIANGLE_TEXELS;
    return bvh_texel(texel).xyz + hit.barycentrics.x * bvh_texel(texel + 1u).xyz + hit.barycentrics.y * bvh_texel(texel + 2u).xyz;
}

// Unnormalized geometric normal along the counter-clockwise winding.
vec3 triangle_normal(uint triangle) {
    uint texel = triangle * BVH_TRIANGLE_TEXELS;
    return cross(bvh_texel(texel + 1u).xyz, bvh_texel(texel + 2u).xyz);
}

uint triangle_material(uint triangle) { return floatBitsToUint(bvh_texel(triangle * BVH_TRIANGLE_TEXELS).w); }

// Light index + 1 of an emissive triangle, 0 otherwise.
uint triangle_light(uint triangle) { return floatBitsToUint(bvh_texel(triangle * BVH_TRIANGLE_TEXELS + 1u).w); }

#endif
