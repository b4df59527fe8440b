//! `sppm bench`: throughput, per-pass times, feature and grid-level ratios, long runs.

use std::path::{Path, PathBuf};
use std::time::Instant;

use clap::Args;

use super::{open_devices, CliError, CliResult, ModeArg};
use sppm::gpu::GpuContext;
use sppm::interface::PHOTON_SECTION_NAMES;
use sppm::output::{compare, read_reference};
use sppm::render::plan::{feature_spec_ids, spec_constant_names};
use sppm::render::{RenderPlan, RenderSettings, RenderStats, Renderer};
use sppm::scene::Scene;

#[derive(Args)]
pub(crate) struct BenchArgs {
    /// Scenes to measure.
    #[arg(default_values_t = ["scenes/cornell/scene.gltf".to_string(), "scenes/cornell-spheres/scene.gltf".to_string()])]
    pub(crate) scenes: Vec<String>,
    /// Image side in pixels.
    #[arg(long, default_value_t = 256)]
    pub(crate) size: u32,
    /// Timed iterations per scene (after one warm-up iteration).
    #[arg(long, default_value_t = 16)]
    pub(crate) iterations: u32,
    /// Photon paths per iteration.
    #[arg(long, default_value_t = 1 << 19)]
    pub(crate) photons: u32,
    /// Vulkan device: index or name substring; a list (`0,1`) or `all` splits the render.
    #[arg(long)]
    pub(crate) device: Option<String>,
    /// Invocations per workgroup (a 4096^2 image needs 512 on a device of 65535 workgroups).
    #[arg(long, default_value_t = RenderSettings::default().workgroup_size)]
    pub(crate) workgroup_size: u32,
    /// Photon paths each photon-pass invocation traces in turn; 0: by the device's kind.
    #[arg(long, default_value_t = 0)]
    pub(crate) photon_paths_per_invocation: u32,
    /// Algorithm measured.
    #[arg(long, value_enum, default_value_t = ModeArg::Sppm)]
    pub(crate) mode: ModeArg,
    /// PPM: fixed hit points per pixel.
    #[arg(long, default_value_t = 4)]
    pub(crate) hit_points_per_pixel: u32,
    /// Keep the error-estimation statistics.
    #[arg(long)]
    pub(crate) error: bool,
    /// Also time the variant with every SPEC_HAS_* feature switch on, interleaved with the
    /// specialized one, and print the ratio of their median times per iteration.
    #[arg(long)]
    pub(crate) all_features: bool,
    /// Also time the photon grid with one level of cells above R_max, interleaved with the
    /// default levels (one per two float exponents of the radii), and print the ratio and the grid
    /// entries scanned per photon path.
    #[arg(long, conflicts_with = "all_features")]
    pub(crate) one_grid_level: bool,
    /// With --all-features or --one-grid-level: timed runs of --iterations each, per variant.
    #[arg(long, default_value_t = 5)]
    pub(crate) runs: u32,
    /// Instead of throughput: one long run of --iterations on the first scene (the stability
    /// case of tests/stress_device.rs scaled up), printing at every power of ten the error against the
    /// scene's reference.exr, the smallest radius and the largest photon count. E.g.
    /// `sppm bench scenes/cornell/scene.gltf --long-run --size 16 --photons 256 --iterations 1000000`.
    #[arg(long)]
    pub(crate) long_run: bool,
    /// Write a Chrome trace-event JSON of the timed iterations (as `render --profile`).
    #[arg(long)]
    pub(crate) profile: Option<PathBuf>,
    /// Skip the photon pass's section shares (by default, on a device with VK_KHR_shader_clock,
    /// a few more iterations after the timed ones run its section-clock build, which reads the
    /// subgroup clock at every section and is slower, to print each section's share).
    #[arg(long)]
    pub(crate) no_section_clocks: bool,
}

pub(crate) fn median(values: &mut [f64]) -> f64 {
    if values.is_empty() {
        return 0.0;
    }
    values.sort_by(|a, b| a.total_cmp(b));
    let n = values.len();
    if n % 2 == 1 {
        values[n / 2]
    } else {
        0.5 * (values[n / 2 - 1] + values[n / 2])
    }
}

pub(crate) fn bench(args: &BenchArgs) -> CliResult {
    if args.profile.is_some() && args.scenes.len() != 1 {
        return Err(CliError::flag("--profile", "traces one scene: give exactly one").into());
    }
    let contexts = open_devices(args.device.as_deref(), false)?;
    let ctx = &contexts[0];
    if contexts.len() > 1 && (args.long_run || args.all_features || args.one_grid_level) {
        return Err(CliError::flag(
            "--device",
            "lists several devices, and --long-run, --all-features and --one-grid-level run on one",
        )
        .into());
    }
    for c in &contexts {
        println!("device: {} ({})", c.info.name, c.info.driver);
    }
    for path in &args.scenes {
        let scene = Scene::load(Path::new(path), None)?;
        let settings = RenderSettings {
            width: args.size,
            height: args.size,
            photons_per_iteration: args.photons,
            mode: args.mode.mode(&scene),
            hit_points_per_pixel: args.hit_points_per_pixel,
            error_estimate: args.error,
            workgroup_size: args.workgroup_size,
            photon_paths_per_invocation: (args.photon_paths_per_invocation != 0)
                .then_some(args.photon_paths_per_invocation),
            ..RenderSettings::default()
        };
        if args.long_run {
            return bench_long_run(ctx, path, &scene, settings, args.iterations);
        }
        if args.all_features {
            bench_all_features(ctx, path, &scene, settings, args)?;
            continue;
        }
        if args.one_grid_level {
            bench_grid_levels(ctx, path, &scene, settings, args)?;
            continue;
        }
        let mut renderer = Renderer::on_devices(&contexts, &scene, settings.clone())?;
        renderer.render(Some(1), None, |_| Ok(false))?; // warm-up: pipeline compilation, first touch
        if args.profile.is_some() {
            renderer.enable_profile();
        }
        let warm = renderer.stats.clone();
        let start = Instant::now();
        renderer.render(Some(1 + args.iterations), None, |_| Ok(false))?;
        let wall = start.elapsed().as_secs_f64();
        print_throughput(path, args, &warm, &renderer.stats, wall);
        print_pass_medians(&renderer.stats, args.iterations);
        if let Some(line) = device_split_summary(&renderer) {
            println!("  {line}");
        }
        // Every buffer is allocated up front at its largest size, so this is the peak.
        let (allocated, blocks) = ctx.memory_in_use();
        println!(
            "  peak device memory: {:.2} MiB in buffers ({:.0} MiB of allocator blocks)",
            allocated as f64 / 1048576.0,
            blocks as f64 / 1048576.0
        );
        if let (Some(path), Some(trace)) = (&args.profile, renderer.profile_trace()) {
            trace.write(path)?;
            println!("  profile trace: {}", path.display());
        }
        drop(renderer);
        if !args.no_section_clocks {
            println!("  {}", photon_sections(&contexts, &scene, settings)?);
        }
    }
    Ok(())
}

/// On several devices: each one's share of the last iteration's photon paths and its busy
/// time, and the exchange's bytes and median time per iteration.
pub(crate) fn device_split_summary(renderer: &Renderer) -> Option<String> {
    let mut cost = renderer.exchange_cost()?;
    let shares: Vec<String> = renderer
        .device_shares()
        .iter()
        .map(|d| {
            format!(
                "{} {:.1}% of the photon paths (busy {:.1} ms)",
                d.device,
                100.0 * d.photon_fraction,
                1e3 * d.busy_seconds
            )
        })
        .collect();
    Some(format!(
        "devices (last iteration): {}; exchange per iteration: {:.2} MiB, median {:.2} ms",
        shares.join(", "),
        cost.bytes_per_iteration as f64 / 1048576.0,
        median(&mut cost.ms)
    ))
}

/// Paths, rays and work counters per second and per path, measured from `warm` to `st` in
/// `wall` seconds.
fn print_throughput(path: &str, args: &BenchArgs, warm: &RenderStats, st: &RenderStats, wall: f64) {
    let photons = (st.photons_emitted - warm.photons_emitted) as f64;
    let camera = (args.iterations as u64 * (args.size * args.size) as u64) as f64;
    let rays = ((st.camera_rays + st.photon_rays) - (warm.camera_rays + warm.photon_rays)) as f64;
    println!(
        "\n{path}: {}x{}, {} iterations x {} photon paths",
        args.size, args.size, args.iterations, args.photons
    );
    println!(
        "  photon paths/s: {:.3} M (end to end, wall clock)",
        photons / wall / 1e6
    );
    println!("  camera paths/s: {:.3} M", camera / wall / 1e6);
    println!(
        "  rays/s:         {:.3} M (camera, shadow and photon rays)",
        rays / wall / 1e6
    );
    println!(
        "  iteration:      {:.1} ms (wall clock mean)",
        wall * 1e3 / args.iterations as f64
    );
    // Work counters (Counters in lib/interface.glsl), per photon path.
    println!(
        "  per photon path: {:.2} photon rays, {:.2} grid entries written, {:.1} scanned by the gather",
        (st.photon_rays - warm.photon_rays) as f64 / photons.max(1.0),
        (st.grid_entries - warm.grid_entries) as f64 / photons.max(1.0),
        (st.grid_entries_scanned - warm.grid_entries_scanned) as f64 / photons.max(1.0)
    );
    println!(
        "  per hit point: {:.2} camera rays",
        (st.camera_rays - warm.camera_rays) as f64 / camera.max(1.0)
    );
    println!(
        "  per invocation: {} photon paths (photon pass), {} camera paths (camera pass)",
        st.photon_paths_per_invocation, st.camera_paths_per_invocation
    );
}

/// Iterations the section-clock build runs after its warm-up (the shares vary by well under a
/// percentage point between runs of the bundled scenes).
const SECTION_CLOCK_ITERATIONS: u32 = 2;

/// The shares of the photon pass's subgroup clock cycles by section (a render of `settings`
/// with `RenderSettings::section_clocks`, apart from the timed one: the clocks slow the pass),
/// or why there are none.
fn photon_sections(
    contexts: &[GpuContext],
    scene: &Scene,
    settings: RenderSettings,
) -> Result<String, Box<dyn std::error::Error>> {
    if !contexts.iter().all(|c| c.info.subgroup_clock) {
        return Ok(
            "photon_pass sections: no shader clock (VK_KHR_shader_clock) on this device".into(),
        );
    }
    let settings = RenderSettings {
        section_clocks: true,
        ..settings
    };
    let mut renderer = Renderer::on_devices(contexts, scene, settings)?;
    renderer.render(Some(1), None, |_| Ok(false))?;
    let warm = renderer.stats.photon_section_cycles;
    renderer.render(Some(1 + SECTION_CLOCK_ITERATIONS), None, |_| Ok(false))?;
    let cycles: Vec<u64> = renderer
        .stats
        .photon_section_cycles
        .iter()
        .zip(&warm)
        .map(|(total, before)| total.saturating_sub(*before))
        .collect();
    let sum: u64 = cycles.iter().sum();
    let shares: Vec<String> = PHOTON_SECTION_NAMES
        .iter()
        .zip(&cycles)
        .map(|(name, c)| format!("{name} {:.1}%", 100.0 * *c as f64 / sum.max(1) as f64))
        .collect();
    Ok(format!(
        "photon_pass sections (subgroup clock cycles over its invocations, {SECTION_CLOCK_ITERATIONS} more iterations): {}",
        shares.join(", ")
    ))
}

/// Each pass's median GPU time per iteration over the timed iterations, and its share.
fn print_pass_medians(st: &RenderStats, iterations: u32) {
    let mut total = 0.0;
    let mut medians = Vec::new();
    for (label, values) in &st.pass_ms {
        // Drop the warm-up iteration's sample(s).
        let mut v: Vec<f64> =
            values
                .iter()
                .skip(values.len().saturating_sub(
                    iterations as usize * if *label == "grid_scan" { 3 } else { 1 },
                ))
                .copied()
                .collect();
        let m = median(&mut v);
        let per_iteration = if *label == "grid_scan" { 3.0 * m } else { m };
        total += per_iteration;
        medians.push((label, per_iteration));
    }
    for (label, ms) in medians {
        println!(
            "  {label:<13} {ms:9.3} ms median ({:4.1}%)",
            100.0 * ms / total.max(1e-9)
        );
    }
}

/// A long run (DESIGN.md §7 stability cases): at 10, 100, ... iterations, the relative RMSE
/// against the scene's reference.exr (when there is one), the smallest radius, the largest raw
/// photon count and the non-finite pixels, so that the radius, counts and error can be watched
/// over 10^6 iterations.
pub(crate) fn bench_long_run(
    ctx: &GpuContext,
    path: &str,
    scene: &Scene,
    settings: RenderSettings,
    iterations: u32,
) -> CliResult {
    let reference_path = Path::new(path).with_file_name("reference.exr");
    let reference = match reference_path.exists() {
        true => Some(read_reference(
            &reference_path,
            settings.width,
            settings.height,
        )?),
        false => None,
    };
    println!(
        "\n{path}: long run, {}x{}, {} photon paths per iteration",
        settings.width, settings.height, settings.photons_per_iteration
    );
    println!("  iterations  seconds  rel. RMSE  min radius  max photon count  non-finite");
    let mut renderer = Renderer::new(ctx, scene, settings)?;
    let mut checkpoint = 10u32;
    loop {
        let target = checkpoint.min(iterations);
        renderer.render(Some(target), None, |_| Ok(false))?;
        let out = renderer.resolve()?;
        let error = match &reference {
            Some(r) => format!("{:9.5}", compare(&out.image, r)?.rel_rmse),
            None => "        -".into(),
        };
        let min_radius = out
            .radius
            .iter()
            .copied()
            .filter(|r| *r > 0.0)
            .fold(f32::INFINITY, f32::min);
        println!(
            "  {target:>10}  {:7.1}  {error}  {min_radius:10.3e}  {:16}  {}",
            renderer.stats.elapsed.as_secs_f64(),
            out.photon_count.iter().max().copied().unwrap_or(0),
            out.image.non_finite_count()
        );
        if target == iterations {
            return Ok(());
        }
        checkpoint = checkpoint.saturating_mul(10);
    }
}

/// Time per iteration of the specialized variant against the one with every `SPEC_HAS_*`
/// feature switch on (DESIGN.md §4): `runs` timed runs of `iterations` each per variant,
/// interleaved so that drifts in machine load hit both alike; medians compared.
pub(crate) fn bench_all_features(
    ctx: &GpuContext,
    path: &str,
    scene: &Scene,
    settings: RenderSettings,
    args: &BenchArgs,
) -> CliResult {
    let specialized = RenderPlan::new(scene, &settings).specialization();
    let all = RenderSettings {
        all_features: true,
        ..settings.clone()
    };
    let names = spec_constant_names();
    let name = |id: u32| {
        names
            .iter()
            .find(|(_, i)| *i == id)
            .map_or("?", |(n, _)| *n)
    };
    let forced: Vec<String> = RenderPlan::new(scene, &all)
        .specialization()
        .iter()
        .zip(&specialized)
        .filter(|(a, s)| a != s)
        .map(|((id, value), (_, was))| format!("{} {was} -> {value}", name(*id)))
        .collect();
    let features: Vec<&str> = feature_spec_ids().into_iter().map(name).collect();
    println!(
        "\n{path}: {}x{}, {:?}, {} photon paths, error estimation {}; {} runs x {} iterations per variant, interleaved",
        args.size,
        args.size,
        settings.mode,
        args.photons,
        if args.error { "on" } else { "off" },
        args.runs,
        args.iterations
    );
    println!(
        "  feature switches: {}; forced on: {}",
        features.join(", "),
        if forced.is_empty() {
            "none (the scene needs them all)".to_string()
        } else {
            forced.join(", ")
        }
    );
    let medians = bench_interleaved(
        ctx,
        scene,
        [("specialized", settings), ("all features", all)],
        args,
    )?;
    println!(
        "  specialized / all features: {:.3} (time per iteration)",
        medians[0] / medians[1].max(1e-12)
    );
    Ok(())
}

/// The photon grid's levels (one per two float exponents of the radii) against one level of cells
/// above R_max: time per iteration, interleaved, and the grid entries the gathers read per
/// photon path.
pub(crate) fn bench_grid_levels(
    ctx: &GpuContext,
    path: &str,
    scene: &Scene,
    settings: RenderSettings,
    args: &BenchArgs,
) -> CliResult {
    println!(
        "\n{path}: {}x{}, {:?}, {} photon paths; {} runs x {} iterations per variant, interleaved",
        args.size, args.size, settings.mode, args.photons, args.runs, args.iterations
    );
    let one = RenderSettings {
        grid_levels: 1,
        ..settings.clone()
    };
    let levels = format!("{} levels", settings.grid_levels);
    let medians = bench_interleaved(
        ctx,
        scene,
        [(levels.as_str(), settings), ("one level", one)],
        args,
    )?;
    println!(
        "  {levels} / one level: {:.3} (time per iteration)",
        medians[0] / medians[1].max(1e-12)
    );
    Ok(())
}

/// `runs` timed runs of `iterations` each per variant, interleaved so that drifts in machine
/// load hit both alike; prints and returns each variant's median time per iteration (ms).
pub(crate) fn bench_interleaved(
    ctx: &GpuContext,
    scene: &Scene,
    variants: [(&str, RenderSettings); 2],
    args: &BenchArgs,
) -> Result<Vec<f64>, Box<dyn std::error::Error>> {
    let mut runs = Vec::new();
    for (name, settings) in variants {
        let mut renderer = Renderer::new(ctx, scene, settings)?;
        renderer.render(Some(1), None, |_| Ok(false))?; // warm-up
        runs.push((name, renderer, Vec::new()));
    }
    for run in 0..args.runs.max(1) {
        // Alternate which variant goes first, so neither always follows the other.
        let order = if run % 2 == 0 { [0, 1] } else { [1, 0] };
        for i in order {
            let (_, renderer, times) = &mut runs[i];
            let target = renderer.stats.iterations + args.iterations;
            let start = Instant::now();
            renderer.render(Some(target), None, |_| Ok(false))?;
            times.push(start.elapsed().as_secs_f64() * 1e3 / args.iterations as f64);
        }
    }
    let mut medians = Vec::new();
    for (name, renderer, times) in runs.iter_mut() {
        let m = median(times);
        let st = &renderer.stats;
        println!(
            "  {name:<13} {m:9.2} ms per iteration (median; runs {times:.1?}); {:.1} grid entries scanned per photon path",
            st.grid_entries_scanned as f64 / st.photons_emitted.max(1) as f64
        );
        medians.push(m);
    }
    Ok(medians)
}
