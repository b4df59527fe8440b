//! Arguments that render, info and bench share, the settings and scene options they give, and
//! the devices (and MPI ranks) they name.

use std::path::{Path, PathBuf};

use clap::{Args, ValueEnum};

use sppm::gpu::{GpuContext, GpuError, Validation};

use super::{CliError, CliResult};
use sppm::render::plan::distribution_effects;
use sppm::render::{DirectLighting, Mode, Ranks, RenderSettings};
use sppm::scene::{EnvironmentOverride, LoadOptions, Scene};
use sppm::stats::Kernel;

#[derive(Clone, Copy, ValueEnum)]
pub(crate) enum DirectArg {
    /// Next-event estimation with MIS at the visible point; photons at depth >= 1.
    Nee,
    /// Photons carry all light.
    Photons,
    /// NEE, unless no light can be sampled directly (every probe ray from the lights meets
    /// glass or a mirror first): then photons.
    Auto,
}

#[derive(Clone, Copy, ValueEnum)]
pub(crate) enum ModeArg {
    /// Stochastic progressive photon mapping: camera paths re-traced every iteration.
    Sppm,
    /// Progressive photon mapping: fixed hit points from one camera pass.
    Ppm,
    /// Classic photon mapping: alpha = 1, the radius never shrinks (the biased baseline).
    Pm,
    /// ppm when nothing in the scene needs a new camera path every iteration (no thin lens,
    /// motion, glossy surface or glass: `sppm info` says), else sppm.
    Auto,
}

impl ModeArg {
    pub(crate) fn mode(self, scene: &Scene) -> Mode {
        match self {
            ModeArg::Sppm => Mode::Sppm,
            ModeArg::Ppm => Mode::Ppm,
            ModeArg::Pm => Mode::Pm,
            ModeArg::Auto if distribution_effects(scene).is_empty() => Mode::Ppm,
            ModeArg::Auto => Mode::Sppm,
        }
    }
}

#[derive(Clone, Copy, ValueEnum)]
pub(crate) enum KernelArg {
    /// 1 / (pi R^2) inside the radius (the original papers).
    Box,
    /// 3 / (pi R^2) (1 - d^2/R^2)^2: smooth, as the error estimation framework assumes.
    Biweight,
}

#[derive(Args, Clone)]
pub(crate) struct CommonArgs {
    /// Image width in pixels (default: the scene's extras, else 512 scaled to the aspect ratio).
    #[arg(long)]
    pub(crate) width: Option<u32>,
    /// Image height in pixels.
    #[arg(long)]
    pub(crate) height: Option<u32>,
    /// Photon paths emitted per iteration [default: two per hit point (width x height, times
    /// --hit-points-per-pixel in PPM) up to 32768, and never fewer than one per hit point: the
    /// rule that gave the lowest equal-time error, docs/balance.md].
    #[arg(long)]
    pub(crate) photons: Option<u32>,
    /// Radius reduction parameter alpha in (0, 1] [default: 2/3; --mode pm: 1].
    #[arg(long)]
    pub(crate) alpha: Option<f32>,
    /// Initial radius in scene units (default: --radius-pixels pixel footprints at the visible point).
    #[arg(long)]
    pub(crate) radius: Option<f32>,
    /// Initial radius in pixel footprints at the visible point, where --radius is not given
    /// [default: 2].
    #[arg(long)]
    pub(crate) radius_pixels: Option<f32>,
    /// RNG seed: the same seed on the same device gives the same image.
    #[arg(long, default_value_t = RenderSettings::default().seed)]
    pub(crate) seed: u32,
    /// Longest camera or photon path, in vertices.
    #[arg(long, default_value_t = RenderSettings::default().max_depth)]
    pub(crate) max_depth: u32,
    /// How direct light is computed.
    #[arg(long, value_enum, default_value_t = DirectArg::Auto)]
    pub(crate) direct: DirectArg,
    /// Camera: a camera or camera-node name, a cameras[] index, or auto (frames the scene's
    /// bounding sphere; `sppm info` states the rule) [default: the first perspective camera of
    /// the default scene, else auto].
    #[arg(long)]
    pub(crate) camera: Option<String>,
    /// A sky replacing the scene's environment: a grey radiance (1), r,g,b, or an
    /// equirectangular .exr; for a scene without a light of its own.
    #[arg(long)]
    pub(crate) environment: Option<String>,
    /// Multiplier of --environment.
    #[arg(long, default_value_t = 1.0, requires = "environment")]
    pub(crate) environment_strength: f32,
    /// Vulkan device: index or name substring from `sppm devices`; a list (`0,1`) or `all`
    /// splits each iteration's photon paths across the devices (the same bits as one device
    /// when they are of one kind).
    #[arg(long)]
    pub(crate) device: Option<String>,
    /// Enable VK_LAYER_KHRONOS_validation (must be installed).
    #[arg(long)]
    pub(crate) validation: bool,
    /// Density estimation kernel.
    #[arg(long, value_enum, default_value_t = KernelArg::Box)]
    pub(crate) kernel: KernelArg,
    #[command(flatten)]
    pub(crate) bound: BoundArgs,
    /// Longest a dispatch of the camera, photon or gather pass may run, in milliseconds: longer
    /// passes run as several dispatches (a display watchdog resets long ones), with the same bits;
    /// 0: one dispatch per pass.
    #[arg(long, default_value_t = RenderSettings::default().max_dispatch_ms.unwrap_or(0.0))]
    pub(crate) max_dispatch_ms: f64,
    /// Invocations per workgroup of the per-pixel and per-photon passes (power of two).
    #[arg(long, default_value_t = RenderSettings::default().workgroup_size)]
    pub(crate) workgroup_size: u32,
    /// Photon paths each photon-pass invocation traces in turn (the same image for any count);
    /// 0: by the device's kind, 32 on a CPU device, 1 on a GPU.
    #[arg(long, default_value_t = 0)]
    pub(crate) photon_paths_per_invocation: u32,
    /// Algorithm: sppm (default), ppm (fixed hit points), pm (alpha 1, biased baseline) or auto
    /// (ppm where nothing needs distribution effects).
    #[arg(long, value_enum, default_value_t = ModeArg::Sppm)]
    pub(crate) mode: ModeArg,
    /// PPM: fixed hit points per pixel, stratified in the pixel (antialiasing) [default: 4].
    #[arg(long)]
    pub(crate) hit_points_per_pixel: Option<u32>,
}

/// How the error bound is computed from the statistics (render, info, merge).
#[derive(Args, Clone)]
pub(crate) struct BoundArgs {
    /// Confidence 1 - beta of the estimated noise bound.
    #[arg(long, default_value_t = RenderSettings::default().confidence)]
    pub(crate) confidence: f64,
    /// Window radius in pixels over which the noise variance of pixels whose camera paths cross
    /// glass is pooled (a rare branch a neighbour drew counts for the pixel too); 0: off.
    #[arg(long, default_value_t = RenderSettings::default().variance_pooling)]
    pub(crate) variance_pooling: u32,
    /// Passes a pixel needs before it counts as bounded (--target-error, --fraction, the
    /// bounded-pixels picture); pixels whose camera paths cross glass also need each Fresnel
    /// branch drawn once.
    #[arg(long, default_value_t = RenderSettings::default().min_bounded_passes)]
    pub(crate) min_passes: u32,
}

impl CommonArgs {
    /// What the command line adds to the scene: the camera choice and a sky.
    pub(crate) fn load_options(&self) -> LoadOptions {
        LoadOptions {
            camera: self.camera.clone(),
            environment: self.environment.as_ref().map(|value| EnvironmentOverride {
                value: value.clone(),
                strength: self.environment_strength,
            }),
        }
    }
}

pub(crate) fn settings_from(
    common: &CommonArgs,
    scene: &Scene,
) -> Result<RenderSettings, Box<dyn std::error::Error>> {
    let mode = common.mode.mode(scene);
    // Options that the mode would ignore are refused rather than silently dropped.
    match (mode, common.alpha) {
        (Mode::Pm, Some(alpha)) if alpha != 1.0 => {
            return Err(CliError::flag(
                "--alpha",
                format!("{alpha} contradicts --mode pm (alpha 1)"),
            )
            .into())
        }
        _ => {}
    }
    if mode != Mode::Ppm
        && common.hit_points_per_pixel.is_some()
        && !matches!(common.mode, ModeArg::Auto)
    {
        return Err(CliError::flag(
            "--hit-points-per-pixel",
            "applies to --mode ppm (or auto) only",
        )
        .into());
    }
    let defaults = RenderSettings::default();
    let (width, height) = scene.image_size(common.width, common.height);
    let mut settings = RenderSettings {
        width,
        height,
        photons_per_iteration: common.photons.unwrap_or(0),
        alpha: common.alpha.unwrap_or(defaults.alpha),
        initial_radius: common.radius,
        radius_pixels: common.radius_pixels.unwrap_or(defaults.radius_pixels),
        seed: common.seed,
        max_depth: common.max_depth,
        direct: match common.direct {
            DirectArg::Nee => DirectLighting::NextEvent,
            DirectArg::Photons => DirectLighting::Photons,
            DirectArg::Auto => DirectLighting::Auto,
        },
        workgroup_size: common.workgroup_size,
        photon_paths_per_invocation: (common.photon_paths_per_invocation != 0)
            .then_some(common.photon_paths_per_invocation),
        kernel: match common.kernel {
            KernelArg::Box => Kernel::Box,
            KernelArg::Biweight => Kernel::Biweight,
        },
        confidence: common.bound.confidence,
        variance_pooling: common.bound.variance_pooling,
        min_bounded_passes: common.bound.min_passes,
        mode,
        max_dispatch_ms: (common.max_dispatch_ms != 0.0).then_some(common.max_dispatch_ms),
        hit_points_per_pixel: common
            .hit_points_per_pixel
            .unwrap_or(defaults.hit_points_per_pixel),
        ..defaults
    };
    if common.photons.is_none() {
        settings.photons_per_iteration = settings.balanced_photons();
    }
    Ok(settings)
}

pub(crate) fn open_device(
    selector: Option<&str>,
    validation: bool,
) -> Result<GpuContext, Box<dyn std::error::Error>> {
    let validation = if validation {
        Validation::Required
    } else {
        Validation::Off
    };
    Ok(GpuContext::new(selector, validation)?)
}

/// The selectors of `--device`: one (an index or name substring; None: the preferred device), a
/// comma-separated list of them (`0,1`; a device may repeat, as two logical devices), or `all`:
/// every device `sppm devices` lists, less the software ones when there is any other.
pub(crate) fn device_selectors(
    selector: Option<&str>,
) -> Result<Vec<Option<String>>, Box<dyn std::error::Error>> {
    let selectors: Vec<Option<String>> = match selector.map(str::trim) {
        None => vec![None],
        Some("all") => {
            let listed = sppm::gpu::list_devices()?;
            let hardware = |d: &&sppm::gpu::DeviceInfo| d.type_name() != "CPU";
            let any_hardware = listed.iter().any(|d| hardware(&d));
            listed
                .iter()
                .filter(|d| !any_hardware || hardware(d))
                .map(|d| Some(d.index.to_string()))
                .collect()
        }
        Some(list) => {
            let items: Vec<String> = list.split(',').map(|s| s.trim().to_string()).collect();
            if items.iter().any(String::is_empty) {
                return Err(CliError::flag(
                    "--device",
                    format!("{list}: an entry of the list is empty"),
                )
                .into());
            }
            items.into_iter().map(Some).collect()
        }
    };
    if selectors.is_empty() {
        return Err(GpuError::NoDevice.into());
    }
    Ok(selectors)
}

/// The devices of `--device` (`device_selectors`), warning when they are of different kinds.
pub(crate) fn open_devices(
    selector: Option<&str>,
    validation: bool,
) -> Result<Vec<GpuContext>, Box<dyn std::error::Error>> {
    let selectors = device_selectors(selector)?;
    let mut contexts = Vec::with_capacity(selectors.len());
    for s in &selectors {
        contexts.push(open_device(s.as_deref(), validation)?);
    }
    let kinds: Vec<&str> = contexts.iter().map(|c| c.info.name.as_str()).collect();
    if kinds.iter().any(|k| *k != kinds[0]) {
        eprintln!(
            "warning: devices of different kinds ({}): the image is a correct estimate, but not \
             the same bits as on any one of them (each computes the visible points in its own \
             rounding)",
            kinds.join(", ")
        );
    }
    Ok(contexts)
}

/// The ranks of a render on several machines, when an MPI launcher started this process among
/// two or more (src/cluster.rs).
#[cfg(feature = "mpi")]
pub(crate) fn join_ranks() -> Result<Option<Box<dyn Ranks>>, Box<dyn std::error::Error>> {
    let ranks = sppm::cluster::MpiRanks::join()?;
    Ok(ranks.map(|r| Box::new(r) as Box<dyn Ranks>))
}

/// Without the `mpi` feature: a process an MPI launcher started among others is refused, rather
/// than rendering the whole image alone beside the others.
#[cfg(not(feature = "mpi"))]
pub(crate) fn join_ranks() -> Result<Option<Box<dyn Ranks>>, Box<dyn std::error::Error>> {
    match std::env::var("OMPI_COMM_WORLD_SIZE").or_else(|_| std::env::var("PMI_SIZE")) {
        Ok(processes) if processes != "1" => Err(CliError::MpiNotBuiltIn { processes }.into()),
        _ => Ok(None),
    }
}

/// This rank's place among the ranks on its machine (picks its entry of a --device list).
pub(crate) fn local_rank() -> usize {
    #[cfg(feature = "mpi")]
    return sppm::cluster::MpiRanks::local_rank();
    #[cfg(not(feature = "mpi"))]
    0
}

/// Refuses an output whose folder does not exist, before anything is rendered.
pub(crate) fn check_output_folders<'a>(targets: impl Iterator<Item = &'a PathBuf>) -> CliResult {
    for target in targets {
        let dir = target
            .parent()
            .filter(|d| !d.as_os_str().is_empty())
            .unwrap_or(Path::new("."));
        if !dir.is_dir() {
            return Err(CliError::OutputFolder {
                dir: dir.to_path_buf(),
                target: target.clone(),
            }
            .into());
        }
    }
    Ok(())
}
