#version 460
// grid_scan: exclusive prefix sum of grid_count into grid_end, in three phases
// (push.phase; Blelloch 1990 two-level scan with Hillis-Steele inside a workgroup):
//   0: each workgroup scans SCAN_BLOCK * SCAN_ITEMS counts (each invocation SCAN_ITEMS in turn,
//      then one workgroup scan of their sums: lavapipe runs every barrier as a switch between
//      all of a workgroup's SIMD batches, so fewer rounds per count is what makes it cheap),
//      writes the exclusive scan and its block total;
//   1: one workgroup scans the block totals in place, SCAN_BLOCK at a time with a carry;
//   2: every element adds its block's offset.
// Reads/writes: grid_count (read), grid_end, scan_blocks; phase 1 adds the total to
// counters.grid_entries and grid_entries_peak.
// Dispatch: phases 0 and 2: hash_cells / (SCAN_BLOCK * SCAN_ITEMS) workgroups; phase 1: one.
// The workgroup size must be SCAN_BLOCK (the host sets it so for this pass).
#extension GL_GOOGLE_include_directive : require
#include "lib/bindings.glsl"

shared uint scratch[SCAN_BLOCK];

// Inclusive scan of `value` across the workgroup; returns this invocation's inclusive sum.
uint workgroup_inclusive_scan(uint value) {
    uint lane = gl_LocalInvocationID.x;
    scratch[lane] = value;
    barrier();
    for (uint offset = 1u; offset < SCAN_BLOCK; offset <<= 1u) {
        uint add = lane >= offset ? scratch[lane - offset] : 0u;
        barrier();
        scratch[lane] += add;
        barrier();
    }
    return scratch[lane];
}

void main() {
    uint lane = gl_LocalInvocationID.x;
    uint cells = frame.hash_cells;
    uint first = gl_GlobalInvocationID.x * SCAN_ITEMS;
    if (push.phase == 0u) {
        uint before[SCAN_ITEMS];
        uint sum = 0u;
        for (uint k = 0u; k < SCAN_ITEMS; ++k) {
            before[k] = sum;
            sum += first + k < cells ? grid_count[first + k] : 0u;
        }
        uint inclusive = workgroup_inclusive_scan(sum);
        uint offset = inclusive - sum;
        for (uint k = 0u; k < SCAN_ITEMS; ++k) {
            if (first + k < cells) grid_end[first + k] = offset + before[k];
        }
        if (lane == SCAN_BLOCK - 1u) scan_blocks[gl_WorkGroupID.x] = inclusive;
    } else if (push.phase == 1u) {
        uint blocks = (cells + SCAN_BLOCK * SCAN_ITEMS - 1u) / (SCAN_BLOCK * SCAN_ITEMS);
        uint carry = 0u;
        for (uint base = 0u; base < blocks; base += SCAN_BLOCK) {
            uint i = base + lane;
            uint value = i < blocks ? scan_blocks[i] : 0u;
            uint inclusive = workgroup_inclusive_scan(value);
            if (i < blocks) scan_blocks[i] = carry + inclusive - value;
            carry += scratch[SCAN_BLOCK - 1u];
            barrier();
        }
        // carry: the pass's photon-grid entries; past grid_entry_capacity photon_scatter stores none
        // and the host grows the buffer and runs the submission again.
        if (lane == 0u) {
            atomicMax(counters.grid_entries_peak, carry);
            atomicAdd(counters.grid_entries, carry);
        }
    } else {
        uint offset = scan_blocks[gl_WorkGroupID.x];
        for (uint k = 0u; k < SCAN_ITEMS; ++k) {
            if (first + k < cells) grid_end[first + k] += offset;
        }
    }
}
