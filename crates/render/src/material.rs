//! Materials, the GPU half: a material's uniform buffer, textures and bind group (group 2).
//! The CPU half (values, keywords) is `penumbra_shader::Material`.

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::sync::Arc;

use penumbra_scene::environment::CubeLevel;
use penumbra_scene::ImageData;
use penumbra_shader::{
    DefaultTexture, Material, MaterialLayout, MaterialValue, PropertyKind, TextureSource,
};

use crate::error::RenderError;
use crate::texture::TextureCache;

/// A material's GPU side: its uniform buffer and bind group (group 2).
pub struct GpuMaterial {
    /// The bind group.
    pub bind_group: wgpu::BindGroup,
    /// The uniform buffer at binding 0.
    pub uniform_buffer: wgpu::Buffer,
    /// Names of the bound textures in binding order, for captures.
    pub texture_names: Vec<(String, String)>,
    /// (reference, width, height) of each bound texture, for its `_TexelSize`.
    pub texel_sizes: Vec<(String, u32, u32)>,
    /// The material's shader in the renderer's shader registry.
    pub shader: usize,
}

/// Bind group layout for a material layout.
pub fn material_bind_group_layout(
    device: &wgpu::Device,
    layout: &MaterialLayout,
) -> wgpu::BindGroupLayout {
    let visibility = wgpu::ShaderStages::VERTEX | wgpu::ShaderStages::FRAGMENT;
    let mut entries = vec![wgpu::BindGroupLayoutEntry {
        binding: 0,
        visibility,
        ty: wgpu::BindingType::Buffer {
            ty: wgpu::BufferBindingType::Uniform,
            has_dynamic_offset: false,
            min_binding_size: wgpu::BufferSize::new(layout.uniform_size as u64),
        },
        count: None,
    }];
    for t in &layout.textures {
        entries.push(wgpu::BindGroupLayoutEntry {
            binding: t.texture_binding,
            visibility,
            ty: wgpu::BindingType::Texture {
                sample_type: wgpu::TextureSampleType::Float { filterable: true },
                view_dimension: if t.cube {
                    wgpu::TextureViewDimension::Cube
                } else {
                    wgpu::TextureViewDimension::D2
                },
                multisampled: false,
            },
            count: None,
        });
        entries.push(wgpu::BindGroupLayoutEntry {
            binding: t.sampler_binding,
            visibility,
            ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
            count: None,
        });
    }
    for (_, binding) in &layout.samplers {
        entries.push(wgpu::BindGroupLayoutEntry {
            binding: *binding,
            visibility,
            ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
            count: None,
        });
    }
    device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some("material layout"),
        entries: &entries,
    })
}

impl GpuMaterial {
    /// Creates the uniform buffer, textures and bind group of a material.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        material: &Material,
        shader: usize,
        layout: &MaterialLayout,
        bind_group_layout: &wgpu::BindGroupLayout,
        textures: &mut TextureCache,
        images: &BTreeMap<PathBuf, Arc<ImageData>>,
        cubes: &BTreeMap<Vec<PathBuf>, Arc<Vec<CubeLevel>>>,
    ) -> Result<GpuMaterial, RenderError> {
        let mut views = Vec::new();
        let mut texel_sizes = Vec::new();
        let mut texture_names = Vec::new();
        for t in &layout.textures {
            if t.cube {
                let key = match material.value(&t.reference) {
                    Some(MaterialValue::Texture(TextureSource::File(path))) => Some(vec![path]),
                    Some(MaterialValue::Texture(TextureSource::Faces(paths))) => {
                        Some(paths.to_vec())
                    }
                    _ => None,
                };
                let (view, name, size) = match key {
                    Some(key) => {
                        let mips = cubes.get(&key).ok_or_else(|| {
                            RenderError::Invalid(format!(
                                "{}: material `{}` uses this cubemap, which was not loaded with the scene; call PreparedScene::load_material_images after changing a texture",
                                key.first().map(|p| p.display().to_string()).unwrap_or_default(),
                                material.name
                            ))
                        })?;
                        let size = mips.first().map_or(1, |l| l.size);
                        let name = key
                            .iter()
                            .map(|p| p.display().to_string())
                            .collect::<Vec<_>>()
                            .join(", ");
                        (textures.cube(device, queue, &key, mips), name, size)
                    }
                    None => {
                        let kind = match material.value(&t.reference) {
                            Some(MaterialValue::Texture(TextureSource::Default(kind))) => kind,
                            _ => DefaultTexture::White,
                        };
                        (
                            textures.default_cube(device, queue, kind),
                            format!("{kind:?} cube").to_lowercase(),
                            1,
                        )
                    }
                };
                texel_sizes.push((t.reference.clone(), size, size));
                texture_names.push((t.reference.clone(), name));
                views.push(view);
                continue;
            }
            let srgb = match material.shader.property(&t.reference).map(|p| &p.kind) {
                Some(PropertyKind::Texture2D { srgb, .. }) => *srgb,
                _ => true,
            };
            // The built-in defaults are 1 x 1.
            let (view, name, size) = match material.value(&t.reference) {
                Some(MaterialValue::Texture(TextureSource::File(path))) => {
                    let image = images.get(&path).ok_or_else(|| {
                        RenderError::Invalid(format!(
                            "{}: material `{}` uses this image, which was not loaded with the scene; call PreparedScene::load_material_images after changing a texture",
                            path.display(),
                            material.name
                        ))
                    })?;
                    (
                        textures.file(device, queue, &path, image, srgb),
                        path.display().to_string(),
                        (image.width, image.height),
                    )
                }
                Some(MaterialValue::Texture(TextureSource::Image(image))) => (
                    textures.image(device, queue, &image, srgb, &t.reference),
                    format!("{} (embedded)", material.name),
                    (image.width, image.height),
                ),
                Some(MaterialValue::Texture(TextureSource::Default(kind))) => (
                    textures.default_texture(device, queue, kind, srgb),
                    format!("{kind:?}").to_lowercase(),
                    (1, 1),
                ),
                _ => (
                    textures.default_texture(device, queue, DefaultTexture::White, srgb),
                    "white".into(),
                    (1, 1),
                ),
            };
            texel_sizes.push((t.reference.clone(), size.0, size.1));
            texture_names.push((t.reference.clone(), name));
            views.push(view);
        }
        let uniform_bytes = uniform_bytes(material, layout, &texel_sizes);
        let uniform_buffer = wgpu::util::DeviceExt::create_buffer_init(
            device,
            &wgpu::util::BufferInitDescriptor {
                label: Some(&material.name),
                contents: &uniform_bytes,
                usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            },
        );
        let texture_sampler = textures.sampler(
            device,
            penumbra_shader::SamplerFilter::Linear,
            penumbra_shader::SamplerWrap::Repeat,
        );
        let mut property_samplers = Vec::new();
        for (reference, _) in &layout.samplers {
            let (filter, wrap) = match material.shader.property(reference).map(|p| &p.kind) {
                Some(PropertyKind::Sampler { filter, wrap }) => (*filter, *wrap),
                _ => (
                    penumbra_shader::SamplerFilter::Linear,
                    penumbra_shader::SamplerWrap::Repeat,
                ),
            };
            property_samplers.push(textures.sampler(device, filter, wrap));
        }
        let mut entries = vec![wgpu::BindGroupEntry {
            binding: 0,
            resource: uniform_buffer.as_entire_binding(),
        }];
        for (t, view) in layout.textures.iter().zip(&views) {
            entries.push(wgpu::BindGroupEntry {
                binding: t.texture_binding,
                resource: wgpu::BindingResource::TextureView(view),
            });
            entries.push(wgpu::BindGroupEntry {
                binding: t.sampler_binding,
                resource: wgpu::BindingResource::Sampler(&texture_sampler),
            });
        }
        for ((_, binding), sampler) in layout.samplers.iter().zip(&property_samplers) {
            entries.push(wgpu::BindGroupEntry {
                binding: *binding,
                resource: wgpu::BindingResource::Sampler(sampler),
            });
        }
        let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some(&material.name),
            layout: bind_group_layout,
            entries: &entries,
        });
        Ok(GpuMaterial {
            bind_group,
            uniform_buffer,
            texture_names,
            texel_sizes,
            shader,
        })
    }

    /// The material's uniform bytes with this GPU material's bound texture sizes in each
    /// `_TexelSize`: what to upload after a value changes.
    pub fn uniform_bytes(&self, material: &Material, layout: &MaterialLayout) -> Vec<u8> {
        uniform_bytes(material, layout, &self.texel_sizes)
    }
}

/// `material`'s uniform block with Unity's `_TexelSize` of each bound texture filled in.
fn uniform_bytes(
    material: &Material,
    layout: &MaterialLayout,
    texel_sizes: &[(String, u32, u32)],
) -> Vec<u8> {
    let mut bytes = material.uniform_bytes(layout);
    for (reference, width, height) in texel_sizes {
        layout.write_texel_size(&mut bytes, reference, *width, *height);
    }
    bytes
}
