#version 460
// grid_count: first step of the hash-grid counting sort. Each visible point adds 1 to every
// distinct bucket of its level that its radius sphere overlaps (lib/grid.glsl).
// Reads: frame, visible_points, pixel_stats (R^2), counters.max_radius_bits.
// Writes: grid_count (zeroed by the host before), counters.grid_entries and grid_levels.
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
    for (uint i = 0u; i < count; ++i) atomicAdd(grid_count[buckets[i]], 1u);
    atomicAdd(counters.grid_entries, count);
    atomicOr(counters.grid_levels, 1u << level);
}
