//! Camera effects (DESIGN.md §5) rendered: thin-lens depth of field and motion blur from glTF
//! animations. Edge widths against the thin-lens circle of confusion, a translating emitter
//! against its analytic smear, animated poses, and determinism. Scenes: tests/camera/scenes.rs.

mod common;
#[path = "camera/scenes.rs"]
mod scenes;

use glam::{Quat, Vec3};
use serde_json::{json, Value};
use sppm::render::{RenderSettings, Renderer};
use sppm::scene::Scene;

use common::*;
use scenes::*;

// ---------------------------------------------------------------------------------------------
// scene builder

/// Image 64 x 16, tan(xfov/2) = 1, tan(yfov/2) = 1/4: square pixels of 1/32 in tangent units.
const WIDTH: u32 = 64;

const HEIGHT: u32 = 16;

const TAN_X: f64 = 1.0;

const PIXELS_PER_TAN: f64 = WIDTH as f64 / (2.0 * TAN_X);

/// Emissive half-plane `x > edge_tan * depth` at distance `depth` (facing the camera), seen by a
/// camera with the given node extras.
fn edge_scene(
    dir: &TempDir,
    name: &str,
    depth: f32,
    edge_tan: f32,
    extras: Option<Value>,
) -> Scene {
    let mut g = Gltf::default();
    let (x0, z) = (edge_tan * depth, -depth);
    let far = 100.0 * depth;
    let mesh = g.quad(
        [[x0, -far, z], [far, -far, z], [far, far, z], [x0, far, z]],
        1.0,
    );
    g.node(json!({"name": "plane", "mesh": mesh}), true);
    g.camera(extras);
    let path = write(dir, name, &g.to_json(yfov()));
    Scene::load(&path, None).expect("edge scene loads")
}

/// Column profile: the mean of every row, per column (channel R).
fn column_profile(image: &sppm::output::Image) -> Vec<f64> {
    (0..image.width)
        .map(|x| {
            (0..image.height)
                .map(|y| image.get(x, y)[0] as f64)
                .sum::<f64>()
                / image.height as f64
        })
        .collect()
}

/// Where the profile (values at pixel centres x + 0.5, linearly interpolated) first reaches
/// `level`, in pixels.
fn crossing(profile: &[f64], level: f64) -> f64 {
    for (i, w) in profile.windows(2).enumerate() {
        if w[0] < level && w[1] >= level {
            return i as f64 + 0.5 + (level - w[0]) / (w[1] - w[0]);
        }
    }
    panic!("profile never reaches {level}: {profile:?}");
}

/// 10-90% width of a rising edge from 0 to 1, in pixels.
fn edge_width(profile: &[f64]) -> f64 {
    crossing(profile, 0.9) - crossing(profile, 0.1)
}

// ---------------------------------------------------------------------------------------------
// thin lens

/// A plane exactly at the focus distance is as sharp through the lens as through the pinhole.
#[test]
fn plane_at_the_focus_distance_stays_sharp() {
    let Some(ctx) = device() else { return };
    let dir = TempDir::new("lens-focus");
    // Edge at column 35.2: the box filter alone spreads it over 1.375 px (10-90%).
    let edge_tan = 0.1;
    let pinhole = edge_scene(&dir, "pinhole.gltf", 1.0, edge_tan, None);
    let lens_extras = json!({"aperture_radius": 0.25, "focus_distance": 1.0});
    let lens = edge_scene(&dir, "lens.gltf", 1.0, edge_tan, Some(lens_extras));
    assert!(lens.camera.lens.is_some());
    let sharp = render(&ctx, &pinhole, settings_for(WIDTH, HEIGHT), 64);
    let focused = render(&ctx, &lens, settings_for(WIDTH, HEIGHT), 64);
    assert_finite(&focused.image);
    let (w_pinhole, w_lens) = (
        edge_width(&column_profile(&sharp.image)),
        edge_width(&column_profile(&focused.image)),
    );
    eprintln!("edge width: pinhole {w_pinhole:.3} px, lens focused on the plane {w_lens:.3} px");
    assert!(
        (w_pinhole - 1.375).abs() <= 0.1,
        "pinhole edge width {w_pinhole} px, box filter predicts 1.375"
    );
    assert!(
        (w_lens - w_pinhole).abs() <= 0.1,
        "in-focus edge width {w_lens} px against the pinhole's {w_pinhole} px (tolerance 0.1 px)"
    );
    assert_no_validation_messages(&ctx);
}

/// Fraction of a uniform disc of radius 1 on the side x < s of a line (|s| <= 1).
fn disc_fraction_below(s: f64) -> f64 {
    let s = s.clamp(-1.0, 1.0);
    0.5 + (s * (1.0 - s * s).sqrt() + s.asin()) / std::f64::consts::PI
}

/// An out-of-focus edge spreads over the circle of confusion of the thin-lens formula: a point at
/// depth z seen through a lens of radius a focused at f is a disc of diameter 2a|1/f - 1/z| in
/// tangent units (pbrt-v4 §5.2.3, similar triangles through the focus plane).
#[test]
fn out_of_focus_edge_spreads_over_the_circle_of_confusion() {
    let Some(ctx) = device() else { return };
    let dir = TempDir::new("lens-blur");
    let (aperture, focus, depth, edge_tan) = (0.25f64, 1.0f64, 4.0f64, 0.1f64);
    let extras = json!({"aperture_radius": aperture, "focus_distance": focus});
    let scene = edge_scene(
        &dir,
        "blur.gltf",
        depth as f32,
        edge_tan as f32,
        Some(extras),
    );
    let out = render(&ctx, &scene, settings_for(WIDTH, HEIGHT), 128);
    assert_finite(&out.image);
    let measured = edge_width(&column_profile(&out.image));

    // Predicted profile: at film position u (pixels) the emitting fraction of the CoC disc
    // centred there, averaged over the pixel (box filter), sampled at the pixel centres.
    let coc_px = 2.0 * aperture * (1.0 / focus - 1.0 / depth).abs() * PIXELS_PER_TAN;
    let edge_px = (edge_tan + TAN_X) * PIXELS_PER_TAN;
    let steps = 1000;
    let predicted: Vec<f64> = (0..WIDTH)
        .map(|x| {
            (0..steps)
                .map(|k| {
                    let u = x as f64 + (k as f64 + 0.5) / steps as f64;
                    1.0 - disc_fraction_below((edge_px - u) / (0.5 * coc_px))
                })
                .sum::<f64>()
                / steps as f64
        })
        .collect();
    let expected = edge_width(&predicted);
    eprintln!(
        "CoC diameter {coc_px:.2} px; edge 10-90% width measured {measured:.3} px, predicted \
         {expected:.3} px ({:+.2}%)",
        100.0 * (measured / expected - 1.0)
    );
    assert!(
        (measured - expected).abs() <= 0.03 * expected,
        "edge width {measured} px, thin-lens CoC predicts {expected} px (tolerance 3%)"
    );
    assert_no_validation_messages(&ctx);
}

// ---------------------------------------------------------------------------------------------
// motion blur

/// Length of the overlap of [a0, a1] and [b0, b1].
fn overlap(a0: f64, a1: f64, b0: f64, b1: f64) -> f64 {
    (a1.min(b1) - a0.max(b0)).max(0.0)
}

/// An emissive square translating along x over the shutter, seen directly: the image is the
/// time average of its coverage of each pixel.
#[test]
fn translating_emitter_matches_the_analytic_smear() {
    let Some(ctx) = device() else { return };
    let dir = TempDir::new("motion-smear");
    // Square of side 0.5 at depth 2 (8 px), from x = -0.6 to x = 0.2 over the shutter (12.8 px).
    let (depth, side, x_start, x_end) = (2.0f64, 0.5f64, -0.6f64, 0.2f64);
    let (y_low, shutter) = (-0.23f64, [0.5f32, 1.5f32]);
    let mut g = Gltf::default();
    let (s, y0, z) = (side as f32, y_low as f32, -depth as f32);
    let mesh = g.quad(
        [[0.0, y0, z], [s, y0, z], [s, y0 + s, z], [0.0, y0 + s, z]],
        1.0,
    );
    let square = g.node(json!({"name": "square", "mesh": mesh}), true);
    // Keyframes beyond the shutter: the motion is linear throughout it.
    let (k0, k1) = (0.0f32, 2.0f32);
    let at = |t: f32| {
        x_start + (x_end - x_start) * ((t - shutter[0]) / (shutter[1] - shutter[0])) as f64
    };
    let (xa, xb) = (at(k0) as f32, at(k1) as f32);
    g.animate(
        square,
        "translation",
        &[k0, k1],
        &[xa, 0.0, 0.0, xb, 0.0, 0.0],
        "LINEAR",
    );
    g.camera(None);
    g.scene_extras = Some(json!({"shutter": shutter}));
    let path = write(&dir, "smear.gltf", &g.to_json(yfov()));
    let scene = Scene::load(&path, None).expect("motion scene loads");
    let motion = scene
        .motion
        .as_ref()
        .expect("the square moves over the shutter");
    assert_eq!(motion.animated_nodes().count(), 1);

    // Per pixel: y coverage fraction x time average of the x coverage fraction (exact overlap at
    // 4000 midpoint times: the integrand is piecewise linear in t).
    let pixel_tan = 1.0 / PIXELS_PER_TAN;
    let times = 4000;
    let mut analytic = Vec::new();
    for y in 0..HEIGHT {
        let tan_top = TAN_Y - y as f64 * pixel_tan;
        let y_cover = overlap(
            tan_top - pixel_tan,
            tan_top,
            y_low / depth,
            (y_low + side) / depth,
        ) / pixel_tan;
        for x in 0..WIDTH {
            let tan_left = -TAN_X + x as f64 * pixel_tan;
            let x_cover = (0..times)
                .map(|k| {
                    let t = shutter[0] as f64
                        + (shutter[1] - shutter[0]) as f64 * (k as f64 + 0.5) / times as f64;
                    let left = at(t as f32) / depth;
                    overlap(tan_left, tan_left + pixel_tan, left, left + side / depth)
                })
                .sum::<f64>()
                / (times as f64 * pixel_tan);
            analytic.push(y_cover * x_cover);
        }
    }
    // (relative L1 error, worst pixel) of the current image.
    let errors = |image: &sppm::output::Image| {
        let (mut abs_error, mut worst) = (0.0f64, 0.0f64);
        for (got, expected) in image.pixels.iter().zip(&analytic) {
            let e = (got[0] as f64 - expected).abs();
            abs_error += e;
            worst = worst.max(e);
        }
        (abs_error / analytic.iter().sum::<f64>(), worst)
    };

    let mut renderer = Renderer::new(&ctx, &scene, settings_for(WIDTH, HEIGHT)).expect("renderer");
    let mut measured = Vec::new();
    for iterations in [128, 512] {
        renderer
            .render(Some(iterations), None, |_| Ok(false))
            .expect("render");
        let image = renderer.resolve().expect("resolve").image;
        assert_finite(&image);
        let (relative, worst) = errors(&image);
        eprintln!(
            "motion smear after {iterations} iterations: relative L1 error {:.3}%, worst pixel \
             {worst:.4} (emission 1)",
            100.0 * relative
        );
        measured.push((relative, worst));
    }
    let [(early, _), (late, worst)] = measured[..] else {
        unreachable!()
    };
    assert!(
        late <= 0.015,
        "relative L1 error {late} > 1.5% after 512 iterations"
    );
    assert!(
        worst <= 0.03,
        "a pixel is {worst} off its analytic smear (> 0.03)"
    );
    // Stratified times and jitter: 4x the iterations cut the error well below 1/2 (no bias floor).
    assert!(
        late <= 0.6 * early,
        "error {early} -> {late} from 128 to 512 iterations: not converging to the time average"
    );
    assert_no_validation_messages(&ctx);
}

/// A rotating parent (LINEAR slerp) with a STEP-scaled child carrying the mesh, a point light
/// child and a translating camera: posed as the glTF node chain says, and rendered finite.
#[test]
fn nested_rotation_and_scale_animation_poses_and_renders_finite() {
    let dir = TempDir::new("motion-nested");
    let mut g = Gltf::default();
    let mesh = g.quad(
        [
            [-0.5, -0.5, 0.0],
            [0.5, -0.5, 0.0],
            [0.5, 0.5, 0.0],
            [-0.5, 0.5, 0.0],
        ],
        2.0,
    );
    let child = g.node(
        json!({"name": "child", "mesh": mesh, "translation": [1.0, 0.0, 0.0]}),
        false,
    );
    let bulb = g.node(
        json!({"name": "bulb", "translation": [1.0, 1.0, 0.0],
               "extensions": {"KHR_lights_punctual": {"light": 0}}}),
        false,
    );
    let parent = g.node(
        json!({"name": "parent", "children": [child, bulb], "translation": [0.0, 0.0, -3.0]}),
        true,
    );
    let camera = g.camera(None);
    let q = Quat::from_rotation_y(std::f32::consts::FRAC_PI_2);
    g.animate(
        parent,
        "rotation",
        &[0.0, 1.0],
        &[0.0, 0.0, 0.0, 1.0, q.x, q.y, q.z, q.w],
        "LINEAR",
    );
    g.animate(
        child,
        "scale",
        &[0.0, 0.5],
        &[1.0, 1.0, 1.0, 2.0, 2.0, 2.0],
        "STEP",
    );
    g.animate(
        camera,
        "translation",
        &[0.0, 1.0],
        &[0.0, 0.0, 0.0, 0.0, 0.2, 0.0],
        "LINEAR",
    );
    g.scene_extras = Some(json!({"shutter": [0.0, 1.0]}));
    let mut gltf = g.to_json(yfov());
    gltf["extensionsUsed"] = json!(["KHR_lights_punctual"]);
    gltf["extensions"] =
        json!({"KHR_lights_punctual": {"lights": [{"type": "point", "intensity": 1.0}]}});
    let path = write(&dir, "nested.gltf", &gltf);
    let scene = Scene::load(&path, None).expect("nested animation loads");
    assert_eq!(
        scene.motion.as_ref().map(|m| m.animated_nodes().count()),
        Some(3)
    );

    // At t = 0.75: parent rotated 67.5 degrees about +Y (slerp), child scaled 2 (the STEP key at
    // 0.5), camera at y = 0.15. Vertex 0 (-0.5, -0.5, 0) -> child: (1 - 1, -1, 0) -> parent.
    let posed = scene.at_time(0.75);
    let rotation = Quat::from_rotation_y(0.75 * std::f32::consts::FRAC_PI_2);
    let expected = Vec3::new(0.0, 0.0, -3.0) + rotation * Vec3::new(0.0, -1.0, 0.0);
    let got = posed.triangles[0].positions[0];
    assert!(
        (got - expected).length() < 1e-5,
        "vertex at t=0.75 {got}, expected {expected}"
    );
    let corner = posed.triangles[0].positions[1]; // (0.5, -0.5, 0) -> (2, -1, 0)
    let expected = Vec3::new(0.0, 0.0, -3.0) + rotation * Vec3::new(2.0, -1.0, 0.0);
    assert!(
        (corner - expected).length() < 1e-5,
        "vertex {corner}, expected {expected}"
    );
    let light = posed.point_lights[0].position;
    let expected = Vec3::new(0.0, 0.0, -3.0) + rotation * Vec3::new(1.0, 1.0, 0.0);
    assert!(
        (light - expected).length() < 1e-5,
        "point light {light}, expected {expected}"
    );
    let eye = posed.camera.world_from_camera.w_axis.truncate();
    assert!(
        (eye - Vec3::new(0.0, 0.15, 0.0)).length() < 1e-6,
        "camera at {eye}"
    );
    // Before the STEP key the scale is 1.
    let early = scene.at_time(0.25).triangles[0].positions[1];
    let expected = Vec3::new(0.0, 0.0, -3.0)
        + Quat::from_rotation_y(0.25 * std::f32::consts::FRAC_PI_2) * Vec3::new(1.5, -0.5, 0.0);
    assert!(
        (early - expected).length() < 1e-5,
        "vertex at t=0.25 {early}, expected {expected}"
    );

    let Some(ctx) = device() else { return };
    let out = render(&ctx, &scene, settings_for(16, 16), 8);
    assert_finite(&out.image);
    assert!(out.image.mean_all() > 0.0, "the emitter is seen");
    assert_no_validation_messages(&ctx);
}

/// Shutter times and lens points come from (seed, iteration): the same seed gives the same bits,
/// another seed another image.
#[test]
fn motion_and_lens_renders_are_deterministic() {
    let Some(ctx) = device() else { return };
    let dir = TempDir::new("determinism");
    let lens = json!({"aperture_radius": 0.1, "focus_distance": 0.5});
    let translation: Animation = (
        "translation",
        &[0.0, 1.0],
        &[0.0, 0.0, 0.0, 0.5, 0.0, 0.0],
        "LINEAR",
    );
    let gltf = scene_with(
        Some(lens),
        Some(json!({"shutter": [0.0, 1.0]})),
        Some(translation),
    );
    let scene = Scene::load(&write(&dir, "both.gltf", &gltf), None).expect("loads");
    let run = |seed: u32| {
        let settings = RenderSettings {
            seed,
            ..settings_for(16, 16)
        };
        render(&ctx, &scene, settings, 6).image
    };
    let (a, b, c) = (run(3), run(3), run(4));
    assert_finite(&a);
    assert!(a.mean_all() > 0.0, "the emitter is seen");
    assert_eq!(a.pixels, b.pixels, "same seed, different bits");
    assert_ne!(a.pixels, c.pixels, "another seed, the same image");
    assert_no_validation_messages(&ctx);
}
