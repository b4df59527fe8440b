//! Spot, directional and environment lights: import (CPU) and renders against analytic images
//! (device tier). Every scene is a 4 x 4 m diffuse plane (albedo 0.5) at y = 0 with one light,
//! written as glTF into a temp folder. The analytic images are pixel means of the closed-form
//! radiance over 8 x 8 stratified points per pixel (the renderer's box filter).

mod common;

use common::analytic;
use common::metrics::relative_rmse_where;
use common::*;
use glam::Vec3;
use serde_json::{json, Value};
use sppm::interface::{
    ENVIRONMENT_CONSTANT, ENVIRONMENT_MAP, SPEC_ENVIRONMENT, SPEC_HAS_DIRECTIONAL_LIGHTS,
    SPEC_HAS_SPOT_LIGHTS,
};
use sppm::output::Image;
use sppm::render::{RenderPlan, RenderSettings};
use sppm::scene::{Scene, SceneError};

const ALBEDO: f32 = 0.5;
const PLANE_HALF: f32 = 2.0;

// ---------------------------------------------------------------------------------------------
// scenes

/// Rotation about +X by `angle` as a glTF quaternion [x, y, z, w].
fn rotation_x(angle: f32) -> [f32; 4] {
    [(angle / 2.0).sin(), 0.0, 0.0, (angle / 2.0).cos()]
}

/// A camera node looking down -Y from (0, 2, 0) (local -Z to world -Y).
fn camera_looking_down() -> Value {
    json!({"name": "camera", "camera": 0, "translation": [0.0, 2.0, 0.0],
           "rotation": rotation_x(-std::f32::consts::FRAC_PI_2)})
}

/// The plane, the camera node and the light nodes, with `extensions`/`extras` merged in.
fn plane_scene(camera: Value, light_nodes: Vec<Value>, lights: Vec<Value>, extras: Value) -> Value {
    let h = PLANE_HALF;
    let positions: [[f32; 3]; 4] = [[-h, 0.0, -h], [h, 0.0, -h], [h, 0.0, h], [-h, 0.0, h]];
    // Counter-clockwise seen from +Y.
    let indices: [u32; 6] = [0, 2, 1, 0, 3, 2];
    let bytes = geometry_bytes(&positions, &indices);
    let uri = data_uri(&bytes);
    let mut nodes = vec![json!({"name": "plane", "mesh": 0}), camera];
    nodes.extend(light_nodes);
    let node_indices: Vec<usize> = (0..nodes.len()).collect();
    let mut gltf = json!({
        "asset": {"version": "2.0"},
        "scene": 0,
        "scenes": [{"name": "lights-test", "nodes": node_indices, "extras": extras}],
        "nodes": nodes,
        "cameras": [{"name": "camera", "type": "perspective",
                     "perspective": {"yfov": std::f32::consts::FRAC_PI_3, "aspectRatio": 1.0, "znear": 0.001}}],
        "meshes": [{"name": "plane", "primitives": [
            {"attributes": {"POSITION": 0}, "indices": 1, "material": 0}]}],
        "materials": [{"name": "diffuse",
            "pbrMetallicRoughness": {"baseColorFactor": [ALBEDO, ALBEDO, ALBEDO, 1.0],
                                     "metallicFactor": 0.0, "roughnessFactor": 1.0}}],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3",
             "min": [-h, 0.0, -h], "max": [h, 0.0, h]},
            {"bufferView": 1, "componentType": 5125, "count": 6, "type": "SCALAR"}
        ],
        "bufferViews": [
            {"buffer": 0, "byteOffset": 0, "byteLength": 48},
            {"buffer": 0, "byteOffset": 48, "byteLength": 24}
        ],
        "buffers": [{"uri": uri, "byteLength": bytes.len()}]
    });
    if !lights.is_empty() {
        gltf["extensionsUsed"] = json!(["KHR_lights_punctual"]);
        gltf["extensions"] = json!({"KHR_lights_punctual": {"lights": lights}});
    }
    gltf
}

fn write_and_load(dir: &TempDir, gltf: &Value) -> Result<Scene, SceneError> {
    let path = dir.path("scene.gltf");
    std::fs::write(&path, serde_json::to_vec_pretty(gltf).unwrap()).unwrap();
    Scene::load(&path, None)
}

const SPOT_POSITION: Vec3 = Vec3::new(0.3, 1.0, 0.2);
const SPOT_INTENSITY: [f32; 3] = [5.0, 4.0, 3.0];
const SPOT_INNER: f32 = 0.4;
const SPOT_OUTER: f32 = 0.75;

/// A spot light 1 m over the plane pointing straight down, its falloff ring in view.
fn spot_scene() -> Value {
    let node = json!({"name": "spot", "translation": SPOT_POSITION.to_array(),
        "rotation": rotation_x(-std::f32::consts::FRAC_PI_2),
        "extensions": {"KHR_lights_punctual": {"light": 0}}});
    let light = json!({"name": "spot", "type": "spot", "color": [1.0, 0.8, 0.6], "intensity": 5.0,
        "spot": {"innerConeAngle": SPOT_INNER, "outerConeAngle": SPOT_OUTER}});
    plane_scene(camera_looking_down(), vec![node], vec![light], json!({}))
}

/// The sun's direction of travel: local -Z rotated by -60 degrees about X.
const SUN_ANGLE: f32 = -std::f32::consts::FRAC_PI_3;
const SUN_ILLUMINANCE: [f32; 3] = [3.0, 2.7, 2.1];

fn sun_scene() -> Value {
    let node = json!({"name": "sun", "rotation": rotation_x(SUN_ANGLE),
        "extensions": {"KHR_lights_punctual": {"light": 0}}});
    let light = json!({"name": "sun", "type": "directional", "color": [1.0, 0.9, 0.7],
                       "intensity": 3.0});
    plane_scene(camera_looking_down(), vec![node], vec![light], json!({}))
}

const ENVIRONMENT: [f32; 3] = [0.8, 1.0, 1.2];
const ENV_CAMERA: Vec3 = Vec3::new(0.0, 0.6, 2.5);
const ENV_CAMERA_PITCH: f32 = -0.2;

/// Only a constant environment; the camera sees the plane and the sky above its far edge.
fn environment_scene() -> Value {
    let camera = json!({"name": "camera", "camera": 0, "translation": ENV_CAMERA.to_array(),
                        "rotation": rotation_x(ENV_CAMERA_PITCH)});
    plane_scene(
        camera,
        vec![],
        vec![],
        json!({"environment": {"color": ENVIRONMENT}}),
    )
}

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

// ---------------------------------------------------------------------------------------------
// import

#[test]
fn spot_directional_and_environment_import_with_their_parameters() {
    let dir = TempDir::new("import");
    let spot = write_and_load(&dir, &spot_scene()).expect("spot scene loads");
    assert_eq!(spot.spot_lights.len(), 1);
    let l = &spot.spot_lights[0];
    assert!((l.position - SPOT_POSITION).length() < 1e-6);
    assert!(
        (l.direction - Vec3::NEG_Y).length() < 1e-6,
        "{:?}",
        l.direction
    );
    assert!((l.intensity - Vec3::from(SPOT_INTENSITY)).length() < 1e-5);
    assert_eq!(
        (l.inner_cone_angle, l.outer_cone_angle),
        (SPOT_INNER, SPOT_OUTER)
    );
    // The spot's position counts towards the bounds.
    assert!((spot.bounds_max.y - 1.0).abs() < 1e-6);

    let sun = write_and_load(&dir, &sun_scene()).expect("sun scene loads");
    assert_eq!(sun.directional_lights.len(), 1);
    let d = sun.directional_lights[0].direction;
    let expected = Vec3::new(0.0, SUN_ANGLE.sin(), -SUN_ANGLE.cos());
    assert!((d - expected).length() < 1e-5, "{d:?} vs {expected:?}");
    assert!((sun.directional_lights[0].illuminance - Vec3::from(SUN_ILLUMINANCE)).length() < 1e-5);

    // An environment alone is a light.
    let env = write_and_load(&dir, &environment_scene()).expect("environment scene loads");
    assert_eq!(
        env.environment.as_ref().map(|e| e.radiance),
        Some(Vec3::from(ENVIRONMENT))
    );
    assert!(env.point_lights.is_empty() && env.spot_lights.is_empty());
}

/// Each light kind switches on its own shader variant (DESIGN.md §4), and `sppm info` says so.
#[test]
fn render_plan_compiles_in_only_the_light_kinds_present() {
    let dir = TempDir::new("plan");
    let settings = RenderSettings::default();
    let spot = write_and_load(&dir, &spot_scene()).expect("loads");
    let plan = RenderPlan::new(&spot, &settings);
    assert!(plan.has_spot_lights && !plan.has_directional_lights && !plan.has_environment);
    assert!(!plan.has_point_lights && !plan.has_area_lights);
    let lines = plan.describe();
    assert!(
        lines.contains(&"spot-light sampling: compiled in".to_string()),
        "{lines:?}"
    );
    let sun = write_and_load(&dir, &sun_scene()).expect("loads");
    let plan = RenderPlan::new(&sun, &settings);
    assert!(plan.has_directional_lights && !plan.has_spot_lights && !plan.has_environment);
    let env = write_and_load(&dir, &environment_scene()).expect("loads");
    let plan = RenderPlan::new(&env, &settings);
    assert!(plan.has_environment && !plan.has_directional_lights && !plan.has_spot_lights);
    let specialization = plan.specialization();
    for (id, value) in [
        (SPEC_HAS_SPOT_LIGHTS, 0),
        (SPEC_HAS_DIRECTIONAL_LIGHTS, 0),
        (SPEC_ENVIRONMENT, ENVIRONMENT_CONSTANT),
    ] {
        assert!(
            specialization.contains(&(id, value)),
            "spec {id} != {value}: {specialization:?}"
        );
    }
}

/// The spot's power integral (exact) against a midpoint quadrature of the falloff over the
/// sphere, for a soft cone, a hard one (inner = outer) and a wide one.
#[test]
fn spot_falloff_solid_angle_matches_quadrature() {
    for (inner, outer) in [
        (0.3f32, 0.5f32),
        (0.4, 0.4),
        (0.0, std::f32::consts::FRAC_PI_2),
        (1.2, 1.3),
    ] {
        let light = sppm::scene::SpotLight {
            name: String::new(),
            position: Vec3::ZERO,
            direction: Vec3::NEG_Z,
            intensity: Vec3::ONE,
            inner_cone_angle: inner,
            outer_cone_angle: outer,
        };
        // Integral over cos(theta) in [-1, 1] of 2 pi att, 2e6 midpoints.
        let n = 2_000_000;
        let quadrature: f64 = (0..n)
            .map(|i| {
                let c = -1.0 + 2.0 * (i as f64 + 0.5) / n as f64;
                light.attenuation(c as f32) as f64
            })
            .sum::<f64>()
            * 2.0
            / n as f64
            * 2.0
            * std::f64::consts::PI;
        let exact = light.falloff_solid_angle();
        assert!(
            (exact - quadrature).abs() <= 1e-4 * quadrature,
            "inner {inner} outer {outer}: exact {exact} vs quadrature {quadrature}"
        );
    }
}

fn spot_with(spot: Value) -> Value {
    let mut gltf = spot_scene();
    gltf["extensions"]["KHR_lights_punctual"]["lights"][0]["spot"] = spot;
    gltf
}

#[test]
fn bad_spot_angles_are_rejected_naming_the_light() {
    let dir = TempDir::new("bad-spot");
    let cases = [
        (
            json!({"outerConeAngle": 1.6}),
            "outerConeAngle",
            "(0, pi/2]",
        ),
        (
            json!({"outerConeAngle": -0.2}),
            "outerConeAngle",
            "(0, pi/2]",
        ),
        (
            json!({"outerConeAngle": 0.0}),
            "outerConeAngle",
            "(0, pi/2]",
        ),
        (
            json!({"innerConeAngle": 0.6, "outerConeAngle": 0.5}),
            "innerConeAngle",
            "[0, outerConeAngle",
        ),
        (
            json!({"innerConeAngle": -0.1, "outerConeAngle": 0.5}),
            "innerConeAngle",
            "[0, outerConeAngle",
        ),
    ];
    for (spot, field, message) in cases {
        let element =
            format!("KHR_lights_punctual.lights[0] \"spot\".spot.{field} (on nodes[2] \"spot\")");
        expect_error(write_and_load(&dir, &spot_with(spot)), &element, message);
    }
}

#[test]
fn bad_environment_extras_are_rejected_naming_the_element() {
    let dir = TempDir::new("bad-environment");
    let cases = [
        (
            json!({"color": [1.0, -0.5, 1.0]}),
            "environment.color",
            "non-negative finite",
        ),
        (json!({"color": [1.0, 1.0]}), "environment.color", "three"),
        (json!({"color": "white"}), "environment.color", "three"),
        (
            json!({"color": [1.0, null, 1.0]}),
            "environment.color",
            "three",
        ),
        (
            json!({"colour": [1.0, 1.0, 1.0]}),
            "environment",
            "unknown key \"colour\"",
        ),
        (json!({}), "environment", "needs \"color\""),
        (json!([1.0, 1.0, 1.0]), "environment", "must be an object"),
        (
            json!({"map": "missing.exr"}),
            "environment.map",
            "cannot read the map",
        ),
        (
            json!({"map": "../sky.exr"}),
            "environment.map",
            "leaves the scene's folder",
        ),
        (json!({"map": 3}), "environment.map", "must be a file name"),
        (
            json!({"map": "sky.exr", "strength": -1.0}),
            "environment.strength",
            "non-negative finite",
        ),
        (
            json!({"map": "sky.exr", "color": [1.0, 1.0, 1.0]}),
            "environment",
            "either \"color\" or \"map\"",
        ),
        (
            json!({"strength": 2.0, "color": [1.0, 1.0, 1.0]}),
            "environment",
            "only to a \"map\"",
        ),
    ];
    for (environment, element, message) in cases {
        let mut gltf = environment_scene();
        gltf["scenes"][0]["extras"]["environment"] = environment;
        let element = format!("scenes[0].extras.{element}");
        expect_error(write_and_load(&dir, &gltf), &element, message);
    }
    // A number too large for f32 is not finite.
    let mut gltf = environment_scene();
    gltf["scenes"][0]["extras"]["environment"] = json!({"color": [1e39, 1.0, 1.0]});
    expect_error(
        write_and_load(&dir, &gltf),
        "scenes[0].extras.environment.color",
        "finite",
    );
}

// ---------------------------------------------------------------------------------------------
// environment map

const MAP_WIDTH: u32 = 16;
const MAP_HEIGHT: u32 = 8;
const MAP_STRENGTH: f32 = 1.5;
/// The bright texel (column, row): a small "sun" in the upper hemisphere, off to one side.
const MAP_SUN: (u32, u32) = (11, 1);

/// A 16 x 8 map: red rising with the column (so a mirrored longitude shows), green with the row,
/// and one bright texel.
fn map_texel(column: u32, row: u32) -> [f32; 3] {
    if (column, row) == MAP_SUN {
        return [40.0, 36.0, 30.0];
    }
    [0.2 + 0.05 * column as f32, 0.3 + 0.04 * row as f32, 0.5]
}

fn write_map(dir: &TempDir) {
    let mut image = Image::new(MAP_WIDTH, MAP_HEIGHT);
    for row in 0..MAP_HEIGHT {
        for column in 0..MAP_WIDTH {
            image.set(column, row, map_texel(column, row));
        }
    }
    sppm::output::write_exr(&dir.path("sky.exr"), &image, &[], &[]).expect("map written");
}

fn map_scene() -> Value {
    let mut gltf = environment_scene();
    gltf["scenes"][0]["extras"] =
        json!({"environment": {"map": "sky.exr", "strength": MAP_STRENGTH}});
    gltf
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

#[test]
fn environment_map_imports_and_switches_its_variant() {
    let dir = TempDir::new("map-import");
    write_map(&dir);
    let scene = write_and_load(&dir, &map_scene()).expect("map scene loads");
    let env = scene.environment.as_ref().expect("environment");
    assert_eq!(env.radiance, Vec3::splat(MAP_STRENGTH));
    let map = env.map.as_ref().expect("map");
    assert_eq!((map.width, map.height), (MAP_WIDTH, MAP_HEIGHT));
    let sun = (MAP_SUN.1 * MAP_WIDTH + MAP_SUN.0) as usize;
    assert_eq!(map.texels[sun], map_texel(MAP_SUN.0, MAP_SUN.1));
    let plan = RenderPlan::new(&scene, &RenderSettings::default());
    assert!(plan
        .specialization()
        .contains(&(SPEC_ENVIRONMENT, ENVIRONMENT_MAP)));

    // A negative texel is refused with its position.
    let mut image = Image::new(2, 1);
    image.set(1, 0, [0.5, -1.0, 0.5]);
    sppm::output::write_exr(&dir.path("sky.exr"), &image, &[], &[]).expect("written");
    expect_error(
        write_and_load(&dir, &map_scene()),
        "scenes[0].extras.environment.map",
        "pixel (1, 0) is negative",
    );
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
