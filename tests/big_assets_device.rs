//! Big assets (issue 11, item 6): a ~2M-triangle sphere (BVH depth 68) loads and renders on the default device
//! (lavapipe: its 128 MiB maxStorageBufferRange holds the 96 MB triangle buffer) and its image
//! matches the same sphere at a low tessellation.
//!
//! The full-size test takes minutes on 2 cores (import, BVH build and upload in the debug build),
//! so it is ignored by default:
//!
//! ```sh
//! cargo test --release --locked --test big_assets -- --ignored
//! ```

mod common;

use serde_json::json;
use sppm::scene::Scene;

use common::{device, render, settings, TempDir};

/// A unit latitude-longitude sphere of `segments` around and `segments / 2` rings:
/// `2 segments (segments / 2 - 1)` triangles, counter-clockwise seen from outside, lit by a sun
/// only (no other surface, a black sky: no photon reaches the camera's visible points, so the
/// image is direct light alone), seen by the automatic camera.
fn sphere_scene(dir: &TempDir, segments: u32) -> Scene {
    let rings = segments / 2;
    let mut positions: Vec<f32> = Vec::new();
    for ring in 0..=rings {
        let theta = std::f64::consts::PI * ring as f64 / rings as f64;
        for k in 0..segments {
            let phi = 2.0 * std::f64::consts::PI * k as f64 / segments as f64;
            let (s, c) = (theta.sin(), theta.cos());
            positions.extend([s * phi.cos(), c, -s * phi.sin()].map(|v| v as f32));
        }
    }
    let vertex = |ring: u32, k: u32| ring * segments + k % segments;
    let mut indices: Vec<u32> = Vec::new();
    for ring in 0..rings {
        for k in 0..segments {
            let (a, b) = (vertex(ring, k), vertex(ring, k + 1));
            let (c, d) = (vertex(ring + 1, k), vertex(ring + 1, k + 1));
            if ring > 0 {
                indices.extend([a, c, b]);
            }
            if ring + 1 < rings {
                indices.extend([b, c, d]);
            }
        }
    }
    let mut buffer = common::gltf::GltfBuffer::default();
    let (position, index) = (
        buffer.bounded_floats(&positions, 3),
        buffer.u32_indices(&indices),
    );
    let gltf = buffer.with_members(json!({
        "asset": {"version": "2.0"},
        "extensionsUsed": ["KHR_lights_punctual"],
        "extensions": {"KHR_lights_punctual": {"lights": [
            {"type": "directional", "intensity": 3.0}]}},
        "scene": 0,
        "scenes": [{"nodes": [0, 1]}],
        "nodes": [{"mesh": 0},
            {"extensions": {"KHR_lights_punctual": {"light": 0}},
             "rotation": [-0.3826834, 0.0, 0.0, 0.9238795]}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": position}, "indices": index,
            "material": 0}]}],
        "materials": [{"pbrMetallicRoughness": {"baseColorFactor": [0.8, 0.8, 0.8, 1.0],
            "metallicFactor": 0.0, "roughnessFactor": 1.0}}],
    }));
    let path = dir.path(&format!("sphere-{segments}.gltf"));
    std::fs::write(&path, serde_json::to_vec(&gltf).unwrap()).unwrap();
    let scene = Scene::load(&path, None).expect("sphere loads");
    assert_eq!(
        scene.triangles.len() as u32,
        2 * segments * (rings - 1),
        "triangles of the {segments}-segment sphere"
    );
    scene
}

/// Mean radiance of the image (all channels).
fn mean(image: &sppm::output::Image) -> f64 {
    let values: Vec<f64> = image.pixels.iter().flatten().map(|&v| v as f64).collect();
    values.iter().sum::<f64>() / values.len() as f64
}

/// The fine sphere's image against the coarse one's: the same camera ray samples (same seed),
/// direct light only, so they differ only by the facets (the 128-segment sphere's area is within
/// (2 pi / 128)^2 / 6 = 0.04% of the true sphere's) and at the silhouette: the means agree
/// within 1%.
fn fine_matches_coarse(fine_segments: u32) {
    let Some(ctx) = device() else { return };
    let dir = TempDir::new("big");
    let coarse = sphere_scene(&dir, 128);
    let fine = sphere_scene(&dir, fine_segments);
    let s = || settings(48, 48, 4096);
    let coarse_image = render(&ctx, &coarse, s(), 2).image;
    let fine_image = render(&ctx, &fine, s(), 2).image;
    common::assert_finite(&fine_image);
    let (a, b) = (mean(&fine_image), mean(&coarse_image));
    // Lambert 0.8 under 3 lux: at most 0.8 / pi * 3 = 0.764 cd/m^2 anywhere.
    let peak = fine_image
        .pixels
        .iter()
        .flatten()
        .fold(0.0f32, |m, &v| m.max(v));
    assert!(
        peak > 0.5 && peak <= 0.8 / std::f32::consts::PI * 3.0 * 1.0001,
        "{peak}"
    );
    assert!((a / b - 1.0).abs() < 0.01, "fine mean {a}, coarse {b}");
    common::assert_no_validation_messages(&ctx);
}

/// The check at a size that runs in the default suite (1024 segments: 1 046 528 triangles would
/// be slow; 512: 261 120).
#[test]
fn tessellated_sphere_matches_a_coarse_one() {
    fine_matches_coarse(512);
}

/// 2 000 000 triangles (2 x 1414 x 706 = 1 996 568): within lavapipe's 128 MiB
/// maxStorageBufferRange (48 bytes a triangle, 96 MB).
#[test]
#[ignore = "minutes on 2 cores: cargo test --release --locked --test big_assets -- --ignored"]
fn two_million_triangles_render() {
    fine_matches_coarse(1414);
}
