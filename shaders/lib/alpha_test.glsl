// Alpha coverage (glTF 2.0 §3.9.4, material.alphaMode): whether a ray meets a surface where it
// crosses it. MASK: where alpha >= alphaCutoff (a cut-out); BLEND: with probability alpha
// (stochastic transparency, Enderton et al. 2010), drawn from a hash of the ray and the triangle,
// so the same seed gives the same bits and each ray decides once per triangle; OPAQUE: always.
// alpha = baseColorFactor.a * baseColorTexture.a * COLOR_0.a. trace_ray calls it for every
// candidate hit, so camera, shadow (NEE) and photon rays all see the same holes.
// Requires bindings.glsl, rng.glsl, textures.glsl and vertex_colors.glsl. Only called when
// HAS_ALPHA.
#ifndef ALPHA_TEST_GLSL
#define ALPHA_TEST_GLSL

#define STREAM_ALPHA 0x9b05688cu  // stochastic transparency draws (rng.glsl's streams)

// alpha at barycentrics (b1, b2) of `triangle` with `material`.
float surface_alpha(uint material, uint triangle, vec2 barycentrics) {
    float alpha = materials[material].alpha_factor;
    if (HAS_TEXTURES) {
        TextureSlot texture = materials[material].base_color_texture;
        if (texture.width != 0u) {
            vec2 uv = texture_uv(texture, materials[material].base_color_uv_u, materials[material].base_color_uv_v, triangle, barycentrics);
            alpha *= sample_texture(texture, uv).a;
        }
    }
    if (HAS_VERTEX_COLORS) alpha *= vertex_color(triangle, barycentrics).a;
    return alpha;
}

// Uniform in [0, 1): the ray (origin and direction bits) and the triangle, keyed by the seed and
// the iteration (Jarzynski & Olano 2020's pcg4d, as rng.glsl), so a ray that repeats in another
// iteration (PPM's fixed hit points) draws anew.
float stochastic_alpha_draw(vec3 origin, vec3 dir, uint triangle) {
    uvec4 o = floatBitsToUint(vec4(origin, 0.0));
    uvec4 d = floatBitsToUint(vec4(dir, 0.0));
    uvec4 ray = pcg4d(uvec4(o.x ^ d.y, o.y ^ d.z, o.z ^ d.x, triangle));
    uvec4 bits = pcg4d(ray ^ uvec4(frame.seed, push.iteration, STREAM_ALPHA, 0u));
    return float(bits.x >> 8u) * (1.0 / 16777216.0);
}

// Whether the ray from `origin` along `dir` meets `triangle` at `barycentrics`.
bool alpha_admits_hit(uint triangle, vec2 barycentrics, vec3 origin, vec3 dir) {
    uint material = triangles[triangle].material;
    uint mode = materials[material].alpha_mode;
    if (mode == ALPHA_MODE_OPAQUE) return true;
    float alpha = surface_alpha(material, triangle, barycentrics);
    if (mode == ALPHA_MODE_MASK) return alpha >= materials[material].alpha_cutoff;
    return stochastic_alpha_draw(origin, dir, triangle) < alpha;
}

#endif
