//! The scene writer of camera.rs and camera_device.rs: quads, nodes, cameras with lens extras and
//! animations, written as glTF into a temp dir.
// Each of the two test binaries uses part of it.
#![allow(dead_code)]

use crate::common::gltf::GltfBuffer;
use crate::common::*;
use serde_json::{json, Value};
use sppm::render::RenderSettings;

/// A glTF document under construction: one binary buffer (a data: URI), quads as meshes, nodes.
/// It stays here rather than in common::gltf: only the camera tests build node trees with chosen
/// roots, animation channels and camera-node extras.
#[derive(Default)]
pub struct Gltf {
    pub buffer: GltfBuffer,
    pub meshes: Vec<Value>,
    pub materials: Vec<Value>,
    pub nodes: Vec<Value>,
    pub animations: Vec<Value>,
    pub roots: Vec<usize>,
    pub scene_extras: Option<Value>,
}

impl Gltf {
    /// An accessor over `values` (f32) of glTF `kind` ("SCALAR", "VEC3", "VEC4"); VEC3 ones
    /// (positions and translations) with their bounds.
    pub fn floats(&mut self, values: &[f32], kind: &str) -> usize {
        match kind {
            "SCALAR" => self.buffer.floats(values, 1),
            "VEC3" => self.buffer.bounded_floats(values, 3),
            _ => self.buffer.floats(values, 4),
        }
    }

    /// A quad mesh (counter-clockwise corners, emitting along their normal) with a black
    /// Lambert material of emission `emission` (cd/m²).
    pub fn quad(&mut self, corners: [[f32; 3]; 4], emission: f32) -> usize {
        let [a, b, c, d] = corners;
        let positions: Vec<f32> = [a, b, c, a, c, d].concat();
        let accessor = self.floats(&positions, "VEC3");
        self.materials.push(json!({
            "pbrMetallicRoughness": {"baseColorFactor": [0.0, 0.0, 0.0, 1.0],
                                     "metallicFactor": 0.0, "roughnessFactor": 1.0},
            "emissiveFactor": [emission, emission, emission]}));
        self.meshes.push(json!({"primitives": [
            {"attributes": {"POSITION": accessor}, "material": self.materials.len() - 1}]}));
        self.meshes.len() - 1
    }

    pub fn node(&mut self, node: Value, root: bool) -> usize {
        self.nodes.push(node);
        if root {
            self.roots.push(self.nodes.len() - 1);
        }
        self.nodes.len() - 1
    }

    /// A node with the perspective camera (yfov set in `to_json`) at the origin looking down -Z,
    /// with `extras` on the node.
    pub fn camera(&mut self, extras: Option<Value>) -> usize {
        let mut node = json!({"name": "cam_node", "camera": 0});
        if let Some(extras) = extras {
            node["extras"] = extras;
        }
        self.node(node, true)
    }

    /// An animation channel of `node` `path` with keyframes `times` and flat `values`.
    pub fn animate(
        &mut self,
        node: usize,
        path: &str,
        times: &[f32],
        values: &[f32],
        interp: &str,
    ) {
        let input = self.floats(times, "SCALAR");
        let kind = if path == "rotation" { "VEC4" } else { "VEC3" };
        let output = self.floats(values, kind);
        self.animations.push(json!({
            "samplers": [{"input": input, "output": output, "interpolation": interp}],
            "channels": [{"sampler": 0, "target": {"node": node, "path": path}}]}));
    }

    pub fn to_json(&self, yfov: f32) -> Value {
        let mut scene = json!({"nodes": self.roots});
        if let Some(extras) = &self.scene_extras {
            scene["extras"] = extras.clone();
        }
        let mut root = self.buffer.with_members(json!({
            "asset": {"version": "2.0"},
            "scene": 0,
            "scenes": [scene],
            "nodes": self.nodes,
            "cameras": [{"name": "main", "type": "perspective",
                         "perspective": {"yfov": yfov, "znear": 0.01}}],
            "meshes": self.meshes,
            "materials": self.materials,
        }));
        if !self.animations.is_empty() {
            root["animations"] = json!(self.animations);
        }
        root
    }
}

/// Writes `gltf` as the file `name` into a temp dir.
pub use crate::common::gltf::write_json as write;

pub const TAN_Y: f64 = 0.25;

pub fn yfov() -> f32 {
    (2.0 * TAN_Y.atan()) as f32
}

pub fn settings_for(width: u32, height: u32) -> RenderSettings {
    RenderSettings {
        seed: 7,
        ..settings(width, height, 4096)
    }
}

// ---------------------------------------------------------------------------------------------
// bad input

/// An animation of the quad's node: (path, keyframe times, flat values, interpolation).
pub type Animation<'a> = (&'a str, &'a [f32], &'a [f32], &'a str);

/// A small scene with one emissive quad, a camera node with `camera_extras`, `scene_extras`, and
/// the given animation of the quad's node.
pub fn scene_with(
    camera_extras: Option<Value>,
    scene_extras: Option<Value>,
    animation: Option<Animation>,
) -> Value {
    let mut g = Gltf::default();
    let mesh = g.quad(
        [
            [0.0, 0.0, -1.0],
            [1.0, 0.0, -1.0],
            [1.0, 1.0, -1.0],
            [0.0, 1.0, -1.0],
        ],
        1.0,
    );
    let node = g.node(json!({"name": "shape", "mesh": mesh}), true);
    g.camera(camera_extras);
    if let Some((path, times, values, interp)) = animation {
        g.animate(node, path, times, values, interp);
    }
    g.scene_extras = scene_extras;
    g.to_json(yfov())
}
