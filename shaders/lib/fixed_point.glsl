// Order-independent flux sums: 64-bit unsigned fixed point built from two 32-bit atomics
// (works without shaderBufferInt64Atomics or float atomics). The scale is chosen on the host
// from the scene's light power (`flux_to_fixed_scale`, src/render/scene_data/lights.rs, documents
// the headroom).
#ifndef FIXED_POINT_GLSL
#define FIXED_POINT_GLSL

// Splits a non-negative value already multiplied by the fixed-point scale into (lo, hi),
// rounding to nearest. Non-finite or negative input contributes nothing.
uvec2 to_fixed64(float scaled) {
    if (!(scaled > 0.0) || isinf(scaled)) return uvec2(0u);
    float hi = floor(scaled * (1.0 / 4294967296.0));
    float lo = min(scaled - hi * 4294967296.0 + 0.5, 4294967295.0);
    return uvec2(uint(lo), uint(hi));
}

// Signed variant: two's complement of the magnitude, so wrapping adds sum signed values.
uvec2 to_fixed64_signed(float scaled) {
    uvec2 v = to_fixed64(abs(scaled));
    if (scaled >= 0.0 || (v.x == 0u && v.y == 0u)) return v;
    uint lo = ~v.x + 1u;
    return uvec2(lo, ~v.y + (lo == 0u ? 1u : 0u));
}

float from_fixed64_signed(uint lo, uint hi, float fixed_to_flux) {
    if ((hi & 0x80000000u) == 0u) return (float(hi) * 4294967296.0 + float(lo)) * fixed_to_flux;
    uint neg_lo = ~lo + 1u;
    uint neg_hi = ~hi + (neg_lo == 0u ? 1u : 0u);
    return -(float(neg_hi) * 4294967296.0 + float(neg_lo)) * fixed_to_flux;
}

float from_fixed64(uint lo, uint hi, float fixed_to_flux) {
    return (float(hi) * 4294967296.0 + float(lo)) * fixed_to_flux;
}

#define ATOMIC_ADD_FIXED64(lo_ref, hi_ref, value)             \
    {                                                          \
        uvec2 v_ = (value);                                    \
        if (v_.x != 0u || v_.y != 0u) {                        \
            uint old_ = atomicAdd(lo_ref, v_.x);               \
            uint carry_ = (old_ + v_.x < old_) ? 1u : 0u;      \
            if (v_.y + carry_ != 0u) atomicAdd(hi_ref, v_.y + carry_); \
        }                                                      \
    }

#endif
