//! Texture upload with CPU-generated mipmaps, Unity's default textures, and samplers.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use penumbra_scene::environment::CubeLevel;
use penumbra_scene::ImageData;
use penumbra_shader::{DefaultTexture, SamplerFilter, SamplerWrap};

/// The 8-bit texel of a default texture, as Unity's. `bump` is not 8-bit: see `upload_bump`.
fn default_texel(kind: DefaultTexture) -> [u8; 4] {
    match kind {
        DefaultTexture::White => [255, 255, 255, 255],
        DefaultTexture::Black => [0, 0, 0, 0],
        DefaultTexture::Grey => [128, 128, 128, 128],
        // Unused: `bump` is a float texture holding exactly (0.5, 0.5, 1, 1) (upload_bump).
        DefaultTexture::Bump => [128, 128, 255, 255],
    }
}

/// Loads and caches textures: files by (path, sRGB), defaults by (kind, sRGB).
#[derive(Default)]
pub struct TextureCache {
    files: HashMap<(PathBuf, bool), (Arc<ImageData>, wgpu::TextureView)>,
    defaults: HashMap<(DefaultTexture, bool), wgpu::TextureView>,
    embedded: Vec<wgpu::TextureView>,
    /// Cubemaps by source (see `PreparedScene::cubes`), with the mips uploaded.
    cubes: HashMap<Vec<PathBuf>, (Arc<Vec<CubeLevel>>, wgpu::TextureView)>,
    default_cubes: HashMap<DefaultTexture, wgpu::TextureView>,
    samplers: HashMap<(SamplerFilter, SamplerWrap), wgpu::Sampler>,
}

impl TextureCache {
    /// A default texture. `Bump` is always linear whatever `srgb` says.
    pub fn default_texture(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        kind: DefaultTexture,
        srgb: bool,
    ) -> wgpu::TextureView {
        let srgb = srgb && kind != DefaultTexture::Bump;
        self.defaults
            .entry((kind, srgb))
            .or_insert_with(|| {
                if kind == DefaultTexture::Bump {
                    return upload_bump(device, queue);
                }
                let image = ImageData {
                    width: 1,
                    height: 1,
                    rgba8: default_texel(kind).to_vec(),
                };
                upload(device, queue, &image, srgb, &format!("default {kind:?}"))
            })
            .clone()
    }

    /// An image file's decoded image, as sRGB colour or linear data; uploaded again only
    /// when the image changed (a long-lived renderer sees a file edited between scenes).
    pub fn file(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        path: &Path,
        image: &Arc<ImageData>,
        srgb: bool,
    ) -> wgpu::TextureView {
        if let Some((cached, view)) = self.files.get(&(path.to_path_buf(), srgb)) {
            if Arc::ptr_eq(cached, image) || **cached == **image {
                return view.clone();
            }
        }
        let view = upload(device, queue, image, srgb, &path.display().to_string());
        self.files
            .insert((path.to_path_buf(), srgb), (image.clone(), view.clone()));
        view
    }

    /// An image already in memory (a glTF texture); not shared.
    pub fn image(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        image: &ImageData,
        srgb: bool,
        label: &str,
    ) -> wgpu::TextureView {
        let view = upload(device, queue, image, srgb, label);
        self.embedded.push(view.clone());
        view
    }

    /// A cubemap's mips, uploaded again only when they changed.
    pub fn cube(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        key: &[PathBuf],
        mips: &Arc<Vec<CubeLevel>>,
    ) -> wgpu::TextureView {
        if let Some((cached, view)) = self.cubes.get(key) {
            if Arc::ptr_eq(cached, mips) || **cached == **mips {
                return view.clone();
            }
        }
        let label = key
            .first()
            .map(|p| p.display().to_string())
            .unwrap_or_default();
        let (_, view) = crate::environment::upload_cube(device, queue, mips, &label);
        self.cubes
            .insert(key.to_vec(), (mips.clone(), view.clone()));
        view
    }

    /// A 1 x 1 cube of a default texture's linear value on every face (white 1, black 0,
    /// grey 0.5 sRGB-decoded, as the 2D defaults read).
    pub fn default_cube(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        kind: DefaultTexture,
    ) -> wgpu::TextureView {
        self.default_cubes
            .entry(kind)
            .or_insert_with(|| {
                let value = match kind {
                    DefaultTexture::White => 1.0,
                    DefaultTexture::Grey => 0.214_041_14,
                    DefaultTexture::Black | DefaultTexture::Bump => 0.0,
                };
                let level = CubeLevel {
                    size: 1,
                    texels: vec![glam::Vec3::splat(value); 6],
                };
                crate::environment::upload_cube(device, queue, &[level], "default cube").1
            })
            .clone()
    }

    /// A sampler with this filter and wrap (trilinear when linear; anisotropic when asked).
    pub fn sampler(
        &mut self,
        device: &wgpu::Device,
        filter: SamplerFilter,
        wrap: SamplerWrap,
    ) -> wgpu::Sampler {
        self.samplers
            .entry((filter, wrap))
            .or_insert_with(|| {
                let address = match wrap {
                    SamplerWrap::Repeat => wgpu::AddressMode::Repeat,
                    SamplerWrap::Clamp => wgpu::AddressMode::ClampToEdge,
                    SamplerWrap::Mirror => wgpu::AddressMode::MirrorRepeat,
                };
                let (mag, mip, anisotropy) = match filter {
                    SamplerFilter::Point => (
                        wgpu::FilterMode::Nearest,
                        wgpu::MipmapFilterMode::Nearest,
                        1,
                    ),
                    SamplerFilter::Linear => {
                        (wgpu::FilterMode::Linear, wgpu::MipmapFilterMode::Linear, 1)
                    }
                    // wgpu accepts 1..=16 and only with every filter linear.
                    SamplerFilter::Anisotropic(n) => (
                        wgpu::FilterMode::Linear,
                        wgpu::MipmapFilterMode::Linear,
                        n.clamp(1, 16),
                    ),
                };
                device.create_sampler(&wgpu::SamplerDescriptor {
                    label: Some("material sampler"),
                    address_mode_u: address,
                    address_mode_v: address,
                    address_mode_w: address,
                    mag_filter: mag,
                    min_filter: mag,
                    mipmap_filter: mip,
                    anisotropy_clamp: anisotropy,
                    ..Default::default()
                })
            })
            .clone()
    }
}

/// The sRGB decoding curve (IEC 61966-2-1), 0..1 to linear 0..1.
pub(crate) fn srgb_to_linear(c: f32) -> f32 {
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

/// The sRGB encoding curve, linear 0..1 to 0..1.
pub(crate) fn linear_to_srgb(c: f32) -> f32 {
    if c <= 0.0031308 {
        c * 12.92
    } else {
        1.055 * c.powf(1.0 / 2.4) - 0.055
    }
}

/// Halves an image with a 2x2 box filter; colour channels of sRGB images are averaged in
/// linear light so mips do not darken.
fn downsample(src: &ImageData, srgb: bool) -> ImageData {
    let width = (src.width / 2).max(1);
    let height = (src.height / 2).max(1);
    let mut out = vec![0u8; (width * height * 4) as usize];
    for y in 0..height {
        for x in 0..width {
            for c in 0..4 {
                let mut sum = 0.0;
                for (dx, dy) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
                    let sx = (x * 2 + dx).min(src.width - 1);
                    let sy = (y * 2 + dy).min(src.height - 1);
                    let v = src.rgba8[((sy * src.width + sx) * 4 + c) as usize] as f32 / 255.0;
                    sum += if srgb && c < 3 { srgb_to_linear(v) } else { v };
                }
                let mean = sum / 4.0;
                let encoded = if srgb && c < 3 {
                    linear_to_srgb(mean)
                } else {
                    mean
                };
                out[((y * width + x) * 4 + c) as usize] = (encoded * 255.0).round() as u8;
            }
        }
    }
    ImageData {
        width,
        height,
        rgba8: out,
    }
}

/// The 1 x 1 `bump` default as Rgba16Float holding exactly (0.5, 0.5, 1, 1) (filterable, like
/// the 8-bit textures, so it binds where they do).
fn upload_bump(device: &wgpu::Device, queue: &wgpu::Queue) -> wgpu::TextureView {
    let texture = device.create_texture(&wgpu::TextureDescriptor {
        label: Some("default Bump"),
        size: wgpu::Extent3d {
            width: 1,
            height: 1,
            depth_or_array_layers: 1,
        },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format: wgpu::TextureFormat::Rgba16Float,
        usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
        view_formats: &[],
    });
    // IEEE half floats: 0.5 = 0x3800, 1.0 = 0x3C00.
    let texel: Vec<u8> = [0x3800u16, 0x3800, 0x3C00, 0x3C00]
        .iter()
        .flat_map(|h| h.to_le_bytes())
        .collect();
    queue.write_texture(
        wgpu::TexelCopyTextureInfo {
            texture: &texture,
            mip_level: 0,
            origin: wgpu::Origin3d::ZERO,
            aspect: wgpu::TextureAspect::All,
        },
        &texel,
        wgpu::TexelCopyBufferLayout {
            offset: 0,
            bytes_per_row: Some(8),
            rows_per_image: Some(1),
        },
        wgpu::Extent3d {
            width: 1,
            height: 1,
            depth_or_array_layers: 1,
        },
    );
    texture.create_view(&wgpu::TextureViewDescriptor::default())
}

fn upload(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    image: &ImageData,
    srgb: bool,
    label: &str,
) -> wgpu::TextureView {
    let mip_count = 32 - image.width.max(image.height).max(1).leading_zeros();
    let format = if srgb {
        wgpu::TextureFormat::Rgba8UnormSrgb
    } else {
        wgpu::TextureFormat::Rgba8Unorm
    };
    let texture = device.create_texture(&wgpu::TextureDescriptor {
        label: Some(label),
        size: wgpu::Extent3d {
            width: image.width,
            height: image.height,
            depth_or_array_layers: 1,
        },
        mip_level_count: mip_count,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format,
        usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
        view_formats: &[],
    });
    let mut level_image = image.clone();
    for level in 0..mip_count {
        if level > 0 {
            level_image = downsample(&level_image, srgb);
        }
        queue.write_texture(
            wgpu::TexelCopyTextureInfo {
                texture: &texture,
                mip_level: level,
                origin: wgpu::Origin3d::ZERO,
                aspect: wgpu::TextureAspect::All,
            },
            &level_image.rgba8,
            wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(level_image.width * 4),
                rows_per_image: Some(level_image.height),
            },
            wgpu::Extent3d {
                width: level_image.width,
                height: level_image.height,
                depth_or_array_layers: 1,
            },
        );
    }
    texture.create_view(&wgpu::TextureViewDescriptor::default())
}
