//! glTF geometry import (issue 11, item 5): sparse accessors (glTF 2.0 §3.6.2.3),
//! KHR_mesh_quantization, morph targets at the default weights (§3.7.2.2) and skins in the node
//! pose (§3.7.3). Each test writes a small file (tests/import_geometry/scenes.rs) and checks the
//! imported triangles against hand-computed numbers or against a dense, pre-posed twin, bit for
//! bit. import_geometry_device.rs renders both twins and compares the images' bits.

mod common;
#[path = "import_geometry/scenes.rs"]
mod scenes;

use glam::{Mat3, Mat4, Quat, Vec3};
use serde_json::{json, Value};
use sppm::scene::Scene;
use std::f32::consts::FRAC_1_SQRT_2;

use common::{data_uri, TempDir};
use scenes::*;

/// glTF 2.0 §3.6.2.3: a sparse accessor is its dense twin, with or without a base bufferView,
/// with u8, u16 and u32 sparse indices, also as the index accessor.
#[test]
fn sparse_accessors_equal_their_dense_twins_bit_for_bit() {
    let dir = TempDir::new("sparse_twins");
    let dense = dense_grid(&dir);
    assert_eq!(dense.triangles.len(), 32);
    for variant in [SparseGrid::FixedRows, SparseGrid::SparseIndices] {
        let sparse = sparse_grid(&dir, variant);
        assert_eq!(triangle_bits(&sparse), triangle_bits(&dense));
    }
    // The twin of the viewless variant has vertex 0 at the origin.
    let (mut positions, indices) = grid();
    positions[0] = [0.0; 3];
    let mut b = GltfBuffer::default();
    let (p, i) = (b.vec3(&positions), b.u32_indices(&indices));
    let dense_origin = write(
        b,
        &dir,
        "dense0",
        one_mesh(p, i),
        json!([{"mesh": 0}]),
        json!({}),
    );
    let sparse = sparse_grid(&dir, SparseGrid::NoBufferView);
    assert_eq!(triangle_bits(&sparse), triangle_bits(&dense_origin));
    assert_ne!(triangle_bits(&dense_origin), triangle_bits(&dense));
}

/// A bad sparse accessor is an error naming the accessor: indices that do not increase, an
/// index out of range, a count of 0 or above the accessor's, values past their view.
#[test]
fn bad_sparse_accessors_are_errors_naming_the_accessor() {
    let dir = TempDir::new("sparse_bad");
    let (positions, indices) = grid();
    let cases: [(&str, Vec<u16>, usize, usize, &str); 5] = [
        (
            "decreasing",
            vec![3, 2],
            2,
            2,
            "indices must strictly increase: index 1 is 2 after 3",
        ),
        (
            "repeated",
            vec![3, 3],
            2,
            2,
            "indices must strictly increase: index 1 is 3 after 3",
        ),
        (
            "out of range",
            vec![1, 25],
            2,
            2,
            "index 1 is 25, out of range for 25 elements",
        ),
        (
            "count 0",
            vec![1],
            0,
            1,
            "sparse.count is 0; it must be in 1..=25",
        ),
        ("short values", vec![1, 2], 2, 1, "needs bytes 0..24"),
    ];
    for (what, sparse_indices, count, values, message) in cases {
        let mut b = GltfBuffer::default();
        let base = b.view(&f32_bytes(positions.iter().flatten()));
        let at: Vec<u8> = sparse_indices
            .iter()
            .flat_map(|i| i.to_le_bytes())
            .collect();
        let at = b.view(&at);
        let values = b.view(&f32_bytes(positions[..values].iter().flatten()));
        let (lo, hi) = bounds(&positions);
        let position = b.accessor(json!({"bufferView": base, "componentType": 5126,
            "count": 25, "type": "VEC3", "min": lo, "max": hi,
            "sparse": {"count": count, "indices": {"bufferView": at, "componentType": 5123},
                "values": {"bufferView": values}}}));
        let index = b.u32_indices(&indices);
        let gltf = b.with_members(json!({"asset": {"version": "2.0"}, "scene": 0,
            "scenes": [{"nodes": [0], "extras": {"environment": {"color": [1, 1, 1]}}}],
            "nodes": [{"mesh": 0}], "meshes": one_mesh(position, index)}));
        let path = dir.path("bad.gltf");
        std::fs::write(&path, serde_json::to_vec(&gltf).unwrap()).unwrap();
        let error = Scene::load(&path, None).expect_err(what);
        assert!(
            error
                .element
                .starts_with("meshes[0] primitives[0] accessor 0 (POSITION) sparse."),
            "{what}: {error}"
        );
        assert!(error.message.contains(message), "{what}: {error}");
    }
}

/// KHR_mesh_quantization (and §3.11): POSITION as normalized i16 and as plain u16, NORMAL as
/// normalized i8, dequantized to the numbers the formulas give; the extension may be required.
#[test]
fn quantized_attributes_are_dequantized_as_the_spec_says() {
    let dir = TempDir::new("quantized");
    let i16_positions: [[i16; 3]; 3] = [[0, 0, 0], [32767, 0, -32768], [0, 16384, 0]];
    let u16_positions: [[u16; 3]; 3] = [[0, 0, 0], [1000, 0, 2], [0, 65535, 0]];
    let i8_normals: [[i8; 3]; 3] = [[0, 0, 127], [-128, 0, 127], [0, 64, 127]];
    let mut b = GltfBuffer::default();
    // Rows padded to 8 bytes (vertex attributes are 4-byte aligned).
    let pad = |rows: Vec<[u8; 6]>| -> Vec<u8> {
        rows.iter()
            .flat_map(|r| r.iter().copied().chain([0, 0]))
            .collect()
    };
    let i16_bytes = pad(i16_positions
        .iter()
        .map(|p| bytemuck::cast::<[i16; 3], [u8; 6]>(*p))
        .collect());
    let u16_bytes = pad(u16_positions
        .iter()
        .map(|p| bytemuck::cast::<[u16; 3], [u8; 6]>(*p))
        .collect());
    let normal_bytes: Vec<u8> = i8_normals
        .iter()
        .flat_map(|n| [n[0] as u8, n[1] as u8, n[2] as u8, 0])
        .collect();
    let strided = |b: &mut GltfBuffer, bytes: &[u8], stride: usize| {
        let view = b.view(bytes);
        b.views[view]["byteStride"] = json!(stride);
        view
    };
    let (v16, vu16, vn) = (
        strided(&mut b, &i16_bytes, 8),
        strided(&mut b, &u16_bytes, 8),
        strided(&mut b, &normal_bytes, 4),
    );
    let p_i16 = b.accessor(
        json!({"bufferView": v16, "componentType": 5122, "normalized": true,
        "count": 3, "type": "VEC3", "min": [0, 0, -1], "max": [1, 0.5, 0]}),
    );
    let p_u16 = b.accessor(
        json!({"bufferView": vu16, "componentType": 5123, "count": 3,
        "type": "VEC3", "min": [0, 0, 0], "max": [1000, 65535, 2]}),
    );
    let n_i8 = b.accessor(
        json!({"bufferView": vn, "componentType": 5120, "normalized": true,
        "count": 3, "type": "VEC3"}),
    );
    let meshes = json!([
        {"primitives": [{"attributes": {"POSITION": p_i16, "NORMAL": n_i8}}]},
        {"primitives": [{"attributes": {"POSITION": p_u16}}]},
    ]);
    let extension = json!({"extensionsUsed": ["KHR_mesh_quantization"],
        "extensionsRequired": ["KHR_mesh_quantization"]});
    let scene = write(
        b,
        &dir,
        "quantized",
        meshes,
        json!([{"mesh": 0}, {"mesh": 1}]),
        extension,
    );
    let [a, c] = [&scene.triangles[0], &scene.triangles[1]];
    assert_eq!(
        a.positions,
        [
            Vec3::ZERO,
            Vec3::new(1.0, 0.0, -1.0),
            Vec3::new(0.0, 16384.0 / 32767.0, 0.0)
        ]
    );
    assert_eq!(
        c.positions,
        [
            Vec3::ZERO,
            Vec3::new(1000.0, 0.0, 2.0),
            Vec3::new(0.0, 65535.0, 0.0)
        ]
    );
    // max(c / 127, -1), then normalized in world space.
    let normals = a.normals.expect("NORMAL");
    let expected = [[0.0, 0.0, 1.0], [-1.0, 0.0, 1.0], [0.0, 64.0 / 127.0, 1.0]]
        .map(|n| Vec3::from(n).normalize());
    for (n, e) in normals.iter().zip(expected) {
        assert!((*n - e).length() < 1e-6, "{n} against {e}");
    }
}

/// A triangle with two morph targets (POSITION and NORMAL deltas): the mesh's default weights,
/// overridden by the node's (§3.7.2.2).
#[test]
fn morph_targets_take_the_default_weights() {
    let dir = TempDir::new("morph");
    let base = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
    let delta0 = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 0.0]];
    let delta1 = [[0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 2.0, 4.0]];
    let normal_delta0 = [[1.0, 0.0, 0.0]; 3];
    let morphed = |name: &str, node: Value| {
        let mut b = GltfBuffer::default();
        let p = b.vec3(&base);
        let normal = b.vec3(&[[0.0, 0.0, 1.0]; 3]);
        let (t0, t1, n0) = (b.vec3(&delta0), b.vec3(&delta1), b.vec3(&normal_delta0));
        let meshes = json!([{"weights": [0.25, 0.5], "primitives": [{
            "attributes": {"POSITION": p, "NORMAL": normal},
            "targets": [{"POSITION": t0, "NORMAL": n0}, {"POSITION": t1}]}]}]);
        write(b, &dir, name, meshes, json!([node]), json!({}))
    };
    let mesh_weights = morphed("mesh-weights", json!({"mesh": 0}));
    let t = &mesh_weights.triangles[0];
    // base + 0.25 * delta0 + 0.5 * delta1
    assert_eq!(
        t.positions,
        [
            Vec3::ZERO,
            Vec3::new(1.25, 0.0, 0.0),
            Vec3::new(0.0, 2.0, 2.0)
        ]
    );
    let n = t.normals.expect("NORMAL")[0];
    assert!(
        (n - Vec3::new(0.25, 0.0, 1.0).normalize()).length() < 1e-6,
        "{n}"
    );

    let node_weights = morphed("node-weights", json!({"mesh": 0, "weights": [1.0, 0.0]}));
    assert_eq!(
        node_weights.triangles[0].positions,
        [
            Vec3::ZERO,
            Vec3::new(2.0, 0.0, 0.0),
            Vec3::new(0.0, 1.0, 0.0)
        ]
    );
}

/// Two joints: the root translated by (2, 0, 0), its child rotated 90 degrees about Z and scaled
/// (2, 1, 1) at (0, 1, 0); inverse bind matrices undo the rest pose of the child. The mesh
/// node's own translation (100 m) is ignored (§3.7.3); normals go by the inverse transpose.
fn skinned_scene(dir: &TempDir, name: &str, extra_nodes: Value, animations: Value) -> Scene {
    let positions = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
    let mut b = GltfBuffer::default();
    let p = b.vec3(&positions);
    let normal = b.vec3(&[[0.0, 0.0, 1.0], [1.0, 0.0, 1.0], [1.0, 1.0, 1.0]]);
    let joints: Vec<u8> = [[0u8, 1, 0, 0], [1, 0, 0, 0], [1, 0, 0, 0]]
        .iter()
        .flatten()
        .copied()
        .collect();
    let joints_view = b.view(&joints);
    let joints = b.accessor(json!({"bufferView": joints_view, "componentType": 5121,
        "count": 3, "type": "VEC4"}));
    let weights = [
        [0.5f32, 0.5, 0.0, 0.0],
        [1.0, 0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0, 0.0],
    ];
    let weights = b.floats(weights.as_flattened(), 4);
    let inverse_bind = [
        Mat4::IDENTITY,
        Mat4::from_translation(Vec3::new(0.0, -1.0, 0.0)),
    ];
    let ibm_view = b.view(&f32_bytes(
        inverse_bind
            .iter()
            .flat_map(|m| m.to_cols_array())
            .collect::<Vec<_>>()
            .iter(),
    ));
    let ibm = b.accessor(
        json!({"bufferView": ibm_view, "componentType": 5126, "count": 2,
        "type": "MAT4"}),
    );
    let meshes = json!([{"primitives": [{"attributes": {"POSITION": p, "NORMAL": normal,
        "JOINTS_0": joints, "WEIGHTS_0": weights}}]}]);
    let r = Quat::from_rotation_z(std::f32::consts::FRAC_PI_2);
    let mut nodes = json!([
        {"mesh": 0, "skin": 0, "translation": [100.0, 0.0, 0.0]},
        {"translation": [2.0, 0.0, 0.0], "children": [2]},
        {"translation": [0.0, 1.0, 0.0], "rotation": [r.x, r.y, r.z, r.w], "scale": [2.0, 1.0, 1.0]},
    ]);
    if let (Some(nodes), Some(extra)) = (nodes.as_array_mut(), extra_nodes.as_array()) {
        nodes.extend(extra.iter().cloned());
    }
    let mut extra = json!({"skins": [{"joints": [1, 2], "inverseBindMatrices": ibm}]});
    if !animations.is_null() {
        extra["animations"] = animations;
    }
    write(b, dir, name, meshes, nodes, extra)
}

#[test]
fn skinned_meshes_take_their_node_pose() {
    let dir = TempDir::new("skin");
    let scene = skinned_scene(&dir, "skin", json!([]), Value::Null);
    // Joint matrices: J0 = T(2,0,0); J1 = T(2,0,0) T(0,1,0) R_z(90) S(2,1,1) T(0,-1,0).
    let r = Mat4::from_rotation_z(std::f32::consts::FRAC_PI_2);
    let j0 = Mat4::from_translation(Vec3::new(2.0, 0.0, 0.0));
    let j1 = j0
        * Mat4::from_translation(Vec3::Y)
        * r
        * Mat4::from_scale(Vec3::new(2.0, 1.0, 1.0))
        * Mat4::from_translation(-Vec3::Y);
    // J0 (x, y) = (x + 2, y); J1 (x, y) = T(2,1,0) R S (x, y - 1) = (3 - y, 1 + 2x).
    // Vertex 0, half and half: ((2, 0) + (3, 1)) / 2; vertices 1 and 2 by J1 alone.
    let expected = [
        Vec3::new(2.5, 0.5, 0.0),
        Vec3::new(3.0, 3.0, 0.0),
        Vec3::new(2.0, 1.0, 0.0),
    ];
    let t = &scene.triangles[0];
    for (p, e) in t.positions.iter().zip(expected) {
        assert!(
            (*p - e).length() < 1e-6,
            "{:?} against {expected:?}",
            t.positions
        );
    }
    // Vertex 2 by J1 alone: the normal (1, 1, 1) through the inverse transpose of R S,
    // R S^-1 (1, 1, 1) = R (0.5, 1, 1) = (-1, 0.5, 1).
    let linear = Mat3::from_mat4(j1);
    let n_expected = (linear.inverse().transpose() * Vec3::ONE).normalize();
    let n = t.normals.expect("NORMAL")[2];
    assert!((n - n_expected).length() < 1e-6, "{n} against {n_expected}");
    assert!(
        (n - Vec3::new(-1.0, 0.5, 1.0).normalize()).length() < 1e-6,
        "{n}"
    );
    assert_eq!(scene.stats.unused_animated_nodes, 0);
}

/// Animations that are never played are counted: morph weights and a skeleton's joints.
#[test]
fn unplayed_morph_and_skeleton_animations_are_counted() {
    let dir = TempDir::new("unplayed");
    // The animation's accessors go after the skinned scene's, in a second buffer.
    let mut anim_bytes = f32_bytes(&[0.0, 1.0]);
    anim_bytes.extend(f32_bytes(&[
        0.0,
        0.0,
        0.0,
        1.0,
        0.0,
        0.0,
        FRAC_1_SQRT_2,
        FRAC_1_SQRT_2,
    ]));
    let path_json = |scene_json: &mut Value| {
        let views = scene_json["bufferViews"].as_array_mut().unwrap();
        let view = views.len();
        views.push(json!({"buffer": 1, "byteOffset": 0, "byteLength": 8}));
        views.push(json!({"buffer": 1, "byteOffset": 8, "byteLength": 32}));
        let accessors = scene_json["accessors"].as_array_mut().unwrap();
        let input = accessors.len();
        accessors.push(
            json!({"bufferView": view, "componentType": 5126, "count": 2,
            "type": "SCALAR", "min": [0.0], "max": [1.0]}),
        );
        accessors.push(
            json!({"bufferView": view + 1, "componentType": 5126, "count": 2,
            "type": "VEC4"}),
        );
        scene_json["buffers"]
            .as_array_mut()
            .unwrap()
            .push(json!({"byteLength": anim_bytes.len(), "uri": data_uri(&anim_bytes)}));
        scene_json["animations"] = json!([{"samplers": [{"input": input, "output": input + 1}],
            "channels": [{"sampler": 0, "target": {"node": 2, "path": "rotation"}}]}]);
    };
    let scene = skinned_scene(&dir, "skin", json!([]), Value::Null);
    let path = dir.path("skin.gltf");
    let mut gltf: Value = serde_json::from_slice(&std::fs::read(&path).unwrap()).unwrap();
    path_json(&mut gltf);
    std::fs::write(&path, serde_json::to_vec(&gltf).unwrap()).unwrap();
    let animated = Scene::load(&path, None).expect("animated skin loads");
    // The joint's rotation is not played: the triangles stay in the node pose.
    assert_eq!(triangle_bits(&animated), triangle_bits(&scene));
    assert_eq!(animated.stats.unused_animated_nodes, 1);
}
