//! Command recording and one-shot submission.

use ash::vk;

use super::context::{submission_err, vk_err, GpuContext, GpuError};
use super::memory::{color_range, GpuBuffer, GpuImage};
use super::pipeline::{ComputePipeline, DescriptorBindings};
use super::timing::PassTimer;

/// Records into one command buffer; every helper names what it records.
pub struct Recorder<'a> {
    pub ctx: &'a GpuContext,
    pub cmd: vk::CommandBuffer,
}

impl Recorder<'_> {
    pub fn copy_buffer(
        &mut self,
        src: &GpuBuffer,
        src_offset: u64,
        dst: &GpuBuffer,
        dst_offset: u64,
        size: u64,
    ) {
        let region = [vk::BufferCopy {
            src_offset,
            dst_offset,
            size,
        }];
        unsafe {
            self.ctx
                .device
                .cmd_copy_buffer(self.cmd, src.buffer, dst.buffer, &region)
        };
    }

    /// Copies `src` (tightly packed texels, row by row) into the whole of `dst`: layout
    /// `UNDEFINED` to `TRANSFER_DST_OPTIMAL` for the copy, then `GENERAL` for compute reads.
    pub fn copy_buffer_to_image(&mut self, src: &GpuBuffer, dst: &GpuImage) {
        let device = &self.ctx.device;
        let to_transfer = [vk::ImageMemoryBarrier::default()
            .src_access_mask(vk::AccessFlags::empty())
            .dst_access_mask(vk::AccessFlags::TRANSFER_WRITE)
            .old_layout(vk::ImageLayout::UNDEFINED)
            .new_layout(vk::ImageLayout::TRANSFER_DST_OPTIMAL)
            .src_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
            .dst_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
            .image(dst.image)
            .subresource_range(color_range())];
        let region = [vk::BufferImageCopy::default()
            .image_subresource(vk::ImageSubresourceLayers {
                aspect_mask: vk::ImageAspectFlags::COLOR,
                mip_level: 0,
                base_array_layer: 0,
                layer_count: 1,
            })
            .image_extent(vk::Extent3D {
                width: dst.width,
                height: dst.height,
                depth: 1,
            })];
        let to_general = [vk::ImageMemoryBarrier::default()
            .src_access_mask(vk::AccessFlags::TRANSFER_WRITE)
            .dst_access_mask(vk::AccessFlags::SHADER_READ)
            .old_layout(vk::ImageLayout::TRANSFER_DST_OPTIMAL)
            .new_layout(vk::ImageLayout::GENERAL)
            .src_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
            .dst_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
            .image(dst.image)
            .subresource_range(color_range())];
        unsafe {
            device.cmd_pipeline_barrier(
                self.cmd,
                vk::PipelineStageFlags::TOP_OF_PIPE,
                vk::PipelineStageFlags::TRANSFER,
                vk::DependencyFlags::empty(),
                &[],
                &[],
                &to_transfer,
            );
            device.cmd_copy_buffer_to_image(
                self.cmd,
                src.buffer,
                dst.image,
                vk::ImageLayout::TRANSFER_DST_OPTIMAL,
                &region,
            );
            device.cmd_pipeline_barrier(
                self.cmd,
                vk::PipelineStageFlags::TRANSFER,
                vk::PipelineStageFlags::COMPUTE_SHADER,
                vk::DependencyFlags::empty(),
                &[],
                &[],
                &to_general,
            );
        }
    }

    /// vkCmdFillBuffer with a 32-bit pattern over `size` bytes (multiple of 4) from `offset`.
    pub fn fill(&mut self, buffer: &GpuBuffer, offset: u64, size: u64, value: u32) {
        unsafe {
            self.ctx
                .device
                .cmd_fill_buffer(self.cmd, buffer.buffer, offset, size, value)
        };
    }

    /// Makes all earlier compute and transfer writes visible to later compute and transfer work.
    pub fn barrier(&mut self) {
        let barrier = [vk::MemoryBarrier::default()
            .src_access_mask(vk::AccessFlags::SHADER_WRITE | vk::AccessFlags::TRANSFER_WRITE)
            .dst_access_mask(
                vk::AccessFlags::SHADER_READ
                    | vk::AccessFlags::UNIFORM_READ
                    | vk::AccessFlags::SHADER_WRITE
                    | vk::AccessFlags::TRANSFER_READ
                    | vk::AccessFlags::TRANSFER_WRITE,
            )];
        let stages = vk::PipelineStageFlags::COMPUTE_SHADER | vk::PipelineStageFlags::TRANSFER;
        unsafe {
            self.ctx.device.cmd_pipeline_barrier(
                self.cmd,
                stages,
                stages,
                vk::DependencyFlags::empty(),
                &barrier,
                &[],
                &[],
            )
        };
    }

    /// Makes transfer writes (a readback copy) visible to the host after the fence.
    pub fn barrier_to_host(&mut self) {
        let barrier = [vk::MemoryBarrier::default()
            .src_access_mask(vk::AccessFlags::TRANSFER_WRITE)
            .dst_access_mask(vk::AccessFlags::HOST_READ)];
        unsafe {
            self.ctx.device.cmd_pipeline_barrier(
                self.cmd,
                vk::PipelineStageFlags::TRANSFER,
                vk::PipelineStageFlags::HOST,
                vk::DependencyFlags::empty(),
                &barrier,
                &[],
                &[],
            )
        };
    }

    /// Binds `pipeline` with the shared descriptor set and push constants, and dispatches
    /// `groups` workgroups along x (timed under the pipeline's name when a timer is given).
    pub fn dispatch(
        &mut self,
        pipeline: &ComputePipeline,
        bindings: &DescriptorBindings,
        push_constants: &[u8],
        groups: u32,
        timer: Option<&mut PassTimer>,
    ) {
        let device = &self.ctx.device;
        let mut timer = timer;
        if let Some(t) = timer.as_deref_mut() {
            t.begin(self, pipeline.name);
        }
        unsafe {
            device.cmd_bind_pipeline(self.cmd, vk::PipelineBindPoint::COMPUTE, pipeline.pipeline);
            device.cmd_bind_descriptor_sets(
                self.cmd,
                vk::PipelineBindPoint::COMPUTE,
                bindings.pipeline_layout,
                0,
                &[bindings.set],
                &[],
            );
            if !push_constants.is_empty() {
                device.cmd_push_constants(
                    self.cmd,
                    bindings.pipeline_layout,
                    vk::ShaderStageFlags::COMPUTE,
                    0,
                    push_constants,
                );
            }
            device.cmd_dispatch(self.cmd, groups.max(1), 1, 1);
        }
        if let Some(t) = timer {
            t.end(self);
        }
    }
}

/// Work submitted to a device's queue and not yet waited for (`GpuContext::submit`): several
/// devices run at once while the host waits for each in turn. Dropping it waits.
pub struct Submission<'a> {
    ctx: &'a GpuContext,
    cmd: vk::CommandBuffer,
    fence: vk::Fence,
    what: String,
    waited: bool,
}

impl Submission<'_> {
    /// Whether the device has finished it (an error when the device was lost).
    pub fn is_done(&self) -> Result<bool, GpuError> {
        unsafe { self.ctx.device.get_fence_status(self.fence) }
            .map_err(submission_err(format!("waiting for {}", self.what)))
    }

    /// Waits for the device to finish it.
    pub fn wait(mut self) -> Result<(), GpuError> {
        self.waited = true;
        unsafe {
            self.ctx
                .device
                .wait_for_fences(&[self.fence], true, u64::MAX)
        }
        .map_err(submission_err(format!("waiting for {}", self.what)))
    }
}

impl Drop for Submission<'_> {
    fn drop(&mut self) {
        let device = &self.ctx.device;
        unsafe {
            if !self.waited {
                // Nothing to report from here: the command buffer must not be freed in flight.
                let _ = device.wait_for_fences(&[self.fence], true, u64::MAX);
            }
            device.destroy_fence(self.fence, None);
            device.free_command_buffers(self.ctx.command_pool, &[self.cmd]);
        }
    }
}

impl GpuContext {
    /// Records with `record`, submits, and waits for the queue to finish.
    pub fn submit_and_wait(
        &self,
        what: &str,
        record: impl FnOnce(&mut Recorder),
    ) -> Result<(), GpuError> {
        self.submit(what, record)?.wait()
    }

    /// Records with `record` and submits, without waiting (`Submission::wait`).
    pub fn submit(
        &self,
        what: &str,
        record: impl FnOnce(&mut Recorder),
    ) -> Result<Submission<'_>, GpuError> {
        let alloc = vk::CommandBufferAllocateInfo::default()
            .command_pool(self.command_pool)
            .level(vk::CommandBufferLevel::PRIMARY)
            .command_buffer_count(1);
        let cmd = unsafe { self.device.allocate_command_buffers(&alloc) }
            .map_err(vk_err(format!("allocating a command buffer for {what}")))?[0];
        self.set_name(cmd, what);
        let fence = match unsafe {
            self.device
                .create_fence(&vk::FenceCreateInfo::default(), None)
        } {
            Ok(fence) => fence,
            Err(e) => {
                unsafe { self.device.free_command_buffers(self.command_pool, &[cmd]) };
                return Err(vk_err(format!("creating a fence for {what}"))(e));
            }
        };
        let mut submission = Submission {
            ctx: self,
            cmd,
            fence,
            what: what.to_string(),
            // Until it is submitted there is nothing to wait for.
            waited: true,
        };
        let begin = vk::CommandBufferBeginInfo::default()
            .flags(vk::CommandBufferUsageFlags::ONE_TIME_SUBMIT);
        unsafe { self.device.begin_command_buffer(cmd, &begin) }
            .map_err(vk_err(format!("recording {what}")))?;
        let mut recorder = Recorder { ctx: self, cmd };
        record(&mut recorder);
        unsafe { self.device.end_command_buffer(cmd) }
            .map_err(vk_err(format!("recording {what}")))?;
        if let Some(fault) = self.faults.submission() {
            return Err(submission_err(format!("submitting {what}"))(fault));
        }
        let cmds = [cmd];
        let submit = [vk::SubmitInfo::default().command_buffers(&cmds)];
        unsafe { self.device.queue_submit(self.queue, &submit, fence) }
            .map_err(submission_err(format!("submitting {what}")))?;
        submission.waited = false;
        Ok(submission)
    }
}
