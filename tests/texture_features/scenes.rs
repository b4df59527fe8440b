//! The scenes of texture_features.rs and texture_features_device.rs: quads with per-corner
//! attributes (in a common::gltf::GltfBuffer), the striped screen, the transformed texture and the
//! external cut-outs.
// Each of the two test binaries uses part of it.
#![allow(dead_code)]

use crate::common::gltf::{png_bytes, write_json, GltfBuffer};
use crate::common::*;
use serde_json::{json, Value};
use sppm::scene::Scene;
use std::path::{Path, PathBuf};

/// The quads of a scene on nodes of their own, their accessors in one `GltfBuffer` (every
/// accessor with its bounds); `write` adds the camera, lights, textures and scene extras. It
/// stays here rather than in common::gltf: only these scenes give quads attributes by semantic
/// (COLOR_0, TEXCOORD_1, ...) and take their camera, lights and nodes as raw JSON.
#[derive(Default)]
pub struct GltfBuilder {
    pub buffer: GltfBuffer,
    pub meshes: Vec<Value>,
    pub nodes: Vec<Value>,
}

impl GltfBuilder {
    pub fn new() -> Self {
        GltfBuilder::default()
    }

    /// A quad (two triangles, counter-clockwise seen along `normal`) with per-corner attributes
    /// `(semantic, components, values)`, as a mesh on its own node.
    pub fn quad(
        &mut self,
        corners: [[f32; 3]; 4],
        attributes: &[(&str, usize, Vec<f32>)],
        material: usize,
    ) {
        let mut attrs = serde_json::Map::new();
        attrs.insert("POSITION".into(), json!(self.buffer.vec3(&corners)));
        for (semantic, components, values) in attributes {
            let accessor = self.buffer.bounded_floats(values, *components);
            attrs.insert(semantic.to_string(), json!(accessor));
        }
        let indices = self.buffer.u32_indices(&[0, 1, 2, 0, 2, 3]);
        self.meshes.push(json!({"primitives": [{"attributes": attrs, "indices": indices, "material": material}]}));
        self.nodes.push(json!({"mesh": self.meshes.len() - 1}));
    }

    /// `name.gltf` in `dir`: the quads, then `extra`'s nodes (all roots), its `scene_extras` on
    /// the scene, and its other members as they are.
    pub fn write(mut self, dir: &TempDir, name: &str, mut extra: Value) -> PathBuf {
        let nodes: Vec<usize> =
            (0..self.nodes.len() + extra["nodes"].as_array().map_or(0, Vec::len)).collect();
        if let Some(more) = extra["nodes"].as_array() {
            self.nodes.extend(more.iter().cloned());
        }
        let root = extra.as_object_mut().expect("object");
        root.remove("nodes");
        root.insert("asset".into(), json!({"version": "2.0"}));
        root.insert("meshes".into(), json!(self.meshes));
        root.insert("nodes".into(), json!(self.nodes));
        let scene_extras = root.remove("scene_extras").unwrap_or(json!({}));
        root.insert(
            "scenes".into(),
            json!([{"nodes": nodes, "extras": scene_extras}]),
        );
        root.insert("scene".into(), json!(0));
        write_json(
            dir,
            &format!("{name}.gltf"),
            &self.buffer.with_members(extra),
        )
    }
}

pub fn write_png(path: &Path, width: u32, height: u32, rgba: &[u8]) {
    let png = png_bytes(width, height, png::ColorType::Rgba, rgba);
    std::fs::write(path, png).expect("png file");
}

/// 4 x 1 texels, black, alpha 1 in the first texel only: with REPEAT and bilinear filtering
/// alpha is 1 at u = 1/8, falls to 0 at 3/8, stays 0 to 7/8 and rises to 1 at 9/8, so it is
/// >= 0.5 exactly on [0, 1/4] of every period: a cut-out of open fraction 3/4.
pub const STRIPE_RGBA: [u8; 16] = [0, 0, 0, 255, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0];

pub fn texture_json() -> Value {
    json!({"textures": [{"source": 0, "sampler": 0}], "samplers": [{"wrapS": 10497, "wrapT": 10497}],
        "images": [{"uri": "stripes.png"}]})
}

pub const FLOOR_COLORS: [[f32; 4]; 2] = [[1.0, 0.6, 0.2, 1.0], [0.2, 0.6, 1.0, 1.0]];

/// uv of the screen's corners: u along x, v down.
pub fn screen_uv() -> Vec<f32> {
    vec![0.0, 1.0, 1.0, 1.0, 1.0, 0.0, 0.0, 0.0]
}

pub const OFFSET: [f64; 2] = [0.3, 0.1];

pub const SCALE: [f64; 2] = [1.5, 0.8];

/// The extension's T * R * S, written out from its definition (offset, then a rotation
/// counter-clockwise in uv space with v down, then scale): u' = cos sx u + sin sy v + ox,
/// v' = -sin sx u + cos sy v + oy.
pub fn transformed(u: f64, v: f64, rotation: f64) -> (f64, f64) {
    let (s, c) = rotation.sin_cos();
    let (su, sv) = (SCALE[0] * u, SCALE[1] * v);
    (c * su + s * sv + OFFSET[0], -s * su + c * sv + OFFSET[1])
}

// ---- files from other writers (tools/external-gltf/cutout_layout.md) ----

pub fn external_cutouts() -> [(&'static str, Scene); 2] {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/external");
    ["pygltflib/cutout.gltf", "gltf-transform/cutout.glb"].map(|file| {
        let scene = Scene::load(&root.join(file), None)
            .unwrap_or_else(|e| panic!("{file} does not import: {e}"));
        (file, scene)
    })
}

/// The stripe texture written to `dir`, and a builder holding the quad [-1, 1]^2 at z = 0 (facing
/// +Z) with `attributes`, of material 0.
pub fn striped_unit_quad(dir: &TempDir, attributes: &[(&str, usize, Vec<f32>)]) -> GltfBuilder {
    write_png(&dir.path("stripes.png"), 4, 1, &STRIPE_RGBA);
    let mut b = GltfBuilder::new();
    b.quad(
        [
            [-1.0, -1.0, 0.0],
            [1.0, -1.0, 0.0],
            [1.0, 1.0, 0.0],
            [-1.0, 1.0, 0.0],
        ],
        attributes,
        0,
    );
    b
}
