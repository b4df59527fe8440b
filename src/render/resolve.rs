//! The resolve pass (shaders/resolve.comp), run whenever an image is wanted:
//! L = L_direct / iterations + tau / (N_e pi R^2), and with `--error` the error estimate, per
//! pixel. Owns the resolved image and the error estimate the host reads back.

use crate::gpu::Recorder;
use crate::interface::{PushConstants, BINDING_ERROR_OUTPUT, BINDING_OUTPUT};
use crate::shaders;

use super::passes::{no_capacity_buffers, BufferSizing, Invocations, Pass, PassId, PlannedBuffer};
use super::{RenderPlan, Renderer};

pub(super) const PASS: Pass = Pass {
    id: PassId::Resolve,
    name: "resolve",
    spirv: shaders::RESOLVE,
    workgroup_size: None,
    invocations: Invocations::Pixels,
    timed_spans: 0,
    buffers,
    capacity_buffers: no_capacity_buffers,
    lasting: &[],
    zeroed_each_iteration: &[],
    schedule,
};

fn buffers(sizing: &BufferSizing) -> Vec<PlannedBuffer> {
    let pixels = sizing.frame.pixel_count as u64;
    let rgba = 16;
    vec![
        (BINDING_OUTPUT, "resolved image", pixels * rgba),
        // Only a render that estimates its error needs it (16 bytes otherwise).
        (
            BINDING_ERROR_OUTPUT,
            "error estimate",
            if sizing.plan.error_estimate {
                pixels * rgba
            } else {
                16
            },
        ),
    ]
}

fn schedule(_: &RenderPlan) -> Option<String> {
    Some("per image written (and per error check)".into())
}

impl Renderer<'_> {
    /// The radiance (and error estimate) of every pixel into the output buffers.
    pub(super) fn resolve_pass(&self, rec: &mut Recorder, push: &PushConstants) {
        self.dispatch_pass(rec, PassId::Resolve, push, None, None);
    }
}
