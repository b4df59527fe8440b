//! The plan of the stability cases (DESIGN.md §7) without a device: `--direct auto` leaves NEE
//! out only where glass encloses every light (the scenes of tests/stress/scenes.rs). Their
//! renders: stress_device.rs.

mod common;
#[path = "stress/scenes.rs"]
mod scenes;

use common::*;
use glam::Vec3;
use scenes::*;
use sppm::render::{DirectLighting, RenderPlan, RenderSettings};
use sppm::scene::Scene;

// ---------------------------------------------------------------------------------------------
// helpers

/// The light probe (`--direct auto`, the default) leaves NEE out for the light in the closed
/// cube, whose every shadow ray the glass blocks, and keeps it once the cube has an opening
/// (one face, two triangles, off) and in the bare room.
#[test]
fn the_plan_leaves_nee_out_only_where_glass_encloses_every_light() {
    let auto = RenderSettings::default();
    assert_eq!(auto.direct, DirectLighting::Auto);
    let (bare, closed) = point_light_in_a_glass_cube(0);
    let (_, open) = point_light_in_a_glass_cube(2);
    let plan = |scene: &Scene| RenderPlan::new(scene, &auto);
    let closed_plan = plan(&closed);
    let probe = closed_plan.light_probe.expect("auto runs the probe");
    assert_eq!(closed_plan.direct, DirectLighting::Photons, "{probe:?}");
    assert!(probe.rays_traced >= 256, "{probe:?}");
    assert_eq!(plan(&open).direct, DirectLighting::NextEvent);
    assert_eq!(plan(&bare).direct, DirectLighting::NextEvent);
    // A lamp 1 km from a 4 m plane: the probe aims at the triangles' sphere, not the whole
    // sphere of directions (which would miss the plane with every ray).
    let mut far = load("plane-point");
    far.point_lights[0].position = Vec3::new(1000.0, 1.0, 0.0);
    recompute_bounds(&mut far);
    assert_eq!(plan(&far).direct, DirectLighting::NextEvent);
    // An explicit choice is kept, probe or not.
    let nee = RenderSettings {
        direct: DirectLighting::NextEvent,
        ..RenderSettings::default()
    };
    let forced = RenderPlan::new(&closed, &nee);
    assert_eq!(forced.direct, DirectLighting::NextEvent);
    assert!(forced.light_probe.is_none());
}
