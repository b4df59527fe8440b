//! Alpha (glTF 2.0 §3.9.4 alphaMode MASK and BLEND, on every ray), KHR_texture_transform,
//! TEXCOORD_1 and COLOR_0 rendered against analytic numbers: a striped cut-out's holes pass
//! camera rays, shadow rays and photons in the open fraction 3/4; BLEND at alpha 0.25 passes 75%;
//! a transformed emissive texture on TEXCOORD_1 matches a CPU lookup at the hand-computed
//! coordinates; COLOR_0 multiplies base colour and alpha. Files written by pygltflib and
//! glTF-Transform (tests/fixtures/external, tools/external-gltf/cutout_*) render to the same
//! analytic numbers.

mod common;
#[path = "texture_features/scenes.rs"]
mod scenes;

use std::f64::consts::PI;

use common::*;
use scenes::*;
use serde_json::{json, Value};
use sppm::render::{DirectLighting, RenderPlan, RenderSettings};
use sppm::scene::Scene;

const OPEN_FRACTION: f64 = 0.75;

/// Rotation by -90 degrees about X (x, y, z, w): the camera's and the sun's -Z turns to -Y.
const LOOK_DOWN: [f32; 4] = [
    -std::f32::consts::FRAC_1_SQRT_2,
    0.0,
    0.0,
    std::f32::consts::FRAC_1_SQRT_2,
];

fn camera(translation: [f32; 3], rotation: Option<[f32; 4]>) -> Value {
    let mut node = json!({"camera": 0, "translation": translation});
    if let Some(r) = rotation {
        node["rotation"] = json!(r);
    }
    node
}

const CAMERA: &str = r#"[{"type": "perspective", "perspective": {"yfov": 1.5707963267948966, "aspectRatio": 1.0, "znear": 0.01}}]"#;

/// The screen's material: black, `alpha` of baseColorFactor, `mode`; with the stripe texture
/// repeated 4 times across the quad by KHR_texture_transform's scale.
fn screen_material(alpha: f32, mode: &str, striped: bool) -> Value {
    let mut pbr = json!({"baseColorFactor": [0.0, 0.0, 0.0, alpha], "metallicFactor": 0.0, "roughnessFactor": 1.0});
    if striped {
        pbr["baseColorTexture"] =
            json!({"index": 0, "extensions": {"KHR_texture_transform": {"scale": [4.0, 4.0]}}});
    }
    json!({"name": "screen", "pbrMetallicRoughness": pbr, "alphaMode": mode})
}

/// Floor y = 0 and the screen y = 1, both x, z in [-2, 2]; a sun of illuminance `SUN` straight
/// down; the camera at y = 0.5 looking down (90 degrees): it sees the floor's x, z in
/// [-0.5, 0.5] and never the screen. The floor's COLOR_0 runs from `FLOOR_COLORS[0]` at z = -2
/// to `[1]` at z = 2.
fn shadow_scene(dir: &TempDir, screen: Value) -> Scene {
    write_png(&dir.path("stripes.png"), 4, 1, &STRIPE_RGBA);
    let mut b = GltfBuilder::new();
    let [near, far] = FLOOR_COLORS;
    let colors: Vec<f32> = [near, far, far, near].iter().flatten().copied().collect();
    b.quad(
        [
            [-2.0, 0.0, -2.0],
            [-2.0, 0.0, 2.0],
            [2.0, 0.0, 2.0],
            [2.0, 0.0, -2.0],
        ],
        &[("COLOR_0", 4, colors)],
        0,
    );
    let uv = vec![0.0, 0.0, 0.0, 1.0, 1.0, 1.0, 1.0, 0.0];
    b.quad(
        [
            [-2.0, 1.0, -2.0],
            [-2.0, 1.0, 2.0],
            [2.0, 1.0, 2.0],
            [2.0, 1.0, -2.0],
        ],
        &[("TEXCOORD_0", 2, uv)],
        1,
    );
    let mut extra = texture_json();
    extra["materials"] = json!([
        {"name": "floor", "pbrMetallicRoughness": {"baseColorFactor": [FLOOR_ALBEDO, FLOOR_ALBEDO, FLOOR_ALBEDO, 1.0], "metallicFactor": 0.0, "roughnessFactor": 1.0}},
        screen
    ]);
    extra["cameras"] = serde_json::from_str(CAMERA).expect("camera json");
    extra["extensionsUsed"] = json!(["KHR_lights_punctual", "KHR_texture_transform"]);
    extra["extensions"] =
        json!({"KHR_lights_punctual": {"lights": [{"type": "directional", "intensity": SUN}]}});
    extra["nodes"] = json!([
        camera([0.0, 0.5, 0.0], Some(LOOK_DOWN)),
        {"rotation": LOOK_DOWN, "extensions": {"KHR_lights_punctual": {"light": 0}}}
    ]);
    let path = b.write(dir, "shadow", extra);
    Scene::load(&path, None).expect("shadow scene loads")
}

const SUN: f32 = 3.0;

const FLOOR_ALBEDO: f32 = 0.8;

/// Mean floor radiance where nothing shades it, over the camera's view (z in [-0.5, 0.5]: the
/// colours' mean there is their mean at z = 0).
fn lit_floor(k: usize) -> f64 {
    let color = 0.5 * (FLOOR_COLORS[0][k] + FLOOR_COLORS[1][k]) as f64;
    FLOOR_ALBEDO as f64 * color * SUN as f64 / PI
}

fn channel_mean(image: &sppm::output::Image, k: usize) -> f64 {
    image.pixels.iter().map(|p| p[k] as f64).sum::<f64>() / image.pixels.len() as f64
}

/// The image's mean per channel against `fraction` of the unshaded floor, within `tolerance`
/// (relative); returns the worst relative error.
fn check_shadow(image: &sppm::output::Image, fraction: f64, tolerance: f64, label: &str) -> f64 {
    assert_finite(image);
    let mut worst = 0.0f64;
    for k in 0..3 {
        let want = fraction * lit_floor(k);
        let got = channel_mean(image, k);
        let error = (got / want - 1.0).abs();
        eprintln!(
            "{label}: channel {k} mean {got:.5}, analytic {want:.5} ({:.2}% off)",
            100.0 * error
        );
        worst = worst.max(error);
    }
    assert!(
        worst <= tolerance,
        "{label}: {:.2}% off the analytic mean (tolerance {:.1}%)",
        100.0 * worst,
        100.0 * tolerance
    );
    worst
}

/// The striped cut-out (MASK) casts its shadow on 1/4 of the floor: with NEE (shadow rays) the
/// image mean is 3/4 of the unshaded floor's, and the G channel (constant COLOR_0) is dark in
/// 1/4 of the pixels; with photons only (photon rays) the mean is 3/4 too.
#[test]
fn masked_stripes_cast_a_quarter_shadow() {
    let Some(ctx) = device() else { return };
    let dir = TempDir::new("mask-shadow");
    let scene = shadow_scene(&dir, screen_material(1.0, "MASK", true));
    let plan = RenderPlan::new(&scene, &settings(64, 64, 20_000));
    assert!(plan.has_alpha && plan.has_vertex_colors && plan.has_textures);

    let out = render(&ctx, &scene, settings(64, 64, 20_000), 8);
    check_shadow(&out.image, OPEN_FRACTION, 0.005, "MASK shadow, NEE");
    let lit_g = lit_floor(1);
    let dark = out
        .image
        .pixels
        .iter()
        .filter(|p| (p[1] as f64) < 0.5 * lit_g)
        .count();
    let dark_fraction = dark as f64 / out.image.pixels.len() as f64;
    eprintln!(
        "MASK shadow, NEE: {dark} of {} pixels dark ({dark_fraction:.4})",
        out.image.pixels.len()
    );
    assert!(
        (dark_fraction - (1.0 - OPEN_FRACTION)).abs() <= 1.0 / 64.0,
        "dark fraction {dark_fraction}"
    );

    let photons = RenderSettings {
        direct: DirectLighting::Photons,
        ..settings(64, 64, 100_000)
    };
    let out = render(&ctx, &scene, photons, 32);
    check_shadow(&out.image, OPEN_FRACTION, 0.03, "MASK shadow, photons only");
    assert_no_validation_messages(&ctx);
}

/// BLEND at alpha 0.25 passes 75% of the sun's light, by shadow rays (NEE) and by photons. The
/// noise: each pixel's shadow ray passes or not with p = 0.75 per iteration, so over 64 x 64
/// pixels and 16 iterations the mean's relative standard deviation is sqrt(0.25 / 0.75 / 65536)
/// = 0.23%; the tolerance 1% is 4 of them.
#[test]
fn blended_screen_passes_three_quarters_of_the_light() {
    let Some(ctx) = device() else { return };
    let dir = TempDir::new("blend-shadow");
    let scene = shadow_scene(&dir, screen_material(0.25, "BLEND", false));
    let out = render(&ctx, &scene, settings(64, 64, 20_000), 16);
    check_shadow(&out.image, 0.75, 0.01, "BLEND 0.25 shadow, NEE");
    // Same seed, same bits: the stochastic draws are a hash of the ray.
    let again = render(&ctx, &scene, settings(64, 64, 20_000), 16);
    assert_eq!(
        image_bits(&out.image),
        image_bits(&again.image),
        "BLEND render is not deterministic"
    );

    let photons = RenderSettings {
        direct: DirectLighting::Photons,
        ..settings(64, 64, 100_000)
    };
    let out = render(&ctx, &scene, photons, 32);
    check_shadow(&out.image, 0.75, 0.03, "BLEND 0.25 shadow, photons only");
    assert_no_validation_messages(&ctx);
}

/// A quad x, y in [-1, 1] at z = 0 facing the camera at z = 1 (90 degrees: the quad fills the
/// view), under a constant sky `SKY`. `attributes` are per corner: (-1, -1), (1, -1), (1, 1),
/// (-1, 1).
fn screen_in_sky(
    dir: &TempDir,
    name: &str,
    material: Value,
    attributes: &[(&str, usize, Vec<f32>)],
    extra: Value,
) -> Scene {
    let b = striped_unit_quad(dir, attributes);
    let mut root = extra;
    root["materials"] = json!([material]);
    root["cameras"] = serde_json::from_str(CAMERA).expect("camera json");
    root["extensionsUsed"] = json!(["KHR_texture_transform"]);
    root["nodes"] = json!([camera([0.0, 0.0, 1.0], None)]);
    root["scene_extras"] = json!({"environment": {"color": [SKY, SKY, SKY]}});
    let path = b.write(dir, name, root);
    Scene::load(&path, None).expect("screen scene loads")
}

const SKY: f32 = 2.0;

/// Camera rays: through the holes of the black striped screen the sky is seen, so the image
/// mean is 3/4 of the sky; a black BLEND screen of alpha 0.25 shows 75% of it (per pixel and
/// iteration a Bernoulli draw: over 64 x 64 pixels and 16 iterations the relative standard
/// deviation of the mean is 0.23%, tolerance 1%); COLOR_0 alpha running from 0 at x = -1 to 1 at
/// x = 1 under MASK opens the left half.
#[test]
fn camera_rays_see_the_sky_through_the_holes() {
    let Some(ctx) = device() else { return };
    let dir = TempDir::new("holes");
    let cases = [
        (
            "stripes",
            screen_material(1.0, "MASK", true),
            vec![("TEXCOORD_0", 2, screen_uv())],
            OPEN_FRACTION,
            0.002,
        ),
        (
            "blend",
            screen_material(0.25, "BLEND", false),
            vec![],
            0.75,
            0.01,
        ),
        (
            "color-alpha",
            screen_material(1.0, "MASK", false),
            vec![(
                "COLOR_0",
                4,
                vec![
                    0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0,
                ],
            )],
            0.5,
            0.002,
        ),
    ];
    for (name, material, attributes, open, tolerance) in cases {
        let scene = screen_in_sky(&dir, name, material, &attributes, texture_json());
        let out = render(&ctx, &scene, settings(64, 64, 10_000), 16);
        assert_finite(&out.image);
        for k in 0..3 {
            let got = channel_mean(&out.image, k);
            let want = open * SKY as f64;
            let error = (got / want - 1.0).abs();
            eprintln!(
                "{name}: channel {k} mean {got:.5}, open fraction x sky {want:.5} ({:.2}% off)",
                100.0 * error
            );
            assert!(
                error <= tolerance,
                "{name}: {:.2}% off (tolerance {:.1}%)",
                100.0 * error,
                100.0 * tolerance
            );
        }
    }
    assert_no_validation_messages(&ctx);
}

// ---- KHR_texture_transform and TEXCOORD_1 ----

/// 4 x 4 texels, all different (R by column, G by row, B by both).
fn transform_texels() -> Vec<u8> {
    let mut rgba = Vec::new();
    for row in 0..4u8 {
        for column in 0..4u8 {
            rgba.extend_from_slice(&[
                30 + 70 * column,
                20 + 75 * row,
                230 - 25 * (row + column),
                255,
            ]);
        }
    }
    rgba
}

/// Bilinear REPEAT lookup of `transform_texels` (sRGB-decoded), glTF uv (origin top-left).
fn lookup(texels: &[u8], u: f64, v: f64) -> [f64; 3] {
    let (x, y) = (u.rem_euclid(1.0) * 4.0 - 0.5, v.rem_euclid(1.0) * 4.0 - 0.5);
    let (x0, y0) = (x.floor(), y.floor());
    let (fx, fy) = (x - x0, y - y0);
    let texel = |i: f64, j: f64| {
        let (i, j) = (
            (i as i64).rem_euclid(4) as usize,
            (j as i64).rem_euclid(4) as usize,
        );
        let at = (j * 4 + i) * 4;
        [0, 1, 2].map(|k| srgb_to_linear(texels[at + k]))
    };
    let mix = |a: [f64; 3], b: [f64; 3], t: f64| [0, 1, 2].map(|k| a[k] * (1.0 - t) + b[k] * t);
    let top = mix(texel(x0, y0), texel(x0 + 1.0, y0), fx);
    let bottom = mix(texel(x0, y0 + 1.0), texel(x0 + 1.0, y0 + 1.0), fx);
    mix(top, bottom, fy)
}

const ROTATION: f64 = 0.5;

/// The image an emissive screen with `transform_texels` shows, each pixel the mean of 8 x 8
/// lookups at the coordinates `uv_at` gives for film points (u, v) in [0, 1]^2.
fn reference(
    width: u32,
    height: u32,
    uv_at: impl Fn(f64, f64) -> (f64, f64),
) -> sppm::output::Image {
    let texels = transform_texels();
    let mut image = sppm::output::Image::new(width, height);
    for y in 0..height {
        for x in 0..width {
            let mut sum = [0.0f64; 3];
            for a in 0..8 {
                for b in 0..8 {
                    let fu = (x as f64 + (a as f64 + 0.5) / 8.0) / width as f64;
                    let fv = (y as f64 + (b as f64 + 0.5) / 8.0) / height as f64;
                    let (u, v) = uv_at(fu, fv);
                    let c = lookup(&texels, u, v);
                    for k in 0..3 {
                        sum[k] += c[k] / 64.0;
                    }
                }
            }
            image.pixels[(y * width + x) as usize] = sum.map(|s| s as f32);
        }
    }
    image
}

/// An emissive screen whose texture reads TEXCOORD_1 (KHR_texture_transform's texCoord
/// override; TEXCOORD_0 is all zeros) through offset (0.3, 0.1), rotation 0.5 and scale
/// (1.5, 0.8): each pixel is the texture at the transformed coordinates, against a CPU lookup
/// there (relative RMSE <= 1%), and not at the untransformed or oppositely rotated ones.
#[test]
fn texture_transform_moves_the_texels_where_the_extension_says() {
    let Some(ctx) = device() else { return };
    let dir = TempDir::new("transform");
    write_png(&dir.path("texels.png"), 4, 4, &transform_texels());
    let material = json!({"name": "shown", "pbrMetallicRoughness": {"baseColorFactor": [0.0, 0.0, 0.0, 1.0],
        "metallicFactor": 0.0, "roughnessFactor": 1.0}, "emissiveFactor": [1.0, 1.0, 1.0],
        "emissiveTexture": {"index": 0, "texCoord": 0, "extensions": {"KHR_texture_transform":
            {"offset": OFFSET, "rotation": ROTATION, "scale": SCALE, "texCoord": 1}}}});
    let extra = json!({"textures": [{"source": 0}], "images": [{"uri": "texels.png"}],
        "extensionsRequired": ["KHR_texture_transform"]});
    let attributes = [
        ("TEXCOORD_0", 2, vec![0.0; 8]),
        ("TEXCOORD_1", 2, screen_uv()),
    ];
    let scene = screen_in_sky(&dir, "transform", material, &attributes, extra);
    let (w, h) = (64, 64);
    let settings = RenderSettings {
        seed: 3,
        ..settings(w, h, 1000)
    };
    let out = render(&ctx, &scene, settings, 32);
    assert_finite(&out.image);
    let expected = reference(w, h, |u, v| transformed(u, v, ROTATION));
    let m = metrics(&out.image, &expected);
    let untransformed = metrics(&out.image, &reference(w, h, |u, v| (u, v)));
    let reversed = metrics(
        &out.image,
        &reference(w, h, |u, v| transformed(u, v, -ROTATION)),
    );
    eprintln!(
        "texture transform: relative RMSE {:.4} against the extension's coordinates, {:.4} against \
         untransformed ones, {:.4} against the opposite rotation",
        m.rel_rmse, untransformed.rel_rmse, reversed.rel_rmse
    );
    assert!(
        m.rel_rmse <= 0.01,
        "relative RMSE {:.4} > 1% (means {:.4} vs {:.4})",
        m.rel_rmse,
        m.mean_image,
        m.mean_reference
    );
    assert!(untransformed.rel_rmse > 10.0 * m.rel_rmse.max(0.005));
    assert!(reversed.rel_rmse > 10.0 * m.rel_rmse.max(0.005));
    assert_no_validation_messages(&ctx);
}

/// Both writers' files render to the analytic mean: 3/4 of the unshaded floor (NEE).
#[test]
fn external_cutouts_render_to_the_analytic_shadow() {
    let Some(ctx) = device() else { return };
    for (file, scene) in external_cutouts() {
        let out = render(&ctx, &scene, settings(64, 64, 20_000), 8);
        check_shadow(&out.image, OPEN_FRACTION, 0.005, file);
    }
    assert_no_validation_messages(&ctx);
}
