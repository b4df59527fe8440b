// Counter-based seeding + PCG32 (O'Neill 2014). A stream is seeded only from
// (user seed, iteration, pixel or photon index, purpose), so same seed + same device = same image.
#ifndef RNG_GLSL
#define RNG_GLSL

#define STREAM_CAMERA 0x3c6ef372u
#define STREAM_PHOTON 0xa54ff53au

// PCG-RXS-M-XS 32-bit hash (Jarque et al. 2020, "Hash Functions for GPU Rendering").
uint pcg_hash(uint v) {
    uint state = v * 747796405u + 2891336453u;
    uint word = ((state >> ((state >> 28u) + 4u)) ^ state) * 277803737u;
    return (word >> 22u) ^ word;
}

uint rng_seed(uint user_seed, uint iteration, uint index, uint stream) {
    return pcg_hash(index ^ pcg_hash(iteration ^ pcg_hash(user_seed ^ stream)));
}

// PCG32 step with a fixed odd increment; output by the RXS-M-XS permutation.
float rng_next(inout uint state) {
    state = state * 747796405u + 2891336453u;
    uint word = ((state >> ((state >> 28u) + 4u)) ^ state) * 277803737u;
    word = (word >> 22u) ^ word;
    return float(word >> 8u) * (1.0 / 16777216.0);  // [0, 1) with 24 bits
}

vec2 rng_next2(inout uint state) {
    float a = rng_next(state);
    return vec2(a, rng_next(state));
}

#endif
