//! The camera pass (shaders/camera_pass.comp): one camera path per hit point to its visible
//! point, emission seen and NEE into L_direct (PPM: once, the emission kept in the visible point
//! for direct_pass). Owns the visible points and the L_direct sums. On a CPU device an
//! invocation traces several hit points' paths in turn, as the photon pass does its photon paths
//! (photon_pass.rs): a SIMD batch then waits less for its longest path (the mirror and glass
//! of cornell-spheres).

use crate::gpu::{PassTimer, Recorder};
use crate::interface::{
    Counters, DirectAccum, PushConstants, VisiblePoint, BINDING_DIRECT_ACCUM,
    BINDING_VISIBLE_POINTS,
};
use crate::shaders;

use super::passes::{no_capacity_buffers, BufferSizing, Invocations, Pass, PassId, PlannedBuffer};
use super::{Mode, RenderPlan, Renderer};

pub(super) const PASS: Pass = Pass {
    id: PassId::CameraPass,
    name: "camera_pass",
    spirv: shaders::CAMERA_PASS,
    section_clocks_spirv: None,
    workgroup_size: None,
    invocations: Invocations::CameraPaths,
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

impl Renderer<'_> {
    /// Camera paths a submission of `iterations` from the current one launches: every hit
    /// point each iteration, or in PPM once, in iteration 0.
    pub(super) fn camera_paths_launched(&self, iterations: u32) -> u64 {
        let passes = match self.settings.mode {
            Mode::Ppm => (self.stats.iterations == 0) as u64,
            Mode::Sppm | Mode::Pm => iterations as u64,
        };
        passes * self.settings.hit_point_count()
    }

    /// Whether the last submission's camera paths were cut short while an invocation traced
    /// several (llvmpipe's loop limit, as `photon_paths_cut_short`); the submission then runs
    /// again with half as many camera paths per invocation.
    pub(super) fn camera_paths_cut_short(&self, counters: &Counters, iterations: u32) -> bool {
        self.frame.camera_paths_per_invocation > 1
            && (counters.camera_paths_done as u64) < self.camera_paths_launched(iterations)
    }

    /// Halves the camera paths per invocation (after `camera_paths_cut_short`).
    pub(super) fn halve_camera_paths_per_invocation(&mut self) {
        self.frame.camera_paths_per_invocation =
            (self.frame.camera_paths_per_invocation / 2).max(1);
    }
}
