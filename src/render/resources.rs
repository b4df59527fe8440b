//! GPU buffers of one render: the scene (triangles in BVH order, the BVH image of triangles and
//! nodes, materials, lights with their power CDF), per-pixel state that lasts across iterations,
//! and per-pass buffers allocated once at their largest size (DESIGN.md §3).

use ash::vk;

use crate::gpu::{
    DescriptorBindings, GpuBuffer, GpuContext, GpuError, GpuImage, Recorder, TEXEL_BYTES,
};
use crate::interface::*;

use super::passes::{capacity_buffers, lasting_bindings, pass_buffers, BufferSizing};
use super::{RenderPlan, SceneData};

/// Every buffer of a render, in binding order, and the BVH image.
pub struct RenderBuffers {
    /// Indexed by binding; `None` only at `BINDING_BVH_TEXELS`, which is `bvh_texels`.
    pub buffers: Vec<Option<GpuBuffer>>,
    pub bvh_texels: Option<GpuImage>,
    /// Copies of the `lasting_bindings()` buffers, in that order.
    pub snapshots: Vec<GpuBuffer>,
}

impl RenderBuffers {
    /// The buffer at `binding`, which must be a buffer binding (not `BINDING_BVH_TEXELS`).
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
            let buffer = slot.insert(ctx.create_storage_buffer(name, *size)?);
            bindings.bind_buffer(ctx, *binding, vk::DescriptorType::STORAGE_BUFFER, buffer);
        }
        Ok(())
    }

    /// Destroys everything in reverse binding order.
    pub fn destroy(self, ctx: &GpuContext) {
        for snapshot in self.snapshots.into_iter().rev() {
            ctx.destroy_buffer(snapshot);
        }
        let mut image = self.bvh_texels;
        for buffer in self.buffers.into_iter().rev() {
            match buffer {
                Some(buffer) => ctx.destroy_buffer(buffer),
                None => {
                    if let Some(image) = image.take() {
                        ctx.destroy_image(image);
                    }
                }
            }
        }
        // Created but not yet recorded in `buffers` (a failed upload).
        if let Some(image) = image {
            ctx.destroy_image(image);
        }
    }
}

/// Every binding is a storage buffer but the BVH image. The frame constants too, not a uniform
/// buffer: lavapipe (Mesa 22.3) inlines uniform-buffer values into a shader and keeps every
/// such variant until the pipeline is destroyed, recompiling it at each bind (650 KB a camera
/// pass; see `tests/memory_growth.rs`).
pub fn descriptor_kinds() -> Vec<vk::DescriptorType> {
    (0..BINDING_COUNT)
        .map(|b| {
            if b == BINDING_BVH_TEXELS {
                vk::DescriptorType::STORAGE_IMAGE
            } else {
                vk::DescriptorType::STORAGE_BUFFER
            }
        })
        .collect()
}

/// (binding, debug name, bytes) of every buffer a render allocates: the frame constants, the
/// counters and the scene's here, then each pass's own (`Pass::buffers`, at their largest size).
/// `sppm info` prints this as the device memory plan.
pub fn buffer_plan(
    scene: &SceneData,
    frame: &FrameConstants,
    render_plan: &RenderPlan,
) -> Vec<(u32, &'static str, u64)> {
    let bytes = |count: u64, size: usize| count * size as u64;
    let mut plan = vec![
        (
            BINDING_FRAME,
            "frame constants",
            bytes(1, std::mem::size_of::<FrameConstants>()),
        ),
        (
            BINDING_TRIANGLES,
            "triangles",
            bytes(
                scene.triangles.len() as u64,
                std::mem::size_of::<GpuTriangle>(),
            ),
        ),
        (
            BINDING_BVH_TEXELS,
            "bvh image",
            bytes(scene.bvh_texels.len() as u64, TEXEL_BYTES as usize),
        ),
        (
            BINDING_MATERIALS,
            "materials",
            bytes(
                scene.materials.len() as u64,
                std::mem::size_of::<GpuMaterial>(),
            ),
        ),
        (
            BINDING_LIGHTS,
            "lights",
            bytes(scene.lights.len() as u64, std::mem::size_of::<GpuLight>()),
        ),
        (
            BINDING_COUNTERS,
            "counters",
            bytes(1, std::mem::size_of::<Counters>()),
        ),
        // Only an environment map needs these (16 bytes otherwise).
        (
            BINDING_ENVIRONMENT_TEXELS,
            "environment map",
            bytes(scene.environment_texels.len().max(1) as u64, 16),
        ),
        (
            BINDING_ENVIRONMENT_CDF,
            "environment map CDF",
            bytes(scene.environment_cdf.len().max(4) as u64, 4),
        ),
        // Texture data only for a scene that samples textures (16-byte placeholders otherwise).
        (
            BINDING_TEXCOORDS,
            "texture coordinates",
            bytes(
                scene.triangle_uvs.len() as u64,
                std::mem::size_of::<GpuTriangleUv>(),
            )
            .max(16),
        ),
        (
            BINDING_TEXTURE_ATLAS,
            "texture atlas",
            bytes(scene.atlas_texels.len() as u64, 4).max(16),
        ),
        // Only a scene with shading normals (a 16-byte placeholder otherwise).
        (
            BINDING_SHADING_NORMALS,
            "shading normals",
            bytes(
                scene.triangle_normals.len() as u64,
                std::mem::size_of::<GpuTriangleNormals>(),
            )
            .max(16),
        ),
        // Only a scene with COLOR_0 (a 16-byte placeholder otherwise).
        (
            BINDING_VERTEX_COLORS,
            "vertex colours",
            bytes(
                scene.triangle_colors.len() as u64,
                std::mem::size_of::<GpuTriangleColors>(),
            )
            .max(16),
        ),
        // Only a scene with normal maps (a 16-byte placeholder otherwise).
        (
            BINDING_TANGENTS,
            "tangents",
            bytes(
                scene.triangle_tangents.len() as u64,
                std::mem::size_of::<GpuTriangleTangents>(),
            )
            .max(16),
        ),
    ];
    // The passes' own buffers (src/render/passes.rs); the plan is in binding order
    // (`RenderBuffers::buffers` is indexed by binding).
    plan.extend(pass_buffers(&BufferSizing {
        frame,
        plan: render_plan,
    }));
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
) -> Result<RenderBuffers, GpuError> {
    let sizes = buffer_plan(scene, frame, plan);
    let max_range = ctx.limits.max_storage_buffer_range as u64;
    if let Some((binding, name, size)) = sizes
        .iter()
        .find(|(b, _, size)| *b != BINDING_FRAME && *b != BINDING_BVH_TEXELS && *size > max_range)
    {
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
        return Err(GpuError::Other(format!(
            "buffer {name:?} needs {size} bytes ({what}), more than the device's \
             maxStorageBufferRange of {max_range}; {advice}"
        )));
    }
    let bvh_rows = (scene.bvh_texels.len() / BVH_TEXELS_WIDTH as usize) as u32;
    let max_dimension = ctx.limits.max_image_dimension2_d;
    if BVH_TEXELS_WIDTH > max_dimension || bvh_rows > max_dimension {
        return Err(GpuError::Other(format!(
            "the BVH image needs {BVH_TEXELS_WIDTH}x{bvh_rows} texels, more than the device's maxImageDimension2D of {max_dimension}; the scene has too many triangles"
        )));
    }
    let mut render_buffers = RenderBuffers {
        buffers: Vec::with_capacity(sizes.len()),
        bvh_texels: None,
        snapshots: Vec::new(),
    };
    let result = (|| {
        for (binding, name, size) in sizes {
            let buffer = if binding == BINDING_BVH_TEXELS {
                let image = ctx.create_texel_image(name, BVH_TEXELS_WIDTH, bvh_rows)?;
                let image = render_buffers.bvh_texels.insert(image);
                ctx.upload_image(image, &scene.bvh_texels)?;
                None
            } else {
                Some(ctx.create_storage_buffer(name, size)?)
            };
            render_buffers.buffers.push(buffer);
        }
        for binding in lasting_bindings() {
            let size = render_buffers.get(binding).size;
            let snapshot = ctx.create_storage_buffer("state snapshot", size)?;
            render_buffers.snapshots.push(snapshot);
        }
        let buffers = &render_buffers;
        ctx.upload(buffers.get(BINDING_FRAME), 0, bytemuck::bytes_of(frame))?;
        ctx.upload(
            buffers.get(BINDING_TRIANGLES),
            0,
            bytemuck::cast_slice(&scene.triangles),
        )?;
        ctx.upload(
            buffers.get(BINDING_MATERIALS),
            0,
            bytemuck::cast_slice(&scene.materials),
        )?;
        ctx.upload(
            buffers.get(BINDING_LIGHTS),
            0,
            bytemuck::cast_slice(&scene.lights),
        )?;
        if !scene.environment_texels.is_empty() {
            ctx.upload(
                buffers.get(BINDING_ENVIRONMENT_TEXELS),
                0,
                bytemuck::cast_slice(&scene.environment_texels),
            )?;
            ctx.upload(
                buffers.get(BINDING_ENVIRONMENT_CDF),
                0,
                bytemuck::cast_slice(&scene.environment_cdf),
            )?;
        }
        if !scene.triangle_uvs.is_empty() {
            ctx.upload(
                buffers.get(BINDING_TEXCOORDS),
                0,
                bytemuck::cast_slice(&scene.triangle_uvs),
            )?;
            ctx.upload(
                buffers.get(BINDING_TEXTURE_ATLAS),
                0,
                bytemuck::cast_slice(&scene.atlas_texels),
            )?;
        }
        if !scene.triangle_normals.is_empty() {
            ctx.upload(
                buffers.get(BINDING_SHADING_NORMALS),
                0,
                bytemuck::cast_slice(&scene.triangle_normals),
            )?;
        }
        if !scene.triangle_colors.is_empty() {
            ctx.upload(
                buffers.get(BINDING_VERTEX_COLORS),
                0,
                bytemuck::cast_slice(&scene.triangle_colors),
            )?;
        }
        if !scene.triangle_tangents.is_empty() {
            ctx.upload(
                buffers.get(BINDING_TANGENTS),
                0,
                bytemuck::cast_slice(&scene.triangle_tangents),
            )?;
        }
        // Per-pixel state starts at zero: R^2 = 0 marks "not yet initialised".
        ctx.submit_and_wait("clearing per-pixel state", |rec| {
            for b in [
                BINDING_PIXEL_STATS,
                BINDING_DIRECT_ACCUM,
                BINDING_VISIBLE_POINTS,
                BINDING_COUNTERS,
                BINDING_ERROR_STATS,
            ] {
                rec.fill(buffers.get(b), 0, vk::WHOLE_SIZE, 0);
            }
        })?;
        Ok(())
    })();
    if let Err(e) = result {
        render_buffers.destroy(ctx);
        return Err(e);
    }
    for (binding, kind) in descriptor_kinds().into_iter().enumerate() {
        let binding = binding as u32;
        match &render_buffers.bvh_texels {
            Some(image) if binding == BINDING_BVH_TEXELS => {
                bindings.bind_storage_image(ctx, binding, image)
            }
            _ => bindings.bind_buffer(ctx, binding, kind, render_buffers.get(binding)),
        }
    }
    Ok(render_buffers)
}
