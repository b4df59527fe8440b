//! The photon pass (shaders/photon_pass.comp): photon paths from the lights, a photon stored
//! at every diffuse or glossy hit. Owns the photon buffer, whose size follows the photon
//! capacity (photon_grid.rs).

use crate::gpu::{PassTimer, Recorder};
use crate::interface::{Counters, FrameConstants, PhotonHit, PushConstants, BINDING_PHOTONS};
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

/// Photon paths one invocation traces in turn on a CPU device (path regeneration: a SIMD batch
/// runs until its longest path ends, and one Russian-roulette path per lane left most lanes
/// idle). A GPU has lanes enough for one path each. Whatever the count, each path's random
/// numbers depend only on its index and the gather's sums on no order, so the image is the same.
pub const CPU_PATHS_PER_INVOCATION: u32 = 32;

/// Paths per invocation to start with on `device_type`.
pub(super) fn initial_paths_per_invocation(device_type: ash::vk::PhysicalDeviceType) -> u32 {
    match device_type {
        ash::vk::PhysicalDeviceType::CPU => CPU_PATHS_PER_INVOCATION,
        _ => 1,
    }
}

/// Invocations of the photon pass (and of the camera pass, with hit points for photons):
/// `per_invocation` paths each, at least 1024 (or all photons, if fewer).
pub(super) fn photon_invocations(photons: u32, per_invocation: u32) -> u32 {
    photons
        .div_ceil(per_invocation.max(1))
        .max(1024)
        .min(photons)
}

impl Renderer<'_> {
    /// Whether the last submission's photon paths were cut short while an invocation traced
    /// several: llvmpipe ends any shader loop after 65535 iterations, counting the BVH traversal
    /// nested inside, so a long sequence of deep paths can pass it. The submission is then run
    /// again with half as many paths per invocation (`check_paths_done` reports a shortfall at
    /// one path per invocation as an error).
    pub(super) fn photon_paths_cut_short(&self, counters: &Counters, iterations: u32) -> bool {
        let launched = iterations as u64 * self.settings.photons_per_iteration as u64;
        self.frame.photon_paths_per_invocation > 1 && (counters.photon_paths_done as u64) < launched
    }

    /// Halves the photon paths per invocation (after `photon_paths_cut_short`).
    pub(super) fn halve_paths_per_invocation(&mut self) {
        self.frame.photon_paths_per_invocation =
            (self.frame.photon_paths_per_invocation / 2).max(1);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn invocations_take_the_paths_per_invocation_down_to_1024_or_every_photon() {
        assert_eq!(photon_invocations(524_288, 16), 32_768);
        assert_eq!(photon_invocations(524_288, 1), 524_288);
        // At least 1024 invocations: fewer leave a device's cores idle.
        assert_eq!(photon_invocations(16_384, 16), 1024);
        // Never more invocations than photons, and 0 treated as 1.
        assert_eq!(photon_invocations(100, 16), 100);
        assert_eq!(photon_invocations(5000, 0), 5000);
    }

    #[test]
    fn cpu_devices_start_with_several_paths_per_invocation_gpus_with_one() {
        use ash::vk::PhysicalDeviceType as Kind;
        assert_eq!(
            initial_paths_per_invocation(Kind::CPU),
            CPU_PATHS_PER_INVOCATION
        );
        for kind in [
            Kind::DISCRETE_GPU,
            Kind::INTEGRATED_GPU,
            Kind::VIRTUAL_GPU,
            Kind::OTHER,
        ] {
            assert_eq!(initial_paths_per_invocation(kind), 1);
        }
    }
}
