//! Thin ash wrappers (DESIGN.md §8): context and device selection, buffers and images through gpu-allocator,
//! compute pipelines with specialization constants, one-shot command submission, timestamps.

mod commands;
mod context;
mod faults;
mod memory;
mod pipeline;
mod timing;

pub use commands::{Recorder, Submission};
pub use context::{list_devices, DeviceInfo, GpuContext, GpuError, Validation};
pub use faults::FAULT_VARIABLE;
pub use memory::{GpuBuffer, GpuImage, TEXEL_BYTES};
pub use pipeline::{ComputePipeline, DescriptorBindings};
pub use timing::{PassTime, PassTimer};
