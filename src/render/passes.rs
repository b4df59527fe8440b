//! The passes of an iteration as one table, `PASSES`. Each pass module (camera_pass.rs,
//! direct_pass.rs, photon_pass.rs, photon_grid.rs, photon_gather.rs, resolve.rs) declares its
//! [`Pass`] (shader, workgroup size, what its invocations run over, the buffers it owns and
//! zeroes, how often it runs) next to the `Renderer` method that records it. The pipelines
//! (mod.rs), the buffer plan (resources.rs), the device-limit check (limits.rs), the sizes of
//! bounded dispatches (batches.rs), the timestamp pool and `sppm info`'s pass rows (plan.rs) all
//! read this table; `Renderer::record_iteration` runs the passes' stages top to bottom.

use super::*;

/// A pass's place in `PASSES` (and in `Pipelines`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum PassId {
    CameraPass,
    DirectPass,
    PhotonPass,
    PhotonCount,
    GridScan,
    PhotonScatter,
    PhotonGather,
    Resolve,
}

/// Every pass, in the order of `PassId` and of an iteration (resolve: when an image is wanted).
pub(super) const PASSES: [&Pass; 8] = [
    &camera_pass::PASS,
    &direct_pass::PASS,
    &photon_pass::PASS,
    &photon_grid::PHOTON_COUNT,
    &photon_grid::GRID_SCAN,
    &photon_grid::PHOTON_SCATTER,
    &photon_gather::PASS,
    &resolve::PASS,
];

/// One compute pass: one `shaders/NAME.comp` and what the host needs to run it.
pub(super) struct Pass {
    pub id: PassId,
    /// The shader's name: pipeline debug name, timer label and `sppm info` row.
    pub name: &'static str,
    pub spirv: &'static [u8],
    /// The build that times its sections with the subgroup clock (`RenderSettings::
    /// section_clocks`, `sppm bench`); None: the pass has none.
    pub section_clocks_spirv: Option<&'static [u8]>,
    /// None: the plan's `--workgroup-size`.
    pub workgroup_size: Option<u32>,
    pub invocations: Invocations,
    /// Timestamp spans one run records (grid_scan: one per phase; resolve is not timed).
    pub timed_spans: u32,
    /// The buffers the pass owns (it is their main writer), sized once per render.
    pub buffers: fn(&BufferSizing) -> Vec<PlannedBuffer>,
    /// The buffers it owns whose size follows the photon capacity (re-made when it grows).
    pub capacity_buffers: fn(&FrameConstants) -> Vec<PlannedBuffer>,
    /// Its buffers that hold the state lasting across iterations: copied aside at the start
    /// of every submission, so that one whose photons overflowed can be run again.
    pub lasting: &'static [u32],
    /// Its buffers zeroed at the start of every iteration, before the first pass.
    pub zeroed_each_iteration: &'static [u32],
    /// How often it runs under `plan`, for `sppm info`; None: not in this mode.
    pub schedule: fn(&RenderPlan) -> Option<String>,
}

/// (binding, debug name, bytes) of one buffer.
pub type PlannedBuffer = (u32, &'static str, u64);

/// What the passes' buffer sizes follow: the frame constants (sizes, capacities) and the plan.
pub(super) struct BufferSizing<'s> {
    pub frame: &'s FrameConstants,
    pub plan: &'s RenderPlan,
}

impl BufferSizing<'_> {
    /// Bytes of one `T` per hit point.
    pub fn per_hit_point<T>(&self) -> u64 {
        self.frame.hit_point_count as u64 * std::mem::size_of::<T>() as u64
    }

    /// Bytes of one `T` per hit point when the render estimates its error, else 16 (a binding
    /// must point at some buffer).
    pub fn per_hit_point_with_error<T>(&self) -> u64 {
        if self.plan.error_estimate {
            self.per_hit_point::<T>()
        } else {
            16
        }
    }
}

/// Paths (photon paths in the photon pass, hit points' camera paths in the camera pass) one
/// invocation traces in turn on a CPU device (path regeneration: a SIMD batch runs until its
/// longest path ends, and one Russian-roulette path per lane left most lanes idle). A GPU has
/// lanes enough for one path each. Whatever the count, each path's random numbers depend only
/// on its index and the gather's sums on no order, so the image is the same.
pub const CPU_PATHS_PER_INVOCATION: u32 = 32;

/// Paths per invocation to start with on `device_type`.
pub(super) fn initial_paths_per_invocation(device_type: ash::vk::PhysicalDeviceType) -> u32 {
    match device_type {
        ash::vk::PhysicalDeviceType::CPU => CPU_PATHS_PER_INVOCATION,
        _ => 1,
    }
}

/// Invocations of a pass that traces `paths` with `per_invocation` each: at least 1024 (or
/// one per path, if fewer).
pub(super) fn regenerated_invocations(paths: u32, per_invocation: u32) -> u32 {
    paths.div_ceil(per_invocation.max(1)).max(1024).min(paths)
}

/// What a pass's invocations run over.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Invocations {
    /// One per hit point (per pixel in SPPM and PM), in dispatches of bounded time.
    HitPoints,
    /// `regenerated_invocations` of the photon paths, in dispatches of bounded time.
    PhotonPaths,
    /// One per photon the buffers hold.
    PhotonSlots,
    /// One workgroup per `SCAN_TILE` hash cells (grid_scan's phases 0 and 2; phase 1 is one).
    ScanTiles,
    /// One per pixel.
    Pixels,
    /// `regenerated_invocations` of the hit points' camera paths, in dispatches of bounded time.
    CameraPaths,
}

impl Invocations {
    /// Whether the pass runs as dispatches of bounded time (`--max-dispatch-ms`,
    /// bounded_dispatch.rs), sized from its measured time per invocation.
    pub fn bounded(self) -> bool {
        matches!(
            self,
            Invocations::HitPoints | Invocations::PhotonPaths | Invocations::CameraPaths
        )
    }

    /// Invocations of one run under `frame`.
    pub fn count(self, frame: &FrameConstants, workgroup_size: u32) -> u32 {
        match self {
            Invocations::HitPoints => frame.hit_point_count,
            Invocations::PhotonPaths => {
                regenerated_invocations(frame.photons_per_pass, frame.photon_paths_per_invocation)
            }
            Invocations::PhotonSlots => frame.photon_capacity,
            Invocations::ScanTiles => frame.hash_cells / SCAN_TILE * workgroup_size,
            Invocations::Pixels => frame.pixel_count,
            Invocations::CameraPaths => {
                regenerated_invocations(frame.hit_point_count, frame.camera_paths_per_invocation)
            }
        }
    }
}

impl Pass {
    /// The workgroup size it runs with under `plan`.
    pub fn workgroup_size(&self, plan: &RenderPlan) -> u32 {
        self.workgroup_size.unwrap_or(plan.workgroup_size)
    }

    /// Workgroups of one run (of one dispatch, were it not bounded) under `frame`.
    pub fn workgroups(&self, frame: &FrameConstants, plan: &RenderPlan) -> u64 {
        let size = self.workgroup_size(plan);
        (self.invocations.count(frame, size) as u64).div_ceil(size as u64)
    }
}

/// The pass whose pipeline is named `name`.
pub(super) fn pass_named(name: &str) -> Option<&'static Pass> {
    PASSES.iter().copied().find(|p| p.name == name)
}

/// Timestamp spans one iteration records at most (PPM's first: the camera and direct passes).
pub(super) fn timed_spans_per_iteration() -> u32 {
    PASSES.iter().map(|p| p.timed_spans).sum()
}

/// Every buffer the passes own, in table order.
pub(super) fn pass_buffers(sizing: &BufferSizing) -> Vec<PlannedBuffer> {
    PASSES
        .iter()
        .flat_map(|p| {
            let mut owned = (p.buffers)(sizing);
            owned.extend((p.capacity_buffers)(sizing.frame));
            owned
        })
        .collect()
}

/// The buffers whose size follows the photon capacity.
pub(super) fn capacity_buffers(frame: &FrameConstants) -> Vec<PlannedBuffer> {
    PASSES
        .iter()
        .flat_map(|p| (p.capacity_buffers)(frame))
        .collect()
}

/// The buffers holding the state that lasts across iterations, in binding order (the order a
/// checkpoint stores them in).
pub(super) fn lasting_bindings() -> Vec<u32> {
    let mut bindings: Vec<u32> = PASSES
        .iter()
        .flat_map(|p| p.lasting.iter().copied())
        .collect();
    bindings.sort_unstable();
    bindings
}

/// Owns no buffer.
pub(super) fn no_buffers(_: &BufferSizing) -> Vec<PlannedBuffer> {
    Vec::new()
}

/// Owns no buffer sized by the photon capacity.
pub(super) fn no_capacity_buffers(_: &FrameConstants) -> Vec<PlannedBuffer> {
    Vec::new()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn invocations_take_the_paths_per_invocation_down_to_1024_or_every_path() {
        assert_eq!(regenerated_invocations(524_288, 16), 32_768);
        assert_eq!(regenerated_invocations(524_288, 1), 524_288);
        // At least 1024 invocations: fewer leave a device's cores idle.
        assert_eq!(regenerated_invocations(16_384, 16), 1024);
        // Never more invocations than paths, and 0 treated as 1.
        assert_eq!(regenerated_invocations(100, 16), 100);
        assert_eq!(regenerated_invocations(5000, 0), 5000);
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

    #[test]
    fn the_table_is_in_pass_id_order_with_one_name_each() {
        for (index, pass) in PASSES.iter().enumerate() {
            assert_eq!(pass.id as usize, index, "{} out of place", pass.name);
            assert_eq!(pass_named(pass.name).map(|p| p.id), Some(pass.id));
        }
    }

    #[test]
    fn every_pass_has_its_shader_and_no_buffer_has_two_owners() {
        for pass in PASSES {
            assert!(
                crate::shaders::ALL
                    .iter()
                    .any(|(name, spirv)| *name == pass.name && *spirv == pass.spirv),
                "{} is not shaders/{}.comp",
                pass.name,
                pass.name
            );
        }
        let frame = FrameConstants {
            hit_point_count: 16,
            pixel_count: 16,
            photons_per_pass: 64,
            photon_capacity: 256,
            grid_entry_capacity: 512,
            hash_cells: SCAN_TILE,
            ..FrameConstants::default()
        };
        let path =
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/cornell/scene.gltf");
        let scene = Scene::load(&path, None).expect("the bundled cornell box loads");
        let settings = RenderSettings {
            error_estimate: true,
            ..RenderSettings::default()
        };
        let plan = RenderPlan::new(&scene, &settings);
        let mut bindings: Vec<u32> = pass_buffers(&BufferSizing {
            frame: &frame,
            plan: &plan,
        })
        .iter()
        .map(|(binding, _, _)| *binding)
        .collect();
        let count = bindings.len();
        bindings.sort_unstable();
        bindings.dedup();
        assert_eq!(bindings.len(), count, "a binding with two owners");
    }
}
