//! Test-only fault injection: `SPPM_TEST_FAULT` makes the n-th submission or allocation fail
//! as a device would, so that the tests can check what a user then sees (tests/long_renders_device.rs).
//!
//! - `device-lost:N`: the N-th submission (1-based) and every one after it fail with
//!   VK_ERROR_DEVICE_LOST, as a lost device does;
//! - `out-of-memory:N`: the N-th submission fails with VK_ERROR_OUT_OF_DEVICE_MEMORY;
//! - `allocation:N`: the N-th buffer or image allocation fails as gpu-allocator's would;
//! - `storage-buffer-range:BYTES`: the device reports a maxStorageBufferRange of BYTES where
//!   its own is larger, as a smaller device does (tests/modes_device.rs);
//! - `hash-cells:N`: the photon grid has at most N hash cells (rounded up to a power of two of
//!   at least `SCAN_TILE`), so that many cells share a bucket and more rows of cells wrap past
//!   the table's end (tests/modes_device.rs).

use std::sync::atomic::{AtomicU64, Ordering};

use ash::vk;

use super::context::GpuError;

pub const FAULT_VARIABLE: &str = "SPPM_TEST_FAULT";

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Fault {
    DeviceLost(u64),
    OutOfMemory(u64),
    Allocation(u64),
    StorageBufferRange(u64),
    HashCells(u64),
}

/// The fault asked for, and the submissions and allocations counted so far.
#[derive(Debug, Default)]
pub struct FaultInjection {
    fault: Option<Fault>,
    submissions: AtomicU64,
    allocations: AtomicU64,
}

impl FaultInjection {
    /// From `SPPM_TEST_FAULT`; none when it is unset.
    pub fn from_environment() -> Result<FaultInjection, GpuError> {
        let Ok(spec) = std::env::var(FAULT_VARIABLE) else {
            return Ok(FaultInjection::default());
        };
        let bad = || GpuError::BadFaultSpec {
            variable: FAULT_VARIABLE,
            spec: spec.clone(),
        };
        let (kind, n) = spec.split_once(':').ok_or_else(bad)?;
        let n: u64 = n.parse().map_err(|_| bad())?;
        let fault = match kind {
            "device-lost" => Fault::DeviceLost(n),
            "out-of-memory" => Fault::OutOfMemory(n),
            "allocation" => Fault::Allocation(n),
            "storage-buffer-range" => Fault::StorageBufferRange(n),
            "hash-cells" => Fault::HashCells(n),
            _ => return Err(bad()),
        };
        Ok(FaultInjection {
            fault: Some(fault),
            ..FaultInjection::default()
        })
    }

    /// Counts a submission; the error it is to fail with, if any.
    pub fn submission(&self) -> Option<vk::Result> {
        let n = self.submissions.fetch_add(1, Ordering::Relaxed) + 1;
        match self.fault {
            Some(Fault::DeviceLost(at)) if n >= at => Some(vk::Result::ERROR_DEVICE_LOST),
            Some(Fault::OutOfMemory(at)) if n == at => Some(vk::Result::ERROR_OUT_OF_DEVICE_MEMORY),
            _ => None,
        }
    }

    /// The maxStorageBufferRange the device is to report, from the one it has.
    pub fn storage_buffer_range(&self, device_range: u32) -> u32 {
        match self.fault {
            Some(Fault::StorageBufferRange(bytes)) => {
                device_range.min(bytes.min(u32::MAX as u64) as u32)
            }
            _ => device_range,
        }
    }

    /// The most hash cells the photon grid is to have, if a fault caps them.
    pub fn hash_cells(&self) -> Option<u64> {
        match self.fault {
            Some(Fault::HashCells(cells)) => Some(cells),
            _ => None,
        }
    }

    /// Counts an allocation; whether it is to fail.
    pub fn allocation(&self) -> bool {
        let n = self.allocations.fetch_add(1, Ordering::Relaxed) + 1;
        self.fault == Some(Fault::Allocation(n))
    }
}
