//! Host side of shaders/photon_pass.comp.

use crate::gpu::{PassTimer, Recorder};
use crate::interface::PushConstants;

use super::Renderer;

impl Renderer<'_> {
    /// Emits and traces `photons_per_iteration` photon paths (the workgroups `groups` of them,
    /// None: all), storing a photon at every diffuse or glossy hit.
    pub(super) fn photon_pass(
        &self,
        rec: &mut Recorder,
        push: &PushConstants,
        groups: Option<(u32, u32)>,
        timer: Option<&mut PassTimer>,
    ) {
        let invocations = photon_invocations(self.frame.photons_per_pass);
        let pipeline = &self.pipelines.photon_pass;
        self.dispatch_in_chunks(rec, pipeline, push, invocations, groups, timer);
    }
}

/// Photon paths one invocation traces in turn (path regeneration keeps SIMD lanes busy despite
/// Russian roulette). Kept small: llvmpipe ends any shader loop after 65535 iterations, counting
/// the BVH traversal and grid scans nested inside, so an invocation's whole sequence of paths
/// must stay well inside that (tests/stress.rs found 16 paths of depth 64 cut short;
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
