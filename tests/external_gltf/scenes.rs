//! The layout of tools/external-gltf/scene_layout.md repeated here: the fixture files, their node
//! transforms composed independently of the importer, and the lamp and bulb.
// Each of the two test binaries uses part of it.
#![allow(dead_code)]

use glam::{Mat4, Quat, Vec3};
use sppm::scene::Scene;
use std::path::PathBuf;

pub struct Fixture {
    pub writer: &'static str,
    pub file: &'static str,
    /// The grey tile's albedo as the writer stores it (trimesh keeps colours as 8-bit values).
    pub grey_albedo: f32,
}

pub const FIXTURES: [Fixture; 4] = [
    Fixture {
        writer: "pygltflib",
        file: "scene.gltf",
        grey_albedo: 0.5,
    },
    Fixture {
        writer: "pygltflib",
        file: "scene-embedded.gltf",
        grey_albedo: 0.5,
    },
    Fixture {
        writer: "trimesh",
        file: "scene.glb",
        grey_albedo: 128.0 / 255.0,
    },
    Fixture {
        writer: "gltf-transform",
        file: "scene.glb",
        grey_albedo: 0.5,
    },
];

impl Fixture {
    pub fn path(&self) -> PathBuf {
        PathBuf::from(env!("CARGO_MANIFEST_DIR"))
            .join("tests/fixtures/external")
            .join(self.writer)
            .join(self.file)
    }

    /// `writer/file`, naming the fixture in messages.
    pub fn label(&self) -> String {
        format!("{}/{}", self.writer, self.file)
    }

    pub fn load(&self, camera: Option<&str>) -> Scene {
        Scene::load(&self.path(), camera)
            .unwrap_or_else(|e| panic!("{} does not import: {e}", self.label()))
    }
}

// ---- the layout of scene_layout.md, composed here ----

pub const LAMP_EMISSION: f32 = 30.0;

pub const BULB_INTENSITY: f32 = 4.0;

pub fn trs(translation: [f32; 3], axis: Vec3, degrees: f32, scale: [f32; 3]) -> Mat4 {
    Mat4::from_scale_rotation_translation(
        Vec3::from(scale),
        Quat::from_axis_angle(axis, degrees.to_radians()),
        Vec3::from(translation),
    )
}

pub fn stage() -> Mat4 {
    trs([0.25, 0.0, -0.5], Vec3::Y, 30.0, [1.0; 3])
}

/// World from object of the tile at `offset` (-0.5 textured, 0.5 grey) under `ground`.
pub fn tile(offset: f32) -> Mat4 {
    stage()
        * trs([0.0; 3], Vec3::Y, 0.0, [2.0, 1.0, 2.0])
        * trs([offset, 0.0, 0.0], Vec3::Y, 0.0, [1.0; 3])
}

pub fn lamp() -> Mat4 {
    stage()
        * trs([-1.0, 1.2, 0.0], Vec3::Z, 20.0, [1.0; 3])
        * trs([0.0; 3], Vec3::X, 180.0, [0.5, 1.0, 0.5])
}

pub fn camera_rig() -> Mat4 {
    stage() * trs([1.0, 0.9, 0.0], Vec3::Y, 0.0, [1.0; 3])
}

pub fn camera_top() -> Mat4 {
    camera_rig() * trs([0.0; 3], Vec3::X, -90.0, [1.0; 3])
}

pub fn bulb_position() -> Vec3 {
    stage().transform_point3(Vec3::new(1.0, 1.5, 0.0))
}

/// World-space corners of the unit quad (y = 0, x and z in [-0.5, 0.5]) under `m`.
pub fn quad_corners(m: Mat4) -> [Vec3; 4] {
    [(-0.5, -0.5), (0.5, -0.5), (0.5, 0.5), (-0.5, 0.5)]
        .map(|(x, z)| m.transform_point3(Vec3::new(x, 0.0, z)))
}

/// Unit normal of the quad (+Y in object space) under `m`.
pub fn quad_normal(m: Mat4) -> Vec3 {
    m.inverse()
        .transpose()
        .transform_vector3(Vec3::Y)
        .normalize()
}
