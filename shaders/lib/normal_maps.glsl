// Normal maps (glTF 2.0 §3.9.3, material.normalTexture): the texel, a tangent-space normal,
// perturbs the interpolated NORMAL in the frame of the interpolated TANGENT (or the MikkTSpace
// tangents src/scene/gltf_import/tangents.rs generates where the mesh has none). The result is
// the shading normal of lib/shading_normals.glsl: BSDFs work about it, the geometric normal
// still decides sides, leaks and ray offsets, and photon paths take the adjoint correction.
// Requires bindings.glsl, textures.glsl and unpack_triangle_normal (shading_normals.glsl).
// Only called when HAS_NORMAL_MAPS (which the host sets only with HAS_TEXTURES and
// HAS_SHADING_NORMALS).
#ifndef NORMAL_MAPS_GLSL
#define NORMAL_MAPS_GLSL

// `n` (the interpolated unit NORMAL of `triangle` at `barycentrics`, as the mesh gives it)
// perturbed by the triangle's material's normal map; `n` itself without one, or where the
// tangent frame or the mapped normal degenerates.
vec3 normal_mapped(uint triangle, vec2 barycentrics, vec3 n) {
    uint material = triangles[triangle].material;
    TextureSlot map = materials[material].normal_texture;
    if (map.width == 0u) return n;
    GpuTriangleTangents corners = triangle_tangents[triangle];
    vec3 b = vec3(1.0 - barycentrics.x - barycentrics.y, barycentrics);
    vec3 tangent = b.x * unpack_triangle_normal(corners.tangent0)
                 + b.y * unpack_triangle_normal(corners.tangent1)
                 + b.z * unpack_triangle_normal(corners.tangent2);
    // Corners' bitangent signs (+-1) interpolated; a triangle normally has one sign throughout.
    vec3 signs = vec3(((corners.signs & 1u) != 0u) ? -1.0 : 1.0,
                      ((corners.signs & 2u) != 0u) ? -1.0 : 1.0,
                      ((corners.signs & 4u) != 0u) ? -1.0 : 1.0);
    float handedness = dot(b, signs) >= 0.0 ? 1.0 : -1.0;
    // Gram-Schmidt: the tangent made orthogonal to the interpolated normal.
    tangent -= n * dot(n, tangent);
    float tangent_sq = dot(tangent, tangent);
    if (!(tangent_sq > 1e-12)) return n;
    tangent *= inversesqrt(tangent_sq);
    // glTF 2.0 §3.7.2.1: bitangent = cross(normal, tangent.xyz) * tangent.w.
    vec3 bitangent = cross(n, tangent) * handedness;
    // §3.9.3: scaledNormal = normalize((sample * 2 - 1) * vec3(scale, scale, 1)); the texel is
    // linear data, filtered like every other texture (sample_texture).
    float scale = materials[material].normal_scale;
    vec3 local = (sample_texture(map, triangle_uv(triangle, barycentrics)).xyz * 2.0 - 1.0) * vec3(scale, scale, 1.0);
    vec3 mapped = local.x * tangent + local.y * bitangent + local.z * n;
    float mapped_sq = dot(mapped, mapped);
    return mapped_sq > 1e-12 ? mapped * inversesqrt(mapped_sq) : n;
}

#endif
