//! The three modes (DESIGN.md §2) without a device: the update math of PM, the feature switches
//! of `all`, the errors for too many hit points, what `sppm info` prints of each mode's plan and
//! the options a mode would ignore. Renders of the modes: modes_device.rs.

mod common;

use std::process::Output;

use common::cli::{scene_arg, sppm, stderr};

use sppm::interface::*;
use sppm::render::plan::{feature_spec_ids, spec_constant_names};
use sppm::render::update_math::{update, PixelState};
use sppm::render::{memory_plan, Mode, RenderPlan, RenderSettings};

/// The image size of the plans here, as of the renders of modes_device.rs.
const SIZE: u32 = 32;

#[test]
fn pm_update_leaves_the_radius_unchanged_and_sums_the_flux() {
    // alpha = 1 (what --mode pm uses): R'^2 = R^2 (C + M) / (C + M) = R^2 for every pass, so
    // tau is the plain sum of Phi and L = tau / (N_e pi R^2) the mean of fixed-radius passes.
    let mut state = PixelState {
        count: 0,
        radius_sq: 0.0123,
        tau: [0.0; 3],
    };
    let mut flux_sum = [0.0f32; 3];
    for pass in 1..=1000u32 {
        let m = (pass * 7919) % 13 + 1; // found photons vary from pass to pass
        let phi = [0.01 * m as f32, 0.02, 0.5 / m as f32];
        state = update(state, 1.0, m, phi);
        for c in 0..3 {
            flux_sum[c] += phi[c];
        }
        assert_eq!(state.radius_sq, 0.0123, "pass {pass} changed R^2");
    }
    assert_eq!(
        state.tau, flux_sum,
        "tau is not the plain sum of the passes' flux"
    );
    let shrinking = update(state, 2.0 / 3.0, 10, [1.0; 3]);
    assert!(
        shrinking.radius_sq < state.radius_sq,
        "alpha < 1 must shrink R"
    );
}

#[test]
fn all_features_turns_on_every_has_switch_of_interface_glsl_and_nothing_else() {
    let names = spec_constant_names();
    for (name, id) in [
        ("SPEC_HAS_SPECULAR", SPEC_HAS_SPECULAR),
        ("SPEC_ERROR_ESTIMATE", SPEC_ERROR_ESTIMATE),
        ("SPEC_FIXED_HIT_POINTS", SPEC_FIXED_HIT_POINTS),
    ] {
        assert!(
            names.contains(&(name, id)),
            "{name} = {id} not read from interface.glsl: {names:?}"
        );
    }
    let switches = feature_spec_ids();
    assert!(switches.contains(&SPEC_HAS_POINT_LIGHTS) && !switches.contains(&SPEC_KERNEL));
    let scene = common::load("cornell"); // diffuse, area lights only
    let settings = common::settings(SIZE, SIZE, 1000);
    let specialized = RenderPlan::new(&scene, &settings).specialization();
    let all = RenderPlan::new(
        &scene,
        &RenderSettings {
            all_features: true,
            ..settings
        },
    )
    .specialization();
    let mut forced = Vec::new();
    for ((id, value), (same_id, was)) in all.iter().zip(&specialized) {
        assert_eq!(id, same_id);
        if switches.contains(id) {
            assert_eq!(*value, 1, "feature switch {id} left at {value}");
            if *was == 0 {
                forced.push(*id);
            }
        } else {
            assert_eq!(value, was, "{id} is no feature switch but changed");
        }
    }
    // Cornell has diffuse walls without NORMAL or normal maps, no glass, and one area light,
    // seen through a pinhole: everything else is left out of its specialized variant.
    let mut expected = vec![
        SPEC_HAS_SPECULAR,
        SPEC_HAS_POINT_LIGHTS,
        SPEC_HAS_SPOT_LIGHTS,
        SPEC_HAS_DIRECTIONAL_LIGHTS,
        SPEC_HAS_LENS,
        SPEC_HAS_GLOSSY,
        SPEC_HAS_TEXTURES,
        SPEC_HAS_SHADING_NORMALS,
        SPEC_HAS_ALPHA,
        SPEC_HAS_VERTEX_COLORS,
        SPEC_HAS_NORMAL_MAPS,
        SPEC_HAS_VOLUME,
    ];
    expected.sort();
    forced.sort();
    assert_eq!(
        forced, expected,
        "switches cornell's specialized variant leaves off"
    );
}

#[test]
fn hit_points_per_pixel_out_of_range_or_too_many_are_rejected() {
    let scene = common::load("cornell");
    for k in [0, 65] {
        let settings = RenderSettings {
            mode: Mode::Ppm,
            hit_points_per_pixel: k,
            ..common::settings(SIZE, SIZE, 1000)
        };
        let err = memory_plan(&scene, &settings)
            .expect_err("K out of range")
            .to_string();
        assert!(err.contains("--hit-points-per-pixel"), "{err}");
    }
    // 16384^2 pixels x 64 hit points overflow the 32-bit grid indices.
    let settings = RenderSettings {
        mode: Mode::Ppm,
        hit_points_per_pixel: 64,
        ..common::settings(16384, 16384, 1000)
    };
    let err = memory_plan(&scene, &settings)
        .expect_err("too many")
        .to_string();
    assert!(
        err.contains("hit points") && err.contains("32-bit"),
        "{err}"
    );
    // SPPM ignores K: one hit point per pixel.
    let sppm = RenderSettings {
        hit_points_per_pixel: 0,
        ..common::settings(SIZE, SIZE, 1000)
    };
    assert!(memory_plan(&scene, &sppm).is_ok());
}

/// `sppm info scenes/cornell ARGS`.
fn sppm_info(args: &[&str]) -> Output {
    sppm(&[&["info", &scene_arg("cornell")][..], args].concat())
}

fn info(args: &[&str]) -> String {
    let out = sppm_info(args);
    assert!(out.status.success(), "{}", stderr(&out));
    String::from_utf8_lossy(&out.stdout).into_owned()
}

fn assert_lines(text: &str, expected: &[&str], absent: &[&str]) {
    for line in expected {
        assert!(text.contains(line), "`sppm info` lacks {line:?}:\n{text}");
    }
    for line in absent {
        assert!(!text.contains(line), "`sppm info` has {line:?}:\n{text}");
    }
}

#[test]
fn info_prints_features_variants_passes_and_buffers_of_each_mode() {
    let size = ["--width", "32", "--height", "32", "--photons", "1000"];
    let sppm = info(&size);
    let spec = |name: &str, id: u32, value: u32| format!("{name} ({id}) = {value}");
    let sppm_spec = [
        spec("SPEC_HAS_SPECULAR", SPEC_HAS_SPECULAR, 0),
        spec("SPEC_HAS_AREA_LIGHTS", SPEC_HAS_AREA_LIGHTS, 1),
        spec("SPEC_HAS_POINT_LIGHTS", SPEC_HAS_POINT_LIGHTS, 0),
        spec("SPEC_ERROR_ESTIMATE", SPEC_ERROR_ESTIMATE, 0),
        spec("SPEC_FIXED_HIT_POINTS", SPEC_FIXED_HIT_POINTS, 0),
    ];
    assert_lines(
        &sppm,
        &sppm_spec.iter().map(String::as_str).collect::<Vec<_>>(),
        &[],
    );
    assert_lines(
        &sppm,
        &[
            "material kinds in use: lambert",
            "light kinds: area (emissive triangles) x2",
            "camera effects: none",
            "mode: sppm",
            "camera_pass: every iteration",
            "hit points: 1024 (1 per pixel)",
            // 1024 hit points x 96 bytes; room for 4 photons of 36 bytes per photon path and 2
            // grid entries of 16 bytes (position, photon and level) per photon before anything
            // is measured; error statistics not allocated (16 bytes: a binding must point at
            // some buffer).
            "visible points: 98304 bytes",
            "photons: 192000 bytes",
            "photon grid entries: 384000 bytes",
            "error statistics: 16 bytes",
        ],
        &["direct_pass"],
    );
    let ppm = info(
        &[
            &size[..],
            &["--mode", "ppm", "--hit-points-per-pixel", "4", "--error"],
        ]
        .concat(),
    );
    assert_lines(
        &ppm,
        &[
            "mode: ppm (progressive photon mapping, 4 fixed hit points per pixel)",
            &spec("SPEC_FIXED_HIT_POINTS", SPEC_FIXED_HIT_POINTS, 1),
            &spec("SPEC_ERROR_ESTIMATE", SPEC_ERROR_ESTIMATE, 1),
            "camera_pass: once",
            "direct_pass: every iteration",
            "hit points: 4096 (4 per pixel)",
            "visible points: 393216 bytes",
            "pixel statistics: 131072 bytes",
            // The photon buffers follow the photons, not the hit points.
            "photon grid entries: 384000 bytes",
            "error statistics: 196608 bytes",
            // Per pixel, whatever the mode.
            "resolved image: 16384 bytes",
        ],
        &[],
    );
    let pm = info(&[&size[..], &["--mode", "pm"]].concat());
    assert_lines(
        &pm,
        &["mode: pm", "alpha = 1", "hit points: 1024 (1 per pixel)"],
        &["direct_pass"],
    );
}

#[test]
fn options_a_mode_would_ignore_are_refused() {
    for (args, message) in [
        (
            &["--mode", "pm", "--alpha", "0.5"][..],
            "--alpha 0.5 contradicts --mode pm",
        ),
        (
            &["--hit-points-per-pixel", "2"][..],
            "--hit-points-per-pixel applies to --mode ppm (or auto) only",
        ),
    ] {
        let out = sppm_info(args);
        let stderr = stderr(&out);
        assert!(
            !out.status.success() && stderr.contains(message),
            "{args:?}: {stderr}"
        );
    }
}
