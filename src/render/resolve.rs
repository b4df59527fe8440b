//! Host side of shaders/resolve.comp.

use crate::gpu::Recorder;
use crate::interface::PushConstants;

use super::Renderer;

impl Renderer<'_> {
    /// L = L_direct / iterations + tau / (N_e pi R^2) (and the error estimate) into the output.
    pub(super) fn resolve_pass(&self, rec: &mut Recorder, push: &PushConstants) {
        self.dispatch_per_pixel(rec, &self.pipelines.resolve, push, None);
    }
}
