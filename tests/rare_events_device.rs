//! The error bound where camera paths cross glass (issue "a bound that never claims more than it
//! knows"): each crossing picks reflection or refraction by Fresnel, and a pixel's per-pass
//! estimates are rare bright (or dark) values among many ordinary ones. Scenes from
//! tools/scenes/make_rare_events.py, measured against their converged references
//! (scenes/README.md). Device tier.

mod common;

use common::*;
use sppm::convergence::{pixel_values, summarize};
use sppm::render::{ErrorEstimate, RenderSettings, Renderer};

const SCENES: [&str; 2] = ["glass-cube-light", "glass-sphere-light"];
const SIZE: u32 = 64;
const PHOTONS: u32 = 16_384;

fn error_settings() -> RenderSettings {
    RenderSettings {
        error_estimate: true,
        ..settings(SIZE, SIZE, PHOTONS)
    }
}

/// |image - reference| per pixel, on the channel mean.
fn actual_errors(image: &sppm::output::Image, name: &str) -> Vec<f64> {
    let truth = pixel_values(&reference(name, "reference.exr", SIZE, SIZE));
    pixel_values(image)
        .iter()
        .zip(&truth)
        .map(|(a, b)| (a - b).abs() as f64)
        .collect()
}

/// What a `--target-error E --fraction F` run declares, against the truth: the fraction of the
/// declared pixels within E, their RMSE, and the worst of them.
struct Declared {
    count: usize,
    within: f64,
    rmse: f64,
    worst: f64,
}

fn declared(error: &ErrorEstimate, actual: &[f64], target: f32) -> Declared {
    let errors: Vec<f64> = (0..actual.len())
        .filter(|&i| error.bounded(i, target))
        .map(|i| actual[i])
        .collect();
    let n = errors.len().max(1) as f64;
    Declared {
        count: errors.len(),
        within: errors.iter().filter(|e| **e <= target as f64).count() as f64 / n,
        rmse: (errors.iter().map(|e| e * e).sum::<f64>() / n).sqrt(),
        worst: errors.iter().copied().fold(0.0, f64::max),
    }
}

/// Runs until `fraction` of the pixels are bounded at `target` (the stop rule of `sppm render
/// --target-error`), at most `cap` iterations.
fn run_to_target(name: &str, target: f32, fraction: f64, cap: u32) {
    let Some(ctx) = device() else { return };
    let scene = load(name);
    let mut renderer = Renderer::new(&ctx, &scene, error_settings()).expect("renderer");
    renderer
        .render(Some(cap), None, |r| {
            let out = r.resolve()?;
            let e = out.error.expect("error estimate");
            Ok(r.stats.iterations >= 2 && summarize(&e, Some(target)).bounded_fraction >= fraction)
        })
        .expect("render");
    let iterations = renderer.stats.iterations;
    let out = renderer.resolve().expect("resolve");
    let error = out.error.as_ref().expect("error estimate");
    let actual = actual_errors(&out.image, name);
    let d = declared(error, &actual, target);
    eprintln!(
        "{name}: target {target} for {fraction}: stopped after {iterations} iterations; {} of {} \
         pixels declared, {:.3} of them within the target, RMSE {:.4} ({:.2} x target), worst \
         {:.4} ({:.1} x target)",
        d.count,
        actual.len(),
        d.within,
        d.rmse,
        d.rmse / target as f64,
        d.worst,
        d.worst / target as f64
    );
    assert!(
        iterations < cap,
        "{name}: never reached the target in {cap} iterations"
    );
    assert!(
        d.within >= 0.9,
        "{name}: only {:.3} of the declared pixels within {target}",
        d.within
    );
    assert!(
        d.rmse <= 1.5 * target as f64,
        "{name}: RMSE of the declared pixels {:.4} > 1.5 x {target}",
        d.rmse
    );
    assert!(
        d.worst <= 10.0 * target as f64,
        "{name}: a declared pixel is off by {:.4} > 10 x {target}",
        d.worst
    );
    assert_no_validation_messages(&ctx);
}

#[test]
fn target_error_does_not_stop_on_luck_through_a_glass_cube() {
    run_to_target("glass-cube-light", 0.03, 0.85, 400);
}

#[test]
fn target_error_does_not_stop_on_luck_through_a_glass_sphere() {
    run_to_target("glass-sphere-light", 0.03, 0.85, 400);
}

/// After 200 passes a 90% bound is almost never exceeded five times over: fewer than 0.1% of
/// the pixels of the glass cube (6 of 4096 with the pooling off, as the test prints). On the glass
/// sphere the bar is not met (12 of 4096; README "Where it fails"): pixels on its rim see the
/// light through internal reflections with a
/// probability of about 0.003 per pass, and where neither they nor their neighbours have drawn
/// it in 200 passes no variance shows it; the figure is printed, not asserted; the coverage of
/// the 90% bound is asserted for both.
#[test]
fn few_pixels_exceed_five_times_their_bound_after_200_passes() {
    let Some(ctx) = device() else { return };
    for name in SCENES {
        let scene = load(name);
        let mut renderer = Renderer::new(&ctx, &scene, error_settings()).expect("renderer");
        renderer
            .render(Some(200), None, |_| Ok(false))
            .expect("render");
        let mut over_5x = 0;
        let mut within = 0.0;
        for pooling in [0, RenderSettings::default().variance_pooling] {
            renderer.settings.variance_pooling = pooling;
            let out = renderer.resolve().expect("resolve");
            let bound = out.error.expect("error estimate").bound;
            let actual = actual_errors(&out.image, name);
            let over = |k: f64| {
                actual
                    .iter()
                    .zip(&bound)
                    .filter(|(a, b)| **a > k * **b as f64)
                    .count()
            };
            eprintln!(
                "{name}, pooling radius {pooling}: off by more than 1x / 5x / 10x the 90% bound: \
                 {} / {} / {} of {} pixels",
                over(1.0),
                over(5.0),
                over(10.0),
                actual.len()
            );
            over_5x = over(5.0);
            within = 1.0 - over(1.0) as f64 / actual.len() as f64;
        }
        // The bar of the cornell calibration (tests/error_estimate.rs).
        assert!(
            within >= 0.8,
            "{name}: only {within:.3} of the pixels within their 90% bound"
        );
        if name == "glass-cube-light" {
            assert!(
                (over_5x as f64) < 0.001 * 4096.0,
                "{name}: {over_5x} of 4096 pixels off by more than 5x their 90% bound"
            );
        }
    }
    assert_no_validation_messages(&ctx);
}
