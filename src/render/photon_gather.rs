//! Host side of shaders/photon_gather.comp.

use crate::gpu::{PassTimer, Recorder};
use crate::interface::PushConstants;

use super::Renderer;

impl Renderer<'_> {
    /// Every hit point sums the pass's photons within its radius into M and Phi.
    pub(super) fn photon_gather(
        &self,
        rec: &mut Recorder,
        push: &PushConstants,
        timer: Option<&mut PassTimer>,
    ) {
        self.dispatch_per_hit_point(rec, &self.pipelines.photon_gather, push, timer);
    }
}
