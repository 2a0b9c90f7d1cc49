//! Shader modules and render pipelines, built once per (shader, pass, variant, target formats)
//! and reused across frames.

use std::collections::HashMap;
use std::time::{Duration, Instant};

use penumbra_shader::{
    BlendMode, CullMode, DepthTest, PassDesc, ShaderAsset, ShaderCompiler, VariantKey,
};

use crate::error::RenderError;
use crate::mesh::{extra_vertex_layout, vertex_layout};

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
    /// The shader's id in the renderer's shader registry.
    pub shader: usize,
    /// Index of the pass in the shader.
    pub pass: usize,
    /// Enabled keywords.
    pub variant: VariantKey,
    /// Pipeline defines (soft shadow quality, debug view), sorted.
    pub defines: Vec<&'static str>,
    /// Target formats (the vertex layout is the same for every pipeline).
    pub targets: TargetFormats,
    /// Depth and stencil state a render feature puts over the pass's own.
    pub state: StateOverride,
}

/// Depth and stencil state over a pass's own, as a Render Objects feature's overrides.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub struct StateOverride {
    /// Depth write (`None`: the pass's `ZWrite`).
    pub depth_write: Option<bool>,
    /// Depth test by Unity's compare names (`None`: the pass's `ZTest`).
    pub depth_test: Option<penumbra_scene::CompareFunction>,
    /// Stencil test and writes (`None`: none).
    pub stencil: Option<penumbra_scene::StencilSettings>,
}

/// A module key: one composed variant of one pass, by the pass's content (so an edited graph
/// whose pass came out the same, its shadow caster say, reuses the module and pipelines).
type ModuleKey = (u64, VariantKey, Vec<&'static str>);

/// What composing a pass depends on and its pipeline state: the material block, the source,
/// the entry points, the pass's own defines, the render state.
pub fn pass_content_hash(
    layout: &penumbra_shader::MaterialLayout,
    asset: &ShaderAsset,
    pass: &PassDesc,
) -> u64 {
    use std::hash::{Hash, Hasher};
    let mut hasher = std::collections::hash_map::DefaultHasher::new();
    layout.wgsl(asset).hash(&mut hasher);
    pass.source.hash(&mut hasher);
    pass.vertex_entry.hash(&mut hasher);
    pass.fragment_entry.hash(&mut hasher);
    pass.keywords.defines.hash(&mut hasher);
    pass.state.hash(&mut hasher);
    hasher.finish()
}

/// Compiled variants and pipelines, kept as long as the renderer lives.
pub struct PipelineCache {
    compiler: Option<ShaderCompiler>,
    /// Modules by (shader, pass, variant, defines), with whether the fragment stage may discard
    /// or write depth (and so must run even when no colour is written).
    modules: HashMap<
        ModuleKey,
        (
            wgpu::ShaderModule,
            bool,
            bool,
            crate::camera_textures::CameraTextureUse,
        ),
    >,
    index: HashMap<
        (
            u64,
            VariantKey,
            Vec<&'static str>,
            TargetFormats,
            StateOverride,
        ),
        usize,
    >,
    /// Pipelines by index.
    pub pipelines: Vec<wgpu::RenderPipeline>,
    /// Keys by index (for captures and reports).
    pub keys: Vec<PipelineKey>,
    /// By index: whether the pipeline's shader reads `frame.time`.
    pub reads_time: Vec<bool>,
    /// Per pipeline: what its module reads of the camera textures.
    pub camera_use: Vec<crate::camera_textures::CameraTextureUse>,
    /// The driver's own pipeline cache, kept on disk beside the variant cache.
    pub driver: Option<DriverCache>,
    /// Time spent composing shader variants (naga_oil + naga validation).
    pub compose_time: Duration,
    /// Time spent in wgpu and the driver creating shader modules and pipelines.
    pub driver_time: Duration,
}

impl PipelineCache {
    /// An empty cache; the shader library is loaded on the first variant compiled.
    pub fn new() -> PipelineCache {
        PipelineCache {
            compiler: None,
            modules: HashMap::new(),
            index: HashMap::new(),
            pipelines: Vec::new(),
            keys: Vec::new(),
            reads_time: Vec::new(),
            camera_use: Vec::new(),
            driver: None,
            compose_time: Duration::ZERO,
            driver_time: Duration::ZERO,
        }
    }

    /// Number of distinct shader variants compiled.
    pub fn variant_count(&self) -> usize {
        self.modules.len()
    }

    /// The pipeline for a key, compiling the variant and building the pipeline on first use.
    /// `content` is the pass's [`pass_content_hash`]: equal passes share modules and pipelines
    /// whatever shader they belong to.
    pub fn get_or_create(
        &mut self,
        device: &wgpu::Device,
        asset: &ShaderAsset,
        layout: &wgpu::PipelineLayout,
        content: u64,
        key: PipelineKey,
    ) -> Result<usize, RenderError> {
        let index_key = (
            content,
            key.variant.clone(),
            key.defines.clone(),
            key.targets,
            key.state,
        );
        if let Some(&i) = self.index.get(&index_key) {
            return Ok(i);
        }
        let pass = &asset.passes[key.pass];
        let module_key = (content, key.variant.clone(), key.defines.clone());
        if !self.modules.contains_key(&module_key) {
            let start = Instant::now();
            let compiler = match &mut self.compiler {
                Some(compiler) => compiler,
                None => self.compiler.insert(ShaderCompiler::new()?),
            };
            let compiled = compiler.compile(asset, pass, &key.variant, &key.defines)?;
            penumbra_shader::instancing::check_instance_setup(&compiled, asset, pass)?;
            let affects_depth = pass
                .fragment_entry
                .as_deref()
                .is_some_and(|entry| fragment_affects_depth(&compiled.module, entry));
            let reads_time = module_reads_frame_time(&compiled.module);
            let camera_use = crate::camera_textures::module_camera_texture_use(&compiled.module);
            let composed = Instant::now();
            self.compose_time += composed - start;
            let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
                label: Some(&format!("{} / {} [{}]", asset.name, pass.name, key.variant)),
                source: wgpu::ShaderSource::Naga(std::borrow::Cow::Owned(compiled.module)),
            });
            self.driver_time += composed.elapsed();
            self.modules.insert(
                module_key.clone(),
                (module, affects_depth, reads_time, camera_use),
            );
        }
        let (module, fragment_affects_depth, reads_time, camera_use) = &self.modules[&module_key];
        let (reads_time, camera_use) = (*reads_time, *camera_use);
        // A depth-only pass whose fragment stage can neither discard nor write depth is built
        // without one: on a software rasterizer the empty fragment stage still costs per pixel.
        let keep_fragment = key.targets.color.is_some() || *fragment_affects_depth;
        let start = Instant::now();
        let cache = self.driver.as_ref().map(|d| &d.cache);
        let pipeline = create_pipeline(
            device,
            layout,
            module,
            asset,
            pass,
            &key,
            keep_fragment,
            cache,
        );
        self.driver_time += start.elapsed();
        let i = self.pipelines.len();
        self.pipelines.push(pipeline);
        self.keys.push(key);
        self.reads_time.push(reads_time);
        self.camera_use.push(camera_use);
        self.index.insert(index_key, i);
        Ok(i)
    }
}

/// wgpu's `PipelineCache` (the driver's compiled pipelines) with the file it is kept in:
/// `<variant cache root>/pipelines/<wgpu's key for the adapter and driver>`, so a second run
/// hands the driver what it compiled in the first. Adapters without the feature have none.
pub struct DriverCache {
    /// The cache every pipeline is created with.
    pub cache: wgpu::PipelineCache,
    /// Where its data is kept.
    pub path: std::path::PathBuf,
    /// Bytes read from `path` when the renderer started (0: none, or unreadable).
    pub loaded_bytes: usize,
}

impl DriverCache {
    /// Opens the driver cache for this device, with the data a previous run saved. `None`
    /// when the adapter has no pipeline cache, the variant cache is off, or wgpu has no key
    /// for the adapter. Data from another driver version or damaged data is ignored by the
    /// driver (`fallback`), and rewritten on save.
    pub fn open(ctx: &crate::GpuContext) -> Option<DriverCache> {
        if !ctx.pipeline_cache {
            return None;
        }
        let mode = penumbra_shader::CacheMode::process_default();
        let key = wgpu::util::pipeline_cache_key(&ctx.info)?;
        let path = mode.root()?.join("pipelines").join(key);
        let data = std::fs::read(&path).ok();
        // SAFETY: wgpu requires the data to come from `PipelineCache::get_data` of a cache
        // made for an adapter with the same key; the file name is that key, and `fallback`
        // makes the driver ignore data it does not recognise.
        let cache = unsafe {
            ctx.device
                .create_pipeline_cache(&wgpu::PipelineCacheDescriptor {
                    label: Some("penumbra driver pipelines"),
                    data: data.as_deref(),
                    fallback: true,
                })
        };
        Some(DriverCache {
            cache,
            path,
            loaded_bytes: data.map_or(0, |d| d.len()),
        })
    }

    /// The driver's current data (what `save` writes), if it gives any.
    pub fn data(&self) -> Option<Vec<u8>> {
        self.cache.get_data()
    }

    /// Writes the driver's data to disk (a temporary file, then a rename, so a reader or a
    /// second writer never sees half an entry). Best effort: a cache that cannot be written
    /// costs only the next run's pipeline compilation.
    pub fn save(&self) {
        let Some(data) = self.data() else { return };
        let Some(folder) = self.path.parent() else {
            return;
        };
        if std::fs::create_dir_all(folder).is_err() {
            return;
        }
        let temporary = folder.join(format!(".{}.tmp", std::process::id()));
        if std::fs::write(&temporary, &data).is_ok()
            && std::fs::rename(&temporary, &self.path).is_err()
        {
            let _ = std::fs::remove_file(&temporary);
        }
    }
}

impl Default for PipelineCache {
    fn default() -> Self {
        PipelineCache::new()
    }
}

/// A Unity compare function as a depth test under reversed Z (nearer is greater).
pub fn reversed_z_compare_function(test: penumbra_scene::CompareFunction) -> wgpu::CompareFunction {
    use penumbra_scene::CompareFunction as C;
    match test {
        C::Never => wgpu::CompareFunction::Never,
        C::Less => wgpu::CompareFunction::Greater,
        C::Equal => wgpu::CompareFunction::Equal,
        C::LessEqual => wgpu::CompareFunction::GreaterEqual,
        C::Greater => wgpu::CompareFunction::Less,
        C::NotEqual => wgpu::CompareFunction::NotEqual,
        C::GreaterEqual => wgpu::CompareFunction::LessEqual,
        C::Always => wgpu::CompareFunction::Always,
    }
}

/// A Unity stencil state as wgpu's: Unity, like wgpu, compares `reference` (left) with the
/// stored value, both masked by the read mask; one state for both faces.
pub fn stencil_state(stencil: &penumbra_scene::StencilSettings) -> wgpu::StencilState {
    use penumbra_scene::{CompareFunction as C, StencilOp as O};
    let compare = match stencil.compare {
        C::Never => wgpu::CompareFunction::Never,
        C::Less => wgpu::CompareFunction::Less,
        C::Equal => wgpu::CompareFunction::Equal,
        C::LessEqual => wgpu::CompareFunction::LessEqual,
        C::Greater => wgpu::CompareFunction::Greater,
        C::NotEqual => wgpu::CompareFunction::NotEqual,
        C::GreaterEqual => wgpu::CompareFunction::GreaterEqual,
        C::Always => wgpu::CompareFunction::Always,
    };
    let op = |o: O| match o {
        O::Keep => wgpu::StencilOperation::Keep,
        O::Zero => wgpu::StencilOperation::Zero,
        O::Replace => wgpu::StencilOperation::Replace,
        O::IncrementSaturate => wgpu::StencilOperation::IncrementClamp,
        O::DecrementSaturate => wgpu::StencilOperation::DecrementClamp,
        O::Invert => wgpu::StencilOperation::Invert,
        O::IncrementWrap => wgpu::StencilOperation::IncrementWrap,
        O::DecrementWrap => wgpu::StencilOperation::DecrementWrap,
    };
    let face = wgpu::StencilFaceState {
        compare,
        fail_op: op(stencil.fail),
        depth_fail_op: op(stencil.depth_fail),
        pass_op: op(stencil.pass),
    };
    wgpu::StencilState {
        front: face,
        back: face,
        read_mask: stencil.read_mask as u32,
        write_mask: stencil.write_mask as u32,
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
        BlendMode::AlphaAdditive => Some(wgpu::BlendState {
            color: component(F::SrcAlpha, F::One),
            alpha: component(F::One, F::One),
        }),
        BlendMode::Multiply => Some(wgpu::BlendState {
            color: component(F::Dst, F::Zero),
            alpha: component(F::Zero, F::One),
        }),
    }
}

/// Whether a composed module reads the `time` field of the frame uniforms (group 0, binding
/// 0) anywhere, or loads the whole block. A shader that does may draw something different on
/// every frame (a vertex animation), so its output cannot be reused across frames.
pub fn module_reads_frame_time(module: &naga::Module) -> bool {
    let Some((frame, variable)) = module.global_variables.iter().find(|(_, v)| {
        v.binding
            .as_ref()
            .is_some_and(|b| b.group == 0 && b.binding == 0)
    }) else {
        return false;
    };
    // `time` and `smooth_delta` are the fields a moving clock changes.
    let time_members: Vec<usize> = match &module.types[variable.ty].inner {
        naga::TypeInner::Struct { members, .. } => members
            .iter()
            .enumerate()
            .filter(|(_, m)| matches!(m.name.as_deref(), Some("time" | "smooth_delta")))
            .map(|(i, _)| i)
            .collect(),
        _ => Vec::new(),
    };
    let reads = |function: &naga::Function| {
        function.expressions.iter().any(|(_, expression)| {
            let of_frame = |base: &naga::Handle<naga::Expression>| {
                matches!(function.expressions[*base], naga::Expression::GlobalVariable(g) if g == frame)
            };
            match expression {
                naga::Expression::AccessIndex { base, index } => {
                    of_frame(base) && time_members.contains(&(*index as usize))
                }
                naga::Expression::Load { pointer } => of_frame(pointer),
                _ => false,
            }
        })
    };
    module.functions.iter().any(|(_, f)| reads(f))
        || module.entry_points.iter().any(|e| reads(&e.function))
}

/// Whether a fragment entry point can change the depth result: it discards (directly or in a
/// function it calls) or writes `@builtin(frag_depth)`.
pub fn fragment_affects_depth(module: &naga::Module, entry: &str) -> bool {
    let Some(entry_point) = module.entry_points.iter().find(|e| e.name == entry) else {
        return true;
    };
    let writes_depth = entry_point.function.result.as_ref().is_some_and(|result| {
        let is_depth = |binding: &Option<naga::Binding>| {
            matches!(
                binding,
                Some(naga::Binding::BuiltIn(naga::BuiltIn::FragDepth))
            )
        };
        is_depth(&result.binding)
            || match &module.types[result.ty].inner {
                naga::TypeInner::Struct { members, .. } => {
                    members.iter().any(|m| is_depth(&m.binding))
                }
                _ => false,
            }
    });
    writes_depth || block_discards(module, &entry_point.function.body, &mut Vec::new())
}

fn block_discards(
    module: &naga::Module,
    block: &naga::Block,
    visiting: &mut Vec<naga::Handle<naga::Function>>,
) -> bool {
    block.iter().any(|statement| match statement {
        naga::Statement::Kill => true,
        naga::Statement::Block(b) => block_discards(module, b, visiting),
        naga::Statement::If { accept, reject, .. } => {
            block_discards(module, accept, visiting) || block_discards(module, reject, visiting)
        }
        naga::Statement::Switch { cases, .. } => cases
            .iter()
            .any(|c| block_discards(module, &c.body, visiting)),
        naga::Statement::Loop {
            body, continuing, ..
        } => block_discards(module, body, visiting) || block_discards(module, continuing, visiting),
        naga::Statement::Call { function, .. } => {
            if visiting.contains(function) {
                return false;
            }
            visiting.push(*function);
            let found = block_discards(module, &module.functions[*function].body, visiting);
            visiting.pop();
            found
        }
        _ => false,
    })
}

#[allow(clippy::too_many_arguments)]
fn create_pipeline(
    device: &wgpu::Device,
    layout: &wgpu::PipelineLayout,
    module: &wgpu::ShaderModule,
    asset: &ShaderAsset,
    pass: &PassDesc,
    key: &PipelineKey,
    keep_fragment: bool,
    cache: Option<&wgpu::PipelineCache>,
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
            // Float32 targets blend only with FLOAT32_BLENDABLE; without it the renderer refuses
            // a blended pass into one before it gets here (see `Renderer::draw_pipeline`).
            let blend = if format == wgpu::TextureFormat::Rgba32Float
                && !device
                    .features()
                    .contains(wgpu::Features::FLOAT32_BLENDABLE)
            {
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
        .filter(|_| keep_fragment)
        .map(|entry| wgpu::FragmentState {
            module,
            entry_point: Some(entry),
            compilation_options: Default::default(),
            targets: &color_targets,
        });
    // A full-screen pass builds its triangle from the vertex index: no vertex buffers.
    let mesh_buffers = [Some(vertex_layout()), Some(extra_vertex_layout())];
    let vertex_buffers: &[Option<wgpu::VertexBufferLayout>] =
        if pass.light_mode == penumbra_shader::LightMode::FullScreen {
            &[]
        } else {
            &mesh_buffers
        };
    device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some(&format!("{} / {} [{}]", asset.name, pass.name, key.variant)),
        layout: Some(layout),
        vertex: wgpu::VertexState {
            module,
            entry_point: Some(&pass.vertex_entry),
            compilation_options: Default::default(),
            buffers: vertex_buffers,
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
            depth_write_enabled: Some(key.state.depth_write.unwrap_or(state.depth_write)),
            depth_compare: Some(key.state.depth_test.map_or(
                reversed_z_compare(state.depth_test),
                reversed_z_compare_function,
            )),
            stencil: key
                .state
                .stencil
                .as_ref()
                .map(stencil_state)
                .unwrap_or_default(),
            bias: Default::default(),
        }),
        multisample: wgpu::MultisampleState {
            count: key.targets.samples,
            ..Default::default()
        },
        fragment,
        multiview_mask: None,
        cache,
    })
}

#[cfg(test)]
mod tests {
    use super::{fragment_affects_depth, module_reads_frame_time};

    fn module(source: &str) -> naga::Module {
        naga::front::wgsl::parse_str(source).expect("test WGSL parses")
    }

    #[test]
    fn empty_depth_only_fragment_can_be_dropped() {
        let plain =
            module("@fragment fn fragment() -> @location(0) vec4<f32> { return vec4<f32>(1.0); }");
        assert!(!fragment_affects_depth(&plain, "fragment"));
        let clip = module(
            "fn clip(a: f32) { if a < 0.5 { discard; } }\n@fragment fn fragment(@location(0) a: f32) { clip(a); }",
        );
        assert!(
            fragment_affects_depth(&clip, "fragment"),
            "a discard in a called function counts"
        );
        let depth = module(
            "struct Out { @builtin(frag_depth) depth: f32 }\n@fragment fn fragment() -> Out { return Out(0.5); }",
        );
        assert!(fragment_affects_depth(&depth, "fragment"));
    }

    #[test]
    fn a_module_reads_frame_time_only_where_it_uses_the_field() {
        let frame = "struct F { view: mat4x4<f32>, time: vec4<f32> }\n@group(0) @binding(0) var<uniform> frame: F;\n";
        let position =
            "@vertex fn vertex(@location(0) p: vec3<f32>) -> @builtin(position) vec4<f32> {";
        let still = module(&format!(
            "{frame}{position} return frame.view * vec4<f32>(p, 1.0); }}"
        ));
        assert!(!module_reads_frame_time(&still));
        let animated = module(&format!(
            "{frame}fn wobble(p: vec3<f32>) -> vec3<f32> {{ return p + vec3<f32>(sin(frame.time.x)); }}\n{position} return frame.view * vec4<f32>(wobble(p), 1.0); }}"
        ));
        assert!(
            module_reads_frame_time(&animated),
            "a read in a called function counts"
        );
        let whole = module(&format!(
            "{frame}{position} let f = frame; return f.view * vec4<f32>(p, 1.0); }}"
        ));
        assert!(
            module_reads_frame_time(&whole),
            "loading the whole block counts"
        );
    }
}
