//! URP's Bloom (`[bloom]`, docs/render-features.md): the HDR scene colour prefiltered into a
//! half-size mip by URP's soft-knee threshold, blurred down a chain of mips (a 9-tap Gaussian
//! across while halving, a 5-tap one down), blended back up by Scatter, and added to the scene
//! colour (times intensity and tint) before tonemapping, as URP's Bloom.shader and UberPost do.

use penumbra_scene::BloomSettings;

use super::PassRecording;
use crate::resources::SceneResources;

/// The mips' format (URP's HDR bloom format).
const MIP_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba16Float;

const WGSL: &str = r#"
struct Params {
    // x threshold (linear), y soft knee, z clamp, w scatter (the mip blend, 0.05 to 0.95)
    threshold: vec4<f32>,
    // rgb tint times intensity
    tint: vec4<f32>,
}
@group(0) @binding(0) var source: texture_2d<f32>;
@group(0) @binding(1) var linear_clamp: sampler;
@group(0) @binding(2) var low_mip: texture_2d<f32>;
@group(0) @binding(3) var<uniform> params: Params;

@vertex fn vertex(@builtin(vertex_index) i: u32) -> @builtin(position) vec4<f32> {
    let uv = vec2<f32>(f32((i << 1u) & 2u), f32(i & 2u));
    return vec4<f32>(uv * 2.0 - 1.0, 0.0, 1.0);
}

override target_width: f32 = 1.0;
override target_height: f32 = 1.0;

// The target pixel's centre as a uv over the whole target.
fn uv_of(p: vec4<f32>) -> vec2<f32> {
    return p.xy / vec2<f32>(target_width, target_height);
}

fn tap(uv: vec2<f32>) -> vec3<f32> {
    return textureSampleLevel(source, linear_clamp, uv, 0.0).rgb;
}

// URP FragPrefilter (without _BLOOM_HQ): one bilinear tap, clamped, weighted by the soft knee.
@fragment fn prefilter(@builtin(position) p: vec4<f32>) -> @location(0) vec4<f32> {
    var color = min(vec3<f32>(params.threshold.z), tap(uv_of(p)));
    let brightness = max(color.r, max(color.g, color.b));
    let threshold = params.threshold.x;
    let knee = params.threshold.y;
    var softness = clamp(brightness - threshold + knee, 0.0, 2.0 * knee);
    softness = (softness * softness) / (4.0 * knee + 1e-4);
    let multiplier = max(brightness - threshold, softness) / max(brightness, 1e-4);
    color = max(color * multiplier, vec3<f32>(0.0));
    return vec4<f32>(color, 1.0);
}

// URP FragBlurH: 9 taps two source texels apart (the source is twice the target's size).
@fragment fn blur_h(@builtin(position) p: vec4<f32>) -> @location(0) vec4<f32> {
    let uv = uv_of(p);
    let texel = 2.0 / f32(textureDimensions(source).x);
    let c = tap(uv - vec2<f32>(texel * 4.0, 0.0)) * 0.01621622
        + tap(uv - vec2<f32>(texel * 3.0, 0.0)) * 0.05405405
        + tap(uv - vec2<f32>(texel * 2.0, 0.0)) * 0.12162162
        + tap(uv - vec2<f32>(texel, 0.0)) * 0.19459459
        + tap(uv) * 0.22702703
        + tap(uv + vec2<f32>(texel, 0.0)) * 0.19459459
        + tap(uv + vec2<f32>(texel * 2.0, 0.0)) * 0.12162162
        + tap(uv + vec2<f32>(texel * 3.0, 0.0)) * 0.05405405
        + tap(uv + vec2<f32>(texel * 4.0, 0.0)) * 0.01621622;
    return vec4<f32>(c, 1.0);
}

// URP FragBlurV: 5 bilinear taps giving a 9-tap Gaussian.
@fragment fn blur_v(@builtin(position) p: vec4<f32>) -> @location(0) vec4<f32> {
    let uv = uv_of(p);
    let texel = 1.0 / f32(textureDimensions(source).y);
    let c = tap(uv - vec2<f32>(0.0, texel * 3.23076923)) * 0.07027027
        + tap(uv - vec2<f32>(0.0, texel * 1.38461538)) * 0.31621622
        + tap(uv) * 0.22702703
        + tap(uv + vec2<f32>(0.0, texel * 1.38461538)) * 0.31621622
        + tap(uv + vec2<f32>(0.0, texel * 3.23076923)) * 0.07027027;
    return vec4<f32>(c, 1.0);
}

// URP FragUpsample (bilinear): lerp(high mip, low mip, scatter).
@fragment fn upsample(@builtin(position) p: vec4<f32>) -> @location(0) vec4<f32> {
    let uv = uv_of(p);
    let high = tap(uv);
    let low = textureSampleLevel(low_mip, linear_clamp, uv, 0.0).rgb;
    return vec4<f32>(mix(high, low, params.threshold.w), 1.0);
}

// UberPost's bloom term, added to the scene colour by the pipeline's blending.
@fragment fn composite(@builtin(position) p: vec4<f32>) -> @location(0) vec4<f32> {
    return vec4<f32>(tap(uv_of(p)) * params.tint.rgb, 0.0);
}
"#;

/// The bloom shader module and layout, built once per renderer; pipelines are built per
/// target size (WGSL override constants) when a scene is prepared.
pub struct BloomPipelines {
    module: wgpu::ShaderModule,
    layout: wgpu::BindGroupLayout,
    pipeline_layout: wgpu::PipelineLayout,
    sampler: wgpu::Sampler,
    /// A 1x1 stand-in for the low mip where a pass reads none.
    no_texture: wgpu::TextureView,
}

impl BloomPipelines {
    /// Builds the module and layouts.
    pub fn new(device: &wgpu::Device) -> BloomPipelines {
        let texture = |binding| wgpu::BindGroupLayoutEntry {
            binding,
            visibility: wgpu::ShaderStages::FRAGMENT,
            ty: wgpu::BindingType::Texture {
                sample_type: wgpu::TextureSampleType::Float { filterable: true },
                view_dimension: wgpu::TextureViewDimension::D2,
                multisampled: false,
            },
            count: None,
        };
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("bloom"),
            entries: &[
                texture(0),
                wgpu::BindGroupLayoutEntry {
                    binding: 1,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
                    count: None,
                },
                texture(2),
                wgpu::BindGroupLayoutEntry {
                    binding: 3,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Buffer {
                        ty: wgpu::BufferBindingType::Uniform,
                        has_dynamic_offset: false,
                        min_binding_size: None,
                    },
                    count: None,
                },
            ],
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("bloom"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let no_texture = device
            .create_texture(&wgpu::TextureDescriptor {
                label: Some("bloom: no low mip"),
                size: wgpu::Extent3d {
                    width: 1,
                    height: 1,
                    depth_or_array_layers: 1,
                },
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format: MIP_FORMAT,
                usage: wgpu::TextureUsages::TEXTURE_BINDING,
                view_formats: &[],
            })
            .create_view(&Default::default());
        BloomPipelines {
            module: device.create_shader_module(wgpu::ShaderModuleDescriptor {
                label: Some("bloom"),
                source: wgpu::ShaderSource::Wgsl(WGSL.into()),
            }),
            layout,
            pipeline_layout,
            sampler: device.create_sampler(&wgpu::SamplerDescriptor {
                label: Some("bloom (linear clamp)"),
                mag_filter: wgpu::FilterMode::Linear,
                min_filter: wgpu::FilterMode::Linear,
                ..Default::default()
            }),
            no_texture,
        }
    }
}

/// URP's mip count: `floor(log2(max(w, h)) - 1)` of the half-size first mip, clamped to 1 and
/// the scene's Max Iterations.
pub fn mip_count(width: u32, height: u32, max_iterations: u32) -> usize {
    let (w, h) = ((width / 2).max(1), (height / 2).max(1));
    let iterations = ((w.max(h) as f32).log2() - 1.0).floor() as i64;
    iterations.clamp(1, max_iterations.max(1) as i64) as usize
}

/// One full-screen step: a pipeline, its bind group and its target.
struct Step {
    label: &'static str,
    pipeline: wgpu::RenderPipeline,
    bind_group: wgpu::BindGroup,
    target: wgpu::TextureView,
    /// Load (and blend over) the target instead of clearing it: the final composite.
    blend_over: bool,
}

/// A scene's bloom: its mip chain and the steps that fill it, in order.
pub struct BloomResources {
    steps: Vec<Step>,
    /// Keeps the mip textures alive.
    _mips: Vec<wgpu::Texture>,
}

impl BloomResources {
    /// The chain for a `width` x `height` scene colour (`scene` its view and `format`),
    /// `settings` baked into a uniform buffer.
    pub fn new(
        device: &wgpu::Device,
        pipelines: &BloomPipelines,
        settings: &BloomSettings,
        scene: &wgpu::TextureView,
        format: wgpu::TextureFormat,
        (width, height): (u32, u32),
    ) -> BloomResources {
        use wgpu::util::DeviceExt;
        let threshold = settings.linear_threshold();
        // URP normalizes the tint to luminance 1 (black: white).
        let luma = settings
            .tint
            .dot(glam::Vec3::new(0.2126729, 0.7151522, 0.072175));
        let tint = if luma > 0.0 {
            settings.tint / luma
        } else {
            glam::Vec3::ONE
        } * settings.intensity;
        let scatter = 0.05 + (0.95 - 0.05) * settings.scatter;
        let params: [f32; 8] = [
            threshold,
            threshold * 0.5,
            settings.clamp,
            scatter,
            tint.x,
            tint.y,
            tint.z,
            0.0,
        ];
        let uniform = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("bloom parameters"),
            contents: bytemuck::cast_slice(&params),
            usage: wgpu::BufferUsages::UNIFORM,
        });
        let count = mip_count(width, height, settings.max_iterations);
        let mut sizes = Vec::with_capacity(count);
        let (mut w, mut h) = ((width / 2).max(1), (height / 2).max(1));
        for _ in 0..count {
            sizes.push((w, h));
            w = (w / 2).max(1);
            h = (h / 2).max(1);
        }
        let mut textures = Vec::new();
        let mut mip = |label: &'static str, (w, h): (u32, u32)| {
            let texture = device.create_texture(&wgpu::TextureDescriptor {
                label: Some(label),
                size: wgpu::Extent3d {
                    width: w,
                    height: h,
                    depth_or_array_layers: 1,
                },
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format: MIP_FORMAT,
                usage: wgpu::TextureUsages::RENDER_ATTACHMENT
                    | wgpu::TextureUsages::TEXTURE_BINDING,
                view_formats: &[],
            });
            let view = texture.create_view(&Default::default());
            textures.push(texture);
            view
        };
        let down: Vec<wgpu::TextureView> = sizes.iter().map(|&s| mip("bloom down", s)).collect();
        let up: Vec<wgpu::TextureView> = sizes.iter().map(|&s| mip("bloom up", s)).collect();
        let pipeline = |entry: &str, (w, h): (u32, u32), target, blend| {
            crate::fullscreen::blended_pipeline(
                device,
                &format!("bloom {entry}"),
                &pipelines.module,
                entry,
                Some(&pipelines.pipeline_layout),
                target,
                &[("target_width", w as f64), ("target_height", h as f64)],
                blend,
            )
        };
        let bind = |source: &wgpu::TextureView, low: &wgpu::TextureView| {
            device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("bloom"),
                layout: &pipelines.layout,
                entries: &[
                    wgpu::BindGroupEntry {
                        binding: 0,
                        resource: wgpu::BindingResource::TextureView(source),
                    },
                    wgpu::BindGroupEntry {
                        binding: 1,
                        resource: wgpu::BindingResource::Sampler(&pipelines.sampler),
                    },
                    wgpu::BindGroupEntry {
                        binding: 2,
                        resource: wgpu::BindingResource::TextureView(low),
                    },
                    wgpu::BindGroupEntry {
                        binding: 3,
                        resource: uniform.as_entire_binding(),
                    },
                ],
            })
        };
        let none = &pipelines.no_texture;
        let mut steps = vec![Step {
            label: "bloom prefilter",
            pipeline: pipeline("prefilter", sizes[0], MIP_FORMAT, None),
            bind_group: bind(scene, none),
            target: down[0].clone(),
            blend_over: false,
        }];
        // Down: blur across while halving into up[i] (scratch), then down into down[i].
        for i in 1..count {
            steps.push(Step {
                label: "bloom blur horizontal",
                pipeline: pipeline("blur_h", sizes[i], MIP_FORMAT, None),
                bind_group: bind(&down[i - 1], none),
                target: up[i].clone(),
                blend_over: false,
            });
            steps.push(Step {
                label: "bloom blur vertical",
                pipeline: pipeline("blur_v", sizes[i], MIP_FORMAT, None),
                bind_group: bind(&up[i], none),
                target: down[i].clone(),
                blend_over: false,
            });
        }
        // Up: each level blends its down mip with the level below it.
        for i in (0..count.saturating_sub(1)).rev() {
            let low = if i + 2 == count {
                &down[i + 1]
            } else {
                &up[i + 1]
            };
            steps.push(Step {
                label: "bloom upsample",
                pipeline: pipeline("upsample", sizes[i], MIP_FORMAT, None),
                bind_group: bind(&down[i], low),
                target: up[i].clone(),
                blend_over: false,
            });
        }
        let result = if count > 1 { &up[0] } else { &down[0] };
        let add = wgpu::BlendComponent {
            src_factor: wgpu::BlendFactor::One,
            dst_factor: wgpu::BlendFactor::One,
            operation: wgpu::BlendOperation::Add,
        };
        let keep_alpha = wgpu::BlendComponent {
            src_factor: wgpu::BlendFactor::Zero,
            dst_factor: wgpu::BlendFactor::One,
            operation: wgpu::BlendOperation::Add,
        };
        steps.push(Step {
            label: "bloom composite",
            pipeline: pipeline(
                "composite",
                (width, height),
                format,
                Some(wgpu::BlendState {
                    color: add,
                    alpha: keep_alpha,
                }),
            ),
            bind_group: bind(result, none),
            target: scene.clone(),
            blend_over: true,
        });
        BloomResources {
            steps,
            _mips: textures,
        }
    }
}

/// Records the bloom chain and adds it to the scene colour.
pub fn encode(res: &SceneResources, encoder: &mut wgpu::CommandEncoder, recording: &PassRecording) {
    let Some(bloom) = &res.bloom else {
        return;
    };
    encoder.push_debug_group("bloom");
    let last = bloom.steps.len().saturating_sub(1);
    for (i, step) in bloom.steps.iter().enumerate() {
        // The whole chain is one pass to the profiler: the first step writes its begin
        // timestamp, the last its end.
        let timestamps =
            recording
                .timestamps
                .map(|(query_set, index)| wgpu::RenderPassTimestampWrites {
                    query_set,
                    beginning_of_pass_write_index: (i == 0).then_some(index),
                    end_of_pass_write_index: (i == last).then_some(index + 1),
                });
        let timestamps = timestamps.filter(|t| {
            t.beginning_of_pass_write_index.is_some() || t.end_of_pass_write_index.is_some()
        });
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some(step.label),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: &step.target,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations {
                    load: if step.blend_over {
                        wgpu::LoadOp::Load
                    } else {
                        wgpu::LoadOp::Clear(wgpu::Color::BLACK)
                    },
                    store: wgpu::StoreOp::Store,
                },
            })],
            timestamp_writes: timestamps,
            ..Default::default()
        });
        pass.set_pipeline(&step.pipeline);
        pass.set_bind_group(0, &step.bind_group, &[]);
        pass.draw(0..3, 0..1);
    }
    encoder.pop_debug_group();
}
