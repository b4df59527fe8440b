// The host/shader contract: every struct, binding index, specialization id and push constant
// the host sees. `src/interface.rs` mirrors it with #[repr(C)] types, and
// tests/shader_interface.rs checks the two against the SPIR-V reflected by naga.
// Buffers hold only 4-component vectors, scalars, structs of them, and vec3s with a scalar right
// after (the two fill 16 bytes; no bare vec3), so std430 = C layout.
#ifndef INTERFACE_GLSL
#define INTERFACE_GLSL

// ---- descriptor set 0 bindings ----
#define BINDING_FRAME           0  // FrameConstants (read-only storage buffer; see bindings.glsl)
#define BINDING_TRIANGLES       1  // GpuTriangle[], in BVH order
#define BINDING_BVH_TEXELS      2  // rgba32f image2D: GpuTriangle[] in BVH order, then BvhNode[]
#define BINDING_MATERIALS       3  // GpuMaterial[]
#define BINDING_LIGHTS          4  // GpuLight[], with the power CDF for light selection
#define BINDING_VISIBLE_POINTS  5  // VisiblePoint[hit point], rewritten by every camera pass (PPM: once)
#define BINDING_PIXEL_STATS     6  // PixelStats[hit point]: N (as photon count C), R^2, tau
#define BINDING_DIRECT_ACCUM    7  // DirectAccum[hit point]: compensated sum of L_direct
#define BINDING_GRID_COUNT      8  // uint[hash_size]: photon grid entries per hash bucket
#define BINDING_GRID_END        9  // uint[hash_size]: exclusive scan, then bucket end after scatter
#define BINDING_GRID_ENTRIES   10  // GridEntry[grid_entry_capacity]: photons by bucket, with their positions
#define BINDING_SCAN_BLOCKS    11  // uint[hash_size / (SCAN_BLOCK * SCAN_ITEMS)]: per-workgroup sums of the scan
#define BINDING_COUNTERS       12  // Counters: grid levels, photons stored, ray counts, paths cut
#define BINDING_OUTPUT         13  // vec4[pixel]: resolved radiance (rgb), radius (a)
#define BINDING_ERROR_STATS    14  // ErrorStats[hit point] (only with error estimation)
#define BINDING_ERROR_OUTPUT   15  // vec4[pixel]: bias, noise bound, error bound, max(|bias| - its noise, 0)
// lights
#define BINDING_ENVIRONMENT_TEXELS 16  // vec4[width * height] of the environment map: rgb radiance
                                       // (times strength), a: pdf over the unit square (u, v)
#define BINDING_ENVIRONMENT_CDF    17  // float[height * width + height]: each row's CDF over its
                                       // columns, then the marginal CDF over rows (inclusive)
// ---- materials ----
#define BINDING_TEXCOORDS      18  // GpuTriangleUv[], BVH order (16 bytes when the scene has no textures)
#define BINDING_TEXTURE_ATLAS  19  // uint[]: every texture's RGBA8 texels, row by row (GpuMaterial.*_texture)
// ---- photon gather ----
#define BINDING_PHOTONS        20  // PhotonHit[photon_capacity]: the photon pass's deposits, in any order
// ---- shading normals ----
#define BINDING_SHADING_NORMALS 21  // GpuTriangleNormals[], BVH order (16 bytes when the scene has none)
// ---- texture coordinates, vertex colours, alpha ----
#define BINDING_VERTEX_COLORS  22  // GpuTriangleColors[], BVH order (16 bytes when no mesh has COLOR_0)
// ---- normal maps ----
#define BINDING_TANGENTS        23  // GpuTriangleTangents[], BVH order (16 bytes when no material has a normalTexture)
// ---- several devices (src/render/device_split.rs) ----
#define BINDING_PASS_SUMS       24  // PassSums[] per hit point (16 bytes on one device)
// ---- texel views over other bindings' buffers, for divergent reads (an image load is one vector load per lane on lavapipe,
// a storage-buffer load a loop over the lanes per component) ----
#define BINDING_PHOTON_TEXELS      25  // rgba32ui imageBuffer over BINDING_PHOTONS: PHOTON_TEXELS texels per PhotonHit
#define BINDING_GRID_ENTRY_TEXELS  26  // rgba32ui imageBuffer over BINDING_GRID_ENTRIES: GRID_ENTRY_TEXELS per GridEntry
#define BINDING_MATERIAL_TEXELS    27  // rgba32f imageBuffer over BINDING_MATERIALS: MATERIAL_TEXELS per GpuMaterial
#define BINDING_LIGHT_TEXELS       28  // rgba32f imageBuffer over BINDING_LIGHTS: LIGHT_TEXELS per GpuLight
#define BINDING_GRID_COUNT_TEXELS  29  // r32ui imageBuffer over BINDING_GRID_COUNT
#define BINDING_GRID_END_TEXELS    30  // r32ui imageBuffer over BINDING_GRID_END
#define BINDING_COUNTER_TEXELS     31  // r32ui imageBuffer over BINDING_COUNTERS (the grid levels' words)
#define BINDING_COUNT          32

// ---- specialization constants (DESIGN.md §4: only what the scene needs), ids in order ----
#define SPEC_WORKGROUP_SIZE          0  // local_size_x
// ---- modes and estimators ----
#define SPEC_DIRECT_PHOTONS          1  // 1: photons carry direct light too (--direct photons)
#define SPEC_KERNEL                  2  // density kernel: KERNEL_BOX or KERNEL_BIWEIGHT
#define SPEC_ERROR_ESTIMATE          3  // 1: accumulate the error-estimation statistics
#define SPEC_FIXED_HIT_POINTS        4  // 1: PPM, the camera pass runs once; direct_pass re-estimates L_direct
#define SPEC_GRID_LEVELS             5  // 1: one photon-grid level (R_max cells); more: a level per radius exponent (lib/grid.glsl)
// ---- lights ----
#define SPEC_HAS_AREA_LIGHTS         6  // emissive triangles present
#define SPEC_HAS_POINT_LIGHTS        7  // KHR_lights_punctual point lights present
#define SPEC_HAS_SPOT_LIGHTS         8  // KHR_lights_punctual spot lights present
#define SPEC_HAS_DIRECTIONAL_LIGHTS  9  // KHR_lights_punctual directional lights present
#define SPEC_ENVIRONMENT            10  // ENVIRONMENT_NONE, _CONSTANT or _MAP (scene extras)
// ---- camera ----
#define SPEC_HAS_LENS               11  // thin lens (aperture_radius > 0) present
// ---- materials ----
#define SPEC_HAS_SPECULAR           12  // mirror or dielectric materials present
#define SPEC_HAS_GLOSSY             13  // glTF reference BRDF or rough dielectric present
#define SPEC_HAS_TEXTURES           14  // any material samples a texture (TEXCOORD_0 + atlas)
#define SPEC_HAS_VOLUME             15  // some dielectric has KHR_materials_volume absorption
// ---- geometry: normals, alpha, vertex colours ----
#define SPEC_HAS_SHADING_NORMALS    16  // some triangle's NORMAL differs from its geometric normal
#define SPEC_HAS_NORMAL_MAPS        17  // some material has a normalTexture (implies SPEC_HAS_SHADING_NORMALS and _TEXTURES)
#define SPEC_HAS_ALPHA              18  // some material is alphaMode MASK or BLEND: every ray tests alpha (lib/alpha_test.glsl)
#define SPEC_HAS_VERTEX_COLORS      19  // some mesh has COLOR_0 (BINDING_VERTEX_COLORS)
// ---- test shaders only: which routine shaders/tests/sampling_test.comp runs ----
#define SPEC_SAMPLING_ROUTINE       20

// ---- enums ----
#define MATERIAL_LAMBERT    0u
#define MATERIAL_MIRROR     1u
#define MATERIAL_DIELECTRIC 2u
#define MATERIAL_METALLIC_ROUGHNESS 3u  // glTF 2.0 Appendix B reference BRDF (GGX, Schlick, mix)
#define MATERIAL_ROUGH_DIELECTRIC   4u  // Walter et al. 2007 GGX transmission

// A photon's flux may reach this many times its emitted value at glTF-BRDF bounces (one-sample
// weights f cos / pdf of the dielectric-base mix can exceed 1); the host widens the fixed-point
// headroom by the same factor in scenes with such materials.
#define GLOSSY_FLUX_HEADROOM 4u

// Shading normals (Veach 1997 §5.3): the cosine ratios |w.n_s| / |w.n_g| and |w.n_g| / |w.n_s|
// that photon paths and the density estimate apply (lib/shading_normals.glsl) are capped at this.
// A ratio grows without bound where w grazes one of the two planes; the cap keeps each photon's
// weight finite (it loses the excess, never adds). A photon's flux may then grow at a bounce, up
// to GLOSSY_FLUX_HEADROOM times its emitted value as at glTF-BRDF bounces, and the gather may
// weigh it by up to this: the host widens the fixed-point headroom by both factors.
#define SHADING_RATIO_MAX 8u

// TextureSlot.wrap_srgb bits: wrap mode per axis (bits 0-7: s, 8-15: t), bit 16: sRGB-encoded.
#define TEXTURE_WRAP_REPEAT 0u
#define TEXTURE_WRAP_CLAMP  1u
#define TEXTURE_WRAP_MIRROR 2u
#define TEXTURE_SRGB_BIT    65536u
#define TEXTURE_SET1_BIT    131072u  // bit 17: the texture reads TEXCOORD_1 (textureInfo.texCoord 1)

// GpuMaterial.alpha_mode: glTF 2.0 material.alphaMode.
#define ALPHA_MODE_OPAQUE 0u
#define ALPHA_MODE_MASK   1u
#define ALPHA_MODE_BLEND  2u

#define KERNEL_BOX      0u
#define KERNEL_BIWEIGHT 1u

#define LIGHT_TRIANGLE 0u
#define LIGHT_POINT    1u
// lights
#define LIGHT_SPOT        2u
#define LIGHT_DIRECTIONAL 3u
#define LIGHT_ENVIRONMENT 4u

#define ENVIRONMENT_NONE     0u
#define ENVIRONMENT_CONSTANT 1u
#define ENVIRONMENT_MAP      2u

#define SCAN_BLOCK 256u          // invocations per workgroup in grid_scan
#define SCAN_ITEMS 16u           // consecutive counts each grid_scan invocation sums in turn
#define GRID_LEVELS_MAX 8u       // the largest SPEC_GRID_LEVELS (any value above 1 means every level)
#define GRID_LEVEL_WORDS 8u      // Counters.grid_level_mask: one bit per grid level
#define PHOTON_SECTIONS 4u          // photon pass sections timed by its SECTION_CLOCKS build:
#define PHOTON_SECTION_EMISSION 0u   //   a path's start: light choice and emission sampling
#define PHOTON_SECTION_TRAVERSAL 1u  //   trace_ray: BVH traversal and triangle tests
#define PHOTON_SECTION_SHADING 2u    //   the hit's surface, scattering and roulette
#define PHOTON_SECTION_DEPOSIT 3u    //   store_photon
#define GRID_ENTRY_LEVEL_SHIFT 24u  // photon grid entries: photon in the low 24 bits, level above
#define COUNTERS_PER_ITERATION 10u  // the first words of Counters, zeroed before every iteration
// PushConstants.phase of photon_gather: the sums and the update at once (one device), or, with
// several devices, the sums into pass_sums for the host to add across them, then the update
// from the added sums.
#define GATHER_SUMS_AND_UPDATE 0u
#define GATHER_SUMS_ONLY 1u
#define GATHER_UPDATE_FROM_SUMS 2u
#define BVH_STACK_SIZE 96
#define BVH_TEXELS_ROW_SHIFT 12  // the BVH image is 1 << 12 = 4096 texels wide
#define BVH_TRIANGLE_TEXELS 3    // texels per GpuTriangle in the BVH image
#define BVH_NODE_TEXELS 4        // texels per BvhNode in the BVH image

// ---- structs ----
// A triangle in BVH order (48 bytes, three texels of the BVH image, whose w lanes hold the
// uints as float bits).
struct GpuTriangle {
    vec3 p0;         // vertex 0
    uint material;   // material index
    vec3 e1;         // p1 - p0
    uint light_ref;  // light index + 1 when emissive, else 0
    vec3 e2;         // p2 - p0
    uint pad0;       // 0
};

// One child slot of a BvhNode: the child's bounds and what it is (32 bytes, two texels of the
// BVH image, whose w lanes hold the uints as float bits). count 0: an inner node, index is its
// BvhNode; otherwise a leaf of triangles index .. index + count.
struct BvhChild {
    vec3 aabb_min;
    uint index;      // the child's BvhNode or first triangle
    vec3 aabb_max;
    uint count;      // triangles of the leaf, 0: inner node
};

// Inner node of the binary BVH with both children's bounds (64 bytes, four texels of the BVH
// image; src/scene/bvh.rs, where left and right are children[0] and children[1]). Node 0 is the
// root.
struct BvhNode {
    BvhChild left;
    BvhChild right;
};

// A texture of the atlas (16 bytes). Width 0: no texture.
struct TextureSlot {
    uint first_texel;  // of atlas_texels
    uint width;
    uint height;       // rows from the top, glTF uv (0, 0)
    uint wrap_srgb;    // TEXTURE_* bits: wrap modes, sRGB, TEXCOORD set
};

// A material (240 bytes, MATERIAL_TEXELS texels); each vec3 with a scalar after it fills 16 bytes.
#define MATERIAL_TEXELS 15
struct GpuMaterial {
    vec3 base_color;       // albedo / reflectance / tint
    uint kind;             // MATERIAL_*
    vec3 emission;         // emitted radiance (cd/m^2)
    float ior;             // index of refraction
    // ---- materials ----
    float roughness;       // perceptual roughness
    float metallic;
    float pad0;            // to a whole vec4
    float pad1;
    TextureSlot base_color_texture;          // sRGB, multiplies base_color
    TextureSlot metallic_roughness_texture;  // linear; G scales roughness, B scales metallic
    TextureSlot emissive_texture;            // sRGB, multiplies emission
    // ---- texture coordinates, vertex colours, alpha ----
    // glTF 2.0 alpha (ALPHA_MODE_* is OPAQUE for emissive materials, see lib/alpha_test.glsl).
    float alpha_factor;    // baseColorFactor.a
    float alpha_cutoff;    // alphaCutoff
    uint alpha_mode;       // ALPHA_MODE_*
    uint pad2;
    // KHR_texture_transform of each texture as the two rows of its 2x3 matrix T * R * S:
    // uv' = (dot(u_row.xyz, (u, v, 1)), dot(v_row.xyz, (u, v, 1))); w: 0. Identity without
    // the extension.
    vec4 base_color_uv_u;
    vec4 base_color_uv_v;
    vec4 metallic_roughness_uv_u;
    vec4 metallic_roughness_uv_v;
    vec4 emissive_uv_u;
    vec4 emissive_uv_v;
    // ---- normal maps and volumes ----
    TextureSlot normal_texture;  // linear; tangent-space normal (glTF 2.0 §3.9.3)
    vec3 absorption;       // KHR_materials_volume sigma_a (1/m), 0: none
    float normal_scale;    // normalTexture scale
};

// TEXCOORD_0 of a triangle's three corners (BVH order, like GpuTriangle). Where a material reads
// TEXCOORD_1, the buffer holds every triangle's TEXCOORD_0, then every triangle's TEXCOORD_1.
struct GpuTriangleUv {
    vec4 uv0_uv1;  // xy: corner 0; zw: corner 1
    vec4 uv2;      // xy: corner 2; zw: unused
};

// ---- shading normals ----
// NORMAL of a triangle's three corners (BVH order, like GpuTriangle), world space, each a unit
// vector in octahedral form as two 16-bit snorms (x in the low half; Cigolle et al. 2014). A
// triangle without NORMAL holds its geometric normal.
struct GpuTriangleNormals {
    uint normal0;
    uint normal1;
    uint normal2;
};

// ---- texture coordinates, vertex colours, alpha ----
// COLOR_0 of a triangle's three corners as linear RGBA (BVH order); white for a triangle of a
// mesh without COLOR_0.
struct GpuTriangleColors {
    vec4 color0;
    vec4 color1;
    vec4 color2;
};

// ---- normal maps ----
// TANGENT of a triangle's three corners (BVH order, like GpuTriangle), world space, each a unit
// vector in octahedral form as in GpuTriangleNormals; bit k of `signs` set: corner k's bitangent
// sign w is -1 (bitangent = cross(normal, tangent) * w, glTF 2.0 §3.7.2.1).
struct GpuTriangleTangents {
    uint tangent0;
    uint tangent1;
    uint tangent2;
    uint signs;
};

// One light of the list photons and NEE pick from; each kind reads the fields its comment names
// (the others are 0). 128 bytes, LIGHT_TEXELS texels (shaders read it with light_at).
#define LIGHT_TEXELS 8
struct GpuLight {
    vec4 position;            // xyz: triangle vertex 0, point or spot position
    vec4 edge1;               // xyz: triangle p1 - p0
    vec4 edge2;               // xyz: triangle p2 - p0
    vec4 direction;           // xyz: spot: the cone's axis; directional: where its light goes (unit)
    vec4 emission;            // rgb: radiance (cd/m^2; triangle, environment), intensity (cd; point,
                              // spot) or illuminance (lux; directional)
    uint kind;                // LIGHT_*
    float area;               // triangle: m^2
    float cos_outer;          // spot: cosine of the outer cone angle
    float falloff_scale;      // spot: spot_falloff's scale and offset (KHR_lights_punctual)
    float falloff_offset;
    // Selection by power (photons) and for NEE (power, or with a sun or sky half power, half
    // uniform): the CDF below this light in 0.32 fixed point, and that interval's width.
    uint photon_cdf_start;
    float photon_pdf;
    uint nee_cdf_start;
    float nee_pdf;
    uint pad0;                // to a whole vec4
    uint pad1;
    uint pad2;
};

// A hit point: the first diffuse or glossy vertex of its camera path (camera_pass.comp), what
// the gather and (PPM) direct_pass read at it. Each vec3 with a scalar after it fills 16 bytes.
struct VisiblePoint {
    vec3 position;         // world position
    float valid;           // 1.0 when the camera path found a diffuse vertex, else 0.0
    vec3 normal;           // geometric normal on the side of w_o
    uint material;         // the vertex's material index
    vec3 beta;             // camera path throughput up to this vertex
    float hit_scale;       // the vertex's Hit.scale (ray epsilons of direct_pass)
    vec3 emitted;          // emission seen on the camera path (PPM only: direct_pass re-adds it)
    uint shading_normal;   // the shading normal on the side of w_o (SPEC_HAS_SHADING_NORMALS;
                           // pack_visible_point_normal in lib/shading_normals.glsl), else 0
    // ---- materials: what the deposit needs for f_r(x, w_o, w_p), textures already applied ----
    vec3 w_o;              // direction to the previous vertex
    float alpha;           // GGX alpha = roughness^2
    vec3 base_color;       // base colour at x
    float metallic;
};

// A hit point's progressive statistics (Hachisuka & Jensen 2009), 32 bytes.
struct PixelStats {
    vec3 tau;              // accumulated flux tau
    float radius_sq;       // R^2 (0 until the first hit)
    uint photon_count_lo;  // C, the raw photon count, as 64 bits; N = alpha * C
    uint photon_count_hi;
    uint pad0;             // to a whole vec4
    uint pad1;
};

struct DirectAccum {
    vec4 sum;           // rgb: sum over iterations of L_direct
    vec4 compensation;  // rgb: Kahan compensation of `sum`
    vec4 last;          // rgb: this iteration's L_direct sample (for the per-pass estimate)
};

// Progressive error estimation (Hachisuka, Jarosz & Jensen 2010), per pixel: the Laplacian
// flux accumulated like tau, and Welford's running mean and M2 (Welford 1962) of the per-pass
// estimates L_i and of the per-pass bias estimates B_i (channel means; the number of passes is
// the iteration count).
struct ErrorStats {
    vec3 laplacian;               // accumulated Laplacian flux (scaled by R'^2/R^2 like tau)
    float pad0;
    // Welford's running statistics of the per-pass estimates
    float estimate_mean;          // mean of L_i
    float estimate_m2;            // M2 of L_i
    float bias_mean;              // mean of B_i
    float bias_m2;                // M2 of B_i
    // The camera paths' Fresnel choices (camera_pass.comp; SPPM, PM), at the first branching
    // vertex and at the later ones: the sum over passes of the probability of the less likely
    // branch (exposure), and the passes that drew it (draws).
    float first_branch_exposure;
    float first_branch_draws;
    float later_branch_exposure;
    float later_branch_draws;
};

// One photon pass's gather at a hit point as 64-bit fixed point (two's complement for the
// Laplacian), exact to add across devices in any order: M, then Phi and the Laplacian sums.
struct PassSums {
    uint photons;
    uint pad0;
    uvec2 phi_r, phi_g, phi_b;
    uvec2 laplacian_r, laplacian_g, laplacian_b;
    uvec2 pad1;
};

// Words of Counters read through BINDING_COUNTER_TEXELS.
#define COUNTERS_MAX_RADIUS_WORD 0
#define COUNTERS_GRID_LEVEL_MASK_WORD 2
struct Counters {
    // Zeroed before every iteration (COUNTERS_PER_ITERATION words):
    uint max_radius_bits;    // floatBitsToUint of the largest hit-point radius (one-level grid)
    uint photons_stored;     // photon hits of this pass; past photon_capacity counted, not stored
    uint grid_level_mask[GRID_LEVEL_WORDS];  // bit l % 32 of word l / 32: level l holds hit points
    // Zeroed once per submission:
    uint photons_peak;       // largest photons_stored of the submission's passes
    uint grid_entries_peak;  // largest photon-grid entry count of the submission's passes
    uint camera_rays;
    uint photon_rays;
    uint grid_entries;
    // Paths the --max-depth limit ended (trapped light, DESIGN.md §7 stability cases): camera
    // paths still on specular vertices, photon paths still carrying flux, and that flux's
    // channel mean in the Phi fixed point (FrameConstants.flux_to_fixed), 64 bits.
    uint camera_paths_cut;
    uint photon_paths_cut;
    uint photon_flux_cut_lo;
    uint photon_flux_cut_hi;
    // Paths that reached their end (any end): the host checks them against the paths
    // launched, so a device that stops shader loops early cannot drop light silently (Mesa's
    // llvmpipe ends any loop after 65535 iterations, nested loops included).
    uint camera_paths_done;
    uint photon_paths_done;
    // Grid entries the gathers read (the cost of the density estimation), 64 bits.
    uint grid_entries_scanned_lo;
    uint grid_entries_scanned_hi;
    // Hit points whose gather reached its end (like the paths done above).
    uint gather_points_done;
    uint pad0;
    uint pad1;
    // The photon pass's subgroup clock cycles per section (PHOTON_SECTION_*), summed over its
    // invocations, 64 bits each (lo, hi): only the SECTION_CLOCKS build of photon_pass.comp
    // writes them (sppm bench on a device with VK_KHR_shader_clock).
    uint photon_section_cycles[2 * PHOTON_SECTIONS];
};

// A photon stored where the photon pass met a diffuse or glossy surface (one per bounce), for
// the grid (photon_count.comp; photon_scatter.comp copies it into its grid entries). Written
// and read as PHOTON_TEXELS rgba32ui texels of BINDING_PHOTON_TEXELS, 48 bytes: an image access
// moves a lane's 16 bytes at once, where a storage-buffer access at a divergent index loops
// over the lanes once per component on lavapipe.
#define PHOTON_TEXELS 3
struct PhotonHit {
    vec3 position;       // hit point (world)
    uint pad0;           // the grid entry's level word in its copy (GridEntry)
    vec3 direction;      // w_p: unit direction toward where the photon came from
    float flux_r;        // Phi_p times the fixed-point scale (FrameConstants.flux_to_fixed)
    float flux_g;
    float flux_b;
    uint pad1;
    uint pad2;
};

// One photon of a grid bucket, a copy of its PhotonHit with the level word in the first texel
// (photon_scatter.comp writes them, the gather reads them as GRID_ENTRY_TEXELS rgba32ui texels
// of BINDING_GRID_ENTRY_TEXELS): the first texel, the position and the photon with its level
// (lib/grid.glsl grid_entry), serves the distance test; the other two, read only for a photon
// within the radius, lie next to it in the bucket rather than at a random place of the photon
// buffer.
#define GRID_ENTRY_TEXELS 3
struct GridEntry {
    vec3 position;
    uint photon_and_level;
    vec3 direction;        // PhotonHit's w_p
    float flux_r;          // PhotonHit's flux, fixed-point scale
    float flux_g;
    float flux_b;
    uint pad0;
    uint pad1;
};

// Per-render constants (per iteration: shutter_time, the capacities), one named field each,
// grouped by topic. Vectors first and 16-byte aligned (xyz used, w 0), then scalars; the size is a
// whole number of vec4s.
struct FrameConstants {
    // ---- camera (lib/camera.glsl) ----
    vec4 camera_origin;          // xyz: pinhole position
    vec4 camera_right;           // xyz: right * tan(xfov / 2)
    vec4 camera_up;              // xyz: up * tan(yfov / 2)
    vec4 camera_forward;         // xyz: viewing direction
    vec4 lens_right;             // xyz: camera right (unit) * aperture radius (m)
    vec4 lens_up;                // xyz: camera up (unit) * aperture radius (m)
    // ---- lights: the scene's bounding sphere (sun and environment emit from its disc) ----
    vec4 scene_sphere_centre;    // xyz: centre of the scene bounds' bounding sphere
    vec4 environment_radiance;   // rgb: constant environment radiance (cd/m^2), 0 without one
    // ---- camera, scalars ----
    float focus_distance;        // m (1 without a lens)
    float shutter_time;          // s: this iteration's (the host has posed the scene at it)
    float pixel_angle;           // rad: a pixel's height seen from the camera (initial radius)
    uint seed;                   // the user's seed: every RNG stream starts from it
    // ---- lights, scalars ----
    float scene_sphere_radius;   // of scene_sphere_centre's sphere
    float total_light_power;     // W: the sum the light CDF normalizes
    uint light_count;
    uint environment_light;      // the environment's index in the light list
    uint environment_map_width;  // texels; 0 without a map
    uint environment_map_height;
    // ---- image, hit points and paths ----
    uint width;
    uint height;
    uint pixel_count;
    // hit points are the unit of the statistics (SPPM, PM: one per pixel, its index the
    // pixel's; PPM: K per pixel, hit point p belongs to pixel p / K)
    uint hit_point_count;        // pixels * K
    uint hit_points_per_pixel;   // K
    uint max_path_depth;         // camera and photon paths
    uint triangle_count;
    // ---- photons, the grid and its buffers (the host grows them when a pass needs more) ----
    uint photons_per_pass;       // photon paths emitted per iteration
    uint photon_capacity;        // PhotonHit slots
    uint grid_entry_capacity;
    uint hash_cells;             // a power of two
    float flux_to_fixed;         // Phi to 64-bit fixed point (lib/fixed_point.glsl)
    float fixed_to_flux;         // its inverse
    // ---- radius and statistics ----
    float initial_radius;        // fixed initial radius; 0: from the pixel footprint
    float initial_radius_pixels; // the footprint's initial radius in pixel widths
    float alpha;                 // the progressive update's alpha
    float kernel_second_moment;  // k2 of the density kernel (error estimation)
    uint photon_paths_per_invocation;  // host only: the photon pass's invocation count (photon_pass.rs)
    uint camera_paths_per_invocation;  // host only: the camera pass's invocation count (camera_pass.rs)
    uint pad_end0;                     // to a whole vec4
    uint pad_end1;
    uint pad_end2;
};

struct PushConstants {
    uint iteration;       // 0-based iteration index (RNG stream)
    uint phase;           // grid_scan's phase; photon_gather's (GATHER_*)
    uint emitted_lo;      // N_e, photon paths emitted so far (64 bits), for resolve
    uint emitted_hi;
    uint iterations_done; // for resolve: L_direct / iterations
    uint t_factor_bits;   // for resolve: Student's t_{1-beta/2, i-1} (floatBitsToUint)
    uint first_invocation; // index of this dispatch's first invocation (a pass in chunks)
    uint invocation_count; // invocations of the whole pass, in whole workgroups
};

#endif
