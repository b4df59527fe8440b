//! The gather (shaders/photon_gather.comp): every hit point sums the pass's photons within its
//! radius into M and Phi, then takes the progressive update (shaders/lib/progressive_update.glsl)
//! in the same invocation. Owns the per-hit-point statistics (N, R, tau) and, with `--error`,
//! the error-estimation statistics: the state that lasts across iterations.

use crate::gpu::{PassTimer, Recorder};
use crate::interface::{
    ErrorStats, PassSums, PixelStats, PushConstants, BINDING_ERROR_STATS, BINDING_PASS_SUMS,
    BINDING_PIXEL_STATS, GATHER_SUMS_AND_UPDATE, GATHER_SUMS_ONLY, GATHER_UPDATE_FROM_SUMS,
};
use crate::shaders;

use super::passes::{no_capacity_buffers, BufferSizing, Invocations, Pass, PassId, PlannedBuffer};
use super::{RenderPlan, Renderer};

pub(super) const PASS: Pass = Pass {
    id: PassId::PhotonGather,
    name: "photon_gather",
    spirv: shaders::PHOTON_GATHER,
    section_clocks_spirv: None,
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
        // Only a render on several devices exchanges them (16 bytes otherwise).
        (
            BINDING_PASS_SUMS,
            "pass sums",
            if sizing.plan.devices > 1 {
                sizing.per_hit_point::<PassSums>()
            } else {
                16
            },
        ),
    ]
}

fn schedule(_: &RenderPlan) -> Option<String> {
    Some("every iteration, each hit point sums its photons (no atomics), then its update".into())
}

/// What a dispatch of the gather does (`PushConstants::phase`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum GatherPhase {
    /// One device: every hit point's sums and progressive update.
    SumsAndUpdate,
    /// Several devices: the sums of this device's photons into the pass sums, for the host to
    /// add across the devices (device_split.rs).
    SumsOnly,
    /// Several devices: the progressive update from the added pass sums.
    UpdateFromSums,
}

impl Renderer<'_> {
    /// Every hit point's gather and (or) progressive update.
    pub(super) fn photon_gather(
        &self,
        rec: &mut Recorder,
        push: &PushConstants,
        phase: GatherPhase,
        timer: Option<&mut PassTimer>,
    ) {
        let push = PushConstants {
            phase: match phase {
                GatherPhase::SumsAndUpdate => GATHER_SUMS_AND_UPDATE,
                GatherPhase::SumsOnly => GATHER_SUMS_ONLY,
                GatherPhase::UpdateFromSums => GATHER_UPDATE_FROM_SUMS,
            },
            ..*push
        };
        self.dispatch_pass(rec, PassId::PhotonGather, &push, None, timer);
    }
}
