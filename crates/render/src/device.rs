//! The headless GPU device: adapter selection honouring `WGPU_BACKEND` and `WGPU_ADAPTER_NAME`,
//! and the device's failures (loss, out of memory, rejected commands) turned into errors.

use std::sync::{Arc, Mutex, PoisonError};

use crate::error::RenderError;

/// Debian package that provides software Vulkan (lavapipe) and GL (llvmpipe) adapters.
pub const SOFTWARE_ADAPTER_PACKAGE: &str = "mesa-vulkan-drivers";

/// A wgpu device and queue with the adapter they came from. Create one and keep it: pipelines
/// and resources built on it are cached across frames.
#[derive(Clone)]
pub struct GpuContext {
    /// The adapter.
    pub adapter: wgpu::Adapter,
    /// The logical device.
    pub device: wgpu::Device,
    /// Its queue.
    pub queue: wgpu::Queue,
    /// Adapter name and backend, for logs and reports.
    pub info: wgpu::AdapterInfo,
    /// Whether depth clip control (unclipped depth) is available, for shadow pancaking.
    pub unclipped_depth: bool,
    /// Whether GPU timestamp queries are available (frame capture timings).
    pub timestamps: bool,
    /// Whether the adapter offers a driver pipeline cache (wgpu's `PipelineCache`).
    pub pipeline_cache: bool,
    /// What wgpu's callbacks reported, for [`GpuContext::check`].
    failures: Arc<Failures>,
}

/// What wgpu reported through the device's callbacks: its loss, which is final, and the first
/// error no error scope caught (out of memory, validation, internal). wgpu's default handler
/// panics on such an error; this one keeps it for the next [`GpuContext::check`].
#[derive(Debug, Default)]
struct Failures {
    lost: Mutex<Option<String>>,
    error: Mutex<Option<RenderError>>,
}

impl Failures {
    fn install(device: &wgpu::Device) -> Arc<Failures> {
        let failures = Arc::new(Failures::default());
        let on_error = Arc::clone(&failures);
        device.on_uncaptured_error(Arc::new(move |error: wgpu::Error| {
            let error = match error {
                wgpu::Error::OutOfMemory { source } => RenderError::OutOfMemory(source.to_string()),
                other => RenderError::Gpu(other.to_string()),
            };
            // A poisoned lock only means another thread panicked mid-assignment of an Option.
            let mut slot = on_error
                .error
                .lock()
                .unwrap_or_else(PoisonError::into_inner);
            // Keep the first: later errors usually follow from it (a resource that failed).
            slot.get_or_insert(error);
        }));
        let on_lost = Arc::clone(&failures);
        device.set_device_lost_callback(move |reason, message| {
            let reason = match reason {
                wgpu::DeviceLostReason::Destroyed => "destroyed",
                wgpu::DeviceLostReason::Unknown => "lost by the driver",
            };
            let mut slot = on_lost.lost.lock().unwrap_or_else(PoisonError::into_inner);
            slot.get_or_insert(if message.is_empty() {
                reason.to_string()
            } else {
                format!("{reason}: {message}")
            });
        });
        failures
    }
}

impl GpuContext {
    /// Opens a device on the adapter chosen by `WGPU_BACKEND` (comma list: `vulkan`, `gl`, ...)
    /// and `WGPU_ADAPTER_NAME` (case-insensitive substring), or the default adapter.
    ///
    /// Adapters are enumerated here rather than with wgpu's env helper, which panics when no
    /// adapter matches the name.
    pub fn new() -> Result<GpuContext, RenderError> {
        // Without WGPU_BACKEND, try Vulkan (and Metal, DX12) first and GL only when none has an
        // adapter: probing GL (EGL) on a headless machine prints warnings even when Vulkan serves.
        let tries = match wgpu::Backends::from_env() {
            Some(requested) => vec![requested],
            None => vec![
                wgpu::Backends::VULKAN | wgpu::Backends::METAL | wgpu::Backends::DX12,
                wgpu::Backends::GL,
            ],
        };
        let mut adapters = Vec::new();
        for backends in tries {
            let instance = wgpu::Instance::new(wgpu::InstanceDescriptor {
                backends,
                flags: wgpu::InstanceFlags::empty(),
                ..wgpu::InstanceDescriptor::new_without_display_handle()
            });
            adapters = pollster::block_on(instance.enumerate_adapters(backends));
            if !adapters.is_empty() {
                break;
            }
        }
        let name_filter = std::env::var("WGPU_ADAPTER_NAME")
            .ok()
            .filter(|s| !s.is_empty());
        let available: Vec<String> = adapters.iter().map(|a| describe(&a.get_info())).collect();

        let adapter = match &name_filter {
            Some(wanted) => {
                let wanted_lower = wanted.to_lowercase();
                adapters
                    .into_iter()
                    .find(|a| a.get_info().name.to_lowercase().contains(&wanted_lower))
            }
            // Prefer Vulkan over GL, then a real GPU over a software one.
            None => adapters.into_iter().min_by_key(|a| {
                let info = a.get_info();
                let backend_rank = match info.backend {
                    wgpu::Backend::Vulkan => 0,
                    wgpu::Backend::Metal | wgpu::Backend::Dx12 => 1,
                    _ => 2,
                };
                let type_rank = match info.device_type {
                    wgpu::DeviceType::DiscreteGpu => 0,
                    wgpu::DeviceType::IntegratedGpu => 1,
                    wgpu::DeviceType::Cpu => 2,
                    _ => 3,
                };
                (backend_rank, type_rank)
            }),
        };
        let Some(adapter) = adapter else {
            return Err(RenderError::NoAdapter {
                wanted: name_filter,
                available,
            });
        };

        let info = adapter.get_info();
        let supported = adapter.features();
        let optional = wgpu::Features::DEPTH_CLIP_CONTROL
            | wgpu::Features::TIMESTAMP_QUERY
            | wgpu::Features::TIMESTAMP_QUERY_INSIDE_ENCODERS
            | wgpu::Features::TEXTURE_ADAPTER_SPECIFIC_FORMAT_FEATURES
            | wgpu::Features::FLOAT32_FILTERABLE
            | wgpu::Features::FLOAT32_BLENDABLE
            | wgpu::Features::DEPTH32FLOAT_STENCIL8
            | wgpu::Features::PIPELINE_CACHE;
        let required_features = supported & optional;
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("penumbra device"),
            required_features,
            required_limits: wgpu::Limits::default().using_resolution(adapter.limits()),
            ..Default::default()
        }))
        .map_err(|e| RenderError::Device(format!("{}: {e}", describe(&info))))?;
        let failures = Failures::install(&device);
        Ok(GpuContext {
            failures,
            unclipped_depth: required_features.contains(wgpu::Features::DEPTH_CLIP_CONTROL),
            timestamps: required_features.contains(wgpu::Features::TIMESTAMP_QUERY),
            pipeline_cache: required_features.contains(wgpu::Features::PIPELINE_CACHE),
            adapter,
            device,
            queue,
            info,
        })
    }

    /// "name (backend)", as printed by the CLI.
    pub fn adapter_description(&self) -> String {
        describe(&self.info)
    }

    /// Blocks until all submitted work is done, then [checks](GpuContext::check) for failures.
    pub fn wait_idle(&self) -> Result<(), RenderError> {
        self.device
            .poll(wgpu::PollType::wait_indefinitely())
            .map_err(|e| RenderError::Device(format!("waiting for the GPU failed: {e}")))?;
        self.check()
    }

    /// The device's loss ([`RenderError::DeviceLost`], returned by every check from then on),
    /// or the first GPU error since the last check ([`RenderError::OutOfMemory`],
    /// [`RenderError::Gpu`]; taken, so that a long-lived renderer goes on with its next job).
    /// The renderer checks after building a scene's resources and after each wait, so a frame
    /// whose resources or commands failed is never read back.
    pub fn check(&self) -> Result<(), RenderError> {
        let lost = self
            .failures
            .lost
            .lock()
            .unwrap_or_else(PoisonError::into_inner);
        if let Some(message) = lost.as_ref() {
            return Err(RenderError::DeviceLost(message.clone()));
        }
        drop(lost);
        let mut error = self
            .failures
            .error
            .lock()
            .unwrap_or_else(PoisonError::into_inner);
        match error.take() {
            Some(e) => Err(e),
            None => Ok(()),
        }
    }
}

/// A GPU failure [`GpuContext::inject_fault`] can cause, to test how renders fail.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GpuFault {
    /// The device is destroyed: what a driver reset or a removed GPU looks like to wgpu.
    LoseDevice,
    /// A texture no GPU has memory for is created: 8192 x 8192 x 256 layers of RGBA32F
    /// (256 GiB), inside wgpu's default limits, so it fails for memory rather than validation.
    OutOfMemory,
}

impl GpuContext {
    /// Makes the device fail as `fault` says. For tests (the CLI's `PENUMBRA_TEST_GPU_FAULT`,
    /// docs/reliability.md); the next [`GpuContext::check`] reports it.
    pub fn inject_fault(&self, fault: GpuFault) {
        match fault {
            GpuFault::LoseDevice => self.device.destroy(),
            GpuFault::OutOfMemory => {
                // Dropped at once: only the error it raises matters.
                let _ = self.device.create_texture(&wgpu::TextureDescriptor {
                    label: Some("injected out-of-memory"),
                    size: wgpu::Extent3d {
                        width: 8192,
                        height: 8192,
                        depth_or_array_layers: 256,
                    },
                    mip_level_count: 1,
                    sample_count: 1,
                    dimension: wgpu::TextureDimension::D2,
                    format: wgpu::TextureFormat::Rgba32Float,
                    usage: wgpu::TextureUsages::TEXTURE_BINDING,
                    view_formats: &[],
                });
            }
        }
    }
}

fn describe(info: &wgpu::AdapterInfo) -> String {
    format!("{} ({:?})", info.name, info.backend)
}
