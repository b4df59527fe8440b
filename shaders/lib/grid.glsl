// Spatial hash grid over visible points (pbrt-v3 SPPM style): a point of radius R is listed in
// every cell its bounding box touches, in one of GRID_LEVELS levels: at the deepest level whose
// cells are at least R, so in at most 27 cells of it. Level 0 has cells of edge R_max; level
// l >= 1 has cells of R_max / 4^(l+1). A photon looks up one bucket per occupied level and scans
// only points of about that level's cell size. One level of R_max cells (pbrt-v3 uses 2 R_max)
// lets a few far pixels with huge radii (a horizon) put the whole image into a few cells; the
// levels cost one bucket lookup more per occupied level. Level 0 spans radii down to R_max / 16
// (not R_max / 4), because one lookup costs more than scanning the extra points that span adds
// on the bundled scenes (`sppm bench --one-grid-level`).
#ifndef GRID_GLSL
#define GRID_GLSL

float grid_max_radius() {
    float r_max = uintBitsToFloat(counters.max_radius_bits);
    return r_max > 0.0 ? r_max : 1.0;
}

// Cell edge of `level` for the largest radius `r_max` (grid_max_radius(), read once per
// invocation): R_max, then R_max / 16, / 64, ...: exact power-of-two scalings, the same in
// every pass.
float grid_cell_size(float r_max, uint level) {
    return level == 0u ? r_max : ldexp(r_max, -2 * int(level + 1u));
}

// The level of a point of radius `radius`: the deepest whose cells are still at least `radius`.
uint grid_level(float r_max, float radius) {
    uint level = 0u;
    while (level + 1u < GRID_LEVELS && grid_cell_size(r_max, level + 1u) >= radius) ++level;
    return level;
}

ivec3 grid_cell(vec3 p, float cell_size) {
    // Cells are counted from the world origin, not the scene's bounds: p - bounds_min would
    // lose p's low bits when one vertex lies far away (a 1e7 m bound has a 1 m float spacing).
    vec3 c = floor(p / cell_size);
    return ivec3(clamp(c, vec3(-1e9), vec3(1e9)));
}

// Teschner et al. 2003 spatial hash, with the level as a fourth coordinate (level 0 hashes as
// the three-coordinate hash); hash_cells is a power of two.
uint grid_hash(ivec3 c, uint level) {
    uint h = (uint(c.x) * 73856093u) ^ (uint(c.y) * 19349663u) ^ (uint(c.z) * 83492791u) ^ (level * 2654435761u);
    return h & (frame.image.w - 1u);
}

// A grid entry: the hit point and, in the top bits, its level. Levels share the buckets, so a
// photon scanning level l's bucket takes only level-l entries (a point is in one level).
uint grid_entry(uint point, uint level) { return point | (level << GRID_LEVEL_SHIFT); }
uint grid_entry_point(uint entry) { return entry & ((1u << GRID_LEVEL_SHIFT) - 1u); }
uint grid_entry_level(uint entry) { return entry >> GRID_LEVEL_SHIFT; }

// The distinct hash buckets of `level` that a sphere (center, radius <= that level's cell)
// overlaps; returns their count.
uint grid_buckets(vec3 center, float radius, float r_max, uint level, out uint buckets[GRID_MAX_CELLS_PER_POINT]) {
    float cell_size = grid_cell_size(r_max, level);
    ivec3 lo = grid_cell(center - vec3(radius), cell_size);
    ivec3 hi = min(grid_cell(center + vec3(radius), cell_size), lo + ivec3(2));
    uint count = 0u;
    for (int z = lo.z; z <= hi.z; ++z)
    for (int y = lo.y; y <= hi.y; ++y)
    for (int x = lo.x; x <= hi.x; ++x) {
        uint h = grid_hash(ivec3(x, y, z), level);
        // Two cells may share a bucket: list the point there once, or a photon would count it twice.
        bool seen = false;
        for (uint i = 0u; i < count; ++i) seen = seen || buckets[i] == h;
        if (!seen) buckets[count++] = h;
    }
    return count;
}

#endif
