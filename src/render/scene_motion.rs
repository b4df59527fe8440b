//! Motion blur on the host (DESIGN.md §5): before each iteration of a scene with motion, the
//! scene is posed at that iteration's shutter time (`Motion::time_of_iteration`), its BVH rebuilt
//! and the triangles (and their shading normals), BVH image, lights and frame constants uploaded, so the camera and photon
//! passes of the iteration see one instant. Over the iterations the SPPM statistics converge to
//! the average over the shutter. A static scene never comes here.

use crate::interface::*;

use super::{frame_constants, RenderError, Renderer, SceneData};

impl Renderer<'_> {
    /// Poses the moving scene at the time of `iteration` and uploads what changed. The fixed-point
    /// flux scale follows that instant's largest photon flux: each iteration's sums are converted
    /// back to float by photon_gather with the same frame's scale, so it is valid at every time.
    pub(super) fn pose_for_iteration(&mut self, iteration: u32) -> Result<(), RenderError> {
        let Some(scene) = &self.moving_scene else {
            return Ok(());
        };
        let Some(motion) = &scene.motion else {
            return Ok(());
        };
        let time = motion.time_of_iteration(self.settings.seed, iteration);
        let posed = scene.at_time(time);
        let mut data = SceneData::build(&posed, self.plan.shading_normals_compiled_in()).map_err(
            |e| match e {
                RenderError::Scene { file, problem, .. } => RenderError::Scene {
                    file,
                    shutter_time: Some(time),
                    problem,
                },
                e => e,
            },
        )?;
        // `posed` is static, so the image is padded here to the size allocated for the motion.
        data.pad_bvh_image(scene)?;
        let mut frame = frame_constants(&posed, &self.settings, &data, time, self.capacity);
        frame.photon_paths_per_invocation = self.frame.photon_paths_per_invocation;
        frame.camera_paths_per_invocation = self.frame.camera_paths_per_invocation;
        let buffers = self.buffers();
        self.ctx
            .upload(buffers.get(BINDING_FRAME), 0, bytemuck::bytes_of(&frame))?;
        self.ctx.upload(
            buffers.get(BINDING_TRIANGLES),
            0,
            bytemuck::cast_slice(&data.triangles),
        )?;
        self.ctx.upload(
            buffers.get(BINDING_LIGHTS),
            0,
            bytemuck::cast_slice(&data.lights),
        )?;
        if !data.triangle_normals.is_empty() {
            self.ctx.upload(
                buffers.get(BINDING_SHADING_NORMALS),
                0,
                bytemuck::cast_slice(&data.triangle_normals),
            )?;
        }
        // Every per-triangle buffer follows the BVH order, which the new pose rebuilt.
        if !data.triangle_uvs.is_empty() {
            self.ctx.upload(
                buffers.get(BINDING_TEXCOORDS),
                0,
                bytemuck::cast_slice(&data.triangle_uvs),
            )?;
        }
        if !data.triangle_colors.is_empty() {
            self.ctx.upload(
                buffers.get(BINDING_VERTEX_COLORS),
                0,
                bytemuck::cast_slice(&data.triangle_colors),
            )?;
        }
        if !data.triangle_tangents.is_empty() {
            self.ctx.upload(
                buffers.get(BINDING_TANGENTS),
                0,
                bytemuck::cast_slice(&data.triangle_tangents),
            )?;
        }
        if let Some(image) = &buffers.bvh_texels {
            self.ctx.upload_image(image, &data.bvh_texels)?;
        }
        self.frame = frame;
        Ok(())
    }
}
