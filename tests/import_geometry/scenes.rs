//! The small glTF files of import_geometry.rs and import_geometry_device.rs: their writer (over
//! common::gltf::GltfBuffer), the dense and sparse grid twins.
// Each of the two test binaries uses part of it.
#![allow(dead_code)]

use crate::common::gltf::write_json;
pub use crate::common::gltf::{f32_bytes, GltfBuffer};
use crate::common::TempDir;
use serde_json::{json, Value};
use sppm::scene::Scene;

/// `buffer` written as `name.gltf` with `meshes`, `nodes` (those that are nobody's child the
/// roots of the one scene) and `extra` merged into the root, lit by a white environment; the
/// scene it loads as. Only these tests give meshes and nodes as raw JSON (morph targets, skins),
/// so the assembly stays here; the accessors are common::gltf's.
pub fn write(
    buffer: GltfBuffer,
    dir: &TempDir,
    name: &str,
    meshes: Value,
    nodes: Value,
    extra: Value,
) -> Scene {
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
    let mut gltf = buffer.with_members(json!({
        "asset": {"version": "2.0"},
        "scene": 0,
        "scenes": [{"nodes": roots, "extras": {"environment": {"color": [1, 1, 1]}}}],
        "nodes": nodes,
        "meshes": meshes,
    }));
    if let (Some(root), Some(extra)) = (gltf.as_object_mut(), extra.as_object()) {
        for (k, v) in extra {
            root.insert(k.clone(), v.clone());
        }
    }
    let path = write_json(dir, &format!("{name}.gltf"), &gltf);
    Scene::load(&path, None).unwrap_or_else(|e| panic!("{name}: {e}"))
}

/// The bounds of `values`, for the POSITION accessors written by hand (sparse ones).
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
    let mut b = GltfBuffer::default();
    let position = b.vec3(&positions);
    let index = b.u32_indices(&indices);
    write(
        b,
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
    let mut b = GltfBuffer::default();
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
    write(
        b,
        dir,
        "sparse",
        one_mesh(position, index),
        json!([{"mesh": 0}]),
        json!({}),
    )
}
