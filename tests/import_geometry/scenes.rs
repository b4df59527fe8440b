//! The small glTF files of import_geometry.rs and import_geometry_device.rs: a buffer builder,
//! the dense and sparse grid twins and the skinned scene.
// Each of the two test binaries uses part of it.
#![allow(dead_code)]

use crate::common::{data_uri, TempDir};
use serde_json::{json, Value};
use sppm::scene::Scene;

/// One glTF buffer (a data URI) with its views and accessors, built up accessor by accessor.
#[derive(Default)]
pub struct Builder {
    pub bytes: Vec<u8>,
    pub views: Vec<Value>,
    pub accessors: Vec<Value>,
}

impl Builder {
    /// A bufferView over `data` (4-byte aligned); its index.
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

    pub fn accessor(&mut self, accessor: Value) -> usize {
        self.accessors.push(accessor);
        self.accessors.len() - 1
    }

    /// A dense float VEC3 accessor with min and max (POSITION needs them).
    pub fn vec3(&mut self, values: &[[f32; 3]]) -> usize {
        let view = self.view(&f32_bytes(values.iter().flatten()));
        let (lo, hi) = bounds(values);
        self.accessor(
            json!({"bufferView": view, "componentType": 5126, "count": values.len(),
            "type": "VEC3", "min": lo, "max": hi}),
        )
    }

    pub fn u32_indices(&mut self, indices: &[u32]) -> usize {
        let bytes: Vec<u8> = indices.iter().flat_map(|i| i.to_le_bytes()).collect();
        let view = self.view(&bytes);
        self.accessor(
            json!({"bufferView": view, "componentType": 5125, "count": indices.len(),
            "type": "SCALAR"}),
        )
    }

    /// The file: `meshes`, `nodes` (all roots of the one scene), `extra` merged into the root,
    /// lit by a white environment.
    pub fn write(
        self,
        dir: &TempDir,
        name: &str,
        meshes: Value,
        nodes: Value,
        extra: Value,
    ) -> Scene {
        // Roots: the nodes that are nobody's child.
        let list = nodes.as_array().cloned().unwrap_or_default();
        let children: Vec<u64> = list
            .iter()
            .filter_map(|n| n["children"].as_array())
            .flatten()
            .filter_map(Value::as_u64)
            .collect();
        let roots: Vec<usize> = (0..list.len())
            .filter(|i| !children.contains(&(*i as u64)))
            .collect();
        let mut gltf = json!({
            "asset": {"version": "2.0"},
            "scene": 0,
            "scenes": [{"nodes": roots, "extras": {"environment": {"color": [1, 1, 1]}}}],
            "nodes": nodes,
            "meshes": meshes,
            "buffers": [{"byteLength": self.bytes.len(), "uri": data_uri(&self.bytes)}],
            "bufferViews": self.views,
            "accessors": self.accessors,
        });
        if let (Some(root), Some(extra)) = (gltf.as_object_mut(), extra.as_object()) {
            for (k, v) in extra {
                root.insert(k.clone(), v.clone());
            }
        }
        let path = dir.path(&format!("{name}.gltf"));
        std::fs::write(&path, serde_json::to_vec_pretty(&gltf).unwrap()).unwrap();
        Scene::load(&path, None).unwrap_or_else(|e| panic!("{name}: {e}"))
    }
}

pub fn f32_bytes<'a>(values: impl IntoIterator<Item = &'a f32>) -> Vec<u8> {
    values.into_iter().flat_map(|v| v.to_le_bytes()).collect()
}

pub fn bounds(values: &[[f32; 3]]) -> ([f32; 3], [f32; 3]) {
    let lo = values
        .iter()
        .fold([f32::MAX; 3], |a, v| [0, 1, 2].map(|k| a[k].min(v[k])));
    let hi = values
        .iter()
        .fold([f32::MIN; 3], |a, v| [0, 1, 2].map(|k| a[k].max(v[k])));
    (lo, hi)
}

/// A bent 5 x 5 grid: awkward floats in every component, so a copy that loses a bit shows.
pub fn grid() -> (Vec<[f32; 3]>, Vec<u32>) {
    let mut positions = Vec::new();
    for j in 0..5 {
        for i in 0..5 {
            let (x, z) = (i as f32 * 0.3 - 0.6, j as f32 * 0.3 - 0.6);
            positions.push([
                x,
                0.1 * (3.0 * x).sin() * (2.0 * z).cos() + 0.01 * j as f32,
                z,
            ]);
        }
    }
    let mut indices = Vec::new();
    for j in 0..4u32 {
        for i in 0..4u32 {
            let v = j * 5 + i;
            indices.extend([v, v + 5, v + 1, v + 1, v + 5, v + 6]);
        }
    }
    (positions, indices)
}

pub fn one_mesh(position: usize, indices: usize) -> Value {
    json!([{"primitives": [{"attributes": {"POSITION": position}, "indices": indices}]}])
}

pub fn triangle_bits(scene: &Scene) -> Vec<u32> {
    scene
        .triangles
        .iter()
        .flat_map(|t| t.positions)
        .flat_map(|p| p.to_array())
        .map(f32::to_bits)
        .collect()
}

pub fn dense_grid(dir: &TempDir) -> Scene {
    let (positions, indices) = grid();
    let mut b = Builder::default();
    let position = b.vec3(&positions);
    let index = b.u32_indices(&indices);
    b.write(
        dir,
        "dense",
        one_mesh(position, index),
        json!([{"mesh": 0}]),
        json!({}),
    )
}

/// Which sparse variant of the grid to write.
#[derive(Clone, Copy)]
pub enum SparseGrid {
    /// POSITION's bufferView holds wrong rows 1 and 3; u8 sparse indices put them right.
    FixedRows,
    /// POSITION has no bufferView (zeros); u16 sparse indices give every vertex but vertex 0,
    /// which is moved to the origin in both twins.
    NoBufferView,
    /// Also the index accessor is sparse (u32 sparse indices) over a wrong base.
    SparseIndices,
}

/// The sparse indices replaced, their componentType and their encoding.
pub type SparseIndices = (Vec<usize>, u32, fn(usize) -> Vec<u8>);

pub fn sparse_grid(dir: &TempDir, variant: SparseGrid) -> Scene {
    let (mut positions, indices) = grid();
    if let SparseGrid::NoBufferView = variant {
        positions[0] = [0.0; 3];
    }
    let mut b = Builder::default();
    let (lo, hi) = bounds(&positions);
    let (replaced, index_type, index_bytes): SparseIndices = match variant {
        SparseGrid::FixedRows => ((5..10).chain(15..20).collect(), 5121, |i| vec![i as u8]),
        SparseGrid::NoBufferView => ((1..25).collect(), 5123, |i| {
            (i as u16).to_le_bytes().to_vec()
        }),
        SparseGrid::SparseIndices => (vec![7, 24], 5125, |i| (i as u32).to_le_bytes().to_vec()),
    };
    let sparse_indices: Vec<u8> = replaced.iter().flat_map(|&i| index_bytes(i)).collect();
    let sparse_values = f32_bytes(replaced.iter().flat_map(|&i| &positions[i]));
    let indices_view = b.view(&sparse_indices);
    let values_view = b.view(&sparse_values);
    let mut position = json!({"componentType": 5126, "count": positions.len(), "type": "VEC3",
        "min": lo, "max": hi,
        "sparse": {"count": replaced.len(),
            "indices": {"bufferView": indices_view, "componentType": index_type},
            "values": {"bufferView": values_view}}});
    if !matches!(variant, SparseGrid::NoBufferView) {
        let mut base = positions.clone();
        for &i in &replaced {
            base[i] = [7.0, -7.0, 7.0];
        }
        position["bufferView"] = json!(b.view(&f32_bytes(base.iter().flatten())));
    }
    let position = b.accessor(position);
    let index = match variant {
        SparseGrid::SparseIndices => {
            // Triangles 2 and 9 point at the wrong vertices in the base; sparse puts them right.
            let fixed: Vec<usize> = (6..9).chain(27..30).collect();
            let mut base = indices.clone();
            for &k in &fixed {
                base[k] = 0;
            }
            let base_view = b.view(
                &base
                    .iter()
                    .flat_map(|i| i.to_le_bytes())
                    .collect::<Vec<_>>(),
            );
            let at: Vec<u8> = fixed
                .iter()
                .flat_map(|&k| (k as u32).to_le_bytes())
                .collect();
            let values: Vec<u8> = fixed
                .iter()
                .flat_map(|&k| indices[k].to_le_bytes())
                .collect();
            let (at, values) = (b.view(&at), b.view(&values));
            b.accessor(json!({"bufferView": base_view, "componentType": 5125,
                "count": indices.len(), "type": "SCALAR",
                "sparse": {"count": fixed.len(),
                    "indices": {"bufferView": at, "componentType": 5125},
                    "values": {"bufferView": values}}}))
        }
        _ => b.u32_indices(&indices),
    };
    b.write(
        dir,
        "sparse",
        one_mesh(position, index),
        json!([{"mesh": 0}]),
        json!({}),
    )
}
