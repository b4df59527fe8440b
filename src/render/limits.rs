//! The device limits a render must fit: photon buffer ranges, workgroup counts per dispatch,
//! and the check that every path launched in a submission reached its end.

use super::*;

/// The device's bounds on the photon buffers.
pub(super) fn photon_limits(ctx: &GpuContext, settings: &RenderSettings) -> PhotonLimits {
    PhotonLimits {
        max_range: ctx.limits.max_storage_buffer_range as u64,
        max_allocation: ctx.max_allocation_bytes,
        max_invocations: ctx.limits.max_compute_work_group_count[0] as u64
            * settings.workgroup_size as u64,
        max_texels: ctx.limits.max_texel_buffer_elements as u64,
        max_hash_cells: ctx.faults.hash_cells().unwrap_or(u64::MAX),
    }
}

/// Every pass's dispatch must fit maxComputeWorkGroupCount[0] (65535 on many devices); the
/// passes of bounded time are checked as one dispatch, which they are without
/// `--max-dispatch-ms`.
pub(super) fn check_dispatch_limits(
    ctx: &GpuContext,
    settings: &RenderSettings,
    frame: &FrameConstants,
    plan: &RenderPlan,
) -> Result<(), RenderError> {
    let limit = ctx.limits.max_compute_work_group_count[0] as u64;
    let too_many = PASSES
        .iter()
        .map(|pass| (pass.name, pass.workgroups(frame, plan)))
        .find(|(_, groups)| *groups > limit);
    match too_many {
        Some((pass, groups)) => Err(RenderError::Settings(SettingsError(format!(
            "{}x{} pixels ({} hit points) and {} photon paths an iteration need {groups} workgroups in {pass} at one path an invocation, more than the device's maxComputeWorkGroupCount of {limit}; render a smaller image or fewer --photons, raise --workgroup-size or use fewer --hit-points-per-pixel",
            settings.width, settings.height, frame.hit_point_count, settings.photons_per_iteration
        )))),
        None => Ok(()),
    }
}

/// Every camera and photon path launched in a submission must have reached an end. A device
/// that stops long shader loops (Mesa's llvmpipe ends any loop after 65535 iterations, inner
/// loops included) would otherwise drop light without a trace.
pub(super) fn check_paths_done(
    counters: &Counters,
    camera: u64,
    photons: u64,
    gathers: u64,
) -> Result<(), RenderError> {
    let (camera_done, photons_done, gathers_done) = (
        counters.camera_paths_done as u64,
        counters.photon_paths_done as u64,
        counters.gather_points_done as u64,
    );
    if gathers_done != gathers {
        return Err(CutShort::Gathers {
            ended: gathers - gathers_done.min(gathers),
            total: gathers,
        }
        .into());
    }
    if camera_done == camera && photons_done == photons {
        return Ok(());
    }
    Err(CutShort::Paths {
        camera_ended: camera - camera_done.min(camera),
        camera,
        photons_ended: photons - photons_done.min(photons),
        photons,
    }
    .into())
}
