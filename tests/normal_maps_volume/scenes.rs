//! What normal_maps_volume.rs and normal_maps_volume_device.rs share: the normal-mapped floor and
//! its texture, the absorbing glass slab, and the external fixtures' file names and values.
// Each of the two test binaries uses part of it.
#![allow(dead_code)]

use std::path::PathBuf;

use crate::common::gltf::{floor, png_bytes, Mesh};
use serde_json::{json, Value};
use sppm::scene::Scene;

/// The square `[-h, h]^2` of the plane y = `y` facing +Y, uv (0, 0) at (-h, -h) (u along +X,
/// v along +Z), with NORMAL +Y.
pub fn uv_floor(h: f32, y: f32, material: usize) -> Mesh {
    Mesh {
        normals: Some(vec![[0.0, 1.0, 0.0]; 4]),
        texcoords: Some(vec![[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]),
        ..floor(h, y, material)
    }
}

/// A 1 x 1 RGB8 PNG of `texel`.
pub fn png_of(texel: [u8; 3]) -> Vec<u8> {
    png_bytes(1, 1, png::ColorType::Rgb, &texel)
}

// ---------------------------------------------------------------------------------------------
// KHR_materials_volume

pub const SLAB_IOR: f64 = 1.5;

pub const SLAB_THICKNESS: f32 = 0.1;

/// Transmittance through the slab's thickness per channel: attenuationColor at
/// attenuationDistance = the thickness.
pub const ATTENUATION_COLOR: [f64; 3] = [0.8, 0.5, 0.2];

pub fn glass(volume: bool) -> Value {
    let mut m = json!({
        "pbrMetallicRoughness": {"baseColorFactor": [1.0, 1.0, 1.0, 1.0],
            "metallicFactor": 0.0, "roughnessFactor": 0.0},
        "extensions": {"KHR_materials_transmission": {"transmissionFactor": 1.0},
            "KHR_materials_ior": {"ior": SLAB_IOR}}
    });
    if volume {
        m["extensions"]["KHR_materials_volume"] = json!({
            "attenuationColor": ATTENUATION_COLOR,
            "attenuationDistance": SLAB_THICKNESS,
            "thicknessFactor": 0.02
        });
    }
    m
}

pub const VOLUME_EXTENSIONS: &[&str] = &[
    "KHR_materials_transmission",
    "KHR_materials_ior",
    "KHR_materials_volume",
];

// ---------------------------------------------------------------------------------------------
// Files from other writers (tools/external-gltf/normal_volume.py): the plane with TANGENT
// (pygltflib) and without (glTF-Transform, so MikkTSpace), and the slab in front of an emitter.

pub const NORMAL_MAP_FIXTURES: [&str; 2] =
    ["pygltflib/normal-map.gltf", "gltf-transform/normal-map.glb"];
pub const VOLUME_FIXTURES: [&str; 2] = ["pygltflib/volume.gltf", "gltf-transform/volume.glb"];

/// The fixtures' normal map texel and scale, and their sun (normal_volume.py).
pub const FIXTURE_TEXEL: [u8; 3] = [185, 166, 235];

pub const FIXTURE_NORMAL_SCALE: f64 = 0.8;

pub fn fixture(file: &str) -> Scene {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures/external")
        .join(file);
    Scene::load(&path, None).unwrap_or_else(|e| panic!("{file}: {e}"))
}
