//! Device tier: renders on the default Vulkan device (lavapipe in CI) against analytic answers
//! and the Mitsuba references in scenes/ (DESIGN.md §7). Budgets are chosen to keep the whole
//! file within about a minute of lavapipe time on 2 cores.

mod common;

use common::*;
use sppm::render::{DirectLighting, Renderer};

/// Closed diffuse sphere, albedo 0.5, emission 1: every pixel converges to Le / (1 - a) = 2.
#[test]
fn furnace_converges_to_le_over_one_minus_albedo() {
    let Some(ctx) = device() else { return };
    let scene = load("furnace");
    let out = render(&ctx, &scene, settings(32, 32, 50_000), 32);
    assert_finite(&out.image);
    let mean = out.image.mean_all();
    assert!(
        (mean - 2.0).abs() <= 0.01 * 2.0,
        "image mean {mean}, expected 2.0 within 1%"
    );
    let worst = out
        .image
        .pixels
        .iter()
        .flatten()
        .map(|v| (*v as f64 - 2.0).abs() / 2.0)
        .fold(0.0, f64::max);
    assert!(worst <= 0.10, "a pixel is {:.1}% off 2.0", 100.0 * worst);
    assert_no_validation_messages(&ctx);
}

/// Point light over a diffuse plane with NEE: (albedo / pi) I cos / d^2 (analytic.exr).
#[test]
fn plane_point_with_next_event_estimation_matches_the_analytic_image() {
    let Some(ctx) = device() else { return };
    let scene = load("plane-point");
    let out = render(&ctx, &scene, settings(80, 60, 50_000), 64);
    let m = metrics(
        &out.image,
        &reference("plane-point", "analytic.exr", 80, 60),
    );
    assert!(m.rel_rmse <= 0.01, "relative RMSE {:.4} > 1%", m.rel_rmse);
    assert_no_validation_messages(&ctx);
}

/// The same with photons carrying all light: this tests the density estimate itself.
#[test]
fn plane_point_with_photons_only_matches_the_analytic_image() {
    let Some(ctx) = device() else { return };
    let scene = load("plane-point");
    let settings = sppm::render::RenderSettings {
        direct: DirectLighting::Photons,
        ..settings(80, 60, 100_000)
    };
    let out = render(&ctx, &scene, settings, 192);
    let m = metrics(
        &out.image,
        &reference("plane-point", "analytic.exr", 80, 60),
    );
    assert!(m.rel_rmse <= 0.03, "relative RMSE {:.4} > 3%", m.rel_rmse);
    assert_no_validation_messages(&ctx);
}

/// Cornell box against Mitsuba at 64x64, and a run 4x longer has a clearly lower error.
#[test]
fn cornell_matches_the_reference_and_error_falls_with_iterations() {
    let Some(ctx) = device() else { return };
    let scene = load("cornell");
    let reference = reference("cornell", "reference.exr", 64, 64);
    let mut renderer = Renderer::new(&ctx, &scene, settings(64, 64, 25_000)).expect("renderer");
    renderer
        .render(Some(64), None, |_| Ok(false))
        .expect("render");
    let short = metrics(&renderer.resolve().expect("resolve").image, &reference);
    renderer
        .render(Some(256), None, |_| Ok(false))
        .expect("render");
    let out = renderer.resolve().expect("resolve");
    let long = metrics(&out.image, &reference);
    assert_finite(&out.image);
    eprintln!(
        "cornell relative RMSE: {:.4} at 64 iterations, {:.4} at 256",
        short.rel_rmse, long.rel_rmse
    );
    assert!(
        long.rel_rmse <= 0.05,
        "relative RMSE {:.4} > 5%",
        long.rel_rmse
    );
    // Noise alone would give a ratio of 2 (error ~ 1/sqrt(time)); ask for clearly lower.
    let ratio = short.rel_rmse / long.rel_rmse;
    assert!(
        ratio >= 1.5,
        "error fell only {ratio:.2}x for 4x the iterations"
    );
    assert_no_validation_messages(&ctx);
}

/// Same seed, same device: identical bits (integer atomics make sums order-independent).
/// A different seed gives a different image.
#[test]
fn same_seed_gives_identical_bits_and_another_seed_differs() {
    let Some(ctx) = device() else { return };
    let scene = load("cornell");
    let run = |seed| {
        let s = sppm::render::RenderSettings {
            seed,
            ..settings(32, 32, 20_000)
        };
        let out = render(&ctx, &scene, s, 4);
        let bits = image_bits(&out.image);
        (bits, out.photon_count)
    };
    let (a, count_a) = run(7);
    let (b, count_b) = run(7);
    let (c, _) = run(8);
    assert!(a == b && count_a == count_b, "two runs with seed 7 differ");
    assert_ne!(a, c, "seeds 7 and 8 gave the same image");
    assert_no_validation_messages(&ctx);
}

/// A pass split into dispatches of one workgroup each (`max_dispatch_ms` far below any pass's
/// time) gives the bits of one dispatch per pass: SPPM through glass and PPM's fixed points.
#[test]
fn passes_in_many_dispatches_give_the_bits_of_one() {
    let Some(ctx) = device() else { return };
    let scene = load("cornell-spheres");
    for mode in [sppm::render::Mode::Sppm, sppm::render::Mode::Ppm] {
        let run = |max_dispatch_ms| {
            let s = sppm::render::RenderSettings {
                mode,
                max_dispatch_ms,
                error_estimate: true,
                ..settings(40, 24, 5000)
            };
            let mut renderer = sppm::render::Renderer::new(&ctx, &scene, s).expect("renderer");
            renderer
                .render(Some(6), None, |_| Ok(false))
                .expect("render");
            let photon_dispatch = renderer.invocations_per_dispatch("photon_pass");
            let out = renderer.resolve().expect("resolve");
            let bits = image_bits(&out.image);
            (bits, out.photon_count, photon_dispatch)
        };
        let (one, count_one, _) = run(None);
        let (many, count_many, per_dispatch) = run(Some(1e-9));
        if ctx.timestamp_period_ns.is_some() {
            // Measured, then one workgroup per dispatch.
            assert_eq!(per_dispatch, Some(64), "{mode:?}");
        }
        assert!(
            one == many && count_one == count_many,
            "{mode:?}: other bits in chunks"
        );
    }
    assert_no_validation_messages(&ctx);
}

/// Iterations run stage by stage (`abandon_iterations_when` with no length limit) give the
/// bits of whole-iteration submissions; a stop asked for between two stages abandons that
/// iteration and leaves the state of the ones before it, bit for bit.
#[test]
fn staged_iterations_give_the_same_bits_and_a_stop_abandons_one_cleanly() {
    let Some(ctx) = device() else { return };
    let scene = load("cornell-spheres");
    for mode in [sppm::render::Mode::Sppm, sppm::render::Mode::Ppm] {
        let s = sppm::render::RenderSettings {
            mode,
            error_estimate: true,
            ..settings(40, 24, 5000)
        };
        let bits = |out: &sppm::render::RenderOutput| image_bits(&out.image);
        let whole = |iterations| {
            let mut renderer = sppm::render::Renderer::new(&ctx, &scene, s.clone()).unwrap();
            renderer
                .render(Some(iterations), None, |_| Ok(false))
                .unwrap();
            bits(&renderer.resolve().unwrap())
        };
        // Every iteration after the first in stages (the photon pass in one part: it is short).
        let checks = std::cell::Cell::new(0u32);
        let mut renderer = sppm::render::Renderer::new(&ctx, &scene, s.clone()).unwrap();
        renderer.abandon_iterations_when(
            || {
                checks.set(checks.get() + 1);
                false
            },
            std::time::Duration::ZERO,
        );
        renderer.render(Some(5), None, |_| Ok(false)).unwrap();
        assert!(
            checks.get() >= 4 * 4,
            "{mode:?}: {} stage checks",
            checks.get()
        );
        assert!(
            bits(&renderer.resolve().unwrap()) == whole(5),
            "{mode:?}: staged bits"
        );
        // A stop at the third stage check of iteration 3 (stages: visible points, photons,
        // grid, gather): the render returns with 2 iterations, as if it had stopped there.
        let checks = std::cell::Cell::new(0u32);
        let mut renderer = sppm::render::Renderer::new(&ctx, &scene, s.clone()).unwrap();
        renderer.abandon_iterations_when(
            || {
                checks.set(checks.get() + 1);
                checks.get() > 4 + 2
            },
            std::time::Duration::ZERO,
        );
        renderer.render(Some(5), None, |_| Ok(false)).unwrap();
        assert_eq!(renderer.stats.iterations, 2, "{mode:?}");
        assert!(
            bits(&renderer.resolve().unwrap()) == whole(2),
            "{mode:?}: abandoned state"
        );
    }
    assert_no_validation_messages(&ctx);
}

/// tools/setup.sh installs the Khronos validation layer, so under CI every device test above
/// really runs validated (their zero-message assertions are not vacuous).
#[test]
fn validation_layer_is_active_in_ci() {
    let Some(ctx) = device() else { return };
    if std::env::var("CI").is_ok_and(|v| v == "true") {
        assert!(
            ctx.validation_enabled,
            "CI=true but VK_LAYER_KHRONOS_validation is not active"
        );
    }
    eprintln!("validation layer active: {}", ctx.validation_enabled);
}

/// Mirror and glass spheres (specular camera paths, refraction scaling, caustic photons) against
/// Mitsuba at 64x64; the caustic under the glass sphere (the 16 brightest floor pixels of the
/// reference's bottom rows) within 10% in mean.
#[test]
fn cornell_spheres_matches_the_reference_including_the_caustic() {
    let Some(ctx) = device() else { return };
    let scene = load("cornell-spheres");
    let reference = reference("cornell-spheres", "reference.exr", 64, 64);
    let out = render(&ctx, &scene, settings(64, 64, 50_000), 256);
    assert_finite(&out.image);
    let m = metrics(&out.image, &reference);
    let value = |p: [f32; 3]| (p[0] + p[1] + p[2]) as f64 / 3.0;
    let mut floor: Vec<(f64, u32, u32)> = (52..64)
        .flat_map(|y| (0..64).map(move |x| (x, y)))
        .map(|(x, y)| (value(reference.get(x, y)), x, y))
        .collect();
    floor.sort_by(|a, b| b.0.total_cmp(&a.0));
    let caustic = &floor[..16];
    let reference_mean = caustic.iter().map(|c| c.0).sum::<f64>() / 16.0;
    let image_mean = caustic
        .iter()
        .map(|c| value(out.image.get(c.1, c.2)))
        .sum::<f64>()
        / 16.0;
    let ratio = image_mean / reference_mean;
    eprintln!(
        "cornell-spheres relative RMSE {:.4}; caustic mean {image_mean:.4} vs {reference_mean:.4}",
        m.rel_rmse
    );
    assert!(m.rel_rmse <= 0.06, "relative RMSE {:.4} > 6%", m.rel_rmse);
    assert!(
        (ratio - 1.0).abs() <= 0.10,
        "caustic mean is {ratio:.3}x the reference's"
    );
    assert_no_validation_messages(&ctx);
}

/// The photon pass's section-clock build (`sppm bench`'s section shares): the same image bit
/// for bit, and on a device with VK_KHR_shader_clock cycles in every section (cornell-spheres
/// emits, traces, shades and stores photons); elsewhere the setting is ignored and nothing is
/// counted.
#[test]
fn section_clocks_leave_the_image_alone_and_time_every_section() {
    let Some(ctx) = device() else { return };
    let scene = load("cornell-spheres");
    let run = |section_clocks: bool| {
        let settings = sppm::render::RenderSettings {
            section_clocks,
            ..settings(32, 32, 4096)
        };
        let mut renderer = Renderer::new(&ctx, &scene, settings).expect("renderer");
        renderer
            .render(Some(3), None, |_| Ok(false))
            .expect("render");
        let cycles = renderer.stats.photon_section_cycles;
        (
            image_bits(&renderer.resolve().expect("resolve").image),
            cycles,
        )
    };
    let (plain, no_cycles) = run(false);
    let (clocked, cycles) = run(true);
    assert!(plain == clocked, "the section clocks changed the image");
    assert_eq!(no_cycles, [0; 4], "cycles counted without section clocks");
    if ctx.info.subgroup_clock {
        assert!(
            cycles.iter().all(|&c| c > 0),
            "a section without cycles: {cycles:?}"
        );
    } else {
        assert_eq!(
            cycles, [0; 4],
            "cycles counted on a device without a shader clock"
        );
    }
    assert_no_validation_messages(&ctx);
}
