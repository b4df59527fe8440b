//! sppm: stochastic progressive photon mapping (Hachisuka & Jensen 2009) on Vulkan compute.
//!
//! Architecture (DESIGN.md §8):
//! - [`scene`]: glTF import into a flattened world-space scene, and the BVH over it;
//! - [`interface`]: the `#[repr(C)]` mirror of `shaders/lib/interface.glsl`;
//! - [`output`]: EXR/PNG writing and reading, image metrics.

#[cfg(feature = "mpi")]
pub mod cluster;
pub mod config;
pub mod convergence;
pub mod gpu;
pub mod interface;
pub mod output;
pub mod render;
pub mod scene;
pub mod shaders;
pub mod stats;
