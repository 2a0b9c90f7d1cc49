//! GPU measurements of a frame: timestamps around each pass, occlusion queries per draw.

use crate::device::GpuContext;
use crate::error::RenderError;
use crate::passes::FramePass;
use crate::uniforms::align_to;

/// GPU measurements of one frame.
#[derive(Debug, Clone)]
pub struct FrameStats {
    /// GPU time of each pass in milliseconds (empty when the adapter has no timestamp queries).
    pub pass_ms: Vec<(FramePass, f64)>,
    /// Samples that passed the depth test in the forward pass (each is shaded once).
    pub samples_shaded: u64,
    /// Pixels x MSAA samples of the target.
    pub pixels: u64,
    /// Samples passing per draw (index = draw), forward pass.
    pub samples_per_draw: Vec<u64>,
}

impl FrameStats {
    /// Shaded samples per pixel in the forward pass (1.0 = every covered pixel shaded once).
    pub fn samples_per_pixel(&self) -> f64 {
        self.samples_shaded as f64 / self.pixels.max(1) as f64
    }

    /// Total GPU time of the shadow passes (main-light cascades and additional-light slices).
    pub fn shadow_ms(&self) -> f64 {
        self.pass_ms
            .iter()
            .filter(|(p, _)| {
                matches!(
                    p,
                    FramePass::ShadowCascade(_) | FramePass::AdditionalShadow(_)
                )
            })
            .map(|(_, ms)| ms)
            .sum()
    }

    /// Total GPU time of all passes.
    pub fn total_ms(&self) -> f64 {
        self.pass_ms.iter().map(|(_, ms)| ms).sum()
    }
}

/// Query sets and buffers for [`FrameStats`], created on first use.
pub(crate) struct Profiler {
    pub(crate) timestamps: Option<wgpu::QuerySet>,
    timestamp_count: u32,
    pub(crate) occlusion: wgpu::QuerySet,
    occlusion_count: u32,
    resolve: wgpu::Buffer,
    readback: wgpu::Buffer,
}

impl Profiler {
    pub(crate) fn new(ctx: &GpuContext, passes: u32, draws: u32) -> Profiler {
        let device = &ctx.device;
        let timestamp_count = 2 * passes;
        let occlusion_count = draws.max(1);
        let timestamps = ctx.timestamps.then(|| {
            device.create_query_set(&wgpu::QuerySetDescriptor {
                label: Some("pass timestamps"),
                ty: wgpu::QueryType::Timestamp,
                count: timestamp_count,
            })
        });
        let occlusion = device.create_query_set(&wgpu::QuerySetDescriptor {
            label: Some("draw occlusion"),
            ty: wgpu::QueryType::Occlusion,
            count: occlusion_count,
        });
        let size = align_to(8 * occlusion_count as u64, 256) + 8 * timestamp_count as u64;
        let resolve = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("query resolve"),
            size: align_to(size, 256),
            usage: wgpu::BufferUsages::QUERY_RESOLVE | wgpu::BufferUsages::COPY_SRC,
            mapped_at_creation: false,
        });
        let readback = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("query readback"),
            size: align_to(size, 256),
            usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
            mapped_at_creation: false,
        });
        Profiler {
            timestamps,
            timestamp_count,
            occlusion,
            occlusion_count,
            resolve,
            readback,
        }
    }

    pub(crate) fn resolve(&self, encoder: &mut wgpu::CommandEncoder) {
        // Occlusion results first (offset 0), timestamps after them (offsets must be 256-aligned).
        encoder.resolve_query_set(&self.occlusion, 0..self.occlusion_count, &self.resolve, 0);
        if let Some(timestamps) = &self.timestamps {
            let offset = align_to(8 * self.occlusion_count as u64, 256);
            encoder.resolve_query_set(timestamps, 0..self.timestamp_count, &self.resolve, offset);
        }
        encoder.copy_buffer_to_buffer(&self.resolve, 0, &self.readback, 0, self.resolve.size());
    }

    pub(crate) fn read(
        &self,
        ctx: &GpuContext,
    ) -> Result<(Option<Vec<u64>>, Vec<u64>), RenderError> {
        let slice = self.readback.slice(..);
        slice.map_async(wgpu::MapMode::Read, |_| {});
        ctx.wait_idle()?;
        let data = slice
            .get_mapped_range()
            .map_err(|e| RenderError::Device(format!("reading GPU queries failed: {e}")))?;
        let values: &[u64] = bytemuck::cast_slice(&data);
        let samples = values[..self.occlusion_count as usize].to_vec();
        let offset = (align_to(8 * self.occlusion_count as u64, 256) / 8) as usize;
        let ticks = self
            .timestamps
            .as_ref()
            .filter(|_| offset + self.timestamp_count as usize <= values.len())
            .map(|_| values[offset..offset + self.timestamp_count as usize].to_vec());
        drop(data);
        self.readback.unmap();
        Ok((ticks, samples))
    }
}
