//! Host side of shaders/direct_pass.comp (PPM only).

use crate::gpu::{PassTimer, Recorder};
use crate::interface::PushConstants;

use super::Renderer;

impl Renderer<'_> {
    /// Emission seen + a new NEE sample at every fixed hit point into L_direct (PPM's camera
    /// pass runs once); also the largest radius for the grid.
    pub(super) fn direct_pass(
        &self,
        rec: &mut Recorder,
        push: &PushConstants,
        timer: Option<&mut PassTimer>,
    ) {
        self.dispatch_per_hit_point(rec, &self.pipelines.direct_pass, push, timer);
    }
}
