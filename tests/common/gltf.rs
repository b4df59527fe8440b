//! One glTF scene writer for the tests that build their scenes from code: triangle meshes with
//! optional per-vertex attributes in one base64 buffer, a perspective camera, KHR_lights_punctual
//! lights, embedded PNG images, and any further top-level members a test needs. Beneath it
//! `GltfBuffer`, the buffer with its views and accessors, for the tests that write accessors
//! themselves (sparse, quantized and normalized ones, morph targets, skins, animation samplers,
//! broken files).

use std::path::PathBuf;

use glam::{Quat, Vec3};
use serde_json::{json, Value};

use super::{data_uri, TempDir};

/// One glTF buffer (a data URI) built view by view, with its accessors. Every view starts on a
/// 4-byte boundary (zeros pad the bytes before it); the buffer ends where its last view does.
#[derive(Default)]
pub struct GltfBuffer {
    pub bytes: Vec<u8>,
    pub views: Vec<Value>,
    pub accessors: Vec<Value>,
}

impl GltfBuffer {
    /// A bufferView over `data`; its index.
    pub fn view(&mut self, data: &[u8]) -> usize {
        while self.bytes.len() % 4 != 0 {
            self.bytes.push(0);
        }
        let offset = self.bytes.len();
        self.bytes.extend_from_slice(data);
        self.views
            .push(json!({"buffer": 0, "byteOffset": offset, "byteLength": data.len()}));
        self.views.len() - 1
    }

    /// `accessor` as written; its index.
    pub fn accessor(&mut self, accessor: Value) -> usize {
        self.accessors.push(accessor);
        self.accessors.len() - 1
    }

    /// A float accessor over `values` in a view of its own, `components` (1 to 4: SCALAR to
    /// VEC4) per element.
    pub fn floats(&mut self, values: &[f32], components: usize) -> usize {
        let view = self.view(&f32_bytes(values));
        let kind = ["SCALAR", "VEC2", "VEC3", "VEC4"][components - 1];
        self.accessor(json!({"bufferView": view, "componentType": 5126,
            "count": values.len() / components, "type": kind}))
    }

    /// `floats` with each component's min and max over its finite values (POSITION and animation
    /// inputs need them).
    pub fn bounded_floats(&mut self, values: &[f32], components: usize) -> usize {
        let accessor = self.floats(values, components);
        let column = |k: usize| {
            let finite = values
                .iter()
                .skip(k)
                .step_by(components)
                .filter(|v| v.is_finite());
            finite.fold((f32::MAX, f32::MIN), |(lo, hi), v| (lo.min(*v), hi.max(*v)))
        };
        let (lo, hi): (Vec<f32>, Vec<f32>) = (0..components).map(column).unzip();
        self.accessors[accessor]["min"] = json!(lo);
        self.accessors[accessor]["max"] = json!(hi);
        accessor
    }

    /// VEC3 floats with their bounds (a POSITION accessor, or one of a morph target).
    pub fn vec3(&mut self, values: &[[f32; 3]]) -> usize {
        self.bounded_floats(values.as_flattened(), 3)
    }

    /// An unsigned-int index accessor.
    pub fn u32_indices(&mut self, indices: &[u32]) -> usize {
        let bytes: Vec<u8> = indices.iter().flat_map(|i| i.to_le_bytes()).collect();
        let view = self.view(&bytes);
        self.accessor(json!({"bufferView": view, "componentType": 5125,
            "count": indices.len(), "type": "SCALAR"}))
    }

    /// The primitive of `mesh`: its attributes' accessors (POSITION, then NORMAL, TEXCOORD_0 and
    /// TANGENT where it has them), its indices' and its material.
    pub fn primitive(&mut self, mesh: &Mesh) -> Value {
        let mut attributes = json!({"POSITION": self.vec3(&mesh.positions)});
        if let Some(normals) = &mesh.normals {
            attributes["NORMAL"] = json!(self.floats(normals.as_flattened(), 3));
        }
        if let Some(uvs) = &mesh.texcoords {
            attributes["TEXCOORD_0"] = json!(self.floats(uvs.as_flattened(), 2));
        }
        if let Some(tangents) = &mesh.tangents {
            attributes["TANGENT"] = json!(self.floats(tangents.as_flattened(), 4));
        }
        let indices = self.u32_indices(&mesh.indices);
        json!({"attributes": attributes, "indices": indices, "material": mesh.material})
    }

    /// The top-level `buffers`, `bufferViews` and `accessors` of a file holding this buffer.
    pub fn members(&self) -> Value {
        json!({
            "buffers": [{"byteLength": self.bytes.len(), "uri": data_uri(&self.bytes)}],
            "bufferViews": self.views,
            "accessors": self.accessors,
        })
    }

    /// `gltf` with this buffer's members (`members`) added.
    pub fn with_members(&self, mut gltf: Value) -> Value {
        if let Value::Object(members) = self.members() {
            for (k, v) in members {
                gltf[k] = v;
            }
        }
        gltf
    }
}

/// Little-endian bytes of `values`.
pub fn f32_bytes<'a>(values: impl IntoIterator<Item = &'a f32>) -> Vec<u8> {
    values.into_iter().flat_map(|v| v.to_le_bytes()).collect()
}

/// Writes `gltf` as `file` into `dir` and returns its path.
pub fn write_json(dir: &TempDir, file: &str, gltf: &Value) -> PathBuf {
    let path = dir.path(file);
    std::fs::write(&path, serde_json::to_vec_pretty(gltf).expect("json")).expect("write glTF");
    path
}

/// A triangle mesh (one primitive) with optional per-vertex attributes, one per position.
#[derive(Clone)]
pub struct Mesh {
    pub positions: Vec<[f32; 3]>,
    pub normals: Option<Vec<[f32; 3]>>,
    pub texcoords: Option<Vec<[f32; 2]>>,
    pub tangents: Option<Vec<[f32; 4]>>,
    pub indices: Vec<u32>,
    pub material: usize,
}

impl Mesh {
    /// Positions and indices only: flat shading, no texture coordinates.
    pub fn new(positions: Vec<[f32; 3]>, indices: Vec<u32>, material: usize) -> Mesh {
        Mesh {
            positions,
            normals: None,
            texcoords: None,
            tangents: None,
            indices,
            material,
        }
    }
}

/// The camera node's pose and its perspective projection. Without `aspect_ratio` the renderer
/// takes the image's.
#[derive(Clone, Copy)]
pub struct Camera {
    pub translation: Vec3,
    pub rotation: Quat,
    pub yfov: f32,
    pub aspect_ratio: Option<f32>,
}

impl Camera {
    /// At `eye` looking along `forward` (the shortest turn of -Z onto it), square aspect.
    pub fn looking(eye: Vec3, forward: Vec3, yfov: f32) -> Camera {
        Camera {
            translation: eye,
            rotation: Quat::from_rotation_arc(Vec3::NEG_Z, forward.normalize()),
            yfov,
            aspect_ratio: Some(1.0),
        }
    }
}

/// A scene to write as `name.gltf`. Nodes: one per mesh (`mesh{i}`), the camera, then one per
/// light.
pub struct GltfScene {
    pub meshes: Vec<Mesh>,
    pub materials: Value,
    pub camera: Camera,
    /// KHR_lights_punctual lights, each with the node (as JSON) that places it.
    pub lights: Vec<(Value, Value)>,
    /// PNG files embedded as data URIs; texture i samples image i.
    pub images: Vec<Vec<u8>>,
    /// `extensionsUsed` besides KHR_lights_punctual (listed when there are lights).
    pub extensions: Vec<&'static str>,
    /// Further top-level members (textures, images, samplers), replacing any written above.
    pub extra: Value,
}

impl GltfScene {
    pub fn new(meshes: impl Into<Vec<Mesh>>, materials: Value, camera: Camera) -> GltfScene {
        GltfScene {
            meshes: meshes.into(),
            materials,
            camera,
            lights: Vec::new(),
            images: Vec::new(),
            extensions: Vec::new(),
            extra: json!({}),
        }
    }

    pub fn lights(self, lights: impl Into<Vec<(Value, Value)>>) -> GltfScene {
        GltfScene {
            lights: lights.into(),
            ..self
        }
    }

    pub fn images(self, images: impl Into<Vec<Vec<u8>>>) -> GltfScene {
        GltfScene {
            images: images.into(),
            ..self
        }
    }

    pub fn extensions(self, extensions: &[&'static str]) -> GltfScene {
        GltfScene {
            extensions: extensions.to_vec(),
            ..self
        }
    }

    pub fn extra(self, extra: Value) -> GltfScene {
        GltfScene { extra, ..self }
    }

    /// The glTF JSON, every buffer view 4-byte aligned in one base64 buffer.
    pub fn to_json(&self) -> Value {
        let mut buffer = GltfBuffer::default();
        let mut gltf_meshes = Vec::new();
        let mut nodes = Vec::new();
        for (i, mesh) in self.meshes.iter().enumerate() {
            gltf_meshes.push(json!({"primitives": [buffer.primitive(mesh)]}));
            nodes.push(json!({"name": format!("mesh{i}"), "mesh": i}));
        }
        let r = self.camera.rotation;
        nodes.push(json!({"name": "camera", "camera": 0,
            "translation": self.camera.translation.to_array(), "rotation": [r.x, r.y, r.z, r.w]}));
        let mut gltf_lights = Vec::new();
        for (light, node) in &self.lights {
            let mut node = node.clone();
            node["extensions"] = json!({"KHR_lights_punctual": {"light": gltf_lights.len()}});
            nodes.push(node);
            gltf_lights.push(light.clone());
        }
        let mut perspective = json!({"yfov": self.camera.yfov, "znear": 0.01});
        if let Some(aspect) = self.camera.aspect_ratio {
            perspective["aspectRatio"] = json!(aspect);
        }
        let mut gltf = buffer.with_members(json!({
            "asset": {"version": "2.0"},
            "scene": 0,
            "scenes": [{"nodes": (0..nodes.len()).collect::<Vec<_>>()}],
            "nodes": nodes,
            "meshes": gltf_meshes,
            "materials": self.materials,
            "cameras": [{"type": "perspective", "perspective": perspective}],
        }));
        if !self.images.is_empty() {
            gltf["images"] = self
                .images
                .iter()
                .map(|png| json!({"uri": png_data_uri(png)}))
                .collect();
            gltf["textures"] = (0..self.images.len())
                .map(|i| json!({"source": i}))
                .collect();
        }
        let mut used = self.extensions.clone();
        if !gltf_lights.is_empty() {
            used.push("KHR_lights_punctual");
            gltf["extensions"] = json!({"KHR_lights_punctual": {"lights": gltf_lights}});
        }
        if !used.is_empty() {
            gltf["extensionsUsed"] = json!(used);
        }
        if let Value::Object(extra) = &self.extra {
            for (k, v) in extra {
                gltf[k] = v.clone();
            }
        }
        gltf
    }

    /// Writes `name.gltf` into `dir` and returns its path.
    pub fn write(&self, dir: &TempDir, name: &str) -> PathBuf {
        write_json(dir, &format!("{name}.gltf"), &self.to_json())
    }
}

/// Axis-aligned box from `lo` to `hi` with outward counter-clockwise faces (no normals: flat).
pub fn cuboid(lo: [f32; 3], hi: [f32; 3], material: usize) -> Mesh {
    let positions = (0..8)
        .map(|k| {
            [
                if k & 1 == 0 { lo[0] } else { hi[0] },
                if k & 2 == 0 { lo[1] } else { hi[1] },
                if k & 4 == 0 { lo[2] } else { hi[2] },
            ]
        })
        .collect();
    let faces = [
        [0, 4, 6, 2], // -x
        [1, 3, 7, 5], // +x
        [0, 1, 5, 4], // -y
        [2, 6, 7, 3], // +y
        [0, 2, 3, 1], // -z
        [4, 5, 7, 6], // +z
    ];
    let indices = faces
        .iter()
        .flat_map(|[a, b, c, d]| [*a, *b, *c, *a, *c, *d])
        .collect();
    Mesh::new(positions, indices, material)
}

/// The square `[-h, h]^2` of the plane y = `y`, facing +Y (counter-clockwise seen from above):
/// corners (-h, -h), (h, -h), (h, h), (-h, h) in (x, z), no other attributes.
pub fn floor(h: f32, y: f32, material: usize) -> Mesh {
    Mesh::new(
        vec![[-h, y, -h], [h, y, -h], [h, y, h], [-h, y, h]],
        // (p0, p2, p1): (p2 - p0) x (p1 - p0) points to +Y.
        vec![0, 2, 1, 0, 3, 2],
        material,
    )
}

/// A Lambert material (metallic 0, roughness 1) of grey `albedo`, emitting `emission`.
pub fn lambert(albedo: f32, emission: f32) -> Value {
    json!({"pbrMetallicRoughness": {"baseColorFactor": [albedo, albedo, albedo, 1.0],
        "metallicFactor": 0.0, "roughnessFactor": 1.0},
        "emissiveFactor": [emission, emission, emission]})
}

/// A sun of illuminance `lux` (white) travelling along `direction`: the light and its node.
pub fn sun(direction: Vec3, lux: f32) -> (Value, Value) {
    let r = Quat::from_rotation_arc(Vec3::NEG_Z, direction.normalize());
    (
        json!({"type": "directional", "color": [1.0, 1.0, 1.0], "intensity": lux}),
        json!({"name": "sun", "rotation": [r.x, r.y, r.z, r.w]}),
    )
}

/// A point light at `position`: the light and its node.
pub fn point_light(position: [f32; 3], color: [f32; 3], intensity: f32) -> (Value, Value) {
    (
        json!({"type": "point", "color": color, "intensity": intensity}),
        json!({"name": "light", "translation": position}),
    )
}

/// An 8-bit PNG of `width` x `height` texels of `color` (RGB or RGBA) from `data`, row-major.
pub fn png_bytes(width: u32, height: u32, color: png::ColorType, data: &[u8]) -> Vec<u8> {
    let mut bytes = Vec::new();
    {
        let mut encoder = png::Encoder::new(&mut bytes, width, height);
        encoder.set_color(color);
        encoder.set_depth(png::BitDepth::Eight);
        let mut writer = encoder.write_header().expect("png header");
        writer.write_image_data(data).expect("png data");
    }
    bytes
}

/// `png` as a `data:image/png;base64,` URI (an image inside the JSON).
pub fn png_data_uri(png: &[u8]) -> String {
    use base64::Engine;
    format!(
        "data:image/png;base64,{}",
        base64::engine::general_purpose::STANDARD.encode(png)
    )
}
