//! Host side of shaders/photon_pass.comp.

use crate::gpu::{PassTimer, Recorder};
use crate::interface::PushConstants;

use super::Renderer;

impl Renderer<'_> {
    /// Emits and traces `photons_per_iteration` photon paths, depositing into M and Phi.
    pub(super) fn photon_pass(
        &self,
        rec: &mut Recorder,
        push: &PushConstants,
        timer: Option<&mut PassTimer>,
    ) {
        let p = &self.pipelines.photon_pass;
        rec.dispatch(
            p,
            &self.bindings,
            bytemuck::bytes_of(push),
            p.groups_for(photon_invocations(self.frame.sizes[2])),
            timer,
        );
    }
}

/// Invocations of the photon pass: each regenerates paths until its share is done, so fewer
/// invocations than photons keep lanes busy; 16 paths each, at least 1024 and at most 2^18
/// invocations (enough to fill a large GPU).
pub(super) fn photon_invocations(photons: u32) -> u32 {
    (photons / 16).clamp(1024, 1 << 18).min(photons)
}
