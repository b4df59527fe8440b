//! The SPPM algorithm (Hachisuka & Jensen 2009) as a sequence of compute passes, one file per
//! pass. One iteration, top to bottom (`record_iteration`):
//!
//! 1. `camera_pass`: a new jittered camera path per pixel to its visible point; emission + NEE;
//! 2. `photon_pass`: photon paths from the lights, every diffuse or glossy hit stored;
//! 3. `photon_grid`: hash grid over the stored photons by counting sort (count, scan, scatter);
//! 4. `photon_gather`: each hit point sums the photons within its radius into M and Phi, then
//!    takes the progressive N/R/tau update (shaders/lib/progressive_update.glsl);
//!
//! and `resolve` turns the statistics into radiance whenever an image is wanted.
//!
//! The statistics live per hit point (`Mode`): one per pixel, re-traced every iteration, in
//! SPPM and PM; K per pixel, traced once, in PPM, where `direct_pass` re-estimates L_direct at
//! the fixed hit points every iteration instead of step 1.
//!
//! On several devices (`Renderer::on_devices`, `device_split`) each traces a range of the photon
//! paths and step 4 splits in two: the sums, added across the devices on the host, then the
//! update.

mod batches;
mod bounded_dispatch;
mod camera_pass;
mod checkpoint;
mod device_split;
mod direct_pass;
mod error;
mod error_bound;
mod frame;
pub mod light_probe;
mod limits;
pub mod merge;
mod passes;
mod photon_gather;
mod photon_grid;
mod photon_pass;
pub mod plan;
mod profile;
mod ranks;
mod resolve;
mod resources;
mod scene_data;
mod scene_motion;
mod staged_iteration;
pub mod update_math;

use std::cell::RefCell;
use std::time::{Duration, Instant};

use glam::{Vec2, Vec3};

use crate::gpu::{
    ComputePipeline, DescriptorBindings, GpuContext, GpuError, PassTime, PassTimer, Recorder,
};
use crate::interface::*;
use crate::output::{Image, Trace};
use crate::scene::Scene;
use crate::stats::two_sided_t;

pub use crate::config::{
    DirectLighting, Mode, RenderSettings, SettingsError, DEFAULT_MAX_DISPATCH_MS,
    MAX_HIT_POINTS_PER_PIXEL,
};
use bounded_dispatch::DispatchSizes;
pub use checkpoint::{state_settings, SceneIdentity};
pub use device_split::{DeviceShare, ExchangeCost};
pub use error::{CutShort, DeviceLimitError, RenderError, SceneDataError};
pub use frame::camera_ray;
use frame::frame_constants;
use limits::{check_dispatch_limits, check_paths_done, photon_limits};
use passes::{pass_named, timed_spans_per_iteration, Pass, PassId, PASSES};
use photon_gather::GatherPhase;
use photon_grid::{PhotonCapacity, PhotonLimits};
pub use plan::RenderPlan;
use profile::Profile;
pub use ranks::Ranks;
use resources::RenderBuffers;
pub use resources::{
    bind_buffer_and_views, create_buffer_for, descriptor_kinds, memory_plan, BufferSizes,
    TEXEL_VIEWS,
};
pub use scene_data::{bilinear_srgb, flux_to_fixed_scale, SceneData};

/// One pipeline per pass of `PASSES`, indexed by `PassId`, and photon_scatter's build for a
/// grid-entry buffer larger than maxStorageBufferRange (`Renderer::pipeline_for`).
struct Pipelines {
    passes: Vec<ComputePipeline>,
    scatter_past_storage_range: Option<ComputePipeline>,
}

impl Pipelines {
    /// `section_clocks`: each pass's section-clock build where it has one
    /// (RenderSettings::section_clocks).
    fn new(
        ctx: &GpuContext,
        bindings: &DescriptorBindings,
        plan: &RenderPlan,
        section_clocks: bool,
    ) -> Result<Pipelines, GpuError> {
        let mut spec = plan.specialization();
        let mut make = |pass: &Pass, spirv: &[u8]| {
            let size = pass.workgroup_size(plan);
            spec[0] = (SPEC_WORKGROUP_SIZE, size);
            ComputePipeline::new(ctx, bindings, pass.name, spirv, size, &spec)
        };
        let mut built = Pipelines {
            passes: Vec::with_capacity(PASSES.len()),
            scatter_past_storage_range: None,
        };
        for pass in PASSES {
            // Indexed by `PassId` (the table's order, passes.rs tests).
            debug_assert_eq!(pass.id as usize, built.passes.len());
            let spirv = match pass.section_clocks_spirv {
                Some(clocked) if section_clocks => clocked,
                _ => pass.spirv,
            };
            match make(pass, spirv) {
                Ok(p) => built.passes.push(p),
                Err(e) => {
                    built.destroy(ctx);
                    return Err(e);
                }
            }
        }
        let scatter = PASSES[PassId::PhotonScatter as usize];
        match make(scatter, crate::shaders::PHOTON_SCATTER_PAST_STORAGE_RANGE) {
            Ok(p) => built.scatter_past_storage_range = Some(p),
            Err(e) => {
                built.destroy(ctx);
                return Err(e);
            }
        }
        Ok(built)
    }

    /// In reverse order of creation.
    fn destroy(&self, ctx: &GpuContext) {
        if let Some(p) = &self.scatter_past_storage_range {
            p.destroy(ctx);
        }
        for p in self.passes.iter().rev() {
            p.destroy(ctx);
        }
    }
}

impl std::ops::Index<PassId> for Pipelines {
    type Output = ComputePipeline;

    fn index(&self, pass: PassId) -> &ComputePipeline {
        &self.passes[pass as usize]
    }
}

/// Totals since the render started.
#[derive(Clone, Debug, Default)]
pub struct RenderStats {
    pub iterations: u32,
    /// N_e: photon paths emitted (64 bits; DESIGN.md §2).
    pub photons_emitted: u64,
    pub camera_rays: u64,
    pub photon_rays: u64,
    pub grid_entries: u64,
    /// Grid entries the photon deposits read: the density estimation's cost.
    pub grid_entries_scanned: u64,
    /// Camera paths the depth limit ended on a specular vertex (no visible point).
    pub camera_paths_cut: u64,
    /// Photon paths the depth limit ended while they still carried flux.
    pub photon_paths_cut: u64,
    /// Photon paths each photon-pass invocation traced in the last iteration (lowered when a
    /// device's loop limit cut a submission's paths short: `photon_paths_cut_short`).
    pub photon_paths_per_invocation: u32,
    /// Camera paths each camera-pass invocation traced in the last iteration (lowered as the
    /// photon paths are: `camera_paths_cut_short`).
    pub camera_paths_per_invocation: u32,
    /// Channel-mean flux of those photon paths at the cut, summed (the units of emitted power
    /// times photon paths: see `photon_energy_cut`).
    pub photon_flux_cut: f64,
    /// Channel-mean power of all lights, the mean flux an emitted photon path starts with.
    pub light_power: f64,
    /// Wall-clock time spent in submitted iterations.
    pub elapsed: Duration,
    /// Per pass, GPU milliseconds of every timed iteration.
    pub pass_ms: Vec<(&'static str, Vec<f64>)>,
    /// Subgroup clock cycles of the photon pass's sections (`PHOTON_SECTION_*`), summed over
    /// its invocations; zero unless `RenderSettings::section_clocks` took effect.
    pub photon_section_cycles: [u64; PHOTON_SECTIONS as usize],
}

impl RenderStats {
    /// Fraction of the emitted photon energy the --max-depth limit discarded (trapped light):
    /// the flux still carried by cut paths over N_e times the mean flux at emission.
    pub fn photon_energy_cut(&self) -> f64 {
        let emitted = self.photons_emitted as f64 * self.light_power;
        if emitted > 0.0 {
            self.photon_flux_cut / emitted
        } else {
            0.0
        }
    }

    fn record_pass(&mut self, label: &'static str, ms: f64) {
        match self.pass_ms.iter_mut().find(|(l, _)| *l == label) {
            Some((_, v)) => v.push(ms),
            None => self.pass_ms.push((label, vec![ms])),
        }
    }
}

/// Per-pixel error estimate on the channel mean (Hachisuka, Jarosz & Jensen 2010).
pub struct ErrorEstimate {
    /// Signed bias estimate (R^2 / 2) k2 Laplacian(L).
    pub bias: Vec<f32>,
    /// Noise bound t_{1-beta/2, i-1} sqrt(V / i) at the render's confidence.
    pub noise: Vec<f32>,
    /// Bias beyond its own noise plus the noise bound (src/render/error_bound.rs).
    pub bound: Vec<f32>,
    /// Whether the pixel has the evidence to count as bounded: `min_bounded_passes` passes, and
    /// each Fresnel branch of its camera paths drawn or absent.
    pub counted: Vec<bool>,
}

impl ErrorEstimate {
    /// Whether the pixel counts as bounded at `threshold`: enough evidence and a bound at most
    /// `threshold`.
    pub fn bounded(&self, pixel: usize, threshold: f32) -> bool {
        self.counted[pixel] && self.bound[pixel] <= threshold
    }
}

/// The resolved image and its per-pixel statistics.
pub struct RenderOutput {
    pub image: Image,
    /// Current radius R per pixel (0 where no camera path found a diffuse surface).
    pub radius: Vec<f32>,
    /// Raw photon count C per pixel.
    pub photon_count: Vec<u64>,
    /// Present when the render keeps error-estimation statistics.
    pub error: Option<ErrorEstimate>,
}

pub struct Renderer<'a> {
    ctx: &'a GpuContext,
    pub settings: RenderSettings,
    pub plan: RenderPlan,
    frame: FrameConstants,
    bindings: DescriptorBindings,
    buffers: Option<RenderBuffers>,
    pipelines: Pipelines,
    timer: Option<PassTimer>,
    pub stats: RenderStats,
    /// Iterations recorded into one submission (adapted to about 0.25 s of work).
    batch: u32,
    /// A scene with motion, re-posed before every iteration (then one iteration per submission);
    /// None for a static scene.
    moving_scene: Option<Scene>,
    /// Room in the photon and grid buffers (grown when a pass needs more).
    capacity: PhotonCapacity,
    /// Wall-clock time and pass timings of the last submission.
    batch_elapsed: Duration,
    batch_timings: Option<Vec<PassTime>>,
    /// The `--profile` trace, when asked for ([`Renderer::enable_profile`]).
    profile: RefCell<Option<Profile>>,
    /// What a checkpoint records and a resumed one must match (checkpoint.rs).
    scene: SceneIdentity,
    state_settings: Vec<(String, String)>,
    /// Invocations per dispatch of the long passes (bounded_dispatch.rs).
    dispatch_sizes: DispatchSizes,
    /// Asked between the stages of a long iteration whether to abandon it (staged_iteration.rs).
    stop_check: Option<(Box<dyn Fn() -> bool + 'a>, Duration)>,
    /// Wall-clock seconds per iteration of the last submission.
    last_iteration_seconds: f64,
    /// The other devices of a render on several (`Renderer::on_devices`): each traces a share
    /// of every iteration's photon paths; this renderer, the first device's, leads.
    peers: Vec<Renderer<'a>>,
    /// How the photon paths are split across the devices, and the exchange's cost; None on one.
    split: Option<device_split::DeviceSplit>,
    /// The other processes of a render on several machines (`Renderer::on_ranks`).
    ranks: Option<&'a dyn Ranks>,
    /// On several devices, the host-visible copy of the pass sums the exchange reads and
    /// writes (device_split.rs).
    exchange_buffer: Option<crate::gpu::GpuBuffer>,
}

/// An iteration's stages in the order they run, each ending at a barrier: `record_iteration`
/// records them into one submission, `submit_staged` (staged_iteration.rs) one submission each.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Stage {
    /// Zeroes the iteration's counters and grid counts, then the camera pass (PPM: in iteration
    /// 0 only, then the direct pass).
    VisiblePoints,
    /// The photon pass: its workgroups `first..end`, None for all.
    Photons { groups: Option<(u32, u32)> },
    /// The counting sort of the stored photons into the hash grid.
    Grid,
    /// Every hit point's gather and progressive update.
    Gather,
    /// Several devices: every hit point's sums of this device's photons, kept for the exchange.
    GatherSums,
    /// Several devices: the progressive update from the sums added across them.
    UpdateFromSums,
}

const MAX_BATCH: u32 = 64;

impl<'a> Renderer<'a> {
    /// A render on one device.
    pub fn new(
        ctx: &'a GpuContext,
        scene: &Scene,
        settings: RenderSettings,
    ) -> Result<Renderer<'a>, RenderError> {
        Renderer::on_devices(std::slice::from_ref(ctx), scene, settings)
    }

    /// A render on the devices `ctxs` (device_split.rs): the first leads; each traces a share
    /// of every iteration's photon paths.
    pub fn on_devices(
        ctxs: &'a [GpuContext],
        scene: &Scene,
        settings: RenderSettings,
    ) -> Result<Renderer<'a>, RenderError> {
        Renderer::build(ctxs, None, scene, settings)
    }

    /// This process's part of a render across the processes `ranks` (ranks.rs): on `ctx`, its
    /// rank's share of every iteration's photon paths.
    pub fn on_ranks(
        ctx: &'a GpuContext,
        ranks: &'a dyn Ranks,
        scene: &Scene,
        settings: RenderSettings,
    ) -> Result<Renderer<'a>, RenderError> {
        Renderer::build(std::slice::from_ref(ctx), Some(ranks), scene, settings)
    }

    fn build(
        ctxs: &'a [GpuContext],
        ranks: Option<&'a dyn Ranks>,
        scene: &Scene,
        mut settings: RenderSettings,
    ) -> Result<Renderer<'a>, RenderError> {
        let Some((first, others)) = ctxs.split_first() else {
            return Err(SettingsError("a render needs at least one device".into()).into());
        };
        settings.validate()?;
        let devices = ctxs.len() * ranks.map_or(1, |r| r.count());
        settings.devices = devices as u32;
        let plan = RenderPlan::new(scene, &settings);
        let data = SceneData::build(scene, plan.shading_normals_compiled_in())?;
        let mut lead = Renderer::on_device(first, scene, settings.clone(), plan.clone(), &data)?;
        for ctx in others {
            let peer = Renderer::on_device(ctx, scene, settings.clone(), plan.clone(), &data)?;
            lead.peers.push(peer);
        }
        lead.ranks = ranks;
        if devices > 1 {
            lead.split = Some(device_split::DeviceSplit::new(devices));
            // The devices of a split must assign photon paths to invocations alike, whatever
            // their kinds: one path each. A split iteration is not run again when a loop limit
            // cuts paths short, so the camera pass too traces one path an invocation.
            lead.frame.photon_paths_per_invocation = 1;
            lead.frame.camera_paths_per_invocation = 1;
            for peer in &mut lead.peers {
                peer.frame.photon_paths_per_invocation = 1;
                peer.frame.camera_paths_per_invocation = 1;
            }
        }
        Ok(lead)
    }

    /// The pipelines and buffers of one device.
    fn on_device(
        ctx: &'a GpuContext,
        scene: &Scene,
        settings: RenderSettings,
        plan: RenderPlan,
        data: &SceneData,
    ) -> Result<Renderer<'a>, RenderError> {
        let start_time = scene.motion.as_ref().map_or(0.0, |m| m.shutter[0]);
        let capacity = PhotonCapacity::initial(&settings, photon_limits(ctx, &settings));
        let mut frame = frame_constants(scene, &settings, data, start_time, capacity);
        check_dispatch_limits(ctx, &settings, &frame, &plan)?;
        frame.photon_paths_per_invocation = settings
            .photon_paths_per_invocation
            .unwrap_or_else(|| passes::initial_paths_per_invocation(ctx.info.device_type));
        frame.camera_paths_per_invocation = settings
            .camera_paths_per_invocation
            .unwrap_or_else(|| passes::initial_paths_per_invocation(ctx.info.device_type));
        let bindings = DescriptorBindings::new(
            ctx,
            &resources::descriptor_kinds(),
            std::mem::size_of::<PushConstants>() as u32,
        )?;
        let section_clocks = settings.section_clocks && ctx.info.subgroup_clock;
        let pipelines = match Pipelines::new(ctx, &bindings, &plan, section_clocks) {
            Ok(p) => p,
            Err(e) => {
                bindings.destroy(ctx);
                return Err(e.into());
            }
        };
        let checkpoint_settings = state_settings(scene, &settings);
        let max_dispatch_ms = settings.max_dispatch_ms;
        let mut renderer = Renderer {
            ctx,
            settings,
            plan,
            frame,
            bindings,
            buffers: None,
            pipelines,
            timer: None,
            stats: RenderStats {
                light_power: data.total_power as f64,
                ..RenderStats::default()
            },
            batch: 1,
            moving_scene: scene.motion.is_some().then(|| scene.clone()),
            capacity,
            batch_elapsed: Duration::ZERO,
            batch_timings: None,
            profile: RefCell::new(None),
            scene: SceneIdentity::of(scene),
            state_settings: checkpoint_settings,
            dispatch_sizes: DispatchSizes::new(max_dispatch_ms),
            stop_check: None,
            last_iteration_seconds: 0.0,
            peers: Vec::new(),
            split: None,
            ranks: None,
            exchange_buffer: None,
        };
        // From here on Drop releases whatever was created.
        renderer.buffers = Some(resources::create_buffers(
            ctx,
            &renderer.bindings,
            data,
            &frame,
            &renderer.plan,
        )?);
        renderer.timer = PassTimer::new(ctx, timed_spans_per_iteration() * MAX_BATCH + 1)?;
        if renderer.plan.devices > 1 {
            let size = renderer.buffers().get(BINDING_PASS_SUMS).size;
            renderer.exchange_buffer = Some(ctx.create_host_buffer("pass sums exchange", size)?);
        }
        Ok(renderer)
    }

    fn buffers(&self) -> &RenderBuffers {
        self.buffers
            .as_ref()
            .expect("buffers exist for the renderer's whole life")
    }

    /// `t_{1-beta/2, i-1}` of the noise bound (resolve.comp, error_bound.rs); 0 before two passes.
    fn t_factor(&self) -> f64 {
        two_sided_t(self.settings.confidence, self.stats.iterations).unwrap_or(0.0)
    }

    fn push(&self, iteration: u32, phase: u32) -> PushConstants {
        let t_factor = self.t_factor();
        PushConstants {
            iteration,
            phase,
            emitted_lo: self.stats.photons_emitted as u32,
            emitted_hi: (self.stats.photons_emitted >> 32) as u32,
            iterations_done: self.stats.iterations,
            t_factor_bits: (t_factor as f32).to_bits(),
            ..Default::default()
        }
    }

    /// The pipeline that runs `pass`: photon_scatter's build that writes through the texel
    /// view while the grid entries pass maxStorageBufferRange (shaders/lib/bindings.glsl).
    fn pipeline_for(&self, pass: PassId) -> &ComputePipeline {
        match (pass, &self.pipelines.scatter_past_storage_range) {
            (PassId::PhotonScatter, Some(past_range)) if self.entries_past_storage_range() => {
                past_range
            }
            _ => &self.pipelines[pass],
        }
    }

    /// Whether the grid-entry buffer is larger than maxStorageBufferRange, so that its storage
    /// binding does not reach every entry (resources.rs `PAST_RANGE_BUFFERS`).
    fn entries_past_storage_range(&self) -> bool {
        let bytes = self.frame.grid_entry_capacity as u64 * photon_grid::GRID_ENTRY_BYTES;
        bytes > self.ctx.limits.max_storage_buffer_range as u64
    }

    /// Dispatches `pass` over its invocations (`Pass::invocations` under this frame); a pass of
    /// bounded time as dispatches of bounded size (bounded_dispatch.rs), only its workgroups
    /// `range` when given.
    fn dispatch_pass(
        &self,
        rec: &mut Recorder,
        pass: PassId,
        push: &PushConstants,
        range: Option<(u32, u32)>,
        timer: Option<&mut PassTimer>,
    ) {
        let pipeline = self.pipeline_for(pass);
        let invocations = PASSES[pass as usize]
            .invocations
            .count(&self.frame, pipeline.workgroup_size);
        if PASSES[pass as usize].invocations.bounded() {
            self.dispatch_in_chunks(rec, pipeline, push, invocations, range, timer);
        } else {
            let groups = pipeline.groups_for(invocations);
            rec.dispatch(
                pipeline,
                &self.bindings,
                bytemuck::bytes_of(push),
                groups,
                timer,
            );
        }
    }

    /// One iteration, top to bottom: its stages into one submission.
    fn record_iteration(&self, rec: &mut Recorder, iteration: u32, timer: &mut Option<PassTimer>) {
        if let Some(t) = timer.as_mut() {
            t.set_iteration(iteration);
        }
        let all_photons = Stage::Photons { groups: None };
        for stage in [
            Stage::VisiblePoints,
            all_photons,
            Stage::Grid,
            Stage::Gather,
        ] {
            self.record_stage(rec, iteration, stage, timer);
        }
    }

    /// One stage of an iteration, ending at a barrier (PPM: the camera pass only in the first
    /// iteration, then L_direct re-estimated at its fixed hit points).
    fn record_stage(
        &self,
        rec: &mut Recorder,
        iteration: u32,
        stage: Stage,
        timer: &mut Option<PassTimer>,
    ) {
        let push = self.push(iteration, 0);
        match stage {
            Stage::VisiblePoints => {
                let buffers = self.buffers();
                let counters = buffers.get(BINDING_COUNTERS);
                rec.fill(counters, 0, COUNTERS_PER_ITERATION as u64 * 4, 0);
                for binding in PASSES.iter().flat_map(|p| p.zeroed_each_iteration) {
                    rec.fill(buffers.get(*binding), 0, ash::vk::WHOLE_SIZE, 0);
                }
                rec.barrier();
                if self.settings.mode == Mode::Ppm {
                    if iteration == 0 {
                        self.camera_pass(rec, &push, timer.as_mut());
                        rec.barrier();
                    }
                    self.direct_pass(rec, &push, timer.as_mut());
                } else {
                    self.camera_pass(rec, &push, timer.as_mut());
                }
            }
            Stage::Photons { groups } => self.photon_pass(rec, &push, groups, timer.as_mut()),
            Stage::Grid => self.photon_grid(rec, iteration, timer),
            Stage::Gather => {
                self.photon_gather(rec, &push, GatherPhase::SumsAndUpdate, timer.as_mut())
            }
            Stage::GatherSums => {
                self.photon_gather(rec, &push, GatherPhase::SumsOnly, timer.as_mut())
            }
            Stage::UpdateFromSums => {
                self.photon_gather(rec, &push, GatherPhase::UpdateFromSums, timer.as_mut())
            }
        }
        rec.barrier();
    }

    /// Runs until `iterations` are done or `time` has elapsed (whichever comes first), or
    /// until `after_batch`, called after every submission, returns true (e.g. once the
    /// estimated error is small enough; it may resolve the current image).
    pub fn render(
        &mut self,
        iterations: Option<u32>,
        time: Option<Duration>,
        mut after_batch: impl FnMut(&Renderer) -> Result<bool, RenderError>,
    ) -> Result<(), RenderError> {
        if iterations.is_none() && time.is_none() {
            return Err(SettingsError("give --iterations or --time".into()).into());
        }
        loop {
            let remaining = iterations.map(|n| n.saturating_sub(self.stats.iterations));
            let done = remaining == Some(0) || time.is_some_and(|t| self.stats.elapsed >= t);
            // On several machines the lead decides for all (their clocks differ).
            if self.lead_decides(done) {
                return Ok(());
            }
            // A moving scene is posed before each iteration, the devices of a split one exchange
            // their sums in each, a long one runs in stages.
            let one_at_a_time = self.moving_scene.is_some() || self.split.is_some();
            let mut count = if one_at_a_time || self.stages_next_iteration() {
                1
            } else {
                self.batch
            };
            if let Some(r) = remaining {
                count = count.min(r);
            }
            if let Some(t) = time {
                let left = t.saturating_sub(self.stats.elapsed).as_secs_f64();
                let per = self.stats.elapsed.as_secs_f64() / self.stats.iterations.max(1) as f64;
                if self.stats.iterations > 0 && per > 0.0 {
                    count = count.min(((left / per).ceil() as u32).max(1));
                }
            }
            if !self.run_batch(count)? {
                return Ok(());
            }
            let stop = after_batch(self)?;
            if self.lead_decides(stop) {
                return Ok(());
            }
        }
    }

    /// Starts recording the `--profile` trace: every submission, its passes and the resolves
    /// from now on.
    pub fn enable_profile(&mut self) {
        *self.profile.get_mut() = Some(Profile {
            origin: Instant::now(),
            trace: Trace::default(),
        });
    }

    /// The trace recorded since [`Renderer::enable_profile`].
    pub fn profile_trace(&self) -> Option<Trace> {
        self.profile.borrow().as_ref().map(|p| p.trace.clone())
    }

    pub fn frame_constants(&self) -> &FrameConstants {
        &self.frame
    }
}

impl Drop for Renderer<'_> {
    fn drop(&mut self) {
        self.ctx.wait_idle();
        if let Some(t) = self.timer.take() {
            t.destroy(self.ctx);
        }
        if let Some(b) = self.buffers.take() {
            b.destroy(self.ctx);
        }
        if let Some(b) = self.exchange_buffer.take() {
            self.ctx.destroy_buffer(b);
        }
        self.pipelines.destroy(self.ctx);
        self.bindings.destroy(self.ctx);
    }
}
