//! The camera pass (shaders/camera_pass.comp): one camera path per hit point to its visible
//! point, emission seen and NEE into L_direct (PPM: once, the emission kept in the visible point
//! for direct_pass). Owns the visible points and the L_direct sums.

use crate::gpu::{PassTimer, Recorder};
use crate::interface::{
    DirectAccum, PushConstants, VisiblePoint, BINDING_DIRECT_ACCUM, BINDING_VISIBLE_POINTS,
};
use crate::shaders;

use super::passes::{no_capacity_buffers, BufferSizing, Invocations, Pass, PassId, PlannedBuffer};
use super::{Mode, RenderPlan, Renderer};

pub(super) const PASS: Pass = Pass {
    id: PassId::CameraPass,
    name: "camera_pass",
    spirv: shaders::CAMERA_PASS,
    workgroup_size: None,
    invocations: Invocations::HitPoints,
    timed_spans: 1,
    buffers,
    capacity_buffers: no_capacity_buffers,
    lasting: &[BINDING_DIRECT_ACCUM],
    zeroed_each_iteration: &[],
    schedule,
};

fn buffers(sizing: &BufferSizing) -> Vec<PlannedBuffer> {
    vec![
        (
            BINDING_VISIBLE_POINTS,
            "visible points",
            sizing.per_hit_point::<VisiblePoint>(),
        ),
        (
            BINDING_DIRECT_ACCUM,
            "direct light sums",
            sizing.per_hit_point::<DirectAccum>(),
        ),
    ]
}

fn schedule(plan: &RenderPlan) -> Option<String> {
    Some(match plan.mode {
        Mode::Ppm => format!(
            "once (first iteration), {} fixed hit points per pixel",
            plan.hit_points_per_pixel
        ),
        Mode::Sppm | Mode::Pm => "every iteration, one new sample per pixel".to_string(),
    })
}

impl Renderer<'_> {
    /// One camera path per hit point to its visible point.
    pub(super) fn camera_pass(
        &self,
        rec: &mut Recorder,
        push: &PushConstants,
        timer: Option<&mut PassTimer>,
    ) {
        self.dispatch_pass(rec, PassId::CameraPass, push, None, timer);
    }
}
