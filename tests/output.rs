//! Output module: EXR/PNG writing and reading, the bundled references, metrics. No device needed.

mod common;

use std::fs;
use std::path::{Path, PathBuf};

use common::TempDir;

use sppm::output::{
    box_downsample, compare, downsample_to, encode_srgb8, pixel_squared_errors, read_exr,
    read_exr_layer, read_exr_metadata, read_reference, worst_pixels_error_share, write_exr,
    write_png, Image, OutputError, REL_MSE_EPSILON,
};

fn scenes_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes")
}

/// Values that exercise every bit pattern class a render produces: zero, tiny, large, fractional.
fn test_image(width: u32, height: u32, seed: f32) -> Image {
    let mut image = Image::new(width, height);
    for y in 0..height {
        for x in 0..width {
            let t = (x * 7 + y * 13) as f32 + seed;
            image.set(
                x,
                y,
                [t * 0.1, (t * 0.37).sin().abs() * 1e-6, 1e4 / (1.0 + t)],
            );
        }
    }
    image.set(0, 0, [0.0, f32::MIN_POSITIVE, 65504.5]);
    image
}

fn read_json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&fs::read_to_string(path).unwrap()).unwrap()
}

fn assert_rel(actual: f64, expected: f64, tolerance: f64, what: &str) {
    let rel = ((actual - expected) / expected).abs();
    assert!(
        rel <= tolerance,
        "{what}: {actual} vs {expected} (relative {rel:e} > {tolerance:e})"
    );
}

fn rms(image: &Image) -> f64 {
    let sum: f64 = image
        .pixels
        .iter()
        .flatten()
        .map(|&v| f64::from(v).powi(2))
        .sum();
    (sum / (image.pixels.len() * 3) as f64).sqrt()
}

// ---------------------------------------------------------------------------------------------
// EXR writing and reading

#[test]
fn exr_round_trip_is_bit_identical_with_layers_and_metadata() {
    let dir = TempDir::new("round-trip");
    let path = dir.path("render.exr");
    let image = test_image(37, 21, 0.0);
    let error_bound = test_image(37, 21, 5.5);
    let radius = test_image(37, 21, 11.0);
    let metadata = vec![
        ("scene", "scenes/cornell/scene.gltf".to_string()),
        ("iterations", "128".to_string()),
        ("photons", "12800000".to_string()),
        ("seed", "7".to_string()),
        (
            "device",
            "llvmpipe (LLVM 19.1.1, 256 bits) — lavapipe".to_string(),
        ),
        ("time_s", "12.5".to_string()),
        // Past the 31-byte short-name limit (sets the long-names flag) and a long value.
        (
            "convergence_report_path_for_this_render",
            "out/".repeat(300),
        ),
    ];
    write_exr(
        &path,
        &image,
        &[("error_bound", &error_bound), ("radius", &radius)],
        &metadata,
    )
    .unwrap();

    let back = read_exr(&path).unwrap();
    assert_eq!((back.width, back.height), (37, 21));
    let bits =
        |im: &Image| -> Vec<[u32; 3]> { im.pixels.iter().map(|p| p.map(f32::to_bits)).collect() };
    assert_eq!(bits(&back), bits(&image));
    assert_eq!(
        bits(&read_exr_layer(&path, "error_bound").unwrap()),
        bits(&error_bound)
    );
    assert_eq!(
        bits(&read_exr_layer(&path, "radius").unwrap()),
        bits(&radius)
    );

    let read_metadata = read_exr_metadata(&path).unwrap();
    let mut expected: Vec<(String, String)> = metadata
        .iter()
        .map(|(k, v)| (k.to_string(), v.clone()))
        .collect();
    expected.sort();
    assert_eq!(read_metadata, expected);

    assert_eq!(
        dir.entries(),
        vec!["render.exr"],
        "temporary file left behind"
    );
}

#[test]
fn exr_overwrites_an_existing_file() {
    let dir = TempDir::new("overwrite");
    let path = dir.path("out.exr");
    write_exr(&path, &test_image(4, 3, 0.0), &[], &[]).unwrap();
    let second = test_image(5, 2, 1.0);
    write_exr(&path, &second, &[], &[("run", "2".to_string())]).unwrap();
    assert_eq!(read_exr(&path).unwrap(), second);
    assert_eq!(
        read_exr_metadata(&path).unwrap(),
        vec![("run".to_string(), "2".to_string())]
    );
    assert_eq!(dir.entries(), vec!["out.exr"]);
}

#[test]
fn exr_write_into_missing_directory_fails_naming_the_path() {
    let dir = TempDir::new("missing-dir");
    let path = dir.path("no-such-dir").join("x.exr");
    let error = write_exr(&path, &test_image(2, 2, 0.0), &[], &[]).unwrap_err();
    let message = error.to_string();
    assert!(matches!(error, OutputError::Io { .. }), "{error:?}");
    assert!(message.starts_with("writing EXR "), "{message}");
    assert!(message.contains(&path.display().to_string()), "{message}");
    assert!(dir.entries().is_empty(), "left behind: {:?}", dir.entries());
}

#[test]
fn exr_refuses_non_finite_pixels() {
    let dir = TempDir::new("nan");
    let path = dir.path("nan.exr");

    let mut image = test_image(6, 4, 0.0);
    image.set(2, 1, [0.0, f32::NAN, 0.0]);
    image.set(5, 3, [f32::INFINITY, 0.0, 0.0]);
    let message = write_exr(&path, &image, &[], &[]).unwrap_err().to_string();
    assert!(
        message.starts_with(&format!("writing EXR {}", path.display())),
        "{message}"
    );
    assert!(
        message.contains("refusing to write 2 non-finite pixels"),
        "{message}"
    );
    assert!(message.contains("(2, 1)"), "{message}");

    // In an extra layer too.
    let mut bound = test_image(6, 4, 1.0);
    bound.set(0, 0, [f32::NEG_INFINITY; 3]);
    let message = write_exr(
        &path,
        &test_image(6, 4, 0.0),
        &[("error_bound", &bound)],
        &[],
    )
    .unwrap_err()
    .to_string();
    assert!(
        message.contains("refusing to write 1 non-finite pixels"),
        "{message}"
    );
    assert!(message.contains("error_bound"), "{message}");

    assert!(dir.entries().is_empty(), "left behind: {:?}", dir.entries());
}

#[test]
fn exr_refuses_bad_layers_and_metadata_names() {
    let dir = TempDir::new("bad-names");
    let path = dir.path("bad.exr");
    let image = test_image(4, 4, 0.0);
    let small = test_image(2, 2, 0.0);
    type Layers<'a> = Vec<(&'a str, &'a Image)>;
    type Metadata<'a> = Vec<(&'a str, String)>;
    let cases: Vec<(Layers, Metadata, &str)> = vec![
        (
            vec![("radius", &small)],
            vec![],
            "is 2x2 but the image is 4x4",
        ),
        (
            vec![("radius", &image), ("radius", &image)],
            vec![],
            "given twice",
        ),
        (vec![("a.b", &image)], vec![], "without '.'"),
        (vec![("", &image)], vec![], "layer name"),
        (
            vec![],
            vec![("comments", "x".to_string())],
            "standard EXR attribute",
        ),
        (
            vec![],
            vec![("seed", "1".to_string()), ("seed", "2".to_string())],
            "given twice",
        ),
        (vec![], vec![("", "1".to_string())], "metadata name"),
    ];
    for (layers, metadata, expected) in cases {
        let message = write_exr(&path, &image, &layers, &metadata)
            .unwrap_err()
            .to_string();
        assert!(
            message.contains(expected),
            "{message} should contain {expected}"
        );
    }
    let empty = Image::new(0, 3);
    assert!(write_exr(&path, &empty, &[], &[])
        .unwrap_err()
        .to_string()
        .contains("empty"));
    let wrong_len = Image {
        width: 3,
        height: 3,
        pixels: vec![[0.0; 3]; 8],
    };
    assert!(write_exr(&path, &wrong_len, &[], &[])
        .unwrap_err()
        .to_string()
        .contains("needs 9 pixels"));
    assert!(dir.entries().is_empty(), "left behind: {:?}", dir.entries());
}

#[test]
fn exr_reads_half_float_files_and_names_missing_channels() {
    use exr::prelude::{
        AnyChannel, AnyChannels, Encoding, FlatSamples, Layer, LayerAttributes, WritableImage,
    };
    let dir = TempDir::new("half");
    let half = |values: &[f32]| {
        FlatSamples::F16(
            values
                .iter()
                .map(|&v| exr::prelude::f16::from_f32(v))
                .collect(),
        )
    };
    let write = |path: &Path, names: [&str; 3]| {
        let channels = AnyChannels::sort(
            [
                AnyChannel::new(names[0], half(&[1.0, 2.0, 0.5, 0.25])),
                AnyChannel::new(names[1], half(&[0.0, -1.0, 3.0, 4.0])),
                AnyChannel::new(names[2], half(&[0.125, 8.0, 16.0, 1024.0])),
            ]
            .into_iter()
            .collect(),
        );
        let layer = Layer::new(
            (2, 2),
            LayerAttributes::default(),
            Encoding::UNCOMPRESSED,
            channels,
        );
        exr::prelude::Image::from_layer(layer)
            .write()
            .to_file(path)
            .unwrap();
    };

    let rgb = dir.path("half.exr");
    write(&rgb, ["R", "G", "B"]);
    let image = read_exr(&rgb).unwrap();
    assert_eq!((image.width, image.height), (2, 2));
    assert_eq!(image.get(0, 0), [1.0, 0.0, 0.125]);
    assert_eq!(image.get(1, 0), [2.0, -1.0, 8.0]);
    assert_eq!(image.get(0, 1), [0.5, 3.0, 16.0]);
    assert_eq!(image.get(1, 1), [0.25, 4.0, 1024.0]);

    let xyz = dir.path("xyz.exr");
    write(&xyz, ["X", "Y", "Z"]);
    let message = read_exr(&xyz).unwrap_err().to_string();
    assert!(
        message.starts_with(&format!("reading EXR {}", xyz.display())),
        "{message}"
    );
    assert!(
        message.contains("no channel R") && message.contains("X, Y, Z"),
        "{message}"
    );

    let missing = dir.path("missing.exr");
    let message = read_exr(&missing).unwrap_err().to_string();
    assert!(
        message.starts_with(&format!("reading EXR {}", missing.display())),
        "{message}"
    );
    let message = read_exr_metadata(&missing).unwrap_err().to_string();
    assert!(
        message.starts_with(&format!("reading EXR metadata {}", missing.display())),
        "{message}"
    );
}

// ---------------------------------------------------------------------------------------------
// The bundled references

/// The mean a scene's meta.json states for reference.exr. cornell and cornell-spheres ship the
/// path + particle tracer combination (`hybrid`), whose mean differs from the path tracer's
/// top-level `mean` by ~2e-4 relative; the others ship the path-traced image itself.
fn stated_reference_mean(meta: &serde_json::Value) -> f64 {
    meta.get("hybrid")
        .map_or(&meta["mean"], |hybrid| &hybrid["mean"])
        .as_f64()
        .unwrap()
}

/// RMS over pixels and channels of stderr.exr as meta.json states it.
fn stated_stderr_rms(meta: &serde_json::Value) -> f64 {
    meta.get("hybrid")
        .map_or(&meta["stderr_passes_rms"], |hybrid| &hybrid["stderr_rms"])
        .as_f64()
        .unwrap()
}

#[test]
fn bundled_references_match_their_meta_json() {
    for scene in ["cornell", "cornell-spheres", "furnace", "plane-point"] {
        let dir = scenes_dir().join(scene);
        let meta = read_json(&dir.join("meta.json"));
        let size = (
            meta["width"].as_u64().unwrap() as u32,
            meta["height"].as_u64().unwrap() as u32,
        );

        let reference = read_exr(&dir.join("reference.exr")).unwrap();
        assert_eq!((reference.width, reference.height), size, "{scene}");
        assert_eq!(reference.non_finite_count(), 0, "{scene}");
        assert_rel(
            reference.mean_all(),
            stated_reference_mean(&meta),
            1e-4,
            scene,
        );

        let stderr = read_exr(&dir.join("stderr.exr")).unwrap();
        assert_eq!((stderr.width, stderr.height), size, "{scene} stderr");
        assert_eq!(stderr.non_finite_count(), 0, "{scene} stderr");
        assert!(
            stderr.pixels.iter().flatten().all(|&v| v >= 0.0),
            "{scene} stderr"
        );
        assert_rel(
            rms(&stderr),
            stated_stderr_rms(&meta),
            1e-4,
            &format!("{scene} stderr rms"),
        );
    }
}

#[test]
fn cornell_reference_size_and_mean() {
    let reference = read_exr(&scenes_dir().join("cornell/reference.exr")).unwrap();
    assert_eq!((reference.width, reference.height), (256, 256));
    assert_eq!(reference.non_finite_count(), 0);
    // meta.json hybrid.mean (reference.exr is the hybrid; the path tracer alone: 0.1198845).
    assert_rel(
        reference.mean_all(),
        0.119_857_072_850_557_92,
        1e-4,
        "cornell mean",
    );
    // The light's radiance (17, 12, 4) is seen directly.
    let max = reference.pixels.iter().map(|p| p[0]).fold(0.0f32, f32::max);
    assert!((16.0..=17.5).contains(&max), "brightest red {max}");
}

#[test]
fn plane_point_analytic_image_and_mitsuba_agree_as_stated() {
    let dir = scenes_dir().join("plane-point");
    let check = read_json(&dir.join("analytic_check.json"));
    let analytic = read_exr(&dir.join("analytic.exr")).unwrap();
    let reference = read_exr(&dir.join("reference.exr")).unwrap();
    assert_eq!((analytic.width, analytic.height), (320, 240));
    assert_eq!(analytic.non_finite_count(), 0);
    assert_rel(
        analytic.mean_all(),
        check["analytic_mean"].as_f64().unwrap(),
        1e-4,
        "analytic mean",
    );
    assert_rel(analytic.mean_all(), 0.7551953, 1e-4, "analytic mean");

    // Row 0 is the top: the brightest analytic pixel sits at the stated (row, col).
    let (mut best, mut best_xy) = (f32::MIN, (0, 0));
    for y in 0..analytic.height {
        for x in 0..analytic.width {
            if analytic.get(x, y)[1] > best {
                (best, best_xy) = (analytic.get(x, y)[1], (x, y));
            }
        }
    }
    let row_col = &check["argmax_analytic_rowcol"];
    assert_eq!(
        best_xy,
        (
            row_col[1].as_u64().unwrap() as u32,
            row_col[0].as_u64().unwrap() as u32
        )
    );

    let stated = &check["mitsuba_vs_analytic"];
    let metrics = compare(&reference, &analytic).unwrap();
    assert!(
        (metrics.rel_rmse - 6.3e-5).abs() <= 1e-5,
        "rel_rmse {}",
        metrics.rel_rmse
    );
    assert_rel(
        metrics.rel_rmse,
        stated["rel_rmse"].as_f64().unwrap(),
        1e-3,
        "rel_rmse",
    );
    assert_rel(metrics.rmse, stated["rmse"].as_f64().unwrap(), 1e-3, "rmse");
    assert_rel(
        metrics.max_abs_error,
        stated["max_err"].as_f64().unwrap(),
        1e-3,
        "max_err",
    );
    assert_rel(
        metrics.mean_image,
        stated["mean_a"].as_f64().unwrap(),
        1e-6,
        "mean_a",
    );
    assert_rel(
        metrics.mean_reference,
        stated["mean_b"].as_f64().unwrap(),
        1e-6,
        "mean_b",
    );
}

#[test]
fn read_reference_downsamples_to_the_render_size() {
    let path = scenes_dir().join("cornell/reference.exr");
    let full = read_exr(&path).unwrap();
    let quarter = read_reference(&path, 64, 64).unwrap();
    assert_eq!((quarter.width, quarter.height), (64, 64));
    assert_eq!(quarter, box_downsample(&full, 4).unwrap());
    // Box filtering keeps the mean (up to f32 rounding of each block).
    assert_rel(
        quarter.mean_all(),
        full.mean_all(),
        1e-6,
        "mean after downsampling",
    );
    assert_eq!(read_reference(&path, 256, 256).unwrap(), full);

    let message = read_reference(&path, 100, 100).unwrap_err().to_string();
    assert!(
        message.starts_with(&format!("reading reference {}", path.display())),
        "{message}"
    );
    assert!(message.contains("integer multiple"), "{message}");
}

// ---------------------------------------------------------------------------------------------
// Metrics

#[test]
fn image_helpers() {
    let mut image = Image::new(3, 2);
    assert_eq!(image.pixels.len(), 6);
    image.set(2, 1, [3.0, 6.0, 9.0]);
    assert_eq!(image.get(2, 1), [3.0, 6.0, 9.0]);
    assert_eq!(
        image.pixels[5],
        [3.0, 6.0, 9.0],
        "row-major, (x, y) at y * width + x"
    );
    assert_eq!(image.mean(), [0.5, 1.0, 1.5]);
    assert_eq!(image.mean_all(), 1.0);
    assert_eq!(image.non_finite_count(), 0);
    image.set(0, 1, [f32::NAN, f32::INFINITY, 0.0]);
    image.set(1, 0, [0.0, 0.0, f32::NEG_INFINITY]);
    assert_eq!(image.non_finite_count(), 2);
    assert_eq!(image.first_non_finite(), Some((1, 0)));
    assert!(Image::from_pixels(2, 2, vec![[0.0; 3]; 3]).is_err());
    assert!(Image::from_pixels(2, 2, vec![[0.0; 3]; 4]).is_ok());
}

#[test]
fn box_downsample_by_hand() {
    // 4x2, factor 2 → 2x1: blocks {0,1,4,5} and {2,3,6,7} of the values 0..8 (red), 10x (green).
    let pixels = (0..8).map(|i| [i as f32, 10.0 * i as f32, 1.0]).collect();
    let image = Image::from_pixels(4, 2, pixels).unwrap();
    let small = box_downsample(&image, 2).unwrap();
    assert_eq!((small.width, small.height), (2, 1));
    assert_eq!(small.get(0, 0), [2.5, 25.0, 1.0]);
    assert_eq!(small.get(1, 0), [4.5, 45.0, 1.0]);
    assert_eq!(box_downsample(&image, 1).unwrap(), image);

    for factor in [0, 3, 4] {
        let message = box_downsample(&image, factor).unwrap_err().to_string();
        assert!(
            message.contains(&format!("box-downsampling a 4x2 image by {factor}")),
            "{message}"
        );
    }
}

#[test]
fn downsample_to_sizes() {
    let image = test_image(12, 6, 0.0);
    assert_eq!(downsample_to(&image, 12, 6).unwrap(), image);
    assert_eq!(
        downsample_to(&image, 4, 2).unwrap(),
        box_downsample(&image, 3).unwrap()
    );
    // Not a multiple, different factors per axis, larger, zero.
    for (w, h) in [(5, 3), (6, 3 * 2), (4, 3), (24, 12), (0, 0)] {
        let message = downsample_to(&image, w, h).unwrap_err().to_string();
        assert!(
            message.contains(&format!("fitting a 12x6 reference to {w}x{h}")),
            "{message}"
        );
    }
}

#[test]
fn compare_by_hand() {
    let reference = test_image(8, 5, 0.0);
    let same = compare(&reference, &reference).unwrap();
    assert_eq!(
        (same.rmse, same.rel_rmse, same.rel_mse, same.max_abs_error),
        (0.0, 0.0, 0.0, 0.0)
    );
    assert_eq!(same.mean_image, same.mean_reference);

    // A constant reference c and an offset d: RMSE = |d|, rel_rmse = |d| / c,
    // rel_mse = d^2 / (c^2 + eps).
    let (c, d) = (0.5f32, 0.25f32);
    let flat = Image::from_pixels(4, 3, vec![[c; 3]; 12]).unwrap();
    let offset = Image::from_pixels(4, 3, vec![[c + d; 3]; 12]).unwrap();
    let m = compare(&offset, &flat).unwrap();
    assert!((m.rmse - 0.25).abs() < 1e-12, "{m:?}");
    assert!((m.rel_rmse - 0.5).abs() < 1e-12, "{m:?}");
    assert!(
        (m.rel_mse - 0.0625 / (0.25 + REL_MSE_EPSILON)).abs() < 1e-12,
        "{m:?}"
    );
    assert!(
        (m.mean_image - 0.75).abs() < 1e-12 && (m.mean_reference - 0.5).abs() < 1e-12,
        "{m:?}"
    );
    assert!((m.max_abs_error - 0.25).abs() < 1e-12, "{m:?}");

    // Mixed signs per channel: errors (+1, -1, 0) over a reference of 1 → MSE 2/3.
    let one = Image::from_pixels(1, 1, vec![[1.0; 3]]).unwrap();
    let mixed = Image::from_pixels(1, 1, vec![[2.0, 0.0, 1.0]]).unwrap();
    let m = compare(&mixed, &one).unwrap();
    assert!((m.rmse - (2.0f64 / 3.0).sqrt()).abs() < 1e-12, "{m:?}");
    assert!(
        (m.rel_mse - (2.0 / 3.0) / (1.0 + REL_MSE_EPSILON)).abs() < 1e-12,
        "{m:?}"
    );
    assert_eq!(m.max_abs_error, 1.0);

    // A NaN stays visible.
    let nan = Image::from_pixels(1, 1, vec![[f32::NAN, 1.0, 1.0]]).unwrap();
    let m = compare(&nan, &one).unwrap();
    assert!(m.rmse.is_nan() && m.max_abs_error.is_nan(), "{m:?}");

    let message = compare(&flat, &reference).unwrap_err().to_string();
    assert!(
        message.contains("comparing a 4x3 image with a 8x5 reference"),
        "{message}"
    );
}

/// 100 pixels, one off by 3 in every channel and nine off by 1 in one: the squared errors are
/// 27 and 1 each, so the worst 1% (one pixel) hold 27/36 and the worst 10% all of it.
#[test]
fn error_concentration_by_hand() {
    let reference = Image::from_pixels(10, 10, vec![[1.0; 3]; 100]).unwrap();
    let mut image = reference.clone();
    image.set(4, 4, [4.0; 3]);
    for x in 0..9 {
        image.set(x, 0, [2.0, 1.0, 1.0]);
    }
    let errors = pixel_squared_errors(&image, &reference).unwrap();
    assert_eq!(errors.get(4, 4), [27.0; 3]);
    assert_eq!(errors.get(0, 0), [1.0; 3]);
    assert_eq!(errors.get(9, 9), [0.0; 3]);
    let share = |f| worst_pixels_error_share(&image, &reference, f).unwrap();
    assert!((share(0.01) - 27.0 / 36.0).abs() < 1e-12, "{}", share(0.01));
    assert!((share(0.05) - 31.0 / 36.0).abs() < 1e-12, "{}", share(0.05));
    assert_eq!(share(0.1), 1.0);
    assert_eq!(
        worst_pixels_error_share(&reference, &reference, 0.01).unwrap(),
        0.0
    );
    let small = Image::from_pixels(2, 2, vec![[1.0; 3]; 4]).unwrap();
    let message = pixel_squared_errors(&small, &reference)
        .unwrap_err()
        .to_string();
    assert!(message.contains("the sizes differ"), "{message}");
}

// ---------------------------------------------------------------------------------------------
// PNG preview

#[test]
fn srgb_encoding() {
    assert_eq!(encode_srgb8(0.0), 0);
    assert_eq!(encode_srgb8(-1.0), 0);
    assert_eq!(encode_srgb8(1.0), 255);
    assert_eq!(encode_srgb8(7.0), 255);
    assert_eq!(encode_srgb8(0.5), 188);
    assert_eq!(encode_srgb8(0.18), 118);
    // Linear segment: 12.92 * 0.002 * 255 = 6.59.
    assert_eq!(encode_srgb8(0.002), 7);
}

#[test]
fn png_preview_decodes_with_srgb_values() {
    let dir = TempDir::new("png");
    let path = dir.path("preview.png");
    let mut image = Image::new(5, 3);
    image.set(0, 0, [0.5, 0.0, 1.0]);
    image.set(4, 2, [0.25, 20.0, -3.0]);
    write_png(&path, &image, 0.0).unwrap();
    assert_eq!(
        dir.entries(),
        vec!["preview.png"],
        "temporary file left behind"
    );

    let decode = |path: &Path| {
        let decoder = png::Decoder::new(std::io::BufReader::new(fs::File::open(path).unwrap()));
        let mut reader = decoder.read_info().unwrap();
        let mut buffer = vec![0; reader.output_buffer_size().unwrap()];
        let info = reader.next_frame(&mut buffer).unwrap();
        assert_eq!(
            (info.color_type, info.bit_depth),
            (png::ColorType::Rgb, png::BitDepth::Eight)
        );
        buffer.truncate(info.buffer_size());
        (info.width, info.height, buffer)
    };
    let (width, height, bytes) = decode(&path);
    assert_eq!((width, height), (5, 3));
    let at = |x: usize, y: usize| &bytes[(y * 5 + x) * 3..(y * 5 + x) * 3 + 3];
    assert_eq!(at(0, 0), [188, 0, 255], "0.5 linear → 188, top row first");
    assert_eq!(at(4, 2), [137, 255, 0]);
    assert_eq!(at(1, 0), [0, 0, 0]);

    // One stop brighter: 0.25 → 0.5 → 188.
    write_png(&path, &image, 1.0).unwrap();
    let (_, _, bytes) = decode(&path);
    assert_eq!(&bytes[(2 * 5 + 4) * 3], &188);

    image.set(2, 1, [f32::NAN; 3]);
    let message = write_png(&path, &image, 0.0).unwrap_err().to_string();
    assert!(
        message.starts_with(&format!("writing PNG {}", path.display())),
        "{message}"
    );
    assert!(
        message.contains("refusing to write 1 non-finite pixels"),
        "{message}"
    );

    let missing = dir.path("nope").join("preview.png");
    let message = write_png(&missing, &Image::new(2, 2), 0.0)
        .unwrap_err()
        .to_string();
    assert!(
        message.starts_with(&format!("writing PNG {}", missing.display())),
        "{message}"
    );
    assert_eq!(dir.entries(), vec!["preview.png"]);
}

#[test]
fn failed_rename_removes_the_temporary_file() {
    let dir = TempDir::new("rename");
    // The target is a directory: the data is written, the rename fails, the temporary goes.
    let target = dir.path("busy.exr");
    fs::create_dir(&target).unwrap();
    let message = write_exr(&target, &test_image(3, 3, 0.0), &[], &[])
        .unwrap_err()
        .to_string();
    assert!(
        message.starts_with(&format!("writing EXR {}", target.display())),
        "{message}"
    );
    assert_eq!(dir.entries(), vec!["busy.exr"]);
    assert!(target.is_dir());
}

fn small_checkpoint() -> sppm::output::Checkpoint {
    use sppm::output::{BufferHeader, Checkpoint, CheckpointHeader, RenderTotals};
    let buffers = vec![(0..40u8).collect::<Vec<u8>>(), vec![], vec![7u8; 1000]];
    Checkpoint {
        header: CheckpointHeader {
            scene: "scenes/cornell/scene.gltf".into(),
            scene_hash: "ab".repeat(32),
            device: "a device".into(),
            settings: vec![
                ("--seed".into(), "3".into()),
                ("--photons".into(), "64".into()),
            ],
            totals: RenderTotals {
                iterations: 12,
                photons_emitted: 768,
                photon_flux_cut: 0.1 + 0.2,
                elapsed_seconds: 1.0 / 3.0,
                ..RenderTotals::default()
            },
            buffers: buffers
                .iter()
                .enumerate()
                .map(|(i, b)| BufferHeader {
                    binding: i as u32,
                    name: format!("buffer {i}"),
                    bytes: b.len() as u64,
                })
                .collect(),
        },
        buffers,
    }
}

/// A checkpoint reads back exactly; any flipped bit, a cut, another version or another kind of
/// file is refused with what is wrong (the format of src/output/checkpoint.rs).
#[test]
fn checkpoint_round_trip_and_every_corruption_refused() {
    use sppm::output::Checkpoint;
    let dir = TempDir::new("checkpoint-format");
    let path = dir.path("state.ckpt");
    let written = small_checkpoint();
    written.write(&path).unwrap();
    let read = Checkpoint::read(&path).unwrap();
    assert_eq!(read.header, written.header);
    assert_eq!(read.buffers, written.buffers);
    let bytes = fs::read(&path).unwrap();
    let refused = |bytes: &[u8]| {
        let corrupt = dir.path("corrupt.ckpt");
        fs::write(&corrupt, bytes).unwrap();
        match Checkpoint::read(&corrupt) {
            Ok(_) => panic!("a corrupted checkpoint was loaded"),
            Err(e) => e.to_string(),
        }
    };
    // Every bit of every byte: the preamble, the header, the buffers and the checksum.
    for i in 0..bytes.len() {
        for bit in 0..8 {
            let mut flipped = bytes.clone();
            flipped[i] ^= 1 << bit;
            let err = refused(&flipped);
            assert!(
                err.contains("torn or corrupted")
                    || err.contains("format version")
                    || err.contains("not an sppm checkpoint"),
                "byte {i} bit {bit}: {err}"
            );
        }
    }
    for cut in [0, 7, 19, 20, 100, bytes.len() - 33, bytes.len() - 1] {
        let err = refused(&bytes[..cut]);
        assert!(
            err.contains("torn or corrupted") || err.contains("not an sppm checkpoint"),
            "cut at {cut}: {err}"
        );
    }
    let mut longer = bytes.clone();
    longer.push(0);
    assert!(refused(&longer).contains("where its header declares"));
    let mut version = bytes.clone();
    version[8..12].copy_from_slice(&2u32.to_le_bytes());
    assert!(refused(&version).contains("format version 2; this sppm reads version 1 only"));
}

/// What a checkpoint is resumed under: the scene's content and every setting it records.
#[test]
fn checkpoint_refusal_names_what_differs() {
    let checkpoint = small_checkpoint();
    let hash = "ab".repeat(32);
    let settings = |seed: &str| vec![("--seed".to_string(), seed.to_string())];
    let scene = "scenes/cornell/scene.gltf";
    let refusal = |scene: &str, hash: &str, settings: &[(String, String)]| {
        checkpoint
            .refusal(scene, hash, settings)
            .map(|why| why.to_string())
    };
    assert_eq!(refusal(scene, &hash, &settings("3")), None);
    assert_eq!(
        refusal(scene, &hash, &settings("4")).as_deref(),
        Some("it was rendered with --seed 3, this render has --seed 4")
    );
    let other = refusal("scenes/mirror/scene.gltf", "cd", &settings("3"));
    assert!(other.is_some_and(|m| m.contains("another scene, scenes/cornell/scene.gltf")));
    let changed = refusal(scene, "cd", &settings("3"));
    assert!(changed.is_some_and(|m| m.contains("changed since the checkpoint was written")));
    let unknown = vec![("--kernel".to_string(), "Box".to_string())];
    let missing = refusal(scene, &hash, &unknown);
    assert_eq!(
        missing.as_deref(),
        Some("it does not record the setting --kernel")
    );
}
