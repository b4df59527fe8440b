// Counter-based random numbers: draw k of a stream is pcg4d(index, iteration, seed ^ stream, k)
// (Jarzynski & Olano 2020, "Hash Functions for GPU Rendering"). Every stream is keyed by the
// whole tuple (no shared cycle, no overlapping windows between streams or iterations), and
// same seed + same device = same image.
#ifndef RNG_GLSL
#define RNG_GLSL

#define STREAM_CAMERA 0x3c6ef372u
#define STREAM_PHOTON 0xa54ff53au
#define STREAM_JITTER 0x510e527fu
#define STREAM_DIRECT 0x1f83d9abu  // direct_pass (PPM): NEE at the fixed hit points

uvec4 pcg4d(uvec4 v) {
    v = v * 1664525u + 1013904223u;
    v.x += v.y * v.w;
    v.y += v.z * v.x;
    v.z += v.x * v.y;
    v.w += v.y * v.z;
    v ^= v >> 16u;
    v.x += v.y * v.w;
    v.y += v.z * v.x;
    v.z += v.x * v.y;
    v.w += v.y * v.z;
    return v;
}

// A stream's state: (index, iteration, seed ^ stream, draw counter).
uvec4 rng_seed(uint user_seed, uint iteration, uint index, uint stream) {
    return uvec4(index, iteration, user_seed ^ stream, 0u);
}

// Next 32 random bits of the stream.
uint rng_next_bits(inout uvec4 state) {
    uint bits = pcg4d(state).x;
    state.w += 1u;
    return bits;
}

// Uniform in [0, 1) with 24 bits.
float rng_next(inout uvec4 state) {
    return float(rng_next_bits(state) >> 8u) * (1.0 / 16777216.0);
}

vec2 rng_next2(inout uvec4 state) {
    uvec4 bits = pcg4d(state);
    state.w += 1u;
    return vec2(bits.xy >> 8u) * (1.0 / 16777216.0);
}

#endif
