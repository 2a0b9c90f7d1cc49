//! The long-lived [`Renderer`]: the device, the shader compiler and pipeline cache, the texture
//! cache, the bind-group layouts and the full-screen pipelines, kept for as long as the program
//! runs. Per-scene state lives in [`SceneResources`], built by [`Renderer::prepare`] and updated
//! in part ([`Renderer::set_material_value`], [`Renderer::set_material_shader`]); a frame runs
//! the scene's frame plan, one pass module after another (`passes/`).

use std::sync::Arc;

use bytemuck::Zeroable;
use penumbra_shader::{
    LoadedShader, MaterialLayout, MaterialValue, PreparedScene, ShaderAsset, VariantKey,
};

use crate::device::GpuContext;
use crate::error::RenderError;
use crate::material::{material_bind_group_layout, GpuMaterial};
use crate::mesh::GpuMesh;
use crate::output::{read_texture_layer, OutputImage, OutputKind, FLOAT_FORMAT, LDR_FORMAT};
use crate::passes::render_objects::FeatureDraws;
use crate::passes::{self, tonemap::TonemapPipelines, DrawList, FramePass, PassRecording};
use crate::pipeline::{PipelineCache, PipelineKey, StateOverride, TargetFormats};
use crate::resources::{
    object_capacity, object_uniforms, world_sphere, DebugView, Draw, FrameResources,
    ObjectResources, RenderOptions, SceneResources, ShadowMap, ShadowReuse, Targets, FORWARD_MODES,
};
use crate::stats::{FrameStats, Profiler};
use crate::texture::TextureCache;
use crate::uniforms::{align_to, FrameUniforms, ObjectUniforms, MAX_CASCADES};

/// The depth format of the camera and shadow maps (reversed Z: clear to 0, `GreaterEqual`).
pub const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;

/// The camera depth format when a render feature uses stencil: the same 32-bit float depth
/// with an 8-bit stencil aspect.
pub const DEPTH_STENCIL_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32FloatStencil8;

/// Defines the pipeline sets on every variant from the scene and view: the soft shadow quality
/// (`SOFT_SHADOW_QUALITY_LOW`, `_MEDIUM`, `_HIGH`), `MAIN_LIGHT_CASCADE_BLEND` (the scene blends
/// neighbouring cascades: `shadows.blend > 0` with two or more cascades), `DEBUG_VIEW_CASCADES`
/// and `DEBUG_VIEW_LIGHT_CLUSTERS`. They are defines, not
/// uniforms branched on, because lavapipe recompiles a shader whose control flow depends on a
/// uniform alone on every draw (docs/benchmarks.md); and not keywords, so materials' variant
/// keys stay URP's.
pub fn pipeline_defines(scene: &penumbra_scene::Scene, debug_view: DebugView) -> Vec<&'static str> {
    use penumbra_scene::ShadowFilter;
    let mut defines = Vec::new();
    match scene.shadows.filter {
        ShadowFilter::Hard => {}
        ShadowFilter::Low => defines.push("SOFT_SHADOW_QUALITY_LOW"),
        ShadowFilter::Medium => defines.push("SOFT_SHADOW_QUALITY_MEDIUM"),
        ShadowFilter::High => defines.push("SOFT_SHADOW_QUALITY_HIGH"),
    }
    // A software rasterizer runs both sides of a per-pixel branch for every pixel, so the blend
    // band's second lookup would cost every pixel a second filtered lookup even with blend 0:
    // compiled only into scenes that blend.
    if scene.main_light.shadows && scene.shadows.cascade_count > 1 && scene.shadows.blend > 0.0 {
        defines.push("MAIN_LIGHT_CASCADE_BLEND");
    }
    match debug_view {
        DebugView::None => {}
        DebugView::Cascades => defines.push("DEBUG_VIEW_CASCADES"),
        DebugView::LightClusters => defines.push("DEBUG_VIEW_LIGHT_CLUSTERS"),
    }
    defines.sort_unstable();
    defines
}

/// A shader known to the renderer: its asset with the layouts its materials and pipelines use.
pub struct ShaderEntry {
    /// The asset.
    pub asset: Arc<ShaderAsset>,
    /// Its material bindings.
    pub layout: MaterialLayout,
    /// Group 0-2 pipeline layout.
    pub pipeline_layout: wgpu::PipelineLayout,
    bind_group_layout: wgpu::BindGroupLayout,
    /// Each pass's content hash (the pipeline cache's key).
    pass_hashes: Vec<u64>,
}

/// What the renderer has built since it was created, for tests and `--stats`: a value change
/// builds no pipeline, a shader change builds only its own.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct RendererCounters {
    /// Render pipelines created.
    pub pipelines_created: usize,
    /// Shader variants composed (naga_oil + naga).
    pub variants_composed: usize,
    /// Material uniform blocks rewritten in place.
    pub material_writes: usize,
    /// Material bind groups built.
    pub material_bind_groups: usize,
}

/// Bind group layouts every pipeline shares: frame (group 0) and objects (group 1).
pub(crate) struct Layouts {
    pub(crate) frame: wgpu::BindGroupLayout,
    pub(crate) objects: wgpu::BindGroupLayout,
}

/// The long-lived renderer. Create one per program and keep it: compiled variants, pipelines,
/// textures and layouts are cached for every scene and preview it renders.
pub struct Renderer {
    /// The device and queue.
    pub ctx: GpuContext,
    /// Compiled variants and pipelines.
    pub pipelines: PipelineCache,
    /// Shaders by registry id (materials and pipeline keys refer to these ids).
    pub shaders: Vec<ShaderEntry>,
    pub(crate) textures: TextureCache,
    pub(crate) layouts: Layouts,
    pub(crate) tonemap: TonemapPipelines,
    pub(crate) copies: crate::camera_textures::CopyPipelines,
    pub(crate) bloom: passes::bloom::BloomPipelines,
    pub(crate) ssao: passes::ssao::SsaoPipelines,
    counters: RendererCounters,
    pub(crate) previews: crate::preview::PreviewCache,
}

impl Renderer {
    /// A renderer on `ctx`, with its layouts and full-screen pipelines built.
    pub fn new(ctx: GpuContext) -> Renderer {
        let device = &ctx.device;
        let light_entries = crate::lights::frame_layout_entries();
        let camera_entries = crate::camera_textures::frame_layout_entries();
        let light_shadow_entries = crate::light_shadows::frame_layout_entries();
        let environment_entries = crate::environment::frame_layout_entries();
        let frame = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("frame layout"),
            entries: &[
                wgpu::BindGroupLayoutEntry {
                    binding: 0,
                    visibility: wgpu::ShaderStages::VERTEX | wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Buffer {
                        ty: wgpu::BufferBindingType::Uniform,
                        has_dynamic_offset: true,
                        min_binding_size: wgpu::BufferSize::new(
                            std::mem::size_of::<FrameUniforms>() as u64,
                        ),
                    },
                    count: None,
                },
                wgpu::BindGroupLayoutEntry {
                    binding: 1,
                    visibility: wgpu::ShaderStages::VERTEX | wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Texture {
                        sample_type: wgpu::TextureSampleType::Depth,
                        view_dimension: wgpu::TextureViewDimension::D2Array,
                        multisampled: false,
                    },
                    count: None,
                },
                wgpu::BindGroupLayoutEntry {
                    binding: 2,
                    visibility: wgpu::ShaderStages::VERTEX | wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Comparison),
                    count: None,
                },
                light_entries[0],
                light_entries[1],
                light_entries[2],
                camera_entries[0],
                camera_entries[1],
                camera_entries[2],
                camera_entries[3],
                wgpu::BindGroupLayoutEntry {
                    binding: passes::ssao::AO_BINDING,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Texture {
                        sample_type: wgpu::TextureSampleType::Float { filterable: true },
                        view_dimension: wgpu::TextureViewDimension::D2,
                        multisampled: false,
                    },
                    count: None,
                },
                light_shadow_entries[0],
                light_shadow_entries[1],
                environment_entries[0],
                environment_entries[1],
                environment_entries[2],
                passes::full_screen::frame_layout_entries()[0],
            ],
        });
        let objects = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("objects layout"),
            entries: &[wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::VERTEX | wgpu::ShaderStages::FRAGMENT,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Storage { read_only: true },
                    has_dynamic_offset: false,
                    min_binding_size: wgpu::BufferSize::new(
                        std::mem::size_of::<ObjectUniforms>() as u64
                    ),
                },
                count: None,
            }],
        });
        let tonemap = TonemapPipelines::new(device);
        let copies = crate::camera_textures::CopyPipelines::new(device);
        let mut pipelines = PipelineCache::new();
        pipelines.driver = crate::pipeline::DriverCache::open(&ctx);
        Renderer {
            pipelines,
            shaders: Vec::new(),
            textures: TextureCache::default(),
            layouts: Layouts { frame, objects },
            tonemap,
            copies,
            bloom: passes::bloom::BloomPipelines::new(device),
            ssao: passes::ssao::SsaoPipelines::new(device),
            counters: RendererCounters::default(),
            previews: Default::default(),
            ctx,
        }
    }

    /// What the renderer has built so far.
    pub fn counters(&self) -> RendererCounters {
        RendererCounters {
            pipelines_created: self.pipelines.pipelines.len(),
            variants_composed: self.pipelines.variant_count(),
            ..self.counters
        }
    }

    /// The registry id of a shader, adding it (with its layouts) on first use. Equal assets
    /// share one id, so their variants are composed once.
    pub fn shader_id(&mut self, asset: &Arc<ShaderAsset>) -> usize {
        if let Some(i) = self
            .shaders
            .iter()
            .position(|s| Arc::ptr_eq(&s.asset, asset) || *s.asset == **asset)
        {
            return i;
        }
        let device = &self.ctx.device;
        let layout = MaterialLayout::of(asset);
        let bind_group_layout = material_bind_group_layout(device, &layout);
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some(&asset.name),
            bind_group_layouts: &[
                Some(&self.layouts.frame),
                Some(&self.layouts.objects),
                Some(&bind_group_layout),
            ],
            immediate_size: 0,
        });
        let pass_hashes = asset
            .passes
            .iter()
            .map(|pass| crate::pipeline::pass_content_hash(&layout, asset, pass))
            .collect();
        self.shaders.push(ShaderEntry {
            asset: asset.clone(),
            pass_hashes,
            layout,
            pipeline_layout,
            bind_group_layout,
        });
        self.shaders.len() - 1
    }

    fn gpu_material(
        &mut self,
        prepared: &PreparedScene,
        material: usize,
    ) -> Result<GpuMaterial, RenderError> {
        let entry = &prepared.materials[material];
        let shader = self.shader_id(&entry.material.shader);
        let registered = &self.shaders[shader];
        self.counters.material_bind_groups += 1;
        GpuMaterial::new(
            &self.ctx.device,
            &self.ctx.queue,
            &entry.material,
            shader,
            &registered.layout,
            &registered.bind_group_layout,
            &mut self.textures,
            &prepared.images,
            &prepared.cubes,
        )
    }

    /// The (pass, pipeline) of a draw for the first of `modes` its material's shader has.
    fn draw_pipeline(
        &mut self,
        prepared: &PreparedScene,
        material: usize,
        shader: usize,
        modes: &[penumbra_shader::LightMode],
        targets: TargetFormats,
        defines: &[&'static str],
    ) -> Result<Option<(usize, usize)>, RenderError> {
        let asset = &self.shaders[shader].asset;
        let Some(pass) = modes
            .iter()
            .find_map(|&mode| asset.passes.iter().position(|p| p.light_mode == mode))
        else {
            return Ok(None);
        };
        let pipeline = self.pass_pipeline(
            prepared,
            material,
            shader,
            pass,
            targets,
            defines,
            StateOverride::default(),
        )?;
        Ok(Some((pass, pipeline)))
    }

    /// The pipeline of pass `pass` of `material`'s shader (registry id `shader`), in the
    /// material's variant, with `state` over the pass's depth and stencil state.
    #[allow(clippy::too_many_arguments)]
    fn pass_pipeline(
        &mut self,
        prepared: &PreparedScene,
        material: usize,
        shader: usize,
        pass: usize,
        targets: TargetFormats,
        defines: &[&'static str],
        state: StateOverride,
    ) -> Result<usize, RenderError> {
        let entry = &prepared.materials[material];
        let asset = self.shaders[shader].asset.clone();
        let blended = asset.passes[pass].state.blend != penumbra_shader::BlendMode::Off;
        if blended
            && targets.color == Some(wgpu::TextureFormat::Rgba32Float)
            && !self
                .ctx
                .device
                .features()
                .contains(wgpu::Features::FLOAT32_BLENDABLE)
        {
            return Err(RenderError::Invalid(format!(
                "material `{}` blends (shader `{}`, pass `{}`), but the adapter {} cannot blend \
                 into the 32-bit float target an EXR output renders to; write a PNG instead",
                entry.material.name,
                asset.name,
                asset.passes[pass].name,
                self.ctx.adapter_description()
            )));
        }
        let variant: VariantKey = prepared.material_variant(entry, pass);
        let key = PipelineKey {
            shader,
            pass,
            variant,
            defines: defines.to_vec(),
            targets,
            state,
        };
        let entry = &self.shaders[shader];
        self.pipelines.get_or_create(
            &self.ctx.device,
            &asset,
            &entry.pipeline_layout,
            entry.pass_hashes[pass],
            key,
        )
    }

    /// Each Render Objects feature of the scene with its pipeline per draw, and a warning for
    /// each enabled feature that draws nothing.
    fn feature_draws(
        &mut self,
        prepared: &PreparedScene,
        draws: &[Draw],
        materials: &[GpuMaterial],
        targets: TargetFormats,
        defines: &[&'static str],
    ) -> Result<(Vec<FeatureDraws>, Vec<String>), RenderError> {
        use penumbra_scene::{QueueFilter, RenderFeatureKind};
        let mut features = Vec::new();
        let mut warnings = Vec::new();
        for (order, feature) in prepared.scene.render_features.iter().enumerate() {
            let RenderFeatureKind::RenderObjects(objects) = &feature.kind else {
                continue;
            };
            if !feature.enabled {
                continue;
            }
            let override_material = match &objects.override_material {
                Some(name) => Some(
                    prepared
                        .materials
                        .iter()
                        .position(|m| &m.material.name == name)
                        .ok_or_else(|| {
                            RenderError::Invalid(format!(
                                "render feature `{}`: the scene has no material `{name}`",
                                feature.name
                            ))
                        })?,
                ),
                None => None,
            };
            let modes: Vec<penumbra_shader::LightMode> = if objects.light_modes.is_empty() {
                FORWARD_MODES.to_vec()
            } else {
                objects
                    .light_modes
                    .iter()
                    .filter_map(|m| penumbra_shader::LightMode::parse(m))
                    .collect()
            };
            let state = StateOverride {
                depth_write: objects.depth_write,
                depth_test: objects.depth_test,
                stencil: objects.stencil,
            };
            let mut pipelines = vec![None; draws.len()];
            for (d, draw) in draws.iter().enumerate() {
                let in_queue = match objects.queue {
                    QueueFilter::Opaque => !draw.queue.is_transparent(),
                    QueueFilter::Transparent => draw.queue.is_transparent(),
                };
                let on_layer = objects.layer_mask & (1 << prepared.draws[d].layer.min(31)) != 0;
                if !in_queue || !on_layer {
                    continue;
                }
                let material = override_material.unwrap_or(draw.material);
                let shader = materials[material].shader;
                let asset = &self.shaders[shader].asset;
                let pass = match (&objects.override_pass, override_material) {
                    (Some(name), Some(_)) => asset.passes.iter().position(|p| &p.name == name),
                    (None, Some(_)) => (!asset.passes.is_empty()).then_some(0),
                    _ => modes
                        .iter()
                        .find_map(|&mode| asset.passes.iter().position(|p| p.light_mode == mode)),
                };
                if let Some(pass) = pass {
                    let pipeline = self
                        .pass_pipeline(prepared, material, shader, pass, targets, defines, state)?;
                    pipelines[d] = Some((pass, pipeline));
                }
            }
            if pipelines.iter().all(Option::is_none) {
                warnings.push(format!(
                    "{}:{}: render feature `{}` draws nothing: no object in its queue and layers \
                     has a pass it draws{}",
                    prepared.scene_file(),
                    feature.line,
                    feature.name,
                    if objects.light_modes.is_empty() {
                        String::new()
                    } else {
                        format!(" (light modes {})", objects.light_modes.join(", "))
                    }
                ));
            }
            features.push(FeatureDraws {
                name: feature.name.clone(),
                event: objects.event,
                order,
                queue: objects.queue,
                pipelines,
                override_material,
                stencil_reference: objects.stencil.map_or(0, |s| s.reference as u32),
                list: DrawList {
                    draws: Vec::with_capacity(draws.len()),
                    first_instance: 0,
                },
            });
        }
        Ok((features, warnings))
    }

    /// Each enabled Full Screen Pass feature with its material's full-screen pipeline.
    fn full_screen_draws(
        &mut self,
        prepared: &PreparedScene,
        materials: &[GpuMaterial],
        targets: TargetFormats,
        defines: &[&'static str],
    ) -> Result<Vec<passes::full_screen::FullScreenDraw>, RenderError> {
        use penumbra_scene::RenderFeatureKind;
        let mut draws = Vec::new();
        for (order, feature) in prepared.scene.render_features.iter().enumerate() {
            let RenderFeatureKind::FullScreenPass(full_screen) = &feature.kind else {
                continue;
            };
            if !feature.enabled {
                continue;
            }
            let missing = |what: String| {
                RenderError::Invalid(format!(
                    "{}:{}: full_screen_pass `{}`: {what}",
                    prepared.scene_file(),
                    feature.line,
                    feature.name
                ))
            };
            let material = prepared
                .materials
                .iter()
                .position(|m| m.material.name == full_screen.material)
                .ok_or_else(|| {
                    missing(format!(
                        "the scene has no material `{}`",
                        full_screen.material
                    ))
                })?;
            let shader = materials[material].shader;
            let asset = &self.shaders[shader].asset;
            let pass = match &full_screen.pass {
                Some(name) => asset.passes.iter().position(|p| &p.name == name),
                None => asset
                    .passes
                    .iter()
                    .position(|p| p.light_mode == penumbra_shader::LightMode::FullScreen),
            }
            .filter(|&p| asset.passes[p].light_mode == penumbra_shader::LightMode::FullScreen)
            .ok_or_else(|| {
                missing(format!(
                    "material `{}` (shader `{}`) has no FullScreen pass",
                    full_screen.material, asset.name
                ))
            })?;
            let pipeline = self.pass_pipeline(
                prepared,
                material,
                shader,
                pass,
                targets,
                defines,
                StateOverride::default(),
            )?;
            draws.push(passes::full_screen::FullScreenDraw {
                name: feature.name.clone(),
                event: full_screen.event,
                order,
                material,
                pipeline: (pass, pipeline),
                reads_blit: self.pipelines.camera_use[pipeline].blit,
            });
        }
        Ok(draws)
    }

    fn forward_targets(
        &self,
        res_format: wgpu::TextureFormat,
        depth: wgpu::TextureFormat,
        msaa: u32,
    ) -> TargetFormats {
        TargetFormats {
            color: Some(res_format),
            depth,
            samples: msaa,
            unclipped_depth: false,
        }
    }

    fn caster_targets(&self, scene: &penumbra_scene::Scene) -> TargetFormats {
        TargetFormats {
            color: None,
            depth: shadow_depth_format(scene),
            samples: 1,
            unclipped_depth: self.ctx.unclipped_depth,
        }
    }

    /// The pipelines of one draw (forward, and caster when it casts into a shadowed scene).
    #[allow(clippy::type_complexity)]
    fn draw_pipelines(
        &mut self,
        res_prepared: &PreparedScene,
        draw: usize,
        shader: usize,
        forward_targets: TargetFormats,
        defines: &[&'static str],
    ) -> Result<(Option<(usize, usize)>, Option<(usize, usize)>), RenderError> {
        let d = &res_prepared.draws[draw];
        let forward = self.draw_pipeline(
            res_prepared,
            d.material,
            shader,
            &FORWARD_MODES,
            forward_targets,
            defines,
        )?;
        // Casters draw into the main light's cascades and the additional lights' atlas.
        let shadowed = res_prepared.scene.main_light.shadows
            || res_prepared
                .lights
                .iter()
                .any(|l| l.shadows.enabled && l.kind != penumbra_scene::LightKind::Directional);
        let caster = if d.cast_shadows && shadowed {
            self.draw_pipeline(
                res_prepared,
                d.material,
                shader,
                &[penumbra_shader::LightMode::ShadowCaster],
                self.caster_targets(&res_prepared.scene),
                defines,
            )?
        } else {
            None
        };
        Ok((forward, caster))
    }

    /// Builds a scene's GPU resources: meshes, materials, pipelines for every variant it uses
    /// (compiled now, not mid-frame), targets, the shadow map and the frame plan.
    pub fn prepare(
        &mut self,
        prepared: PreparedScene,
        options: RenderOptions,
    ) -> Result<SceneResources, RenderError> {
        if options.msaa != 1 && options.msaa != 4 {
            return Err(RenderError::Invalid(format!(
                "MSAA must be 1 or 4, not {}; pass --msaa 1 or --msaa 4",
                options.msaa
            )));
        }
        if options.width == 0
            || options.height == 0
            || options.width > 8192
            || options.height > 8192
        {
            return Err(RenderError::Invalid(format!(
                "output size {}x{} is out of range; width and height must be 1 to 8192",
                options.width, options.height
            )));
        }
        let scene = &prepared.scene;
        let scene_format = options.scene_format(scene.settings.hdr);
        if options.msaa > 1 {
            let flags = self
                .ctx
                .adapter
                .get_texture_format_features(scene_format)
                .flags;
            if !flags.sample_count_supported(options.msaa)
                || !flags.contains(wgpu::TextureFormatFeatureFlags::MULTISAMPLE_RESOLVE)
            {
                return Err(RenderError::Invalid(format!(
                    "the adapter {} cannot render {scene_format:?} with {}x MSAA (needed for this output); render with --msaa 1{}",
                    self.ctx.adapter_description(),
                    options.msaa,
                    if options.output == OutputKind::Exr { " or write a PNG" } else { "" }
                )));
            }
        }
        let defines = pipeline_defines(scene, options.debug_view);
        let depth_format = self.camera_depth_format(scene)?;

        let mut materials = Vec::with_capacity(prepared.materials.len());
        for m in 0..prepared.materials.len() {
            materials.push(self.gpu_material(&prepared, m)?);
        }
        let meshes: Vec<GpuMesh> = prepared
            .meshes
            .iter()
            .map(|m| GpuMesh::upload(&self.ctx.device, &m.name, &m.data))
            .collect();
        let forward_targets = self.forward_targets(scene_format, depth_format, options.msaa);
        let mut draws = Vec::with_capacity(prepared.draws.len());
        for (i, d) in prepared.draws.iter().enumerate() {
            let (forward, caster) = self.draw_pipelines(
                &prepared,
                i,
                materials[d.material].shader,
                forward_targets,
                &defines,
            )?;
            let (center, radius) = world_sphere(&meshes[d.mesh].bounds, &d.transform);
            let queue = prepared.materials[d.material].material.queue();
            draws.push(Draw {
                name: d.name.clone(),
                mesh: d.mesh,
                material: d.material,
                forward,
                caster,
                depth_normals: None,
                center,
                radius,
                queue,
                object: object_uniforms(&d.transform, &meshes[d.mesh].bounds, d.receive_shadows),
            });
        }

        let (features, warnings) =
            self.feature_draws(&prepared, &draws, &materials, forward_targets, &defines)?;
        let full_screen =
            self.full_screen_draws(&prepared, &materials, forward_targets, &defines)?;
        let scene = &prepared.scene;
        let device = &self.ctx.device;
        let targets = create_targets(
            device,
            &options,
            scene_format,
            depth_format,
            scene.settings.hdr,
        );
        let shadow_map = scene
            .main_light
            .shadows
            .then(|| create_shadow_map(&self.ctx, scene));
        let lights = crate::lights::LightResources::new(
            device,
            &self.ctx.queue,
            &prepared.lights,
            &scene.camera,
            options.width,
            options.height,
        );
        let light_shadows = crate::light_shadows::LightShadowResources::new(
            device,
            &self.ctx.queue,
            &prepared.lights,
            &scene.shadows,
            scene.camera.near_far().1,
            shadow_depth_format(scene),
            min_shadow_layers(&self.ctx),
            draws.len(),
            &prepared.scene_file(),
        );
        let mut warnings = warnings;
        warnings.extend(light_shadows.layout.warnings.iter().cloned());
        let camera_textures =
            self.camera_textures(scene, &draws, &features, &full_screen, &targets, &options)?;
        let needs_normals = camera_textures.as_ref().is_some_and(|c| c.uses.normals);
        self.depth_normals_pipelines(&prepared, &mut draws, &materials, needs_normals, &defines)?;
        let ssao = self.ssao_resources(&prepared.scene, camera_textures.as_ref(), &options);
        let scene = &prepared.scene;
        let device = &self.ctx.device;
        let mut environment = crate::environment::EnvironmentResources::new(
            device,
            &self.ctx.queue,
            prepared.environment.as_deref(),
            &scene.ambient,
        );
        if prepared.environment.as_ref().is_some_and(|e| e.skybox) {
            environment.skybox = Some(crate::environment::Skybox::new(
                device,
                &environment,
                targets.scene_format,
                targets.depth_format,
                options.msaa,
            ));
        }
        let blit = full_screen
            .iter()
            .any(|f| f.reads_blit)
            .then(|| passes::full_screen::BlitTexture::new(device, &targets.scene_color));
        let frame = self.frame_resources(
            shadow_map.as_ref(),
            &lights,
            &light_shadows,
            &environment,
            camera_textures.as_ref(),
            blit.as_ref(),
            !full_screen.is_empty(),
            ssao.as_ref(),
        );

        let slice_count = light_shadows.layout.slices.len();
        let capacity = object_capacity(draws.len(), features.len() + slice_count);
        let object_buffer = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("objects"),
            size: (capacity * std::mem::size_of::<ObjectUniforms>()) as u64,
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let objects = ObjectResources {
            bind_group: device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("objects"),
                layout: &self.layouts.objects,
                entries: &[wgpu::BindGroupEntry {
                    binding: 0,
                    resource: object_buffer.as_entire_binding(),
                }],
            }),
            buffer: object_buffer,
            staging: Vec::with_capacity(capacity),
        };

        let bloom = self.bloom_resources(scene, &targets, &options)?;
        let tonemap = (options.output == OutputKind::Png && scene.settings.hdr).then(|| {
            self.tonemap
                .bind_group(device, targets.resolve.as_ref().unwrap_or(&targets.color))
        });
        let plan = frame_plan(
            shadow_map.as_ref().map_or(0, |map| map.layer_views.len()),
            slice_count,
            &draws,
            &features,
            &full_screen,
            camera_textures.as_ref().map(|c| c.uses).unwrap_or_default(),
            ssao.as_ref().map_or(0, |s| s.pass_count()),
            environment.skybox.is_some(),
            bloom.is_some(),
            tonemap.is_some(),
        );
        let draw_count = draws.len();
        let list = || DrawList {
            draws: Vec::with_capacity(draw_count),
            first_instance: 0,
        };
        let casters_read_time = self.casters_read_time(&draws);
        // Epoch, then per cascade its frame slot, a count, and per caster four ids and its
        // object values (see SceneResources::pack_shadow_inputs).
        let per_caster = 16 + std::mem::size_of::<crate::uniforms::ObjectUniforms>();
        let inputs_capacity = 8
            + (MAX_CASCADES + slice_count)
                * (std::mem::size_of::<FrameUniforms>() + 4 + draws.len() * per_caster);
        // A target or buffer the GPU had no memory for (or a lost device) fails here, before
        // a frame is drawn into it.
        self.ctx.check()?;
        Ok(SceneResources {
            options,
            materials,
            meshes,
            draws,
            cascades: Vec::with_capacity(MAX_CASCADES),
            cascade_lists: (0..MAX_CASCADES).map(|_| list()).collect(),
            forward_list: list(),
            transparent_list: list(),
            defines,
            frame,
            objects,
            targets,
            shadow_map,
            lights,
            light_shadows,
            environment,
            tonemap,
            camera_textures,
            frame_uniforms: vec![FrameUniforms::zeroed(); 1 + MAX_CASCADES + slice_count],
            time: 0.0,
            delta_time: 0.0,
            time_set: false,
            smooth_delta: 0.0,
            smooth_delta_started: false,
            first_camera_pass: first_camera_pass(&plan),
            bloom,
            ssao,
            plan,
            features,
            full_screen,
            blit,
            warnings,
            profiler: None,
            clamp_casters_in_vertex: !self.ctx.unclipped_depth,
            shadow_reuse: ShadowReuse {
                inputs: Vec::with_capacity(inputs_capacity),
                drawn_from: Vec::with_capacity(inputs_capacity),
                casters_read_time,
                ..ShadowReuse::default()
            },
            prepared,
        })
    }

    /// What the pipelines drawn after URP's copies (the transparent queue's, and those of
    /// render features from `BeforeRenderingTransparents` on) read of the camera textures.
    fn camera_texture_use(
        &self,
        scene: &penumbra_scene::Scene,
        draws: &[Draw],
        features: &[FeatureDraws],
        full_screen: &[passes::full_screen::FullScreenDraw],
    ) -> crate::camera_textures::CameraTextureUse {
        let late_features = features
            .iter()
            .filter(|f| f.event >= penumbra_scene::RenderPassEvent::BeforeRenderingTransparents)
            .flat_map(|f| f.pipelines.iter().flatten());
        let copies = draws
            .iter()
            .filter(|d| d.queue.is_transparent())
            .filter_map(|d| d.forward.as_ref())
            .chain(late_features)
            .chain(full_screen.iter().map(|f| &f.pipeline))
            .map(|&(_, pipeline)| self.pipelines.camera_use[pipeline])
            .fold(
                crate::camera_textures::CameraTextureUse::default(),
                |a, b| a.union(b),
            );
        // The normals are read by anything drawn after the prepass: every forward draw and
        // the features from AfterRenderingPrePasses on.
        let after_prepass = features
            .iter()
            .filter(|f| f.event > penumbra_scene::RenderPassEvent::BeforeRenderingPrePasses)
            .flat_map(|f| f.pipelines.iter().flatten());
        let normals = draws
            .iter()
            .filter_map(|d| d.forward.as_ref())
            .chain(after_prepass)
            .any(|&(_, pipeline)| self.pipelines.camera_use[pipeline].normals);
        // SSAO reads the prepass's depth and normals.
        let ssao = ssao_feature(scene).is_some();
        crate::camera_textures::CameraTextureUse {
            normals: copies.normals || normals || ssao,
            ..copies
        }
    }

    /// Selects each opaque draw's DepthNormals pipeline when the frame has the prepass
    /// (`needed`), and none otherwise.
    fn depth_normals_pipelines(
        &mut self,
        prepared: &PreparedScene,
        draws: &mut [Draw],
        materials: &[GpuMaterial],
        needed: bool,
        defines: &[&'static str],
    ) -> Result<(), RenderError> {
        let targets = TargetFormats {
            color: Some(crate::camera_textures::NORMALS_FORMAT),
            depth: crate::camera_textures::PREPASS_DEPTH_FORMAT,
            samples: 1,
            unclipped_depth: false,
        };
        for draw in draws.iter_mut() {
            draw.depth_normals = if needed && !draw.queue.is_transparent() && draw.forward.is_some()
            {
                self.draw_pipeline(
                    prepared,
                    draw.material,
                    materials[draw.material].shader,
                    &[penumbra_shader::LightMode::DepthNormals],
                    targets,
                    defines,
                )?
            } else {
                None
            };
        }
        Ok(())
    }

    /// The scene's SSAO chain when it has an enabled SSAO feature, over the prepass's targets.
    fn ssao_resources(
        &mut self,
        scene: &penumbra_scene::Scene,
        camera: Option<&crate::camera_textures::CameraTextures>,
        options: &RenderOptions,
    ) -> Option<passes::ssao::SsaoResources> {
        let (feature, settings) = ssao_feature(scene)?;
        let targets = camera?.depth_normals.as_ref()?;
        Some(passes::ssao::SsaoResources::new(
            &self.ctx.device,
            &mut self.ssao,
            &feature.name,
            *settings,
            &targets.depth_view,
            &targets.normals_view,
            (options.width, options.height),
        ))
    }

    /// The scene's bloom chain when `[bloom]` is on, over the resolved scene colour.
    fn bloom_resources(
        &self,
        scene: &penumbra_scene::Scene,
        targets: &crate::resources::Targets,
        options: &RenderOptions,
    ) -> Result<Option<passes::bloom::BloomResources>, RenderError> {
        if !scene.bloom.active() {
            return Ok(None);
        }
        let features = self.ctx.device.features();
        if targets.scene_format == wgpu::TextureFormat::Rgba32Float
            && !features
                .contains(wgpu::Features::FLOAT32_FILTERABLE | wgpu::Features::FLOAT32_BLENDABLE)
        {
            return Err(RenderError::Invalid(format!(
                "the scene has bloom, but the adapter {} cannot filter and blend the 32-bit float \
                 target an EXR output renders to; write a PNG instead",
                self.ctx.adapter_description()
            )));
        }
        let scene_view = targets.scene_color.create_view(&Default::default());
        Ok(Some(passes::bloom::BloomResources::new(
            &self.ctx.device,
            &self.bloom,
            &scene.bloom,
            &scene_view,
            targets.scene_format,
            (options.width, options.height),
        )))
    }

    /// The camera depth format: with a stencil aspect when a render feature uses stencil.
    fn camera_depth_format(
        &self,
        scene: &penumbra_scene::Scene,
    ) -> Result<wgpu::TextureFormat, RenderError> {
        let Some(feature) = scene
            .render_features
            .iter()
            .find(|f| f.enabled && f.uses_stencil())
        else {
            return Ok(DEPTH_FORMAT);
        };
        if !self
            .ctx
            .device
            .features()
            .contains(wgpu::Features::DEPTH32FLOAT_STENCIL8)
        {
            return Err(RenderError::Invalid(format!(
                "render feature `{}` uses stencil, but the adapter {} has no Depth32FloatStencil8 \
                 target (the only stencil format whose depth Penumbra can read back); remove its \
                 `stencil` table",
                feature.name,
                self.ctx.adapter_description()
            )));
        }
        Ok(DEPTH_STENCIL_FORMAT)
    }

    /// The camera textures the scene's transparent draws read, or `None`.
    fn camera_textures(
        &self,
        scene: &penumbra_scene::Scene,
        draws: &[Draw],
        features: &[FeatureDraws],
        full_screen: &[passes::full_screen::FullScreenDraw],
        targets: &crate::resources::Targets,
        options: &RenderOptions,
    ) -> Result<Option<crate::camera_textures::CameraTextures>, RenderError> {
        let downsampling = scene.settings.opaque_downsampling;
        let uses = self.camera_texture_use(scene, draws, features, full_screen);
        if !uses.any() {
            return Ok(None);
        }
        if uses.opaque
            && targets.scene_format == wgpu::TextureFormat::Rgba32Float
            && !self
                .ctx
                .device
                .features()
                .contains(wgpu::Features::FLOAT32_FILTERABLE)
        {
            return Err(RenderError::Invalid(format!(
                "a material reads Scene Color, but the adapter {} cannot filter the 32-bit float \
                 target an EXR output renders to; write a PNG instead",
                self.ctx.adapter_description()
            )));
        }
        let color = targets.resolve.as_ref().unwrap_or(&targets.color);
        Ok(Some(crate::camera_textures::CameraTextures::new(
            &self.ctx.device,
            &self.copies,
            uses,
            color,
            &targets.depth_texture,
            (options.width, options.height),
            downsampling,
        )))
    }

    // Each argument is one group of the frame's bindings: a struct would only rename them.
    #[allow(clippy::too_many_arguments)]
    fn frame_resources(
        &self,
        shadow_map: Option<&ShadowMap>,
        lights: &crate::lights::LightResources,
        light_shadows: &crate::light_shadows::LightShadowResources,
        environment: &crate::environment::EnvironmentResources,
        camera: Option<&crate::camera_textures::CameraTextures>,
        blit: Option<&passes::full_screen::BlitTexture>,
        full_screen: bool,
        ssao: Option<&passes::ssao::SsaoResources>,
    ) -> FrameResources {
        let device = &self.ctx.device;
        // GL infers a view's dimension from the layer count, so array textures there need at
        // least two layers to be sampled as arrays.
        let min_layers = min_shadow_layers(&self.ctx);
        // A 1x1 stand-in bound while the shadow map itself is the render target (and when
        // shadows are off), since a texture cannot be sampled and written in one pass.
        let dummy_shadow = device.create_texture(&wgpu::TextureDescriptor {
            label: Some("no shadow map"),
            size: wgpu::Extent3d {
                width: 1,
                height: 1,
                depth_or_array_layers: min_layers,
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: DEPTH_FORMAT,
            usage: wgpu::TextureUsages::TEXTURE_BINDING,
            view_formats: &[],
        });
        let array_view = |t: &wgpu::Texture| {
            t.create_view(&wgpu::TextureViewDescriptor {
                dimension: Some(wgpu::TextureViewDimension::D2Array),
                ..Default::default()
            })
        };
        let dummy_view = array_view(&dummy_shadow);
        let shadow_view = shadow_map
            .map(|s| array_view(&s.texture))
            .unwrap_or_else(|| dummy_view.clone());
        let shadow_sampler = device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("shadow comparison sampler"),
            address_mode_u: wgpu::AddressMode::ClampToEdge,
            address_mode_v: wgpu::AddressMode::ClampToEdge,
            mag_filter: wgpu::FilterMode::Linear,
            min_filter: wgpu::FilterMode::Linear,
            compare: Some(wgpu::CompareFunction::GreaterEqual),
            ..Default::default()
        });
        let alignment = device.limits().min_uniform_buffer_offset_alignment as u64;
        let slot = align_to(std::mem::size_of::<FrameUniforms>() as u64, alignment);
        let buffer = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("frame uniforms"),
            // Forward, one per cascade, one per additional-light shadow slice.
            size: slot * (1 + MAX_CASCADES + light_shadows.layout.slices.len()) as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let light_entries = lights.bind_group_entries();
        let environment_entries = environment.bind_group_entries();
        // 1x1 stand-ins for the camera textures wherever they are not (yet) copied.
        let stand_in = |label: &str, format| {
            device
                .create_texture(&wgpu::TextureDescriptor {
                    label: Some(label),
                    size: wgpu::Extent3d {
                        width: 1,
                        height: 1,
                        depth_or_array_layers: 1,
                    },
                    mip_level_count: 1,
                    sample_count: 1,
                    dimension: wgpu::TextureDimension::D2,
                    format,
                    usage: wgpu::TextureUsages::TEXTURE_BINDING,
                    view_formats: &[],
                })
                .create_view(&Default::default())
        };
        let no_opaque = stand_in("no opaque texture", crate::camera_textures::OPAQUE_FORMAT);
        let no_depth = stand_in(
            "no depth texture",
            crate::camera_textures::DEPTH_COPY_FORMAT,
        );
        let no_blit = stand_in("no blit texture", crate::camera_textures::OPAQUE_FORMAT);
        let no_normals = stand_in(
            "no camera normals texture",
            crate::camera_textures::NORMALS_FORMAT,
        );
        // Full visibility where SSAO is not applied.
        let no_occlusion = {
            use wgpu::util::DeviceExt;
            // (1, 1, 1, 1) in half floats (0x3c00).
            let one = [0x00u8, 0x3c, 0x00, 0x3c, 0x00, 0x3c, 0x00, 0x3c];
            device
                .create_texture_with_data(
                    &self.ctx.queue,
                    &wgpu::TextureDescriptor {
                        label: Some("no screen space occlusion"),
                        size: wgpu::Extent3d {
                            width: 1,
                            height: 1,
                            depth_or_array_layers: 1,
                        },
                        mip_level_count: 1,
                        sample_count: 1,
                        dimension: wgpu::TextureDimension::D2,
                        format: passes::ssao::AO_FORMAT,
                        usage: wgpu::TextureUsages::TEXTURE_BINDING,
                        view_formats: &[],
                    },
                    wgpu::util::TextureDataOrder::LayerMajor,
                    &one,
                )
                .create_view(&Default::default())
        };
        let occlusion_view = |real: bool| {
            ssao.filter(|_| real)
                .map(|s| s.occlusion_view())
                .unwrap_or(&no_occlusion)
        };
        let normals_view = |real: bool| {
            camera
                .filter(|_| real)
                .and_then(|c| c.normals_view())
                .unwrap_or(&no_normals)
        };
        let camera_views = |real: bool| {
            let opaque = camera
                .filter(|_| real)
                .and_then(|c| c.opaque.as_ref())
                .map_or(&no_opaque, |o| &o.1);
            let depth = camera
                .filter(|_| real)
                .and_then(|c| c.depth.as_ref())
                .map_or(&no_depth, |d| &d.1);
            (opaque, depth)
        };
        let atlas_view = light_shadows
            .atlas
            .as_ref()
            .map(array_view)
            .unwrap_or_else(|| dummy_view.clone());
        let group = |view: &wgpu::TextureView,
                     atlas: &wgpu::TextureView,
                     label: &str,
                     real_camera: bool,
                     blit: &wgpu::TextureView,
                     real_normals: bool| {
            let (opaque, depth) = camera_views(real_camera);
            let normals = normals_view(real_normals);
            // Only the opaques are shaded with SSAO (the forward group binds the real normals
            // and, as the only one, the occlusion).
            let occlusion = occlusion_view(real_normals && !real_camera);
            device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some(label),
                layout: &self.layouts.frame,
                entries: &[
                    wgpu::BindGroupEntry {
                        binding: 0,
                        resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                            buffer: &buffer,
                            offset: 0,
                            size: wgpu::BufferSize::new(std::mem::size_of::<FrameUniforms>() as u64),
                        }),
                    },
                    wgpu::BindGroupEntry {
                        binding: 1,
                        resource: wgpu::BindingResource::TextureView(view),
                    },
                    wgpu::BindGroupEntry {
                        binding: 2,
                        resource: wgpu::BindingResource::Sampler(&shadow_sampler),
                    },
                    light_entries[0].clone(),
                    light_entries[1].clone(),
                    light_entries[2].clone(),
                    wgpu::BindGroupEntry {
                        binding: crate::camera_textures::OPAQUE_BINDING,
                        resource: wgpu::BindingResource::TextureView(opaque),
                    },
                    wgpu::BindGroupEntry {
                        binding: crate::camera_textures::SAMPLER_BINDING,
                        resource: wgpu::BindingResource::Sampler(self.copies.sampler()),
                    },
                    wgpu::BindGroupEntry {
                        binding: crate::camera_textures::DEPTH_BINDING,
                        resource: wgpu::BindingResource::TextureView(depth),
                    },
                    wgpu::BindGroupEntry {
                        binding: crate::camera_textures::NORMALS_BINDING,
                        resource: wgpu::BindingResource::TextureView(normals),
                    },
                    wgpu::BindGroupEntry {
                        binding: passes::ssao::AO_BINDING,
                        resource: wgpu::BindingResource::TextureView(occlusion),
                    },
                    wgpu::BindGroupEntry {
                        binding: crate::light_shadows::ATLAS_BINDING,
                        resource: wgpu::BindingResource::TextureView(atlas),
                    },
                    wgpu::BindGroupEntry {
                        binding: crate::light_shadows::SLICES_BINDING,
                        resource: light_shadows.buffer.as_entire_binding(),
                    },
                    environment_entries[0].clone(),
                    environment_entries[1].clone(),
                    environment_entries[2].clone(),
                    wgpu::BindGroupEntry {
                        binding: passes::full_screen::BLIT_BINDING,
                        resource: wgpu::BindingResource::TextureView(blit),
                    },
                ],
            })
        };
        FrameResources {
            forward_bind_group: group(
                &shadow_view,
                &atlas_view,
                "frame (forward)",
                false,
                &no_blit,
                true,
            ),
            caster_bind_group: group(
                &dummy_view,
                &dummy_view,
                "frame (shadow caster)",
                false,
                &no_blit,
                false,
            ),
            transparent_bind_group: group(
                &shadow_view,
                &atlas_view,
                "frame (transparent)",
                true,
                &no_blit,
                true,
            ),
            full_screen_bind_group: full_screen.then(|| {
                group(
                    &shadow_view,
                    &atlas_view,
                    "frame (full screen pass)",
                    true,
                    blit.map_or(&no_blit, |b| &b.view),
                    true,
                )
            }),
            buffer,
            slot,
        }
    }

    /// Changes one material property. A float or vector rewrites the material's uniform block in
    /// place (no pipeline, no bind group); a texture rebuilds its bind group (load the image
    /// first with `PreparedScene::load_material_images`). Errors name the property and list
    /// the valid ones.
    pub fn set_material_value(
        &mut self,
        res: &mut SceneResources,
        material: usize,
        reference: &str,
        value: MaterialValue,
    ) -> Result<(), RenderError> {
        let entry = res
            .prepared
            .materials
            .get_mut(material)
            .ok_or_else(|| RenderError::Invalid(format!("there is no material {material}")))?;
        let is_texture = matches!(value, MaterialValue::Texture(_));
        res.shadow_reuse.material_epoch += 1;
        entry
            .material
            .set(reference, value)
            .map_err(RenderError::Invalid)?;
        if is_texture {
            res.materials[material] = self.gpu_material(&res.prepared, material)?;
        } else {
            let shader = res.materials[material].shader;
            let bytes = res.materials[material].uniform_bytes(
                &res.prepared.materials[material].material,
                &self.shaders[shader].layout,
            );
            self.ctx
                .queue
                .write_buffer(&res.materials[material].uniform_buffer, 0, &bytes);
            self.counters.material_writes += 1;
        }
        Ok(())
    }

    /// Replaces one material's shader (a graph recompiled after an edit): the material keeps
    /// the values and keywords the new shader still has, and only the pipelines of the new
    /// shader's variants that its draws use are built.
    pub fn set_material_shader(
        &mut self,
        res: &mut SceneResources,
        material: usize,
        shader: LoadedShader,
    ) -> Result<(), RenderError> {
        let Some(entry) = res.prepared.materials.get(material) else {
            return Err(RenderError::Invalid(format!(
                "there is no material {material}"
            )));
        };
        let old = entry.material.clone();
        let mut replacement = penumbra_shader::Material::new(&old.name, shader.asset.clone());
        for property in &shader.asset.properties {
            if let Some(value) = old.explicit_value(&property.reference).filter(|_| {
                old.shader.property(&property.reference).map(|p| &p.kind) == Some(&property.kind)
            }) {
                let _ = replacement.set(&property.reference, value);
            }
        }
        let declared = replacement.declared_keywords();
        for keyword in old.keywords().iter().chain(&shader.default_keywords) {
            if declared.contains(keyword) {
                let _ = replacement.enable_keyword(keyword);
            }
        }
        // Replace the old shader in place when no other material uses it, so an editor swapping
        // a preview's shader on every edit does not grow the scene's shader list.
        let old_index = res.prepared.materials[material].shader;
        let shared = res
            .prepared
            .materials
            .iter()
            .enumerate()
            .any(|(i, m)| i != material && m.shader == old_index);
        let shader_index = if shared {
            res.prepared.shaders.push(shader);
            res.prepared.shaders.len() - 1
        } else {
            res.prepared.shaders[old_index] = shader;
            old_index
        };
        res.prepared.materials[material] = penumbra_shader::PreparedMaterial {
            material: replacement,
            shader: shader_index,
        };
        res.prepared.load_material_images()?;
        res.materials[material] = self.gpu_material(&res.prepared, material)?;
        self.rebuild_draw_pipelines(res, material)
    }

    /// Sets one material's enabled keywords (each must be declared by its shader and not a
    /// pipeline keyword): its draws switch to those variants, building only pipelines not
    /// built before; values and bind group stay.
    pub fn set_material_keywords(
        &mut self,
        res: &mut SceneResources,
        material: usize,
        keywords: &[String],
    ) -> Result<(), RenderError> {
        let Some(entry) = res.prepared.materials.get_mut(material) else {
            return Err(RenderError::Invalid(format!(
                "there is no material {material}"
            )));
        };
        let current: Vec<String> = entry.material.keywords().iter().cloned().collect();
        for keyword in &current {
            entry
                .material
                .disable_keyword(keyword)
                .map_err(RenderError::Invalid)?;
        }
        for keyword in keywords {
            entry
                .material
                .enable_keyword(keyword)
                .map_err(RenderError::Invalid)?;
        }
        self.rebuild_draw_pipelines(res, material)
    }

    /// Whether any draw's caster pipeline reads `frame.time`.
    fn casters_read_time(&self, draws: &[Draw]) -> bool {
        draws
            .iter()
            .filter_map(|d| d.caster)
            .any(|(_, pipeline)| self.pipelines.reads_time[pipeline])
    }

    /// Re-selects the pipelines of every draw of `material` (after its shader or keywords changed).
    fn rebuild_draw_pipelines(
        &mut self,
        res: &mut SceneResources,
        material: usize,
    ) -> Result<(), RenderError> {
        res.shadow_reuse.material_epoch += 1;
        let registry = res.materials[material].shader;
        let forward_targets = self.forward_targets(
            res.targets.scene_format,
            res.targets.depth_format,
            res.options.msaa,
        );
        let defines = res.defines.clone();
        for d in 0..res.draws.len() {
            if res.draws[d].material == material {
                let (forward, caster) =
                    self.draw_pipelines(&res.prepared, d, registry, forward_targets, &defines)?;
                res.draws[d].forward = forward;
                res.draws[d].caster = caster;
                res.draws[d].queue = res.prepared.materials[material].material.queue();
            }
        }
        let (features, warnings) = self.feature_draws(
            &res.prepared,
            &res.draws,
            &res.materials,
            forward_targets,
            &defines,
        )?;
        res.features = features;
        res.full_screen =
            self.full_screen_draws(&res.prepared, &res.materials, forward_targets, &defines)?;
        res.warnings = warnings;
        res.warnings
            .extend(res.light_shadows.layout.warnings.iter().cloned());
        // A material may have moved into or out of the transparent queues, or started or
        // stopped reading the camera textures.
        let uses = self.camera_texture_use(
            &res.prepared.scene,
            &res.draws,
            &res.features,
            &res.full_screen,
        );
        if uses
            != res
                .camera_textures
                .as_ref()
                .map(|c| c.uses)
                .unwrap_or_default()
        {
            res.camera_textures = self.camera_textures(
                &res.prepared.scene,
                &res.draws,
                &res.features,
                &res.full_screen,
                &res.targets,
                &res.options,
            )?;
            res.blit = res.full_screen.iter().any(|f| f.reads_blit).then(|| {
                passes::full_screen::BlitTexture::new(&self.ctx.device, &res.targets.scene_color)
            });
            // SSAO reads the prepass's new targets; the bind groups hold the textures' views.
            res.ssao = self.ssao_resources(
                &res.prepared.scene,
                res.camera_textures.as_ref(),
                &res.options,
            );
            res.frame = self.frame_resources(
                res.shadow_map.as_ref(),
                &res.lights,
                &res.light_shadows,
                &res.environment,
                res.camera_textures.as_ref(),
                res.blit.as_ref(),
                !res.full_screen.is_empty(),
                res.ssao.as_ref(),
            );
        }
        self.depth_normals_pipelines(
            &res.prepared,
            &mut res.draws,
            &res.materials,
            uses.normals,
            &defines,
        )?;
        let plan = frame_plan(
            res.shadow_map
                .as_ref()
                .map_or(0, |map| map.layer_views.len()),
            res.light_shadows.layout.slices.len(),
            &res.draws,
            &res.features,
            &res.full_screen,
            uses,
            res.ssao.as_ref().map_or(0, |s| s.pass_count()),
            res.environment.skybox.is_some(),
            res.bloom.is_some(),
            res.tonemap.is_some(),
        );
        if plan != res.plan {
            res.first_camera_pass = first_camera_pass(&plan);
            res.plan = plan;
            res.profiler = None;
        }
        res.shadow_reuse.casters_read_time = self.casters_read_time(&res.draws);
        Ok(())
    }

    /// Records and submits one frame: the frame plan's passes in order.
    /// The caster passes are skipped when the shadow map already holds their result
    /// ([`RenderOptions::reuse_shadow_maps`](crate::RenderOptions)).
    pub fn render(&mut self, res: &mut SceneResources) {
        res.prepare_frame(&self.ctx.queue);
        let mut encoder = self
            .ctx
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("frame"),
            });
        let reuse_shadows = res.shadow_map_current();
        for i in 0..res.plan.len() {
            let pass = res.plan[i];
            if reuse_shadows
                && matches!(
                    pass,
                    FramePass::ShadowCascade(_) | FramePass::AdditionalShadow(_)
                )
            {
                continue;
            }
            self.encode_pass(res, &mut encoder, pass, &PassRecording::default());
        }
        if reuse_shadows {
            res.shadow_reuse.frames_reused += 1;
        } else if res.has_shadow_maps() {
            res.shadow_map_drawn();
        }
        self.ctx.queue.submit([encoder.finish()]);
    }

    /// Records one pass into `encoder`. Draws beyond `recording.draw_limit` are left out (for
    /// stepping through a frame).
    pub fn encode_pass(
        &self,
        res: &SceneResources,
        encoder: &mut wgpu::CommandEncoder,
        pass: FramePass,
        recording: &PassRecording,
    ) {
        let pipelines = &self.pipelines.pipelines;
        match pass {
            FramePass::ShadowCascade(i) => {
                passes::shadow_caster::encode(res, pipelines, encoder, i, recording)
            }
            FramePass::AdditionalShadow(i) => {
                passes::shadow_caster::encode_additional(res, pipelines, encoder, i, recording)
            }
            FramePass::Forward => passes::forward::encode(res, pipelines, encoder, recording),
            FramePass::DepthNormals => {
                passes::depth_normals::encode(res, pipelines, encoder, recording)
            }
            FramePass::Transparent => {
                passes::transparent::encode(res, pipelines, encoder, recording)
            }
            FramePass::CopyDepth | FramePass::CopyColor => {
                if let Some(textures) = &res.camera_textures {
                    encoder.push_debug_group(pass.label());
                    if pass == FramePass::CopyDepth {
                        self.copies
                            .encode_depth(textures, encoder, recording.timestamp_writes());
                    } else {
                        self.copies
                            .encode_color(textures, encoder, recording.timestamp_writes());
                    }
                    encoder.pop_debug_group();
                }
            }
            FramePass::Tonemap => passes::tonemap::encode(res, &self.tonemap, encoder, recording),
            FramePass::RenderObjects(i) => {
                passes::render_objects::encode(res, pipelines, encoder, i, recording)
            }
            FramePass::Bloom => passes::bloom::encode(res, encoder, recording),
            FramePass::Skybox => passes::skybox::encode(res, encoder, recording),
            FramePass::FullScreen(i) => {
                passes::full_screen::encode(res, pipelines, encoder, i, recording)
            }
            FramePass::Ssao(i) => passes::ssao::encode(res, encoder, i, recording),
        }
    }

    /// Records and submits one frame with GPU timestamps around each pass and an occlusion
    /// query around each forward draw (drawn one by one), then reads them back.
    pub fn render_with_stats(
        &mut self,
        res: &mut SceneResources,
    ) -> Result<FrameStats, RenderError> {
        if res.profiler.is_none() {
            res.profiler = Some(Profiler::new(
                &self.ctx,
                res.plan.len() as u32,
                res.draws.len() as u32,
            ));
        }
        res.prepare_frame(&self.ctx.queue);
        let Some(profiler) = res.profiler.as_ref() else {
            return Err(RenderError::Invalid("the frame profiler is missing".into()));
        };
        let mut encoder = self
            .ctx
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("frame (stats)"),
            });
        for (i, &pass) in res.plan.iter().enumerate() {
            let recording = PassRecording {
                timestamps: profiler.timestamps.as_ref().map(|q| (q, 2 * i as u32)),
                occlusion: Some(&profiler.occlusion),
                ..Default::default()
            };
            self.encode_pass(res, &mut encoder, pass, &recording);
        }
        profiler.resolve(&mut encoder);
        self.ctx.queue.submit([encoder.finish()]);
        let (ticks, samples) = profiler.read(&self.ctx)?;
        if res.has_shadow_maps() {
            res.shadow_map_drawn();
        }
        let period_ms = self.ctx.queue.get_timestamp_period() as f64 / 1e6;
        let pass_ms: Vec<(FramePass, f64)> = match ticks {
            Some(ticks) => res
                .plan
                .iter()
                .enumerate()
                .map(|(i, &p)| {
                    (
                        p,
                        ticks[2 * i + 1].saturating_sub(ticks[2 * i]) as f64 * period_ms,
                    )
                })
                .collect(),
            None => Vec::new(),
        };
        let samples_shaded: u64 = res
            .forward_list
            .draws
            .iter()
            .chain(&res.transparent_list.draws)
            .map(|&d| samples[d as usize])
            .sum();
        Ok(FrameStats {
            pass_ms,
            samples_shaded,
            pixels: res.options.width as u64 * res.options.height as u64 * res.options.msaa as u64,
            samples_per_draw: samples,
        })
    }

    /// Reads a scene's output image back (after [`Renderer::render`]).
    pub fn read_output(&self, res: &SceneResources) -> Result<OutputImage, RenderError> {
        let texture = &res.targets.output;
        let bytes_per_pixel = texture.format().block_copy_size(None).unwrap_or(4);
        let data = read_texture_layer(&self.ctx, texture, 0, bytes_per_pixel)?;
        let (width, height) = (texture.width(), texture.height());
        Ok(match texture.format() {
            FLOAT_FORMAT => OutputImage::Float {
                width,
                height,
                rgba: bytemuck::cast_slice(&data).to_vec(),
            },
            _ => OutputImage::Srgb8 {
                width,
                height,
                rgba: data,
            },
        })
    }
}

/// The scene's first enabled Screen Space Ambient Occlusion feature, with its settings.
fn ssao_feature(
    scene: &penumbra_scene::Scene,
) -> Option<(
    &penumbra_scene::RenderFeature,
    &penumbra_scene::SsaoSettings,
)> {
    scene
        .render_features
        .iter()
        .find_map(|f| f.ssao().map(|s| (f, s)))
}

fn min_shadow_layers(ctx: &GpuContext) -> u32 {
    if ctx.info.backend == wgpu::Backend::Gl {
        2
    } else {
        1
    }
}

impl Drop for Renderer {
    /// Keeps what the driver compiled for the next run (adapters with a pipeline cache).
    fn drop(&mut self) {
        if let Some(driver) = &self.pipelines.driver {
            if !self.pipelines.pipelines.is_empty() {
                driver.save();
            }
        }
    }
}

/// The main light's shadow-map format for a scene (`shadows.depth_format`).
pub fn shadow_depth_format(scene: &penumbra_scene::Scene) -> wgpu::TextureFormat {
    match scene.shadows.depth_format {
        penumbra_scene::ShadowDepthFormat::Depth16 => wgpu::TextureFormat::Depth16Unorm,
        penumbra_scene::ShadowDepthFormat::Depth32Float => wgpu::TextureFormat::Depth32Float,
    }
}

fn create_shadow_map(ctx: &GpuContext, scene: &penumbra_scene::Scene) -> ShadowMap {
    let cascade_count = scene.shadows.cascade_count.clamp(1, MAX_CASCADES as u32);
    let texture = ctx.device.create_texture(&wgpu::TextureDescriptor {
        label: Some("main light shadow map"),
        size: wgpu::Extent3d {
            width: scene.shadows.resolution,
            height: scene.shadows.resolution,
            depth_or_array_layers: cascade_count.max(min_shadow_layers(ctx)),
        },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format: shadow_depth_format(scene),
        usage: wgpu::TextureUsages::RENDER_ATTACHMENT
            | wgpu::TextureUsages::TEXTURE_BINDING
            | wgpu::TextureUsages::COPY_SRC,
        view_formats: &[],
    });
    let layer_views = (0..cascade_count)
        .map(|layer| {
            texture.create_view(&wgpu::TextureViewDescriptor {
                label: Some(&format!("shadow cascade {layer}")),
                dimension: Some(wgpu::TextureViewDimension::D2),
                base_array_layer: layer,
                array_layer_count: Some(1),
                ..Default::default()
            })
        })
        .collect();
    ShadowMap {
        texture,
        layer_views,
    }
}

fn create_targets(
    device: &wgpu::Device,
    options: &RenderOptions,
    scene_format: wgpu::TextureFormat,
    depth_format: wgpu::TextureFormat,
    hdr: bool,
) -> Targets {
    let size = wgpu::Extent3d {
        width: options.width,
        height: options.height,
        depth_or_array_layers: 1,
    };
    let make = |label: &str, format, samples, usage| {
        device.create_texture(&wgpu::TextureDescriptor {
            label: Some(label),
            size,
            mip_level_count: 1,
            sample_count: samples,
            dimension: wgpu::TextureDimension::D2,
            format,
            usage,
            view_formats: &[],
        })
    };
    let attach = wgpu::TextureUsages::RENDER_ATTACHMENT;
    let readable = attach | wgpu::TextureUsages::COPY_SRC | wgpu::TextureUsages::TEXTURE_BINDING;
    let tonemapped = options.output == OutputKind::Png && hdr;
    // The single-sampled scene colour: read back directly, or tonemapped into the LDR output.
    let scene_color = make("scene colour", scene_format, 1, readable);
    let (color, resolve) = if options.msaa > 1 {
        let msaa = make("scene colour (MSAA)", scene_format, options.msaa, attach);
        (
            msaa.create_view(&Default::default()),
            Some(scene_color.create_view(&Default::default())),
        )
    } else {
        (scene_color.create_view(&Default::default()), None)
    };
    // Readable for frame captures: copied directly, or (multisampled) loaded by a shader.
    let depth = make(
        "camera depth",
        depth_format,
        options.msaa,
        attach | wgpu::TextureUsages::COPY_SRC | wgpu::TextureUsages::TEXTURE_BINDING,
    );
    let output = if tonemapped {
        make("tonemapped output", LDR_FORMAT, 1, readable)
    } else {
        scene_color.clone()
    };
    let output_view = output.create_view(&Default::default());
    Targets {
        color,
        resolve,
        depth: depth.create_view(&Default::default()),
        depth_texture: depth,
        scene_color,
        output,
        output_view,
        scene_format,
        depth_format,
        depth_has_stencil: depth_format.has_stencil_aspect(),
    }
}

/// The passes of a frame, each at its URP event: a caster pass per cascade and one per
/// additional-light shadow slice (`BeforeRenderingShadows`), the opaque forward pass
/// (`BeforeRenderingOpaques`), the skybox when the environment is drawn
/// (`BeforeRenderingSkybox`), the camera
/// texture copies the later draws read (`AfterRenderingSkybox`), the transparent pass when a
/// draw is in a transparent queue (`BeforeRenderingTransparents`), tonemapping for an HDR PNG
/// (`BeforeRenderingPostProcessing`); each render feature runs after the passes of lower
/// events and before those of its own, features at one event in file order.
// One flag or count per optional pass: a struct would only rename them.
#[allow(clippy::too_many_arguments)]
fn frame_plan(
    cascades: usize,
    shadow_slices: usize,
    draws: &[Draw],
    features: &[FeatureDraws],
    full_screen: &[passes::full_screen::FullScreenDraw],
    camera: crate::camera_textures::CameraTextureUse,
    ssao_passes: u32,
    skybox: bool,
    bloom: bool,
    tonemap: bool,
) -> Vec<FramePass> {
    use penumbra_scene::RenderPassEvent as E;
    let mut own: Vec<(E, FramePass)> = (0..cascades as u32)
        .map(|i| (E::BeforeRenderingShadows, FramePass::ShadowCascade(i)))
        .chain(
            (0..shadow_slices as u32)
                .map(|i| (E::BeforeRenderingShadows, FramePass::AdditionalShadow(i))),
        )
        .collect();
    if camera.normals {
        // URP enqueues its DepthNormals prepass at BeforeRenderingPrePasses.
        own.push((E::BeforeRenderingPrePasses, FramePass::DepthNormals));
    }
    if ssao_passes > 0 && camera.normals {
        // URP's SSAO pass and its blurs: after the prepasses, before the opaques that read it.
        own.extend((0..ssao_passes).map(|i| (E::AfterRenderingPrePasses, FramePass::Ssao(i))));
    }
    own.push((E::BeforeRenderingOpaques, FramePass::Forward));
    if skybox {
        // URP's DrawSkyboxPass runs at BeforeRenderingSkybox, after the features there.
        own.push((E::BeforeRenderingSkybox, FramePass::Skybox));
    }
    if camera.depth {
        own.push((E::AfterRenderingSkybox, FramePass::CopyDepth));
    }
    if camera.opaque {
        own.push((E::AfterRenderingSkybox, FramePass::CopyColor));
    }
    if draws
        .iter()
        .any(|d| d.forward.is_some() && d.queue.is_transparent())
    {
        own.push((E::BeforeRenderingTransparents, FramePass::Transparent));
    }
    if bloom {
        own.push((E::BeforeRenderingPostProcessing, FramePass::Bloom));
    }
    if tonemap {
        own.push((E::BeforeRenderingPostProcessing, FramePass::Tonemap));
    }
    // (event, features before Penumbra's own passes, file order)
    let mut ordered: Vec<(E, u8, usize, FramePass)> = own
        .into_iter()
        .enumerate()
        .map(|(i, (event, pass))| (event, 1, i, pass))
        .collect();
    ordered.extend(
        features
            .iter()
            .enumerate()
            .map(|(i, f)| (f.event, 0, f.order, FramePass::RenderObjects(i as u32))),
    );
    ordered.extend(
        full_screen
            .iter()
            .enumerate()
            .map(|(i, f)| (f.event, 0, f.order, FramePass::FullScreen(i as u32))),
    );
    ordered.sort_by_key(|&(event, kind, order, _)| (event, kind, order));
    ordered.into_iter().map(|(_, _, _, pass)| pass).collect()
}

/// The plan's first pass into the camera colour and depth, which clears them.
fn first_camera_pass(plan: &[FramePass]) -> Option<FramePass> {
    plan.iter().copied().find(|p| {
        matches!(
            p,
            FramePass::Forward
                | FramePass::Transparent
                | FramePass::RenderObjects(_)
                | FramePass::FullScreen(_)
        )
    })
}
