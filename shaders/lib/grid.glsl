// Spatial hash grid over the photons of one pass (the gather side of DESIGN.md §3 step 4, as in
// SmallVCM's hash grid and LuisaRender's megapm: photons are stored, sorted into cells, and each
// hit point sums the photons within its radius without atomics).
//
// Hit-point radii differ by orders of magnitude across an image (a horizon), so the grid has
// levels by radius: a hit point of radius R belongs to the level of R's float exponent
// (2^GRID_LEVEL_SPACING_LOG2 exponents per level), whose cells are a power of two above R (at
// most 4R), so its sphere touches at most 3 x 3 x 3 cells. Every photon is listed once in every
// level that holds a hit point (Counters.grid_level_mask); a hit point scans only its own level.
// With GRID_LEVELS = 1 every hit point takes the level of the largest radius (pbrt-v3's single
// grid of R_max cells; `sppm bench --one-grid-level`). Cell sizes are exact powers of two and cells
// count from the world origin, the same in every pass.
#ifndef GRID_GLSL
#define GRID_GLSL

// log2 of the float exponents a level spans: 1, two exponents per level (R < cell <= 4R).
// Against one exponent per level (R < cell <= 2R), interleaved medians of 3 `sppm bench` runs:
// 0.584 against 0.512 M photon paths/s on cornell, 0.354 against 0.303 M on cornell-spheres
// (fewer levels, so fewer grid entries per photon, outweigh the larger cells' extra scanning).
#define GRID_LEVEL_SPACING_LOG2 1u

// The level of radius `radius` (> 0): its biased float exponent, GRID_LEVEL_SPACING_LOG2 bits
// dropped. A level-l cell (grid_cell_size) is then larger than every radius of level l.
uint grid_level_of(float radius) {
    return (floatBitsToUint(max(radius, 1.17549435e-38)) >> 23u) >> GRID_LEVEL_SPACING_LOG2;
}

float grid_cell_size(uint level) {
    return ldexp(1.0, int((level + 1u) << GRID_LEVEL_SPACING_LOG2) - 127);
}

bool grid_one_level() {
    uint levels = GRID_LEVELS;
    return levels == 1u;
}

// Word `word` of the counters, as recorded by an earlier pass (the grid levels): through the
// counters' texel view, whose loads lavapipe does as vector loads, not a loop over the lanes.
uint recorded_counter(int word) { return imageLoad(counter_texels, word).x; }

// The level a hit point of radius `radius` scans (its own, or with one level that of R_max).
uint grid_level(float radius) {
    return grid_level_of(grid_one_level() ? uintBitsToFloat(recorded_counter(COUNTERS_MAX_RADIUS_WORD)) : radius);
}

// Records, in the camera (or direct) pass, that a hit point of radius `radius` exists.
void grid_note_radius(float radius) {
    if (grid_one_level()) {
        atomicMax(counters.max_radius_bits, floatBitsToUint(radius));
    } else {
        uint level = grid_level_of(radius);
        atomicOr(counters.grid_level_mask[level >> 5u], 1u << (level & 31u));
    }
}

// Word `word` of the set of levels that hold hit points (read once per invocation).
uint grid_level_word(uint word) {
    if (grid_one_level()) {
        uint r_max_bits = recorded_counter(COUNTERS_MAX_RADIUS_WORD);
        if (r_max_bits == 0u) return 0u;
        uint level = grid_level_of(uintBitsToFloat(r_max_bits));
        return (level >> 5u) == word ? 1u << (level & 31u) : 0u;
    }
    return recorded_counter(COUNTERS_GRID_LEVEL_MASK_WORD + int(word));
}

// The mask words that can hold a level: a finite radius has a biased exponent of at most 254.
#define GRID_USED_LEVEL_WORDS (((254u >> GRID_LEVEL_SPACING_LOG2) >> 5u) + 1u)

// The levels that hold hit points: their mask words (grid_level_word), read once, in a vector
// (a private array would be reached per lane on lavapipe). With two exponents a level, 4 words
// hold every level: grid_next_level reads those 4.
uvec4 grid_levels() {
    uvec4 words = uvec4(0u);
    for (uint w = 0u; w < GRID_USED_LEVEL_WORDS; ++w) words[w] = grid_level_word(w);
    return words;
}

const uint GRID_NO_LEVEL = 0xffffffffu;

// The lowest set bit of mask word `word` (its first level `lowest`) at `first` or above, else `next`.
uint grid_next_level_in_word(uint word, uint lowest, uint first, uint next) {
    uint above = first <= lowest ? 0xffffffffu : (first >= lowest + 32u ? 0u : 0xffffffffu << (first - lowest));
    uint bits = word & above;
    return bits != 0u ? lowest + uint(findLSB(bits)) : next;
}

// The first level above `level` that holds hit points (the first of all for GRID_NO_LEVEL), or
// GRID_NO_LEVEL: straight-line code, no loop of its own. photon_count and photon_scatter loop
// over the levels with it as `do { ... } while (level != GRID_NO_LEVEL)`, where a loop per mask
// word and one over its bits ran their atomics and stores in nine loops for the one level a
// scene mostly has: on lavapipe each loop costs even when no lane enters it. Interleaved on
// cornell: photon_count 15.1 -> 8.3 ms, photon_scatter 48.5 -> 28.6 ms (9.9 and 31.5 ms with
// the same loop testing its condition at the top).
uint grid_next_level(uvec4 words, uint level) {
    uint first = level + 1u;  // 0 after GRID_NO_LEVEL
    uint next = GRID_NO_LEVEL;
    next = grid_next_level_in_word(words.w, 96u, first, next);
    next = grid_next_level_in_word(words.z, 64u, first, next);
    next = grid_next_level_in_word(words.y, 32u, first, next);
    return grid_next_level_in_word(words.x, 0u, first, next);
}

// Whether any level holds hit points (the photon pass, once an invocation). Not from
// grid_levels: written so, the photon pass took 1.03 of its time on cornell (6 pairs, twice),
// though it runs once per 32 paths (presumably LLVM lays the whole pass out otherwise).
bool grid_any_level() {
    uint any = 0u;
    for (uint w = 0u; w < GRID_LEVEL_WORDS; ++w) any |= grid_level_word(w);
    return any != 0u;
}

ivec3 grid_cell(vec3 p, float cell_size) {
    // Cells are counted from the world origin, not the scene's bounds: p - bounds_min would
    // lose p's low bits when one vertex lies far away (a 1e7 m bound has a 1 m float spacing).
    // Times the reciprocal, the same bits as the quotient: cell sizes are powers of two, so
    // 1 / cell_size is exact, and a loop over one cell size pays its division once.
    vec3 c = floor(p * (1.0 / cell_size));
    return ivec3(clamp(c, vec3(-1e9), vec3(1e9)));
}

// Teschner et al. 2003 spatial hash of a row of cells along x (its y and z, and the level as a
// third coordinate).
uint grid_row_hash(ivec2 yz, uint level) {
    return (uint(yz.x) * 19349663u) ^ (uint(yz.y) * 83492791u) ^ (level * 2654435761u);
}

// The bucket of cell `c`: the cells of a row lie in consecutive buckets (modulo hash_cells,
// frame.hash_cells, a power of two), so that the gather reads a row's photons as one range.
uint grid_hash(ivec3 c, uint level, uint hash_cells) {
    return (grid_row_hash(c.yz, level) + uint(c.x)) & (hash_cells - 1u);
}

// The bucket of the level-`level` cell that holds point `x` (a photon's, in photon_count and
// photon_scatter).
uint grid_bucket_of(vec3 x, uint level, uint hash_cells) {
    return grid_hash(grid_cell(x, grid_cell_size(level)), level, hash_cells);
}

// The cells of `level` that a sphere (center, radius below that level's cell) overlaps: lo .. hi
// per axis, at most 3.
void grid_cell_range(vec3 center, float radius, float cell_size, out ivec3 lo, out ivec3 hi) {
    lo = grid_cell(center - vec3(radius), cell_size);
    hi = min(grid_cell(center + vec3(radius), cell_size), lo + ivec3(2));
}

// A grid entry: the photon and, in the top bits, the level it was listed for. Levels share the
// buckets, and every photon is listed in every level, so a hit point takes only its own
// level's entries (or it would count a photon twice where two levels' cells share a bucket).
uint grid_entry(uint photon, uint level) { return photon | (level << GRID_ENTRY_LEVEL_SHIFT); }
uint grid_entry_level(uint entry) { return entry >> GRID_ENTRY_LEVEL_SHIFT; }

// Only the position of a stored photon: the first of its texels (PhotonHit).
vec3 photon_position(uint index) {
    return uintBitsToFloat(imageLoad(photon_texels, int(index * PHOTON_TEXELS)).xyz);
}

#endif
