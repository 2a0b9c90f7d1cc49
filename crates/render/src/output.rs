//! Output images: the formats a frame renders into, readback to the CPU and atomic PNG/EXR writes.

use std::path::Path;

use crate::device::GpuContext;
use crate::error::RenderError;
use crate::uniforms::align_to;

/// The 8-bit output format (PNG).
pub const LDR_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8UnormSrgb;
/// The HDR scene colour format.
pub const HDR_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba16Float;
/// The exact float format of EXR output.
pub const FLOAT_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba32Float;

/// What the frame's final image is for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OutputKind {
    /// 8-bit sRGB (PNG): HDR scenes are tonemapped into it, LDR scenes render straight into it.
    Png,
    /// Exact linear float RGBA (EXR): the scene colour before tonemapping, in `Rgba32Float`.
    Exr,
}

/// The image a frame produced.
#[derive(Debug, Clone)]
pub enum OutputImage {
    /// 8-bit sRGB-encoded RGBA.
    Srgb8 {
        /// Width.
        width: u32,
        /// Height.
        height: u32,
        /// Row-major RGBA8.
        rgba: Vec<u8>,
    },
    /// Linear float RGBA.
    Float {
        /// Width.
        width: u32,
        /// Height.
        height: u32,
        /// Row-major RGBA32F.
        rgba: Vec<f32>,
    },
}

/// Copies one layer of a texture (mip 0) to the CPU, rows packed tightly.
pub fn read_texture_layer(
    ctx: &GpuContext,
    texture: &wgpu::Texture,
    layer: u32,
    bytes_per_pixel: u32,
) -> Result<Vec<u8>, RenderError> {
    let (width, height) = (texture.width(), texture.height());
    let unpadded = width * bytes_per_pixel;
    let padded = align_to(unpadded as u64, wgpu::COPY_BYTES_PER_ROW_ALIGNMENT as u64) as u32;
    let buffer = ctx.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("readback"),
        size: padded as u64 * height as u64,
        usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
        mapped_at_creation: false,
    });
    let mut encoder = ctx
        .device
        .create_command_encoder(&wgpu::CommandEncoderDescriptor {
            label: Some("readback"),
        });
    encoder.copy_texture_to_buffer(
        wgpu::TexelCopyTextureInfo {
            texture,
            mip_level: 0,
            origin: wgpu::Origin3d {
                x: 0,
                y: 0,
                z: layer,
            },
            // A depth-stencil target is read as its depth.
            aspect: if texture.format().has_stencil_aspect() {
                wgpu::TextureAspect::DepthOnly
            } else {
                wgpu::TextureAspect::All
            },
        },
        wgpu::TexelCopyBufferInfo {
            buffer: &buffer,
            layout: wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(padded),
                rows_per_image: Some(height),
            },
        },
        wgpu::Extent3d {
            width,
            height,
            depth_or_array_layers: 1,
        },
    );
    ctx.queue.submit([encoder.finish()]);
    let slice = buffer.slice(..);
    slice.map_async(wgpu::MapMode::Read, |_| {});
    ctx.wait_idle()?;
    let mapped = slice
        .get_mapped_range()
        .map_err(|e| RenderError::Device(format!("reading back a texture failed: {e}")))?;
    let mut out = Vec::with_capacity((unpadded * height) as usize);
    for row in 0..height as usize {
        let start = row * padded as usize;
        out.extend_from_slice(&mapped[start..start + unpadded as usize]);
    }
    drop(mapped);
    buffer.unmap();
    Ok(out)
}

/// Writes an output image to `path` (PNG or EXR by extension) atomically: a temporary file
/// beside it is renamed into place, so a failure never leaves a partial file.
pub fn write_image(image: &OutputImage, path: &Path) -> Result<(), RenderError> {
    let fail = |message: String| RenderError::Output {
        path: path.display().to_string(),
        message,
    };
    let extension = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_lowercase);
    let file_name = path
        .file_name()
        .and_then(|f| f.to_str())
        .unwrap_or("output");
    let temp = path.with_file_name(format!(".{file_name}.partial"));
    let result = match (image, extension.as_deref()) {
        (
            OutputImage::Srgb8 {
                width,
                height,
                rgba,
            },
            Some("png"),
        ) => image::RgbaImage::from_raw(*width, *height, rgba.clone())
            .ok_or_else(|| fail("image size mismatch".into()))?
            .save_with_format(&temp, image::ImageFormat::Png),
        (
            OutputImage::Float {
                width,
                height,
                rgba,
            },
            Some("exr"),
        ) => image::Rgba32FImage::from_raw(*width, *height, rgba.clone())
            .ok_or_else(|| fail("image size mismatch".into()))?
            .save_with_format(&temp, image::ImageFormat::OpenExr),
        _ => return Err(fail(
            "the output must end in .png (8-bit sRGB) or .exr (linear float) matching the render"
                .into(),
        )),
    };
    if let Err(e) = result {
        let _ = std::fs::remove_file(&temp);
        return Err(fail(format!(
            "{e}; check that the folder exists and is writable"
        )));
    }
    std::fs::rename(&temp, path).map_err(|e| {
        let _ = std::fs::remove_file(&temp);
        fail(format!("{e}; check that the folder exists and is writable"))
    })
}
