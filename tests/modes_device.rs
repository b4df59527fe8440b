//! The three modes (DESIGN.md §2) on scenes/cornell against its Mitsuba reference: PPM and SPPM
//! converge to the same image, PM (alpha = 1) keeps its bias while SPPM loses it, PPM repeats
//! itself bit for bit; buffers beyond the device's storage-buffer range are a clear error, but
//! the photons and grid entries, which may pass it, render the same bits past it, as a photon
//! grid of fewer hash cells does.

mod common;

use std::process::Command;

use common::metrics::relative_rmse_where;

use sppm::gpu::GpuContext;
use sppm::output::Image;
use sppm::render::{DirectLighting, Mode, RenderSettings, Renderer};

const SIZE: u32 = 32;

/// The image after `few` and after `many` iterations of one render of cornell.
fn images_at(ctx: &GpuContext, settings: RenderSettings, few: u32, many: u32) -> (Image, Image) {
    let scene = common::load("cornell");
    let mut renderer = Renderer::new(ctx, &scene, settings).expect("renderer");
    renderer
        .render(Some(few), None, |_| Ok(false))
        .expect("render");
    let first = renderer.resolve().expect("resolve").image;
    renderer
        .render(Some(many), None, |_| Ok(false))
        .expect("render");
    let second = renderer.resolve().expect("resolve").image;
    common::assert_finite(&first);
    common::assert_finite(&second);
    (first, second)
}

/// Pixels away from the light's silhouette: no pixel of the 3x3 neighbourhood sees the emitter
/// (reference above 1 cd/m^2; the lit walls stay below 0.5). Where the emitter's edge crosses a
/// pixel, PPM's K fixed hit points sample its coverage with the same K points for ever
/// (aliasing, not noise: 0 or 1/K of 17 cd/m^2 where the pixel average is 2), so there PPM
/// converges to another value than the pixel average by design (Hachisuka et al. 2008 §3).
fn away_from_the_light(reference: &Image) -> Vec<bool> {
    let (w, h) = (reference.width as i64, reference.height as i64);
    let bright = |x: i64, y: i64| {
        x >= 0 && y >= 0 && x < w && y < h && reference.pixels[(y * w + x) as usize][0] > 1.0
    };
    (0..w * h)
        .map(|i| {
            let (x, y) = (i % w, i / w);
            !(-1..=1).any(|dy| (-1..=1).any(|dx| bright(x + dx, y + dy)))
        })
        .collect()
}

#[test]
fn ppm_and_sppm_converge_to_the_same_image() {
    let Some(ctx) = common::device() else { return };
    let reference = common::reference("cornell", "reference.exr", SIZE, SIZE);
    let keep = away_from_the_light(&reference);
    assert!(
        keep.iter().filter(|k| **k).count() > 900,
        "the mask keeps most pixels"
    );
    let base = common::settings(SIZE, SIZE, 25_000);
    let (sppm_8, sppm_32) = images_at(&ctx, base.clone(), 8, 32);
    // 16 hit points per pixel: their aliasing at object edges (0.17 relative RMSE against
    // SPPM with 4) stays below the noise of 64 iterations.
    let ppm = RenderSettings {
        mode: Mode::Ppm,
        hit_points_per_pixel: 16,
        ..base
    };
    let (ppm_8, ppm_32) = images_at(&ctx, ppm, 8, 32);
    let e = |a: &Image, b: &Image| relative_rmse_where(a, b, &keep);
    let sppm_ref = (e(&sppm_8, &reference), e(&sppm_32, &reference));
    let ppm_ref = (e(&ppm_8, &reference), e(&ppm_32, &reference));
    let between = (e(&ppm_8, &sppm_8), e(&ppm_32, &sppm_32));
    eprintln!("relative RMSE 8 -> 32 iterations: SPPM vs reference {sppm_ref:?}, PPM vs reference {ppm_ref:?}, PPM vs SPPM {between:?}");
    // Measured (lavapipe): SPPM 0.122 -> 0.063, PPM 0.061 -> 0.051, PPM vs SPPM 0.110 -> 0.057;
    // image means PPM / SPPM 1.001.
    assert!(
        sppm_ref.1 < 0.7 * sppm_ref.0,
        "SPPM does not converge: {sppm_ref:?}"
    );
    assert!(
        ppm_ref.1 < 0.9 * ppm_ref.0,
        "PPM does not converge: {ppm_ref:?}"
    );
    assert!(
        ppm_ref.1 < 0.1,
        "PPM is far from the reference: {ppm_ref:?}"
    );
    assert!(
        between.1 < 0.8 * between.0,
        "PPM and SPPM do not approach each other: {between:?}"
    );
    // Same units: the image means agree.
    let mean = |image: &Image| {
        let kept = image.pixels.iter().zip(&keep).filter(|(_, k)| **k);
        kept.map(|(p, _)| f64::from(p[0] + p[1] + p[2]))
            .sum::<f64>()
    };
    let ratio = mean(&ppm_32) / mean(&sppm_32);
    eprintln!("PPM / SPPM mean {ratio}");
    assert!((ratio - 1.0).abs() < 0.02, "PPM / SPPM image mean {ratio}");
    common::assert_no_validation_messages(&ctx);
}

#[test]
fn pm_keeps_its_bias_while_sppm_loses_it() {
    let Some(ctx) = common::device() else { return };
    let reference = common::reference("cornell", "reference.exr", SIZE, SIZE);
    let keep = away_from_the_light(&reference);
    // Photons carry all light, so the radius's bias is in every pixel (with NEE it would be in
    // the indirect part only, under the direct light's noise). Same initial radius for both.
    let base = RenderSettings {
        direct: DirectLighting::Photons,
        ..common::settings(SIZE, SIZE, 25_000)
    };
    let (sppm_8, sppm_32) = images_at(&ctx, base.clone(), 8, 32);
    let pm = RenderSettings {
        mode: Mode::Pm,
        ..base
    };
    let (pm_8, pm_32) = images_at(&ctx, pm, 8, 32);
    let e = |a: &Image| relative_rmse_where(a, &reference, &keep);
    let (sppm, pm) = ((e(&sppm_8), e(&sppm_32)), (e(&pm_8), e(&pm_32)));
    eprintln!("relative RMSE vs reference 8 -> 32 iterations: SPPM {sppm:?}, PM {pm:?}");
    // Measured (lavapipe): SPPM 0.221 -> 0.170, PM 0.270 -> 0.267.
    assert!(
        sppm.1 < 0.85 * sppm.0,
        "SPPM's error does not fall: {sppm:?}"
    );
    assert!(
        pm.1 > 0.95 * pm.0,
        "PM's error fell as if it had no bias: {pm:?}"
    );
    assert!(
        pm.1 > 1.3 * sppm.1,
        "PM is not left behind by SPPM: {pm:?} vs {sppm:?}"
    );
    common::assert_no_validation_messages(&ctx);
}

#[test]
fn ppm_traces_the_camera_once_and_repeats_itself_bit_for_bit() {
    let Some(ctx) = common::device() else { return };
    let scene = common::load("cornell");
    let settings = RenderSettings {
        mode: Mode::Ppm,
        ..common::settings(16, 16, 2000)
    };
    let run = || {
        let mut renderer = Renderer::new(&ctx, &scene, settings.clone()).expect("renderer");
        renderer
            .render(Some(3), None, |_| Ok(false))
            .expect("render");
        let passes = |label: &str| {
            let found = renderer.stats.pass_ms.iter().find(|(l, _)| *l == label);
            found.map(|(_, v)| v.len())
        };
        let counts = (
            passes("camera_pass"),
            passes("direct_pass"),
            passes("photon_pass"),
        );
        (renderer.resolve().expect("resolve"), counts)
    };
    let (first, counts) = run();
    if counts.2.is_some() {
        // Timestamps recorded: one camera pass, a direct pass per iteration.
        assert_eq!(
            counts,
            (Some(1), Some(3), Some(3)),
            "(camera, direct, photon) passes"
        );
    }
    assert!(
        first.photon_count.iter().any(|c| *c > 0),
        "no photons found"
    );
    let (second, _) = run();
    let bits = |o: &sppm::render::RenderOutput| {
        o.image
            .pixels
            .iter()
            .flatten()
            .map(|v| v.to_bits())
            .collect::<Vec<_>>()
    };
    assert_eq!(bits(&first), bits(&second), "same seed, other bits");
    common::assert_no_validation_messages(&ctx);
}

#[test]
fn buffers_beyond_the_storage_buffer_range_fail_with_a_clear_error() {
    let Some(ctx) = common::device() else { return };
    // 1000 x 1000 x 4 hit points: 432 MB of grid entries (27 per hit point), still within the
    // dispatch limits of 65535 groups of 64.
    let settings = RenderSettings {
        mode: Mode::Ppm,
        hit_points_per_pixel: 4,
        ..common::settings(1000, 1000, 1000)
    };
    let needed = 4_000_000u64 * 27 * 4;
    if needed <= ctx.limits.max_storage_buffer_range as u64 {
        eprintln!("the device holds {needed} bytes in one storage buffer; nothing to check");
        return;
    }
    let scene = common::load("cornell");
    let err = match Renderer::new(&ctx, &scene, settings) {
        Ok(_) => panic!("a {needed}-byte buffer was accepted"),
        Err(e) => e.to_string(),
    };
    for part in [
        "bytes (4000000 hit points)",
        "maxStorageBufferRange",
        "--hit-points-per-pixel",
    ] {
        assert!(err.contains(part), "{err:?} lacks {part:?}");
    }
    common::assert_no_validation_messages(&ctx);
}

/// The bits of `sppm render SCENE` at SIZE² (3 iterations, seed 7) with `photons` photon paths
/// an iteration, under the test fault `fault` (`SPPM_TEST_FAULT`, src/gpu/faults.rs) if any.
fn render_bits(
    dir: &common::TempDir,
    scene: &str,
    size: u32,
    photons: u32,
    fault: Option<&str>,
) -> Vec<u32> {
    let out = dir.path(&format!("{scene}-{}.exr", fault.unwrap_or("none")));
    let mut command = Command::new(env!("CARGO_BIN_EXE_sppm"));
    let scene_arg = common::cli::scene_arg(scene);
    command.args([
        "render",
        &scene_arg,
        "-o",
        out.to_str().expect("utf-8 path"),
    ]);
    let (size, photons) = (size.to_string(), photons.to_string());
    command.args(["--width", &size, "--height", &size, "--photons", &photons]);
    command.args(["--iterations", "3", "--seed", "7"]);
    if let Some(fault) = fault {
        command.env("SPPM_TEST_FAULT", fault);
    }
    let result = command.output().expect("sppm runs");
    let err = common::cli::stderr(&result);
    assert!(result.status.success(), "fault {fault:?}: {err}");
    common::exr_bits(&out)
}

fn assert_same_bits(expected: &[u32], actual: &[u32]) {
    assert_eq!(expected.len(), actual.len());
    let differing = expected.iter().zip(actual).filter(|(a, b)| a != b).count();
    assert_eq!(
        differing,
        0,
        "{differing} of {} values differ",
        expected.len()
    );
}

/// The photons and grid entries may pass maxStorageBufferRange: then photon_scatter writes the
/// entries through their texel view, not their storage binding (its ENTRIES_PAST_STORAGE_RANGE
/// build; shaders/lib/bindings.glsl). With the range cut to 128 KiB (`SPPM_TEST_FAULT`), most
/// photons and entries lie past it, and the render has the bits of one within the range.
#[test]
fn photons_past_the_storage_buffer_range_render_the_same_bits() {
    if common::device().is_none() {
        return;
    }
    let dir = common::TempDir::new("past-range");
    let within = render_bits(&dir, "cornell", 32, 4096, None);
    let past = render_bits(
        &dir,
        "cornell",
        32,
        4096,
        Some("storage-buffer-range:131072"),
    );
    assert_same_bits(&within, &past);
}

/// The photon grid's size does not change the image: with 4096 hash cells, at least 32 times
/// fewer than the renderer picks for these 65536 photon paths an iteration, most buckets hold
/// several cells, and some of the gather's rows of cells wrap past the table's end
/// (shaders/photon_gather.comp; a gather that read a wrapped row as one range failed this
/// test). A photon counts once, from its own cell, either way.
#[test]
fn a_small_hash_table_renders_the_same_bits() {
    if common::device().is_none() {
        return;
    }
    let dir = common::TempDir::new("hash-cells");
    let sized = render_bits(&dir, "cornell-spheres", 64, 65536, None);
    let small = render_bits(&dir, "cornell-spheres", 64, 65536, Some("hash-cells:4096"));
    assert_same_bits(&sized, &small);
}
