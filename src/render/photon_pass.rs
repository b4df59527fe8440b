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
            p.groups_for(self.frame.sizes[2]),
            timer,
        );
    }
}
