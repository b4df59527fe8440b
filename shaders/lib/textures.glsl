// Texture lookups in the atlas (BINDING_TEXTURE_ATLAS: RGBA8 texels of every texture, one
// after the other) with bilinear filtering and the glTF sampler's wrap modes.
// Requires bindings.glsl. Only called when HAS_TEXTURES.
#ifndef TEXTURES_GLSL
#define TEXTURES_GLSL

// sRGB transfer function inverse (IEC 61966-2-1), per channel.
vec3 srgb_to_linear(vec3 c) {
    return mix(c * (1.0 / 12.92), pow((c + 0.055) * (1.0 / 1.055), vec3(2.4)), greaterThan(c, vec3(0.04045)));
}

// `u` reduced to one period of the wrap mode, so the texel arithmetic stays in small integers.
float wrap_reduce(float u, uint mode) {
    if (mode == TEXTURE_WRAP_CLAMP) return clamp(u, 0.0, 1.0);
    if (mode == TEXTURE_WRAP_MIRROR) return u - 2.0 * floor(u * 0.5);
    return u - floor(u);
}

// Texel index along one axis after wrapping (`i` within [-1, 2 size]).
int wrap_texel(int i, int size, uint mode) {
    if (mode == TEXTURE_WRAP_CLAMP) return clamp(i, 0, size - 1);
    if (mode == TEXTURE_WRAP_MIRROR) {
        int m = ((i % (2 * size)) + 2 * size) % (2 * size);
        return m < size ? m : 2 * size - 1 - m;
    }
    return ((i % size) + size) % size;
}

vec4 texture_texel(TextureSlot texture, int x, int y) {
    uint texel = texture.first_texel + uint(y) * texture.width + uint(x);
    vec4 c = unpackUnorm4x8(atlas_texels[texel]);
    if ((texture.wrap_srgb & TEXTURE_SRGB_BIT) != 0u) c.rgb = srgb_to_linear(c.rgb);
    return c;
}

// Bilinear lookup at glTF uv (origin at the image's top-left), filtered in linear space.
vec4 sample_texture(TextureSlot texture, vec2 uv) {
    int width = int(texture.width);
    int height = int(texture.height);
    uint wrap_s = texture.wrap_srgb & 255u;
    uint wrap_t = (texture.wrap_srgb >> 8u) & 255u;
    vec2 p = vec2(wrap_reduce(uv.x, wrap_s) * float(width), wrap_reduce(uv.y, wrap_t) * float(height)) - 0.5;
    vec2 p0 = floor(p);
    vec2 f = p - p0;
    int x0 = int(p0.x);
    int y0 = int(p0.y);
    int xa = wrap_texel(x0, width, wrap_s);
    int xb = wrap_texel(x0 + 1, width, wrap_s);
    int ya = wrap_texel(y0, height, wrap_t);
    int yb = wrap_texel(y0 + 1, height, wrap_t);
    vec4 top = mix(texture_texel(texture, xa, ya), texture_texel(texture, xb, ya), f.x);
    vec4 bottom = mix(texture_texel(texture, xa, yb), texture_texel(texture, xb, yb), f.x);
    return mix(top, bottom, f.y);
}

// TEXCOORD_0 at barycentrics (b1, b2) of `triangle` (BVH order).
vec2 triangle_uv(uint triangle, vec2 barycentrics) {
    GpuTriangleUv t = triangle_uvs[triangle];
    return t.uv0_uv1.xy * (1.0 - barycentrics.x - barycentrics.y) + t.uv0_uv1.zw * barycentrics.x + t.uv2.xy * barycentrics.y;
}

// The coordinates `texture` is looked up at: its TEXCOORD set (TEXTURE_SET1_BIT: TEXCOORD_1,
// stored after every triangle's TEXCOORD_0) through its KHR_texture_transform rows
// (GpuMaterial.*_uv_u, *_uv_v). The identity rows of a texture without the extension give the
// coordinates bit for bit (u * 1 + v * 0 + 0 is exact).
vec2 texture_uv(TextureSlot texture, vec4 uv_u, vec4 uv_v, uint triangle, vec2 barycentrics) {
    uint set_offset = (texture.wrap_srgb & TEXTURE_SET1_BIT) != 0u ? frame.triangle_count : 0u;
    vec3 uv1 = vec3(triangle_uv(triangle + set_offset, barycentrics), 1.0);
    return vec2(dot(uv_u.xyz, uv1), dot(uv_v.xyz, uv1));
}

#endif
