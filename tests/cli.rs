//! The `sppm` binary end to end, what a user sees for good and bad input, without a device:
//! `compare`, `info`, and the inputs refused before any work. Renders: cli_device.rs.

mod common;

use common::cli::{scene_arg as scene, sppm, stderr};
use common::TempDir;

/// `sppm compare` prints the metrics and where the error is, and writes the error picture.
#[test]
fn compare_prints_the_error_concentration_and_writes_the_error_image() {
    use sppm::output::{read_exr, write_exr, Image};
    let dir = TempDir::new("cli-compare");
    let reference = Image::from_pixels(10, 10, vec![[1.0; 3]; 100]).unwrap();
    let mut image = reference.clone();
    image.set(3, 7, [3.0; 3]);
    let (image_path, reference_path) = (dir.path("image.exr"), dir.path("reference.exr"));
    write_exr(&image_path, &image, &[], &[]).unwrap();
    write_exr(&reference_path, &reference, &[], &[]).unwrap();
    let errors_path = dir.path("errors.exr");
    let out = sppm(&[
        "compare",
        &image_path.display().to_string(),
        &reference_path.display().to_string(),
        "--error-image",
        &errors_path.display().to_string(),
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.contains("relative rmse 0.200000"), "{stdout}");
    assert!(
        stdout.contains("squared error in the worst 1% of pixels 1.000, in the worst 10% 1.000"),
        "{stdout}"
    );
    let errors = read_exr(&errors_path).unwrap();
    assert_eq!(errors.get(3, 7), [12.0; 3]);
    assert_eq!(errors.get(0, 0), [0.0; 3]);
}

#[test]
fn info_describes_the_scene_and_plan_without_a_device() {
    let out = sppm(&["info", &scene("cornell-spheres")]);
    assert!(out.status.success(), "{}", stderr(&out));
    let text = String::from_utf8_lossy(&out.stdout);
    for expected in [
        "triangles: 5772",
        "specular (mirror/glass) code: compiled in",
        "point-light sampling: left out",
        "spot-light sampling: left out",
        "directional-light sampling: left out",
        "environment (escaped rays, sampling, photons): left out",
        "image: 256x256",
        "device memory:",
    ] {
        assert!(
            text.contains(expected),
            "`sppm info` lacks {expected:?}:\n{text}"
        );
    }
    let diffuse = String::from_utf8_lossy(&sppm(&["info", &scene("cornell")]).stdout).into_owned();
    for expected in [
        "specular (mirror/glass) code: left out",
        "glossy (glTF BRDF, rough glass) code: left out",
        "texture sampling: left out",
    ] {
        assert!(
            diffuse.contains(expected),
            "{expected:?} missing:\n{diffuse}"
        );
    }
}

/// `--mode auto` picks PPM's fixed hit points where nothing needs new camera paths every
/// iteration (cornell, diffuse only), SPPM where something does (cornell-spheres' glass, the
/// depth-of-field lens, the motion blur, the glossy sphere of textured-environment), and the
/// plan says why.
#[test]
fn auto_mode_picks_fixed_hit_points_only_without_distribution_effects() {
    let info = |name: &str| {
        let out = sppm(&["info", &scene(name), "--mode", "auto"]);
        assert!(out.status.success(), "{name}: {}", stderr(&out));
        String::from_utf8_lossy(&out.stdout).into_owned()
    };
    let cornell = info("cornell");
    for expected in [
        "mode: ppm (progressive photon mapping, 4 fixed hit points per pixel)",
        "distribution effects: none: fixed hit points suffice",
        "camera_pass: once (first iteration)",
        "photon_gather: every iteration",
    ] {
        assert!(
            cornell.contains(expected),
            "{expected:?} missing:\n{cornell}"
        );
    }
    for (name, effect) in [
        ("cornell-spheres", "glass (Fresnel choice per crossing)"),
        ("depth-of-field", "thin lens"),
        ("motion-blur", "motion blur"),
        ("textured-environment", "glossy surfaces"),
    ] {
        let text = info(name);
        assert!(text.contains("mode: sppm"), "{name}:\n{text}");
        assert!(
            text.contains(&format!("distribution effects: {effect}")),
            "{name}: {effect:?} missing:\n{text}"
        );
    }
    // The default stays sppm, and says what auto would do.
    let default = String::from_utf8_lossy(&sppm(&["info", &scene("cornell")]).stdout).into_owned();
    assert!(default.contains("mode: sppm"), "{default}");
    assert!(default.contains("`--mode auto` picks ppm"), "{default}");
}

#[test]
fn a_missing_scene_fails_naming_the_file_and_writes_nothing() {
    let dir = TempDir::new("missing");
    let output = dir.path("out.exr");
    let out = sppm(&[
        "render",
        "no/such/scene.gltf",
        "-o",
        output.to_str().expect("utf-8"),
    ]);
    assert!(!out.status.success());
    assert!(
        stderr(&out).contains("no/such/scene.gltf"),
        "{}",
        stderr(&out)
    );
    assert!(dir.entries().is_empty(), "left behind: {:?}", dir.entries());
}

#[test]
fn bad_settings_are_refused_before_any_work() {
    let dir = TempDir::new("settings");
    let output = dir.path("out.exr");
    let out = sppm(&[
        "render",
        &scene("cornell"),
        "-o",
        output.to_str().expect("utf-8"),
        "--alpha",
        "0",
    ]);
    assert!(!out.status.success());
    assert!(
        stderr(&out).contains("--alpha 0 must be in (0, 1]"),
        "{}",
        stderr(&out)
    );
    assert!(dir.entries().is_empty());
    for (flag, value, message) in [
        (
            "--checkpoint-every",
            "0",
            "--checkpoint-every 0 must be a positive number of seconds",
        ),
        (
            "--stage-iterations-over",
            "-1",
            "--stage-iterations-over -1 must be a number of seconds, 0 or more",
        ),
        (
            "--stage-iterations-over",
            "inf",
            "--stage-iterations-over inf must be a number of seconds, 0 or more",
        ),
    ] {
        let setting = format!("{flag}={value}");
        let out = sppm(&[
            "render",
            &scene("cornell"),
            "-o",
            output.to_str().expect("utf-8"),
            &setting,
        ]);
        assert!(!out.status.success(), "{setting} was taken");
        assert!(stderr(&out).contains(message), "{}", stderr(&out));
        assert!(dir.entries().is_empty());
    }
}
