//! Host side of shaders/update_stats.comp (CPU mirror of the math in update_math.rs).

use crate::gpu::{PassTimer, Recorder};
use crate::interface::PushConstants;

use super::Renderer;

impl Renderer<'_> {
    /// The per-pixel N/R/tau update of the pass just traced (and the error statistics).
    pub(super) fn update_stats(
        &self,
        rec: &mut Recorder,
        push: &PushConstants,
        timer: Option<&mut PassTimer>,
    ) {
        self.dispatch_per_hit_point(rec, &self.pipelines.update_stats, push, timer);
    }
}
