//! The direct pass (shaders/direct_pass.comp, PPM only): the emission seen and a new NEE sample
//! at every fixed hit point into L_direct (PPM's camera pass runs once), and the largest radius
//! for the grid. It writes the camera pass's buffers and owns none.

use crate::gpu::{PassTimer, Recorder};
use crate::interface::PushConstants;
use crate::shaders;

use super::passes::{no_buffers, no_capacity_buffers, Invocations, Pass, PassId};
use super::{Mode, RenderPlan, Renderer};

pub(super) const PASS: Pass = Pass {
    id: PassId::DirectPass,
    name: "direct_pass",
    spirv: shaders::DIRECT_PASS,
    section_clocks_spirv: None,
    workgroup_size: None,
    invocations: Invocations::HitPoints,
    timed_spans: 1,
    buffers: no_buffers,
    capacity_buffers: no_capacity_buffers,
    lasting: &[],
    zeroed_each_iteration: &[],
    schedule,
};

fn schedule(plan: &RenderPlan) -> Option<String> {
    (plan.mode == Mode::Ppm).then(|| {
        format!(
            "every iteration, L_direct at the {} hit points per pixel",
            plan.hit_points_per_pixel
        )
    })
}

impl Renderer<'_> {
    /// L_direct at every fixed hit point.
    pub(super) fn direct_pass(
        &self,
        rec: &mut Recorder,
        push: &PushConstants,
        timer: Option<&mut PassTimer>,
    ) {
        self.dispatch_pass(rec, PassId::DirectPass, push, None, timer);
    }
}
