//! The errors of the render layer: what stops a render, each with the numbers that explain it
//! (a scene the renderer cannot flatten, work the device cut short, a checkpoint refused, a
//! buffer past the device's limits), and those of the layers below it.

use crate::gpu::GpuError;
use crate::interface::BVH_STACK_SIZE;

use super::SettingsError;

#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    #[error(transparent)]
    Gpu(#[from] GpuError),
    #[error(transparent)]
    Settings(#[from] SettingsError),
    /// An imported scene the renderer cannot flatten: its file, the shutter time it was posed
    /// at (a moving scene), and what is wrong.
    #[error("{}{file}: {problem}", .shutter_time.map_or(String::new(), |t| format!("at shutter time {t}: ")))]
    Scene {
        file: String,
        shutter_time: Option<f32>,
        problem: SceneDataError,
    },
    /// The device did not finish the work it was given (see `check_paths_done`).
    #[error("incomplete work on the device: {0}")]
    Incomplete(#[from] CutShort),
    #[error(transparent)]
    Output(#[from] crate::output::OutputError),
    /// A checkpoint that this render cannot continue (src/render/checkpoint.rs).
    #[error("cannot resume from the checkpoint: {0}")]
    Resume(#[from] crate::output::ResumeRefusal),
    /// A buffer or image past what the device allows (src/render/resources.rs).
    #[error("{0}")]
    DeviceLimit(#[from] DeviceLimitError),
}

/// What makes an imported scene unrenderable (import errors are `SceneError`s).
#[derive(Debug, thiserror::Error)]
pub enum SceneDataError {
    #[error("the lights emit no power (total {total})")]
    NoLightPower { total: f64 },
    #[error("BVH depth {depth} needs a traversal stack of {stack} entries, more than the {BVH_STACK_SIZE} the shaders have")]
    BvhTooDeep { depth: u32, stack: u32 },
    #[error(
        "the BVH has {nodes} nodes for {triangles} triangles, more than a binary tree can have"
    )]
    BvhTooLarge { nodes: usize, triangles: usize },
}

/// Paths or gathers a device's shader loops ended early (llvmpipe stops any loop after 65535
/// iterations), which would drop light without a trace.
#[derive(Debug, thiserror::Error)]
pub enum CutShort {
    #[error("the device ended {ended} of {total} photon gathers early (shader loops stopped before the hit points had read their photons; llvmpipe stops any loop after 65535 iterations): lower --photons per iteration, or render on another device")]
    Gathers { ended: u64, total: u64 },
    #[error("the device ended {camera_ended} of {camera} camera paths and {photons_ended} of {photons} photon paths early (shader loops stopped before the paths finished; llvmpipe stops any loop after 65535 iterations): lower --max-depth, or render on another device")]
    Paths {
        camera_ended: u64,
        camera: u64,
        photons_ended: u64,
        photons: u64,
    },
}

/// A buffer or image larger than the device allows: what needs how much of which limit, and
/// what to change.
#[derive(Debug, thiserror::Error)]
#[error("{what} needs {needs}, more than the device's {limit} of {allowed}; {advice}")]
pub struct DeviceLimitError {
    pub what: String,
    pub needs: String,
    pub limit: &'static str,
    pub allowed: String,
    pub advice: String,
}
