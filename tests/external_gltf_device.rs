//! Scenes written by other glTF tools (tools/external-gltf/) render: the top camera's view of
//! the grey tile against the analytic radiance of the layout (tests/external_gltf/scenes.rs),
//! and the oblique view with the textured tile finite.

mod common;
#[path = "external_gltf/scenes.rs"]
mod scenes;

use common::*;
use glam::Vec3;
use scenes::*;

// ---- device tier ----

/// Irradiance at `x` (normal +Y) from the lamp: `Le * integral cos_x cos_l / r^2 dA` over the
/// one-sided emitter, by the midpoint rule on `n x n` cells.
fn lamp_irradiance(x: Vec3, n: usize) -> f64 {
    let [c0, c1, _, c3] = quad_corners(lamp());
    let normal = quad_normal(lamp());
    let (du, dv) = ((c1 - c0) / n as f32, (c3 - c0) / n as f32);
    let cell_area = du.cross(dv).length() as f64;
    let mut sum = 0.0;
    for i in 0..n {
        for j in 0..n {
            let y = c0 + du * (i as f32 + 0.5) + dv * (j as f32 + 0.5);
            let d = y - x;
            let r2 = d.length_squared() as f64;
            let dir = d.normalize();
            let cos_x = dir.y.max(0.0) as f64;
            let cos_l = (-dir).dot(normal).max(0.0) as f64;
            sum += cos_x * cos_l / r2 * cell_area;
        }
    }
    LAMP_EMISSION as f64 * sum
}

/// Radiance of the grey tile at `x`: `(albedo / pi) (I cos / d^2 + E_lamp)` (DESIGN.md §7).
fn grey_radiance(x: Vec3, albedo: f32) -> f64 {
    let to_bulb = bulb_position() - x;
    let d2 = to_bulb.length_squared() as f64;
    let cos = (to_bulb.normalize().y as f64).max(0.0);
    let e_bulb = BULB_INTENSITY as f64 * cos / d2;
    albedo as f64 / std::f64::consts::PI * (e_bulb + lamp_irradiance(x, 128))
}

/// Where the ray through the centre of pixel (px, py) of the top camera meets the ground.
fn top_camera_ground_point(px: u32, py: u32, size: u32) -> Vec3 {
    let m = camera_top();
    let tan_half = (0.7f32 * 0.5).tan();
    let ndc_x = (2.0 * (px as f32 + 0.5) / size as f32 - 1.0) * tan_half;
    let ndc_y = (1.0 - 2.0 * (py as f32 + 0.5) / size as f32) * tan_half;
    let origin = m.transform_point3(Vec3::ZERO);
    let dir = m.transform_vector3(Vec3::new(ndc_x, ndc_y, -1.0));
    origin + dir * (-origin.y / dir.y)
}

/// Camera "top" sees only the grey tile, lit by the bulb and the lamp and by nothing else (the
/// lamp is black, the ground flat): every pixel has an analytic value. The per-pixel error is
/// the lamp's NEE noise (relative RMSE 2.5% at 64 iterations, 1.2% at 256 on lavapipe: it falls
/// as 1/sqrt(iterations)); the image mean is within 0.1%.
#[test]
fn top_camera_view_of_the_grey_tile_matches_the_analytic_radiance() {
    let Some(ctx) = device() else { return };
    const SIZE: u32 = 32;
    for f in &FIXTURES {
        let scene = f.load(None);
        let out = render(&ctx, &scene, settings(SIZE, SIZE, 10_000), 128);
        assert_finite(&out.image);
        let (mut sum_rendered, mut sum_expected, mut sum_sq_error) = (0.0, 0.0, 0.0);
        for py in 0..SIZE {
            for px in 0..SIZE {
                let expected = grey_radiance(top_camera_ground_point(px, py, SIZE), f.grey_albedo);
                let rendered = out.image.get(px, py);
                for c in rendered {
                    sum_rendered += c as f64;
                    sum_expected += expected;
                    sum_sq_error += (c as f64 - expected).powi(2);
                }
            }
        }
        let n = (3 * SIZE * SIZE) as f64;
        let mean_error = (sum_rendered - sum_expected) / sum_expected;
        let rel_rmse = (sum_sq_error / n).sqrt() / (sum_expected / n);
        eprintln!(
            "{}: mean {:.5} expected {:.5} ({:+.4}), relative RMSE {:.4}",
            f.label(),
            sum_rendered / n,
            sum_expected / n,
            mean_error,
            rel_rmse
        );
        assert!(
            mean_error.abs() <= 0.01,
            "{}: image mean off by {mean_error:+.4}",
            f.label()
        );
        assert!(
            rel_rmse <= 0.03,
            "{}: relative RMSE {rel_rmse:.4}",
            f.label()
        );
    }
    assert_no_validation_messages(&ctx);
}

/// The oblique camera sees the textured tile, the grey one and the lamp: finite, and lit.
#[test]
fn oblique_view_with_the_textured_tile_renders_finite() {
    let Some(ctx) = device() else { return };
    for f in &FIXTURES {
        let scene = f.load(Some("oblique"));
        let out = render(&ctx, &scene, settings(32, 32, 10_000), 8);
        assert_finite(&out.image);
        assert!(out.image.mean_all() > 0.0, "{}: black image", f.label());
    }
    assert_no_validation_messages(&ctx);
}
