//! Host side of shaders/resolve.comp.

use crate::gpu::Recorder;
use crate::interface::PushConstants;

use super::Renderer;

impl Renderer<'_> {
    /// L = L_direct / iterations + tau / (N_e pi R^2) into the output buffer.
    pub(super) fn resolve_pass(&self, rec: &mut Recorder, push: &PushConstants) {
        let p = &self.pipelines.resolve;
        rec.dispatch(
            p,
            &self.bindings,
            bytemuck::bytes_of(push),
            p.groups_for(self.frame.image[2]),
            None,
        );
    }
}
