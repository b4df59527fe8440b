// Descriptor set 0 as every pass sees it (one layout for all passes; see src/render/resources.rs).
#ifndef BINDINGS_GLSL
#define BINDINGS_GLSL
#include "interface.glsl"

// A storage buffer, not a uniform buffer: lavapipe (Mesa 22.3) inlines uniform-buffer values
// into the shader at every pipeline bind and keeps each such copy until the pipeline is destroyed
// (the camera pass grew the process by 650 KB an iteration; tests/memory_growth_device.rs).
layout(set = 0, binding = BINDING_FRAME, std430) readonly buffer FrameBlock { FrameConstants frame; };
layout(set = 0, binding = BINDING_TRIANGLES, std430) readonly buffer TriangleBuffer { GpuTriangle triangles[]; };
// Texel i at (i % 4096, i / 4096): the triangles (BVH_TRIANGLE_TEXELS each, the same 48 bytes as
// `triangles`) then the nodes (BVH_NODE_TEXELS each). Read with imageLoad in trace.glsl.
layout(set = 0, binding = BINDING_BVH_TEXELS, rgba32f) uniform readonly image2D bvh_texels;
layout(set = 0, binding = BINDING_MATERIALS, std430) readonly buffer MaterialBuffer { GpuMaterial materials[]; };
layout(set = 0, binding = BINDING_LIGHTS, std430) readonly buffer LightBuffer { GpuLight lights[]; };
layout(set = 0, binding = BINDING_VISIBLE_POINTS, std430) buffer VisiblePointBuffer { VisiblePoint visible_points[]; };
layout(set = 0, binding = BINDING_PIXEL_STATS, std430) buffer PixelStatsBuffer { PixelStats pixel_stats[]; };
layout(set = 0, binding = BINDING_DIRECT_ACCUM, std430) buffer DirectAccumBuffer { DirectAccum direct_accum[]; };
layout(set = 0, binding = BINDING_GRID_COUNT, std430) buffer GridCountBuffer { uint grid_count[]; };
layout(set = 0, binding = BINDING_GRID_END, std430) buffer GridEndBuffer { uint grid_end[]; };
// The grid entries: photon_scatter writes them here within maxStorageBufferRange; they are
// read through grid_entry_texels (below).
layout(set = 0, binding = BINDING_GRID_ENTRIES, std430) buffer GridEntryBuffer { GridEntry grid_entries[]; };
layout(set = 0, binding = BINDING_SCAN_BLOCKS, std430) buffer ScanBlockBuffer { uint scan_blocks[]; };
layout(set = 0, binding = BINDING_COUNTERS, std430) buffer CounterBuffer { Counters counters; };
layout(set = 0, binding = BINDING_OUTPUT, std430) buffer OutputBuffer { vec4 output_pixels[]; };
layout(set = 0, binding = BINDING_ERROR_STATS, std430) buffer ErrorStatsBuffer { ErrorStats error_stats[]; };
layout(set = 0, binding = BINDING_ERROR_OUTPUT, std430) buffer ErrorOutputBuffer { vec4 error_pixels[]; };
layout(set = 0, binding = BINDING_ENVIRONMENT_TEXELS, std430) readonly buffer EnvironmentTexelBuffer { vec4 environment_texels[]; };
layout(set = 0, binding = BINDING_ENVIRONMENT_CDF, std430) readonly buffer EnvironmentCdfBuffer { float environment_cdf[]; };

// ---- materials ----
layout(set = 0, binding = BINDING_TEXCOORDS, std430) readonly buffer TexcoordBuffer { GpuTriangleUv triangle_uvs[]; };
layout(set = 0, binding = BINDING_TEXTURE_ATLAS, std430) readonly buffer TextureAtlasBuffer { uint atlas_texels[]; };

// ---- photons: their layout; the passes reach them through photon_texels (below) only ----
layout(set = 0, binding = BINDING_PHOTONS, std430) buffer PhotonBuffer { PhotonHit photons[]; };

// ---- shading normals ----
layout(set = 0, binding = BINDING_SHADING_NORMALS, std430) readonly buffer ShadingNormalBuffer { GpuTriangleNormals triangle_normals[]; };

// ---- texture coordinates, vertex colours, alpha ----
layout(set = 0, binding = BINDING_VERTEX_COLORS, std430) readonly buffer VertexColorBuffer { GpuTriangleColors triangle_colors[]; };
// ---- normal maps ----
layout(set = 0, binding = BINDING_TANGENTS, std430) readonly buffer TangentBuffer { GpuTriangleTangents triangle_tangents[]; };
// Several devices: one pass's gather sums, added across the devices by the host.
layout(set = 0, binding = BINDING_PASS_SUMS, std430) buffer PassSumsBuffer { PassSums pass_sums[]; };
// The photons and the grid entries as texels of views over their buffers, which may be larger
// than maxStorageBufferRange (128 MiB on lavapipe, 2.8 million 48-byte entries): photon_pass
// writes the photons, photon_count reads their positions, photon_scatter the photons,
// photon_gather the grid entries. photon_scatter writes the grid entries through their storage
// buffer where it lies within that range: on lavapipe an image store costs more than a
// storage-buffer store (on cornell the scatter took 0.41 of the photon pass's time with image
// stores, 0.31 so; docs/performance.md).
layout(set = 0, binding = BINDING_PHOTON_TEXELS, rgba32ui) uniform uimageBuffer photon_texels;
layout(set = 0, binding = BINDING_GRID_ENTRY_TEXELS, rgba32ui) uniform uimageBuffer grid_entry_texels;
// The materials' first three texels (kind and colours, ior, roughness and metallic), read at
// every hit, through a texel view too.
layout(set = 0, binding = BINDING_MATERIAL_TEXELS, rgba32f) uniform readonly imageBuffer material_texels;
// The lights, read at every emission and NEE sample, through a texel view too (light_at).
layout(set = 0, binding = BINDING_LIGHT_TEXELS, rgba32f) uniform readonly imageBuffer light_texels;
// The photon grid's bucket counts and ends, as the gather reads them.
layout(set = 0, binding = BINDING_GRID_COUNT_TEXELS, r32ui) uniform readonly uimageBuffer grid_count_texels;
layout(set = 0, binding = BINDING_GRID_END_TEXELS, r32ui) uniform readonly uimageBuffer grid_end_texels;
// The counters' words, for the grid levels an earlier pass recorded (lib/grid.glsl).
layout(set = 0, binding = BINDING_COUNTER_TEXELS, r32ui) uniform readonly uimageBuffer counter_texels;

// Light `light` from its texels (the GpuLight layout, uints as float bits); the texel loads a
// caller does not use are dropped by the compiler.
GpuLight light_at(uint light) {
    int t = int(light * LIGHT_TEXELS);
    GpuLight l;
    l.position = imageLoad(light_texels, t);
    l.edge1 = imageLoad(light_texels, t + 1);
    l.edge2 = imageLoad(light_texels, t + 2);
    l.direction = imageLoad(light_texels, t + 3);
    l.emission = imageLoad(light_texels, t + 4);
    vec4 kind_cone = imageLoad(light_texels, t + 5);
    vec4 falloff_cdf = imageLoad(light_texels, t + 6);
    vec4 nee = imageLoad(light_texels, t + 7);
    l.kind = floatBitsToUint(kind_cone.x);
    l.area = kind_cone.y;
    l.cos_outer = kind_cone.z;
    l.falloff_scale = kind_cone.w;
    l.falloff_offset = falloff_cdf.x;
    l.photon_cdf_start = floatBitsToUint(falloff_cdf.y);
    l.photon_pdf = falloff_cdf.z;
    l.nee_cdf_start = floatBitsToUint(falloff_cdf.w);
    l.nee_pdf = nee.x;
    l.pad0 = 0u;
    l.pad1 = 0u;
    l.pad2 = 0u;
    return l;
}

layout(push_constant, std430) uniform PushBlock { PushConstants push; };

layout(constant_id = SPEC_DIRECT_PHOTONS) const bool DIRECT_PHOTONS = false;
layout(constant_id = SPEC_KERNEL) const uint KERNEL = KERNEL_BOX;
layout(constant_id = SPEC_ERROR_ESTIMATE) const bool ERROR_ESTIMATE = false;
layout(constant_id = SPEC_FIXED_HIT_POINTS) const bool FIXED_HIT_POINTS = false;
layout(constant_id = SPEC_GRID_LEVELS) const uint GRID_LEVELS = GRID_LEVELS_MAX;
layout(constant_id = SPEC_HAS_AREA_LIGHTS) const bool HAS_AREA_LIGHTS = true;
layout(constant_id = SPEC_HAS_POINT_LIGHTS) const bool HAS_POINT_LIGHTS = true;
layout(constant_id = SPEC_HAS_SPOT_LIGHTS) const bool HAS_SPOT_LIGHTS = true;
layout(constant_id = SPEC_HAS_DIRECTIONAL_LIGHTS) const bool HAS_DIRECTIONAL_LIGHTS = true;
layout(constant_id = SPEC_ENVIRONMENT) const uint ENVIRONMENT = ENVIRONMENT_CONSTANT;
layout(constant_id = SPEC_HAS_LENS) const bool HAS_LENS = false;
layout(constant_id = SPEC_HAS_SPECULAR) const bool HAS_SPECULAR = true;
layout(constant_id = SPEC_HAS_GLOSSY) const bool HAS_GLOSSY = true;
layout(constant_id = SPEC_HAS_TEXTURES) const bool HAS_TEXTURES = true;
layout(constant_id = SPEC_HAS_VOLUME) const bool HAS_VOLUME = true;
layout(constant_id = SPEC_HAS_SHADING_NORMALS) const bool HAS_SHADING_NORMALS = true;
layout(constant_id = SPEC_HAS_NORMAL_MAPS) const bool HAS_NORMAL_MAPS = true;
layout(constant_id = SPEC_HAS_ALPHA) const bool HAS_ALPHA = true;
layout(constant_id = SPEC_HAS_VERTEX_COLORS) const bool HAS_VERTEX_COLORS = true;

// Through a local so glslang emits a plain comparison, not an OpSpecConstantOp (which naga's
// SPIR-V reader cannot take); the driver folds it when it specializes the pipeline.
bool kernel_is_biweight() {
    uint kernel = KERNEL;
    return kernel == KERNEL_BIWEIGHT;
}

// The environment's kind, through locals like kernel_is_biweight().
bool has_environment() {
    uint environment = ENVIRONMENT;
    return environment != ENVIRONMENT_NONE;
}
bool environment_is_map() {
    uint environment = ENVIRONMENT;
    return environment == ENVIRONMENT_MAP;
}

layout(local_size_x_id = SPEC_WORKGROUP_SIZE) in;

#endif
