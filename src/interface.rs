//! Rust mirror of `shaders/lib/interface.glsl`, the single source of truth for every struct,
//! binding index and specialization constant the host shares with the shaders. Every type is
//! `#[repr(C)]` + bytemuck and uses only 4-component vectors, so std430 and std140 agree with C
//! layout; `tests/shader_interface.rs` reflects the SPIR-V with naga and checks offsets and strides.

use bytemuck::{Pod, Zeroable};

/// One node of the binary BVH (obvhs Bvh2 layout repacked to 32 bytes).
/// `prim_count == 0`: inner node with children `first_index` and `first_index + 1`;
/// otherwise a leaf with triangles `first_index .. first_index + prim_count` (already reordered).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable, PartialEq)]
pub struct BvhNode {
    pub aabb_min: [f32; 3],
    pub first_index: u32,
    pub aabb_max: [f32; 3],
    pub prim_count: u32,
}
