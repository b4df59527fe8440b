//! The host/shader contract, checked on the SPIR-V that build.rs embeds (CPU only, no GPU).
//!
//! `shaders/lib/interface.glsl` + `shaders/lib/bindings.glsl` are the source of truth and
//! `src/interface.rs` mirrors them. Here naga reflects every module in `sppm::shaders::ALL` (and
//! the test-only kernels of `TEST_SHADERS`, which use the same bindings) and the reflection is
//! compared with the Rust types (`size_of`, `offset_of!`) and constants:
//! binding numbers, address spaces, block element types, every member's name and offset, array
//! strides, specialization ids and the entry point. The `#define`s of interface.glsl are also read
//! as text and compared with the Rust constants of the same name.
//!
//! naga 31's SPIR-V front end does not read all of glslang's output (see `NAGA_SPV_IN_GAPS`), so
//! the interface is reflected from an interface-only copy of each module: the same words with the
//! function bodies and `OpSpecConstantOp`s removed (`interface_only`). Types, decorations, globals
//! and specialization constants are untouched by that, and the full modules naga can read are
//! checked to reflect the same interface.

use std::collections::{BTreeMap, BTreeSet};
use std::mem::{offset_of, size_of};

use naga::valid::{Capabilities, ValidationFlags, Validator};
use naga::{
    AddressSpace, ArraySize, Expression, Handle, ImageClass, ImageDimension, Module, ScalarKind,
    ShaderStage, StorageAccess, StorageFormat, Type, TypeInner, VectorSize,
};
use sppm::interface::*;

mod common;

use common::reflection::*;

// ---------------------------------------------------------------------------------------------
// Expected layouts, from the Rust side.

/// A GLSL struct as the Rust type that mirrors it: name, `size_of`, and per GLSL member
/// (GLSL name, Rust field, `offset_of!`).
struct Layout {
    rust_name: &'static str,
    size: usize,
    members: Vec<(&'static str, &'static str, usize)>,
}

/// `layout!(BvhChild { aabb_min, index, aabb_max, count })`: the GLSL struct `BvhChild` has
/// exactly those members, in that order, at the offsets of the same-named fields of
/// `sppm::interface::BvhChild`. `glsl_name = rust_field` pairs a GLSL member with a Rust field
/// of another name (same offset required).
macro_rules! layout {
    ($ty:ident { $($glsl:ident $(= $rust:ident)?),* $(,)? }) => {
        Layout {
            rust_name: stringify!($ty),
            size: size_of::<$ty>(),
            members: vec![$(layout!(@member $ty, $glsl $(, $rust)?)),*],
        }
    };
    (@member $ty:ident, $glsl:ident) => {
        (stringify!($glsl), stringify!($glsl), offset_of!($ty, $glsl))
    };
    (@member $ty:ident, $glsl:ident, $rust:ident) => {
        (stringify!($glsl), stringify!($rust), offset_of!($ty, $rust))
    };
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Space {
    Uniform,
    Storage,
    /// `layout(push_constant)`; naga 31 calls the address space `Immediate`.
    PushConstant,
    /// Images and samplers (naga's `Handle` address space).
    Image,
}

/// Element of a buffer that is not a struct: (GLSL type, host element size).
#[derive(Clone, Copy)]
enum Plain {
    Uint,
    Vec4,
    Float,
}

enum Content {
    /// `Block { Struct name[]; }`
    StructArray(Layout),
    /// `Block { uint name[]; }` / `Block { vec4 name[]; }`
    PlainArray(Plain),
    /// `Block { Struct name; }`
    Single(Layout),
    /// `layout(rgba32f) uniform readonly image2D name;` (the `block` field is the variable name).
    StorageImage,
    /// `layout(FORMAT) uniform readonly imageBuffer name;`, a view over another binding's buffer.
    TexelBuffer(StorageFormat),
    /// `layout(FORMAT) uniform imageBuffer name;`: a view the passes also write through.
    WritableTexelBuffer(StorageFormat),
}

struct Resource {
    /// Rust constant name, for messages.
    constant: &'static str,
    /// `None`: the push constant block.
    binding: Option<u32>,
    space: Space,
    /// GLSL block name (`TriangleBuffer`).
    block: &'static str,
    content: Content,
}

fn resource(
    constant: &'static str,
    binding: Option<u32>,
    space: Space,
    block: &'static str,
    content: Content,
) -> Resource {
    Resource {
        constant,
        binding,
        space,
        block,
        content,
    }
}

/// Every descriptor of set 0 and the push constant block, as the host sees them.
fn expected_resources() -> Vec<Resource> {
    use Content::*;
    use Space::*;
    vec![
        resource(
            "BINDING_FRAME",
            Some(BINDING_FRAME),
            Storage,
            "FrameBlock",
            Single(layout!(FrameConstants {
                // camera
                camera_origin,
                camera_right,
                camera_up,
                camera_forward,
                lens_right,
                lens_up,
                // lights
                scene_sphere_centre,
                environment_radiance,
                // camera, scalars
                focus_distance,
                shutter_time,
                pixel_angle,
                seed,
                // lights, scalars
                scene_sphere_radius,
                total_light_power,
                light_count,
                environment_light,
                environment_map_width,
                environment_map_height,
                // image, hit points and paths
                width,
                height,
                pixel_count,
                hit_point_count,
                hit_points_per_pixel,
                max_path_depth,
                triangle_count,
                // photons, the grid and its buffers
                photons_per_pass,
                photon_capacity,
                grid_entry_capacity,
                hash_cells,
                flux_to_fixed,
                fixed_to_flux,
                // radius and statistics
                initial_radius,
                initial_radius_pixels,
                alpha,
                kernel_second_moment,
                photon_paths_per_invocation,
                camera_paths_per_invocation,
                pad_end0,
                pad_end1,
                pad_end2,
            })),
        ),
        resource(
            "BINDING_TRIANGLES",
            Some(BINDING_TRIANGLES),
            Storage,
            "TriangleBuffer",
            StructArray(layout!(GpuTriangle {
                p0,
                material,
                e1,
                light_ref,
                e2,
                pad0,
            })),
        ),
        // Read-only RGBA32F image: the triangles then the nodes as texels (BVH_*_TEXELS;
        // `bvh_image_holds_triangles_then_nodes` checks the packing).
        resource(
            "BINDING_BVH_TEXELS",
            Some(BINDING_BVH_TEXELS),
            Image,
            "bvh_texels",
            StorageImage,
        ),
        resource(
            "BINDING_MATERIALS",
            Some(BINDING_MATERIALS),
            Storage,
            "MaterialBuffer",
            StructArray(layout!(GpuMaterial {
                base_color,
                kind,
                emission,
                ior,
                // materials
                roughness,
                metallic,
                pad0,
                pad1,
                base_color_texture,
                metallic_roughness_texture,
                emissive_texture,
                // texture coordinates, vertex colours, alpha
                alpha_factor,
                alpha_cutoff,
                alpha_mode,
                pad2,
                base_color_uv_u,
                base_color_uv_v,
                metallic_roughness_uv_u,
                metallic_roughness_uv_v,
                emissive_uv_u,
                emissive_uv_v,
                // normal maps and volumes
                normal_texture,
                absorption,
                normal_scale,
            })),
        ),
        resource(
            "BINDING_LIGHTS",
            Some(BINDING_LIGHTS),
            Storage,
            "LightBuffer",
            StructArray(layout!(GpuLight {
                position,
                edge1,
                edge2,
                direction,
                emission,
                kind,
                area,
                cos_outer,
                falloff_scale,
                falloff_offset,
                photon_cdf_start,
                photon_pdf,
                nee_cdf_start,
                nee_pdf,
                pad0,
                pad1,
                pad2,
            })),
        ),
        resource(
            "BINDING_VISIBLE_POINTS",
            Some(BINDING_VISIBLE_POINTS),
            Storage,
            "VisiblePointBuffer",
            StructArray(layout!(VisiblePoint {
                position,
                valid,
                normal,
                material,
                beta,
                hit_scale,
                emitted,
                shading_normal,
                // materials
                w_o,
                alpha,
                base_color,
                metallic,
            })),
        ),
        resource(
            "BINDING_PIXEL_STATS",
            Some(BINDING_PIXEL_STATS),
            Storage,
            "PixelStatsBuffer",
            StructArray(layout!(PixelStats {
                tau,
                radius_sq,
                photon_count_lo,
                photon_count_hi,
                pad0,
                pad1,
            })),
        ),
        resource(
            "BINDING_DIRECT_ACCUM",
            Some(BINDING_DIRECT_ACCUM),
            Storage,
            "DirectAccumBuffer",
            StructArray(layout!(DirectAccum {
                sum,
                compensation,
                last
            })),
        ),
        resource(
            "BINDING_GRID_COUNT",
            Some(BINDING_GRID_COUNT),
            Storage,
            "GridCountBuffer",
            PlainArray(Plain::Uint),
        ),
        resource(
            "BINDING_GRID_END",
            Some(BINDING_GRID_END),
            Storage,
            "GridEndBuffer",
            PlainArray(Plain::Uint),
        ),
        resource(
            "BINDING_GRID_ENTRIES",
            Some(BINDING_GRID_ENTRIES),
            Storage,
            "GridEntryBuffer",
            StructArray(layout!(GridEntry {
                position,
                photon_and_level,
                direction,
                flux_r,
                flux_g,
                flux_b,
                pad0,
                pad1
            })),
        ),
        resource(
            "BINDING_SCAN_BLOCKS",
            Some(BINDING_SCAN_BLOCKS),
            Storage,
            "ScanBlockBuffer",
            PlainArray(Plain::Uint),
        ),
        resource(
            "BINDING_COUNTERS",
            Some(BINDING_COUNTERS),
            Storage,
            "CounterBuffer",
            Single(layout!(Counters {
                max_radius_bits,
                photons_stored,
                grid_level_mask,
                photons_peak,
                grid_entries_peak,
                camera_rays,
                photon_rays,
                grid_entries,
                camera_paths_cut,
                photon_paths_cut,
                photon_flux_cut_lo,
                photon_flux_cut_hi,
                camera_paths_done,
                photon_paths_done,
                grid_entries_scanned_lo,
                grid_entries_scanned_hi,
                gather_points_done,
                pad0,
                pad1,
                photon_section_cycles
            })),
        ),
        resource(
            "BINDING_OUTPUT",
            Some(BINDING_OUTPUT),
            Storage,
            "OutputBuffer",
            PlainArray(Plain::Vec4),
        ),
        resource(
            "BINDING_ERROR_STATS",
            Some(BINDING_ERROR_STATS),
            Storage,
            "ErrorStatsBuffer",
            StructArray(layout!(ErrorStats {
                laplacian,
                pad0,
                // Welford's statistics
                estimate_mean,
                estimate_m2,
                bias_mean,
                bias_m2,
                // branch evidence
                first_branch_exposure,
                first_branch_draws,
                later_branch_exposure,
                later_branch_draws,
            })),
        ),
        resource(
            "BINDING_ERROR_OUTPUT",
            Some(BINDING_ERROR_OUTPUT),
            Storage,
            "ErrorOutputBuffer",
            PlainArray(Plain::Vec4),
        ),
        // lights
        resource(
            "BINDING_ENVIRONMENT_TEXELS",
            Some(BINDING_ENVIRONMENT_TEXELS),
            Storage,
            "EnvironmentTexelBuffer",
            PlainArray(Plain::Vec4),
        ),
        resource(
            "BINDING_ENVIRONMENT_CDF",
            Some(BINDING_ENVIRONMENT_CDF),
            Storage,
            "EnvironmentCdfBuffer",
            PlainArray(Plain::Float),
        ),
        // ---- materials ----
        resource(
            "BINDING_TEXCOORDS",
            Some(BINDING_TEXCOORDS),
            Storage,
            "TexcoordBuffer",
            StructArray(layout!(GpuTriangleUv { uv0_uv1, uv2 })),
        ),
        resource(
            "BINDING_TEXTURE_ATLAS",
            Some(BINDING_TEXTURE_ATLAS),
            Storage,
            "TextureAtlasBuffer",
            PlainArray(Plain::Uint),
        ),
        resource(
            "BINDING_PHOTONS",
            Some(BINDING_PHOTONS),
            Storage,
            "PhotonBuffer",
            StructArray(layout!(PhotonHit {
                position,
                pad0,
                direction,
                flux_r,
                flux_g,
                flux_b,
                pad1,
                pad2
            })),
        ),
        // ---- shading normals ----
        resource(
            "BINDING_SHADING_NORMALS",
            Some(BINDING_SHADING_NORMALS),
            Storage,
            "ShadingNormalBuffer",
            StructArray(layout!(GpuTriangleNormals {
                normal0,
                normal1,
                normal2
            })),
        ),
        // ---- texture coordinates, vertex colours, alpha ----
        resource(
            "BINDING_VERTEX_COLORS",
            Some(BINDING_VERTEX_COLORS),
            Storage,
            "VertexColorBuffer",
            StructArray(layout!(GpuTriangleColors {
                color0,
                color1,
                color2
            })),
        ),
        // ---- normal maps ----
        resource(
            "BINDING_TANGENTS",
            Some(BINDING_TANGENTS),
            Storage,
            "TangentBuffer",
            StructArray(layout!(GpuTriangleTangents {
                tangent0,
                tangent1,
                tangent2,
                signs
            })),
        ),
        // ---- several devices ----
        resource(
            "BINDING_PASS_SUMS",
            Some(BINDING_PASS_SUMS),
            Storage,
            "PassSumsBuffer",
            StructArray(layout!(PassSums {
                photons,
                pad0,
                phi_r,
                phi_g,
                phi_b,
                laplacian_r,
                laplacian_g,
                laplacian_b,
                pad1
            })),
        ),
        // ---- texel views over the photons, grid entries and materials (resources.rs TEXEL_VIEWS) ----
        resource(
            "BINDING_PHOTON_TEXELS",
            Some(BINDING_PHOTON_TEXELS),
            Image,
            "photon_texels",
            WritableTexelBuffer(StorageFormat::Rgba32Uint),
        ),
        resource(
            "BINDING_GRID_ENTRY_TEXELS",
            Some(BINDING_GRID_ENTRY_TEXELS),
            Image,
            "grid_entry_texels",
            WritableTexelBuffer(StorageFormat::Rgba32Uint),
        ),
        resource(
            "BINDING_MATERIAL_TEXELS",
            Some(BINDING_MATERIAL_TEXELS),
            Image,
            "material_texels",
            TexelBuffer(StorageFormat::Rgba32Float),
        ),
        resource(
            "BINDING_LIGHT_TEXELS",
            Some(BINDING_LIGHT_TEXELS),
            Image,
            "light_texels",
            TexelBuffer(StorageFormat::Rgba32Float),
        ),
        resource(
            "BINDING_GRID_COUNT_TEXELS",
            Some(BINDING_GRID_COUNT_TEXELS),
            Image,
            "grid_count_texels",
            TexelBuffer(StorageFormat::R32Uint),
        ),
        resource(
            "BINDING_GRID_END_TEXELS",
            Some(BINDING_GRID_END_TEXELS),
            Image,
            "grid_end_texels",
            TexelBuffer(StorageFormat::R32Uint),
        ),
        resource(
            "BINDING_COUNTER_TEXELS",
            Some(BINDING_COUNTER_TEXELS),
            Image,
            "counter_texels",
            TexelBuffer(StorageFormat::R32Uint),
        ),
        resource(
            "push constants",
            None,
            PushConstant,
            "PushBlock",
            Single(layout!(PushConstants {
                iteration,
                phase,
                emitted_lo,
                emitted_hi,
                iterations_done,
                t_factor_bits,
                first_invocation,
                invocation_count
            })),
        ),
    ]
}

/// GLSL `BvhNode` (four texels of the BVH image, read child by child in trace.glsl's
/// `bvh_node`): `left` and `right` are the Rust struct's `children[0]` and `children[1]`.
fn bvh_node_layout() -> Layout {
    let slot = |i: usize| offset_of!(BvhNode, children) + i * size_of::<BvhChild>();
    Layout {
        rust_name: "BvhNode",
        size: size_of::<BvhNode>(),
        members: vec![
            ("left", "children[0]", slot(0)),
            ("right", "children[1]", slot(1)),
        ],
    }
}

/// GLSL specialization constant name -> Rust `SPEC_*` id. `local_size_x_id` has no name.
const NAMED_SPEC_CONSTANTS: &[(&str, u32)] = &[
    ("DIRECT_PHOTONS", SPEC_DIRECT_PHOTONS),
    ("KERNEL", SPEC_KERNEL),
    ("ERROR_ESTIMATE", SPEC_ERROR_ESTIMATE),
    ("FIXED_HIT_POINTS", SPEC_FIXED_HIT_POINTS),
    ("GRID_LEVELS", SPEC_GRID_LEVELS),
    ("HAS_AREA_LIGHTS", SPEC_HAS_AREA_LIGHTS),
    ("HAS_POINT_LIGHTS", SPEC_HAS_POINT_LIGHTS),
    ("HAS_SPOT_LIGHTS", SPEC_HAS_SPOT_LIGHTS),
    ("HAS_DIRECTIONAL_LIGHTS", SPEC_HAS_DIRECTIONAL_LIGHTS),
    ("ENVIRONMENT", SPEC_ENVIRONMENT),
    ("HAS_LENS", SPEC_HAS_LENS),
    ("HAS_SPECULAR", SPEC_HAS_SPECULAR),
    ("HAS_GLOSSY", SPEC_HAS_GLOSSY),
    ("HAS_TEXTURES", SPEC_HAS_TEXTURES),
    ("HAS_VOLUME", SPEC_HAS_VOLUME),
    ("HAS_SHADING_NORMALS", SPEC_HAS_SHADING_NORMALS),
    ("HAS_NORMAL_MAPS", SPEC_HAS_NORMAL_MAPS),
    ("HAS_ALPHA", SPEC_HAS_ALPHA),
    ("HAS_VERTEX_COLORS", SPEC_HAS_VERTEX_COLORS),
    ("SAMPLING_ROUTINE", SPEC_SAMPLING_ROUTINE),
];

/// Every `#define NAME <number>` of interface.glsl and its Rust constant.
const INTERFACE_CONSTANTS: &[(&str, u32)] = &[
    ("BINDING_FRAME", BINDING_FRAME),
    ("BINDING_TRIANGLES", BINDING_TRIANGLES),
    ("BINDING_BVH_TEXELS", BINDING_BVH_TEXELS),
    ("BINDING_MATERIALS", BINDING_MATERIALS),
    ("BINDING_LIGHTS", BINDING_LIGHTS),
    ("BINDING_VISIBLE_POINTS", BINDING_VISIBLE_POINTS),
    ("BINDING_PIXEL_STATS", BINDING_PIXEL_STATS),
    ("BINDING_DIRECT_ACCUM", BINDING_DIRECT_ACCUM),
    ("BINDING_GRID_COUNT", BINDING_GRID_COUNT),
    ("BINDING_GRID_END", BINDING_GRID_END),
    ("BINDING_GRID_ENTRIES", BINDING_GRID_ENTRIES),
    ("BINDING_SCAN_BLOCKS", BINDING_SCAN_BLOCKS),
    ("BINDING_COUNTERS", BINDING_COUNTERS),
    ("BINDING_OUTPUT", BINDING_OUTPUT),
    ("BINDING_ERROR_STATS", BINDING_ERROR_STATS),
    ("BINDING_ERROR_OUTPUT", BINDING_ERROR_OUTPUT),
    ("BINDING_ENVIRONMENT_TEXELS", BINDING_ENVIRONMENT_TEXELS),
    ("BINDING_ENVIRONMENT_CDF", BINDING_ENVIRONMENT_CDF),
    ("BINDING_TEXCOORDS", BINDING_TEXCOORDS),
    ("BINDING_TEXTURE_ATLAS", BINDING_TEXTURE_ATLAS),
    ("BINDING_PHOTONS", BINDING_PHOTONS),
    ("BINDING_SHADING_NORMALS", BINDING_SHADING_NORMALS),
    ("BINDING_VERTEX_COLORS", BINDING_VERTEX_COLORS),
    ("BINDING_TANGENTS", BINDING_TANGENTS),
    ("BINDING_PASS_SUMS", BINDING_PASS_SUMS),
    ("BINDING_PHOTON_TEXELS", BINDING_PHOTON_TEXELS),
    ("BINDING_GRID_ENTRY_TEXELS", BINDING_GRID_ENTRY_TEXELS),
    ("BINDING_MATERIAL_TEXELS", BINDING_MATERIAL_TEXELS),
    ("BINDING_LIGHT_TEXELS", BINDING_LIGHT_TEXELS),
    ("BINDING_GRID_COUNT_TEXELS", BINDING_GRID_COUNT_TEXELS),
    ("BINDING_GRID_END_TEXELS", BINDING_GRID_END_TEXELS),
    ("BINDING_COUNTER_TEXELS", BINDING_COUNTER_TEXELS),
    ("COUNTERS_MAX_RADIUS_WORD", COUNTERS_MAX_RADIUS_WORD),
    (
        "COUNTERS_GRID_LEVEL_MASK_WORD",
        COUNTERS_GRID_LEVEL_MASK_WORD,
    ),
    ("LIGHT_TEXELS", LIGHT_TEXELS),
    ("PHOTON_TEXELS", PHOTON_TEXELS),
    ("GRID_ENTRY_TEXELS", GRID_ENTRY_TEXELS),
    ("BINDING_COUNT", BINDING_COUNT),
    ("MATERIAL_TEXELS", MATERIAL_TEXELS),
    ("SPEC_WORKGROUP_SIZE", SPEC_WORKGROUP_SIZE),
    ("SPEC_DIRECT_PHOTONS", SPEC_DIRECT_PHOTONS),
    ("SPEC_KERNEL", SPEC_KERNEL),
    ("SPEC_ERROR_ESTIMATE", SPEC_ERROR_ESTIMATE),
    ("SPEC_FIXED_HIT_POINTS", SPEC_FIXED_HIT_POINTS),
    ("SPEC_GRID_LEVELS", SPEC_GRID_LEVELS),
    ("SPEC_HAS_AREA_LIGHTS", SPEC_HAS_AREA_LIGHTS),
    ("SPEC_HAS_POINT_LIGHTS", SPEC_HAS_POINT_LIGHTS),
    ("SPEC_HAS_SPOT_LIGHTS", SPEC_HAS_SPOT_LIGHTS),
    ("SPEC_HAS_DIRECTIONAL_LIGHTS", SPEC_HAS_DIRECTIONAL_LIGHTS),
    ("SPEC_ENVIRONMENT", SPEC_ENVIRONMENT),
    ("SPEC_HAS_LENS", SPEC_HAS_LENS),
    ("SPEC_HAS_SPECULAR", SPEC_HAS_SPECULAR),
    ("SPEC_HAS_GLOSSY", SPEC_HAS_GLOSSY),
    ("SPEC_HAS_TEXTURES", SPEC_HAS_TEXTURES),
    ("SPEC_HAS_VOLUME", SPEC_HAS_VOLUME),
    ("SPEC_HAS_SHADING_NORMALS", SPEC_HAS_SHADING_NORMALS),
    ("SPEC_HAS_NORMAL_MAPS", SPEC_HAS_NORMAL_MAPS),
    ("SPEC_HAS_ALPHA", SPEC_HAS_ALPHA),
    ("SPEC_HAS_VERTEX_COLORS", SPEC_HAS_VERTEX_COLORS),
    ("SPEC_SAMPLING_ROUTINE", SPEC_SAMPLING_ROUTINE),
    ("KERNEL_BOX", KERNEL_BOX),
    ("KERNEL_BIWEIGHT", KERNEL_BIWEIGHT),
    ("MATERIAL_LAMBERT", MATERIAL_LAMBERT),
    ("MATERIAL_MIRROR", MATERIAL_MIRROR),
    ("MATERIAL_DIELECTRIC", MATERIAL_DIELECTRIC),
    ("MATERIAL_METALLIC_ROUGHNESS", MATERIAL_METALLIC_ROUGHNESS),
    ("MATERIAL_ROUGH_DIELECTRIC", MATERIAL_ROUGH_DIELECTRIC),
    ("GLOSSY_FLUX_HEADROOM", GLOSSY_FLUX_HEADROOM),
    ("SHADING_RATIO_MAX", SHADING_RATIO_MAX),
    ("TEXTURE_WRAP_REPEAT", TEXTURE_WRAP_REPEAT),
    ("TEXTURE_WRAP_CLAMP", TEXTURE_WRAP_CLAMP),
    ("TEXTURE_WRAP_MIRROR", TEXTURE_WRAP_MIRROR),
    ("TEXTURE_SRGB_BIT", TEXTURE_SRGB_BIT),
    ("TEXTURE_SET1_BIT", TEXTURE_SET1_BIT),
    ("ALPHA_MODE_OPAQUE", ALPHA_MODE_OPAQUE),
    ("ALPHA_MODE_MASK", ALPHA_MODE_MASK),
    ("ALPHA_MODE_BLEND", ALPHA_MODE_BLEND),
    ("LIGHT_TRIANGLE", LIGHT_TRIANGLE),
    ("LIGHT_POINT", LIGHT_POINT),
    ("LIGHT_SPOT", LIGHT_SPOT),
    ("LIGHT_DIRECTIONAL", LIGHT_DIRECTIONAL),
    ("LIGHT_ENVIRONMENT", LIGHT_ENVIRONMENT),
    ("ENVIRONMENT_NONE", ENVIRONMENT_NONE),
    ("ENVIRONMENT_CONSTANT", ENVIRONMENT_CONSTANT),
    ("ENVIRONMENT_MAP", ENVIRONMENT_MAP),
    ("SCAN_BLOCK", SCAN_BLOCK),
    ("SCAN_ITEMS", SCAN_ITEMS),
    ("GRID_ENTRY_LEVEL_SHIFT", GRID_ENTRY_LEVEL_SHIFT),
    ("PHOTON_SECTIONS", PHOTON_SECTIONS),
    ("PHOTON_SECTION_EMISSION", PHOTON_SECTION_EMISSION),
    ("PHOTON_SECTION_TRAVERSAL", PHOTON_SECTION_TRAVERSAL),
    ("PHOTON_SECTION_SHADING", PHOTON_SECTION_SHADING),
    ("PHOTON_SECTION_DEPOSIT", PHOTON_SECTION_DEPOSIT),
    ("GRID_LEVEL_WORDS", GRID_LEVEL_WORDS),
    ("COUNTERS_PER_ITERATION", COUNTERS_PER_ITERATION),
    ("GATHER_SUMS_AND_UPDATE", GATHER_SUMS_AND_UPDATE),
    ("GATHER_SUMS_ONLY", GATHER_SUMS_ONLY),
    ("GATHER_UPDATE_FROM_SUMS", GATHER_UPDATE_FROM_SUMS),
    ("GRID_LEVELS_MAX", GRID_LEVELS_MAX),
    ("BVH_STACK_SIZE", BVH_STACK_SIZE),
    ("BVH_TEXELS_ROW_SHIFT", BVH_TEXELS_ROW_SHIFT),
    ("BVH_TRIANGLE_TEXELS", BVH_TRIANGLE_TEXELS),
    ("BVH_NODE_TEXELS", BVH_NODE_TEXELS),
];

/// Modules naga 31's SPIR-V front end cannot read, with its error. spirv-val (vulkan1.2) accepts
/// them; these are upstream gaps (gfx-rs/wgpu#4324: `OpSpecConstantOp`; `OpCopyLogical` is not
/// implemented either). A module listed here must fail with exactly this error, so the list has
/// to shrink when naga learns the instruction or a shader stops producing it.
// Empty: the shaders avoid negating specialization constants (glslang emits
// `OpSpecConstantOp LogicalNot`, which naga 31 cannot read) and build.rs targets SPIR-V 1.3 (no
// `OpCopyLogical`). A shader that stops parsing must be listed here with its exact error.
const NAGA_SPV_IN_GAPS: &[(&str, &str)] = &[];

// ---------------------------------------------------------------------------------------------
// Reflection helpers.

fn space_of(space: AddressSpace) -> Option<Space> {
    match space {
        AddressSpace::Uniform => Some(Space::Uniform),
        AddressSpace::Storage { .. } => Some(Space::Storage),
        AddressSpace::Immediate => Some(Space::PushConstant),
        AddressSpace::Handle => Some(Space::Image),
        _ => None,
    }
}

fn check_struct(
    module: &Module,
    ty: Handle<Type>,
    expected: &Layout,
    context: &str,
    errors: &mut Vec<String>,
) {
    let name = module.types[ty].name.as_deref();
    if name != Some(expected.rust_name) {
        errors.push(format!(
            "{context}: element struct is {name:?} in GLSL, Rust type is {}",
            expected.rust_name
        ));
    }
    let TypeInner::Struct { members, span } = &module.types[ty].inner else {
        errors.push(format!(
            "{context}: {} is not a struct in SPIR-V: {:?}",
            expected.rust_name, module.types[ty].inner
        ));
        return;
    };
    let what = expected.rust_name;
    if *span as usize != expected.size {
        errors.push(format!(
            "{context}: {what} is {span} bytes in SPIR-V, size_of::<{what}>() = {}",
            expected.size
        ));
    }
    let reflected: Vec<(String, u32)> = members
        .iter()
        .map(|m| (m.name.clone().unwrap_or_default(), m.offset))
        .collect();
    if reflected.iter().any(|(n, _)| n.is_empty()) {
        errors.push(format!(
            "{context}: {what} has unnamed members in SPIR-V (no OpMemberName?): {reflected:?}"
        ));
    }
    if reflected.len() != expected.members.len() {
        errors.push(format!(
            "{context}: {what} has {} members in SPIR-V {reflected:?}, the test table has {}",
            reflected.len(),
            expected.members.len()
        ));
    }
    for ((glsl_name, offset), (expected_glsl, rust_field, rust_offset)) in
        reflected.iter().zip(&expected.members)
    {
        if glsl_name != expected_glsl {
            errors.push(format!("{context}: {what} member at offset {offset} is `{glsl_name}` in SPIR-V, expected `{expected_glsl}`"));
        } else if *offset as usize != *rust_offset {
            errors.push(format!("{context}: {what}.{glsl_name} is at offset {offset} in SPIR-V, offset_of!({what}, {rust_field}) = {rust_offset}"));
        }
    }
}

fn check_plain(
    module: &Module,
    base: Handle<Type>,
    plain: Plain,
    context: &str,
    errors: &mut Vec<String>,
) {
    let inner = &module.types[base].inner;
    let ok = match plain {
        Plain::Uint => {
            matches!(inner, TypeInner::Scalar(s) | TypeInner::Atomic(s) if s.kind == ScalarKind::Uint && s.width == 4)
        }
        Plain::Vec4 => {
            matches!(inner, TypeInner::Vector { size: VectorSize::Quad, scalar } if scalar.kind == ScalarKind::Float && scalar.width == 4)
        }
        Plain::Float => {
            matches!(inner, TypeInner::Scalar(s) if s.kind == ScalarKind::Float && s.width == 4)
        }
    };
    if !ok {
        errors.push(format!(
            "{context}: element is {inner:?} in SPIR-V, expected {}",
            plain.glsl()
        ));
    }
}

impl Plain {
    fn glsl(self) -> &'static str {
        match self {
            Plain::Uint => "uint",
            Plain::Vec4 => "vec4",
            Plain::Float => "float",
        }
    }

    /// Size of the host element type (u32, [f32; 4]).
    fn host_size(self) -> usize {
        match self {
            Plain::Uint => size_of::<u32>(),
            Plain::Vec4 => size_of::<[f32; 4]>(),
            Plain::Float => size_of::<f32>(),
        }
    }
}

/// Checks one buffer block (the global's type) against the expected resource.
fn check_block(
    module: &Module,
    block_ty: Handle<Type>,
    expected: &Resource,
    context: &str,
    errors: &mut Vec<String>,
) {
    let block_name = module.types[block_ty].name.as_deref();
    if block_name != Some(expected.block) {
        errors.push(format!(
            "{context}: block is {block_name:?}, expected {}",
            expected.block
        ));
    }
    let TypeInner::Struct { members, span } = &module.types[block_ty].inner else {
        errors.push(format!(
            "{context}: block is not a struct: {:?}",
            module.types[block_ty].inner
        ));
        return;
    };
    let [member] = members.as_slice() else {
        errors.push(format!(
            "{context}: block {} has {} members, expected one",
            expected.block,
            members.len()
        ));
        return;
    };
    if member.offset != 0 {
        errors.push(format!(
            "{context}: block member at offset {}, expected 0",
            member.offset
        ));
    }
    let member_inner = &module.types[member.ty].inner;
    match (&expected.content, member_inner) {
        (
            Content::StructArray(layout),
            TypeInner::Array {
                base,
                size: ArraySize::Dynamic,
                stride,
            },
        ) => {
            if *stride as usize != layout.size {
                errors.push(format!(
                    "{context}: {}[] stride is {stride} in SPIR-V, size_of::<{}>() = {}",
                    layout.rust_name, layout.rust_name, layout.size
                ));
            }
            check_struct(module, *base, layout, context, errors);
        }
        (
            Content::PlainArray(plain),
            TypeInner::Array {
                base,
                size: ArraySize::Dynamic,
                stride,
            },
        ) => {
            if *stride as usize != plain.host_size() {
                errors.push(format!(
                    "{context}: {}[] stride is {stride} in SPIR-V, host element size is {}",
                    plain.glsl(),
                    plain.host_size()
                ));
            }
            check_plain(module, *base, *plain, context, errors);
        }
        (Content::Single(layout), TypeInner::Struct { .. }) => {
            if *span as usize != layout.size {
                errors.push(format!(
                    "{context}: block {} is {span} bytes, size_of::<{}>() = {}",
                    expected.block, layout.rust_name, layout.size
                ));
            }
            check_struct(module, member.ty, layout, context, errors);
        }
        (_, other) => errors.push(format!(
            "{context}: block {} holds {other:?}, which is not the expected shape",
            expected.block
        )),
    }
}

/// A read-only 2D RGBA32F storage image named `expected.block`.
fn check_storage_image(
    module: &Module,
    global: &naga::GlobalVariable,
    expected: &Resource,
    context: &str,
    errors: &mut Vec<String>,
) {
    if global.name.as_deref() != Some(expected.block) {
        errors.push(format!(
            "{context}: image is {:?}, expected {}",
            global.name, expected.block
        ));
    }
    let inner = &module.types[global.ty].inner;
    let ok = matches!(
        inner,
        TypeInner::Image {
            dim: ImageDimension::D2,
            arrayed: false,
            class: ImageClass::Storage {
                format: StorageFormat::Rgba32Float,
                access,
            },
        } if *access == StorageAccess::LOAD
    );
    if !ok {
        errors.push(format!(
            "{context}: {inner:?}, expected a readonly rgba32f image2D"
        ));
    }
}

fn check_texel_buffer(
    module: &Module,
    global: &naga::GlobalVariable,
    expected: &Resource,
    (format, expected_access): (StorageFormat, StorageAccess),
    context: &str,
    errors: &mut Vec<String>,
) {
    if global.name.as_deref() != Some(expected.block) {
        errors.push(format!(
            "{context}: texel buffer is {:?}, expected {}",
            global.name, expected.block
        ));
    }
    let inner = &module.types[global.ty].inner;
    let ok = matches!(
        inner,
        TypeInner::Image {
            dim: ImageDimension::D1,
            arrayed: false,
            class: ImageClass::Storage {
                format: f,
                access,
            },
        } if *access == expected_access && *f == format
    );
    if !ok {
        errors.push(format!(
            "{context}: {inner:?}, expected a {format:?} imageBuffer with access {expected_access:?}"
        ));
    }
}

fn fail_on(errors: Vec<String>) {
    assert!(
        errors.is_empty(),
        "{} mismatch(es):\n  {}",
        errors.len(),
        errors.join("\n  ")
    );
}

/// The passes and the test-only kernels of shaders/tests/ (the same bindings and interface).
fn every_module() -> impl Iterator<Item = &'static (&'static str, &'static [u8])> {
    sppm::shaders::ALL.iter().chain(sppm::shaders::TEST_SHADERS)
}

// ---------------------------------------------------------------------------------------------
// Tests.

#[test]
fn every_module_parses_and_validates_with_naga() {
    assert!(!sppm::shaders::ALL.is_empty(), "no shaders embedded");
    assert!(
        sppm::shaders::TEST_SHADERS
            .iter()
            .any(|(n, _)| *n == "sampling_test"),
        "the sampling harness kernel is not embedded"
    );
    for (gap, _) in NAGA_SPV_IN_GAPS {
        assert!(
            sppm::shaders::ALL.iter().any(|(n, _)| n == gap),
            "NAGA_SPV_IN_GAPS names `{gap}`, which is not a shader"
        );
    }
    let mut errors = Vec::new();
    for (name, spv) in every_module() {
        let known_gap = NAGA_SPV_IN_GAPS
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, e)| *e);
        let mut module = match (parse(spv), known_gap) {
            (Ok(module), None) => module,
            (Err(e), Some(gap)) if e.to_string() == gap => continue,
            (Err(e), Some(gap)) => {
                errors.push(format!(
                    "{name}: naga parse error changed: `{}` (NAGA_SPV_IN_GAPS expects `{gap}`)",
                    error_chain(&e)
                ));
                continue;
            }
            (Err(e), None) => {
                errors.push(format!(
                    "{name}: naga cannot parse the SPIR-V: {}",
                    error_chain(&e)
                ));
                continue;
            }
            (Ok(_), Some(gap)) => {
                errors.push(format!(
                    "{name}: naga now parses it; remove it from NAGA_SPV_IN_GAPS (`{gap}`)"
                ));
                continue;
            }
        };

        // The interface-only copy used by the other tests reflects the same globals and overrides.
        let summary = |m: &Module| {
            let globals: Vec<String> = m
                .global_variables
                .iter()
                .map(|(_, g)| {
                    format!(
                        "{:?} {:?} {:?} {:?}",
                        g.name,
                        g.space,
                        g.binding,
                        deep_type(m, g.ty)
                    )
                })
                .collect();
            let overrides: Vec<String> = m
                .overrides
                .iter()
                .map(|(_, o)| format!("{:?} {:?} {}", o.name, o.id, type_name(m, o.ty)))
                .collect();
            (globals, overrides)
        };
        let stripped = interface_module(name, spv);
        if summary(&module) != summary(&stripped) {
            errors.push(format!("{name}: the interface-only module reflects other globals/overrides than the full one"));
        }

        // Nothing to patch without local_size_x_id; the entry point test reports that.
        patch_workgroup_size_for_validation(&mut module);
        if let Err(e) =
            Validator::new(ValidationFlags::all(), Capabilities::all()).validate(&module)
        {
            errors.push(format!(
                "{name}: naga validation failed: {}",
                error_chain(&e)
            ));
        }
    }
    fail_on(errors);
}

#[test]
fn resource_bindings_match_rust_layouts() {
    let expected = expected_resources();
    // The table itself: one entry per binding 0..BINDING_COUNT, plus the push constant block.
    let bindings: Vec<u32> = expected.iter().filter_map(|r| r.binding).collect();
    assert_eq!(
        bindings.iter().copied().collect::<BTreeSet<_>>(),
        (0..BINDING_COUNT).collect::<BTreeSet<_>>(),
        "the BINDING_* constants are not exactly 0..BINDING_COUNT, each once"
    );
    assert_eq!(
        bindings.len(),
        BINDING_COUNT as usize,
        "two BINDING_* constants share a number"
    );
    assert_eq!(expected.iter().filter(|r| r.binding.is_none()).count(), 1);

    let mut errors = Vec::new();
    let mut seen = BTreeSet::new();
    for (name, spv) in every_module() {
        let module = interface_module(name, spv);
        let mut declared = BTreeSet::new();
        for (_, global) in module.global_variables.iter() {
            let binding = match (&global.binding, global.space) {
                (Some(rb), _) => {
                    if rb.group != 0 {
                        errors.push(format!(
                            "{name}: resource in set {} binding {}, only set 0 is used",
                            rb.group, rb.binding
                        ));
                        continue;
                    }
                    if rb.binding >= BINDING_COUNT {
                        errors.push(format!(
                            "{name}: binding {} is outside 0..BINDING_COUNT ({BINDING_COUNT})",
                            rb.binding
                        ));
                        continue;
                    }
                    Some(rb.binding)
                }
                (None, AddressSpace::Immediate) => None,
                (
                    None,
                    AddressSpace::Uniform | AddressSpace::Storage { .. } | AddressSpace::Handle,
                ) => {
                    errors.push(format!(
                        "{name}: resource {} has no binding",
                        type_name(&module, global.ty)
                    ));
                    continue;
                }
                (None, _) => continue, // private / workgroup / function variables
            };
            if !declared.insert(binding) {
                errors.push(format!("{name}: {binding:?} is declared twice"));
            }
            let Some(resource) = expected.iter().find(|r| r.binding == binding) else {
                errors.push(format!(
                    "{name}: binding {binding:?} has no BINDING_* constant"
                ));
                continue;
            };
            seen.insert(resource.constant);
            let context = format!("{name}: {} ({})", resource.constant, resource.block);
            let space = space_of(global.space);
            if space != Some(resource.space) {
                errors.push(format!(
                    "{context}: address space {:?}, expected {:?}",
                    global.space, resource.space
                ));
            }
            match resource.content {
                Content::StorageImage => {
                    check_storage_image(&module, global, resource, &context, &mut errors)
                }
                Content::TexelBuffer(format) | Content::WritableTexelBuffer(format) => {
                    let access = match resource.content {
                        Content::WritableTexelBuffer(_) => {
                            StorageAccess::LOAD | StorageAccess::STORE
                        }
                        _ => StorageAccess::LOAD,
                    };
                    let expected = (format, access);
                    check_texel_buffer(&module, global, resource, expected, &context, &mut errors)
                }
                _ => check_block(&module, global.ty, resource, &context, &mut errors),
            }
        }
    }
    for resource in &expected {
        if !seen.contains(resource.constant) {
            errors.push(format!(
                "{} ({}) is declared by no shader",
                resource.constant, resource.block
            ));
        }
    }
    fail_on(errors);
}

/// Structs the resource check does not reach: members of a buffer's element struct
/// (`TextureSlot` in `GpuMaterial`) and structs held in no buffer (`BvhNode`, `BvhChild`:
/// trace.glsl reads them from the BVH image's texels, whose w lanes carry the uints as float bits).
fn nested_layouts() -> Vec<Layout> {
    vec![
        bvh_node_layout(),
        layout!(BvhChild {
            aabb_min,
            index,
            aabb_max,
            count
        }),
        layout!(TextureSlot {
            first_texel,
            width,
            height,
            wrap_srgb
        }),
    ]
}

/// Every module that declares one of [`nested_layouts`] lays it out as `sppm::interface` does,
/// member by member; each is declared somewhere, and the BVH structs fill whole texels.
#[test]
fn nested_structs_match_rust_layouts() {
    let mut errors = Vec::new();
    let mut seen = BTreeSet::new();
    for (name, spv) in every_module() {
        let module = interface_module(name, spv);
        for expected in nested_layouts() {
            let declared = module
                .types
                .iter()
                .filter(|(_, t)| t.name.as_deref() == Some(expected.rust_name));
            for (ty, _) in declared {
                seen.insert(expected.rust_name);
                let context = format!("{name}: {}", expected.rust_name);
                check_struct(&module, ty, &expected, &context, &mut errors);
            }
        }
    }
    for expected in nested_layouts() {
        if !seen.contains(expected.rust_name) {
            errors.push(format!("no module declares {}", expected.rust_name));
        }
    }
    fail_on(errors);
    assert_eq!(size_of::<BvhChild>(), 2 * 16);
    assert_eq!(size_of::<u32>(), size_of::<f32>());
    assert_eq!(size_of::<BvhNode>(), BVH_NODE_TEXELS as usize * 16);
    assert_eq!(size_of::<GpuTriangle>(), BVH_TRIANGLE_TEXELS as usize * 16);
}

/// The BVH image as trace.glsl addresses it: triangle `j` at texels `3 j ..`, node `i` at
/// `3 T + 4 i ..`, texel `k` at column `k & (width - 1)`, row `k >> BVH_TEXELS_ROW_SHIFT`.
#[test]
fn bvh_image_holds_triangles_then_nodes() {
    let value = |k: usize| {
        [
            k as f32,
            -(k as f32),
            0.5 * k as f32,
            f32::from_bits(k as u32),
        ]
    };
    let xyz = |v: [f32; 4]| [v[0], v[1], v[2]];
    let w = |v: [f32; 4]| v[3].to_bits();
    let triangles: Vec<GpuTriangle> = (0..1500)
        .map(|j| {
            let texel = |k: usize| value(3 * j + k);
            GpuTriangle {
                p0: xyz(texel(0)),
                material: w(texel(0)),
                e1: xyz(texel(1)),
                light_ref: w(texel(1)),
                e2: xyz(texel(2)),
                pad0: w(texel(2)),
            }
        })
        .collect();
    let t = triangles.len();
    let nodes: Vec<BvhNode> = (0..700)
        .map(|i| {
            let texel = |k: usize| value(3 * t + 4 * i + k);
            let child = |lo: [f32; 4], hi: [f32; 4]| BvhChild {
                aabb_min: xyz(lo),
                index: w(lo),
                aabb_max: xyz(hi),
                count: w(hi),
            };
            BvhNode {
                children: [child(texel(0), texel(1)), child(texel(2), texel(3))],
            }
        })
        .collect();
    let texels = bvh_image_texels(&triangles, &nodes);
    let width = 1usize << BVH_TEXELS_ROW_SHIFT;
    assert_eq!(width, BVH_TEXELS_WIDTH as usize);
    let used = t * BVH_TRIANGLE_TEXELS as usize + nodes.len() * BVH_NODE_TEXELS as usize;
    assert_eq!(texels.len(), used.div_ceil(width) * width);
    let at = |k: usize| texels[(k >> BVH_TEXELS_ROW_SHIFT) * width + (k & (width - 1))];
    for k in 0..used {
        assert_eq!(
            at(k).map(f32::to_bits),
            value(k).map(f32::to_bits),
            "texel {k}"
        );
    }
    assert!(texels[used..].iter().all(|texel| *texel == [0.0; 4]));
    assert_eq!(bvh_image_texels(&[], &[]).len(), width);
}

#[test]
fn entry_point_is_compute_main_with_specialized_workgroup_size() {
    let mut errors = Vec::new();
    for (name, spv) in every_module() {
        let module = interface_module(name, spv);
        match module.entry_points.as_slice() {
            [ep] => {
                if ep.name != "main" || ep.stage != ShaderStage::Compute {
                    errors.push(format!(
                        "{name}: entry point is {:?} `{}`, expected compute `main`",
                        ep.stage, ep.name
                    ));
                }
                // glslang writes local_size_x_id's default into LocalSize; y and z are fixed at 1.
                if ep.workgroup_size[1..] != [1, 1] {
                    errors.push(format!(
                        "{name}: workgroup size {:?}, the passes dispatch 1-D groups (x, 1, 1)",
                        ep.workgroup_size
                    ));
                }
            }
            eps => errors.push(format!("{name}: {} entry points, expected one", eps.len())),
        }

        // naga keeps no link from the entry point to local_size_x_id (workgroup_size_overrides is
        // None): find gl_WorkGroupSize as the constant vec3(override SPEC_WORKGROUP_SIZE, 1, 1)...
        match workgroup_size_override(&module) {
            None => errors.push(format!(
                "{name}: not exactly one specialization constant with id SPEC_WORKGROUP_SIZE"
            )),
            Some(over) => {
                let o = &module.overrides[over];
                if !matches!(module.types[o.ty].inner, TypeInner::Scalar(s) if s.kind == ScalarKind::Uint && s.width == 4)
                {
                    errors.push(format!(
                        "{name}: SPEC_WORKGROUP_SIZE is {}, expected uint",
                        type_name(&module, o.ty)
                    ));
                }
                match workgroup_size_constant(&module, over) {
                    None => errors.push(format!(
                        "{name}: no gl_WorkGroupSize built from SPEC_WORKGROUP_SIZE"
                    )),
                    Some((_, init)) => {
                        let Expression::Compose { components, .. } =
                            &module.global_expressions[init]
                        else {
                            unreachable!()
                        };
                        let yz: Vec<_> = components[1..]
                            .iter()
                            .map(|&c| global_u32(&module, c))
                            .collect();
                        if yz != [Some(1), Some(1)] {
                            errors.push(format!(
                                "{name}: gl_WorkGroupSize.yz are {yz:?}, expected 1, 1"
                            ));
                        }
                    }
                }
            }
        }

        // ...and confirm on the SPIR-V words that it is the WorkgroupSize built-in.
        let words = words(name, spv);
        let insts = instructions(&words);
        let decorated = |id: u32, decoration: u32| {
            insts
                .iter()
                .find(|i| {
                    opcode(i) == OP_DECORATE && i.len() >= 4 && i[1] == id && i[2] == decoration
                })
                .map(|i| i[3])
        };
        let builtin = insts
            .iter()
            .find(|i| {
                opcode(i) == OP_DECORATE
                    && i.len() == 4
                    && i[2] == DECORATION_BUILT_IN
                    && i[3] == BUILT_IN_WORKGROUP_SIZE
            })
            .map(|i| i[1]);
        let composite = builtin.and_then(|id| {
            insts
                .iter()
                .find(|i| opcode(i) == OP_SPEC_CONSTANT_COMPOSITE && i.len() == 6 && i[2] == id)
        });
        match composite {
            None => errors.push(format!("{name}: the WorkgroupSize built-in is not an OpSpecConstantComposite (local_size_x_id missing?)")),
            Some(c) => {
                if decorated(c[3], DECORATION_SPEC_ID) != Some(SPEC_WORKGROUP_SIZE) {
                    errors.push(format!("{name}: local_size_x is not specialization constant SPEC_WORKGROUP_SIZE ({SPEC_WORKGROUP_SIZE})"));
                }
                for &lane in &c[4..6] {
                    if !insts.iter().any(|i| opcode(i) == OP_CONSTANT && i.len() == 4 && i[2] == lane && i[3] == 1) {
                        errors.push(format!("{name}: local_size_y/z are not the constant 1"));
                    }
                }
            }
        }
    }
    fail_on(errors);
}

#[test]
fn specialization_ids_match_rust_constants() {
    let mut errors = Vec::new();
    let mut seen = BTreeSet::new();
    for (name, spv) in every_module() {
        let module = interface_module(name, spv);
        let mut ids = BTreeMap::new();
        for (handle, o) in module.overrides.iter() {
            let Some(id) = o.id else {
                errors.push(format!("{name}: override {:?} has no SpecId", o.name));
                continue;
            };
            if let Some(previous) = ids.insert(id, o.name.clone()) {
                errors.push(format!(
                    "{name}: SpecId {id} is used by {previous:?} and {:?}",
                    o.name
                ));
            }
            match o.name.as_deref() {
                Some(glsl) => match NAMED_SPEC_CONSTANTS.iter().find(|(n, _)| *n == glsl) {
                    Some((_, rust)) => {
                        seen.insert(glsl.to_string());
                        if u32::from(id) != *rust {
                            errors.push(format!("{name}: {glsl} has constant_id {id}, SPEC_{glsl} = {rust}"));
                        }
                        // KERNEL and ENVIRONMENT pick one of KERNEL_* / ENVIRONMENT_*,
                        // SAMPLING_ROUTINE a test routine; every other named constant is a switch.
                        let expected = if matches!(glsl, "KERNEL" | "ENVIRONMENT" | "SAMPLING_ROUTINE" | "GRID_LEVELS") { ScalarKind::Uint } else { ScalarKind::Bool };
                        if !matches!(module.types[o.ty].inner, TypeInner::Scalar(s) if s.kind == expected) {
                            errors.push(format!("{name}: {glsl} is {}, expected {expected:?}", type_name(&module, o.ty)));
                        }
                    }
                    None => errors.push(format!("{name}: specialization constant {glsl} (id {id}) has no SPEC_* constant in the test table")),
                },
                // glslang leaves local_size_x_id's constant unnamed.
                None if Some(handle) == workgroup_size_override(&module) => {}
                None => errors.push(format!("{name}: unnamed specialization constant with id {id}")),
            }
        }
        if workgroup_size_override(&module).is_none() {
            errors.push(format!("{name}: no specialization constant with id SPEC_WORKGROUP_SIZE ({SPEC_WORKGROUP_SIZE})"));
        }
    }
    for (glsl, _) in NAMED_SPEC_CONSTANTS {
        if !seen.contains(*glsl) {
            errors.push(format!("{glsl} is declared by no shader"));
        }
    }
    fail_on(errors);
}

#[test]
fn interface_glsl_defines_match_rust_constants() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/shaders/lib/interface.glsl");
    let text = std::fs::read_to_string(path).expect("shaders/lib/interface.glsl is readable");
    let mut defines = BTreeMap::new();
    for line in text.lines() {
        let Some(rest) = line.trim_start().strip_prefix("#define") else {
            continue;
        };
        let code = rest.split("//").next().unwrap_or_default();
        let mut parts = code.split_whitespace();
        let (Some(name), value) = (parts.next(), parts.next()) else {
            continue;
        };
        let Some(value) = value else { continue }; // include guard
        let number: u32 = value
            .strip_suffix('u')
            .unwrap_or(value)
            .parse()
            .unwrap_or_else(|_| panic!("#define {name} {value}: not a number"));
        assert!(
            parts.next().is_none(),
            "#define {name} has more than one token"
        );
        assert!(
            defines.insert(name.to_string(), number).is_none(),
            "#define {name} appears twice"
        );
    }
    let mut errors = Vec::new();
    for (name, rust) in INTERFACE_CONSTANTS {
        match defines.get(*name) {
            None => errors.push(format!("{name} is not #defined in interface.glsl")),
            Some(glsl) if glsl != rust => errors.push(format!(
                "{name}: interface.glsl says {glsl}, sppm::interface::{name} = {rust}"
            )),
            Some(_) => {}
        }
    }
    for name in defines.keys() {
        if !INTERFACE_CONSTANTS.iter().any(|(n, _)| n == name) {
            errors.push(format!(
                "interface.glsl #defines {name}, which has no Rust constant in the test table"
            ));
        }
    }
    fail_on(errors);
}

/// The SPEC ids run 0, 1, 2, ... down interface.glsl (grouped by topic), so the header reads in
/// order and a new switch takes the next free id.
#[test]
fn specialization_ids_run_in_order_down_the_header() {
    let names = sppm::render::plan::spec_constant_names();
    let ids: Vec<u32> = names.iter().map(|&(_, id)| id).collect();
    let in_order: Vec<u32> = (0..ids.len() as u32).collect();
    assert_eq!(ids, in_order, "SPEC ids out of order: {names:?}");
}
