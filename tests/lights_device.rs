//! Spot, directional and environment lights rendered against analytic images. Every scene
//! (tests/lights/scenes.rs) is a 4 x 4 m diffuse plane (albedo 0.5) at y = 0 with one light,
//! written as glTF into a temp folder. The analytic images are pixel means of the closed-form
//! radiance over 8 x 8 stratified points per pixel (the renderer's box filter).

mod common;
#[path = "lights/scenes.rs"]
mod scenes;

use common::analytic;
use common::metrics::relative_rmse_where;
use common::*;
use glam::Vec3;
use scenes::*;
use serde_json::json;
use sppm::output::Image;
use sppm::scene::Scene;

// ---------------------------------------------------------------------------------------------
// analytic images

/// The pixel means of `radiance(ray origin, direction)` over 8 x 8 stratified points per pixel,
/// with the renderer's pinhole camera.
fn analytic_image(
    scene: &Scene,
    width: u32,
    height: u32,
    radiance: impl Fn(Vec3, Vec3) -> Vec3,
) -> Image {
    analytic::analytic_image(scene, width, height, 8, |origin, dir| {
        radiance(origin.as_vec3(), dir.as_vec3())
            .to_array()
            .map(f64::from)
    })
}

/// Where the ray meets the plane (inside its 4 x 4 m square), if it does.
fn plane_hit(origin: Vec3, dir: Vec3) -> Option<Vec3> {
    if dir.y >= 0.0 {
        return None;
    }
    let x = origin + dir * (-origin.y / dir.y);
    (x.x.abs() <= PLANE_HALF && x.z.abs() <= PLANE_HALF).then_some(x)
}

/// KHR_lights_punctual's recommended spot falloff, written out from the extension's text.
fn spot_falloff(cos_theta: f32) -> f32 {
    let (cos_inner, cos_outer) = (SPOT_INNER.cos(), SPOT_OUTER.cos());
    let scale = 1.0 / (cos_inner - cos_outer).max(0.001);
    let offset = -cos_outer * scale;
    (cos_theta * scale + offset).clamp(0.0, 1.0).powi(2)
}

/// L(x) = (a / pi) I att(angle) cos / d^2 under the downward spot.
fn spot_radiance(origin: Vec3, dir: Vec3) -> Vec3 {
    let Some(x) = plane_hit(origin, dir) else {
        return Vec3::ZERO;
    };
    let to_light = SPOT_POSITION - x;
    let d_sq = to_light.length_squared();
    let w = to_light / d_sq.sqrt();
    // cos at the plane (normal +Y) and from the spot's axis (-Y) are both w.y.
    Vec3::from(SPOT_INTENSITY) * (ALBEDO / std::f32::consts::PI * spot_falloff(w.y) * w.y / d_sq)
}

/// L = (a / pi) E cos(theta) everywhere on the plane.
fn sun_radiance(origin: Vec3, dir: Vec3) -> Vec3 {
    // The sun travels along (0, sin, -cos) of SUN_ANGLE; the plane's normal is +Y.
    let cos_theta = -SUN_ANGLE.sin();
    match plane_hit(origin, dir) {
        Some(_) => Vec3::from(SUN_ILLUMINANCE) * (ALBEDO / std::f32::consts::PI * cos_theta),
        None => Vec3::ZERO,
    }
}

/// L = a L_env on the plane (it sees the whole upper hemisphere), L_env elsewhere.
fn environment_radiance(origin: Vec3, dir: Vec3) -> Vec3 {
    match plane_hit(origin, dir) {
        Some(_) => Vec3::from(ENVIRONMENT) * ALBEDO,
        None => Vec3::from(ENVIRONMENT),
    }
}

/// (relative RMSE over the pixels the reference lights, the largest value where it is black):
/// `sqrt(mean((img - ref)^2)) / mean(ref)` over the lit pixels and their channels.
fn lit_error(image: &Image, reference: &Image) -> (f64, f64) {
    let lit: Vec<bool> = reference
        .pixels
        .iter()
        .map(|r| !r.iter().all(|v| *v == 0.0))
        .collect();
    let dark_max = image
        .pixels
        .iter()
        .zip(&lit)
        .filter(|(_, lit)| !**lit)
        .flat_map(|(p, _)| p.iter())
        .fold(0.0f64, |m, v| m.max(v.abs() as f64));
    (relative_rmse_where(image, reference, &lit), dark_max)
}

/// The map's radiance toward the sky direction `dir`, from the documented convention (v = 0 at
/// +Y, the map's centre toward -Z, +X a quarter turn right of it).
fn map_radiance_toward(dir: Vec3) -> Vec3 {
    let theta = dir.y.clamp(-1.0, 1.0).acos();
    let phi = dir.x.atan2(-dir.z);
    let u = (phi + std::f32::consts::PI) / (2.0 * std::f32::consts::PI);
    let v = theta / std::f32::consts::PI;
    let column = ((u * MAP_WIDTH as f32) as u32).min(MAP_WIDTH - 1);
    let row = ((v * MAP_HEIGHT as f32) as u32).min(MAP_HEIGHT - 1);
    Vec3::from(map_texel(column, row)) * MAP_STRENGTH
}

/// Irradiance on an upward surface that sees the whole upper hemisphere: per texel row, the
/// integral of cos(theta) d omega is dphi (sin^2 theta_1 - sin^2 theta_0) / 2.
fn map_irradiance_upward() -> Vec3 {
    let pi = std::f64::consts::PI;
    let mut e = [0.0f64; 3];
    for row in 0..MAP_HEIGHT / 2 {
        let t0 = pi * row as f64 / MAP_HEIGHT as f64;
        let t1 = pi * (row + 1) as f64 / MAP_HEIGHT as f64;
        let weight = 2.0 * pi / MAP_WIDTH as f64 * (t1.sin().powi(2) - t0.sin().powi(2)) / 2.0;
        for column in 0..MAP_WIDTH {
            for (e, l) in e.iter_mut().zip(map_texel(column, row)) {
                *e += weight * (l * MAP_STRENGTH) as f64;
            }
        }
    }
    Vec3::new(e[0] as f32, e[1] as f32, e[2] as f32)
}

fn map_radiance(origin: Vec3, dir: Vec3) -> Vec3 {
    match plane_hit(origin, dir) {
        Some(_) => map_irradiance_upward() * (ALBEDO / std::f32::consts::PI),
        None => map_radiance_toward(dir),
    }
}

/// Environment map alone over the plane: the plane at (a / pi) times its exact irradiance from
/// the upper rows, the sky pixels at the map's texels (so the orientation is checked), by NEE
/// with importance sampling and MIS, and by photons alone.
#[test]
fn environment_map_matches_the_analytic_image() {
    let Some(ctx) = device() else { return };
    let dir = TempDir::new("map-render");
    write_map(&dir);
    let scene = write_and_load(&dir, &map_scene()).expect("loads");
    let reference = analytic_image(&scene, 32, 32, map_radiance);

    // The pixels that see only the plane, and their exact radiance.
    let plane = analytic_image(&scene, 32, 32, |o, d| match plane_hit(o, d) {
        Some(_) => Vec3::ONE,
        None => Vec3::ZERO,
    });
    let plane_value = map_irradiance_upward() * (ALBEDO / std::f32::consts::PI);
    let plane_mean_ratio = |image: &Image| {
        let (mut sum, mut n) = (Vec3::ZERO, 0);
        for (p, inside) in image.pixels.iter().zip(&plane.pixels) {
            if inside[0] == 1.0 {
                sum += Vec3::from(*p);
                n += 1;
            }
        }
        sum / (n as f32 * plane_value)
    };

    let nee = render(&ctx, &scene, settings(32, 32, 2_000), 256);
    assert_finite(&nee.image);
    let (rel_rmse, _) = lit_error(&nee.image, &reference);
    let ratio = plane_mean_ratio(&nee.image);
    eprintln!("environment map NEE: relative RMSE {rel_rmse:.4}, plane mean / exact {ratio:.4}");
    // Measured 0.0436 and (0.9986, 0.9980, 0.9984) on lavapipe: one light sample picks the
    // bright texel about a third of the time, so per-pixel noise stays at a few percent; the
    // mean over the ~500 plane pixels is the sharp check.
    assert!(rel_rmse <= 0.06, "NEE: relative RMSE {rel_rmse:.4}");
    assert!(
        (ratio - Vec3::ONE).abs().max_element() <= 0.01,
        "NEE: plane mean / exact = {ratio}"
    );

    let photons = render(&ctx, &scene, photons_only(settings(32, 32, 100_000)), 128);
    assert_finite(&photons.image);
    let (rel_rmse, _) = lit_error(&photons.image, &reference);
    let ratio = plane_mean_ratio(&photons.image);
    eprintln!(
        "environment map photons: relative RMSE {rel_rmse:.4}, plane mean / exact {ratio:.4}"
    );
    // Measured 0.0241 and (1.0000, 0.9998, 1.0003) on lavapipe.
    assert!(rel_rmse <= 0.03, "photons: relative RMSE {rel_rmse:.4}");
    assert!(
        (ratio - Vec3::ONE).abs().max_element() <= 0.02,
        "photons: plane mean / exact = {ratio}"
    );
    assert_no_validation_messages(&ctx);
}

// ---------------------------------------------------------------------------------------------
// renders

/// Spot over the plane, falloff ring included, by NEE and by photons alone.
#[test]
fn spot_light_matches_the_analytic_image() {
    let Some(ctx) = device() else { return };
    let dir = TempDir::new("spot-render");
    let scene = write_and_load(&dir, &spot_scene()).expect("loads");
    let reference = analytic_image(&scene, 32, 32, spot_radiance);

    let nee = render(&ctx, &scene, settings(32, 32, 10_000), 64);
    assert_finite(&nee.image);
    let (rel_rmse, dark_max) = lit_error(&nee.image, &reference);
    eprintln!("spot NEE: lit relative RMSE {rel_rmse:.4}, darkest-pixel max {dark_max:.2e}");
    // Measured 0.0045 on lavapipe: the pixel integral at the ring's edges after 64 samples.
    assert!(
        rel_rmse <= 0.01,
        "NEE: lit relative RMSE {rel_rmse:.4} > 1%"
    );
    // Outside the outer cone only float rounding of cos(angle) near cos_outer can leave light.
    assert!(
        dark_max <= 1e-6,
        "NEE lights a pixel outside the cone: {dark_max}"
    );

    let photons = render(&ctx, &scene, photons_only(settings(32, 32, 50_000)), 64);
    assert_finite(&photons.image);
    let (rel_rmse, dark_max) = lit_error(&photons.image, &reference);
    eprintln!("spot photons: lit relative RMSE {rel_rmse:.4}, dark max {dark_max:.3}");
    // Measured 0.0254 on lavapipe (noise, and the kernel's blur of the falloff ring).
    assert!(
        rel_rmse <= 0.035,
        "photons: lit relative RMSE {rel_rmse:.4} > 3.5%"
    );
    assert_no_validation_messages(&ctx);
}

/// Sun over the plane: (a / pi) E cos(theta), by NEE and by photons alone.
#[test]
fn directional_light_matches_the_analytic_image() {
    let Some(ctx) = device() else { return };
    let dir = TempDir::new("sun-render");
    let scene = write_and_load(&dir, &sun_scene()).expect("loads");
    let reference = analytic_image(&scene, 32, 32, sun_radiance);

    let nee = render(&ctx, &scene, settings(32, 32, 10_000), 4);
    assert_finite(&nee.image);
    let (rel_rmse, _) = lit_error(&nee.image, &reference);
    eprintln!("sun NEE: relative RMSE {rel_rmse:.5}");
    // One unoccluded light sample per pixel is exact up to float rounding.
    assert!(rel_rmse <= 1e-4, "NEE: relative RMSE {rel_rmse:.5}");

    let photons = render(&ctx, &scene, photons_only(settings(32, 32, 50_000)), 64);
    assert_finite(&photons.image);
    let (rel_rmse, _) = lit_error(&photons.image, &reference);
    eprintln!("sun photons: relative RMSE {rel_rmse:.4}");
    // Measured 0.0215 on lavapipe.
    assert!(
        rel_rmse <= 0.03,
        "photons: relative RMSE {rel_rmse:.4} > 3%"
    );
    assert_no_validation_messages(&ctx);
}

/// Constant environment alone: the plane at a L_env, the sky at L_env, by NEE (with MIS) and by
/// photons alone.
#[test]
fn constant_environment_matches_the_analytic_image() {
    let Some(ctx) = device() else { return };
    let dir = TempDir::new("environment-render");
    let scene = write_and_load(&dir, &environment_scene()).expect("loads");
    let reference = analytic_image(&scene, 32, 32, environment_radiance);

    // Photons add nothing here with NEE (the plane cannot see itself): few per pass.
    let nee = render(&ctx, &scene, settings(32, 32, 2_000), 256);
    assert_finite(&nee.image);
    let (rel_rmse, _) = lit_error(&nee.image, &reference);
    eprintln!("environment NEE: relative RMSE {rel_rmse:.4}");
    // Measured 0.0083 on lavapipe (MIS noise, 256 samples; exact in the sky).
    assert!(rel_rmse <= 0.012, "NEE: relative RMSE {rel_rmse:.4} > 1.2%");

    let photons = render(&ctx, &scene, photons_only(settings(32, 32, 100_000)), 128);
    assert_finite(&photons.image);
    let (rel_rmse, _) = lit_error(&photons.image, &reference);
    eprintln!("environment photons: relative RMSE {rel_rmse:.4}");
    // Measured 0.0201 on lavapipe (noise, and the kernel's boundary bias at the far edge).
    assert!(
        rel_rmse <= 0.03,
        "photons: relative RMSE {rel_rmse:.4} > 3%"
    );
    assert_no_validation_messages(&ctx);
}

/// A spot under a constant sky, whose bounding-disc "power" is ~80 times the spot's: NEE's light
/// selection (half power, half uniform) must still give the spot enough samples. Looking down,
/// the plane shows the spot's image plus a L_env.
#[test]
fn spot_under_a_sky_matches_the_analytic_image_with_nee() {
    let Some(ctx) = device() else { return };
    let dir = TempDir::new("spot-sky-render");
    let mut gltf = spot_scene();
    gltf["scenes"][0]["extras"] = json!({"environment": {"color": ENVIRONMENT}});
    let scene = write_and_load(&dir, &gltf).expect("loads");
    let reference = analytic_image(&scene, 32, 32, |o, d| {
        spot_radiance(o, d) + environment_radiance(o, d)
    });
    let nee = render(&ctx, &scene, settings(32, 32, 2_000), 512);
    assert_finite(&nee.image);
    let (rel_rmse, _) = lit_error(&nee.image, &reference);
    eprintln!("spot under a sky, NEE: relative RMSE {rel_rmse:.4}");
    // Measured 0.0275 on lavapipe (0.152 when NEE picked lights by power alone).
    assert!(rel_rmse <= 0.04, "NEE: relative RMSE {rel_rmse:.4}");
    assert_no_validation_messages(&ctx);
}
