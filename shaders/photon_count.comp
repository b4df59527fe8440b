#version 460
// photon_count: first step of the photon grid's counting sort (lib/grid.glsl). Each stored
// photon adds 1 to its bucket in every level that holds hit points.
// Reads: frame, photons, counters.photons_stored and grid_level_mask (or max_radius_bits).
// Writes: grid_count (zeroed by the host before), counters.photons_peak.
// Dispatch: one invocation per photon the buffer can hold (photon_capacity).
#extension GL_GOOGLE_include_directive : require
#include "lib/bindings.glsl"
#include "lib/grid.glsl"

void main() {
    uint photon = gl_GlobalInvocationID.x;
    uint stored = counters.photons_stored;
    if (photon == 0u) atomicMax(counters.photons_peak, stored);
    if (photon >= min(stored, frame.photon_capacity)) return;
    vec3 x = photon_position(photon);
    uint hash_cells = frame.hash_cells;
    uvec4 levels = grid_levels();
    uint level = grid_next_level(levels, GRID_NO_LEVEL);
    if (level == GRID_NO_LEVEL) return;
    do {
        atomicAdd(grid_count[grid_bucket_of(x, level, hash_cells)], 1u);
        level = grid_next_level(levels, level);
    } while (level != GRID_NO_LEVEL);
}
