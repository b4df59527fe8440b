//! The progressive error estimate (Hachisuka, Jarosz & Jensen 2010) is validated against the
//! Mitsuba references, not assumed (issue: "error you can trust"). Device tier.

mod common;

use common::*;
use sppm::convergence::{fraction_within_bound, pixel_values, summarize};
use sppm::render::{DirectLighting, RenderSettings, Renderer};
use sppm::stats::Kernel;

fn error_settings(width: u32, height: u32, photons: u32) -> RenderSettings {
    RenderSettings {
        error_estimate: true,
        ..settings(width, height, photons)
    }
}

fn mean(v: &[f32]) -> f64 {
    v.iter().map(|x| *x as f64).sum::<f64>() / v.len().max(1) as f64
}

/// Coverage of the 90% and 50% bounds, mean estimated vs mean actual error, and the estimate
/// falling with iterations, on one scene.
fn check_estimate(name: &str, photons: u32, short: u32, long: u32) {
    let Some(ctx) = device() else { return };
    let scene = load(name);
    let reference = reference(name, "reference.exr", 64, 64);
    let mut renderer =
        Renderer::new(&ctx, &scene, error_settings(64, 64, photons)).expect("renderer");
    renderer
        .render(Some(short), None, |_| Ok(false))
        .expect("render");
    let early = renderer.resolve().expect("resolve");
    renderer
        .render(Some(long), None, |_| Ok(false))
        .expect("render");
    let out = renderer.resolve().expect("resolve");
    let bound_90 = out.error.as_ref().expect("error estimate").bound.clone();
    renderer.settings.confidence = 0.5;
    let bound_50 = renderer
        .resolve()
        .expect("resolve")
        .error
        .expect("error estimate")
        .bound;

    let (image, truth) = (pixel_values(&out.image), pixel_values(&reference));
    let actual: Vec<f32> = image
        .iter()
        .zip(&truth)
        .map(|(a, b)| (a - b).abs())
        .collect();
    let within_90 = fraction_within_bound(&out.image, &reference, &bound_90);
    let within_50 = fraction_within_bound(&out.image, &reference, &bound_50);
    // A 90% bound is ~2x the mean absolute error by construction (1.645 sigma vs 0.8 sigma for
    // Gaussian noise); the 50% bound (0.674 sigma) is the estimate of the typical error.
    let (estimated, measured) = (mean(&bound_50), mean(&actual));
    let late_estimate = mean(&bound_90);
    let early_estimate = mean(&early.error.expect("error estimate").bound);
    eprintln!(
        "{name}: within 90% bound {within_90:.3}, within 50% bound {within_50:.3}, mean 50% bound {estimated:.4e} \
         vs mean actual error {measured:.4e}; mean 90% bound {early_estimate:.4e} at {short} iterations, \
         {late_estimate:.4e} at {long}"
    );
    assert!(
        within_90 >= 0.8,
        "{name}: only {within_90:.3} of pixels within the 90% bound"
    );
    assert!(
        (0.3..=0.7).contains(&within_50),
        "{name}: {within_50:.3} of pixels within the 50% bound"
    );
    let ratio = estimated / measured;
    assert!(
        (0.5..=2.0).contains(&ratio),
        "{name}: mean estimated error is {ratio:.2}x the actual"
    );
    assert!(
        late_estimate < early_estimate,
        "{name}: the estimate did not fall ({early_estimate:.3e} -> {late_estimate:.3e})"
    );
    assert_no_validation_messages(&ctx);
}

#[test]
fn estimated_error_tracks_the_actual_error_on_cornell() {
    check_estimate("cornell", 25_000, 32, 128);
}

#[test]
fn estimated_error_tracks_the_actual_error_on_cornell_spheres() {
    check_estimate("cornell-spheres", 25_000, 32, 128);
}

/// The smooth kernel changes the estimate's weights, not what it converges to.
#[test]
fn biweight_kernel_converges_to_the_box_kernel_image() {
    let Some(ctx) = device() else { return };
    let scene = load("plane-point");
    let analytic = reference("plane-point", "analytic.exr", 80, 60);
    let run = |kernel| {
        let s = RenderSettings {
            kernel,
            direct: DirectLighting::Photons,
            ..settings(80, 60, 100_000)
        };
        render(&ctx, &scene, s, 256).image
    };
    let (boxed, smooth) = (run(Kernel::Box), run(Kernel::Biweight));
    let (box_err, smooth_err, between) = (
        metrics(&boxed, &analytic).rel_rmse,
        metrics(&smooth, &analytic).rel_rmse,
        metrics(&smooth, &boxed).rel_rmse,
    );
    eprintln!(
        "relative RMSE: box {box_err:.4}, biweight {smooth_err:.4}, between them {between:.4}"
    );
    assert!(
        box_err <= 0.03 && smooth_err <= 0.03,
        "box {box_err:.4}, biweight {smooth_err:.4} vs analytic"
    );
    assert!(
        between <= 0.03,
        "box and biweight images differ by {between:.4}"
    );
    assert_no_validation_messages(&ctx);
}

/// A --target-error run stops on its own, and its actual error is within 1.5x the target.
/// Asked of 98% of the pixels: the ~1% on the light's silhouette get noise bounds far above their
/// actual error (the stratified jitter beats the independent-passes variance there), and would
/// hold a 100% run for ~10^5 iterations (README, error estimation).
#[test]
fn target_error_run_stops_and_meets_the_target() {
    let Some(ctx) = device() else { return };
    let scene = load("cornell");
    let reference = reference("cornell", "reference.exr", 32, 32);
    let target = 0.02f32;
    let cap = 2000;
    let mut renderer =
        Renderer::new(&ctx, &scene, error_settings(32, 32, 20_000)).expect("renderer");
    renderer
        .render(Some(cap), None, |r| {
            let out = r.resolve()?;
            let e = out.error.expect("error estimate");
            Ok(r.stats.iterations >= 2 && summarize(&e, Some(target)).bounded_fraction >= 0.98)
        })
        .expect("render");
    let iterations = renderer.stats.iterations;
    let out = renderer.resolve().expect("resolve");
    let error = out.error.expect("error estimate");
    let (image, truth) = (pixel_values(&out.image), pixel_values(&reference));
    // The actual error of the pixels the estimate declares within the target.
    let squared: Vec<f64> = (0..image.len())
        .filter(|&i| error.bounded(i, target))
        .map(|i| ((image[i] - truth[i]) as f64).powi(2))
        .collect();
    let rmse = (squared.iter().sum::<f64>() / squared.len().max(1) as f64).sqrt();
    eprintln!(
        "target {target}: stopped after {iterations} iterations; {} of {} pixels bounded, their actual RMSE {rmse:.4e}",
        squared.len(),
        error.bound.len()
    );
    assert!(
        iterations < cap,
        "never reached the target within {cap} iterations"
    );
    assert!(
        rmse <= 1.5 * target as f64,
        "actual RMSE {rmse:.4e} > 1.5 x target {target}"
    );
    assert_no_validation_messages(&ctx);
}
