//! The showcase scenes (scenes/<name>/, written by tools/scenes/make_showcase.py, README
//! "Scenes"): each loads, the render plan compiles in the feature it is meant to show, and the
//! committed files are what the generator writes. Their renders: showcase_device.rs.

mod common;

use std::process::Command;

use common::*;
use glam::Vec3;
use sppm::render::{DirectLighting, RenderPlan, RenderSettings};
use sppm::scene::{MaterialKind, Scene};

fn plan(scene: &Scene) -> RenderPlan {
    RenderPlan::new(scene, &RenderSettings::default())
}

/// Bounds of the triangles whose material has this name.
fn material_bounds(scene: &Scene, material: &str) -> (Vec3, Vec3) {
    let index = scene
        .materials
        .iter()
        .position(|m| m.name == material)
        .unwrap_or_else(|| panic!("material {material:?} in {}", scene.source.display()));
    let (mut lo, mut hi) = (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));
    for t in scene
        .triangles
        .iter()
        .filter(|t| t.material as usize == index)
    {
        for p in t.positions {
            lo = lo.min(p);
            hi = hi.max(p);
        }
    }
    assert!(lo.x <= hi.x, "no triangles of {material:?}");
    (lo, hi)
}

#[test]
fn showcase_scenes_load_at_256_with_few_triangles_and_nothing_skipped() {
    for name in SHOWCASE {
        let scene = load(name);
        assert_eq!(scene.image_size, Some((256, 256)), "{name}: extras size");
        assert!(
            (30..=5000).contains(&scene.triangles.len()),
            "{name}: {} triangles",
            scene.triangles.len()
        );
        assert_eq!(scene.stats.degenerate_triangles_skipped, 0, "{name}");
        assert_eq!(scene.stats.approximated_materials, 0, "{name}");
    }
}

#[test]
fn each_showcase_scene_plans_the_feature_it_shows() {
    for name in SHOWCASE.iter().filter(|n| **n != "lamp-behind-glass") {
        let p = plan(&load(name));
        assert_eq!(
            p.direct,
            DirectLighting::NextEvent,
            "{name}: {:?}",
            p.light_probe
        );
    }
    let caustic = plan(&load("caustic"));
    assert!(caustic.has_specular && caustic.has_spot_lights);
    assert!(!caustic.has_glossy && !caustic.has_textures && caustic.lens.is_none());

    let lamp_scene = load("lamp-behind-glass");
    let lamp = plan(&lamp_scene);
    assert!(lamp.has_specular && lamp.has_area_lights);
    assert!(!lamp.has_point_lights && !lamp.has_spot_lights && !lamp.has_environment);
    // No shadow ray from the room reaches the bulb: the plan leaves NEE out.
    assert_eq!(
        lamp.direct,
        DirectLighting::Photons,
        "{:?}",
        lamp.light_probe
    );
    // The only emitter sits inside the glass: its light reaches the room only by refraction.
    let (bulb_lo, bulb_hi) = material_bounds(&lamp_scene, "bulb");
    let (glass_lo, glass_hi) = material_bounds(&lamp_scene, "lantern glass");
    assert!(bulb_lo.cmpgt(glass_lo).all() && bulb_hi.cmplt(glass_hi).all());
    assert!(lamp_scene
        .materials
        .iter()
        .filter(|m| m.is_emissive())
        .all(|m| m.name == "bulb"));

    let mirror_scene = load("mirror");
    let mirror = plan(&mirror_scene);
    assert!(mirror.has_specular && mirror.has_area_lights);
    assert!(mirror_scene
        .materials
        .iter()
        .any(|m| matches!(m.kind, MaterialKind::Mirror)));

    let dof = plan(&load("depth-of-field"));
    let lens = dof.lens.expect("depth-of-field has a thin lens");
    assert!(lens.aperture_radius > 0.0 && lens.focus_distance > 1.0);
    assert!(dof.has_directional_lights && dof.has_environment && dof.motion.is_none());

    let blur = plan(&load("motion-blur"));
    let (shutter, nodes) = blur.motion.expect("motion-blur moves");
    assert!(shutter[1] > shutter[0]);
    assert_eq!(nodes, vec!["nodes[3] \"rolling die\"".to_string()]);
    assert!(blur.has_directional_lights && blur.lens.is_none());

    let env = plan(&load("textured-environment"));
    assert!(env.has_textures && env.has_environment && env.has_environment_map);
    assert!(env.has_glossy && !env.has_specular);
    assert!(!env.has_area_lights && !env.has_point_lights && !env.has_directional_lights);
}

/// The rare-event scenes of tests/rare_events_device.rs, from tools/scenes/make_rare_events.py.
const RARE_EVENTS: [&str; 2] = ["glass-cube-light", "glass-sphere-light"];

/// The committed scenes are exactly what the generators write (so they stay the source).
#[test]
fn generators_rewrite_the_committed_scenes_byte_for_byte() {
    rewrites("make_showcase.py", &SHOWCASE);
    rewrites("make_rare_events.py", &RARE_EVENTS);
}

fn rewrites(script: &str, scenes: &[&str]) {
    let dir = TempDir::new("generator");
    if !run_generator(script, &dir, &[]) {
        return;
    }
    for name in scenes {
        let generated = dir.path(name);
        let mut files: Vec<String> = std::fs::read_dir(&generated)
            .expect("generated folder")
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        files.sort();
        assert!(
            files.contains(&"scene.gltf".to_string()),
            "{name}: {files:?}"
        );
        for file in files {
            let committed = scene_path(name).join(&file);
            let want = std::fs::read(&committed)
                .unwrap_or_else(|e| panic!("{}: {e} (rerun the generator)", committed.display()));
            let got = std::fs::read(generated.join(&file)).unwrap();
            assert!(
                want == got,
                "{name}/{file} differs from the generator's output"
            );
        }
    }
}

/// tools/scenes/make_dense_spheres.py (the benchmark's large scene, not committed) keeps
/// cornell-spheres' room, camera and materials and puts every vertex of its two spheres on the
/// committed spheres (centre and radius from their meshes), facing outward, with 2 S (S/2 - 1)
/// triangles each.
#[test]
fn dense_spheres_generator_keeps_the_room_and_retessellates_the_spheres() {
    let dir = TempDir::new("dense-spheres");
    let segments = 48;
    if !run_generator("make_dense_spheres.py", &dir, &[&segments.to_string()]) {
        return;
    }
    let committed = load("cornell-spheres");
    let dense = Scene::load(&dir.path("cornell-spheres-dense/scene.gltf"), None).expect("loads");
    let walls = committed.triangles.len() - 2 * 2880;
    assert_eq!(
        dense.triangles.len(),
        walls + 2 * (segments * segments - 2 * segments)
    );
    assert_eq!(dense.materials.len(), committed.materials.len());
    assert_eq!(
        dense.camera.world_from_camera,
        committed.camera.world_from_camera
    );
    assert_eq!(
        (dense.bounds_min, dense.bounds_max),
        (committed.bounds_min, committed.bounds_max)
    );
    for material in ["mirror", "glass"] {
        let (lo, hi) = material_bounds(&committed, material);
        let centre = 0.5 * (lo + hi);
        let radius = committed
            .triangles
            .iter()
            .filter(|t| committed.materials[t.material as usize].name == material)
            .flat_map(|t| t.positions)
            .map(|p| p.distance(centre))
            .fold(0.0f32, f32::max);
        let off = dense
            .triangles
            .iter()
            .filter(|t| dense.materials[t.material as usize].name == material)
            .flat_map(|t| t.positions)
            .map(|p| (p.distance(centre) - radius).abs())
            .fold(0.0f32, f32::max);
        assert!(
            off <= 1e-5 * radius.max(1.0),
            "{material}: a vertex {off} off the sphere"
        );
        // Counter-clockwise seen from outside: glass tells entering from leaving by it.
        let inward = dense
            .triangles
            .iter()
            .filter(|t| dense.materials[t.material as usize].name == material)
            .filter(|t| {
                let [a, b, c] = t.positions;
                (b - a).cross(c - a).dot((a + b + c) / 3.0 - centre) <= 0.0
            })
            .count();
        assert_eq!(inward, 0, "{material}: triangles facing inward");
    }
}

/// Runs the generator `script` of tools/scenes with python3 into `dir` (then `args`) and asserts
/// it succeeded; false (the test skipped) where python3 cannot start, unless CI=true.
fn run_generator(script: &str, dir: &TempDir, args: &[&str]) -> bool {
    let script = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tools/scenes")
        .join(script);
    let run = match Command::new("python3")
        .arg(&script)
        .arg(dir.path(""))
        .args(args)
        .output()
    {
        Ok(run) => run,
        Err(e) if std::env::var("CI").is_ok_and(|v| v == "true") => {
            panic!("CI=true and python3 cannot run: {e}")
        }
        Err(e) => {
            eprintln!("skipping: python3 cannot run: {e}");
            return false;
        }
    };
    assert!(
        run.status.success(),
        "{}: {}",
        script.display(),
        String::from_utf8_lossy(&run.stderr)
    );
    true
}
