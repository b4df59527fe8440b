//! Vulkan instance, device selection and the queue every pass runs on.

use std::ffi::{c_void, CStr, CString};
use std::mem::ManuallyDrop;
use std::sync::{Arc, Mutex};

use ash::vk;
use gpu_allocator::vulkan::{Allocator, AllocatorCreateDesc};

/// An error from the GPU layer, naming the operation that failed.
#[derive(Debug, thiserror::Error)]
pub enum GpuError {
    #[error("{what}: the device was lost (VK_ERROR_DEVICE_LOST): the driver reset it, often for a dispatch that ran past a display's watchdog (lower --max-dispatch-ms) or for a driver fault")]
    DeviceLost { what: String },
    #[error("{what}: out of device memory (VK_ERROR_OUT_OF_DEVICE_MEMORY); render fewer pixels or --photons per iteration")]
    OutOfDeviceMemory { what: String },
    #[error("loading the Vulkan library failed ({0}); install a Vulkan loader and driver (Debian: libvulkan1 mesa-vulkan-drivers, or run tools/setup.sh)")]
    Loader(String),
    #[error("{operation}: {result}")]
    Vulkan {
        operation: String,
        result: vk::Result,
    },
    #[error("no Vulkan device found; install a driver (Debian: mesa-vulkan-drivers gives lavapipe, a CPU device)")]
    NoDevice,
    #[error("no Vulkan device matches --device {0:?}; `sppm devices` lists them")]
    NoMatchingDevice(String),
    #[error("device {device:?} lacks what sppm needs: {missing}")]
    MissingFeatures { device: String, missing: String },
    #[error("validation layer VK_LAYER_KHRONOS_validation was required but is not installed (Debian: vulkan-validationlayers)")]
    NoValidationLayer,
    #[error("{operation}: {message}")]
    Allocation { operation: String, message: String },
    #[error("reading the SPIR-V of {shader}: {message}")]
    InvalidSpirv {
        shader: &'static str,
        message: String,
    },
    #[error("{purpose} buffer for {buffer:?} is not host-visible")]
    NotHostVisible {
        purpose: &'static str,
        buffer: String,
    },
    #[error("the memory allocator lock is poisoned")]
    AllocatorPoisoned,
    #[error(
        "uploading {bytes} bytes at offset {offset} overflows buffer {buffer:?} of {size} bytes"
    )]
    UploadOverflow {
        bytes: usize,
        offset: u64,
        buffer: String,
        size: u64,
    },
    #[error("uploading {texels} texels to image {image:?} of {width}x{height}")]
    ImageSizeMismatch {
        texels: usize,
        image: String,
        width: u32,
        height: u32,
    },
    #[error("{variable}={spec:?}: expected device-lost:N, out-of-memory:N, allocation:N, storage-buffer-range:BYTES or hash-cells:N")]
    BadFaultSpec {
        variable: &'static str,
        spec: String,
    },
}

/// A failed submission or wait: a lost device and exhausted memory get their own errors.
pub(crate) fn submission_err(what: impl Into<String>) -> impl FnOnce(vk::Result) -> GpuError {
    let what = what.into();
    move |result| match result {
        vk::Result::ERROR_DEVICE_LOST => GpuError::DeviceLost { what },
        vk::Result::ERROR_OUT_OF_DEVICE_MEMORY | vk::Result::ERROR_OUT_OF_HOST_MEMORY => {
            GpuError::OutOfDeviceMemory { what }
        }
        result => GpuError::Vulkan {
            operation: what,
            result,
        },
    }
}

pub(crate) fn vk_err(operation: impl Into<String>) -> impl FnOnce(vk::Result) -> GpuError {
    let operation = operation.into();
    move |result| GpuError::Vulkan { operation, result }
}

/// Whether to enable VK_LAYER_KHRONOS_validation.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Validation {
    Off,
    /// On when the layer is installed (tests).
    IfInstalled,
    Required,
}

#[derive(Clone, Debug)]
pub struct DeviceInfo {
    pub index: usize,
    pub name: String,
    pub device_type: vk::PhysicalDeviceType,
    pub api_version: u32,
    pub driver: String,
    /// VK_KHR_shader_clock with `shaderSubgroupClock`: the photon pass can time its sections
    /// (`sppm bench`); enabled on the logical device when present.
    pub subgroup_clock: bool,
}

impl DeviceInfo {
    pub fn type_name(&self) -> &'static str {
        match self.device_type {
            vk::PhysicalDeviceType::DISCRETE_GPU => "discrete GPU",
            vk::PhysicalDeviceType::INTEGRATED_GPU => "integrated GPU",
            vk::PhysicalDeviceType::VIRTUAL_GPU => "virtual GPU",
            vk::PhysicalDeviceType::CPU => "CPU",
            _ => "other",
        }
    }

    pub fn api_version_string(&self) -> String {
        format!(
            "{}.{}.{}",
            vk::api_version_major(self.api_version),
            vk::api_version_minor(self.api_version),
            vk::api_version_patch(self.api_version)
        )
    }

    /// Selection order when no --device is given: discrete, integrated, virtual, CPU, other.
    fn preference(&self) -> u32 {
        match self.device_type {
            vk::PhysicalDeviceType::DISCRETE_GPU => 0,
            vk::PhysicalDeviceType::INTEGRATED_GPU => 1,
            vk::PhysicalDeviceType::VIRTUAL_GPU => 2,
            vk::PhysicalDeviceType::CPU => 3,
            _ => 4,
        }
    }
}

/// Validation messages (warnings and errors) seen by the debug messenger.
#[derive(Default)]
pub struct ValidationLog {
    pub messages: Mutex<Vec<String>>,
}

pub struct GpuContext {
    _entry: ash::Entry,
    pub instance: ash::Instance,
    debug_instance: Option<ash::ext::debug_utils::Instance>,
    debug_messenger: vk::DebugUtilsMessengerEXT,
    debug_device: Option<ash::ext::debug_utils::Device>,
    validation_log: Arc<ValidationLog>,
    pub physical_device: vk::PhysicalDevice,
    pub device: ash::Device,
    pub queue: vk::Queue,
    pub queue_family: u32,
    pub info: DeviceInfo,
    pub limits: vk::PhysicalDeviceLimits,
    /// maxMemoryAllocationSize (Vulkan 1.1): the largest buffer a render allocates, where
    /// maxStorageBufferRange does not bound it (buffers accessed only through texel views).
    pub max_allocation_bytes: u64,
    /// Nanoseconds per timestamp tick; None when the queue has no timestamps.
    pub timestamp_period_ns: Option<f64>,
    pub timestamp_valid_mask: u64,
    pub allocator: ManuallyDrop<Mutex<Allocator>>,
    pub(crate) command_pool: vk::CommandPool,
    pub validation_enabled: bool,
    /// `SPPM_TEST_FAULT` (faults.rs); nothing unless a test sets it.
    pub(crate) faults: super::faults::FaultInjection,
}

const VALIDATION_LAYER: &CStr = c"VK_LAYER_KHRONOS_validation";

unsafe extern "system" fn debug_callback(
    severity: vk::DebugUtilsMessageSeverityFlagsEXT,
    _types: vk::DebugUtilsMessageTypeFlagsEXT,
    data: *const vk::DebugUtilsMessengerCallbackDataEXT<'_>,
    user: *mut c_void,
) -> vk::Bool32 {
    if data.is_null() || user.is_null() {
        return vk::FALSE;
    }
    // SAFETY: `user` is the ValidationLog kept alive by the context for the messenger's life.
    let log = unsafe { &*(user as *const ValidationLog) };
    let message = unsafe { (*data).message_as_c_str() }
        .map(|m| m.to_string_lossy().into_owned())
        .unwrap_or_default();
    if let Ok(mut messages) = log.messages.lock() {
        messages.push(format!("{severity:?}: {message}"));
    }
    vk::FALSE
}

fn load_entry() -> Result<ash::Entry, GpuError> {
    // SAFETY: loading the system Vulkan loader; its symbols are trusted.
    unsafe { ash::Entry::load() }.map_err(|e| GpuError::Loader(e.to_string()))
}

fn create_instance(
    entry: &ash::Entry,
    layers: &[*const i8],
    extensions: &[*const i8],
) -> Result<ash::Instance, GpuError> {
    let app = vk::ApplicationInfo::default()
        .application_name(c"sppm")
        .engine_name(c"sppm")
        .api_version(vk::API_VERSION_1_2);
    let create = vk::InstanceCreateInfo::default()
        .application_info(&app)
        .enabled_layer_names(layers)
        .enabled_extension_names(extensions);
    // SAFETY: valid create info with 'static strings.
    unsafe { entry.create_instance(&create, None) }.map_err(vk_err("creating the Vulkan instance"))
}

fn describe(instance: &ash::Instance, index: usize, device: vk::PhysicalDevice) -> DeviceInfo {
    let mut driver = vk::PhysicalDeviceDriverProperties::default();
    let mut props2 = vk::PhysicalDeviceProperties2::default().push_next(&mut driver);
    // SAFETY: `device` came from this instance.
    unsafe { instance.get_physical_device_properties2(device, &mut props2) };
    let props = props2.properties;
    // SAFETY: as above.
    let extensions =
        unsafe { instance.enumerate_device_extension_properties(device) }.unwrap_or_default();
    let has_clock_extension = extensions
        .iter()
        .any(|e| e.extension_name_as_c_str().ok() == Some(ash::khr::shader_clock::NAME));
    let mut clock = vk::PhysicalDeviceShaderClockFeaturesKHR::default();
    if has_clock_extension {
        let mut features = vk::PhysicalDeviceFeatures2::default().push_next(&mut clock);
        // SAFETY: as above; the extension is present, so its feature struct may be chained.
        unsafe { instance.get_physical_device_features2(device, &mut features) };
    }
    DeviceInfo {
        index,
        name: props
            .device_name_as_c_str()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default(),
        device_type: props.device_type,
        api_version: props.api_version,
        driver: driver
            .driver_info_as_c_str()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default(),
        subgroup_clock: has_clock_extension && clock.shader_subgroup_clock == vk::TRUE,
    }
}

/// All Vulkan devices, in the loader's order (the index `--device` takes).
pub fn list_devices() -> Result<Vec<DeviceInfo>, GpuError> {
    let entry = load_entry()?;
    let instance = create_instance(&entry, &[], &[])?;
    // SAFETY: the instance is alive for the enumeration and destroyed right after.
    let result = unsafe { instance.enumerate_physical_devices() }
        .map_err(vk_err("enumerating Vulkan devices"))
        .map(|devices| {
            devices
                .iter()
                .enumerate()
                .map(|(i, d)| describe(&instance, i, *d))
                .collect()
        });
    unsafe { instance.destroy_instance(None) };
    result
}

/// Picks a device by `--device` (index or case-insensitive name substring), else by preference.
fn choose(infos: &[DeviceInfo], selector: Option<&str>) -> Result<usize, GpuError> {
    if infos.is_empty() {
        return Err(GpuError::NoDevice);
    }
    match selector {
        Some(sel) => {
            if let Ok(index) = sel.parse::<usize>() {
                return infos
                    .iter()
                    .position(|d| d.index == index)
                    .ok_or_else(|| GpuError::NoMatchingDevice(sel.into()));
            }
            let needle = sel.to_lowercase();
            infos
                .iter()
                .position(|d| d.name.to_lowercase().contains(&needle))
                .ok_or_else(|| GpuError::NoMatchingDevice(sel.into()))
        }
        None => infos
            .iter()
            .enumerate()
            .min_by_key(|(i, d)| (d.preference(), *i))
            .map(|(i, _)| i)
            .ok_or(GpuError::NoDevice),
    }
}

/// What sppm needs from a device, each missing item named (Vulkan 1.2 core plus compute limits).
fn missing_requirements(
    info: &DeviceInfo,
    limits: &vk::PhysicalDeviceLimits,
    has_compute_queue: bool,
) -> Vec<String> {
    let mut missing = Vec::new();
    if info.api_version < vk::API_VERSION_1_2 {
        missing.push(format!(
            "Vulkan 1.2 (device has {})",
            info.api_version_string()
        ));
    }
    if !has_compute_queue {
        missing.push("a queue family with VK_QUEUE_COMPUTE_BIT".into());
    }
    if limits.max_compute_work_group_invocations < 256
        || limits.max_compute_work_group_size[0] < 256
    {
        missing.push(format!(
            "maxComputeWorkGroupInvocations >= 256 (device has {})",
            limits.max_compute_work_group_invocations
        ));
    }
    if limits.max_compute_shared_memory_size < 1024 {
        missing.push("maxComputeSharedMemorySize >= 1024".into());
    }
    missing
}

/// The instance, with the validation layer and a debug messenger where asked for and present.
struct InstanceParts {
    instance: ash::Instance,
    debug_instance: Option<ash::ext::debug_utils::Instance>,
    debug_messenger: vk::DebugUtilsMessengerEXT,
    validation_log: Arc<ValidationLog>,
    validation_enabled: bool,
}

impl InstanceParts {
    fn new(entry: &ash::Entry, validation: Validation) -> Result<InstanceParts, GpuError> {
        // SAFETY: plain enumeration calls on a loaded entry.
        let layer_props =
            unsafe { entry.enumerate_instance_layer_properties() }.unwrap_or_default();
        let has_layer = layer_props
            .iter()
            .any(|l| l.layer_name_as_c_str().ok() == Some(VALIDATION_LAYER));
        let ext_props =
            unsafe { entry.enumerate_instance_extension_properties(None) }.unwrap_or_default();
        let has_debug_utils = ext_props
            .iter()
            .any(|e| e.extension_name_as_c_str().ok() == Some(ash::ext::debug_utils::NAME));
        let validation_enabled = match validation {
            Validation::Off => false,
            Validation::IfInstalled => has_layer,
            Validation::Required if has_layer => true,
            Validation::Required => return Err(GpuError::NoValidationLayer),
        };
        let layers: Vec<*const i8> = if validation_enabled {
            vec![VALIDATION_LAYER.as_ptr()]
        } else {
            vec![]
        };
        let extensions: Vec<*const i8> = if has_debug_utils {
            vec![ash::ext::debug_utils::NAME.as_ptr()]
        } else {
            vec![]
        };
        let instance = create_instance(entry, &layers, &extensions)?;

        let validation_log = Arc::new(ValidationLog::default());
        let (debug_instance, debug_messenger) = if has_debug_utils {
            let debug = ash::ext::debug_utils::Instance::new(entry, &instance);
            let messenger = if validation_enabled {
                let create = vk::DebugUtilsMessengerCreateInfoEXT::default()
                    .message_severity(
                        vk::DebugUtilsMessageSeverityFlagsEXT::WARNING
                            | vk::DebugUtilsMessageSeverityFlagsEXT::ERROR,
                    )
                    .message_type(
                        vk::DebugUtilsMessageTypeFlagsEXT::GENERAL
                            | vk::DebugUtilsMessageTypeFlagsEXT::VALIDATION
                            | vk::DebugUtilsMessageTypeFlagsEXT::PERFORMANCE,
                    )
                    .pfn_user_callback(Some(debug_callback))
                    .user_data(Arc::as_ptr(&validation_log) as *mut c_void);
                // SAFETY: the log outlives the messenger (destroyed in Drop before the Arc).
                unsafe { debug.create_debug_utils_messenger(&create, None) }
                    .map_err(vk_err("creating the debug messenger"))?
            } else {
                vk::DebugUtilsMessengerEXT::null()
            };
            (Some(debug), messenger)
        } else {
            (None, vk::DebugUtilsMessengerEXT::null())
        };
        Ok(InstanceParts {
            instance,
            debug_instance,
            debug_messenger,
            validation_log,
            validation_enabled,
        })
    }
}

/// A queue family for the passes: a compute-only one where there is one (no graphics work
/// shares it), else any family with COMPUTE.
fn compute_queue_family(families: &[vk::QueueFamilyProperties]) -> Option<usize> {
    families
        .iter()
        .position(|f| {
            f.queue_flags.contains(vk::QueueFlags::COMPUTE)
                && !f.queue_flags.contains(vk::QueueFlags::GRAPHICS)
        })
        .or_else(|| {
            families
                .iter()
                .position(|f| f.queue_flags.contains(vk::QueueFlags::COMPUTE))
        })
}

/// The device-memory allocator (gpu-allocator) of `device`.
fn create_allocator(
    instance: &ash::Instance,
    device: &ash::Device,
    physical_device: vk::PhysicalDevice,
) -> Result<Allocator, GpuError> {
    Allocator::new(&AllocatorCreateDesc {
        instance: instance.clone(),
        device: device.clone(),
        physical_device,
        debug_settings: Default::default(),
        buffer_device_address: false,
        allocation_sizes: Default::default(),
    })
    .map_err(|e| GpuError::Allocation {
        operation: "creating the memory allocator".into(),
        message: e.to_string(),
    })
}

/// The bits of a timestamp that carry its value (`timestampValidBits`).
fn timestamp_valid_mask(valid_bits: u32) -> u64 {
    if valid_bits >= 64 {
        u64::MAX
    } else {
        (1u64 << valid_bits) - 1
    }
}

impl GpuContext {
    /// The instance, the chosen device, its queue and allocator. Long (about 90 lines): one
    /// Vulkan start-up sequence, each step releasing the ones before it on failure; device
    /// choice, its requirements and the allocator are functions of their own.
    pub fn new(selector: Option<&str>, validation: Validation) -> Result<GpuContext, GpuError> {
        let faults = super::faults::FaultInjection::from_environment()?;
        let entry = load_entry()?;
        let InstanceParts {
            instance,
            debug_instance,
            debug_messenger,
            validation_log,
            validation_enabled,
        } = InstanceParts::new(&entry, validation)?;

        let physical_devices = unsafe { instance.enumerate_physical_devices() }
            .map_err(vk_err("enumerating Vulkan devices"))?;
        let infos: Vec<DeviceInfo> = physical_devices
            .iter()
            .enumerate()
            .map(|(i, d)| describe(&instance, i, *d))
            .collect();
        let chosen = choose(&infos, selector)?;
        let physical_device = physical_devices[chosen];
        let info = infos[chosen].clone();
        let mut props = unsafe { instance.get_physical_device_properties(physical_device) };
        props.limits.max_storage_buffer_range =
            faults.storage_buffer_range(props.limits.max_storage_buffer_range);
        let mut maintenance3 = vk::PhysicalDeviceMaintenance3Properties::default();
        let mut props2 = vk::PhysicalDeviceProperties2::default().push_next(&mut maintenance3);
        // SAFETY: the device came from this instance, which is Vulkan 1.1 or later.
        unsafe { instance.get_physical_device_properties2(physical_device, &mut props2) };
        let max_allocation_bytes = maintenance3.max_memory_allocation_size;
        let families =
            unsafe { instance.get_physical_device_queue_family_properties(physical_device) };
        let queue_family = compute_queue_family(&families);
        let missing = missing_requirements(&info, &props.limits, queue_family.is_some());
        let Some(queue_family) = queue_family.filter(|_| missing.is_empty()) else {
            unsafe {
                if let Some(debug) = &debug_instance {
                    debug.destroy_debug_utils_messenger(debug_messenger, None);
                }
                instance.destroy_instance(None);
            }
            return Err(GpuError::MissingFeatures {
                device: info.name,
                missing: missing.join(", "),
            });
        };
        let timestamp_period_ns = (families[queue_family].timestamp_valid_bits > 0
            && props.limits.timestamp_period > 0.0)
            .then_some(props.limits.timestamp_period as f64);
        let timestamp_valid_mask =
            timestamp_valid_mask(families[queue_family].timestamp_valid_bits);
        let priorities = [1.0f32];
        let queue_info = [vk::DeviceQueueCreateInfo::default()
            .queue_family_index(queue_family as u32)
            .queue_priorities(&priorities)];
        let mut clock =
            vk::PhysicalDeviceShaderClockFeaturesKHR::default().shader_subgroup_clock(true);
        let clock_extension = [ash::khr::shader_clock::NAME.as_ptr()];
        let mut device_create = vk::DeviceCreateInfo::default().queue_create_infos(&queue_info);
        if info.subgroup_clock {
            device_create = device_create
                .enabled_extension_names(&clock_extension)
                .push_next(&mut clock);
        }
        let device =
            unsafe { instance.create_device(physical_device, &device_create, None) }.map_err(
                vk_err(format!("creating the logical device on {}", info.name)),
            )?;
        let queue = unsafe { device.get_device_queue(queue_family as u32, 0) };
        let debug_device = debug_instance
            .as_ref()
            .map(|_| ash::ext::debug_utils::Device::new(&instance, &device));

        let allocator = create_allocator(&instance, &device, physical_device)?;
        let pool_info = vk::CommandPoolCreateInfo::default()
            .queue_family_index(queue_family as u32)
            .flags(vk::CommandPoolCreateFlags::RESET_COMMAND_BUFFER);
        let command_pool = unsafe { device.create_command_pool(&pool_info, None) }
            .map_err(vk_err("creating the command pool"))?;

        let context = GpuContext {
            _entry: entry,
            instance,
            debug_instance,
            debug_messenger,
            debug_device,
            validation_log,
            physical_device,
            device,
            queue,
            queue_family: queue_family as u32,
            info,
            limits: props.limits,
            max_allocation_bytes,
            timestamp_period_ns,
            timestamp_valid_mask,
            allocator: ManuallyDrop::new(Mutex::new(allocator)),
            command_pool,
            validation_enabled,
            faults,
        };
        context.set_name(context.command_pool, "sppm command pool");
        context.set_name(context.queue, "sppm compute queue");
        Ok(context)
    }

    /// Gives a Vulkan object a debug name (shown by validation messages and GPU tools).
    pub fn set_name<H: vk::Handle>(&self, handle: H, name: &str) {
        let (Some(debug), Ok(name)) = (&self.debug_device, CString::new(name)) else {
            return;
        };
        let info = vk::DebugUtilsObjectNameInfoEXT::default()
            .object_handle(handle)
            .object_name(&name);
        // SAFETY: the handle belongs to this device; naming failures are harmless.
        let _ = unsafe { debug.set_debug_utils_object_name(&info) };
    }

    /// Validation warnings and errors reported so far (empty when validation is off).
    pub fn validation_messages(&self) -> Vec<String> {
        self.validation_log
            .messages
            .lock()
            .map(|m| m.clone())
            .unwrap_or_default()
    }

    /// Device memory right now: (bytes in live allocations, bytes of the blocks holding them).
    pub fn memory_in_use(&self) -> (u64, u64) {
        self.allocator
            .lock()
            .map(|a| {
                let report = a.generate_report();
                (report.total_allocated_bytes, report.total_capacity_bytes)
            })
            .unwrap_or((0, 0))
    }

    pub fn wait_idle(&self) {
        // SAFETY: no other thread submits to this device.
        let _ = unsafe { self.device.device_wait_idle() };
    }
}

impl Drop for GpuContext {
    fn drop(&mut self) {
        // Teardown in reverse order of creation.
        unsafe {
            let _ = self.device.device_wait_idle();
            self.device.destroy_command_pool(self.command_pool, None);
            ManuallyDrop::drop(&mut self.allocator);
            self.device.destroy_device(None);
            if let Some(debug) = &self.debug_instance {
                if self.debug_messenger != vk::DebugUtilsMessengerEXT::null() {
                    debug.destroy_debug_utils_messenger(self.debug_messenger, None);
                }
            }
            self.instance.destroy_instance(None);
        }
    }
}
