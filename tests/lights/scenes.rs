//! The light scenes of lights.rs and lights_device.rs: a 4 x 4 m diffuse plane (albedo 0.5) at
//! y = 0 with one spot, sun, constant or mapped environment, as glTF JSON.
// Each of the two test binaries uses part of it.
#![allow(dead_code)]

use crate::common::gltf::{floor, GltfBuffer};
use crate::common::*;
use glam::Vec3;
use serde_json::{json, Value};
use sppm::output::Image;
use sppm::scene::{Scene, SceneError};

pub const ALBEDO: f32 = 0.5;

pub const PLANE_HALF: f32 = 2.0;

// ---------------------------------------------------------------------------------------------
// scenes

/// Rotation about +X by `angle` as a glTF quaternion [x, y, z, w].
pub fn rotation_x(angle: f32) -> [f32; 4] {
    [(angle / 2.0).sin(), 0.0, 0.0, (angle / 2.0).cos()]
}

/// A camera node looking down -Y from (0, 2, 0) (local -Z to world -Y).
pub fn camera_looking_down() -> Value {
    json!({"name": "camera", "camera": 0, "translation": [0.0, 2.0, 0.0],
           "rotation": rotation_x(-std::f32::consts::FRAC_PI_2)})
}

/// The plane (common::gltf::floor: counter-clockwise seen from +Y), the camera node and the
/// light nodes, with `extensions`/`extras` merged in.
pub fn plane_scene(
    camera: Value,
    light_nodes: Vec<Value>,
    lights: Vec<Value>,
    extras: Value,
) -> Value {
    let mut buffer = GltfBuffer::default();
    let plane = buffer.primitive(&floor(PLANE_HALF, 0.0, 0));
    let mut nodes = vec![json!({"name": "plane", "mesh": 0}), camera];
    nodes.extend(light_nodes);
    let node_indices: Vec<usize> = (0..nodes.len()).collect();
    let mut gltf = buffer.with_members(json!({
        "asset": {"version": "2.0"},
        "scene": 0,
        "scenes": [{"name": "lights-test", "nodes": node_indices, "extras": extras}],
        "nodes": nodes,
        "cameras": [{"name": "camera", "type": "perspective",
                     "perspective": {"yfov": std::f32::consts::FRAC_PI_3, "aspectRatio": 1.0, "znear": 0.001}}],
        "meshes": [{"name": "plane", "primitives": [plane]}],
        "materials": [{"name": "diffuse",
            "pbrMetallicRoughness": {"baseColorFactor": [ALBEDO, ALBEDO, ALBEDO, 1.0],
                                     "metallicFactor": 0.0, "roughnessFactor": 1.0}}],
    }));
    if !lights.is_empty() {
        gltf["extensionsUsed"] = json!(["KHR_lights_punctual"]);
        gltf["extensions"] = json!({"KHR_lights_punctual": {"lights": lights}});
    }
    gltf
}

pub fn write_and_load(dir: &TempDir, gltf: &Value) -> Result<Scene, SceneError> {
    let path = dir.path("scene.gltf");
    std::fs::write(&path, serde_json::to_vec_pretty(gltf).unwrap()).unwrap();
    Scene::load(&path, None)
}

pub const SPOT_POSITION: Vec3 = Vec3::new(0.3, 1.0, 0.2);

pub const SPOT_INTENSITY: [f32; 3] = [5.0, 4.0, 3.0];

pub const SPOT_INNER: f32 = 0.4;

pub const SPOT_OUTER: f32 = 0.75;

/// A spot light 1 m over the plane pointing straight down, its falloff ring in view.
pub fn spot_scene() -> Value {
    let node = json!({"name": "spot", "translation": SPOT_POSITION.to_array(),
        "rotation": rotation_x(-std::f32::consts::FRAC_PI_2),
        "extensions": {"KHR_lights_punctual": {"light": 0}}});
    let light = json!({"name": "spot", "type": "spot", "color": [1.0, 0.8, 0.6], "intensity": 5.0,
        "spot": {"innerConeAngle": SPOT_INNER, "outerConeAngle": SPOT_OUTER}});
    plane_scene(camera_looking_down(), vec![node], vec![light], json!({}))
}

/// The sun's direction of travel: local -Z rotated by -60 degrees about X.
pub const SUN_ANGLE: f32 = -std::f32::consts::FRAC_PI_3;

pub const SUN_ILLUMINANCE: [f32; 3] = [3.0, 2.7, 2.1];

pub fn sun_scene() -> Value {
    let node = json!({"name": "sun", "rotation": rotation_x(SUN_ANGLE),
        "extensions": {"KHR_lights_punctual": {"light": 0}}});
    let light = json!({"name": "sun", "type": "directional", "color": [1.0, 0.9, 0.7],
                       "intensity": 3.0});
    plane_scene(camera_looking_down(), vec![node], vec![light], json!({}))
}

pub const ENVIRONMENT: [f32; 3] = [0.8, 1.0, 1.2];

pub const ENV_CAMERA: Vec3 = Vec3::new(0.0, 0.6, 2.5);

pub const ENV_CAMERA_PITCH: f32 = -0.2;

/// Only a constant environment; the camera sees the plane and the sky above its far edge.
pub fn environment_scene() -> Value {
    let camera = json!({"name": "camera", "camera": 0, "translation": ENV_CAMERA.to_array(),
                        "rotation": rotation_x(ENV_CAMERA_PITCH)});
    plane_scene(
        camera,
        vec![],
        vec![],
        json!({"environment": {"color": ENVIRONMENT}}),
    )
}

// ---------------------------------------------------------------------------------------------
// environment map

pub const MAP_WIDTH: u32 = 16;

pub const MAP_HEIGHT: u32 = 8;

pub const MAP_STRENGTH: f32 = 1.5;

/// The bright texel (column, row): a small "sun" in the upper hemisphere, off to one side.
pub const MAP_SUN: (u32, u32) = (11, 1);

/// A 16 x 8 map: red rising with the column (so a mirrored longitude shows), green with the row,
/// and one bright texel.
pub fn map_texel(column: u32, row: u32) -> [f32; 3] {
    if (column, row) == MAP_SUN {
        return [40.0, 36.0, 30.0];
    }
    [0.2 + 0.05 * column as f32, 0.3 + 0.04 * row as f32, 0.5]
}

pub fn write_map(dir: &TempDir) {
    let mut image = Image::new(MAP_WIDTH, MAP_HEIGHT);
    for row in 0..MAP_HEIGHT {
        for column in 0..MAP_WIDTH {
            image.set(column, row, map_texel(column, row));
        }
    }
    sppm::output::write_exr(&dir.path("sky.exr"), &image, &[], &[]).expect("map written");
}

pub fn map_scene() -> Value {
    let mut gltf = environment_scene();
    gltf["scenes"][0]["extras"] =
        json!({"environment": {"map": "sky.exr", "strength": MAP_STRENGTH}});
    gltf
}
