//! Spot, directional and environment lights without a device: import with their parameters,
//! the render plan's light kinds, the spot falloff's solid angle, and bad input named. The
//! scenes (tests/lights/scenes.rs) are a 4 x 4 m diffuse plane at y = 0 with one light; their
//! renders against analytic images are lights_device.rs.

mod common;
#[path = "lights/scenes.rs"]
mod scenes;

use common::*;
use glam::Vec3;
use scenes::*;
use serde_json::{json, Value};
use sppm::interface::{
    ENVIRONMENT_CONSTANT, ENVIRONMENT_MAP, SPEC_ENVIRONMENT, SPEC_HAS_DIRECTIONAL_LIGHTS,
    SPEC_HAS_SPOT_LIGHTS,
};
use sppm::output::Image;
use sppm::render::{RenderPlan, RenderSettings};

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
