//! The photon pass (shaders/photon_pass.comp): photon paths from the lights, a photon stored
//! at every diffuse or glossy hit. Owns the photon buffer, whose size follows the photon
//! capacity (photon_grid.rs).

use crate::gpu::{PassTimer, Recorder};
use crate::interface::{FrameConstants, PhotonHit, PushConstants, BINDING_PHOTONS};
use crate::shaders;

use super::passes::{no_buffers, Invocations, Pass, PassId, PlannedBuffer};
use super::{RenderPlan, Renderer};

pub(super) const PASS: Pass = Pass {
    id: PassId::PhotonPass,
    name: "photon_pass",
    spirv: shaders::PHOTON_PASS,
    workgroup_size: None,
    invocations: Invocations::PhotonPaths,
    timed_spans: 1,
    buffers: no_buffers,
    capacity_buffers,
    lasting: &[],
    zeroed_each_iteration: &[],
    schedule,
};

fn capacity_buffers(frame: &FrameConstants) -> Vec<PlannedBuffer> {
    vec![(
        BINDING_PHOTONS,
        "photons",
        frame.photon_capacity as u64 * std::mem::size_of::<PhotonHit>() as u64,
    )]
}

fn schedule(_: &RenderPlan) -> Option<String> {
    Some("every iteration, photons stored at diffuse and glossy hits".into())
}

impl Renderer<'_> {
    /// Emits and traces `photons_per_pass` photon paths (the workgroups `groups` of them,
    /// None: all), storing a photon at every diffuse or glossy hit.
    pub(super) fn photon_pass(
        &self,
        rec: &mut Recorder,
        push: &PushConstants,
        groups: Option<(u32, u32)>,
        timer: Option<&mut PassTimer>,
    ) {
        self.dispatch_pass(rec, PassId::PhotonPass, push, groups, timer);
    }
}

/// Photon paths one invocation traces in turn (path regeneration keeps SIMD lanes busy despite
/// Russian roulette). Kept small: llvmpipe ends any shader loop after 65535 iterations, counting
/// the BVH traversal and grid scans nested inside, so an invocation's whole sequence of paths
/// must stay well inside that (tests/stress_device.rs found 16 paths of depth 64 cut short;
/// `check_paths_done` reports any that still are).
pub const PATHS_PER_INVOCATION: u32 = 1;

/// Invocations of the photon pass: `PATHS_PER_INVOCATION` paths each, at least 1024 (or all
/// photons, if fewer).
pub(super) fn photon_invocations(photons: u32) -> u32 {
    photons
        .div_ceil(PATHS_PER_INVOCATION)
        .max(1024)
        .min(photons)
}
