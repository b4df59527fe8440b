//! Numerical stability on stiff and extreme cases (DESIGN.md §7 "stability cases"): each test
//! ends with a finite image that is right within a stated tolerance against an analytic answer,
//! a reference, or the same scene at normal settings. Scenes are the bundled ones, rescaled or
//! rebuilt in code (tests/stress/scenes.rs); tolerances are the measured figures with headroom
//! for other seeds and devices (README "Stability cases" lists the measurements).

mod common;
#[path = "stress/scenes.rs"]
mod scenes;

use common::metrics::relative_rmse_of;
use common::*;
use glam::{Mat4, Vec3};
use scenes::*;
use sppm::gpu::GpuContext;
use sppm::output::Image;
use sppm::render::{DirectLighting, RenderOutput, RenderSettings, RenderStats, Renderer};
use sppm::scene::{MaterialKind, Scene, Triangle};

// ---------------------------------------------------------------------------------------------
// helpers

/// Renders and also returns the renderer's statistics (paths cut by the depth limit).
fn render_with_stats(
    ctx: &GpuContext,
    scene: &Scene,
    settings: RenderSettings,
    iterations: u32,
) -> (RenderOutput, RenderStats) {
    let mut renderer = Renderer::new(ctx, scene, settings).expect("renderer");
    renderer
        .render(Some(iterations), None, |_| Ok(false))
        .expect("render");
    (renderer.resolve().expect("resolve"), renderer.stats.clone())
}

/// A glTF camera (looking down its -Z, +Y up) at `eye` looking along `forward`, level (its
/// right axis horizontal).
fn camera_looking(eye: Vec3, forward: Vec3) -> Mat4 {
    let forward = forward.normalize();
    let right = forward.cross(Vec3::Y).normalize();
    Mat4::from_cols(
        right.extend(0.0),
        right.cross(forward).extend(0.0),
        (-forward).extend(0.0),
        eye.extend(1.0),
    )
}

/// The scene with every position (geometry, camera, lights) multiplied by `s`; radiance and
/// intensity unchanged.
fn scaled(scene: &Scene, s: f32) -> Scene {
    let mut out = scene.clone();
    for t in &mut out.triangles {
        t.positions = t.positions.map(|p| p * s);
    }
    for l in &mut out.point_lights {
        l.position *= s;
    }
    let m = out.camera.world_from_camera;
    out.camera.world_from_camera = Mat4::from_cols(
        m.x_axis,
        m.y_axis,
        m.z_axis,
        (m.w_axis.truncate() * s).extend(1.0),
    );
    recompute_bounds(&mut out);
    out
}

fn channel_mean(p: [f32; 3]) -> f64 {
    (p[0] as f64 + p[1] as f64 + p[2] as f64) / 3.0
}

/// Relative RMSE of `image / factor` against `base`.
fn rel_rmse_scaled(image: &Image, factor: f64, base: &Image) -> f64 {
    relative_rmse_of(
        image
            .pixels
            .iter()
            .zip(&base.pixels)
            .flat_map(|(a, b)| (0..3).map(move |k| (a[k] as f64 / factor, b[k] as f64))),
    )
}

fn assert_radius_healthy(out: &RenderOutput) {
    for (i, r) in out.radius.iter().enumerate() {
        assert!(r.is_finite(), "pixel {i}: radius {r}");
        assert!(
            *r == 0.0 || (r * r).is_normal(),
            "pixel {i}: R^2 = {} is zero or denormal",
            r * r
        );
    }
}

// ---------------------------------------------------------------------------------------------
// 1. scale

/// The cornell box scaled by 1e-4 and 1e4 (geometry, camera, lights) renders the image of scale
/// 1 with the same seed: initial radii, ray epsilons and grid cells all follow the scale.
#[test]
fn cornell_scaled_by_1e4_and_1e_minus_4_renders_the_same_image() {
    let Some(ctx) = device() else { return };
    let scene = load("cornell");
    let base = render(&ctx, &scene, settings(32, 32, 20_000), 16);
    for s in [1e-4f32, 1e4] {
        let out = render(&ctx, &scaled(&scene, s), settings(32, 32, 20_000), 16);
        assert_finite(&out.image);
        let m = metrics(&out.image, &base.image);
        eprintln!(
            "scale {s:e}: relative RMSE {:.2e} against scale 1",
            m.rel_rmse
        );
        assert!(
            m.rel_rmse <= 0.01,
            "scale {s:e}: relative RMSE {:.4}",
            m.rel_rmse
        );
    }
    assert_no_validation_messages(&ctx);
}

// ---------------------------------------------------------------------------------------------
// 2. intensity

/// Light radiance times 1e-8 and 1e8: the image scales linearly. The fixed-point scale follows
/// the lights' power (render::flux_to_fixed_scale), so the integer sums are the same.
#[test]
fn light_radiance_times_1e8_and_1e_minus_8_scales_the_image_linearly() {
    let Some(ctx) = device() else { return };
    let scene = load("cornell");
    let base = render(&ctx, &scene, settings(32, 32, 20_000), 8);
    for factor in [1e-8f32, 1e8] {
        let mut bright = scene.clone();
        for m in &mut bright.materials {
            m.emission *= factor;
        }
        let out = render(&ctx, &bright, settings(32, 32, 20_000), 8);
        assert_finite(&out.image);
        let e = rel_rmse_scaled(&out.image, factor as f64, &base.image);
        eprintln!("radiance x {factor:e}: relative difference {e:.2e}");
        assert!(
            e <= 1e-4,
            "radiance x {factor:e}: relative difference {e:.2e}"
        );
    }
    assert_no_validation_messages(&ctx);
}

// ---------------------------------------------------------------------------------------------
// 3. long runs

/// 10^4 iterations of 256 photon paths at 16x16: the radius never reaches zero or denormals,
/// every statistic stays finite, counts add up exactly, and the error against the reference
/// keeps falling from the first half of the run to the second.
#[test]
fn ten_thousand_iterations_keep_converging() {
    let Some(ctx) = device() else { return };
    let scene = load("cornell");
    let reference = reference("cornell", "reference.exr", 16, 16);
    let mut renderer = Renderer::new(&ctx, &scene, settings(16, 16, 256)).expect("renderer");
    let mut errors = Vec::new();
    for half in 0..2 {
        renderer
            .render(Some(5_000 * (half + 1)), None, |_| Ok(false))
            .expect("render");
        let out = renderer.resolve().expect("resolve");
        assert_finite(&out.image);
        assert_radius_healthy(&out);
        let m = metrics(&out.image, &reference);
        eprintln!(
            "after {} iterations: relative RMSE {:.4}, min radius {:.3e}, max photon count {}",
            5_000 * (half + 1),
            m.rel_rmse,
            out.radius
                .iter()
                .copied()
                .filter(|r| *r > 0.0)
                .fold(f32::INFINITY, f32::min),
            out.photon_count.iter().max().unwrap()
        );
        errors.push(m.rel_rmse);
    }
    assert_eq!(renderer.stats.photons_emitted, 10_000 * 256);
    assert!(
        errors[1] < errors[0],
        "error rose from {:.4} to {:.4} in the second half",
        errors[0],
        errors[1]
    );
    assert_no_validation_messages(&ctx);
}

// ---------------------------------------------------------------------------------------------
// 4. alpha

/// alpha 0.05 (radius shrinks fast) and 0.95 (hardly at all) both converge to the reference.
#[test]
fn alpha_0_05_and_0_95_converge_to_the_reference() {
    let Some(ctx) = device() else { return };
    let scene = load("cornell");
    let reference = reference("cornell", "reference.exr", 32, 32);
    for (alpha, tolerance) in [(0.05f32, 0.15), (2.0 / 3.0, 0.08), (0.95, 0.08)] {
        let s = RenderSettings {
            alpha,
            ..settings(32, 32, 20_000)
        };
        let mut renderer = Renderer::new(&ctx, &scene, s).expect("renderer");
        let mut errors = Vec::new();
        for iterations in [32, 128] {
            renderer
                .render(Some(iterations), None, |_| Ok(false))
                .expect("render");
            let out = renderer.resolve().expect("resolve");
            assert_finite(&out.image);
            assert_radius_healthy(&out);
            errors.push(metrics(&out.image, &reference).rel_rmse);
        }
        eprintln!(
            "alpha {alpha}: relative RMSE {:.4} after 32 iterations, {:.4} after 128",
            errors[0], errors[1]
        );
        assert!(
            errors[1] < errors[0],
            "alpha {alpha}: error rose: {errors:?}"
        );
        assert!(
            errors[1] <= tolerance,
            "alpha {alpha}: relative RMSE {:.4}",
            errors[1]
        );
    }
    assert_no_validation_messages(&ctx);
}

// ---------------------------------------------------------------------------------------------
// 5. tiny bright light, light only through glass

/// The cornell light shrunk about its centre to 1e-6 m^2 with its radiance raised to keep the
/// power: the room is lit the same (shadows turn hard, so the tolerance is on the room, not
/// per pixel at the shadows' edges).
#[test]
fn a_one_square_millimetre_light_of_the_same_power_lights_the_room_the_same() {
    let Some(ctx) = device() else { return };
    let scene = load("cornell");
    let mut tiny = scene.clone();
    let lamp: Vec<usize> = (0..tiny.triangles.len())
        .filter(|&i| tiny.materials[tiny.triangles[i].material as usize].is_emissive())
        .collect();
    let area: f32 = lamp.iter().map(|&i| tiny.triangles[i].area()).sum();
    let centre = lamp
        .iter()
        .flat_map(|&i| tiny.triangles[i].positions)
        .fold(Vec3::ZERO, |a, p| a + p)
        / (3 * lamp.len()) as f32;
    let shrink = (1e-6 / area).sqrt();
    for &i in &lamp {
        let t = &mut tiny.triangles[i];
        t.positions = t.positions.map(|p| centre + (p - centre) * shrink);
    }
    let new_area: f32 = lamp.iter().map(|&i| tiny.triangles[i].area()).sum();
    for m in &mut tiny.materials {
        m.emission *= area / new_area;
    }
    eprintln!("light area {area:.4} m^2 -> {new_area:.3e} m^2");
    let base = render(&ctx, &scene, settings(32, 32, 20_000), 64);
    let out = render(&ctx, &tiny, settings(32, 32, 20_000), 64);
    assert_finite(&out.image);
    // Leave out the pixels that see a lamp itself (radiance above 2; the lit room is below 1)
    // and their neighbours, which see part of the normal lamp.
    let bright: Vec<bool> = (base.image.pixels.iter().zip(&out.image.pixels))
        .map(|(a, b)| channel_mean(*a) > 2.0 || channel_mean(*b) > 2.0)
        .collect();
    let seen: Vec<bool> = (0..32 * 32)
        .map(|i: i32| {
            let (x, y) = (i % 32, i / 32);
            (-1..=1).any(|dy| {
                (-1..=1).any(|dx| {
                    let (u, v) = (x + dx, y + dy);
                    (0..32).contains(&u) && (0..32).contains(&v) && bright[(v * 32 + u) as usize]
                })
            })
        })
        .collect();
    let room = |img: &Image| {
        let pixels: Vec<[f32; 3]> = img
            .pixels
            .iter()
            .zip(&seen)
            .filter(|(_, s)| !**s)
            .map(|(p, _)| *p)
            .collect();
        Image {
            width: pixels.len() as u32,
            height: 1,
            pixels,
        }
    };
    eprintln!("{} pixels see a lamp", seen.iter().filter(|s| **s).count());
    let m = metrics(&room(&out.image), &room(&base.image));
    eprintln!(
        "tiny light: relative RMSE {:.4} against the normal light, mean ratio {:.4}",
        m.rel_rmse,
        m.mean_image / m.mean_reference
    );
    assert!((m.mean_image / m.mean_reference - 1.0).abs() <= 0.02);
    assert!(m.rel_rmse <= 0.10, "relative RMSE {:.4}", m.rel_rmse);
    assert_no_validation_messages(&ctx);
}

#[test]
fn a_point_light_inside_a_closed_glass_cube_lights_the_room_through_photons() {
    let Some(ctx) = device() else { return };
    let (bare, glass) = point_light_in_a_glass_cube(0);
    let with = |direct| RenderSettings {
        direct,
        ..settings(32, 32, 20_000)
    };
    let nee = render(&ctx, &glass, with(DirectLighting::NextEvent), 64);
    let photons = render(&ctx, &glass, with(DirectLighting::Photons), 64);
    // The default plan picks photons here (see the probe test above): the same image, bit for bit.
    let auto = render(&ctx, &glass, with(DirectLighting::Auto), 64);
    // The bare light with photons carrying direct light too: the same density-estimation bias.
    let reference = render(&ctx, &bare, with(DirectLighting::Photons), 64);
    assert_finite(&nee.image);
    assert_finite(&photons.image);
    let room = metrics(&photons.image, &reference.image);
    eprintln!(
        "glass cube: room mean {:.4} vs bare light {:.4} (photons only)",
        room.mean_image, room.mean_reference
    );
    assert!(photons.image.mean_all() > 0.0, "no light reached the room");
    // Every NEE shadow ray meets the glass, and no photon meets a diffuse surface before it:
    // NEE adds exactly nothing, and leaving it out changes no bit.
    assert!(
        nee.image.pixels == photons.image.pixels,
        "NEE changed the image"
    );
    assert!(
        auto.image.pixels == photons.image.pixels,
        "auto differs from --direct photons"
    );
    // The glass must not change the room's mean (a lossless box in a closed room).
    assert!(
        (room.mean_image / room.mean_reference - 1.0).abs() <= 0.03,
        "room mean {:.4} vs {:.4} with the bare light",
        room.mean_image,
        room.mean_reference
    );
    assert_no_validation_messages(&ctx);
}

// ---------------------------------------------------------------------------------------------
// 6. geometry

/// A vertex 1e7 m from the origin (a far sliver out of view) changes nothing near the origin:
/// epsilons come from each triangle's own magnitude and the grid from world cells, not from the
/// scene bounds.
#[test]
fn a_vertex_ten_thousand_kilometres_away_changes_nothing_nearby() {
    let Some(ctx) = device() else { return };
    let scene = load("plane-point");
    let mut far = scene.clone();
    far.triangles.push(triangle(
        [
            Vec3::new(30.0, 0.0, 30.0),
            Vec3::new(31.0, 0.0, 30.0),
            Vec3::new(1e7, 0.0, 1e7),
        ],
        0,
    ));
    recompute_bounds(&mut far);
    let base = render(&ctx, &scene, settings(32, 24, 20_000), 16);
    let out = render(&ctx, &far, settings(32, 24, 20_000), 16);
    assert_finite(&out.image);
    let m = metrics(&out.image, &base.image);
    eprintln!("far vertex: relative RMSE {:.2e}", m.rel_rmse);
    assert!(m.rel_rmse <= 0.01, "relative RMSE {:.4}", m.rel_rmse);
    assert_no_validation_messages(&ctx);
}

/// Zero-area and 1e-7-aspect triangles and a coincident face on the plane: finite, and the
/// plane under the point light still matches its analytic image.
#[test]
fn slivers_and_coincident_faces_render_finite_and_right() {
    let Some(ctx) = device() else { return };
    let scene = load("plane-point");
    let analytic = reference("plane-point", "analytic.exr", 32, 24);
    let mut odd = scene.clone();
    let plane = odd.triangles.clone();
    // A coincident copy of the plane, the same material (any choice between them is right).
    odd.triangles.extend(plane);
    // A sliver 1 m long and 1e-7 m wide lying on the plane, and a zero-area one across it.
    odd.triangles.push(triangle(
        [
            Vec3::new(-0.5, 0.0, 0.1),
            Vec3::new(0.5, 0.0, 0.1),
            Vec3::new(0.0, 0.0, 0.1 + 1e-7),
        ],
        0,
    ));
    odd.triangles.push(triangle(
        [
            Vec3::new(-0.5, 0.0, -0.1),
            Vec3::new(0.0, 0.0, -0.1),
            Vec3::new(0.5, 0.0, -0.1),
        ],
        0,
    ));
    let out = render(&ctx, &odd, settings(32, 24, 20_000), 16);
    assert_finite(&out.image);
    let m = metrics(&out.image, &analytic);
    eprintln!(
        "slivers and coincident faces: relative RMSE {:.4} against analytic",
        m.rel_rmse
    );
    assert!(m.rel_rmse <= 0.01, "relative RMSE {:.4}", m.rel_rmse);
    assert_no_validation_messages(&ctx);
}

/// A camera inside a glass sphere in the furnace: every camera path leaves the glass, so each
/// pixel sees the furnace's 2.0 scaled by (eta_glass / eta_air)^2 = 2.25 (radiance in glass,
/// Veach 1997 §5.2); a lossless sphere does not change the furnace's uniform radiance.
#[test]
fn a_camera_inside_glass_sees_the_furnace_scaled_by_eta_squared() {
    let Some(ctx) = device() else { return };
    let mut scene = load("furnace");
    let camera = scene.camera.world_from_camera.w_axis.truncate();
    let g = push_glass(&mut scene);
    scene.triangles.extend(sphere(camera, 0.2, 24, g));
    let out = render(&ctx, &scene, settings(16, 16, 20_000), 32);
    assert_finite(&out.image);
    let mean = out.image.mean_all();
    let worst = out
        .image
        .pixels
        .iter()
        .map(|p| (channel_mean(*p) / 4.5 - 1.0).abs())
        .fold(0.0, f64::max);
    eprintln!("camera in glass: mean {mean:.4} (expected 4.5), worst pixel {worst:.3} off");
    assert!(
        (mean / 4.5 - 1.0).abs() <= 0.02,
        "mean {mean:.4}, expected 4.5"
    );
    assert_no_validation_messages(&ctx);
}

/// A light seen only in a glass surface's reflection, at 45 degrees (a highlight): each pixel is
/// F(theta) L, F the Fresnel reflectance. A camera path draws reflection with probability F
/// (5%), so without splitting the emission over both Fresnel branches a pass gives a pixel 0
/// or L; with it every pass gives F L for its jittered ray, and 64 passes leave only the
/// variation of F across a pixel (0.3% from edge to centre, stratified by the R2 jitter). The
/// glass is a slab 20 deep, so the light that enters it leaves far from the lamp and adds nothing.
#[test]
fn a_light_seen_in_glass_is_exact_after_64_passes() {
    let Some(ctx) = device() else { return };
    let mut scene = load("furnace");
    let mut lamp = scene.materials[0].clone();
    lamp.base_color = Vec3::ZERO;
    let radiance = f64::from(lamp.emission.x);
    let glass = material(
        &lamp,
        "glass",
        MaterialKind::Dielectric { ior: 1.5 },
        Vec3::ONE,
    );
    scene.materials = vec![lamp, glass];
    scene.triangles = boxed(
        Vec3::new(-50.0, -20.0, -50.0),
        Vec3::new(50.0, 0.0, 50.0),
        1,
    );
    // A 4 x 4 lamp 4.2 m from the origin along the mirror direction (0, 1, -1), facing it.
    let u = Vec3::X * 4.0;
    let v = Vec3::new(0.0, 1.0, 1.0).normalize() * 4.0;
    let centre = Vec3::new(0.0, 3.0, -3.0);
    scene
        .triangles
        .extend(quad(centre - 0.5 * (u + v), u, v, 0));
    scene.environment = None;
    let eye = Vec3::new(0.0, 2.0, 2.0);
    scene.camera.world_from_camera = camera_looking(eye, -eye);
    scene.camera.yfov = 0.1;
    scene.camera.aspect_ratio = Some(1.0);
    scene.camera.lens = None;
    recompute_bounds(&mut scene);

    let size = 16;
    let out = render(&ctx, &scene, settings(size, size, 1000), 64);
    assert_finite(&out.image);
    let m = scene.camera.world_from_camera;
    let tan_half = f64::from((0.5 * scene.camera.yfov).tan());
    let mut worst = 0.0f64;
    for y in 0..size {
        for x in 0..size {
            let ndc_x = (2.0 * (f64::from(x) + 0.5) / f64::from(size) - 1.0) * tan_half;
            let ndc_y = (1.0 - 2.0 * (f64::from(y) + 0.5) / f64::from(size)) * tan_half;
            let dir = m
                .transform_vector3(Vec3::new(ndc_x as f32, ndc_y as f32, -1.0))
                .normalize();
            let expected = fresnel_dielectric(f64::from(-dir.y), 1.5) * radiance;
            worst = worst.max((channel_mean(out.image.get(x, y)) / expected - 1.0).abs());
        }
    }
    eprintln!("light seen in glass: worst pixel {worst:.2e} off F L after 64 passes");
    assert!(worst <= 1e-3, "worst pixel {worst:.2e} off F(theta) L");
    assert_no_validation_messages(&ctx);
}

/// A camera looking at nothing, and a scene of one emissive triangle: clear images, no NaN.
#[test]
fn a_camera_looking_at_nothing_and_a_one_triangle_scene() {
    let Some(ctx) = device() else { return };
    // plane-point's camera turned around (looking up, away from the plane).
    let mut away = load("plane-point");
    away.camera.world_from_camera *= Mat4::from_rotation_x(std::f32::consts::PI);
    let out = render(&ctx, &away, settings(16, 16, 5_000), 4);
    assert_finite(&out.image);
    assert_eq!(
        out.image.mean_all(),
        0.0,
        "nothing to see, yet the image is not black"
    );

    // One emissive triangle facing the furnace camera, alone.
    let furnace = load("furnace");
    let mut one = furnace.clone();
    let cam = furnace.camera.world_from_camera;
    let ahead = cam.transform_point3(Vec3::new(0.0, 0.0, -1.0));
    let right = cam.transform_vector3(Vec3::X) * 0.3;
    let up = cam.transform_vector3(Vec3::Y) * 0.3;
    let mut t = triangle([ahead - right - up, ahead + right - up, ahead + up], 0);
    t.material = 0;
    one.triangles = vec![t];
    recompute_bounds(&mut one);
    let out = render(&ctx, &one, settings(16, 16, 5_000), 4);
    assert_finite(&out.image);
    let centre = channel_mean(out.image.get(8, 8));
    let corner = channel_mean(out.image.get(0, 0));
    eprintln!("one triangle: centre {centre:.4}, corner {corner:.4}");
    // The centre sees the emission (1.0) and nothing else: no other surface reflects.
    assert!((centre - 1.0).abs() <= 1e-4, "centre {centre}");
    assert_eq!(corner, 0.0);
    assert_no_validation_messages(&ctx);
}

// ---------------------------------------------------------------------------------------------
// 7. trapped light

/// A point light inside a thin, wide glass slab (ior 1.5) in empty space: every direction beyond
/// the critical angle is trapped by total internal reflection, the depth limit ends those paths,
/// and the energy reported lost is the analytic fraction: the mean over |cos theta| (uniform for
/// a point light) of 1 beyond the critical angle and F(theta)^d inside it.
#[test]
fn total_internal_reflection_in_a_glass_slab_is_cut_and_reported() {
    let Some(ctx) = device() else { return };
    let mut scene = load("plane-point");
    scene.materials = vec![material(
        &scene.materials[0],
        "glass",
        MaterialKind::Dielectric { ior: 1.5 },
        Vec3::ONE,
    )];
    scene.triangles = boxed(
        Vec3::new(-10.0, 0.999, -10.0),
        Vec3::new(10.0, 1.001, 10.0),
        0,
    );
    scene.point_lights[0].position = Vec3::new(0.0, 1.0, 0.0);
    recompute_bounds(&mut scene);
    let max_depth = 16;
    let s = RenderSettings {
        max_depth,
        ..settings(16, 16, 50_000)
    };
    let (out, stats) = render_with_stats(&ctx, &scene, s, 4);
    assert_finite(&out.image);
    let steps = 100_000;
    let expected = (0..steps)
        .map(|k| {
            fresnel_dielectric((k as f64 + 0.5) / steps as f64, 1.0 / 1.5).powi(max_depth as i32)
        })
        .sum::<f64>()
        / steps as f64;
    let cut = stats.photon_energy_cut();
    eprintln!(
        "glass slab: {:.4} of the energy cut at depth {max_depth} (analytic {expected:.4}), {} paths",
        cut, stats.photon_paths_cut
    );
    assert!(
        (cut - expected).abs() <= 0.01,
        "cut {cut:.4}, analytic {expected:.4}"
    );
    assert_no_validation_messages(&ctx);
}

/// plane-point with its light inside a closed mirror box whose bottom face has a 2 cm hole
/// over the plane.
fn mirror_box_with_a_hole() -> Scene {
    let mut scene = load("plane-point");
    scene.materials.push(material(
        &scene.materials[0],
        "mirror",
        MaterialKind::Mirror,
        Vec3::ONE,
    ));
    let m = scene.materials.len() as u32 - 1;
    let (lo, hi) = (Vec3::new(-0.1, 0.5, -0.1), Vec3::new(0.1, 0.7, 0.1));
    let walls = boxed(lo, hi, m);
    // Keep all but the bottom face (normal -y), which becomes a frame around a 2 cm hole.
    let bottom = |t: &Triangle| t.positions.iter().all(|p| p.y == lo.y);
    scene
        .triangles
        .extend(walls.iter().filter(|t| !bottom(t)).copied());
    let h = 0.01;
    let y = lo.y;
    for (a, b) in [
        (Vec3::new(-0.1, y, -0.1), Vec3::new(0.1, y, -h)),
        (Vec3::new(-0.1, y, h), Vec3::new(0.1, y, 0.1)),
        (Vec3::new(-0.1, y, -h), Vec3::new(-h, y, h)),
        (Vec3::new(h, y, -h), Vec3::new(0.1, y, h)),
    ] {
        let d = b - a;
        scene
            .triangles
            .extend(quad(a, Vec3::Z * d.z, Vec3::X * d.x, m));
    }
    scene.point_lights[0].position = Vec3::new(0.03, 0.6, 0.02);
    recompute_bounds(&mut scene);
    scene
}

/// A point light inside a closed mirror box with a small hole over the plane: paths bounce until
/// they find the hole or the depth limit; the lost energy is reported and falls as the limit
/// rises, and the light through the hole reaches the plane.
#[test]
fn light_in_a_mirror_box_with_a_hole_is_bounded_and_reported() {
    let Some(ctx) = device() else { return };
    let scene = mirror_box_with_a_hole();
    let mut cuts = Vec::new();
    for max_depth in [8, 64] {
        let s = RenderSettings {
            max_depth,
            ..settings(16, 16, 20_000)
        };
        let (out, stats) = render_with_stats(&ctx, &scene, s, 4);
        assert_finite(&out.image);
        let cut = stats.photon_energy_cut();
        eprintln!(
            "mirror box, depth {max_depth}: {cut:.4} of the energy cut ({} paths), image mean {:.3e}",
            stats.photon_paths_cut,
            out.image.mean_all()
        );
        assert!(cut > 0.0 && cut < 1.0, "cut fraction {cut}");
        assert!(out.image.mean_all() > 0.0, "no light left the box");
        cuts.push(cut);
    }
    assert!(
        cuts[1] < cuts[0],
        "a deeper limit lost more energy: {cuts:?}"
    );
    assert_no_validation_messages(&ctx);
}

// ---------------------------------------------------------------------------------------------
// 8. albedo extremes and grazing angles

/// The furnace at albedo a with --max-depth d converges to Le (1 - a^(d+1)) / (1 - a): albedo
/// 0.95 at depth 100 (close to 20 Le), albedo 1 at depth 8 (9 Le exactly: Russian roulette
/// never ends a path), albedo 0 (Le).
#[test]
fn furnace_albedo_extremes_reach_the_depth_limited_analytic_value() {
    let Some(ctx) = device() else { return };
    let furnace = load("furnace");
    for (albedo, max_depth, tolerance) in [(0.95f32, 100u32, 0.03), (1.0, 8, 0.02), (0.0, 32, 1e-5)]
    {
        let mut scene = furnace.clone();
        for m in &mut scene.materials {
            m.base_color = Vec3::splat(albedo);
        }
        let s = RenderSettings {
            max_depth,
            ..settings(16, 16, 20_000)
        };
        let out = render(&ctx, &scene, s, 32);
        assert_finite(&out.image);
        let a = albedo as f64;
        let expected = if albedo == 1.0 {
            (max_depth + 1) as f64
        } else {
            (1.0 - a.powi(max_depth as i32 + 1)) / (1.0 - a)
        };
        let mean = out.image.mean_all();
        eprintln!(
            "furnace albedo {albedo}, depth {max_depth}: mean {mean:.4}, expected {expected:.4}"
        );
        assert!(
            (mean / expected - 1.0).abs() <= tolerance,
            "albedo {albedo}: mean {mean:.4}, expected {expected:.4}"
        );
    }
    assert_no_validation_messages(&ctx);
}

/// Photon paths per invocation change nothing in the image. In the mirror box with a hole most
/// photon paths bounce until the depth limit of 1000, so an invocation of 16 of them passes
/// llvmpipe's 65535 loop iterations and is cut short; asked for 16 paths per invocation, the
/// render gives the bits and the totals of one path each. On llvmpipe the cut submission runs
/// again with fewer paths per invocation (`photon_paths_cut_short`), and the render reports the
/// count it ended with.
#[test]
fn photon_paths_per_invocation_leave_the_image_unchanged_past_the_loop_limit() {
    let Some(ctx) = device() else { return };
    let scene = mirror_box_with_a_hole();
    // 16384 paths over at least 1024 invocations: 16 paths each.
    let with = |per_invocation: u32| RenderSettings {
        max_depth: 1000,
        photon_paths_per_invocation: Some(per_invocation),
        ..settings(16, 16, 16_384)
    };
    let (one, one_stats) = render_with_stats(&ctx, &scene, with(1), 2);
    let (many, many_stats) = render_with_stats(&ctx, &scene, with(16), 2);
    eprintln!(
        "mirror box at depth 1000: {} paths per invocation at the end (16 asked), {} photon rays, image mean {:.3e}",
        many_stats.photon_paths_per_invocation,
        many_stats.photon_rays,
        many.image.mean_all()
    );
    assert_eq!(one_stats.photon_paths_per_invocation, 1);
    assert!(one.image.mean_all() > 0.0, "no light left the box");
    assert_eq!(
        one.image.pixels, many.image.pixels,
        "the image depends on paths per invocation"
    );
    assert_eq!(
        (
            one_stats.photon_rays,
            one_stats.grid_entries,
            one_stats.photon_paths_cut
        ),
        (
            many_stats.photon_rays,
            many_stats.grid_entries,
            many_stats.photon_paths_cut
        )
    );
    if ctx.info.name.contains("llvmpipe") {
        assert!(
            many_stats.photon_paths_per_invocation < 16,
            "llvmpipe's loop limit was expected to cut 16 paths of depth 1000 per invocation short"
        );
    }
    assert_no_validation_messages(&ctx);
}

/// Camera paths per invocation change nothing either. With the camera inside the mirror box
/// most camera paths bounce until the depth limit of 1000; 16384 hit points over at least 1024
/// invocations are 16 paths each, which passes llvmpipe's 65535 loop iterations. Asked for 16,
/// the render gives the bits and the ray count of one path each; on llvmpipe the cut
/// submission runs again with fewer camera paths per invocation (`camera_paths_cut_short`).
#[test]
fn camera_paths_per_invocation_leave_the_image_unchanged_past_the_loop_limit() {
    let Some(ctx) = device() else { return };
    let mut scene = mirror_box_with_a_hole();
    scene.camera.world_from_camera =
        camera_looking(Vec3::new(-0.05, 0.62, 0.05), Vec3::new(1.0, -0.3, -0.6));
    let with = |per_invocation: u32| RenderSettings {
        max_depth: 1000,
        camera_paths_per_invocation: Some(per_invocation),
        ..settings(128, 128, 1024)
    };
    let (one, one_stats) = render_with_stats(&ctx, &scene, with(1), 1);
    let (many, many_stats) = render_with_stats(&ctx, &scene, with(16), 1);
    eprintln!(
        "camera in the mirror box at depth 1000: {} camera paths per invocation at the end (16 asked), {} camera rays, {} paths cut",
        many_stats.camera_paths_per_invocation, many_stats.camera_rays, many_stats.camera_paths_cut
    );
    assert_eq!(one_stats.camera_paths_per_invocation, 1);
    assert!(
        one_stats.camera_paths_cut > 0,
        "no camera path reached the depth limit"
    );
    assert!(
        image_bits(&one.image) == image_bits(&many.image),
        "the image depends on camera paths per invocation"
    );
    assert_eq!(
        (one_stats.camera_rays, one_stats.camera_paths_cut),
        (many_stats.camera_rays, many_stats.camera_paths_cut)
    );
    if ctx.info.name.contains("llvmpipe") {
        assert!(
            many_stats.camera_paths_per_invocation < 16,
            "llvmpipe's loop limit was expected to cut 16 camera paths of depth 1000 per invocation short"
        );
    }
    assert_no_validation_messages(&ctx);
}

/// GGX at roughness 1e-3 (alpha 1e-6, far below the camera-path threshold: every vertex is
/// passed through) and 1.0 in the furnace, metal of base colour 0.8. Nearly smooth, each
/// camera path reflects around the sphere near normal incidence, where Schlick's F is 0.8: the
/// pixel converges to Le / (1 - 0.8) = 5 (4.9993 at the depth limit of 32). At roughness 1 the
/// value is finite and between Le and that bound; a nearly smooth dielectric coat stays finite.
#[test]
fn ggx_roughness_extremes_in_the_furnace() {
    let Some(ctx) = device() else { return };
    let furnace = load("furnace");
    let with = |metallic: f32, roughness: f32| {
        let mut scene = furnace.clone();
        for m in &mut scene.materials {
            m.kind = MaterialKind::MetallicRoughness {
                metallic,
                roughness,
            };
            m.base_color = Vec3::splat(0.8);
        }
        let out = render(&ctx, &scene, settings(16, 16, 20_000), 16);
        assert_finite(&out.image);
        out.image.mean_all()
    };
    let smooth = with(1.0, 1e-3);
    let rough = with(1.0, 1.0);
    let coat = with(0.0, 1e-3);
    let expected = (1.0 - 0.8f64.powi(33)) / 0.2;
    eprintln!("GGX furnace: roughness 1e-3 {smooth:.4} (expected {expected:.4}), roughness 1 {rough:.4}, dielectric coat {coat:.4}");
    assert!(
        (smooth / expected - 1.0).abs() <= 0.01,
        "roughness 1e-3: {smooth:.4}"
    );
    assert!((1.0..=expected).contains(&rough), "roughness 1: {rough:.4}");
    assert!(coat >= 1.0, "dielectric coat: {coat:.4}");
    assert_no_validation_messages(&ctx);
}

/// A point light 89.9 degrees off the plane's normal, and a camera at 89.9 degrees: finite, and
/// the lit plane matches (albedo/pi) I cos / d^2 (cos = 1.7e-3).
#[test]
fn light_and_camera_at_grazing_angles() {
    let Some(ctx) = device() else { return };
    let mut scene = load("plane-point");
    let grazing = 89.9f32.to_radians();
    // A bright light 1 km away, 89.9 degrees from the normal at the plane's centre (and within
    // 0.1 degrees of that over the whole view, so the image is smooth).
    let light = 1000.0 * Vec3::new(grazing.sin(), grazing.cos(), 0.0);
    scene.point_lights[0].position = light;
    scene.point_lights[0].intensity = Vec3::new(1.0, 0.8, 0.6) * 1e9;
    recompute_bounds(&mut scene);
    let (w, h) = (32, 24);
    let out = render(&ctx, &scene, settings(w, h, 20_000), 16);
    assert_finite(&out.image);
    // Analytic value at each pixel's centre ray (the camera looks straight down from y = 2).
    let cam = scene.camera.world_from_camera;
    let tan_y = (scene.camera.yfov / 2.0).tan();
    let tan_x = tan_y * w as f32 / h as f32;
    let albedo = scene.materials[0].base_color;
    let intensity = scene.point_lights[0].intensity;
    let mut sum_sq = 0.0;
    let mut sum = 0.0;
    for y in 0..h {
        for x in 0..w {
            let ndc = Vec3::new(
                (2.0 * (x as f32 + 0.5) / w as f32 - 1.0) * tan_x,
                (1.0 - 2.0 * (y as f32 + 0.5) / h as f32) * tan_y,
                -1.0,
            );
            let dir = cam.transform_vector3(ndc).normalize();
            let origin = cam.w_axis.truncate();
            let p = origin + dir * (-origin.y / dir.y);
            let to_light = light - p;
            let cos = (to_light.y / to_light.length()).max(0.0);
            let value =
                albedo * intensity * cos / (std::f32::consts::PI * to_light.length_squared());
            let expected = channel_mean(value.to_array());
            let d = channel_mean(out.image.get(x, y)) - expected;
            sum_sq += d * d;
            sum += expected;
        }
    }
    let rel_rmse = (sum_sq / (w * h) as f64).sqrt() / (sum / (w * h) as f64);
    eprintln!("grazing light: relative RMSE {rel_rmse:.4} against the pixel-centre analytic image");
    assert!(rel_rmse <= 0.05, "relative RMSE {rel_rmse:.4}");

    // The camera 89.9 degrees from the normal, 2 m from the centre, looking at it.
    let mut side = load("plane-point");
    let eye = Vec3::new(0.0, 2.0 * grazing.cos(), 2.0 * grazing.sin());
    side.camera.world_from_camera = camera_looking(eye, Vec3::ZERO - eye);
    let out = render(&ctx, &side, settings(w, h, 20_000), 8);
    assert_finite(&out.image);
    assert_no_validation_messages(&ctx);
}

/// A plane 40 km wide seen from 1.6 m, toward its horizon: a far pixel's radius (its cone's
/// width at its distance) is up to 10^4 times a near one's. With one photon-grid level of cells
/// just above R_max, most photons share a few cells and every gather scans them; the levels (one
/// per two radius exponents; shaders/lib/grid.glsl) scan only photons in cells of about the hit
/// point's radius and find the same photons, so the image is the same bit for bit.
#[test]
fn a_horizon_of_huge_radii_does_not_coarsen_the_hash_grid() {
    let Some(ctx) = device() else { return };
    let mut scene = load("plane-point");
    for t in &mut scene.triangles {
        t.positions = t.positions.map(|p| Vec3::new(p.x * 1e4, p.y, p.z * 1e4));
    }
    let eye = Vec3::new(0.0, 1.6, 0.0);
    scene.camera.world_from_camera = camera_looking(eye, Vec3::new(0.0, -0.12, -1.0));
    scene.point_lights[0].position = Vec3::new(0.0, 3.0, -4.0);
    recompute_bounds(&mut scene);
    let run = |grid_levels| {
        let settings = RenderSettings {
            grid_levels,
            direct: DirectLighting::Photons,
            ..settings(48, 32, 50_000)
        };
        render_with_stats(&ctx, &scene, settings, 4)
    };
    let (one, one_stats) = run(1);
    let (levels, levels_stats) = run(sppm::interface::GRID_LEVELS_MAX);
    assert_finite(&levels.image);
    assert_radius_healthy(&levels);
    let per_photon = |s: &RenderStats| s.grid_entries_scanned as f64 / s.photons_emitted as f64;
    eprintln!(
        "horizon: grid entries scanned per photon path {:.1} with one level, {:.1} with {}",
        per_photon(&one_stats),
        per_photon(&levels_stats),
        sppm::interface::GRID_LEVELS_MAX
    );
    assert!(
        one.image.pixels == levels.image.pixels,
        "the grid levels changed the image"
    );
    assert!(
        per_photon(&levels_stats) * 8.0 <= per_photon(&one_stats),
        "the levels scan {:.1} entries per photon path, one level {:.1}",
        per_photon(&levels_stats),
        per_photon(&one_stats)
    );
    assert_no_validation_messages(&ctx);
}

// ---------------------------------------------------------------------------------------------
// 9. radius extremes

/// An initial radius as large as the scene is biased but finite and converging; one of 1e-6 of a
/// pixel is finite, keeps normal radii, and leaves the photon estimate nearly empty at this
/// photon count (its expectation is right, its variance huge), so the image is the direct part.
#[test]
fn radius_far_too_large_converges_and_far_too_small_stays_finite() {
    let Some(ctx) = device() else { return };
    let scene = load("cornell");
    let reference = reference("cornell", "reference.exr", 16, 16);
    let huge = RenderSettings {
        initial_radius: Some(scene.extent()),
        ..settings(16, 16, 20_000)
    };
    let mut renderer = Renderer::new(&ctx, &scene, huge).expect("renderer");
    let mut errors = Vec::new();
    for iterations in [16, 272] {
        renderer
            .render(Some(iterations), None, |_| Ok(false))
            .expect("render");
        let out = renderer.resolve().expect("resolve");
        assert_finite(&out.image);
        errors.push(metrics(&out.image, &reference).rel_rmse);
    }
    eprintln!(
        "radius = scene size: relative RMSE {:.4} after 16, {:.4} after 272",
        errors[0], errors[1]
    );
    assert!(
        errors[1] < 0.75 * errors[0],
        "the biased estimate stopped converging: {errors:?}"
    );

    let tiny = RenderSettings {
        radius_pixels: 1e-6,
        ..settings(16, 16, 20_000)
    };
    let out = render(&ctx, &scene, tiny, 16);
    assert_finite(&out.image);
    assert_radius_healthy(&out);
    let photons: u64 = out.photon_count.iter().sum();
    eprintln!("radius 1e-6 pixel: {photons} photons found in all");
    assert_no_validation_messages(&ctx);
}
