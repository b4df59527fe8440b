//! The gather (shaders/photon_gather.comp): every hit point sums the pass's photons within its
//! radius into M and Phi, then takes the progressive update (shaders/lib/progressive_update.glsl)
//! in the same invocation. Owns the per-hit-point statistics (N, R, tau) and, with `--error`,
//! the error-estimation statistics: the state that lasts across iterations.

use crate::gpu::{PassTimer, Recorder};
use crate::interface::{
    ErrorStats, PixelStats, PushConstants, BINDING_ERROR_STATS, BINDING_PIXEL_STATS,
};
use crate::shaders;

use super::passes::{no_capacity_buffers, BufferSizing, Invocations, Pass, PassId, PlannedBuffer};
use super::{RenderPlan, Renderer};

pub(super) const PASS: Pass = Pass {
    id: PassId::PhotonGather,
    name: "photon_gather",
    spirv: shaders::PHOTON_GATHER,
    workgroup_size: None,
    invocations: Invocations::HitPoints,
    timed_spans: 1,
    buffers,
    capacity_buffers: no_capacity_buffers,
    lasting: &[BINDING_PIXEL_STATS, BINDING_ERROR_STATS],
    zeroed_each_iteration: &[],
    schedule,
};

fn buffers(sizing: &BufferSizing) -> Vec<PlannedBuffer> {
    vec![
        (
            BINDING_PIXEL_STATS,
            "pixel statistics",
            sizing.per_hit_point::<PixelStats>(),
        ),
        (
            BINDING_ERROR_STATS,
            "error statistics",
            sizing.per_hit_point_with_error::<ErrorStats>(),
        ),
    ]
}

fn schedule(_: &RenderPlan) -> Option<String> {
    Some("every iteration, each hit point sums its photons (no atomics), then its update".into())
}

impl Renderer<'_> {
    /// Every hit point's gather and progressive update.
    pub(super) fn photon_gather(
        &self,
        rec: &mut Recorder,
        push: &PushConstants,
        timer: Option<&mut PassTimer>,
    ) {
        self.dispatch_pass(rec, PassId::PhotonGather, push, None, timer);
    }
}
