//! Rust mirror of `shaders/lib/interface.glsl`, the single source of truth for every struct,
//! binding index and specialization constant the host shares with the shaders. Every type is
//! `#[repr(C)]` + bytemuck and uses only 4-component vectors, or a 3-component one with a scalar
//! after it (16 bytes together, as std430 and std140 place `vec3` + `float`), so they agree with C
//! layout; `tests/shader_interface.rs` reflects the SPIR-V with naga and checks offsets and strides.

use bytemuck::{Pod, Zeroable};

/// One child slot of a [`BvhNode`]: the child's bounds and what it is. `count == 0`: an inner
/// node, `index` is its [`BvhNode`]; otherwise a leaf, triangles `index .. index + count` of the
/// reordered list.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable, PartialEq)]
pub struct BvhChild {
    pub aabb_min: [f32; 3],
    pub index: u32,
    pub aabb_max: [f32; 3],
    pub count: u32,
}

/// One inner node of the binary BVH with both children's bounds in it (64 bytes), so a
/// traversal step is one node fetch (GLSL `BvhNode`: `left` is `children[0]`, `right` is
/// `children[1]`). Leaves are child slots, not nodes.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable, PartialEq)]
pub struct BvhNode {
    pub children: [BvhChild; 2],
}

// ---- descriptor set 0 bindings (shaders/lib/interface.glsl BINDING_*) ----
pub const BINDING_FRAME: u32 = 0;
pub const BINDING_TRIANGLES: u32 = 1;
pub const BINDING_BVH_TEXELS: u32 = 2;
pub const BINDING_MATERIALS: u32 = 3;
pub const BINDING_LIGHTS: u32 = 4;
pub const BINDING_VISIBLE_POINTS: u32 = 5;
pub const BINDING_PIXEL_STATS: u32 = 6;
pub const BINDING_DIRECT_ACCUM: u32 = 7;
pub const BINDING_GRID_COUNT: u32 = 8;
pub const BINDING_GRID_END: u32 = 9;
pub const BINDING_GRID_ENTRIES: u32 = 10;
pub const BINDING_SCAN_BLOCKS: u32 = 11;
pub const BINDING_COUNTERS: u32 = 12;
pub const BINDING_OUTPUT: u32 = 13;
pub const BINDING_ERROR_STATS: u32 = 14;
pub const BINDING_ERROR_OUTPUT: u32 = 15;
// lights
pub const BINDING_ENVIRONMENT_TEXELS: u32 = 16;
pub const BINDING_ENVIRONMENT_CDF: u32 = 17;
// ---- materials ----
pub const BINDING_TEXCOORDS: u32 = 18;
pub const BINDING_TEXTURE_ATLAS: u32 = 19;
// ---- photon gather ----
pub const BINDING_PHOTONS: u32 = 20;
// ---- shading normals ----
pub const BINDING_SHADING_NORMALS: u32 = 21;
// ---- texture coordinates, vertex colours, alpha ----
pub const BINDING_VERTEX_COLORS: u32 = 22;
// ---- normal maps ----
pub const BINDING_TANGENTS: u32 = 23;
// ---- several devices (src/render/device_split.rs) ----
pub const BINDING_PASS_SUMS: u32 = 24;
// ---- texel views over other bindings' buffers, for the passes' divergent reads ----
/// RGBA32UI storage texel buffer over [`BINDING_PHOTONS`]: [`PHOTON_TEXELS`] texels per
/// [`PhotonHit`], through which the passes write and read the photons.
pub const BINDING_PHOTON_TEXELS: u32 = 25;
/// RGBA32UI storage texel buffer over [`BINDING_GRID_ENTRIES`]: [`GRID_ENTRY_TEXELS`] texels per
/// [`GridEntry`].
pub const BINDING_GRID_ENTRY_TEXELS: u32 = 26;
/// RGBA32F storage texel buffer over [`BINDING_MATERIALS`]: [`MATERIAL_TEXELS`] per [`GpuMaterial`].
pub const BINDING_MATERIAL_TEXELS: u32 = 27;
/// RGBA32F storage texel buffer over [`BINDING_LIGHTS`]: [`LIGHT_TEXELS`] per [`GpuLight`].
pub const BINDING_LIGHT_TEXELS: u32 = 28;
/// R32UI storage texel buffer over [`BINDING_GRID_COUNT`].
pub const BINDING_GRID_COUNT_TEXELS: u32 = 29;
/// R32UI storage texel buffer over [`BINDING_GRID_END`].
pub const BINDING_GRID_END_TEXELS: u32 = 30;
/// R32UI storage texel buffer over [`BINDING_COUNTERS`]: the grid levels' words, which every
/// photon of photon_count and photon_scatter reads.
pub const BINDING_COUNTER_TEXELS: u32 = 31;
pub const BINDING_COUNT: u32 = 32;
/// Word of `Counters::max_radius_bits` in [`BINDING_COUNTER_TEXELS`].
pub const COUNTERS_MAX_RADIUS_WORD: u32 = 0;
/// First word of `Counters::grid_level_mask` in [`BINDING_COUNTER_TEXELS`].
pub const COUNTERS_GRID_LEVEL_MASK_WORD: u32 = 2;
const _: () = assert!(
    std::mem::offset_of!(Counters, max_radius_bits) == COUNTERS_MAX_RADIUS_WORD as usize * 4
        && std::mem::offset_of!(Counters, grid_level_mask)
            == COUNTERS_GRID_LEVEL_MASK_WORD as usize * 4
);
/// 16-byte texels of one [`GpuLight`].
pub const LIGHT_TEXELS: u32 = 8;
const _: () = assert!(std::mem::size_of::<GpuLight>() == LIGHT_TEXELS as usize * 16);
/// 16-byte texels of one [`GpuMaterial`].
pub const MATERIAL_TEXELS: u32 = 15;
const _: () = assert!(std::mem::size_of::<GpuMaterial>() == MATERIAL_TEXELS as usize * 16);

// ---- specialization constant ids (SPEC_*), in order ----
pub const SPEC_WORKGROUP_SIZE: u32 = 0;
// ---- modes and estimators ----
pub const SPEC_DIRECT_PHOTONS: u32 = 1;
pub const SPEC_KERNEL: u32 = 2;
pub const SPEC_ERROR_ESTIMATE: u32 = 3;
pub const SPEC_FIXED_HIT_POINTS: u32 = 4;
/// Photon-grid levels: 1, one level of cells above R_max; more, one level per two float exponents
/// of the radii (shaders/lib/grid.glsl).
pub const SPEC_GRID_LEVELS: u32 = 5;
// ---- lights ----
pub const SPEC_HAS_AREA_LIGHTS: u32 = 6;
pub const SPEC_HAS_POINT_LIGHTS: u32 = 7;
pub const SPEC_HAS_SPOT_LIGHTS: u32 = 8;
pub const SPEC_HAS_DIRECTIONAL_LIGHTS: u32 = 9;
pub const SPEC_ENVIRONMENT: u32 = 10;
// ---- camera ----
/// A thin lens is present (aperture_radius > 0).
pub const SPEC_HAS_LENS: u32 = 11;
// ---- materials ----
pub const SPEC_HAS_SPECULAR: u32 = 12;
pub const SPEC_HAS_GLOSSY: u32 = 13;
pub const SPEC_HAS_TEXTURES: u32 = 14;
/// Some dielectric has KHR_materials_volume absorption.
pub const SPEC_HAS_VOLUME: u32 = 15;
// ---- geometry: normals, alpha, vertex colours ----
pub const SPEC_HAS_SHADING_NORMALS: u32 = 16;
/// Some material has a normalTexture (the plan then turns shading normals and textures on too).
pub const SPEC_HAS_NORMAL_MAPS: u32 = 17;
/// Some material is alphaMode MASK or BLEND: every ray tests alpha (shaders/lib/alpha_test.glsl).
pub const SPEC_HAS_ALPHA: u32 = 18;
/// Some mesh has COLOR_0 ([`BINDING_VERTEX_COLORS`]).
pub const SPEC_HAS_VERTEX_COLORS: u32 = 19;
// ---- test shaders only: the routine of shaders/tests/sampling_test.comp ----
pub const SPEC_SAMPLING_ROUTINE: u32 = 20;

pub const KERNEL_BOX: u32 = 0;
pub const KERNEL_BIWEIGHT: u32 = 1;

pub const MATERIAL_LAMBERT: u32 = 0;
pub const MATERIAL_MIRROR: u32 = 1;
pub const MATERIAL_DIELECTRIC: u32 = 2;
pub const MATERIAL_METALLIC_ROUGHNESS: u32 = 3;
pub const MATERIAL_ROUGH_DIELECTRIC: u32 = 4;
/// A photon's flux stays within this many times its emitted value at glTF-BRDF bounces; the
/// fixed-point scale leaves the same factor of headroom in scenes with such materials.
pub const GLOSSY_FLUX_HEADROOM: u32 = 4;
/// Cap of the shading-normal cosine ratios photon paths and the gather apply
/// (shaders/lib/shading_normals.glsl); the fixed-point scale leaves this much more headroom (and
/// `GLOSSY_FLUX_HEADROOM` for the flux the adjoint correction may add) in scenes with them.
pub const SHADING_RATIO_MAX: u32 = 8;
pub const TEXTURE_WRAP_REPEAT: u32 = 0;
pub const TEXTURE_WRAP_CLAMP: u32 = 1;
pub const TEXTURE_WRAP_MIRROR: u32 = 2;
pub const TEXTURE_SRGB_BIT: u32 = 65536;
/// [`TextureSlot::wrap_srgb`] bit: the texture reads TEXCOORD_1.
pub const TEXTURE_SET1_BIT: u32 = 131072;
/// `GpuMaterial::alpha_mode`: glTF 2.0 `material.alphaMode`.
pub const ALPHA_MODE_OPAQUE: u32 = 0;
pub const ALPHA_MODE_MASK: u32 = 1;
pub const ALPHA_MODE_BLEND: u32 = 2;
pub const LIGHT_TRIANGLE: u32 = 0;
pub const LIGHT_POINT: u32 = 1;
// lights
pub const LIGHT_SPOT: u32 = 2;
pub const LIGHT_DIRECTIONAL: u32 = 3;
pub const LIGHT_ENVIRONMENT: u32 = 4;
pub const ENVIRONMENT_NONE: u32 = 0;
pub const ENVIRONMENT_CONSTANT: u32 = 1;
pub const ENVIRONMENT_MAP: u32 = 2;

/// Invocations per workgroup of grid_scan.
pub const SCAN_BLOCK: u32 = 256;
/// Consecutive counts each grid_scan invocation sums in turn.
pub const SCAN_ITEMS: u32 = 16;
/// Counts per grid_scan workgroup; hash cell counts are multiples of it.
pub const SCAN_TILE: u32 = SCAN_BLOCK * SCAN_ITEMS;
/// Words of `Counters::grid_level_mask`: one bit per level (shaders/lib/grid.glsl).
pub const GRID_LEVEL_WORDS: u32 = 8;
/// Sections of the photon pass its section-clock build times (`Counters::photon_section_cycles`).
pub const PHOTON_SECTIONS: u32 = 4;
/// A path's start: light choice and emission sampling.
pub const PHOTON_SECTION_EMISSION: u32 = 0;
/// trace_ray: BVH traversal and triangle tests.
pub const PHOTON_SECTION_TRAVERSAL: u32 = 1;
/// The hit's surface, scattering and roulette.
pub const PHOTON_SECTION_SHADING: u32 = 2;
/// store_photon.
pub const PHOTON_SECTION_DEPOSIT: u32 = 3;
/// The sections' names, by index.
pub const PHOTON_SECTION_NAMES: [&str; PHOTON_SECTIONS as usize] =
    ["emission", "traversal", "shading", "deposit"];

/// Photon grid entries hold the photon in their low `GRID_ENTRY_LEVEL_SHIFT` bits, its level above.
pub const GRID_ENTRY_LEVEL_SHIFT: u32 = 24;
/// The first words of [`Counters`], zeroed before every iteration.
pub const COUNTERS_PER_ITERATION: u32 = 10;
/// `PushConstants::phase` of photon_gather: the sums and the update at once (one device)...
pub const GATHER_SUMS_AND_UPDATE: u32 = 0;
/// ...or, with several devices, the sums into [`PassSums`] for the host to add across them...
pub const GATHER_SUMS_ONLY: u32 = 1;
/// ...then the update from the added sums.
pub const GATHER_UPDATE_FROM_SUMS: u32 = 2;
/// The largest `SPEC_GRID_LEVELS`: 1 is one photon-grid level of R_max cells, any more a level
/// per two float exponents of the radius (shaders/lib/grid.glsl).
pub const GRID_LEVELS_MAX: u32 = 8;
/// Entries of the traversal stack (shaders/lib/trace.glsl): BVHs up to depth 97 (obvhs gives a
/// 2M-triangle sphere depth 68). Its size changes no result, only what fits.
pub const BVH_STACK_SIZE: u32 = 96;
/// The BVH image (`BINDING_BVH_TEXELS`, RGBA32F) is `1 << BVH_TEXELS_ROW_SHIFT` texels wide and holds
/// the [`GpuTriangle`]s in BVH order (`BVH_TRIANGLE_TEXELS` texels each) followed by the
/// [`BvhNode`]s (`BVH_NODE_TEXELS` each), texel `i` at `(i % width, i / width)`.
pub const BVH_TEXELS_ROW_SHIFT: u32 = 12;
pub const BVH_TRIANGLE_TEXELS: u32 = 3;
pub const BVH_NODE_TEXELS: u32 = 4;
/// Width of the BVH image in texels.
pub const BVH_TEXELS_WIDTH: u32 = 1 << BVH_TEXELS_ROW_SHIFT;

/// The texels of the BVH image, row by row: every triangle, then every node, zero-padded to
/// whole rows of [`BVH_TEXELS_WIDTH`] (at least one row).
pub fn bvh_image_texels(triangles: &[GpuTriangle], nodes: &[BvhNode]) -> Vec<[f32; 4]> {
    let mut texels: Vec<[f32; 4]> = Vec::with_capacity(
        triangles.len() * BVH_TRIANGLE_TEXELS as usize + nodes.len() * BVH_NODE_TEXELS as usize,
    );
    texels.extend(bytemuck::cast_slice::<GpuTriangle, [f32; 4]>(triangles));
    texels.extend(bytemuck::cast_slice::<BvhNode, [f32; 4]>(nodes));
    let width = BVH_TEXELS_WIDTH as usize;
    texels.resize(texels.len().div_ceil(width).max(1) * width, [0.0; 4]);
    texels
}

/// A triangle in BVH order (GLSL `GpuTriangle`; 48 bytes, [`BVH_TRIANGLE_TEXELS`] texels).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct GpuTriangle {
    /// Vertex 0.
    pub p0: [f32; 3],
    pub material: u32,
    /// p1 - p0.
    pub e1: [f32; 3],
    /// Light index + 1 when emissive, else 0.
    pub light_ref: u32,
    /// p2 - p0.
    pub e2: [f32; 3],
    pub pad0: u32,
}

/// A texture of the atlas (GLSL `TextureSlot`); width 0: none.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable, PartialEq, Eq)]
pub struct TextureSlot {
    pub first_texel: u32,
    pub width: u32,
    /// Rows from the top (glTF uv (0, 0)).
    pub height: u32,
    /// `TEXTURE_*` bits: wrap modes, sRGB, TEXCOORD set.
    pub wrap_srgb: u32,
}

/// A material as the shaders read it (GLSL `GpuMaterial`; 240 bytes).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct GpuMaterial {
    /// Albedo, reflectance or tint.
    pub base_color: [f32; 3],
    /// `MATERIAL_*`.
    pub kind: u32,
    /// Emitted radiance.
    pub emission: [f32; 3],
    pub ior: f32,
    // ---- materials ----
    /// Perceptual roughness.
    pub roughness: f32,
    pub metallic: f32,
    pub pad0: f32,
    pub pad1: f32,
    pub base_color_texture: TextureSlot,
    pub metallic_roughness_texture: TextureSlot,
    pub emissive_texture: TextureSlot,
    // ---- texture coordinates, vertex colours, alpha ----
    /// baseColorFactor alpha.
    pub alpha_factor: f32,
    pub alpha_cutoff: f32,
    /// `ALPHA_MODE_*`.
    pub alpha_mode: u32,
    pub pad2: u32,
    /// KHR_texture_transform rows of each texture (xyz; identity without the extension).
    pub base_color_uv_u: [f32; 4],
    pub base_color_uv_v: [f32; 4],
    pub metallic_roughness_uv_u: [f32; 4],
    pub metallic_roughness_uv_v: [f32; 4],
    pub emissive_uv_u: [f32; 4],
    pub emissive_uv_v: [f32; 4],
    // ---- normal maps and volumes ----
    /// Linear tangent-space normal map (glTF 2.0 §3.9.3).
    pub normal_texture: TextureSlot,
    /// KHR_materials_volume absorption coefficient sigma_a (1/m), 0 without.
    pub absorption: [f32; 3],
    /// The normalTexture's scale.
    pub normal_scale: f32,
}

/// TEXCOORD_0 of a triangle's corners, BVH order (GLSL `GpuTriangleUv`).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct GpuTriangleUv {
    pub uv0_uv1: [f32; 4],
    pub uv2: [f32; 4],
}

/// COLOR_0 of a triangle's corners as linear RGBA, BVH order (GLSL `GpuTriangleColors`).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable, PartialEq)]
pub struct GpuTriangleColors {
    pub color0: [f32; 4],
    pub color1: [f32; 4],
    pub color2: [f32; 4],
}

/// NORMAL of a triangle's corners, BVH order (GLSL `GpuTriangleNormals`): each an octahedral
/// unit vector as two 16-bit snorms, x in the low half (`pack_normal` in src/render/scene_data/normal_packing.rs).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable, PartialEq, Eq)]
pub struct GpuTriangleNormals {
    pub normal0: u32,
    pub normal1: u32,
    pub normal2: u32,
}

/// TANGENT of a triangle's corners, BVH order (GLSL `GpuTriangleTangents`): octahedral unit
/// vectors like [`GpuTriangleNormals`]; bit k of `signs`: corner k's bitangent sign is -1.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable, PartialEq, Eq)]
pub struct GpuTriangleTangents {
    pub tangent0: u32,
    pub tangent1: u32,
    pub tangent2: u32,
    pub signs: u32,
}

/// One light of the list photons and NEE pick from (`GpuLight` in interface.glsl: each kind
/// reads the fields it names, the others are 0).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct GpuLight {
    /// Triangle vertex 0, point or spot position.
    pub position: [f32; 4],
    /// Triangle p1 - p0.
    pub edge1: [f32; 4],
    /// Triangle p2 - p0.
    pub edge2: [f32; 4],
    /// Spot: the cone's axis; directional: where its light goes (unit).
    pub direction: [f32; 4],
    /// Radiance (triangle, environment), intensity (point, spot) or illuminance (directional).
    pub emission: [f32; 4],
    /// `LIGHT_*`.
    pub kind: u32,
    /// Triangle: m^2.
    pub area: f32,
    /// Spot: cosine of the outer cone angle.
    pub cos_outer: f32,
    /// Spot: the falloff's scale and offset (KHR_lights_punctual).
    pub falloff_scale: f32,
    pub falloff_offset: f32,
    /// The power CDF below this light, 0.32 fixed point, and its interval's width.
    pub photon_cdf_start: u32,
    pub photon_pdf: f32,
    /// The same for NEE.
    pub nee_cdf_start: u32,
    pub nee_pdf: f32,
    pub pad0: u32,
    pub pad1: u32,
    pub pad2: u32,
}

/// A hit point as the camera pass leaves it (GLSL `VisiblePoint`; 96 bytes).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct VisiblePoint {
    pub position: [f32; 3],
    /// 1.0 when the camera path found a diffuse vertex, else 0.0.
    pub valid: f32,
    /// Geometric normal on the side of `w_o`.
    pub normal: [f32; 3],
    pub material: u32,
    /// Camera path throughput up to this vertex.
    pub beta: [f32; 3],
    /// The vertex's `Hit.scale` (ray epsilons).
    pub hit_scale: f32,
    /// Emission seen on the camera path (PPM).
    pub emitted: [f32; 3],
    /// The shading normal, packed (`pack_visible_point_normal`), else 0.
    pub shading_normal: u32,
    // ---- materials ----
    /// Direction to the previous vertex.
    pub w_o: [f32; 3],
    /// GGX alpha = roughness^2.
    pub alpha: f32,
    pub base_color: [f32; 3],
    pub metallic: f32,
}

/// A hit point's progressive statistics (GLSL `PixelStats`; 32 bytes, saved raw in checkpoints).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct PixelStats {
    /// Accumulated flux tau.
    pub tau: [f32; 3],
    /// R^2 (0 until the first hit).
    pub radius_sq: f32,
    /// C, the raw photon count, as 64 bits (see [`PixelStats::photon_count`]).
    pub photon_count_lo: u32,
    pub photon_count_hi: u32,
    pub pad0: u32,
    pub pad1: u32,
}

impl PixelStats {
    /// C, the raw photon count.
    pub fn photon_count(&self) -> u64 {
        u64::from(self.photon_count_lo) | u64::from(self.photon_count_hi) << 32
    }
}

#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct DirectAccum {
    pub sum: [f32; 4],
    pub compensation: [f32; 4],
    pub last: [f32; 4],
}

/// A hit point's error-estimation statistics (GLSL `ErrorStats`; 48 bytes, saved raw in
/// checkpoints).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct ErrorStats {
    /// Accumulated Laplacian flux.
    pub laplacian: [f32; 3],
    pub pad0: f32,
    // ---- Welford's mean and M2 of the per-pass estimates L_i and bias estimates B_i ----
    pub estimate_mean: f32,
    pub estimate_m2: f32,
    pub bias_mean: f32,
    pub bias_m2: f32,
    // ---- Fresnel-choice evidence of the camera paths ([`crate::stats::BranchEvidence`]) ----
    /// First branching vertex: the sum over passes of its less likely branch's probability.
    pub first_branch_exposure: f32,
    /// First branching vertex: the passes that drew it.
    pub first_branch_draws: f32,
    /// The same for the later branching vertices.
    pub later_branch_exposure: f32,
    pub later_branch_draws: f32,
}

/// One photon pass's gather at a hit point (lib/interface.glsl `PassSums`): M, then Phi and the
/// Laplacian sums as 64-bit fixed point, `[lo, hi]` words, added across devices with wrapping
/// 64-bit adds (exact in any order; the Laplacian's are two's complement).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct PassSums {
    pub photons: u32,
    pub pad0: u32,
    pub phi_r: [u32; 2],
    pub phi_g: [u32; 2],
    pub phi_b: [u32; 2],
    pub laplacian_r: [u32; 2],
    pub laplacian_g: [u32; 2],
    pub laplacian_b: [u32; 2],
    pub pad1: [u32; 2],
}

#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct Counters {
    pub max_radius_bits: u32,
    pub photons_stored: u32,
    pub grid_level_mask: [u32; GRID_LEVEL_WORDS as usize],
    pub photons_peak: u32,
    pub grid_entries_peak: u32,
    pub camera_rays: u32,
    pub photon_rays: u32,
    pub grid_entries: u32,
    pub camera_paths_cut: u32,
    pub photon_paths_cut: u32,
    pub photon_flux_cut_lo: u32,
    pub photon_flux_cut_hi: u32,
    pub camera_paths_done: u32,
    pub photon_paths_done: u32,
    pub grid_entries_scanned_lo: u32,
    pub grid_entries_scanned_hi: u32,
    pub gather_points_done: u32,
    pub pad0: u32,
    pub pad1: u32,
    /// The photon pass's subgroup clock cycles per section (`PHOTON_SECTION_*`), each as
    /// (lo, hi) words; written only by `shaders::PHOTON_PASS_SECTION_CLOCKS`.
    pub photon_section_cycles: [u32; 2 * PHOTON_SECTIONS as usize],
}

impl Counters {
    /// Cycles of photon-pass section `section` (`PHOTON_SECTION_*`).
    pub fn photon_section_cycles(&self, section: u32) -> u64 {
        let i = 2 * section as usize;
        let words = &self.photon_section_cycles;
        match (words.get(i), words.get(i + 1)) {
            (Some(&lo), Some(&hi)) => ((hi as u64) << 32) | lo as u64,
            _ => 0,
        }
    }
}

/// A photon stored by the photon pass for the gather (shaders/lib/interface.glsl `PhotonHit`).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct PhotonHit {
    pub position: [f32; 3],
    pub pad0: u32,
    pub direction: [f32; 3],
    pub flux_r: f32,
    pub flux_g: f32,
    pub flux_b: f32,
    pub pad1: u32,
    pub pad2: u32,
}

/// RGBA32UI texels of one [`PhotonHit`] in the view [`BINDING_PHOTON_TEXELS`].
pub const PHOTON_TEXELS: u32 = 3;
const _: () = assert!(std::mem::size_of::<PhotonHit>() == PHOTON_TEXELS as usize * 16);

/// One photon of a grid bucket (shaders/lib/interface.glsl `GridEntry`), a copy of the photon:
/// its position and the photon index with its level (`GRID_ENTRY_LEVEL_SHIFT`), then its
/// direction and flux.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct GridEntry {
    pub position: [f32; 3],
    pub photon_and_level: u32,
    pub direction: [f32; 3],
    pub flux_r: f32,
    pub flux_g: f32,
    pub flux_b: f32,
    pub pad0: u32,
    pub pad1: u32,
}

/// RGBA32UI texels of one [`GridEntry`] in the view [`BINDING_GRID_ENTRY_TEXELS`].
pub const GRID_ENTRY_TEXELS: u32 = 3;
const _: () = assert!(std::mem::size_of::<GridEntry>() == GRID_ENTRY_TEXELS as usize * 16);

/// Per-render constants, one named field each, grouped by topic as `FrameConstants` in
/// interface.glsl (vectors xyz with w 0, then scalars; 256 bytes).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct FrameConstants {
    // ---- camera ----
    pub camera_origin: [f32; 4],
    /// right * tan(xfov / 2).
    pub camera_right: [f32; 4],
    /// up * tan(yfov / 2).
    pub camera_up: [f32; 4],
    pub camera_forward: [f32; 4],
    /// Camera right (unit) * aperture radius (m).
    pub lens_right: [f32; 4],
    /// Camera up (unit) * aperture radius (m).
    pub lens_up: [f32; 4],
    // ---- lights ----
    pub scene_sphere_centre: [f32; 4],
    /// Constant environment radiance (rgb), 0 without one.
    pub environment_radiance: [f32; 4],
    // ---- camera, scalars ----
    pub focus_distance: f32,
    /// This iteration's shutter time (s).
    pub shutter_time: f32,
    /// A pixel's height seen from the camera (rad).
    pub pixel_angle: f32,
    pub seed: u32,
    // ---- lights, scalars ----
    pub scene_sphere_radius: f32,
    pub total_light_power: f32,
    pub light_count: u32,
    /// The environment's index in the light list.
    pub environment_light: u32,
    /// 0 without a map.
    pub environment_map_width: u32,
    pub environment_map_height: u32,
    // ---- image, hit points and paths ----
    pub width: u32,
    pub height: u32,
    pub pixel_count: u32,
    /// Pixels * K.
    pub hit_point_count: u32,
    /// K (1 in SPPM and PM).
    pub hit_points_per_pixel: u32,
    pub max_path_depth: u32,
    pub triangle_count: u32,
    // ---- photons, the grid and its buffers ----
    pub photons_per_pass: u32,
    /// `PhotonHit` slots.
    pub photon_capacity: u32,
    pub grid_entry_capacity: u32,
    /// A power of two.
    pub hash_cells: u32,
    pub flux_to_fixed: f32,
    pub fixed_to_flux: f32,
    // ---- radius and statistics ----
    /// Fixed initial radius; 0: from the pixel footprint.
    pub initial_radius: f32,
    pub initial_radius_pixels: f32,
    pub alpha: f32,
    /// k2 of the density kernel (error estimation).
    pub kernel_second_moment: f32,
    /// Photon paths one photon_pass invocation traces in turn (src/render/photon_pass.rs); the
    /// host sizes the dispatch from it, the shader strides by its invocation count.
    pub photon_paths_per_invocation: u32,
    /// Camera paths (hit points) one camera_pass invocation traces in turn
    /// (src/render/camera_pass.rs), as `photon_paths_per_invocation`.
    pub camera_paths_per_invocation: u32,
    pub pad_end0: u32,
    pub pad_end1: u32,
    pub pad_end2: u32,
}

#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct PushConstants {
    pub iteration: u32,
    pub phase: u32,
    pub emitted_lo: u32,
    pub emitted_hi: u32,
    pub iterations_done: u32,
    pub t_factor_bits: u32,
    /// Index of this dispatch's first invocation: a long pass runs as several dispatches
    /// (`Renderer::dispatch_in_chunks`), each invocation keeping the index it has in one.
    pub first_invocation: u32,
    /// Invocations of the whole pass, rounded up to workgroups (the photon pass's stride).
    pub invocation_count: u32,
}
