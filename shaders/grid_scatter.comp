#version 460
// grid_scatter: last step of the counting sort. Each visible point claims a slot in every bucket
// of its level that it overlaps; grid_end starts as the exclusive scan and ends as each bucket's
// end, so bucket b holds grid_entries[grid_end[b] - grid_count[b] .. grid_end[b]].
// Reads: frame, visible_points, pixel_stats (R^2), counters.max_radius_bits, grid_count.
// Writes: grid_end, grid_entries.
// Dispatch: one invocation per hit point.
#extension GL_GOOGLE_include_directive : require
#include "lib/bindings.glsl"
#include "lib/grid.glsl"

void main() {
    uint point = gl_GlobalInvocationID.x;
    if (point >= frame.hit_points.x) return;
    if (visible_points[point].position_valid.w == 0.0) return;
    float radius = sqrt(pixel_stats[point].tau_radius_sq.a);
    uint buckets[GRID_MAX_CELLS_PER_POINT];
    float r_max = grid_max_radius();
    uint level = grid_level(r_max, radius);
    uint count = grid_buckets(visible_points[point].position_valid.xyz, radius, r_max, level, buckets);
    for (uint i = 0u; i < count; ++i) {
        uint slot = atomicAdd(grid_end[buckets[i]], 1u);
        grid_entries[slot] = grid_entry(point, level);
    }
}
