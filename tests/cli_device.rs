//! The `sppm` binary end to end, rendering: the files `render` writes, its profile trace, what
//! SIGTERM leaves, and an asset without camera or light.

mod common;

use common::cli::{scene_arg as scene, sppm, stderr};
use common::gltf::{GltfBuffer, Mesh};
use common::TempDir;

use std::process::Command;

#[test]
fn render_writes_exr_with_metadata_and_png_and_nothing_else() {
    if common::device().is_none() {
        return;
    }
    let dir = TempDir::new("render");
    let exr = dir.path("plane.exr");
    let png = dir.path("plane.png");
    let out = sppm(&[
        "render",
        &scene("plane-point"),
        "-o",
        exr.to_str().expect("utf-8"),
        "--png",
        png.to_str().expect("utf-8"),
        "--width",
        "40",
        "--height",
        "30",
        "--iterations",
        "3",
        "--photons",
        "10000",
        "--seed",
        "5",
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert_eq!(dir.entries(), ["plane.exr", "plane.png"]);
    let image = sppm::output::read_exr(&exr).expect("EXR reads");
    assert_eq!((image.width, image.height), (40, 30));
    assert_eq!(image.non_finite_count(), 0);
    let metadata = sppm::output::read_exr_metadata(&exr).expect("metadata");
    let get = |k: &str| {
        metadata
            .iter()
            .find(|(n, _)| n == k)
            .map(|(_, v)| v.clone())
    };
    assert_eq!(get("iterations").as_deref(), Some("3"));
    assert_eq!(get("photons").as_deref(), Some("30000"));
    assert_eq!(get("seed").as_deref(), Some("5"));
    assert!(get("device").is_some_and(|d| !d.is_empty()));
    let radius = sppm::output::read_exr_layer(&exr, "radius").expect("radius layer");
    assert!(
        radius.pixels.iter().all(|p| p[0] > 0.0),
        "every pixel of the plane has a radius"
    );
}

/// `render --profile`: a trace-event JSON that Perfetto and chrome://tracing read: complete
/// events with times, every iteration a GPU span that holds its passes, every GPU span inside
/// the host submission that ran it.
#[test]
fn profile_trace_parses_and_its_spans_nest() {
    if common::device().is_none() {
        return;
    }
    let dir = TempDir::new("profile");
    let exr = dir.path("c.exr");
    let trace = dir.path("trace.json");
    let iterations = 5u64;
    let out = sppm(&[
        "render",
        &scene("cornell"),
        "-o",
        exr.to_str().expect("utf-8"),
        "--profile",
        trace.to_str().expect("utf-8"),
        "--width",
        "16",
        "--height",
        "16",
        "--iterations",
        &iterations.to_string(),
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert_eq!(dir.entries(), ["c.exr", "trace.json"]);
    let json: serde_json::Value =
        serde_json::from_slice(&std::fs::read(&trace).expect("trace")).expect("trace is JSON");
    let events = json["traceEvents"].as_array().expect("traceEvents");
    // (name, tid, start, end, iteration) of the complete events.
    let spans: Vec<(String, u64, f64, f64, Option<u64>)> = events
        .iter()
        .filter(|e| e["ph"] == "X")
        .map(|e| {
            let (ts, dur) = (
                e["ts"].as_f64().expect("ts"),
                e["dur"].as_f64().expect("dur"),
            );
            assert!(ts >= 0.0 && dur >= 0.0, "{e}");
            let name = e["name"].as_str().expect("name").to_string();
            (
                name,
                e["tid"].as_u64().expect("tid"),
                ts,
                ts + dur,
                e["args"]["iteration"].as_u64(),
            )
        })
        .collect();
    let host: Vec<_> = spans.iter().filter(|s| s.1 == 1).collect();
    let gpu: Vec<_> = spans.iter().filter(|s| s.1 == 2).collect();
    assert!(
        host.iter().any(|s| s.0.starts_with("submit and wait")),
        "{host:?}"
    );
    assert!(host.iter().any(|s| s.0 == "resolve"), "{host:?}");
    // A little slack for the microsecond rounding of the JSON numbers.
    let inside = |inner: &(String, u64, f64, f64, Option<u64>),
                  outer: &(String, u64, f64, f64, Option<u64>)| {
        inner.2 >= outer.2 - 1.0 && inner.3 <= outer.3 + 1.0
    };
    for i in 0..iterations {
        let span = gpu
            .iter()
            .find(|s| s.0 == format!("iteration {i}"))
            .unwrap_or_else(|| panic!("no GPU span of iteration {i}"));
        let passes: Vec<_> = gpu
            .iter()
            .filter(|s| s.4 == Some(i) && !s.0.starts_with("iteration"))
            .collect();
        for pass in ["camera_pass", "photon_pass", "photon_gather"] {
            assert!(
                passes.iter().any(|s| s.0 == pass),
                "iteration {i} lacks {pass}"
            );
        }
        for p in &passes {
            assert!(inside(p, span), "{p:?} outside {span:?}");
        }
        assert!(
            host.iter()
                .any(|h| h.0.starts_with("submit and wait") && inside(span, h)),
            "{span:?} in no host submission"
        );
    }
}

/// Starts a 60 s render of cornell at 32x32 with an EXR and a PNG, lets it run for `after`,
/// sends SIGTERM `signals` times 50 ms apart, and returns its status, stderr and the folder.
fn render_then_sigterm(
    name: &str,
    after: std::time::Duration,
    signals: u32,
) -> (std::process::ExitStatus, String, TempDir) {
    let dir = TempDir::new(name);
    let exr = dir.path("c.exr");
    let png = dir.path("c.png");
    let child = Command::new(env!("CARGO_BIN_EXE_sppm"))
        .args([
            "render",
            &scene("cornell"),
            "-o",
            exr.to_str().expect("utf-8"),
            "--png",
            png.to_str().expect("utf-8"),
            "--width",
            "32",
            "--height",
            "32",
            "--time",
            "60",
        ])
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("sppm starts");
    std::thread::sleep(after);
    for _ in 0..signals {
        // SAFETY: kill(2) on the child's pid, which has not been waited for, so is not reused.
        assert_eq!(
            unsafe { libc::kill(child.id() as libc::pid_t, libc::SIGTERM) },
            0
        );
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    let start = std::time::Instant::now();
    let out = child.wait_with_output().expect("sppm ends");
    assert!(
        start.elapsed().as_secs_f64() < 30.0,
        "sppm took {:.1} s to stop after SIGTERM",
        start.elapsed().as_secs_f64()
    );
    (out.status, stderr(&out), dir)
}

/// SIGTERM ends a render with the image of the iterations done, status 143 (128 + 15).
#[test]
fn sigterm_writes_the_image_so_far_and_exits_143() {
    if common::device().is_none() {
        return;
    }
    let (status, err, dir) = render_then_sigterm("sigterm", std::time::Duration::from_secs(3), 1);
    assert_eq!(status.code(), Some(143), "{err}");
    assert!(err.contains("stopped by SIGTERM"), "{err}");
    assert_eq!(dir.entries(), ["c.exr", "c.png"]);
    let image = sppm::output::read_exr(&dir.path("c.exr")).expect("EXR reads");
    assert_eq!(image.non_finite_count(), 0);
    let metadata = sppm::output::read_exr_metadata(&dir.path("c.exr")).expect("metadata");
    let iterations: u32 = metadata
        .iter()
        .find(|(n, _)| n == "iterations")
        .map(|(_, v)| v.parse().expect("a count"))
        .expect("iterations");
    assert!(iterations >= 1, "{iterations} iterations");
    assert!(image.mean_all() > 0.0, "a lit image");
}

/// A second SIGTERM exits at once, with status 143, and leaves no half-written output: the
/// EXR is either absent or whole.
#[test]
fn a_second_sigterm_exits_at_once_leaving_files_whole() {
    if common::device().is_none() {
        return;
    }
    let (status, err, dir) =
        render_then_sigterm("sigterm-twice", std::time::Duration::from_secs(3), 2);
    assert_eq!(status.code(), Some(143), "{err}");
    let exr = dir.path("c.exr");
    if exr.exists() {
        sppm::output::read_exr(&exr).expect("an EXR that exists is whole");
    }
}

/// A pyramid with no camera and no light (the shape of many downloaded assets): refused with the
/// way out, then rendered from the automatic camera under `--environment 1`.
#[test]
fn an_asset_without_camera_or_light_renders_under_an_environment() {
    if common::device().is_none() {
        return;
    }
    let positions: [[f32; 3]; 5] = [
        [-1., 0., -1.],
        [1., 0., -1.],
        [1., 0., 1.],
        [-1., 0., 1.],
        [0., 1.5, 0.],
    ];
    let indices: [u32; 18] = [0, 2, 1, 0, 3, 2, 0, 1, 4, 1, 2, 4, 2, 3, 4, 3, 0, 4];
    let mut buffer = GltfBuffer::default();
    let pyramid = buffer.primitive(&Mesh::new(positions.to_vec(), indices.to_vec(), 0));
    let gltf = buffer.with_members(serde_json::json!({
        "asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}],
        "nodes": [{"mesh": 0}],
        "meshes": [{"primitives": [pyramid]}],
        "materials": [{"pbrMetallicRoughness": {"baseColorFactor": [0.5, 0.5, 0.5, 1.0],
                                                "metallicFactor": 0.0, "roughnessFactor": 1.0}}],
    }));
    let dir = TempDir::new("asset");
    let scene = dir.path("pyramid.gltf");
    std::fs::write(&scene, serde_json::to_vec(&gltf).unwrap()).unwrap();
    let (scene, exr) = (scene.display().to_string(), dir.path("out.exr"));
    let exr_arg = exr.display().to_string();
    let args = [
        "render",
        &scene,
        "-o",
        &exr_arg,
        "--width",
        "48",
        "--height",
        "48",
        "--iterations",
        "8",
    ];
    let refused = sppm(&args);
    assert!(!refused.status.success());
    assert!(
        stderr(&refused).contains("--environment 1"),
        "{}",
        stderr(&refused)
    );
    let out = sppm(&[&args[..], &["--environment", "1"]].concat());
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(
        stderr(&out).contains("has no camera; the automatic camera"),
        "{}",
        stderr(&out)
    );
    let image = sppm::output::read_exr(&exr).expect("EXR");
    assert_eq!(image.non_finite_count(), 0);
    // The sky (radiance 1) fills the corners. The pyramid is convex and sees the sky alone, so
    // its diffuse faces of albedo 0.5 reflect radiance 0.5 (a furnace).
    let corner = image.get(0, 0)[1];
    assert!((corner - 1.0).abs() < 1e-4, "sky pixel {corner}");
    let block: Vec<f32> = (20..28)
        .flat_map(|y| (20..28).map(move |x| (x, y)))
        .map(|(x, y)| image.get(x, y)[1])
        .collect();
    let mean = block.iter().sum::<f32>() / block.len() as f32;
    assert!(
        (mean - 0.5).abs() < 0.05,
        "pyramid mean {mean}, expected 0.5"
    );
}
