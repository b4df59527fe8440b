//! GPU buffers of one render: the scene (triangles in BVH order, the BVH image of triangles and
//! nodes, materials, lights with their power CDF), per-pixel state that lasts across iterations,
//! and per-pass buffers allocated once at their largest size (DESIGN.md §3).

use ash::vk;

use crate::gpu::{
    DescriptorBindings, GpuBuffer, GpuContext, GpuError, GpuImage, Recorder, TEXEL_BYTES,
};
use crate::interface::*;

use super::frame::frame_constants;
use super::passes::{
    capacity_buffers, lasting_bindings, pass_buffers, BufferSizing, PlannedBuffer,
};
use super::photon_grid::{PhotonCapacity, PhotonLimits};
use super::{passes, DeviceLimitError, RenderError, RenderPlan, RenderSettings, SceneData};
use crate::scene::Scene;

/// Every buffer of a render, in binding order, and the BVH image.
pub struct RenderBuffers {
    /// Indexed by binding; `None` at `BINDING_BVH_TEXELS`, which is `bvh_texels`, and at the
    /// texel views (`TEXEL_VIEWS`), which are views of other bindings' buffers.
    pub buffers: Vec<Option<GpuBuffer>>,
    pub bvh_texels: Option<GpuImage>,
    /// Copies of the `lasting_bindings()` buffers, in that order.
    pub snapshots: Vec<GpuBuffer>,
}

impl RenderBuffers {
    /// The buffer at `binding`, which must be a buffer binding (not `BINDING_BVH_TEXELS` or a
    /// texel view).
    pub fn get(&self, binding: u32) -> &GpuBuffer {
        match self.buffers.get(binding as usize) {
            Some(Some(buffer)) => buffer,
            _ => panic!("binding {binding} holds no buffer"),
        }
    }

    /// Records copies of the lasting state into the snapshots (`restore` copies them back).
    pub fn record_snapshot(&self, rec: &mut Recorder, restore: bool) {
        for (binding, copy) in lasting_bindings().iter().zip(&self.snapshots) {
            let live = self.get(*binding);
            if restore {
                rec.copy_buffer(copy, 0, live, 0, live.size);
            } else {
                rec.copy_buffer(live, 0, copy, 0, live.size);
            }
        }
    }

    /// Replaces the photon and grid buffers with ones of the sizes `capacity_buffers(frame)`
    /// gives and points their bindings at them. The device must be idle.
    pub fn resize_photon_buffers(
        &mut self,
        ctx: &GpuContext,
        bindings: &DescriptorBindings,
        frame: &FrameConstants,
    ) -> Result<(), GpuError> {
        for (binding, name, size) in &capacity_buffers(frame) {
            let slot = &mut self.buffers[*binding as usize];
            if let Some(old) = slot.take() {
                ctx.destroy_buffer(old);
            }
            let buffer = slot.insert(create_buffer_for(ctx, *binding, name, *size)?);
            bind_buffer_and_views(ctx, bindings, *binding, buffer);
        }
        Ok(())
    }

    /// Destroys everything in reverse binding order.
    pub fn destroy(self, ctx: &GpuContext) {
        for snapshot in self.snapshots.into_iter().rev() {
            ctx.destroy_buffer(snapshot);
        }
        let mut image = self.bvh_texels;
        for (binding, buffer) in self.buffers.into_iter().enumerate().rev() {
            match buffer {
                Some(buffer) => ctx.destroy_buffer(buffer),
                None if binding as u32 == BINDING_BVH_TEXELS => {
                    if let Some(image) = image.take() {
                        ctx.destroy_image(image);
                    }
                }
                None => {}
            }
        }
        // Created but not yet recorded in `buffers` (a failed upload).
        if let Some(image) = image {
            ctx.destroy_image(image);
        }
    }
}

/// Buffers that may be larger than maxStorageBufferRange (128 MiB on lavapipe, where 48-byte
/// grid entries would otherwise cap a pass at 2.8 million): bounded by maxTexelBufferElements
/// and maxMemoryAllocationSize. The passes reach them through their texel views (`TEXEL_VIEWS`),
/// but for photon_scatter, which writes the grid entries through the storage binding when the
/// buffer lies within that range (`Renderer::entries_past_storage_range`).
pub const PAST_RANGE_BUFFERS: [u32; 2] = [BINDING_PHOTONS, BINDING_GRID_ENTRIES];

/// The storage texel buffer views over other bindings' buffers: (view binding, buffer binding,
/// texel format). The passes read the photons, grid entries and cells, materials, lights and
/// the grid-level counters through them (docs/passes.md, "Texel reads"): on lavapipe
/// an image load fetches each lane's 16 bytes with one vector load, where a storage-buffer load
/// loops over the lanes once per component (Mesa's gallivm `emit_load_mem`).
pub const TEXEL_VIEWS: [(u32, u32, vk::Format); 7] = [
    (
        BINDING_PHOTON_TEXELS,
        BINDING_PHOTONS,
        vk::Format::R32G32B32A32_UINT,
    ),
    (
        BINDING_GRID_ENTRY_TEXELS,
        BINDING_GRID_ENTRIES,
        vk::Format::R32G32B32A32_UINT,
    ),
    (
        BINDING_MATERIAL_TEXELS,
        BINDING_MATERIALS,
        vk::Format::R32G32B32A32_SFLOAT,
    ),
    (
        BINDING_LIGHT_TEXELS,
        BINDING_LIGHTS,
        vk::Format::R32G32B32A32_SFLOAT,
    ),
    (
        BINDING_GRID_COUNT_TEXELS,
        BINDING_GRID_COUNT,
        vk::Format::R32_UINT,
    ),
    (
        BINDING_GRID_END_TEXELS,
        BINDING_GRID_END,
        vk::Format::R32_UINT,
    ),
    (
        BINDING_COUNTER_TEXELS,
        BINDING_COUNTERS,
        vk::Format::R32_UINT,
    ),
];

/// Bytes of one texel of a `TEXEL_VIEWS` format.
pub fn view_texel_bytes(format: vk::Format) -> u64 {
    match format {
        vk::Format::R32_SFLOAT | vk::Format::R32_UINT => 4,
        _ => 16,
    }
}

fn is_texel_view(binding: u32) -> bool {
    TEXEL_VIEWS.iter().any(|(view, _, _)| *view == binding)
}

/// The buffer of `binding`: with a texel view where `TEXEL_VIEWS` names one over it.
pub fn create_buffer_for(
    ctx: &GpuContext,
    binding: u32,
    name: &str,
    size: u64,
) -> Result<GpuBuffer, GpuError> {
    match TEXEL_VIEWS.iter().find(|(_, source, _)| *source == binding) {
        Some((_, _, format)) => ctx.create_texel_storage_buffer(name, size, *format),
        None => ctx.create_storage_buffer(name, size),
    }
}

/// Binds `buffer` (made by `create_buffer_for(binding, ..)`) at `binding` and its texel view
/// at the views `TEXEL_VIEWS` names over it.
pub fn bind_buffer_and_views(
    ctx: &GpuContext,
    bindings: &DescriptorBindings,
    binding: u32,
    buffer: &GpuBuffer,
) {
    // A buffer that may pass maxStorageBufferRange: its storage binding covers what that range
    // allows (all of it, or none of it is written through the binding).
    let range = match PAST_RANGE_BUFFERS.contains(&binding) {
        true => buffer.size.min(ctx.limits.max_storage_buffer_range as u64),
        false => vk::WHOLE_SIZE,
    };
    let kind = vk::DescriptorType::STORAGE_BUFFER;
    bindings.bind_buffer_range(ctx, binding, kind, buffer, range);
    for (view_binding, _, _) in TEXEL_VIEWS.iter().filter(|(_, b, _)| *b == binding) {
        if let Some(view) = buffer.texel_view {
            bindings.bind_texel_buffer(ctx, *view_binding, view);
        }
    }
}

/// Every binding is a storage buffer but the BVH image and the texel views. The frame constants
/// too, not a uniform buffer: lavapipe (Mesa 22.3) inlines uniform-buffer values into a shader
/// and keeps every such variant until the pipeline is destroyed, recompiling it at each bind
/// (650 KB a camera pass; see `tests/memory_growth_device.rs`).
pub fn descriptor_kinds() -> Vec<vk::DescriptorType> {
    (0..BINDING_COUNT)
        .map(|b| {
            if b == BINDING_BVH_TEXELS {
                vk::DescriptorType::STORAGE_IMAGE
            } else if is_texel_view(b) {
                vk::DescriptorType::STORAGE_TEXEL_BUFFER
            } else {
                vk::DescriptorType::STORAGE_BUFFER
            }
        })
        .collect()
}

/// (binding, debug name, bytes) of every buffer a render allocates: the frame constants, the
/// counters and the scene's here, then each pass's own (`Pass::buffers`, at their largest size).
/// `sppm info` prints this as the device memory plan.
/// Long (about 80 lines) because it is a table, one entry per scene buffer.
pub fn buffer_plan(
    scene: &SceneData,
    frame: &FrameConstants,
    render_plan: &RenderPlan,
) -> Vec<PlannedBuffer> {
    use std::mem::size_of;
    /// Bytes of `slice`, at least 16: a buffer the scene does not need (no environment map,
    /// textures, shading normals, COLOR_0 or normal maps) is a placeholder a binding points at.
    fn bytes_of<T>(slice: &[T]) -> u64 {
        (std::mem::size_of_val(slice) as u64).max(16)
    }
    let mut plan = vec![
        (
            BINDING_FRAME,
            "frame constants",
            size_of::<FrameConstants>() as u64,
        ),
        (
            BINDING_TRIANGLES,
            "triangles",
            (scene.triangles.len() * size_of::<GpuTriangle>()) as u64,
        ),
        (
            BINDING_BVH_TEXELS,
            "bvh image",
            scene.bvh_texels.len() as u64 * TEXEL_BYTES,
        ),
        (
            BINDING_MATERIALS,
            "materials",
            (scene.materials.len() * size_of::<GpuMaterial>()) as u64,
        ),
        (
            BINDING_LIGHTS,
            "lights",
            (scene.lights.len() * size_of::<GpuLight>()) as u64,
        ),
        (BINDING_COUNTERS, "counters", size_of::<Counters>() as u64),
        (
            BINDING_ENVIRONMENT_TEXELS,
            "environment map",
            bytes_of(&scene.environment_texels),
        ),
        (
            BINDING_ENVIRONMENT_CDF,
            "environment map CDF",
            bytes_of(&scene.environment_cdf),
        ),
        (
            BINDING_TEXCOORDS,
            "texture coordinates",
            bytes_of(&scene.triangle_uvs),
        ),
        (
            BINDING_TEXTURE_ATLAS,
            "texture atlas",
            bytes_of(&scene.atlas_texels),
        ),
        (
            BINDING_SHADING_NORMALS,
            "shading normals",
            bytes_of(&scene.triangle_normals),
        ),
        (
            BINDING_VERTEX_COLORS,
            "vertex colours",
            bytes_of(&scene.triangle_colors),
        ),
        (
            BINDING_TANGENTS,
            "tangents",
            bytes_of(&scene.triangle_tangents),
        ),
    ];
    // The passes' own buffers (src/render/passes.rs); the plan is in binding order
    // (`RenderBuffers::buffers` is indexed by binding). The texel views own no memory.
    plan.extend(pass_buffers(&BufferSizing {
        frame,
        plan: render_plan,
    }));
    plan.extend([
        (
            BINDING_PHOTON_TEXELS,
            "photon texels (a view of photons)",
            0,
        ),
        (
            BINDING_GRID_ENTRY_TEXELS,
            "grid entry texels (a view of grid entries)",
            0,
        ),
        (
            BINDING_MATERIAL_TEXELS,
            "material texels (a view of materials)",
            0,
        ),
        (BINDING_LIGHT_TEXELS, "light texels (a view of lights)", 0),
        (
            BINDING_GRID_COUNT_TEXELS,
            "grid count texels (a view of photon grid counts)",
            0,
        ),
        (
            BINDING_GRID_END_TEXELS,
            "grid end texels (a view of photon grid ends)",
            0,
        ),
        (
            BINDING_COUNTER_TEXELS,
            "counter texels (a view of counters)",
            0,
        ),
    ]);
    plan.sort_by_key(|(binding, _, _)| *binding);
    plan
}

/// The buffers of one entry per triangle (`GpuTriangle`, shading normals, texture coordinates).
const PER_TRIANGLE_BINDINGS: [u32; 3] = [
    BINDING_TRIANGLES,
    BINDING_SHADING_NORMALS,
    BINDING_TEXCOORDS,
];

/// Allocates and fills every buffer and points the descriptor set at them.
pub fn create_buffers(
    ctx: &GpuContext,
    bindings: &DescriptorBindings,
    scene: &SceneData,
    frame: &FrameConstants,
    plan: &RenderPlan,
) -> Result<RenderBuffers, RenderError> {
    let sizes = buffer_plan(scene, frame, plan);
    check_buffer_ranges(ctx, &sizes, scene, frame)?;
    let bvh_rows = (scene.bvh_texels.len() / BVH_TEXELS_WIDTH as usize) as u32;
    let max_dimension = ctx.limits.max_image_dimension2_d;
    if BVH_TEXELS_WIDTH > max_dimension || bvh_rows > max_dimension {
        return Err(DeviceLimitError {
            what: "the BVH image".into(),
            needs: format!("{BVH_TEXELS_WIDTH}x{bvh_rows} texels"),
            limit: "maxImageDimension2D",
            allowed: max_dimension.to_string(),
            advice: "the scene has too many triangles".into(),
        }
        .into());
    }
    let mut render_buffers = RenderBuffers {
        buffers: Vec::with_capacity(sizes.len()),
        bvh_texels: None,
        snapshots: Vec::new(),
    };
    if let Err(e) = allocate_and_fill(ctx, &mut render_buffers, sizes, bvh_rows, scene, frame) {
        render_buffers.destroy(ctx);
        return Err(e.into());
    }
    for binding in 0..BINDING_COUNT {
        match &render_buffers.bvh_texels {
            Some(image) if binding == BINDING_BVH_TEXELS => {
                bindings.bind_storage_image(ctx, binding, image)
            }
            _ if is_texel_view(binding) => {}
            _ => bind_buffer_and_views(ctx, bindings, binding, render_buffers.get(binding)),
        }
    }
    Ok(render_buffers)
}

/// Every buffer must fit maxStorageBufferRange: an error names the one that does not, and what
/// makes it large (the scene's triangles or the image's hit points).
fn check_buffer_ranges(
    ctx: &GpuContext,
    sizes: &[PlannedBuffer],
    scene: &SceneData,
    frame: &FrameConstants,
) -> Result<(), DeviceLimitError> {
    let max_range = ctx.limits.max_storage_buffer_range as u64;
    let max_texels = ctx.limits.max_texel_buffer_elements as u64;
    let texels = |binding: u32, size: u64| {
        TEXEL_VIEWS
            .iter()
            .find(|(_, source, _)| *source == binding)
            .map_or(0, |(_, _, format)| size / view_texel_bytes(*format))
    };
    let over_texels = sizes
        .iter()
        .find(|(b, _, size)| texels(*b, *size) > max_texels);
    if let Some((binding, name, size)) = over_texels {
        return Err(DeviceLimitError {
            what: format!("the texel view of buffer {name:?}"),
            needs: format!("{} texels", texels(*binding, *size)),
            limit: "maxTexelBufferElements",
            allowed: max_texels.to_string(),
            advice: "use fewer --photons per iteration".to_string(),
        });
    }
    let Some((binding, name, size)) = sizes.iter().find(|(b, _, size)| {
        let past_range = PAST_RANGE_BUFFERS.contains(b);
        *b != BINDING_FRAME && *b != BINDING_BVH_TEXELS && !past_range && *size > max_range
    }) else {
        return Ok(());
    };
    // The per-triangle buffers grow with the scene, the others with the image.
    let (what, advice) = if PER_TRIANGLE_BINDINGS.contains(binding) {
        (
            format!("{} triangles", scene.triangles.len()),
            format!(
                "the scene has too many triangles for this device (at most {} in this buffer)",
                max_range / (*size / scene.triangles.len().max(1) as u64).max(1)
            ),
        )
    } else {
        (
            format!("{} hit points", frame.hit_point_count),
            "render a smaller image or use fewer --hit-points-per-pixel".to_string(),
        )
    };
    Err(DeviceLimitError {
        what: format!("buffer {name:?}"),
        needs: format!("{size} bytes ({what})"),
        limit: "maxStorageBufferRange",
        allowed: max_range.to_string(),
        advice,
    })
}

/// Creates the buffers of `sizes` (in binding order) and the BVH image, the snapshots of the
/// lasting state, uploads the scene and zeroes the state (on error the caller destroys what
/// was made).
fn allocate_and_fill(
    ctx: &GpuContext,
    render_buffers: &mut RenderBuffers,
    sizes: Vec<PlannedBuffer>,
    bvh_rows: u32,
    scene: &SceneData,
    frame: &FrameConstants,
) -> Result<(), GpuError> {
    for (binding, name, size) in sizes {
        let buffer = if binding == BINDING_BVH_TEXELS {
            let image = ctx.create_texel_image(name, BVH_TEXELS_WIDTH, bvh_rows)?;
            let image = render_buffers.bvh_texels.insert(image);
            ctx.upload_image(image, &scene.bvh_texels)?;
            None
        } else if is_texel_view(binding) {
            None
        } else {
            Some(create_buffer_for(ctx, binding, name, size)?)
        };
        render_buffers.buffers.push(buffer);
    }
    for binding in lasting_bindings() {
        let size = render_buffers.get(binding).size;
        let snapshot = ctx.create_storage_buffer("state snapshot", size)?;
        render_buffers.snapshots.push(snapshot);
    }
    let buffers = &*render_buffers;
    // An empty list (no environment map, textures, ...) leaves its placeholder as it is.
    let uploads: [(u32, &[u8]); 11] = [
        (BINDING_FRAME, bytemuck::bytes_of(frame)),
        (BINDING_TRIANGLES, bytemuck::cast_slice(&scene.triangles)),
        (BINDING_MATERIALS, bytemuck::cast_slice(&scene.materials)),
        (BINDING_LIGHTS, bytemuck::cast_slice(&scene.lights)),
        (
            BINDING_ENVIRONMENT_TEXELS,
            bytemuck::cast_slice(&scene.environment_texels),
        ),
        (
            BINDING_ENVIRONMENT_CDF,
            bytemuck::cast_slice(&scene.environment_cdf),
        ),
        (BINDING_TEXCOORDS, bytemuck::cast_slice(&scene.triangle_uvs)),
        (
            BINDING_TEXTURE_ATLAS,
            bytemuck::cast_slice(&scene.atlas_texels),
        ),
        (
            BINDING_SHADING_NORMALS,
            bytemuck::cast_slice(&scene.triangle_normals),
        ),
        (
            BINDING_VERTEX_COLORS,
            bytemuck::cast_slice(&scene.triangle_colors),
        ),
        (
            BINDING_TANGENTS,
            bytemuck::cast_slice(&scene.triangle_tangents),
        ),
    ];
    for (binding, bytes) in uploads {
        if !bytes.is_empty() {
            ctx.upload(buffers.get(binding), 0, bytes)?;
        }
    }
    // The state starts at zero: R^2 = 0 marks a hit point "not yet initialised".
    ctx.submit_and_wait("clearing per-pixel state", |rec| {
        let state = lasting_bindings();
        for b in state
            .into_iter()
            .chain([BINDING_VISIBLE_POINTS, BINDING_COUNTERS])
        {
            rec.fill(buffers.get(b), 0, vk::WHOLE_SIZE, 0);
        }
    })?;
    Ok(())
}

/// (buffer name, bytes) of every buffer a render allocates.
pub type BufferSizes = Vec<(&'static str, u64)>;

/// What `Renderer::new` would allocate for this scene and these settings, without a device,
/// plus the BVH depth and its build time.
pub fn memory_plan(
    scene: &Scene,
    settings: &RenderSettings,
) -> Result<(BufferSizes, u32, std::time::Duration), RenderError> {
    settings.validate()?;
    let render_plan = RenderPlan::new(scene, settings);
    let data = SceneData::build(scene, render_plan.shading_normals_compiled_in())?;
    let unlimited = PhotonLimits {
        max_range: u32::MAX as u64,
        max_allocation: u64::MAX,
        max_invocations: u64::MAX,
        max_texels: u64::MAX,
        max_hash_cells: u64::MAX,
    };
    let capacity = PhotonCapacity::initial(settings, unlimited);
    let frame = frame_constants(scene, settings, &data, 0.0, capacity);
    let buffers = buffer_plan(&data, &frame, &render_plan);
    let snapshots: Vec<(&'static str, u64)> = passes::lasting_bindings()
        .iter()
        .filter_map(|b| buffers.iter().find(|(binding, _, _)| binding == b))
        .map(|(_, _, bytes)| ("state snapshot", *bytes))
        .collect();
    // On several devices the pass sums have a host-visible twin the exchange reads and writes.
    let exchange: Vec<(&'static str, u64)> = buffers
        .iter()
        .filter(|(binding, _, _)| *binding == BINDING_PASS_SUMS && render_plan.devices > 1)
        .map(|(_, _, bytes)| ("pass sums exchange (host-visible)", *bytes))
        .collect();
    let plan = buffers
        .into_iter()
        .filter(|(binding, _, _)| !is_texel_view(*binding))
        .map(|(_, name, bytes)| (name, bytes))
        .chain(snapshots)
        .chain(exchange)
        .collect();
    Ok((plan, data.bvh_depth, data.bvh_build))
}
