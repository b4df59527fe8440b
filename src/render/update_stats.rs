//! Host side of shaders/update_stats.comp (CPU mirror of the math in update_math.rs).

use crate::gpu::{PassTimer, Recorder};
use crate::interface::PushConstants;

use super::Renderer;

impl Renderer<'_> {
    /// The per-pixel N/R/tau update of the pass just traced.
    pub(super) fn update_stats(
        &self,
        rec: &mut Recorder,
        push: &PushConstants,
        timer: Option<&mut PassTimer>,
    ) {
        let p = &self.pipelines.update_stats;
        rec.dispatch(
            p,
            &self.bindings,
            bytemuck::bytes_of(push),
            p.groups_for(self.frame.image[2]),
            timer,
        );
    }
}
