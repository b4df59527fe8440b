//! `sppm render`: a render to EXR (PNG, report, checkpoint, profile) with its stop criteria.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};

use sppm::convergence;
use sppm::gpu::GpuContext;
use sppm::output::{
    read_reference, write_exr, write_png, Checkpoint, Image, LogSchedule, Report, ReportSample,
};
use sppm::render::plan::distribution_effects;
use sppm::render::{
    state_settings, Mode, RenderError, RenderOutput, RenderSettings, Renderer, SettingsError,
};
use sppm::scene::{Scene, AUTO_CAMERA_RULE};

use super::common_args::{check_output_folders, join_ranks, local_rank};
use super::signals::StopSignals;
use super::{
    device_selectors, open_device, open_devices, settings_from, CliError, CliResult, CommonArgs,
    Interrupted,
};

#[derive(Args)]
pub(crate) struct RenderArgs {
    pub(crate) scene: PathBuf,
    /// Output EXR path.
    #[arg(short, long)]
    pub(crate) output: PathBuf,
    /// Write a Chrome trace-event JSON (Perfetto, chrome://tracing) of every pass of every
    /// iteration (GPU timestamps) and the host's submissions and resolves.
    #[arg(long)]
    pub(crate) profile: Option<PathBuf>,
    /// Number of iterations (each: one camera pass and one photon pass); a cap with --time
    /// or --target-error.
    #[arg(long)]
    pub(crate) iterations: Option<u32>,
    /// Render for at most this many seconds.
    #[arg(long)]
    pub(crate) time: Option<f64>,
    /// Also write a tone-mapped sRGB PNG preview here.
    #[arg(long)]
    pub(crate) png: Option<PathBuf>,
    /// Exposure of the PNG preview in stops.
    #[arg(long, default_value_t = 0.0)]
    pub(crate) exposure: f32,
    /// Estimate the error (Hachisuka, Jarosz & Jensen 2010) and write its EXR layers
    /// (implied by --target-error and --report).
    #[arg(long)]
    pub(crate) error: bool,
    /// Stop once the estimated error bound (radiance, channel mean) is at most this for
    /// --fraction of the pixels; --iterations and --time stay caps.
    #[arg(long)]
    pub(crate) target_error: Option<f32>,
    /// Fraction of pixels that must be under --target-error.
    #[arg(long, default_value_t = 1.0)]
    pub(crate) fraction: f64,
    /// Bound threshold of the bounded-pixels picture and the summaries (default: --target-error).
    #[arg(long)]
    pub(crate) threshold: Option<f32>,
    /// Write the bounded-pixels picture (pixels over the threshold in red) here.
    #[arg(long)]
    pub(crate) bounded_png: Option<PathBuf>,
    /// Log error against run time to this .json or .csv file.
    #[arg(long)]
    pub(crate) report: Option<PathBuf>,
    /// Reference image: the report then holds the actual error too.
    #[arg(long)]
    pub(crate) reference: Option<PathBuf>,
    /// Legend label of the report (default: the output file name).
    #[arg(long)]
    pub(crate) label: Option<String>,
    /// Write the render state here every --checkpoint-every seconds and at the end (a signal's
    /// end too), atomically; --resume continues from it with the same bits.
    #[arg(long)]
    pub(crate) checkpoint: Option<PathBuf>,
    /// Wall-clock seconds between checkpoints (fractions allowed).
    #[arg(long, default_value_t = 300.0)]
    pub(crate) checkpoint_every: f64,
    /// An iteration that took longer than this many seconds makes the next run in stages (of
    /// about 0.5 s), so that SIGINT or SIGTERM stops the render between two of them instead of
    /// at the iteration's end.
    #[arg(long, default_value_t = 2.0)]
    pub(crate) stage_iterations_over: f64,
    /// Continue from a --checkpoint file, with the settings it was rendered with; --iterations
    /// and --time count its part too.
    #[arg(long)]
    pub(crate) resume: Option<PathBuf>,
    #[command(flatten)]
    pub(crate) common: CommonArgs,
}

/// Test-only: milliseconds to sleep halfway through every checkpoint write, so that the crash
/// tests can kill the process there (tests/long_renders_device.rs).
pub(crate) const CHECKPOINT_PAUSE_VARIABLE: &str = "SPPM_TEST_CHECKPOINT_PAUSE_MS";

pub(crate) fn layer_image(width: u32, height: u32, values: impl Iterator<Item = f32>) -> Image {
    let mut image = Image::new(width, height);
    for (p, v) in image.pixels.iter_mut().zip(values) {
        *p = [v; 3];
    }
    image
}

/// The EXR layers of a render's output: radius, photon count and, with the error estimate,
/// its bound, bias, noise and their ratio.
pub(crate) fn output_layers(out: &RenderOutput) -> Vec<(&'static str, Image)> {
    let (width, height) = (out.image.width, out.image.height);
    let layer = |values: &mut dyn Iterator<Item = f32>| layer_image(width, height, values);
    let mut layers = vec![
        ("radius", layer(&mut out.radius.iter().copied())),
        (
            "photon_count",
            layer(&mut out.photon_count.iter().map(|c| *c as f32)),
        ),
    ];
    if let Some(e) = &out.error {
        layers.push(("error_bound", layer(&mut e.bound.iter().copied())));
        layers.push(("bias", layer(&mut e.bias.iter().copied())));
        layers.push(("noise", layer(&mut e.noise.iter().copied())));
        // noise / |bias|, capped so that a zero bias stays finite.
        let ratio = e
            .noise
            .iter()
            .zip(&e.bias)
            .map(|(n, b)| (n / b.abs().max(1e-30)).min(1e30));
        layers.push(("noise_bias_ratio", layer(&mut ratio.into_iter())));
    }
    layers
}

pub(crate) fn save(
    args: &RenderArgs,
    ctx: &GpuContext,
    renderer: &Renderer,
    out: &RenderOutput,
) -> CliResult {
    let s = &renderer.settings;
    let layers = output_layers(out);
    let st = &renderer.stats;
    let metadata = [
        ("scene", args.scene.display().to_string()),
        ("iterations", st.iterations.to_string()),
        ("photons", st.photons_emitted.to_string()),
        ("photonsPerIteration", s.photons_per_iteration.to_string()),
        ("seed", s.seed.to_string()),
        ("alpha", s.effective_alpha().to_string()),
        ("mode", format!("{:?}", s.mode).to_lowercase()),
        ("hitPointsPerPixel", s.hit_points_per_pixel().to_string()),
        ("kernel", format!("{:?}", s.kernel)),
        ("confidence", s.confidence.to_string()),
        ("variancePooling", s.variance_pooling.to_string()),
        ("minPasses", s.min_bounded_passes.to_string()),
        ("device", renderer.device_label()),
        ("driver", ctx.info.driver.clone()),
        ("renderSeconds", format!("{:.3}", st.elapsed.as_secs_f64())),
    ];
    let layer_refs: Vec<(&str, &Image)> = layers.iter().map(|(n, i)| (*n, i)).collect();
    write_exr(&args.output, &out.image, &layer_refs, &metadata)?;
    if let Some(png) = &args.png {
        write_png(png, &out.image, args.exposure)?;
    }
    Ok(())
}

/// One report sample from the current estimate.
pub(crate) fn sample(
    renderer: &Renderer,
    out: &RenderOutput,
    reference: Option<&Image>,
    threshold: Option<f32>,
) -> Result<ReportSample, Box<dyn std::error::Error>> {
    let st = &renderer.stats;
    Ok(ReportSample {
        seconds: st.elapsed.as_secs_f64(),
        iteration: st.iterations,
        photons: st.photons_emitted,
        image_mean: Some(out.image.mean_all()),
        estimated_error: out
            .error
            .as_ref()
            .map(|e| convergence::summarize(e, threshold)),
        actual: match reference {
            Some(r) => Some(convergence::actual_error(&out.image, r)?),
            None => None,
        },
    })
}

/// The arguments checked before any work: output folders, numbers in range. Returns the
/// test-only pause inside checkpoint writes.
fn check_arguments(args: &RenderArgs) -> Result<Option<Duration>, Box<dyn std::error::Error>> {
    check_output_folders(
        std::iter::once(&args.output)
            .chain(&args.png)
            .chain(&args.bounded_png)
            .chain(&args.report)
            .chain(&args.profile)
            .chain(&args.checkpoint),
    )?;
    if !(args.checkpoint_every > 0.0 && args.checkpoint_every.is_finite()) {
        let problem = format!(
            "{} must be a positive number of seconds",
            args.checkpoint_every
        );
        return Err(CliError::flag("--checkpoint-every", problem).into());
    }
    if !(args.stage_iterations_over >= 0.0 && args.stage_iterations_over.is_finite()) {
        let problem = format!(
            "{} must be a number of seconds, 0 or more",
            args.stage_iterations_over
        );
        return Err(CliError::flag("--stage-iterations-over", problem).into());
    }
    if !(args.fraction > 0.0 && args.fraction <= 1.0) {
        return Err(
            CliError::flag("--fraction", format!("{} must be in (0, 1]", args.fraction)).into(),
        );
    }
    if let Some(e) = args.target_error {
        if !(e > 0.0 && e.is_finite()) {
            return Err(CliError::flag(
                "--target-error",
                format!("{e} must be a positive radiance"),
            )
            .into());
        }
    }
    if args.bounded_png.is_some() && args.threshold.or(args.target_error).is_none() {
        return Err(CliError::flag("--bounded-png", "needs --threshold or --target-error").into());
    }
    match std::env::var(CHECKPOINT_PAUSE_VARIABLE) {
        Ok(ms) => Ok(Some(Duration::from_millis(ms.parse().map_err(|_| {
            format!("{CHECKPOINT_PAUSE_VARIABLE}={ms} is not a number of milliseconds")
        })?))),
        Err(_) => Ok(None),
    }
}

/// The scene and the settings for it, with notes on what the scene lacks or the mode misses.
fn scene_and_settings(
    args: &RenderArgs,
) -> Result<(Scene, RenderSettings), Box<dyn std::error::Error>> {
    let scene = Scene::load_with(&args.scene, &args.common.load_options())?;
    let mut settings = settings_from(&args.common, &scene)?;
    if scene.camera.automatic && args.common.camera.is_none() {
        eprintln!(
            "note: {} has no camera; the automatic camera {AUTO_CAMERA_RULE}",
            args.scene.display()
        );
    }
    let effects = distribution_effects(&scene);
    if settings.mode == Mode::Ppm && !effects.is_empty() {
        eprintln!(
            "warning: --mode ppm in a scene with {}: its {} fixed hit points per pixel sample \
             them that many times only, and the image converges to those samples (--mode sppm \
             re-traces the camera paths every iteration)",
            effects.join(", "),
            settings.hit_points_per_pixel
        );
    }
    settings.error_estimate = args.error
        || args.target_error.is_some()
        || args.report.is_some()
        || args.bounded_png.is_some();
    Ok((scene, settings))
}

/// The `--resume` checkpoint, refused before the device is opened when it is of another scene
/// or other settings (or not whole).
fn checkpoint_to_resume(
    args: &RenderArgs,
    scene: &Scene,
    settings: &RenderSettings,
) -> Result<Option<Checkpoint>, Box<dyn std::error::Error>> {
    let Some(path) = &args.resume else {
        return Ok(None);
    };
    let checkpoint = Checkpoint::read(path)?;
    let this = state_settings(scene, settings);
    let source = scene.source.display().to_string();
    if let Some(why) = checkpoint.refusal(&source, &scene.content_hash, &this) {
        return Err(CliError::Resume {
            path: path.to_path_buf(),
            why,
        }
        .into());
    }
    Ok(Some(checkpoint))
}

/// Continues `renderer` from `checkpoint` (read from `path`), saying so.
fn resume(
    renderer: &mut Renderer,
    path: &Path,
    checkpoint: &Checkpoint,
    device: &str,
) -> CliResult {
    renderer
        .resume(checkpoint)
        .map_err(|error| CliError::ResumeFailed {
            path: path.to_path_buf(),
            error,
        })?;
    let saved = &checkpoint.header;
    if saved.device != device {
        eprintln!(
            "warning: {} was rendered on {}; on {device} the image is right but not the same bits",
            path.display(),
            saved.device,
        );
    }
    eprintln!(
        "resuming {}: {} iterations, {:.2} s rendered",
        path.display(),
        saved.totals.iterations,
        saved.totals.elapsed_seconds
    );
    Ok(())
}

/// What the render loop keeps between submissions: the progress bar, the report's samples,
/// whether the target error is reached, and the checkpoints written.
struct Progress<'a> {
    args: &'a RenderArgs,
    reference: Option<Image>,
    threshold: Option<f32>,
    signals: StopSignals,
    bar: ProgressBar,
    by_time: bool,
    schedule: LogSchedule,
    samples: Vec<ReportSample>,
    reached: bool,
    checkpoint_pause: Option<Duration>,
    last_checkpoint: Instant,
    /// Iterations in the checkpoint file as this run left it (the resumed one's until a write).
    saved: Option<u32>,
}

impl Progress<'_> {
    /// After every submission: the progress line, the report sample and target check when due,
    /// and a checkpoint every --checkpoint-every; true to stop.
    fn after_batch(&mut self, r: &Renderer) -> Result<bool, RenderError> {
        let args = self.args;
        let st = &r.stats;
        self.bar.set_position(if self.by_time {
            st.elapsed.as_millis() as u64
        } else {
            st.iterations as u64
        });
        let mut message = format!(
            "{} iterations, {:.3e} photons, {:.1} s",
            st.iterations,
            st.photons_emitted as f64,
            st.elapsed.as_secs_f64()
        );
        let log_now = args.report.is_some() && self.schedule.due(st.elapsed.as_secs_f64());
        if r.settings.error_estimate && (log_now || args.target_error.is_some()) {
            let out = r.resolve()?;
            if let Some(e) = &out.error {
                let summary = convergence::summarize(e, self.threshold);
                message += &format!(", error mean {:.3e}", summary.mean);
                if self.threshold.is_some() {
                    message += &format!(", {:.1}% bounded", 100.0 * summary.bounded_fraction);
                }
                if args.target_error.is_some()
                    && summary.bounded_fraction >= args.fraction
                    && st.iterations >= 2
                {
                    self.reached = true;
                }
            }
            if log_now {
                self.samples.push(
                    sample(r, &out, self.reference.as_ref(), self.threshold)
                        .map_err(|e| RenderError::Settings(SettingsError(e.to_string())))?,
                );
            }
        }
        self.bar.set_message(message);
        let stopping = self.reached || self.signals.received().is_some();
        // The last checkpoint is written after the loop.
        let due = self.last_checkpoint.elapsed().as_secs_f64() >= args.checkpoint_every;
        if !stopping && due {
            self.write_checkpoint(r)?;
        }
        Ok(stopping)
    }

    fn write_checkpoint(&mut self, r: &Renderer) -> Result<(), RenderError> {
        if let Some(path) = &self.args.checkpoint {
            r.checkpoint()?
                .write_with_pause(path, self.checkpoint_pause)?;
            self.saved = Some(r.stats.iterations);
            self.last_checkpoint = Instant::now();
        }
        Ok(())
    }

    /// A failure (a lost device, memory) says what the checkpoint still holds.
    fn with_checkpoint_note(&self, e: Box<dyn std::error::Error>) -> Box<dyn std::error::Error> {
        match (&self.args.checkpoint, self.saved) {
            (Some(path), Some(iterations)) => CliError::CheckpointIntact {
                error: e,
                path: path.clone(),
                iterations,
            }
            .into(),
            _ => e,
        }
    }
}

/// The devices of `--device`; one per rank on several machines: this rank's entry of the list,
/// by its place on its machine.
fn render_devices(
    common: &CommonArgs,
    ranked: bool,
) -> Result<Vec<GpuContext>, Box<dyn std::error::Error>> {
    if !ranked {
        return open_devices(common.device.as_deref(), common.validation);
    }
    let selectors = device_selectors(common.device.as_deref())?;
    let mine = &selectors[local_rank() % selectors.len()];
    Ok(vec![open_device(mine.as_deref(), common.validation)?])
}

/// `sppm render`, top to bottom: arguments, scene, devices (and ranks), resume, the render loop,
/// outputs. Long (about 85 lines) because it is that one sequence; each step is a call.
pub(crate) fn render(args: &RenderArgs) -> CliResult {
    let checkpoint_pause = check_arguments(args)?;
    let signals = StopSignals::install().map_err(CliError::SignalHandlers)?;
    let (scene, settings) = scene_and_settings(args)?;
    let reference = match &args.reference {
        Some(path) => Some(read_reference(path, settings.width, settings.height)?),
        None => None,
    };
    let resume_from = checkpoint_to_resume(args, &scene, &settings)?;
    let ranks = join_ranks()?;
    let contexts = render_devices(&args.common, ranks.is_some())?;
    let ctx = &contexts[0];
    let mut renderer = match ranks.as_deref() {
        Some(r) => Renderer::on_ranks(ctx, r, &scene, settings)?,
        None => Renderer::on_devices(&contexts, &scene, settings)?,
    };
    // On several machines rank 0 leads: it alone reports, writes checkpoints and outputs.
    let lead = ranks.as_ref().is_none_or(|r| r.rank() == 0);
    if let (Some(path), Some(checkpoint)) = (&args.resume, &resume_from) {
        resume(&mut renderer, path, checkpoint, &ctx.info.name)?;
    }
    if args.profile.is_some() {
        renderer.enable_profile();
    }
    // A signal abandons an iteration that takes longer than this instead of waiting for it.
    renderer.abandon_iterations_when(
        signals.check(),
        Duration::from_secs_f64(args.stage_iterations_over),
    );
    let time = args.time.map(Duration::from_secs_f64);
    let iterations = match (args.iterations, time, args.target_error) {
        (None, None, None) => Some(64),
        (n, _, _) => n,
    };
    let bar = match (iterations, time) {
        (Some(n), _) => ProgressBar::new(n as u64),
        (None, Some(t)) => ProgressBar::new(t.as_millis() as u64),
        _ => ProgressBar::new_spinner(),
    };
    bar.set_style(
        ProgressStyle::with_template("{bar:30} {msg}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let mut progress = Progress {
        args,
        reference,
        threshold: args.threshold.or(args.target_error),
        signals,
        bar,
        by_time: iterations.is_none(),
        schedule: LogSchedule::new(0.25, 1.25)?,
        samples: Vec::new(),
        reached: false,
        checkpoint_pause,
        last_checkpoint: Instant::now(),
        saved: resume_from
            .as_ref()
            .filter(|_| args.checkpoint.is_some() && args.checkpoint == args.resume)
            .map(|c| c.header.totals.iterations),
    };
    if !lead {
        progress.bar = ProgressBar::hidden();
        renderer.render(iterations, time, |_| Ok(false))?;
        return match progress.signals.received() {
            Some(signal) => Err(Interrupted(signal).into()),
            None => Ok(()),
        };
    }
    let rendered = renderer.render(iterations, time, |r| progress.after_batch(r));
    progress.bar.finish();
    rendered.map_err(|e| progress.with_checkpoint_note(e.into()))?;
    let out = renderer
        .resolve()
        .map_err(|e| progress.with_checkpoint_note(e.into()))?;
    save(args, ctx, &renderer, &out).map_err(|e| progress.with_checkpoint_note(e))?;
    progress
        .write_checkpoint(&renderer)
        .map_err(|e| progress.with_checkpoint_note(e.into()))?;
    write_other_outputs(&progress, &renderer, &out)?;
    print_summary(&progress, &renderer);
    if let Some(signal) = progress.signals.received() {
        let stop = Interrupted(signal);
        eprintln!(
            "sppm: {stop} after {} iterations; every output asked for is written",
            renderer.stats.iterations
        );
        return Err(stop.into());
    }
    Ok(())
}

/// The profile trace, the bounded-pixels picture and the report, where asked for.
fn write_other_outputs(progress: &Progress, renderer: &Renderer, out: &RenderOutput) -> CliResult {
    let args = progress.args;
    if let (Some(path), Some(trace)) = (&args.profile, renderer.profile_trace()) {
        trace.write(path)?;
    }
    if let (Some(path), Some(t), Some(e)) = (&args.bounded_png, progress.threshold, &out.error) {
        write_png(
            path,
            &convergence::bounded_pixels_image(&out.image, e, t),
            args.exposure,
        )?;
    }
    let Some(path) = &args.report else {
        return Ok(());
    };
    let mut samples = progress.samples.clone();
    samples.push(sample(
        renderer,
        out,
        progress.reference.as_ref(),
        progress.threshold,
    )?);
    let s = &renderer.settings;
    let report = Report {
        label: args
            .label
            .clone()
            .unwrap_or_else(|| args.output.display().to_string()),
        scene: args.scene.display().to_string(),
        device: renderer.device_label(),
        settings: vec![
            ("alpha".into(), s.effective_alpha().to_string()),
            ("mode".into(), format!("{:?}", s.mode).to_lowercase()),
            (
                "photonsPerIteration".into(),
                s.photons_per_iteration.to_string(),
            ),
            ("confidence".into(), s.confidence.to_string()),
            ("kernel".into(), format!("{:?}", s.kernel)),
            ("seed".into(), s.seed.to_string()),
        ],
        samples,
    };
    report.write(path)?;
    Ok(())
}

/// What the render did: the target error, paths the depth limit cut, what was written.
fn print_summary(progress: &Progress, renderer: &Renderer) {
    let args = progress.args;
    if let Some(target) = args.target_error {
        let status = if progress.reached {
            "reached"
        } else {
            "not reached before the cap"
        };
        eprintln!(
            "target error {target} for {:.0}% of pixels: {status}",
            100.0 * args.fraction
        );
    }
    let (st, s) = (&renderer.stats, &renderer.settings);
    if st.camera_paths_cut > 0 || st.photon_paths_cut > 0 {
        let samples = st.iterations as f64 * s.width as f64 * s.height as f64;
        eprintln!(
            "--max-depth {} cut {} camera paths (no visible point: {:.3}% of pixel samples) and {} \
             photon paths ({:.3}% of the emitted energy)",
            s.max_depth,
            st.camera_paths_cut,
            100.0 * st.camera_paths_cut as f64 / samples.max(1.0),
            st.photon_paths_cut,
            100.0 * st.photon_energy_cut()
        );
    }
    eprintln!(
        "wrote {} ({}x{}, {} iterations, {:.3e} photon paths, {:.2} s on {})",
        args.output.display(),
        s.width,
        s.height,
        st.iterations,
        st.photons_emitted as f64,
        st.elapsed.as_secs_f64(),
        renderer.device_label()
    );
    if let Some(line) = super::bench::device_split_summary(renderer) {
        eprintln!("{line}");
    }
}
