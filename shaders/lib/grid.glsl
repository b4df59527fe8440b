// Spatial hash grid over visible points (pbrt-v3 SPPM style): a point of radius R is listed in
// every cell its bounding box touches. The cell edge is R_max, so that is at most 27 cells; a
// photon then scans 1/8 of the points a 2 R_max cell (pbrt-v3's choice) would hold.
#ifndef GRID_GLSL
#define GRID_GLSL

float grid_cell_size() {
    float r_max = uintBitsToFloat(counters.max_radius_bits);
    return r_max > 0.0 ? r_max : 1.0;
}

ivec3 grid_cell(vec3 p, float cell_size) {
    // Cells are counted from the world origin, not the scene's bounds: p - bounds_min would
    // lose p's low bits when one vertex lies far away (a 1e7 m bound has a 1 m float spacing).
    vec3 c = floor(p / cell_size);
    return ivec3(clamp(c, vec3(-1e9), vec3(1e9)));
}

// Teschner et al. 2003 spatial hash; hash_cells is a power of two.
uint grid_hash(ivec3 c) {
    uint h = (uint(c.x) * 73856093u) ^ (uint(c.y) * 19349663u) ^ (uint(c.z) * 83492791u);
    return h & (frame.image.w - 1u);
}

// The distinct hash buckets a sphere (center, radius <= R_max) overlaps; returns their count.
uint grid_buckets(vec3 center, float radius, float cell_size, out uint buckets[GRID_MAX_CELLS_PER_POINT]) {
    ivec3 lo = grid_cell(center - vec3(radius), cell_size);
    ivec3 hi = min(grid_cell(center + vec3(radius), cell_size), lo + ivec3(2));
    uint count = 0u;
    for (int z = lo.z; z <= hi.z; ++z)
    for (int y = lo.y; y <= hi.y; ++y)
    for (int x = lo.x; x <= hi.x; ++x) {
        uint h = grid_hash(ivec3(x, y, z));
        // Two cells may share a bucket: list the point there once, or a photon would count it twice.
        bool seen = false;
        for (uint i = 0u; i < count; ++i) seen = seen || buckets[i] == h;
        if (!seen) buckets[count++] = h;
    }
    return count;
}

#endif
