//! URP's Screen Space Ambient Occlusion render feature (`type = "ssao"`): from the DepthNormals
//! prepass's depth and normals, the obscurance per pixel ("ssao"), then a separable blur
//! ("ssao blur horizontal", "ssao blur vertical") into the occlusion texture the forward opaque
//! pass binds at group 0, binding 16: x the ambient visibility, y the direct-light factor
//! (`passes/ssao.wgsl` has the formulas). The lit shaders apply it under the pipeline keyword
//! `_SCREEN_SPACE_OCCLUSION` (`lighting::create_ambient_occlusion_factor`).

use std::collections::HashMap;

use penumbra_scene::{SsaoBlur, SsaoSettings};

use super::{FramePass, PassRecording};
use crate::resources::SceneResources;

/// The occlusion textures' format (captures read it as HDR colour).
pub(crate) const AO_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba16Float;
/// The group 0 binding the forward pass reads the occlusion at.
pub(crate) const AO_BINDING: u32 = 16;

const WGSL: &str = include_str!("ssao.wgsl");

/// The uniform block of `ssao.wgsl`.
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct SsaoUniforms {
    view: [[f32; 4]; 4],
    projection: [[f32; 4]; 4],
    inverse_projection: [[f32; 4]; 4],
    params: [f32; 4],
    size: [f32; 4],
}

/// Which pipeline of the chain.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
enum Stage {
    Ssao(u32),
    Blur {
        vertical: bool,
        bilateral: bool,
    },
    /// URP's Low blur quality: one Kawase pass into the final texture.
    Kawase,
}

/// The SSAO layout and module, with the pipelines built on first use (one per sample count and
/// blur), kept for the renderer's life.
pub(crate) struct SsaoPipelines {
    layout: wgpu::BindGroupLayout,
    pipeline_layout: wgpu::PipelineLayout,
    module: wgpu::ShaderModule,
    pipelines: HashMap<Stage, wgpu::RenderPipeline>,
}

impl SsaoPipelines {
    /// The layout and module (no pipelines yet).
    pub(crate) fn new(device: &wgpu::Device) -> SsaoPipelines {
        let texture = |binding, sample_type| wgpu::BindGroupLayoutEntry {
            binding,
            visibility: wgpu::ShaderStages::FRAGMENT,
            ty: wgpu::BindingType::Texture {
                sample_type,
                view_dimension: wgpu::TextureViewDimension::D2,
                multisampled: false,
            },
            count: None,
        };
        let unfiltered = wgpu::TextureSampleType::Float { filterable: false };
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("ssao"),
            entries: &[
                wgpu::BindGroupLayoutEntry {
                    binding: 0,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Buffer {
                        ty: wgpu::BufferBindingType::Uniform,
                        has_dynamic_offset: false,
                        min_binding_size: wgpu::BufferSize::new(
                            std::mem::size_of::<SsaoUniforms>() as u64,
                        ),
                    },
                    count: None,
                },
                texture(1, wgpu::TextureSampleType::Depth),
                texture(2, unfiltered),
                texture(3, unfiltered),
            ],
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("ssao"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("ssao"),
            source: wgpu::ShaderSource::Wgsl(WGSL.into()),
        });
        SsaoPipelines {
            layout,
            pipeline_layout,
            module,
            pipelines: HashMap::new(),
        }
    }

    fn pipeline(&mut self, device: &wgpu::Device, stage: Stage) -> wgpu::RenderPipeline {
        let (layout, module) = (&self.pipeline_layout, &self.module);
        self.pipelines
            .entry(stage)
            .or_insert_with(|| match stage {
                Stage::Ssao(samples) => crate::fullscreen::pipeline(
                    device,
                    &format!("ssao ({samples} samples)"),
                    module,
                    "ssao",
                    Some(layout),
                    AO_FORMAT,
                    &[("sample_count", samples as f64)],
                ),
                Stage::Blur {
                    vertical,
                    bilateral,
                } => crate::fullscreen::pipeline(
                    device,
                    "ssao blur",
                    module,
                    if vertical {
                        "blur_vertical"
                    } else {
                        "blur_horizontal"
                    },
                    Some(layout),
                    AO_FORMAT,
                    &[("bilateral", if bilateral { 1.0 } else { 0.0 })],
                ),
                Stage::Kawase => crate::fullscreen::pipeline(
                    device,
                    "ssao kawase blur",
                    module,
                    "kawase",
                    Some(layout),
                    AO_FORMAT,
                    &[],
                ),
            })
            .clone()
    }
}

/// A scene's SSAO chain: its settings, uniform buffer, the raw, half-blurred and final
/// occlusion textures, and a pipeline and bind group per pass.
pub(crate) struct SsaoResources {
    /// The passes' labels in captures and debug groups: the feature's name, then its blurs.
    pub(crate) labels: Vec<String>,
    settings: SsaoSettings,
    buffer: wgpu::Buffer,
    /// raw, horizontal, final (visibility, direct factor).
    pub(crate) textures: [wgpu::Texture; 3],
    views: [wgpu::TextureView; 3],
    /// Per pass: its pipeline, bind group and target (index into `textures`).
    passes: Vec<(wgpu::RenderPipeline, wgpu::BindGroup, usize)>,
    size: (u32, u32),
    full_size: (u32, u32),
}

impl SsaoResources {
    /// Builds the chain over the prepass's `depth` and `normals` at `full_size`.
    pub(crate) fn new(
        device: &wgpu::Device,
        pipelines: &mut SsaoPipelines,
        name: &str,
        settings: SsaoSettings,
        depth: &wgpu::TextureView,
        normals: &wgpu::TextureView,
        full_size: (u32, u32),
    ) -> SsaoResources {
        // URP's Downsample: half resolution, rounded up.
        let size = if settings.downsample {
            (
                full_size.0.div_ceil(2).max(1),
                full_size.1.div_ceil(2).max(1),
            )
        } else {
            full_size
        };
        let texture = |label: &str| {
            let texture = device.create_texture(&wgpu::TextureDescriptor {
                label: Some(label),
                size: wgpu::Extent3d {
                    width: size.0,
                    height: size.1,
                    depth_or_array_layers: 1,
                },
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format: AO_FORMAT,
                usage: wgpu::TextureUsages::RENDER_ATTACHMENT
                    | wgpu::TextureUsages::TEXTURE_BINDING
                    | wgpu::TextureUsages::COPY_SRC,
                view_formats: &[],
            });
            let view = texture.create_view(&Default::default());
            (texture, view)
        };
        let (raw, raw_view) = texture("ssao occlusion (raw)");
        let (half, half_view) = texture("ssao occlusion (horizontal blur)");
        let (done, done_view) = texture("screen space occlusion texture");
        let buffer = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("ssao uniforms"),
            size: std::mem::size_of::<SsaoUniforms>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let bilateral = settings.blur == SsaoBlur::Bilateral;
        let ssao_pipeline = pipelines.pipeline(device, Stage::Ssao(settings.sample_count));
        let blur = |vertical| Stage::Blur {
            vertical,
            bilateral,
        };
        let blurs = if settings.blur == SsaoBlur::Kawase {
            vec![pipelines.pipeline(device, Stage::Kawase)]
        } else {
            vec![
                pipelines.pipeline(device, blur(false)),
                pipelines.pipeline(device, blur(true)),
            ]
        };
        let group = |source: &wgpu::TextureView| {
            device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("ssao"),
                layout: &pipelines.layout,
                entries: &[
                    wgpu::BindGroupEntry {
                        binding: 0,
                        resource: buffer.as_entire_binding(),
                    },
                    wgpu::BindGroupEntry {
                        binding: 1,
                        resource: wgpu::BindingResource::TextureView(depth),
                    },
                    wgpu::BindGroupEntry {
                        binding: 2,
                        resource: wgpu::BindingResource::TextureView(normals),
                    },
                    wgpu::BindGroupEntry {
                        binding: 3,
                        resource: wgpu::BindingResource::TextureView(source),
                    },
                ],
            })
        };
        // The SSAO pass reads no source: the final texture stands in (it is not its target).
        let mut passes = vec![(ssao_pipeline, group(&done_view), 0)];
        let mut labels = vec![name.to_string()];
        let mut blurs = blurs.into_iter();
        match (blurs.next(), blurs.next()) {
            (Some(horizontal), Some(vertical)) => {
                passes.push((horizontal, group(&raw_view), 1));
                passes.push((vertical, group(&half_view), 2));
                labels.push(format!("{name}: blur horizontal"));
                labels.push(format!("{name}: blur vertical"));
            }
            // URP's Low quality: one pass from the raw occlusion to the final texture.
            (Some(kawase), None) => {
                passes.push((kawase, group(&raw_view), 2));
                labels.push(format!("{name}: kawase blur"));
            }
            _ => {}
        }
        SsaoResources {
            labels,
            settings,
            buffer,
            textures: [raw, half, done],
            views: [raw_view, half_view, done_view],
            passes,
            size,
            full_size,
        }
    }

    /// How many passes the chain has: the occlusion, then two blurs (bilateral, Gaussian) or
    /// one (Kawase).
    pub(crate) fn pass_count(&self) -> u32 {
        self.passes.len() as u32
    }

    /// The texture pass `stage` draws into, with its name in captures.
    pub(crate) fn pass_target(&self, stage: u32) -> Option<(&'static str, &wgpu::Texture)> {
        let (_, _, target) = self.passes.get(stage as usize)?;
        let name = match target {
            0 => "ssao occlusion (raw)",
            1 => "ssao occlusion (horizontal blur)",
            _ => "screen space occlusion texture",
        };
        Some((name, self.textures.get(*target)?))
    }

    /// The occlusion texture the forward pass reads (group 0, binding 16).
    pub(crate) fn occlusion_view(&self) -> &wgpu::TextureView {
        &self.views[2]
    }

    /// Writes this frame's camera matrices and the settings.
    pub(crate) fn write(&self, queue: &wgpu::Queue, view: glam::Mat4, projection: glam::Mat4) {
        let s = &self.settings;
        let uniforms = SsaoUniforms {
            view: view.to_cols_array_2d(),
            projection: projection.to_cols_array_2d(),
            inverse_projection: projection.inverse().to_cols_array_2d(),
            params: [
                s.intensity,
                s.radius,
                s.falloff_distance,
                s.direct_lighting_strength,
            ],
            size: [
                self.full_size.0 as f32,
                self.full_size.1 as f32,
                self.size.0 as f32,
                self.size.1 as f32,
            ],
        };
        queue.write_buffer(&self.buffer, 0, bytemuck::bytes_of(&uniforms));
    }
}

/// Records one pass of the chain: 0 the occlusion, then the horizontal and vertical blurs (or
/// the one Kawase pass).
pub fn encode(
    res: &SceneResources,
    encoder: &mut wgpu::CommandEncoder,
    stage: u32,
    recording: &PassRecording,
) {
    let Some(ssao) = res.ssao.as_ref() else {
        return;
    };
    let Some((pipeline, bind_group, target)) = ssao.passes.get(stage as usize) else {
        return;
    };
    let Some(target) = ssao.views.get(*target) else {
        return;
    };
    let label = res.pass_label(FramePass::Ssao(stage));
    encoder.push_debug_group(label);
    let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
        label: Some(label),
        color_attachments: &[Some(wgpu::RenderPassColorAttachment {
            view: target,
            depth_slice: None,
            resolve_target: None,
            ops: wgpu::Operations {
                load: wgpu::LoadOp::Clear(wgpu::Color::BLACK),
                store: wgpu::StoreOp::Store,
            },
        })],
        timestamp_writes: recording.timestamp_writes(),
        ..Default::default()
    });
    pass.set_pipeline(pipeline);
    pass.set_bind_group(0, bind_group, &[]);
    pass.draw(0..3, 0..1);
    drop(pass);
    encoder.pop_debug_group();
}
