#version 460
// photon_scatter: last step of the photon grid's counting sort. Each stored photon claims a
// slot in its bucket of every level that holds hit points; grid_end starts as the exclusive
// scan and ends as each bucket's end, so bucket b lists photons
// grid_entries[grid_end[b] - grid_count[b] .. grid_end[b]] (in no particular order: the gather's
// fixed-point sums do not depend on it), each entry a copy of the photon.
// Reads: frame, photon_texels (the photons), counters.photons_stored and grid_level_mask (or
//        max_radius_bits), grid_count.
// Writes: grid_end, grid_entries (the grid entries; none past grid_entry_capacity, the host
//         then runs the submission again with more room): through the storage buffer, or,
//         built with ENTRIES_PAST_STORAGE_RANGE for a buffer larger than maxStorageBufferRange,
//         through grid_entry_texels (bindings.glsl).
// Variant: ENTRIES_PAST_STORAGE_RANGE (build.rs), chosen by the host per dispatch.
// Dispatch: one invocation per photon the buffer can hold (photon_capacity).
#extension GL_GOOGLE_include_directive : require
#include "lib/bindings.glsl"
#include "lib/grid.glsl"

void main() {
    uint photon = gl_GlobalInvocationID.x;
    if (photon >= min(counters.photons_stored, frame.photon_capacity)) return;
    int first = int(photon * PHOTON_TEXELS);
    uvec4 position_texel = imageLoad(photon_texels, first);
    uvec4 direction_texel = imageLoad(photon_texels, first + 1);
    uvec4 flux_texel = imageLoad(photon_texels, first + 2);
    vec3 x = uintBitsToFloat(position_texel.xyz);
    uint capacity = frame.grid_entry_capacity;
    uint hash_cells = frame.hash_cells;
    uvec4 levels = grid_levels();
    uint level = grid_next_level(levels, GRID_NO_LEVEL);
    if (level == GRID_NO_LEVEL) return;
    do {
        uint slot = atomicAdd(grid_end[grid_bucket_of(x, level, hash_cells)], 1u);
        if (slot < capacity) {
            // The photon's texels, the level word in the first (GridEntry).
            uint entry = grid_entry(photon, level);
#ifdef ENTRIES_PAST_STORAGE_RANGE
            int texel = int(slot * GRID_ENTRY_TEXELS);
            imageStore(grid_entry_texels, texel, uvec4(position_texel.xyz, entry));
            imageStore(grid_entry_texels, texel + 1, direction_texel);
            imageStore(grid_entry_texels, texel + 2, flux_texel);
#else
            grid_entries[slot].position = uintBitsToFloat(position_texel.xyz);
            grid_entries[slot].photon_and_level = entry;
            grid_entries[slot].direction = uintBitsToFloat(direction_texel.xyz);
            grid_entries[slot].flux_r = uintBitsToFloat(direction_texel.w);
            grid_entries[slot].flux_g = uintBitsToFloat(flux_texel.x);
            grid_entries[slot].flux_b = uintBitsToFloat(flux_texel.y);
#endif
        }
        level = grid_next_level(levels, level);
    } while (level != GRID_NO_LEVEL);
}
