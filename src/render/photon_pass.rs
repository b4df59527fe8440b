//! The photon pass (shaders/photon_pass.comp): photon paths from the lights, a photon stored
//! at every diffuse or glossy hit. Owns the photon buffer, whose size follows the photon
//! capacity (photon_grid.rs).

use crate::gpu::{PassTimer, Recorder};
use crate::interface::{Counters, FrameConstants, PhotonHit, PushConstants, BINDING_PHOTONS};
use crate::shaders;

use super::passes::{no_buffers, Invocations, Pass, PassId, PlannedBuffer};
use super::{RenderPlan, Renderer};

pub(super) const PASS: Pass = Pass {
    id: PassId::PhotonPass,
    name: "photon_pass",
    spirv: shaders::PHOTON_PASS,
    section_clocks_spirv: Some(shaders::PHOTON_PASS_SECTION_CLOCKS),
    workgroup_size: None,
    invocations: Invocations::PhotonPaths,
    timed_spans: 1,
    buffers: no_buffers,
    capacity_buffers,
    lasting: &[],
    zeroed_each_iteration: &[],
    schedule,
};

fn capacity_buffers(frame: &FrameConstants) -> Vec<PlannedBuffer> {
    vec![(
        BINDING_PHOTONS,
        "photons",
        frame.photon_capacity as u64 * std::mem::size_of::<PhotonHit>() as u64,
    )]
}

fn schedule(_: &RenderPlan) -> Option<String> {
    Some("every iteration, photons stored at diffuse and glossy hits".into())
}

impl Renderer<'_> {
    /// Emits and traces `photons_per_pass` photon paths (the workgroups `groups` of them,
    /// None: all), storing a photon at every diffuse or glossy hit.
    pub(super) fn photon_pass(
        &self,
        rec: &mut Recorder,
        push: &PushConstants,
        groups: Option<(u32, u32)>,
        timer: Option<&mut PassTimer>,
    ) {
        self.dispatch_pass(rec, PassId::PhotonPass, push, groups, timer);
    }
}

impl Renderer<'_> {
    /// Whether the last submission's photon paths were cut short while an invocation traced
    /// several: llvmpipe ends any shader loop after 65535 iterations, counting the BVH traversal
    /// nested inside, so a long sequence of deep paths can pass it. The submission is then run
    /// again with half as many paths per invocation (`check_paths_done` reports a shortfall at
    /// one path per invocation as an error).
    pub(super) fn photon_paths_cut_short(&self, counters: &Counters, iterations: u32) -> bool {
        let launched = iterations as u64 * self.settings.photons_per_iteration as u64;
        self.frame.photon_paths_per_invocation > 1 && (counters.photon_paths_done as u64) < launched
    }

    /// Halves the photon paths per invocation (after `photon_paths_cut_short`).
    pub(super) fn halve_paths_per_invocation(&mut self) {
        self.frame.photon_paths_per_invocation =
            (self.frame.photon_paths_per_invocation / 2).max(1);
    }
}
