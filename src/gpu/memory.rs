//! Buffers through gpu-allocator. Storage buffers live in device-local memory; uploads and
//! downloads go through a temporary host-visible staging buffer.

use ash::vk;
use gpu_allocator::vulkan::{Allocation, AllocationCreateDesc, AllocationScheme};
use gpu_allocator::MemoryLocation;

use super::context::{vk_err, GpuContext, GpuError};

pub struct GpuBuffer {
    pub buffer: vk::Buffer,
    allocation: Option<Allocation>,
    pub size: u64,
    pub name: String,
}

impl GpuContext {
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
        let allocation = self
            .allocator
            .lock()
            .map_err(|_| GpuError::Other("the memory allocator lock is poisoned".into()))?
            .allocate(&AllocationCreateDesc {
                name,
                requirements,
                location,
                linear: true,
                allocation_scheme: AllocationScheme::GpuAllocatorManaged,
            });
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
        })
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
            return Err(GpuError::Other(format!(
                "uploading {} bytes at offset {offset} overflows buffer {:?} of {} bytes",
                bytes.len(),
                target.name,
                target.size
            )));
        }
        let mut staging = self.create_buffer(
            &format!("staging for {}", target.name),
            bytes.len() as u64,
            vk::BufferUsageFlags::TRANSFER_SRC,
            MemoryLocation::CpuToGpu,
        )?;
        let result = (|| {
            let mapped = staging
                .allocation
                .as_mut()
                .and_then(|a| a.mapped_slice_mut())
                .ok_or_else(|| {
                    GpuError::Other(format!(
                        "staging buffer for {:?} is not host-visible",
                        target.name
                    ))
                })?;
            mapped[..bytes.len()].copy_from_slice(bytes);
            self.submit_and_wait(&format!("upload to {}", target.name), |rec| {
                rec.copy_buffer(&staging, 0, target, offset, bytes.len() as u64);
            })
        })();
        self.destroy_buffer(staging);
        result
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
            .submit_and_wait(&format!("download of {}", source.name), |rec| {
                // Earlier submissions' shader writes are not visible to a copy by queue order
                // alone; the copy's writes must be made visible to the host.
                rec.barrier();
                rec.copy_buffer(source, 0, &staging, 0, source.size);
                rec.barrier_to_host();
            })
            .and_then(|_| {
                staging
                    .allocation
                    .as_ref()
                    .and_then(|a| a.mapped_slice())
                    .map(|s| s[..source.size as usize].to_vec())
                    .ok_or_else(|| {
                        GpuError::Other(format!(
                            "readback buffer for {:?} is not host-visible",
                            source.name
                        ))
                    })
            });
        self.destroy_buffer(staging);
        result
    }
}
