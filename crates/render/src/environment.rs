//! The scene environment on the GPU: the ambient probe's SH and the reflection cube (group 0,
//! bindings 9 to 11, `penumbra::environment` in the shader library), and the skybox pass.
//! The CPU bake (SH projection, GGX prefiltering) is `penumbra_scene::environment`'s.

use bytemuck::{Pod, Zeroable};
use glam::{Mat4, Vec3, Vec4};
use penumbra_scene::environment::{EnvironmentMap, SPECCUBE_LOD_STEPS};
use penumbra_scene::Ambient;

/// The uniform binding of `EnvironmentUniforms` in group 0.
pub(crate) const UNIFORM_BINDING: u32 = 9;
/// The reflection cube's binding in group 0.
pub(crate) const CUBE_BINDING: u32 = 10;
/// Its sampler's binding.
pub(crate) const SAMPLER_BINDING: u32 = 11;

/// The cube's format: linear half float, filterable on every adapter (Rgba32Float is not).
pub(crate) const CUBE_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba16Float;

/// `EnvironmentUniforms` in environment.wgsl.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct EnvironmentUniforms {
    /// SH coefficients (rgb), cosine-convolved and divided by pi.
    pub sh: [[f32; 4]; 9],
    /// x: 1 with an environment; y: the cube's highest mip.
    pub params: [f32; 4],
    /// rgb: `_GlossyEnvironmentColor`.
    pub glossy_environment_color: [f32; 4],
}

impl EnvironmentUniforms {
    /// The values for a scene: its environment's, or (none) the gradient's mean as URP's
    /// reflection fallback.
    pub fn new(map: Option<&EnvironmentMap>, ambient: &Ambient) -> EnvironmentUniforms {
        let mut uniforms = EnvironmentUniforms::zeroed();
        match map {
            Some(map) => {
                for (slot, c) in uniforms.sh.iter_mut().zip(map.sh) {
                    *slot = [c.x, c.y, c.z, 0.0];
                }
                uniforms.params = [1.0, SPECCUBE_LOD_STEPS as f32, 0.0, 0.0];
                let g = map.glossy_environment_color();
                uniforms.glossy_environment_color = [g.x, g.y, g.z, 1.0];
            }
            None => {
                // The mean of Unity's gradient over the sphere (N.y is uniform on -1..1 there):
                // what the L0 term of the probe Unity bakes from the gradient holds.
                let g = (ambient.sky + 2.0 * ambient.equator + ambient.ground) * 0.25;
                uniforms.glossy_environment_color = [g.x, g.y, g.z, 1.0];
            }
        }
        uniforms
    }
}

/// The bindings the frame layout (group 0) adds for the environment.
pub(crate) fn frame_layout_entries() -> [wgpu::BindGroupLayoutEntry; 3] {
    let visibility = wgpu::ShaderStages::VERTEX | wgpu::ShaderStages::FRAGMENT;
    [
        wgpu::BindGroupLayoutEntry {
            binding: UNIFORM_BINDING,
            visibility,
            ty: wgpu::BindingType::Buffer {
                ty: wgpu::BufferBindingType::Uniform,
                has_dynamic_offset: false,
                min_binding_size: wgpu::BufferSize::new(
                    std::mem::size_of::<EnvironmentUniforms>() as u64
                ),
            },
            count: None,
        },
        wgpu::BindGroupLayoutEntry {
            binding: CUBE_BINDING,
            visibility,
            ty: wgpu::BindingType::Texture {
                sample_type: wgpu::TextureSampleType::Float { filterable: true },
                view_dimension: wgpu::TextureViewDimension::Cube,
                multisampled: false,
            },
            count: None,
        },
        wgpu::BindGroupLayoutEntry {
            binding: SAMPLER_BINDING,
            visibility,
            ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
            count: None,
        },
    ]
}

/// A scene's environment on the GPU.
pub(crate) struct EnvironmentResources {
    pub(crate) buffer: wgpu::Buffer,
    /// The cube texture (all mips), for captures and tests.
    pub(crate) cube: wgpu::Texture,
    pub(crate) view: wgpu::TextureView,
    pub(crate) sampler: wgpu::Sampler,
    /// The skybox pass, when the environment is drawn as the background.
    pub(crate) skybox: Option<Skybox>,
}

/// f32 texels to Rgba16Float bytes.
fn half_texels(texels: &[Vec3]) -> Vec<u8> {
    let mut bytes = Vec::with_capacity(texels.len() * 8);
    for t in texels {
        for c in [t.x, t.y, t.z, 1.0] {
            bytes.extend_from_slice(&half::f16::from_f32(c).to_bits().to_le_bytes());
        }
    }
    bytes
}

/// Uploads a cube's mips (mip 0 first; faces +X, -X, +Y, -Y, +Z, -Z as layers 0 to 5) as an
/// Rgba16Float cube texture: the environment's and materials' Cubemap properties'.
pub(crate) fn upload_cube(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    levels: &[penumbra_scene::environment::CubeLevel],
    label: &str,
) -> (wgpu::Texture, wgpu::TextureView) {
    let size = levels.first().map_or(1, |l| l.size);
    let cube = device.create_texture(&wgpu::TextureDescriptor {
        label: Some(label),
        size: wgpu::Extent3d {
            width: size,
            height: size,
            depth_or_array_layers: 6,
        },
        mip_level_count: levels.len().max(1) as u32,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format: CUBE_FORMAT,
        usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
        view_formats: &[],
    });
    for (mip, level) in levels.iter().enumerate() {
        queue.write_texture(
            wgpu::TexelCopyTextureInfo {
                texture: &cube,
                mip_level: mip as u32,
                origin: wgpu::Origin3d::ZERO,
                aspect: wgpu::TextureAspect::All,
            },
            &half_texels(&level.texels),
            wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(level.size * 8),
                rows_per_image: Some(level.size),
            },
            wgpu::Extent3d {
                width: level.size,
                height: level.size,
                depth_or_array_layers: 6,
            },
        );
    }
    let view = cube.create_view(&wgpu::TextureViewDescriptor {
        label: Some(label),
        dimension: Some(wgpu::TextureViewDimension::Cube),
        ..Default::default()
    });
    (cube, view)
}

impl EnvironmentResources {
    /// Uploads the cube (all mips) and the uniforms; without an environment a black 1x1 cube.
    pub(crate) fn new(
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        map: Option<&EnvironmentMap>,
        ambient: &Ambient,
    ) -> EnvironmentResources {
        let uniforms = EnvironmentUniforms::new(map, ambient);
        let buffer = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("environment"),
            size: std::mem::size_of::<EnvironmentUniforms>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        queue.write_buffer(&buffer, 0, bytemuck::bytes_of(&uniforms));
        let black = [penumbra_scene::environment::CubeLevel {
            size: 1,
            texels: vec![Vec3::ZERO; 6],
        }];
        let levels = map.map_or(&black[..], |m| &m.levels[..]);
        let (cube, view) = upload_cube(device, queue, levels, "environment cube");
        let sampler = device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("environment"),
            address_mode_u: wgpu::AddressMode::ClampToEdge,
            address_mode_v: wgpu::AddressMode::ClampToEdge,
            address_mode_w: wgpu::AddressMode::ClampToEdge,
            mag_filter: wgpu::FilterMode::Linear,
            min_filter: wgpu::FilterMode::Linear,
            mipmap_filter: wgpu::MipmapFilterMode::Linear,
            ..Default::default()
        });
        EnvironmentResources {
            buffer,
            cube,
            view,
            sampler,
            skybox: None,
        }
    }

    /// The group-0 entries for bindings 9 to 11.
    pub(crate) fn bind_group_entries(&self) -> [wgpu::BindGroupEntry<'_>; 3] {
        [
            wgpu::BindGroupEntry {
                binding: UNIFORM_BINDING,
                resource: self.buffer.as_entire_binding(),
            },
            wgpu::BindGroupEntry {
                binding: CUBE_BINDING,
                resource: wgpu::BindingResource::TextureView(&self.view),
            },
            wgpu::BindGroupEntry {
                binding: SAMPLER_BINDING,
                resource: wgpu::BindingResource::Sampler(&self.sampler),
            },
        ]
    }
}

/// The skybox pass's pipeline (for the scene's targets) and bindings.
pub(crate) struct Skybox {
    pub(crate) pipeline: wgpu::RenderPipeline,
    pub(crate) bind_group: wgpu::BindGroup,
    pub(crate) buffer: wgpu::Buffer,
}

/// The matrix skybox.wgsl turns normalized device xy into a world view direction with.
pub(crate) fn clip_to_direction(view: &Mat4, projection: &Mat4, orthographic: bool) -> Mat4 {
    let rotation = Mat4::from_mat3(glam::Mat3::from_mat4(*view));
    if orthographic {
        // Every pixel looks along the camera's forward axis (-Z of the camera).
        let forward = rotation.transpose().transform_vector3(Vec3::NEG_Z);
        Mat4::from_cols(Vec4::ZERO, Vec4::ZERO, forward.extend(0.0), Vec4::W)
    } else {
        // The near plane (reversed Z: ndc z = 1) unprojected without the camera's
        // translation: a point along each pixel's ray.
        (*projection * rotation).inverse()
    }
}

impl Skybox {
    /// The pipeline for the camera targets (colour format, depth format, samples).
    pub(crate) fn new(
        device: &wgpu::Device,
        env: &EnvironmentResources,
        color_format: wgpu::TextureFormat,
        depth_format: wgpu::TextureFormat,
        samples: u32,
    ) -> Skybox {
        let (file, source) = penumbra_shader::library::SKYBOX;
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some(file),
            source: wgpu::ShaderSource::Wgsl(source.into()),
        });
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("skybox"),
            entries: &[
                wgpu::BindGroupLayoutEntry {
                    binding: 0,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Buffer {
                        ty: wgpu::BufferBindingType::Uniform,
                        has_dynamic_offset: false,
                        min_binding_size: wgpu::BufferSize::new(64),
                    },
                    count: None,
                },
                wgpu::BindGroupLayoutEntry {
                    binding: 1,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Texture {
                        sample_type: wgpu::TextureSampleType::Float { filterable: true },
                        view_dimension: wgpu::TextureViewDimension::Cube,
                        multisampled: false,
                    },
                    count: None,
                },
                wgpu::BindGroupLayoutEntry {
                    binding: 2,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
                    count: None,
                },
            ],
        });
        let buffer = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("skybox"),
            size: 64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("skybox"),
            layout: &layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: buffer.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: wgpu::BindingResource::TextureView(&env.view),
                },
                wgpu::BindGroupEntry {
                    binding: 2,
                    resource: wgpu::BindingResource::Sampler(&env.sampler),
                },
            ],
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("skybox"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("skybox"),
            layout: Some(&pipeline_layout),
            vertex: wgpu::VertexState {
                module: &module,
                entry_point: Some("vertex"),
                compilation_options: Default::default(),
                buffers: &[],
            },
            primitive: Default::default(),
            // At the far plane (depth 0), drawn where nothing nearer is: reversed Z.
            depth_stencil: Some(wgpu::DepthStencilState {
                format: depth_format,
                depth_write_enabled: Some(false),
                depth_compare: Some(wgpu::CompareFunction::GreaterEqual),
                stencil: Default::default(),
                bias: Default::default(),
            }),
            multisample: wgpu::MultisampleState {
                count: samples,
                ..Default::default()
            },
            fragment: Some(wgpu::FragmentState {
                module: &module,
                entry_point: Some("fragment"),
                compilation_options: Default::default(),
                targets: &[Some(wgpu::ColorTargetState {
                    format: color_format,
                    blend: None,
                    write_mask: wgpu::ColorWrites::ALL,
                })],
            }),
            multiview_mask: None,
            cache: None,
        });
        Skybox {
            pipeline,
            bind_group,
            buffer,
        }
    }
}
