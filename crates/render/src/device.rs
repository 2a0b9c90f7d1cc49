//! The headless GPU device: adapter selection honouring `WGPU_BACKEND` and `WGPU_ADAPTER_NAME`.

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
            | wgpu::Features::PIPELINE_CACHE;
        let required_features = supported & optional;
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("penumbra device"),
            required_features,
            required_limits: wgpu::Limits::default().using_resolution(adapter.limits()),
            ..Default::default()
        }))
        .map_err(|e| RenderError::Device(format!("{}: {e}", describe(&info))))?;
        Ok(GpuContext {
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

    /// Blocks until all submitted work is done.
    pub fn wait_idle(&self) -> Result<(), RenderError> {
        self.device
            .poll(wgpu::PollType::wait_indefinitely())
            .map(|_| ())
            .map_err(|e| RenderError::Device(format!("waiting for the GPU failed: {e}")))
    }
}

fn describe(info: &wgpu::AdapterInfo) -> String {
    format!("{} ({:?})", info.name, info.backend)
}
