//! Compute pipelines over one shared descriptor set layout (every pass sees the same bindings,
//! shaders/lib/bindings.glsl) with specialization constants.

use ash::vk;

use super::context::{vk_err, GpuContext, GpuError};
use super::memory::{GpuBuffer, GpuImage};

/// The descriptor set layout, pipeline layout, pool and the one set all passes bind.
pub struct DescriptorBindings {
    pub set_layout: vk::DescriptorSetLayout,
    pub pipeline_layout: vk::PipelineLayout,
    pool: vk::DescriptorPool,
    pub set: vk::DescriptorSet,
}

impl DescriptorBindings {
    /// `kinds[i]` is the descriptor type of binding i; `push_constant_size` in bytes.
    pub fn new(
        ctx: &GpuContext,
        kinds: &[vk::DescriptorType],
        push_constant_size: u32,
    ) -> Result<Self, GpuError> {
        let layout_bindings: Vec<vk::DescriptorSetLayoutBinding> = kinds
            .iter()
            .enumerate()
            .map(|(i, kind)| {
                vk::DescriptorSetLayoutBinding::default()
                    .binding(i as u32)
                    .descriptor_type(*kind)
                    .descriptor_count(1)
                    .stage_flags(vk::ShaderStageFlags::COMPUTE)
            })
            .collect();
        let device = &ctx.device;
        let set_layout = unsafe {
            device.create_descriptor_set_layout(
                &vk::DescriptorSetLayoutCreateInfo::default().bindings(&layout_bindings),
                None,
            )
        }
        .map_err(vk_err("creating the descriptor set layout"))?;
        ctx.set_name(set_layout, "sppm bindings layout");
        let ranges = [vk::PushConstantRange::default()
            .stage_flags(vk::ShaderStageFlags::COMPUTE)
            .offset(0)
            .size(push_constant_size)];
        let set_layouts = [set_layout];
        let pipeline_layout = unsafe {
            device.create_pipeline_layout(
                &vk::PipelineLayoutCreateInfo::default()
                    .set_layouts(&set_layouts)
                    .push_constant_ranges(&ranges),
                None,
            )
        }
        .map_err(vk_err("creating the pipeline layout"))?;
        ctx.set_name(pipeline_layout, "sppm pipeline layout");
        // One pool entry per descriptor type in use.
        let mut sizes: Vec<vk::DescriptorPoolSize> = Vec::new();
        for kind in kinds {
            match sizes.iter_mut().find(|s| s.ty == *kind) {
                Some(size) => size.descriptor_count += 1,
                None => sizes.push(vk::DescriptorPoolSize {
                    ty: *kind,
                    descriptor_count: 1,
                }),
            }
        }
        let pool = unsafe {
            device.create_descriptor_pool(
                &vk::DescriptorPoolCreateInfo::default()
                    .max_sets(1)
                    .pool_sizes(&sizes),
                None,
            )
        }
        .map_err(vk_err("creating the descriptor pool"))?;
        ctx.set_name(pool, "sppm descriptor pool");
        let set = unsafe {
            device.allocate_descriptor_sets(
                &vk::DescriptorSetAllocateInfo::default()
                    .descriptor_pool(pool)
                    .set_layouts(&set_layouts),
            )
        }
        .map_err(vk_err("allocating the descriptor set"))?[0];
        ctx.set_name(set, "sppm descriptor set");
        Ok(DescriptorBindings {
            set_layout,
            pipeline_layout,
            pool,
            set,
        })
    }

    /// Points binding `binding` (of descriptor type `kind`) at the whole of `buffer`.
    pub fn bind_buffer(
        &self,
        ctx: &GpuContext,
        binding: u32,
        kind: vk::DescriptorType,
        buffer: &GpuBuffer,
    ) {
        self.bind_buffer_range(ctx, binding, kind, buffer, vk::WHOLE_SIZE);
    }

    /// `bind_buffer` of the first `range` bytes only (or `vk::WHOLE_SIZE`).
    pub fn bind_buffer_range(
        &self,
        ctx: &GpuContext,
        binding: u32,
        kind: vk::DescriptorType,
        buffer: &GpuBuffer,
        range: vk::DeviceSize,
    ) {
        let info = [vk::DescriptorBufferInfo {
            buffer: buffer.buffer,
            offset: 0,
            range,
        }];
        let write = [vk::WriteDescriptorSet::default()
            .dst_set(self.set)
            .dst_binding(binding)
            .descriptor_type(kind)
            .buffer_info(&info)];
        unsafe { ctx.device.update_descriptor_sets(&write, &[]) };
    }

    /// Points binding `binding` (a `STORAGE_TEXEL_BUFFER`) at `view`.
    pub fn bind_texel_buffer(&self, ctx: &GpuContext, binding: u32, view: vk::BufferView) {
        let views = [view];
        let write = [vk::WriteDescriptorSet::default()
            .dst_set(self.set)
            .dst_binding(binding)
            .descriptor_type(vk::DescriptorType::STORAGE_TEXEL_BUFFER)
            .texel_buffer_view(&views)];
        unsafe { ctx.device.update_descriptor_sets(&write, &[]) };
    }

    /// Points binding `binding` (a `STORAGE_IMAGE`) at `image` in the `GENERAL` layout.
    pub fn bind_storage_image(&self, ctx: &GpuContext, binding: u32, image: &GpuImage) {
        let info = [vk::DescriptorImageInfo {
            sampler: vk::Sampler::null(),
            image_view: image.view,
            image_layout: vk::ImageLayout::GENERAL,
        }];
        let write = [vk::WriteDescriptorSet::default()
            .dst_set(self.set)
            .dst_binding(binding)
            .descriptor_type(vk::DescriptorType::STORAGE_IMAGE)
            .image_info(&info)];
        unsafe { ctx.device.update_descriptor_sets(&write, &[]) };
    }

    pub fn destroy(&self, ctx: &GpuContext) {
        unsafe {
            ctx.device.destroy_descriptor_pool(self.pool, None);
            ctx.device
                .destroy_pipeline_layout(self.pipeline_layout, None);
            ctx.device
                .destroy_descriptor_set_layout(self.set_layout, None);
        }
    }
}

pub struct ComputePipeline {
    pub pipeline: vk::Pipeline,
    /// The pass name: shader file, host function, debug label and timer label.
    pub name: &'static str,
    pub workgroup_size: u32,
}

impl ComputePipeline {
    /// Builds a pipeline from SPIR-V bytes; `specialization[i] = (constant_id, value)`, each a
    /// 32-bit value (bool constants take 0 or 1).
    pub fn new(
        ctx: &GpuContext,
        bindings: &DescriptorBindings,
        name: &'static str,
        spirv: &[u8],
        workgroup_size: u32,
        specialization: &[(u32, u32)],
    ) -> Result<Self, GpuError> {
        let words = ash::util::read_spv(&mut std::io::Cursor::new(spirv)).map_err(|e| {
            GpuError::InvalidSpirv {
                shader: name,
                message: e.to_string(),
            }
        })?;
        let module = unsafe {
            ctx.device
                .create_shader_module(&vk::ShaderModuleCreateInfo::default().code(&words), None)
        }
        .map_err(vk_err(format!("creating the shader module of {name}")))?;
        ctx.set_name(module, name);
        let entries: Vec<vk::SpecializationMapEntry> = specialization
            .iter()
            .enumerate()
            .map(|(i, (id, _))| vk::SpecializationMapEntry {
                constant_id: *id,
                offset: (i * 4) as u32,
                size: 4,
            })
            .collect();
        let data: Vec<u8> = specialization
            .iter()
            .flat_map(|(_, v)| v.to_le_bytes())
            .collect();
        let spec_info = vk::SpecializationInfo::default()
            .map_entries(&entries)
            .data(&data);
        let stage = vk::PipelineShaderStageCreateInfo::default()
            .stage(vk::ShaderStageFlags::COMPUTE)
            .module(module)
            .name(c"main")
            .specialization_info(&spec_info);
        let create = [vk::ComputePipelineCreateInfo::default()
            .stage(stage)
            .layout(bindings.pipeline_layout)];
        let result = unsafe {
            ctx.device
                .create_compute_pipelines(vk::PipelineCache::null(), &create, None)
        };
        unsafe { ctx.device.destroy_shader_module(module, None) };
        let pipeline = result.map_err(|(_, e)| GpuError::Vulkan {
            operation: format!("creating the pipeline {name}"),
            result: e,
        })?[0];
        ctx.set_name(pipeline, name);
        Ok(ComputePipeline {
            pipeline,
            name,
            workgroup_size,
        })
    }

    /// Workgroups needed to cover `invocations` with this pipeline's workgroup size.
    pub fn groups_for(&self, invocations: u32) -> u32 {
        invocations.div_ceil(self.workgroup_size)
    }

    pub fn destroy(&self, ctx: &GpuContext) {
        unsafe { ctx.device.destroy_pipeline(self.pipeline, None) };
    }
}
