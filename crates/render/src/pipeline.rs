//! Shader modules and render pipelines, built once per (shader, pass, variant, target formats)
//! and reused across frames.

use std::collections::HashMap;
use std::time::{Duration, Instant};

use penumbra_shader::{
    BlendMode, CullMode, DepthTest, PassDesc, ShaderAsset, ShaderCompiler, VariantKey,
};

use crate::error::RenderError;
use crate::mesh::vertex_layout;

/// What a pipeline renders into.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct TargetFormats {
    /// The colour target, or `None` for depth-only passes.
    pub color: Option<wgpu::TextureFormat>,
    /// The depth target.
    pub depth: wgpu::TextureFormat,
    /// MSAA sample count.
    pub samples: u32,
    /// Unclipped depth (shadow pancaking).
    pub unclipped_depth: bool,
}

/// Cache key of a pipeline: equal keyword sets in any order are equal `VariantKey`s.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct PipelineKey {
    /// Index of the shader in the renderer's shader list.
    pub shader: usize,
    /// Index of the pass in the shader.
    pub pass: usize,
    /// Enabled keywords.
    pub variant: VariantKey,
    /// Target formats (the vertex layout is the same for every pipeline).
    pub targets: TargetFormats,
}

/// Compiled variants and pipelines.
pub struct PipelineCache {
    compiler: ShaderCompiler,
    /// Pipeline-level defines every variant of this cache is compiled with (soft shadow
    /// quality, debug view): fixed per renderer, so they need not be part of the keys.
    defines: Vec<&'static str>,
    modules: HashMap<(usize, usize, VariantKey), wgpu::ShaderModule>,
    index: HashMap<PipelineKey, usize>,
    /// Pipelines by index.
    pub pipelines: Vec<wgpu::RenderPipeline>,
    /// Keys by index (for captures and reports).
    pub keys: Vec<PipelineKey>,
    /// Time spent compiling shader variants (naga_oil + naga + driver).
    pub compile_time: Duration,
}

impl PipelineCache {
    /// An empty cache with the shader library loaded, compiling with `defines` on.
    pub fn new(defines: Vec<&'static str>) -> Result<PipelineCache, RenderError> {
        Ok(PipelineCache {
            compiler: ShaderCompiler::new()?,
            defines,
            modules: HashMap::new(),
            index: HashMap::new(),
            pipelines: Vec::new(),
            keys: Vec::new(),
            compile_time: Duration::ZERO,
        })
    }

    /// Number of distinct shader variants compiled.
    pub fn variant_count(&self) -> usize {
        self.modules.len()
    }

    /// The pipeline for a key, compiling the variant and building the pipeline on first use.
    pub fn get_or_create(
        &mut self,
        device: &wgpu::Device,
        asset: &ShaderAsset,
        layout: &wgpu::PipelineLayout,
        key: PipelineKey,
    ) -> Result<usize, RenderError> {
        if let Some(&i) = self.index.get(&key) {
            return Ok(i);
        }
        let pass = &asset.passes[key.pass];
        let module_key = (key.shader, key.pass, key.variant.clone());
        if !self.modules.contains_key(&module_key) {
            let start = Instant::now();
            let compiled = self
                .compiler
                .compile(asset, pass, &key.variant, &self.defines)?;
            let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
                label: Some(&format!("{} / {} [{}]", asset.name, pass.name, key.variant)),
                source: wgpu::ShaderSource::Naga(std::borrow::Cow::Owned(compiled.module)),
            });
            self.compile_time += start.elapsed();
            self.modules.insert(module_key.clone(), module);
        }
        let module = &self.modules[&module_key];
        let start = Instant::now();
        let pipeline = create_pipeline(device, layout, module, asset, pass, &key);
        self.compile_time += start.elapsed();
        let i = self.pipelines.len();
        self.pipelines.push(pipeline);
        self.keys.push(key.clone());
        self.index.insert(key, i);
        Ok(i)
    }
}

/// Unity depth test → wgpu compare for reversed Z (nearer is greater).
pub fn reversed_z_compare(test: DepthTest) -> wgpu::CompareFunction {
    match test {
        DepthTest::LessEqual => wgpu::CompareFunction::GreaterEqual,
        DepthTest::Less => wgpu::CompareFunction::Greater,
        DepthTest::Equal => wgpu::CompareFunction::Equal,
        DepthTest::Always => wgpu::CompareFunction::Always,
        DepthTest::GreaterEqual => wgpu::CompareFunction::LessEqual,
        DepthTest::Greater => wgpu::CompareFunction::Less,
    }
}

fn blend_state(blend: BlendMode) -> Option<wgpu::BlendState> {
    use wgpu::{BlendComponent, BlendFactor as F, BlendOperation as Op};
    let component = |src, dst| BlendComponent {
        src_factor: src,
        dst_factor: dst,
        operation: Op::Add,
    };
    match blend {
        BlendMode::Off => None,
        BlendMode::Alpha => Some(wgpu::BlendState::ALPHA_BLENDING),
        BlendMode::Premultiplied => Some(wgpu::BlendState::PREMULTIPLIED_ALPHA_BLENDING),
        BlendMode::Additive => Some(wgpu::BlendState {
            color: component(F::One, F::One),
            alpha: component(F::One, F::One),
        }),
        BlendMode::Multiply => Some(wgpu::BlendState {
            color: component(F::Dst, F::Zero),
            alpha: component(F::DstAlpha, F::Zero),
        }),
    }
}

fn create_pipeline(
    device: &wgpu::Device,
    layout: &wgpu::PipelineLayout,
    module: &wgpu::ShaderModule,
    asset: &ShaderAsset,
    pass: &PassDesc,
    key: &PipelineKey,
) -> wgpu::RenderPipeline {
    let state = pass.state;
    let mask = state.color_mask;
    let mut write_mask = wgpu::ColorWrites::empty();
    for (on, bit) in [
        (mask.r, wgpu::ColorWrites::RED),
        (mask.g, wgpu::ColorWrites::GREEN),
        (mask.b, wgpu::ColorWrites::BLUE),
        (mask.a, wgpu::ColorWrites::ALPHA),
    ] {
        if on {
            write_mask |= bit;
        }
    }
    let color_targets: Vec<Option<wgpu::ColorTargetState>> = key
        .targets
        .color
        .map(|format| {
            // Float32 targets are not blendable; blending there would fail validation.
            let blend = if format == wgpu::TextureFormat::Rgba32Float {
                None
            } else {
                blend_state(state.blend)
            };
            Some(wgpu::ColorTargetState {
                format,
                blend,
                write_mask,
            })
        })
        .into_iter()
        .collect();
    let fragment = pass
        .fragment_entry
        .as_deref()
        .map(|entry| wgpu::FragmentState {
            module,
            entry_point: Some(entry),
            compilation_options: Default::default(),
            targets: &color_targets,
        });
    let vertex_buffers = [Some(vertex_layout())];
    device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some(&format!("{} / {} [{}]", asset.name, pass.name, key.variant)),
        layout: Some(layout),
        vertex: wgpu::VertexState {
            module,
            entry_point: Some(&pass.vertex_entry),
            compilation_options: Default::default(),
            buffers: &vertex_buffers,
        },
        primitive: wgpu::PrimitiveState {
            topology: wgpu::PrimitiveTopology::TriangleList,
            front_face: wgpu::FrontFace::Ccw,
            cull_mode: match state.cull {
                CullMode::Back => Some(wgpu::Face::Back),
                CullMode::Front => Some(wgpu::Face::Front),
                CullMode::Off => None,
            },
            unclipped_depth: key.targets.unclipped_depth,
            ..Default::default()
        },
        depth_stencil: Some(wgpu::DepthStencilState {
            format: key.targets.depth,
            depth_write_enabled: Some(state.depth_write),
            depth_compare: Some(reversed_z_compare(state.depth_test)),
            stencil: Default::default(),
            bias: Default::default(),
        }),
        multisample: wgpu::MultisampleState {
            count: key.targets.samples,
            ..Default::default()
        },
        fragment,
        multiview_mask: None,
        cache: None,
    })
}
