//! `sppm info`: what a scene holds and the plan chosen for it.

use std::path::Path;

use super::{device_selectors, settings_from, CliResult, CommonArgs};
use sppm::interface::PassSums;
use sppm::render::plan::scene_features;
use sppm::render::{memory_plan, RenderPlan, RenderSettings};
use sppm::scene::{Scene, AUTO_CAMERA_RULE};

pub(crate) fn info(path: &Path, error: bool, common: &CommonArgs) -> CliResult {
    let import_start = std::time::Instant::now();
    let scene = Scene::load_with(path, &common.load_options())?;
    let import_seconds = import_start.elapsed().as_secs_f64();
    let settings = RenderSettings {
        error_estimate: error,
        devices: device_selectors(common.device.as_deref())?.len() as u32,
        ..settings_from(common, &scene)?
    };
    println!("scene: {}", path.display());
    print_contents(&scene);
    if scene.camera.automatic {
        println!("  automatic camera: {AUTO_CAMERA_RULE}");
    }
    println!("features:");
    for line in scene_features(&scene) {
        println!("  {line}");
    }
    println!("image: {}x{}", settings.width, settings.height);
    println!(
        "hit points: {} ({} per pixel), photons per iteration: {}",
        settings.hit_point_count(),
        settings.hit_points_per_pixel(),
        settings.photons_per_iteration
    );
    let plan = RenderPlan::new(&scene, &settings);
    println!("plan:");
    for line in plan.describe() {
        println!("  {line}");
    }
    println!("  passes:");
    for (pass, when) in plan.passes() {
        println!("    {pass}: {when}");
    }
    if settings.devices > 1 {
        let each_way = settings.hit_point_count() * std::mem::size_of::<PassSums>() as u64;
        println!(
            "  devices: {}, each iteration's photon paths split across them by index ranges in \
             proportion to their measured throughput (equal at first); the exchange reads every \
             device's pass sums and writes their total back: {} bytes per device each way, {} \
             per iteration",
            settings.devices,
            each_way,
            2 * settings.devices as u64 * each_way
        );
    }
    let (buffers, bvh_depth, bvh_build) = memory_plan(&scene, &settings)?;
    println!("  bvh depth: {bvh_depth}");
    println!(
        "  times: import {import_seconds:.3} s, BVH build {:.3} s",
        bvh_build.as_secs_f64()
    );
    let total: u64 = buffers.iter().map(|(_, b)| b).sum();
    println!(
        "device memory: {:.2} MiB in {} buffers (on each device)",
        total as f64 / 1048576.0,
        buffers.len()
    );
    for (name, bytes) in buffers {
        println!("  {name}: {bytes} bytes");
    }
    Ok(())
}

/// The scene's triangles, materials, textures, lights, bounds and camera.
fn print_contents(scene: &Scene) {
    println!(
        "triangles: {} ({} emissive; {} degenerate skipped at load)",
        scene.triangles.len(),
        scene.emissive_triangle_count(),
        scene.stats.degenerate_triangles_skipped
    );
    println!(
        "materials: {} ({} approximated: partial, metallic or textured transmission, cut-out emitters, normal maps off TEXCOORD_0)",
        scene.materials.len(),
        scene.stats.approximated_materials
    );
    for m in &scene.materials {
        println!(
            "  {:?}: {:?} base colour {:?} emission {:?}",
            m.name,
            m.kind,
            m.base_color.to_array(),
            m.emission.to_array()
        );
    }
    println!("textures: {}", scene.textures.len());
    for t in &scene.textures {
        println!(
            "  {}: {}x{}, wrap {:?}/{:?}",
            t.name, t.width, t.height, t.wrap_s, t.wrap_t
        );
    }
    print_lights(scene);
    println!(
        "bounds: {:?} .. {:?}",
        scene.bounds_min.to_array(),
        scene.bounds_max.to_array()
    );
    println!(
        "camera: {:?} at {:?}, yfov {:.2} deg",
        scene.camera.name,
        scene.camera.world_from_camera.w_axis.truncate().to_array(),
        scene.camera.yfov.to_degrees()
    );
}

/// Every punctual light and the environment.
fn print_lights(scene: &Scene) {
    println!("point lights: {}", scene.point_lights.len());
    for l in &scene.point_lights {
        println!(
            "  {:?} at {:?}, intensity {:?} cd",
            l.name,
            l.position.to_array(),
            l.intensity.to_array()
        );
    }
    println!("spot lights: {}", scene.spot_lights.len());
    for l in &scene.spot_lights {
        println!(
            "  {:?} at {:?} toward {:?}, intensity {:?} cd, cone {:.2}..{:.2} deg",
            l.name,
            l.position.to_array(),
            l.direction.to_array(),
            l.intensity.to_array(),
            l.inner_cone_angle.to_degrees(),
            l.outer_cone_angle.to_degrees()
        );
    }
    println!("directional lights: {}", scene.directional_lights.len());
    for l in &scene.directional_lights {
        println!(
            "  {:?} toward {:?}, illuminance {:?} lux",
            l.name,
            l.direction.to_array(),
            l.illuminance.to_array()
        );
    }
    match &scene.environment {
        Some(env) => match &env.map {
            Some(map) => println!(
                "environment: {}x{} map, strength {}",
                map.width, map.height, env.radiance.x
            ),
            None => println!(
                "environment: constant radiance {:?} cd/m^2",
                env.radiance.to_array()
            ),
        },
        None => println!("environment: none"),
    }
}
