//! Camera effects (DESIGN.md §5) without a device: the animation import (nested rotation/scale,
//! STEP/LINEAR, lights on animated nodes, texture coordinates of a moving mesh), bad
//! camera-effect input, the plan, and the stratification of lens samples and shutter times.
//! Scenes are written from code into a temp dir (tests/camera/scenes.rs); renders: camera_device.rs.

mod common;
#[path = "camera/scenes.rs"]
mod scenes;

use glam::{Quat, Vec3};
use serde_json::{json, Value};
use sppm::interface::SPEC_HAS_LENS;
use sppm::render::RenderPlan;
use sppm::scene::Scene;

use common::*;
use scenes::*;

// ---------------------------------------------------------------------------------------------
// scene builder

/// Spot and directional lights follow their nodes like point lights: a parent rotating about +X
/// (LINEAR slerp, 90 degrees over the shutter) carries a spot light and a sun (turned a further
/// 90 degrees about +X by its own node); both shine along their node's world -Z at time t.
#[test]
fn spot_and_directional_lights_follow_their_animated_nodes() {
    let dir = TempDir::new("motion-spot");
    let mut g = Gltf::default();
    let mesh = g.quad(
        [
            [-0.5, -0.5, -5.0],
            [0.5, -0.5, -5.0],
            [0.5, 0.5, -5.0],
            [-0.5, 0.5, -5.0],
        ],
        1.0,
    );
    g.node(json!({"mesh": mesh}), true);
    let spot = g.node(
        json!({"name": "spot", "translation": [0.0, 1.0, 0.0],
               "extensions": {"KHR_lights_punctual": {"light": 0}}}),
        false,
    );
    let turn = Quat::from_rotation_x(std::f32::consts::FRAC_PI_2);
    let sun = g.node(
        json!({"name": "sun", "rotation": [turn.x, turn.y, turn.z, turn.w],
               "extensions": {"KHR_lights_punctual": {"light": 1}}}),
        false,
    );
    let parent = g.node(
        json!({"name": "parent", "children": [spot, sun], "translation": [0.0, 0.0, -3.0]}),
        true,
    );
    g.camera(None);
    g.animate(
        parent,
        "rotation",
        &[0.0, 1.0],
        &[0.0, 0.0, 0.0, 1.0, turn.x, turn.y, turn.z, turn.w],
        "LINEAR",
    );
    g.scene_extras = Some(json!({"shutter": [0.0, 1.0]}));
    let mut gltf = g.to_json(yfov());
    gltf["extensionsUsed"] = json!(["KHR_lights_punctual"]);
    gltf["extensions"] = json!({"KHR_lights_punctual": {"lights": [
        {"type": "spot", "intensity": 1.0, "spot": {"outerConeAngle": 0.5}},
        {"type": "directional", "intensity": 1.0}]}});
    let path = write(&dir, "spot.gltf", &gltf);
    let scene = Scene::load(&path, None).expect("animated spot and sun load");
    assert!(scene.motion.is_some(), "the rotating parent carries lights");

    let (s, c) = std::f32::consts::FRAC_PI_4.sin_cos();
    // t = 0.5: the parent is turned theta = 45 degrees about +X, which maps (0, y, z) to
    // (0, y cos - z sin, y sin + z cos). The spot: local -Z -> (0, sin, -cos); its position
    // (0, 1, 0) -> (0, cos, sin), plus the parent's translation. The sun turns 90 + 45 = 135
    // degrees: (0, sin 135, -cos 135) = (0, s, c).
    let posed = scene.at_time(0.5);
    let checks = [
        (
            "spot direction",
            posed.spot_lights[0].direction,
            Vec3::new(0.0, s, -c),
        ),
        (
            "spot position",
            posed.spot_lights[0].position,
            Vec3::new(0.0, c, s - 3.0),
        ),
        (
            "sun direction",
            posed.directional_lights[0].direction,
            Vec3::new(0.0, s, c),
        ),
    ];
    for (what, got, expected) in checks {
        assert!(
            (got - expected).length() < 1e-5,
            "{what} at t=0.5: {got}, expected {expected}"
        );
    }
    // At the shutter's start (the pose the scene is loaded in) the parent is unturned.
    for (what, got, expected) in [
        ("spot", scene.spot_lights[0].direction, Vec3::NEG_Z),
        ("sun", scene.directional_lights[0].direction, Vec3::Y),
    ] {
        assert!(
            (got - expected).length() < 1e-5,
            "{what} direction at t=0: {got}, expected {expected}"
        );
    }
    // The bounds cover the spot light's arc over the shutter: at t = 1 it is at (0, 0, -2).
    assert!(
        scene.bounds_max.z >= -2.0 - 1e-5,
        "bounds {} .. {} miss the spot's path",
        scene.bounds_min,
        scene.bounds_max
    );
}

fn load_error(dir: &TempDir, name: &str, gltf: &Value) -> String {
    let path = write(dir, name, gltf);
    match Scene::load(&path, None) {
        Ok(_) => panic!("{name}: loaded, expected an error"),
        Err(e) => {
            let text = e.to_string();
            assert!(
                text.contains(name),
                "{name}: error does not name the file: {text}"
            );
            text
        }
    }
}

#[test]
fn bad_lens_extras_are_rejected_naming_the_camera_node() {
    let dir = TempDir::new("bad-lens");
    let cases = [
        (
            json!({"aperture_radius": -0.1, "focus_distance": 1.0}),
            "aperture_radius -0.1 must be >= 0",
        ),
        (
            json!({"aperture_radius": 0.1, "focus_distance": 0.0}),
            "focus_distance 0 must be > 0",
        ),
        (
            json!({"aperture_radius": 0.1, "focus_distance": -2.0}),
            "focus_distance -2 must be > 0",
        ),
        (
            json!({"aperture_radius": "wide", "focus_distance": 1.0}),
            "aperture_radius must be a finite number",
        ),
        (json!({"aperture_radius": 0.1}), "needs a focus_distance"),
    ];
    for (i, (extras, message)) in cases.into_iter().enumerate() {
        let name = format!("lens{i}.gltf");
        let text = load_error(&dir, &name, &scene_with(Some(extras), None, None));
        assert!(text.contains("nodes[1] \"cam_node\".extras"), "{text}");
        assert!(text.contains(message), "expected {message:?} in {text}");
    }
    // A zero aperture is a pinhole; a focus distance alone changes nothing.
    for extras in [
        json!({"aperture_radius": 0.0, "focus_distance": 1.0}),
        json!({"focus_distance": 3.0}),
    ] {
        let path = write(&dir, "pinhole.gltf", &scene_with(Some(extras), None, None));
        let scene = Scene::load(&path, None).expect("pinhole loads");
        assert!(scene.camera.lens.is_none());
    }
}

#[test]
fn bad_shutters_are_rejected_naming_the_scene_extras() {
    let dir = TempDir::new("bad-shutter");
    let cases = [
        (json!({"shutter": [1.0]}), "must be [t0, t1]"),
        (json!({"shutter": [0.0, 1.0, 2.0]}), "must be [t0, t1]"),
        (json!({"shutter": [0.0, "late"]}), "must be [t0, t1]"),
        (json!({"shutter": 1.0}), "must be [t0, t1]"),
        (
            json!({"shutter": [2.0, 1.0]}),
            "closes at 1 before it opens at 2",
        ),
    ];
    let translation: Animation = (
        "translation",
        &[0.0, 1.0],
        &[0.0, 0.0, 0.0, 1.0, 0.0, 0.0],
        "LINEAR",
    );
    for (i, (extras, message)) in cases.into_iter().enumerate() {
        let name = format!("shutter{i}.gltf");
        let text = load_error(
            &dir,
            &name,
            &scene_with(None, Some(extras), Some(translation)),
        );
        assert!(text.contains("scenes[0].extras.shutter"), "{text}");
        assert!(text.contains(message), "expected {message:?} in {text}");
    }
    // A zero-length shutter poses the scene once, at that instant: no motion.
    let path = write(
        &dir,
        "instant.gltf",
        &scene_with(
            None,
            Some(json!({"shutter": [0.5, 0.5]})),
            Some(translation),
        ),
    );
    let scene = Scene::load(&path, None).expect("instant shutter loads");
    assert!(scene.motion.is_none());
    assert!((scene.triangles[0].positions[0].x - 0.5).abs() < 1e-6);
    // Without a shutter the animation is not played, and counted.
    let path = write(
        &dir,
        "still.gltf",
        &scene_with(None, None, Some(translation)),
    );
    let scene = Scene::load(&path, None).expect("still scene loads");
    assert!(scene.motion.is_none());
    assert_eq!(scene.stats.unused_animated_nodes, 1);
    assert_eq!(scene.triangles[0].positions[0].x, 0.0);
}

#[test]
fn bad_animation_samplers_are_rejected_naming_the_sampler() {
    let dir = TempDir::new("bad-sampler");
    let shutter = Some(json!({"shutter": [0.0, 1.0]}));
    let cases: [(Animation, &str); 4] = [
        (
            (
                "translation",
                &[0.0, 0.5, 1.0],
                &[0.0, 0.0, 0.0, 1.0, 0.0, 0.0],
                "LINEAR",
            ),
            "output accessor 2: has 2 values for 3 keyframe times",
        ),
        (
            ("translation", &[0.0, 1.0], &[0.0; 6], "CUBICSPLINE"),
            "CUBICSPLINE interpolation is not supported",
        ),
        (
            ("scale", &[1.0, 0.5], &[1.0; 6], "STEP"),
            "keyframe times must increase",
        ),
        (
            ("rotation", &[0.0, 1.0], &[0.0; 8], "LINEAR"),
            "rotation 0 is not a valid quaternion",
        ),
    ];
    for (i, (animation, message)) in cases.into_iter().enumerate() {
        let name = format!("sampler{i}.gltf");
        let text = load_error(
            &dir,
            &name,
            &scene_with(None, shutter.clone(), Some(animation)),
        );
        assert!(
            text.contains("animations[0] channels[0] sampler 0"),
            "{text}"
        );
        assert!(text.contains(message), "expected {message:?} in {text}");
    }
}

/// `sppm info` (RenderPlan::describe) names the lens, the shutter and the animated nodes.
#[test]
fn the_plan_describes_the_camera_effects() {
    let dir = TempDir::new("plan");
    let lens = json!({"aperture_radius": 0.05, "focus_distance": 2.5});
    let translation: Animation = (
        "translation",
        &[0.0, 1.0],
        &[0.0, 0.0, 0.0, 1.0, 0.0, 0.0],
        "LINEAR",
    );
    let gltf = scene_with(
        Some(lens),
        Some(json!({"shutter": [0.0, 0.5]})),
        Some(translation),
    );
    let scene = Scene::load(&write(&dir, "effects.gltf", &gltf), None).expect("loads");
    let settings = settings_for(8, 8);
    let plan = RenderPlan::new(&scene, &settings);
    let lines = plan.describe().join("\n");
    assert!(
        lines.contains("thin lens, aperture radius 0.05 m, focus distance 2.5 m"),
        "{lines}"
    );
    assert!(
        lines.contains(
            "motion blur over the shutter [0, 0.5] s, 1 animated node(s) (nodes[0] \"shape\")"
        ),
        "{lines}"
    );
    assert!(plan.specialization().contains(&(SPEC_HAS_LENS, 1)));

    let still = Scene::load(
        &write(
            &dir,
            "still.gltf",
            &scene_with(None, None, Some(translation)),
        ),
        None,
    )
    .expect("loads");
    let plan = RenderPlan::new(&still, &settings);
    let lines = plan.describe().join("\n");
    assert!(lines.contains("pinhole: lens sampling left out"), "{lines}");
    assert!(
        lines.contains("1 animated node(s) left at their static transform"),
        "{lines}"
    );
    assert!(plan.specialization().contains(&(SPEC_HAS_LENS, 0)));
}

// ---------------------------------------------------------------------------------------------
// sample sequences

/// Real root > 1 of x^(d+1) = x + 1 (Roberts 2018: phi_1 the golden ratio, phi_2 the plastic
/// number).
fn generalised_golden_ratio(d: i32) -> f64 {
    (0..200).fold(2.0f64, |x, _| (1.0 + x).powf(1.0 / (d + 1) as f64))
}

/// Warnock's closed form of the L2 star discrepancy of points in [0,1)^d.
fn l2_star_discrepancy(points: &[Vec<f64>]) -> f64 {
    let (n, d) = (points.len() as f64, points[0].len() as i32);
    let single: f64 = points
        .iter()
        .map(|p| p.iter().map(|x| (1.0 - x * x) / 2.0).product::<f64>())
        .sum();
    let mut pairs = 0.0;
    for a in points {
        for b in points {
            pairs += a
                .iter()
                .zip(b)
                .map(|(x, y)| 1.0 - x.max(*y))
                .product::<f64>();
        }
    }
    (3f64.powi(-d) - 2.0 * single / n + pairs / (n * n)).sqrt()
}

/// The lens steps in lib/camera.glsl are 2^32 phi_4^-3 and 2^32 phi_4^-4, and the (film, lens)
/// points they make with the film's R2 steps are better spread in 4-D than the plain R4
/// sequence, an independent lens point, or the R2 steps reused for the lens.
#[test]
fn lens_samples_are_stratified_jointly_with_the_pixel_jitter() {
    let phi_2 = generalised_golden_ratio(2);
    let phi_4 = generalised_golden_ratio(4);
    let fixed = |a: f64| (a.fract() * 4294967296.0).round() as u64;
    let shader = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/shaders/lib/camera.glsl"
    ))
    .expect("camera.glsl");
    let steps = format!(
        "uvec2({}u, {}u)",
        fixed(phi_4.powi(-3)),
        fixed(phi_4.powi(-4))
    );
    assert!(shader.contains(&steps), "camera.glsl has no {steps}");

    let n = 256;
    let rotation = [0.31, 0.72, 0.13, 0.58];
    let rotated = |p: [f64; 4]| -> Vec<f64> {
        p.iter()
            .zip(rotation)
            .map(|(x, r)| (x + r).fract())
            .collect()
    };
    let kronecker = |alpha: [f64; 4]| -> Vec<Vec<f64>> {
        (0..n)
            .map(|i| rotated(alpha.map(|a| i as f64 * a)))
            .collect()
    };
    let film = [phi_2.powi(-1), phi_2.powi(-2)];
    let ours = l2_star_discrepancy(&kronecker([
        film[0],
        film[1],
        phi_4.powi(-3),
        phi_4.powi(-4),
    ]));
    let r4 = l2_star_discrepancy(&kronecker([1, 2, 3, 4].map(|k| phi_4.powi(-k))));
    let reused = l2_star_discrepancy(&kronecker([film[0], film[1], film[0], film[1]]));
    // An independent lens point (a fixed LCG, so the test is deterministic).
    let mut state = 12345u64;
    let mut uniform = || {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    let independent: Vec<Vec<f64>> = (0..n)
        .map(|i| rotated([i as f64 * film[0], i as f64 * film[1], uniform(), uniform()]))
        .collect();
    let independent = l2_star_discrepancy(&independent);
    eprintln!(
        "4-D L2 star discrepancy of {n} points: R2 + R4[3,4] {ours:.5}, R4 {r4:.5}, \
         independent lens {independent:.5}, R2 reused {reused:.5}"
    );
    assert!(ours < r4 && ours < independent && ours < reused);
}

/// Shutter times follow the R1 sequence: in [t0, t1], and every prefix is stratified (star
/// discrepancy of 64 times below 0.04; independent uniform times give about 0.1).
#[test]
fn shutter_times_are_stratified_over_iterations() {
    let dir = TempDir::new("times");
    let translation: Animation = (
        "translation",
        &[0.0, 1.0],
        &[0.0, 0.0, 0.0, 1.0, 0.0, 0.0],
        "LINEAR",
    );
    let gltf = scene_with(
        None,
        Some(json!({"shutter": [2.0, 3.0]})),
        Some(translation),
    );
    let scene = Scene::load(&write(&dir, "times.gltf", &gltf), None).expect("loads");
    let motion = scene.motion.as_ref().expect("moves");
    for seed in [0, 1, 99] {
        let mut times: Vec<f64> = (0..64)
            .map(|i| motion.time_of_iteration(seed, i) as f64 - 2.0)
            .collect();
        assert!(times.iter().all(|t| (0.0..=1.0).contains(t)), "{times:?}");
        times.sort_by(f64::total_cmp);
        let n = times.len() as f64;
        let star = times
            .iter()
            .enumerate()
            .map(|(i, t)| ((i + 1) as f64 / n - t).max(t - i as f64 / n))
            .fold(0.0, f64::max);
        assert!(star < 0.04, "seed {seed}: star discrepancy {star}");
    }
    assert_ne!(
        motion.time_of_iteration(0, 0),
        motion.time_of_iteration(1, 0),
        "the offset depends on the seed"
    );
}

/// A moving mesh keeps each corner's TEXCOORD_0: its triangles are posed from object-space
/// copies (at load and at every shutter time), whose coordinates must be those of each corner's
/// vertex, also past the first triangle's (an indexed quad: the second triangle uses vertex 3).
#[test]
fn a_moving_textured_mesh_keeps_its_texture_coordinates() {
    let dir = TempDir::new("moving-uv");
    let png = common::gltf::png_bytes(1, 1, png::ColorType::Rgba, &[200, 100, 50, 255]);
    std::fs::write(dir.path("texel.png"), &png).expect("write texture");
    let mut g = Gltf::default();
    let positions = g.floats(
        &[
            -1.0, -1.0, -3.0, 1.0, -1.0, -3.0, 1.0, 1.0, -3.0, -1.0, 1.0, -3.0,
        ],
        "VEC3",
    );
    let uv_values: [[f32; 2]; 4] = [[0.1, 0.2], [0.9, 0.2], [0.9, 0.8], [0.1, 0.7]];
    let uvs = g.buffer.floats(uv_values.as_flattened(), 2);
    let indices = g.buffer.u32_indices(&[0, 1, 2, 0, 2, 3]);
    g.materials.push(
        json!({"pbrMetallicRoughness": {"baseColorTexture": {"index": 0},
                            "metallicFactor": 0.0, "roughnessFactor": 1.0},
                            "emissiveFactor": [1.0, 1.0, 1.0]}),
    );
    g.meshes.push(
        json!({"primitives": [{"attributes": {"POSITION": positions, "TEXCOORD_0": uvs},
                                         "indices": indices, "material": 0}]}),
    );
    let quad = g.node(json!({"mesh": 0}), true);
    g.animate(
        quad,
        "translation",
        &[0.0, 1.0],
        &[0.0, 0.0, 0.0, 0.5, 0.0, 0.0],
        "LINEAR",
    );
    g.camera(None);
    g.scene_extras = Some(json!({"shutter": [0.0, 1.0]}));
    let mut gltf = g.to_json(yfov());
    gltf["textures"] = json!([{"source": 0}]);
    gltf["images"] = json!([{"uri": "texel.png"}]);
    let scene = Scene::load(&write(&dir, "moving-uv.gltf", &gltf), None).expect("scene loads");
    assert!(scene.motion.is_some(), "the quad moves");
    // At the shutter's start the quad is unmoved: each corner's position names its vertex, whose
    // coordinates it must carry, in the loaded scene and re-posed alike.
    let vertices = [[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]];
    for scene in [scene.clone(), scene.at_time(0.0)] {
        assert_eq!(scene.triangles.len(), 2);
        for triangle in &scene.triangles {
            let uvs = triangle.texcoords.expect("texture coordinates");
            for (p, uv) in triangle.positions.iter().zip(uvs) {
                let vertex = vertices
                    .iter()
                    .position(|v| v[0] == p.x && v[1] == p.y)
                    .expect("a corner of the quad");
                assert_eq!(uv.to_array(), uv_values[vertex], "vertex {vertex} at {p}");
            }
        }
    }
}
