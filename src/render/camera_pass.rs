//! Host side of shaders/camera_pass.comp.

use crate::gpu::{PassTimer, Recorder};
use crate::interface::PushConstants;

use super::Renderer;

impl Renderer<'_> {
    /// One camera path per hit point to its visible point; emission seen and NEE into L_direct
    /// (PPM: once, the emission kept in the visible point for direct_pass).
    pub(super) fn camera_pass(
        &self,
        rec: &mut Recorder,
        push: &PushConstants,
        timer: Option<&mut PassTimer>,
    ) {
        self.dispatch_per_hit_point(rec, &self.pipelines.camera_pass, push, timer);
    }
}
