//! Render settings: what one render is asked to do, their defaults (written once: the CLI's
//! defaults read [`RenderSettings::default`]) and their validation, which names the option at
//! fault.

use crate::interface::GRID_LEVELS_MAX;
use crate::stats::Kernel;

/// A setting the passes cannot run with; the message names the option.
#[derive(Debug, thiserror::Error)]
#[error("invalid render settings: {0}")]
pub struct SettingsError(pub String);

/// How direct light is estimated (DESIGN.md §2).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DirectLighting {
    /// Next-event estimation with MIS at the visible point; photons deposited at depth >= 1.
    NextEvent,
    /// Photons carry all light, as in the original papers.
    Photons,
    /// `NextEvent`, unless no light can be sampled directly (every ray the light probe traces
    /// from the lights meets glass or a mirror first, `light_probe`): then `Photons`.
    Auto,
}

/// Which progressive photon mapping (DESIGN.md §2); all three write radiance in the same units.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mode {
    /// Stochastic PPM (Hachisuka & Jensen 2009): camera paths re-traced every iteration, the
    /// statistics per pixel; converges to the pixel's average radiance.
    Sppm,
    /// PPM (Hachisuka, Ogaki & Jensen 2008): K fixed hit points per pixel from one camera pass,
    /// the statistics per hit point; converges to the mean radiance of those K points.
    Ppm,
    /// Classic photon mapping as the baseline: SPPM with alpha = 1, the radius never shrinks and
    /// the mean of fixed-radius passes keeps its bias.
    Pm,
}

/// The cap on the default budget's two photon paths per hit point; an image of more hit points
/// than this gets one per hit point (`RenderSettings::balanced_photons`).
const BALANCED_PHOTONS_SMALL_IMAGE: u64 = 32768;

/// Most photon paths one photon_pass invocation may be given (`--photon-paths-per-invocation`).
pub const MAX_PATHS_PER_INVOCATION: u32 = 1024;

#[derive(Clone, Debug)]
pub struct RenderSettings {
    pub width: u32,
    pub height: u32,
    pub photons_per_iteration: u32,
    /// Radius reduction alpha in (0, 1]; 1 is classic photon mapping (radius never shrinks).
    pub alpha: f32,
    /// Fixed initial radius in scene units; None takes `radius_pixels` pixel footprints.
    pub initial_radius: Option<f32>,
    pub radius_pixels: f32,
    pub seed: u32,
    pub max_depth: u32,
    pub direct: DirectLighting,
    pub workgroup_size: u32,
    /// Photon paths one photon_pass invocation traces in turn; None: by the device's kind
    /// (`passes::initial_paths_per_invocation`). The image is the same for any count.
    pub photon_paths_per_invocation: Option<u32>,
    /// Camera paths (hit points) each camera-pass invocation traces in turn; None: by the
    /// device's kind, as photon paths. The image is the same for any count.
    pub camera_paths_per_invocation: Option<u32>,
    /// Density estimation kernel (the progressive update is the same for all).
    pub kernel: Kernel,
    /// Keep the statistics of the progressive error estimate (Hachisuka, Jarosz & Jensen 2010).
    pub error_estimate: bool,
    /// Confidence 1 - beta of the noise bound.
    pub confidence: f64,
    /// Window radius in pixels over which the noise variance of pixels whose camera paths
    /// branch is pooled (src/render/error_bound.rs); 0: off.
    pub variance_pooling: u32,
    /// Passes before a pixel counts as bounded ([`ErrorEstimate::counted`]).
    pub min_bounded_passes: u32,
    pub mode: Mode,
    /// PPM's fixed hit points per pixel (stratified in the pixel); SPPM and PM use one.
    pub hit_points_per_pixel: u32,
    /// Benchmarking only: every `SPEC_HAS_*` feature switch on, whatever the scene needs.
    pub all_features: bool,
    /// Profiling: the photon pass times its sections with the subgroup clock
    /// (`shaders::PHOTON_PASS_SECTION_CLOCKS`, `RenderStats::photon_section_cycles`) where the
    /// device has VK_KHR_shader_clock; ignored elsewhere. The image is the same.
    pub section_clocks: bool,
    /// Photon-grid levels: 1 is one level of cells just above R_max, any more (up to
    /// `GRID_LEVELS_MAX`) a level per two float exponents of the radius (shaders/lib/grid.glsl).
    /// Tests and benchmarks set 1; the image is the same bit for bit.
    pub grid_levels: u32,
    /// Longest a dispatch of the camera, direct, photon or gather pass should run, in ms: a
    /// longer pass runs as several dispatches (bounded_dispatch.rs; the same bits). None: one.
    pub max_dispatch_ms: Option<f64>,
    /// Devices the render runs on (`Renderer::on_devices`, src/render/device_split.rs): each
    /// traces a share of every iteration's photon paths. Set by the renderer, not validated.
    pub devices: u32,
}

impl Default for RenderSettings {
    fn default() -> Self {
        RenderSettings {
            width: 256,
            height: 256,
            photons_per_iteration: 1 << 18,
            alpha: 2.0 / 3.0,
            initial_radius: None,
            radius_pixels: 2.0,
            seed: 0,
            max_depth: 32,
            direct: DirectLighting::Auto,
            workgroup_size: 64,
            photon_paths_per_invocation: None,
            camera_paths_per_invocation: None,
            kernel: Kernel::Box,
            error_estimate: false,
            confidence: 0.9,
            variance_pooling: crate::stats::POOLING_RADIUS,
            min_bounded_passes: crate::stats::MIN_BOUNDED_PASSES,
            mode: Mode::Sppm,
            hit_points_per_pixel: 4,
            all_features: false,
            section_clocks: false,
            grid_levels: GRID_LEVELS_MAX,
            max_dispatch_ms: Some(DEFAULT_MAX_DISPATCH_MS),
            devices: 1,
        }
    }
}

/// `--max-dispatch-ms` by default: far inside any display watchdog (Windows resets a GPU after
/// 2 s), long enough that the gaps between dispatches cost little.
pub const DEFAULT_MAX_DISPATCH_MS: f64 = 50.0;

/// Largest `--hit-points-per-pixel`.
pub const MAX_HIT_POINTS_PER_PIXEL: u32 = 64;

impl RenderSettings {
    /// K, the hit points of one pixel: `hit_points_per_pixel` in PPM, 1 otherwise.
    pub fn hit_points_per_pixel(&self) -> u32 {
        match self.mode {
            Mode::Ppm => self.hit_points_per_pixel,
            Mode::Sppm | Mode::Pm => 1,
        }
    }

    /// Hit points in all: pixels * K (each one's statistics, grid entries, ...).
    pub fn hit_point_count(&self) -> u64 {
        self.width as u64 * self.height as u64 * self.hit_points_per_pixel() as u64
    }

    /// The default photon paths per iteration: two per hit point, but never more than
    /// `BALANCED_PHOTONS_SMALL_IMAGE` or fewer than one per hit point, i.e. 2n up to 16384 hit
    /// points and n from 32768 on. Measured at equal time (docs/balance.md: 0.5, 1, 2 and 4
    /// paths per hit point at 64^2, 128^2 and 256^2 pixels): two per hit point had the lowest
    /// error at 64^2 and 128^2 and one at 256^2, where an iteration's camera pass and gather
    /// grow with the pixels and each iteration's new camera sample counts more. It depends on
    /// the image only, never on measured times, so a seed still gives the same bits.
    pub fn balanced_photons(&self) -> u32 {
        let hit_points = self.hit_point_count();
        (2 * hit_points)
            .min(BALANCED_PHOTONS_SMALL_IMAGE.max(hit_points))
            .clamp(1, 1 << 24) as u32
    }

    /// The alpha the update uses: 1 in PM (the radius never shrinks), else `alpha`.
    pub fn effective_alpha(&self) -> f32 {
        match self.mode {
            Mode::Pm => 1.0,
            Mode::Sppm | Mode::Ppm => self.alpha,
        }
    }

    /// Refuses settings the passes cannot run with, naming the option.
    pub fn validate(&self) -> Result<(), SettingsError> {
        let bad = |m: String| Err(SettingsError(m));
        if self.width == 0 || self.height == 0 || self.width > 16384 || self.height > 16384 {
            return bad(format!(
                "image size {}x{} must be within 1..=16384 on each side",
                self.width, self.height
            ));
        }
        if self.photons_per_iteration == 0 {
            return bad("--photons must be at least 1".into());
        }
        if !(self.alpha > 0.0 && self.alpha <= 1.0) {
            return bad(format!("--alpha {} must be in (0, 1]", self.alpha));
        }
        if let Some(r) = self.initial_radius {
            if !(r > 0.0 && r.is_finite()) {
                return bad(format!("--radius {r} must be a positive finite length"));
            }
        }
        if !(self.radius_pixels > 0.0 && self.radius_pixels.is_finite()) {
            return bad(format!(
                "initial radius of {} pixels must be positive",
                self.radius_pixels
            ));
        }
        if self.max_depth == 0 || self.max_depth > 1024 {
            return bad(format!(
                "--max-depth {} must be within 1..=1024",
                self.max_depth
            ));
        }
        if !(self.confidence > 0.0 && self.confidence < 1.0) {
            return bad(format!(
                "--confidence {} must be in (0, 1)",
                self.confidence
            ));
        }
        if self.mode == Mode::Ppm
            && !(1..=MAX_HIT_POINTS_PER_PIXEL).contains(&self.hit_points_per_pixel)
        {
            return bad(format!(
                "--hit-points-per-pixel {} must be within 1..={MAX_HIT_POINTS_PER_PIXEL}",
                self.hit_points_per_pixel
            ));
        }
        if !(1..=GRID_LEVELS_MAX).contains(&self.grid_levels) {
            return bad(format!(
                "grid levels {} must be within 1..={GRID_LEVELS_MAX}",
                self.grid_levels
            ));
        }
        // Hit point indices and the per-hit-point dispatches are 32-bit, with room to spare.
        let max_points = 1u64 << 29;
        if self.hit_point_count() > max_points {
            return bad(format!(
                "{}x{} pixels x {} hit points = {} hit points, more than the {max_points} the 32-bit grid indices hold; render a smaller image or use fewer --hit-points-per-pixel",
                self.width,
                self.height,
                self.hit_points_per_pixel(),
                self.hit_point_count()
            ));
        }
        if let Some(ms) = self.max_dispatch_ms {
            if !(ms > 0.0 && ms.is_finite()) {
                return bad(format!(
                    "--max-dispatch-ms {ms} must be a positive number of milliseconds (0: no bound)"
                ));
            }
        }
        if let Some(n) = self.photon_paths_per_invocation {
            if !(1..=MAX_PATHS_PER_INVOCATION).contains(&n) {
                return bad(format!(
                    "--photon-paths-per-invocation {n} must be in 1..={MAX_PATHS_PER_INVOCATION} (0: by the device's kind)"
                ));
            }
        }
        if let Some(n) = self.camera_paths_per_invocation {
            if !(1..=MAX_PATHS_PER_INVOCATION).contains(&n) {
                return bad(format!(
                    "camera paths per invocation {n} must be in 1..={MAX_PATHS_PER_INVOCATION}"
                ));
            }
        }
        if !self.workgroup_size.is_power_of_two() || !(8..=1024).contains(&self.workgroup_size) {
            return bad(format!(
                "workgroup size {} must be a power of two in 8..=1024",
                self.workgroup_size
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn photons(width: u32, height: u32, mode: Mode, hit_points_per_pixel: u32) -> u32 {
        RenderSettings {
            width,
            height,
            mode,
            hit_points_per_pixel,
            ..RenderSettings::default()
        }
        .balanced_photons()
    }

    #[test]
    fn balanced_photons_are_two_per_hit_point_on_small_images_and_one_on_large() {
        assert_eq!(photons(64, 64, Mode::Sppm, 0), 8192);
        assert_eq!(photons(128, 128, Mode::Sppm, 0), 32768);
        // Between 16384 and 32768 hit points the budget stays at 32768.
        assert_eq!(photons(150, 150, Mode::Sppm, 0), 32768);
        assert_eq!(photons(256, 256, Mode::Sppm, 0), 65536);
        assert_eq!(photons(1, 1, Mode::Sppm, 0), 2);
        // PPM counts its K hit points per pixel.
        assert_eq!(photons(128, 128, Mode::Ppm, 4), 65536);
        // Capped at 2^24 paths.
        assert_eq!(photons(16384, 16384, Mode::Sppm, 0), 1 << 24);
    }
}
