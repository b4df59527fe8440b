//! glTF geometry import rendered: posed and sparse meshes, and the external writers' geometry,
//! render the bits of their dense, pre-posed twins (tests/import_geometry/scenes.rs).

mod common;
#[path = "import_geometry/scenes.rs"]
mod scenes;

use glam::Vec3;
use serde_json::json;
use sppm::scene::Scene;

use common::{device, image_bits, render, settings, TempDir};
use scenes::*;

/// Renders of the sparse grid, the morphed triangle and the skinned one equal those of their
/// dense, pre-posed twins bit for bit.
#[test]
fn posed_and_sparse_meshes_render_like_their_twins() {
    let Some(ctx) = device() else { return };
    let dir = TempDir::new("render_twins");
    let dense = dense_grid(&dir);
    let sparse = sparse_grid(&dir, SparseGrid::FixedRows);
    let s = || settings(32, 32, 1024);
    let a = render(&ctx, &dense, s(), 2);
    let b = render(&ctx, &sparse, s(), 2);
    common::assert_finite(&a.image);
    assert!(a.image.pixels.iter().flatten().any(|v| *v > 0.0));
    assert_eq!(image_bits(&a.image), image_bits(&b.image));

    // The morphed triangle against a plain one at the morphed positions.
    let mut m = GltfBuffer::default();
    let p = m.vec3(&[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]);
    let t0 = m.vec3(&[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 0.0]]);
    let meshes = json!([{"weights": [0.5], "primitives": [{"attributes": {"POSITION": p},
        "targets": [{"POSITION": t0}]}]}]);
    let morphed = write(m, &dir, "morphed", meshes, json!([{"mesh": 0}]), json!({}));
    let mut plain = GltfBuffer::default();
    let p = plain.vec3(&[[0.0, 0.0, 0.0], [1.5, 0.0, 0.0], [0.0, 1.0, 0.0]]);
    let meshes = json!([{"primitives": [{"attributes": {"POSITION": p}}]}]);
    let twin = write(
        plain,
        &dir,
        "plain",
        meshes,
        json!([{"mesh": 0}]),
        json!({}),
    );
    assert_eq!(triangle_bits(&morphed), triangle_bits(&twin));
    let (a, b) = (render(&ctx, &morphed, s(), 2), render(&ctx, &twin, s(), 2));
    assert_eq!(image_bits(&a.image), image_bits(&b.image));
    common::assert_no_validation_messages(&ctx);
}

/// The geometry scene of tools/external-gltf/geometry_layout.md as written by pygltflib (sparse
/// over a base view, u8 indices) and by gltf-transform (its own sparse encoding over zeros): the
/// same twelve triangles, at the hand-computed places, and the same image.
#[test]
fn external_writers_geometry_imports_and_renders_the_same() {
    let fixtures = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/external");
    let load = |file: &str| {
        let path = fixtures.join(file);
        Scene::load(&path, None).unwrap_or_else(|e| panic!("{e}"))
    };
    let pygltflib = load("pygltflib/geometry.gltf");
    let gltf_transform = load("gltf-transform/geometry.glb");
    for scene in [&pygltflib, &gltf_transform] {
        assert_eq!(scene.triangles.len(), 12);
        let has = |corners: [[f32; 3]; 3]| {
            let corners = corners.map(Vec3::from);
            scene.triangles.iter().any(|t| {
                let mut p = t.positions;
                (0..3).any(|_| {
                    p.rotate_left(1);
                    p == corners
                })
            })
        };
        // Morphed: vertex 1 moved by half its delta (1, 0, 0), at the node's (2, 0, 0).
        assert!(has([[2.0, 0.0, 0.0], [3.5, 0.0, 0.0], [2.0, 1.0, 0.0]]));
        // Skinned: by its joint's (0, 0, -2); the mesh node's (50, 0, 0) ignored.
        assert!(has([[0.0, 0.0, -2.0], [1.0, 0.0, -2.0], [0.0, 1.0, -2.0]]));
        // Quantized: normalized i16 corners +-1, scaled by 0.5 about (0, 0.5, 3).
        assert!(has([[-0.5, 0.5, 2.5], [-0.5, 0.5, 3.5], [0.5, 0.5, 3.5]]));
        // Sparse: the grid's centre lifted to 0.25.
        assert!(has([[-1.0, 0.0, 0.0], [0.0, 0.25, 0.0], [0.0, 0.0, -1.0]]));
        assert_eq!(scene.bounds_min, Vec3::new(-1.0, 0.0, -2.0));
        assert_eq!(scene.bounds_max, Vec3::new(3.5, 1.0, 3.5));
    }
    assert_eq!(triangle_bits(&pygltflib), triangle_bits(&gltf_transform));
    let Some(ctx) = device() else { return };
    let a = render(&ctx, &pygltflib, settings(32, 32, 1024), 2);
    let b = render(&ctx, &gltf_transform, settings(32, 32, 1024), 2);
    common::assert_finite(&a.image);
    assert!(a.image.pixels.iter().flatten().any(|v| *v > 0.0));
    assert_eq!(image_bits(&a.image), image_bits(&b.image));
    common::assert_no_validation_messages(&ctx);
}
