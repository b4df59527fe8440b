//! Buffers and images through gpu-allocator. Storage buffers and images live in device-local
//! memory; uploads and downloads go through a temporary host-visible staging buffer.

use ash::vk;
use gpu_allocator::vulkan::{Allocation, AllocationCreateDesc, AllocationScheme};
use gpu_allocator::MemoryLocation;

use super::commands::Recorder;
use super::context::{vk_err, GpuContext, GpuError};

pub struct GpuBuffer {
    pub buffer: vk::Buffer,
    allocation: Option<Allocation>,
    pub size: u64,
    pub name: String,
    /// A view of the whole buffer as texels (`create_texel_storage_buffer`): shaders read it as
    /// an `imageBuffer`, whose loads lavapipe does as vector loads.
    pub texel_view: Option<vk::BufferView>,
}

impl GpuBuffer {
    /// The bytes of a host-visible buffer (`create_host_buffer`); the device must not be using
    /// it. An error names the buffer when it is not mapped.
    pub fn mapped(&self) -> Result<&[u8], GpuError> {
        let size = self.size as usize;
        self.allocation
            .as_ref()
            .and_then(|a| a.mapped_slice())
            .map(|s| &s[..size])
            .ok_or_else(|| GpuError::NotHostVisible {
                purpose: "host access",
                buffer: self.name.clone(),
            })
    }

    /// The bytes of a host-visible buffer, to write (`mapped`).
    pub fn mapped_mut(&mut self) -> Result<&mut [u8], GpuError> {
        let size = self.size as usize;
        let name = self.name.clone();
        self.allocation
            .as_mut()
            .and_then(|a| a.mapped_slice_mut())
            .map(|s| &mut s[..size])
            .ok_or(GpuError::NotHostVisible {
                purpose: "host access",
                buffer: name,
            })
    }
}

/// A 2D `R32G32B32A32_SFLOAT` storage image (read-only in the shaders, `GENERAL` layout once
/// uploaded) with its view.
pub struct GpuImage {
    pub image: vk::Image,
    pub view: vk::ImageView,
    allocation: Option<Allocation>,
    pub width: u32,
    pub height: u32,
    pub name: String,
}

/// Bytes per texel of a [`GpuImage`].
pub const TEXEL_BYTES: u64 = 16;

impl GpuContext {
    /// Copies `bytes` into a temporary host-visible staging buffer, records `copy` from it
    /// (to a buffer or an image named `target`), submits and waits, and frees the staging buffer.
    fn upload_through_staging(
        &self,
        target: &str,
        bytes: &[u8],
        copy: impl FnOnce(&mut Recorder, &GpuBuffer),
    ) -> Result<(), GpuError> {
        let mut staging = self.create_buffer(
            &format!("staging for {target}"),
            bytes.len() as u64,
            vk::BufferUsageFlags::TRANSFER_SRC,
            MemoryLocation::CpuToGpu,
        )?;
        let result = (|| {
            let mapped = staging
                .allocation
                .as_mut()
                .and_then(|a| a.mapped_slice_mut())
                .ok_or_else(|| GpuError::NotHostVisible {
                    purpose: "staging",
                    buffer: target.to_string(),
                })?;
            mapped[..bytes.len()].copy_from_slice(bytes);
            let what = format!("upload of {} bytes to {target}", bytes.len());
            self.submit_and_wait(&what, |rec| copy(rec, &staging))
        })();
        self.destroy_buffer(staging);
        result
    }
    pub fn create_buffer(
        &self,
        name: &str,
        size: u64,
        usage: vk::BufferUsageFlags,
        location: MemoryLocation,
    ) -> Result<GpuBuffer, GpuError> {
        let size = size.max(16);
        let info = vk::BufferCreateInfo::default()
            .size(size)
            .usage(usage)
            .sharing_mode(vk::SharingMode::EXCLUSIVE);
        // SAFETY: valid create info; the buffer is destroyed in destroy_buffer.
        let buffer = unsafe { self.device.create_buffer(&info, None) }
            .map_err(vk_err(format!("creating buffer {name:?} ({size} bytes)")))?;
        let requirements = unsafe { self.device.get_buffer_memory_requirements(buffer) };
        let allocation = if self.faults.allocation() {
            Err(injected_allocation_failure())
        } else {
            self.allocator
                .lock()
                .map_err(|_| GpuError::AllocatorPoisoned)?
                .allocate(&AllocationCreateDesc {
                    name,
                    requirements,
                    location,
                    linear: true,
                    allocation_scheme: AllocationScheme::GpuAllocatorManaged,
                })
        };
        let allocation = match allocation {
            Ok(a) => a,
            Err(e) => {
                unsafe { self.device.destroy_buffer(buffer, None) };
                return Err(GpuError::Allocation {
                    operation: format!("allocating {size} bytes for buffer {name:?}"),
                    message: e.to_string(),
                });
            }
        };
        unsafe {
            self.device
                .bind_buffer_memory(buffer, allocation.memory(), allocation.offset())
        }
        .map_err(vk_err(format!("binding memory of buffer {name:?}")))?;
        self.set_name(buffer, name);
        Ok(GpuBuffer {
            buffer,
            allocation: Some(allocation),
            size,
            name: name.to_string(),
            texel_view: None,
        })
    }

    /// A storage buffer that shaders also read through a storage texel buffer view of `format`
    /// (`size` a multiple of the texel size and at most maxTexelBufferElements texels).
    pub fn create_texel_storage_buffer(
        &self,
        name: &str,
        size: u64,
        format: vk::Format,
    ) -> Result<GpuBuffer, GpuError> {
        let mut buffer = self.create_buffer(
            name,
            size,
            vk::BufferUsageFlags::STORAGE_BUFFER
                | vk::BufferUsageFlags::STORAGE_TEXEL_BUFFER
                | vk::BufferUsageFlags::TRANSFER_DST
                | vk::BufferUsageFlags::TRANSFER_SRC,
            MemoryLocation::GpuOnly,
        )?;
        let info = vk::BufferViewCreateInfo::default()
            .buffer(buffer.buffer)
            .format(format)
            .offset(0)
            .range(vk::WHOLE_SIZE);
        // SAFETY: the buffer was made with STORAGE_TEXEL_BUFFER usage; the view is destroyed with
        // it in destroy_buffer.
        match unsafe { self.device.create_buffer_view(&info, None) } {
            Ok(view) => {
                self.set_name(view, name);
                buffer.texel_view = Some(view);
                Ok(buffer)
            }
            Err(e) => {
                let message = format!("creating the texel view of buffer {name:?} ({size} bytes)");
                self.destroy_buffer(buffer);
                Err(vk_err(message)(e))
            }
        }
    }

    /// A host-visible buffer that copies go to and come from, mapped for as long as it lives:
    /// the host reads and writes it between submissions (`GpuBuffer::mapped`).
    pub fn create_host_buffer(&self, name: &str, size: u64) -> Result<GpuBuffer, GpuError> {
        self.create_buffer(
            name,
            size,
            vk::BufferUsageFlags::TRANSFER_SRC | vk::BufferUsageFlags::TRANSFER_DST,
            MemoryLocation::GpuToCpu,
        )
    }

    /// A device-local storage buffer that can also be filled, copied to and read back.
    pub fn create_storage_buffer(&self, name: &str, size: u64) -> Result<GpuBuffer, GpuError> {
        self.create_buffer(
            name,
            size,
            vk::BufferUsageFlags::STORAGE_BUFFER
                | vk::BufferUsageFlags::TRANSFER_DST
                | vk::BufferUsageFlags::TRANSFER_SRC,
            MemoryLocation::GpuOnly,
        )
    }

    pub fn destroy_buffer(&self, mut buffer: GpuBuffer) {
        if let Some(view) = buffer.texel_view.take() {
            // SAFETY: the caller has waited for all work using the buffer and its view.
            unsafe { self.device.destroy_buffer_view(view, None) };
        }
        if let Some(allocation) = buffer.allocation.take() {
            if let Ok(mut allocator) = self.allocator.lock() {
                let _ = allocator.free(allocation);
            }
        }
        // SAFETY: the caller has waited for all work using the buffer.
        unsafe { self.device.destroy_buffer(buffer.buffer, None) };
    }

    /// Copies `bytes` into `target` at `offset` through a staging buffer and waits.
    pub fn upload(&self, target: &GpuBuffer, offset: u64, bytes: &[u8]) -> Result<(), GpuError> {
        if bytes.is_empty() {
            return Ok(());
        }
        if offset + bytes.len() as u64 > target.size {
            return Err(GpuError::UploadOverflow {
                bytes: bytes.len(),
                offset,
                buffer: target.name.clone(),
                size: target.size,
            });
        }
        self.upload_through_staging(&target.name, bytes, |rec, staging| {
            rec.copy_buffer(staging, 0, target, offset, bytes.len() as u64);
        })
    }

    /// A device-local `width x height` RGBA32F storage image that can be uploaded to.
    /// Long (about 90 lines): image, memory, view and layout transition are one Vulkan sequence
    /// whose every step must undo the ones before it on failure.
    pub fn create_texel_image(
        &self,
        name: &str,
        width: u32,
        height: u32,
    ) -> Result<GpuImage, GpuError> {
        let info = vk::ImageCreateInfo::default()
            .image_type(vk::ImageType::TYPE_2D)
            .format(vk::Format::R32G32B32A32_SFLOAT)
            .extent(vk::Extent3D {
                width,
                height,
                depth: 1,
            })
            .mip_levels(1)
            .array_layers(1)
            .samples(vk::SampleCountFlags::TYPE_1)
            .tiling(vk::ImageTiling::OPTIMAL)
            .usage(vk::ImageUsageFlags::STORAGE | vk::ImageUsageFlags::TRANSFER_DST)
            .sharing_mode(vk::SharingMode::EXCLUSIVE)
            .initial_layout(vk::ImageLayout::UNDEFINED);
        // SAFETY: valid create info; the image is destroyed in destroy_image.
        let image = unsafe { self.device.create_image(&info, None) }.map_err(vk_err(format!(
            "creating image {name:?} ({width}x{height})"
        )))?;
        let requirements = unsafe { self.device.get_image_memory_requirements(image) };
        let injected = self.faults.allocation();
        let allocation = self
            .allocator
            .lock()
            .map_err(|_| GpuError::AllocatorPoisoned)
            .and_then(|mut allocator| {
                if injected {
                    Err(injected_allocation_failure())
                } else {
                    allocator.allocate(&AllocationCreateDesc {
                        name,
                        requirements,
                        location: MemoryLocation::GpuOnly,
                        linear: false,
                        allocation_scheme: AllocationScheme::GpuAllocatorManaged,
                    })
                }
                .map_err(|e| GpuError::Allocation {
                    operation: format!("allocating {} bytes for image {name:?}", requirements.size),
                    message: e.to_string(),
                })
            });
        let allocation = match allocation {
            Ok(a) => a,
            Err(e) => {
                unsafe { self.device.destroy_image(image, None) };
                return Err(e);
            }
        };
        // SAFETY: the memory stays allocated until destroy_image frees it after the image.
        let (memory, offset) = unsafe { (allocation.memory(), allocation.offset()) };
        let texels = GpuImage {
            image,
            view: vk::ImageView::null(),
            allocation: Some(allocation),
            width,
            height,
            name: name.to_string(),
        };
        let bound = unsafe { self.device.bind_image_memory(image, memory, offset) }
            .map_err(vk_err(format!("binding memory of image {name:?}")));
        let view = bound.and_then(|_| {
            let view_info = vk::ImageViewCreateInfo::default()
                .image(image)
                .view_type(vk::ImageViewType::TYPE_2D)
                .format(vk::Format::R32G32B32A32_SFLOAT)
                .subresource_range(color_range());
            unsafe { self.device.create_image_view(&view_info, None) }
                .map_err(vk_err(format!("creating the view of image {name:?}")))
        });
        match view {
            Ok(view) => {
                let texels = GpuImage { view, ..texels };
                self.set_name(image, name);
                self.set_name(view, &format!("{name} view"));
                Ok(texels)
            }
            Err(e) => {
                self.destroy_image(texels);
                Err(e)
            }
        }
    }

    pub fn destroy_image(&self, mut image: GpuImage) {
        // SAFETY: the caller has waited for all work using the image; view before image.
        unsafe {
            if image.view != vk::ImageView::null() {
                self.device.destroy_image_view(image.view, None);
            }
            self.device.destroy_image(image.image, None);
        }
        if let Some(allocation) = image.allocation.take() {
            if let Ok(mut allocator) = self.allocator.lock() {
                let _ = allocator.free(allocation);
            }
        }
    }

    /// Fills the whole image with `texels` (row by row, `width * height` of them) through a
    /// staging buffer, leaves it in the `GENERAL` layout for shader reads, and waits.
    pub fn upload_image(&self, target: &GpuImage, texels: &[[f32; 4]]) -> Result<(), GpuError> {
        let count = target.width as u64 * target.height as u64;
        if texels.len() as u64 != count {
            return Err(GpuError::ImageSizeMismatch {
                texels: texels.len(),
                image: target.name.clone(),
                width: target.width,
                height: target.height,
            });
        }
        let bytes: &[u8] = bytemuck::cast_slice(texels);
        self.upload_through_staging(&target.name, bytes, |rec, staging| {
            rec.copy_buffer_to_image(staging, target);
        })
    }

    /// Reads the whole buffer back to the host (waits for the copy).
    pub fn download(&self, source: &GpuBuffer) -> Result<Vec<u8>, GpuError> {
        let staging = self.create_buffer(
            &format!("readback of {}", source.name),
            source.size,
            vk::BufferUsageFlags::TRANSFER_DST,
            MemoryLocation::GpuToCpu,
        )?;
        let result = self
            .submit_and_wait(
                &format!("download of {} ({} bytes)", source.name, source.size),
                |rec| {
                    // Earlier submissions' shader writes are not visible to a copy by queue order
                    // alone; the copy's writes must be made visible to the host.
                    rec.barrier();
                    rec.copy_buffer(source, 0, &staging, 0, source.size);
                    rec.barrier_to_host();
                },
            )
            .and_then(|_| {
                staging
                    .allocation
                    .as_ref()
                    .and_then(|a| a.mapped_slice())
                    .map(|s| s[..source.size as usize].to_vec())
                    .ok_or_else(|| GpuError::NotHostVisible {
                        purpose: "readback",
                        buffer: source.name.clone(),
                    })
            });
        self.destroy_buffer(staging);
        result
    }
}

/// The one mip level and layer of a colour image.
pub(crate) fn color_range() -> vk::ImageSubresourceRange {
    vk::ImageSubresourceRange {
        aspect_mask: vk::ImageAspectFlags::COLOR,
        base_mip_level: 0,
        level_count: 1,
        base_array_layer: 0,
        layer_count: 1,
    }
}

/// What gpu-allocator says when device memory runs out (the fault `SPPM_TEST_FAULT` injects).
fn injected_allocation_failure() -> gpu_allocator::AllocationError {
    gpu_allocator::AllocationError::OutOfMemory
}
