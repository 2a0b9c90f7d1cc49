//! The scene renderer: GPU resources for one scene, the frame's passes, and readback.
//!
//! Everything that does not change from frame to frame (meshes, materials, pipelines, bind
//! groups, targets) is built once in [`SceneRenderer::new`]; a frame only rewrites the frame
//! uniforms, culls casters per cascade into preallocated lists and records the passes.

use std::collections::{BTreeSet, HashMap};
use std::path::Path;
use std::sync::Arc;

use bytemuck::Zeroable;
use glam::{Mat4, Vec3};
use penumbra_scene::{
    load_gltf, Aabb, GltfSelection, MeshData, MeshRef, Scene, ShaderRef, ShadowFilter, Tonemapping,
};
use penumbra_shader::{LightMode, MaterialLayout, ShaderAsset, VariantKey};

use crate::cascades::{caster_reaches_cascade, fit_cascades, Cascade};
use crate::device::GpuContext;
use crate::error::RenderError;
use crate::material::{
    material_bind_group_layout, GpuMaterial, Material, MaterialValue, TextureSource,
};
use crate::mesh::GpuMesh;
use crate::pipeline::{PipelineCache, PipelineKey, TargetFormats};
use crate::texture::TextureCache;
use crate::uniforms::{align_to, FrameUniforms, ObjectUniforms, MAX_CASCADES};

/// The depth format of the camera and shadow maps (reversed Z: clear to 0, `GreaterEqual`).
pub const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;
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

/// A debug visualisation replacing the lit result.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DebugView {
    /// Normal rendering.
    None,
    /// Tint each pixel by the shadow cascade that covers it.
    Cascades,
}

/// How to render a scene.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RenderOptions {
    /// Output width.
    pub width: u32,
    /// Output height.
    pub height: u32,
    /// MSAA samples (1 or 4).
    pub msaa: u32,
    /// Output kind.
    pub output: OutputKind,
    /// Debug view.
    pub debug_view: DebugView,
}

impl RenderOptions {
    /// Options from a scene's settings.
    pub fn from_scene(scene: &Scene, output: OutputKind) -> RenderOptions {
        RenderOptions {
            width: scene.settings.width,
            height: scene.settings.height,
            msaa: scene.settings.msaa,
            output,
            debug_view: DebugView::None,
        }
    }
}

/// A loaded shader with its material layout.
pub struct ShaderEntry {
    /// The asset.
    pub asset: Arc<ShaderAsset>,
    /// Keywords a new material of this shader starts with.
    pub default_keywords: Vec<String>,
    /// Its material bindings.
    pub layout: MaterialLayout,
    /// Group 0-2 pipeline layout.
    pub pipeline_layout: wgpu::PipelineLayout,
    bind_group_layout: wgpu::BindGroupLayout,
}

/// One draw: an object's mesh with a material.
pub struct Draw {
    /// Object name (glTF primitives add `/mesh/index`).
    pub name: String,
    /// Index into `meshes`.
    pub mesh: usize,
    /// Index into `materials`.
    pub material: usize,
    /// Forward pipeline (ForwardLit or Unlit pass), if the shader has one.
    pub forward: Option<(usize, usize)>,
    /// ShadowCaster pipeline, if the object casts and its shader has the pass.
    pub caster: Option<(usize, usize)>,
    /// Dynamic offset of the object's uniforms.
    pub object_offset: u32,
    /// World-space bounding sphere centre.
    pub center: Vec3,
    /// World-space bounding sphere radius.
    pub radius: f32,
}

/// A scene material with its GPU side.
pub struct MaterialEntry {
    /// The material.
    pub material: Material,
    /// Index into `shaders`.
    pub shader: usize,
    /// Bind group.
    pub gpu: GpuMaterial,
}

pub(crate) struct Targets {
    /// The single-sampled scene colour (the MSAA resolve target when MSAA is on).
    pub(crate) scene_color: wgpu::Texture,
    /// The camera depth texture (multisampled with MSAA).
    pub(crate) depth_texture: wgpu::Texture,
    /// Where the forward pass renders (multisampled when MSAA is on).
    color: wgpu::TextureView,
    /// MSAA resolve target (single-sampled scene colour) when MSAA is on.
    resolve: Option<wgpu::TextureView>,
    depth: wgpu::TextureView,
    /// The image read back: the scene colour, or the tonemapped LDR image.
    pub(crate) output: wgpu::Texture,
    output_view: wgpu::TextureView,
    pub(crate) scene_format: wgpu::TextureFormat,
}

struct ShadowMap {
    texture: wgpu::Texture,
    layer_views: Vec<wgpu::TextureView>,
}

struct Tonemap {
    pipeline: wgpu::RenderPipeline,
    bind_group: wgpu::BindGroup,
}

/// All GPU state for rendering one scene, reused across frames.
pub struct SceneRenderer {
    /// The scene being rendered.
    pub scene: Scene,
    /// Options it was prepared with.
    pub options: RenderOptions,
    /// Loaded shaders.
    pub shaders: Vec<ShaderEntry>,
    /// Materials.
    pub materials: Vec<MaterialEntry>,
    /// Meshes.
    pub meshes: Vec<GpuMesh>,
    /// Draws in scene order.
    pub draws: Vec<Draw>,
    /// Pipelines.
    pub pipelines: PipelineCache,
    /// Keywords the pipeline enables from the scene (shadow state).
    pub pipeline_keywords: BTreeSet<String>,
    /// The current frame's cascades.
    pub cascades: Vec<Cascade>,
    /// Per cascade, the draws that reach it (rebuilt each frame without reallocating).
    pub cascade_draws: Vec<Vec<u32>>,
    /// Forward draw order, front to back.
    pub forward_order: Vec<u32>,
    frame_buffer: wgpu::Buffer,
    frame_slot: u64,
    frame_bind_group: wgpu::BindGroup,
    caster_frame_bind_group: wgpu::BindGroup,
    object_bind_group: wgpu::BindGroup,
    pub(crate) targets: Targets,
    shadow_map: Option<ShadowMap>,
    tonemap: Option<Tonemap>,
    frame_uniforms: Vec<FrameUniforms>,
    time: f32,
    passes: Vec<FramePass>,
    profiler: Option<Profiler>,
    /// Without unclipped depth (DEPTH_CLIP_CONTROL) casters are clamped onto the near plane per
    /// vertex instead.
    clamp_casters_in_vertex: bool,
}

/// The pipeline's shadow keywords for a scene, as URP sets them: `_MAIN_LIGHT_SHADOWS` with one
/// cascade or `_MAIN_LIGHT_SHADOWS_CASCADE` with more (one exclusive set), `_SHADOWS_SOFT` when the
/// filter is soft. None when the main light casts no shadows.
pub fn pipeline_keywords(scene: &Scene) -> BTreeSet<String> {
    let mut keywords = BTreeSet::new();
    if scene.main_light.shadows {
        keywords.insert(
            if scene.shadows.cascade_count <= 1 {
                "_MAIN_LIGHT_SHADOWS"
            } else {
                "_MAIN_LIGHT_SHADOWS_CASCADE"
            }
            .to_string(),
        );
        if scene.shadows.filter != ShadowFilter::Hard {
            keywords.insert("_SHADOWS_SOFT".to_string());
        }
    }
    keywords
}

/// Defines the pipeline sets on every variant from the scene and view: the soft shadow quality
/// (`SOFT_SHADOW_QUALITY_LOW`, `_MEDIUM`, `_HIGH`) and `DEBUG_VIEW_CASCADES`. They are defines, not
/// uniforms branched on, because lavapipe recompiles a shader whose control flow depends on a
/// uniform alone on every draw (docs/benchmarks.md); and not keywords, so materials' variant
/// keys stay URP's.
pub fn pipeline_defines(scene: &Scene, debug_view: DebugView) -> Vec<&'static str> {
    let mut defines = Vec::new();
    match scene.shadows.filter {
        ShadowFilter::Hard => {}
        ShadowFilter::Low => defines.push("SOFT_SHADOW_QUALITY_LOW"),
        ShadowFilter::Medium => defines.push("SOFT_SHADOW_QUALITY_MEDIUM"),
        ShadowFilter::High => defines.push("SOFT_SHADOW_QUALITY_HIGH"),
    }
    if debug_view == DebugView::Cascades {
        defines.push("DEBUG_VIEW_CASCADES");
    }
    defines
}

/// The soft filter's reach in texels, by which URP widens the caster bias.
fn filter_radius_texels(filter: ShadowFilter) -> f32 {
    match filter {
        ShadowFilter::Hard => 1.0,
        ShadowFilter::Low => 2.0,
        ShadowFilter::Medium => 2.5,
        ShadowFilter::High => 3.5,
    }
}

/// A shader ready for materials: the asset and the keywords a new material starts with
/// (a graph's boolean keywords whose default is on; none for `.shader.toml` shaders).
#[derive(Debug, Clone)]
pub struct LoadedShader {
    /// The asset.
    pub asset: Arc<ShaderAsset>,
    /// Keywords enabled on a new material.
    pub default_keywords: Vec<String>,
}

/// Loads a shader reference: a built-in name, a `.shader.toml` file, or a `.graph.json` shader
/// graph (compiled to the same kind of asset).
pub fn load_shader(reference: &ShaderRef) -> Result<LoadedShader, RenderError> {
    match reference {
        ShaderRef::Builtin(name) => Ok(LoadedShader {
            asset: Arc::new(ShaderAsset::builtin(name)?),
            default_keywords: Vec::new(),
        }),
        ShaderRef::File(path) => Ok(LoadedShader {
            asset: Arc::new(ShaderAsset::load(path)?),
            default_keywords: Vec::new(),
        }),
        ShaderRef::Graph(path) => {
            let compiled = penumbra_graph::compile_file(path)
                .map_err(|e| RenderError::Invalid(e.to_string()))?;
            Ok(LoadedShader {
                asset: Arc::new(compiled.asset),
                default_keywords: compiled.default_keywords,
            })
        }
    }
}

fn world_sphere(bounds: &Aabb, transform: &Mat4) -> (Vec3, f32) {
    let center = transform.transform_point3((bounds.min + bounds.max) * 0.5);
    let half = (bounds.max - bounds.min) * 0.5;
    // The transformed box's half-diagonal bounds the transformed mesh.
    let axes = [
        transform.x_axis.truncate() * half.x,
        transform.y_axis.truncate() * half.y,
        transform.z_axis.truncate() * half.z,
    ];
    let radius = (axes[0].abs() + axes[1].abs() + axes[2].abs()).length();
    (center, radius)
}

impl SceneRenderer {
    /// Loads every mesh, texture and shader of `scene`, compiles the variants it uses and
    /// builds all pipelines, buffers and bind groups.
    pub fn new(
        ctx: &GpuContext,
        scene: Scene,
        options: RenderOptions,
    ) -> Result<SceneRenderer, RenderError> {
        SceneRenderer::with_shaders(ctx, scene, options, &[])
    }

    /// As [`SceneRenderer::new`], with shaders made in memory (graph previews): a material whose
    /// `shader` names one of `injected` uses it instead of a built-in shader.
    pub fn with_shaders(
        ctx: &GpuContext,
        scene: Scene,
        options: RenderOptions,
        injected: &[(String, LoadedShader)],
    ) -> Result<SceneRenderer, RenderError> {
        let device = &ctx.device;
        let queue = &ctx.queue;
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
        let scene_file = scene
            .source
            .as_ref()
            .map(|p| p.display().to_string())
            .unwrap_or_else(|| "<built-in scene>".into());

        // Group 0: frame uniforms (dynamic offset: forward slot, then one per cascade) and the shadow map.
        let frame_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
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
            ],
        });
        let object_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("object layout"),
            entries: &[wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::VERTEX | wgpu::ShaderStages::FRAGMENT,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Uniform,
                    has_dynamic_offset: true,
                    min_binding_size: wgpu::BufferSize::new(
                        std::mem::size_of::<ObjectUniforms>() as u64
                    ),
                },
                count: None,
            }],
        });

        // Shaders and materials.
        let mut shaders: Vec<ShaderEntry> = Vec::new();
        let mut shader_index: HashMap<String, usize> = HashMap::new();
        let mut shader_for = |reference: &ShaderRef,
                              shaders: &mut Vec<ShaderEntry>|
         -> Result<usize, RenderError> {
            let key = format!("{reference:?}");
            if let Some(&i) = shader_index.get(&key) {
                return Ok(i);
            }
            let loaded = match reference {
                ShaderRef::Builtin(name) => match injected.iter().find(|(n, _)| n == name) {
                    Some((_, shader)) => shader.clone(),
                    None => load_shader(reference)?,
                },
                _ => load_shader(reference)?,
            };
            let asset = loaded.asset;
            let layout = MaterialLayout::of(&asset);
            let bind_group_layout = material_bind_group_layout(device, &layout);
            let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                label: Some(&asset.name),
                bind_group_layouts: &[
                    Some(&frame_layout),
                    Some(&object_layout),
                    Some(&bind_group_layout),
                ],
                immediate_size: 0,
            });
            shaders.push(ShaderEntry {
                asset,
                default_keywords: loaded.default_keywords,
                layout,
                pipeline_layout,
                bind_group_layout,
            });
            shader_index.insert(key, shaders.len() - 1);
            Ok(shaders.len() - 1)
        };

        let mut textures = TextureCache::default();
        let mut materials: Vec<MaterialEntry> = Vec::new();
        let mut material_by_name: HashMap<String, usize> = HashMap::new();
        for desc in &scene.materials {
            let shader = shader_for(&desc.shader, &mut shaders)?;
            let material = Material::from_desc(
                desc,
                shaders[shader].asset.clone(),
                &shaders[shader].default_keywords,
                &scene_file,
            )?;
            let gpu = GpuMaterial::new(
                device,
                queue,
                &material,
                &shaders[shader].layout,
                &shaders[shader].bind_group_layout,
                &mut textures,
            )?;
            material_by_name.insert(desc.name.clone(), materials.len());
            materials.push(MaterialEntry {
                material,
                shader,
                gpu,
            });
        }

        // Meshes and draws.
        let mut meshes: Vec<GpuMesh> = Vec::new();
        let mut mesh_index: HashMap<String, usize> = HashMap::new();
        struct PendingDraw {
            name: String,
            mesh: usize,
            material: usize,
            transform: Mat4,
            cast: bool,
            receive: bool,
        }
        let mut pending: Vec<PendingDraw> = Vec::new();
        for object in &scene.objects {
            let object_transform = Mat4::from_scale_rotation_translation(
                object.scale,
                object.rotation,
                object.position,
            );
            let scene_material = match &object.material {
                Some(name) => Some(*material_by_name.get(name).ok_or_else(|| {
                    let names: Vec<&str> = scene.materials.iter().map(|m| m.name.as_str()).collect();
                    RenderError::Invalid(format!(
                        "{scene_file}:{}: object `{}` uses material `{name}`, which the scene does not define; defined materials: {}",
                        object.line,
                        object.name,
                        names.join(", ")
                    ))
                })?),
                None => None,
            };
            match &object.mesh {
                MeshRef::Builtin(builtin) => {
                    let key = format!("{builtin:?}");
                    let mesh = match mesh_index.get(&key) {
                        Some(&i) => i,
                        None => {
                            meshes.push(GpuMesh::upload(
                                device,
                                &format!("{builtin:?}").to_lowercase(),
                                &MeshData::builtin(*builtin),
                            ));
                            mesh_index.insert(key, meshes.len() - 1);
                            meshes.len() - 1
                        }
                    };
                    let material = match scene_material {
                        Some(m) => m,
                        None => default_material(
                            &mut materials,
                            &mut shaders,
                            &mut shader_for,
                            device,
                            queue,
                            &mut textures,
                        )?,
                    };
                    pending.push(PendingDraw {
                        name: object.name.clone(),
                        mesh,
                        material,
                        transform: object_transform,
                        cast: object.cast_shadows,
                        receive: object.receive_shadows,
                    });
                }
                MeshRef::Gltf { path, node, mesh } => {
                    let selection = GltfSelection {
                        node: node.clone(),
                        mesh: mesh.clone(),
                    };
                    for primitive in load_gltf(path, &selection)? {
                        let label = format!(
                            "{}:{}",
                            path.file_name().and_then(|f| f.to_str()).unwrap_or("gltf"),
                            primitive.name
                        );
                        meshes.push(GpuMesh::upload(device, &label, &primitive.mesh));
                        let mesh_slot = meshes.len() - 1;
                        let material = match scene_material {
                            Some(m) => m,
                            None => {
                                let shader =
                                    shader_for(&ShaderRef::Builtin("lit".into()), &mut shaders)?;
                                let mut material = Material::new(
                                    &format!("{} (glTF)", primitive.name),
                                    shaders[shader].asset.clone(),
                                );
                                let f = primitive.material.base_color_factor;
                                let _ =
                                    material.set("_ColorTint", MaterialValue::Vector(f.to_array()));
                                if let Some(image) = &primitive.material.base_color_texture {
                                    let _ = material.set(
                                        "_ColorMap",
                                        MaterialValue::Texture(TextureSource::Image(Arc::new(
                                            image.clone(),
                                        ))),
                                    );
                                }
                                let gpu = GpuMaterial::new(
                                    device,
                                    queue,
                                    &material,
                                    &shaders[shader].layout,
                                    &shaders[shader].bind_group_layout,
                                    &mut textures,
                                )?;
                                materials.push(MaterialEntry {
                                    material,
                                    shader,
                                    gpu,
                                });
                                materials.len() - 1
                            }
                        };
                        pending.push(PendingDraw {
                            name: format!("{}/{}", object.name, primitive.name),
                            mesh: mesh_slot,
                            material,
                            transform: object_transform * primitive.transform,
                            cast: object.cast_shadows,
                            receive: object.receive_shadows,
                        });
                    }
                }
            }
        }

        // Per-object uniforms: one buffer, one aligned slot per draw.
        let object_alignment = device.limits().min_uniform_buffer_offset_alignment as u64;
        let object_stride = align_to(
            std::mem::size_of::<ObjectUniforms>() as u64,
            object_alignment,
        );
        let object_count = pending.len().max(1) as u64;
        let mut object_bytes = vec![0u8; (object_stride * object_count) as usize];
        for (i, draw) in pending.iter().enumerate() {
            let uniforms = ObjectUniforms {
                object_to_world: draw.transform.to_cols_array_2d(),
                world_to_object: draw.transform.inverse().to_cols_array_2d(),
                params: [if draw.receive { 1.0 } else { 0.0 }, 0.0, 0.0, 0.0],
            };
            let start = i * object_stride as usize;
            object_bytes[start..start + std::mem::size_of::<ObjectUniforms>()]
                .copy_from_slice(bytemuck::bytes_of(&uniforms));
        }
        let object_buffer = wgpu::util::DeviceExt::create_buffer_init(
            device,
            &wgpu::util::BufferInitDescriptor {
                label: Some("object uniforms"),
                contents: &object_bytes,
                usage: wgpu::BufferUsages::UNIFORM,
            },
        );
        let object_bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("object uniforms"),
            layout: &object_layout,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                    buffer: &object_buffer,
                    offset: 0,
                    size: wgpu::BufferSize::new(std::mem::size_of::<ObjectUniforms>() as u64),
                }),
            }],
        });

        // Targets.
        let scene_format = match options.output {
            OutputKind::Exr => FLOAT_FORMAT,
            OutputKind::Png if scene.settings.hdr => HDR_FORMAT,
            OutputKind::Png => LDR_FORMAT,
        };
        if options.msaa > 1 {
            let flags = ctx.adapter.get_texture_format_features(scene_format).flags;
            if !flags.sample_count_supported(options.msaa)
                || !flags.contains(wgpu::TextureFormatFeatureFlags::MULTISAMPLE_RESOLVE)
            {
                return Err(RenderError::Invalid(format!(
                    "the adapter {} cannot render {scene_format:?} with {}x MSAA (needed for this output); render with --msaa 1{}",
                    ctx.adapter_description(),
                    options.msaa,
                    if options.output == OutputKind::Exr { " or write a PNG" } else { "" }
                )));
            }
        }
        let targets = create_targets(device, &options, scene_format, scene.settings.hdr);

        // Shadow map.
        let shadows_on = scene.main_light.shadows;
        let cascade_count = scene.shadows.cascade_count.clamp(1, MAX_CASCADES as u32);
        // GL infers a view's dimension from the layer count, so array textures there need at
        // least two layers to be sampled as arrays.
        let min_layers = if ctx.info.backend == wgpu::Backend::Gl {
            2
        } else {
            1
        };
        let shadow_map = shadows_on.then(|| {
            let texture = device.create_texture(&wgpu::TextureDescriptor {
                label: Some("main light shadow map"),
                size: wgpu::Extent3d {
                    width: scene.shadows.resolution,
                    height: scene.shadows.resolution,
                    depth_or_array_layers: cascade_count.max(min_layers),
                },
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format: DEPTH_FORMAT,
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
        });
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
            .as_ref()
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

        let frame_alignment = device.limits().min_uniform_buffer_offset_alignment as u64;
        let frame_slot = align_to(std::mem::size_of::<FrameUniforms>() as u64, frame_alignment);
        let frame_buffer = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("frame uniforms"),
            size: frame_slot * (1 + MAX_CASCADES as u64),
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let frame_group = |view: &wgpu::TextureView, label: &str| {
            device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some(label),
                layout: &frame_layout,
                entries: &[
                    wgpu::BindGroupEntry {
                        binding: 0,
                        resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                            buffer: &frame_buffer,
                            offset: 0,
                            size: wgpu::BufferSize::new(std::mem::size_of::<FrameUniforms>() as u64),
                        }),
                    },
                    wgpu::BindGroupEntry { binding: 1, resource: wgpu::BindingResource::TextureView(view) },
                    wgpu::BindGroupEntry { binding: 2, resource: wgpu::BindingResource::Sampler(&shadow_sampler) },
                ],
            })
        };
        let frame_bind_group = frame_group(&shadow_view, "frame (forward)");
        let caster_frame_bind_group = frame_group(&dummy_view, "frame (shadow caster)");

        // Pipelines: every variant the scene uses is compiled now, not mid-frame.
        let keywords = pipeline_keywords(&scene);
        let mut pipelines = PipelineCache::new(pipeline_defines(&scene, options.debug_view))?;
        let forward_targets = TargetFormats {
            color: Some(targets.scene_format),
            depth: DEPTH_FORMAT,
            samples: options.msaa,
            unclipped_depth: false,
        };
        let caster_targets = TargetFormats {
            color: None,
            depth: DEPTH_FORMAT,
            samples: 1,
            unclipped_depth: ctx.unclipped_depth,
        };
        let mut draws = Vec::with_capacity(pending.len());
        for (i, p) in pending.iter().enumerate() {
            let entry = &materials[p.material];
            let shader = &shaders[entry.shader];
            let mut enabled: BTreeSet<String> = entry.material.keywords().clone();
            enabled.extend(keywords.iter().cloned());
            let mut pipeline_for = |mode: LightMode,
                                    targets: TargetFormats|
             -> Result<Option<(usize, usize)>, RenderError> {
                let Some(pass) = shader
                    .asset
                    .passes
                    .iter()
                    .position(|pass| pass.light_mode == mode)
                else {
                    return Ok(None);
                };
                let variant: VariantKey = shader.asset.passes[pass].select_variant(&enabled);
                let key = PipelineKey {
                    shader: entry.shader,
                    pass,
                    variant,
                    targets,
                };
                Ok(Some((
                    pass,
                    pipelines.get_or_create(device, &shader.asset, &shader.pipeline_layout, key)?,
                )))
            };
            let forward = match pipeline_for(LightMode::ForwardLit, forward_targets)? {
                Some(f) => Some(f),
                None => pipeline_for(LightMode::Unlit, forward_targets)?,
            };
            let caster = if p.cast && shadows_on {
                pipeline_for(LightMode::ShadowCaster, caster_targets)?
            } else {
                None
            };
            let (center, radius) = world_sphere(&meshes[p.mesh].bounds, &p.transform);
            draws.push(Draw {
                name: p.name.clone(),
                mesh: p.mesh,
                material: p.material,
                forward,
                caster,
                object_offset: (i as u64 * object_stride) as u32,
                center,
                radius,
            });
        }

        let tonemap = (options.output == OutputKind::Png && scene.settings.hdr).then(|| {
            create_tonemap(
                device,
                targets.resolve.as_ref().unwrap_or(&targets.color),
                scene.settings.tonemapping,
            )
        });

        let draw_count = draws.len();
        let mut passes: Vec<FramePass> = match &shadow_map {
            Some(map) => (0..map.layer_views.len() as u32)
                .map(FramePass::ShadowCascade)
                .collect(),
            None => Vec::new(),
        };
        passes.push(FramePass::Forward);
        if tonemap.is_some() {
            passes.push(FramePass::Tonemap);
        }
        Ok(SceneRenderer {
            scene,
            options,
            shaders,
            materials,
            meshes,
            draws,
            pipelines,
            pipeline_keywords: keywords,
            cascades: Vec::with_capacity(MAX_CASCADES),
            cascade_draws: (0..MAX_CASCADES)
                .map(|_| Vec::with_capacity(draw_count))
                .collect(),
            forward_order: Vec::with_capacity(draw_count),
            frame_buffer,
            frame_slot,
            frame_bind_group,
            caster_frame_bind_group,
            object_bind_group,
            targets,
            shadow_map,
            tonemap,
            frame_uniforms: vec![FrameUniforms::zeroed(); 1 + MAX_CASCADES],
            time: 0.0,
            passes,
            profiler: None,
            clamp_casters_in_vertex: !ctx.unclipped_depth,
        })
    }

    /// Sets the time the frame's `time` uniform reports, in seconds.
    pub fn set_time(&mut self, seconds: f32) {
        self.time = seconds;
    }

    /// The shadow map texture (one layer per cascade), when the main light casts shadows.
    pub fn shadow_map(&self) -> Option<&wgpu::Texture> {
        self.shadow_map.as_ref().map(|s| &s.texture)
    }

    /// Recomputes the frame's uniforms, cascades, caster lists and draw order.
    pub(crate) fn prepare_frame(&mut self, queue: &wgpu::Queue) {
        let scene = &self.scene;
        let aspect = self.options.width as f32 / self.options.height as f32;
        let view = scene.camera.view_matrix();
        let projection = scene.camera.projection_matrix(aspect);
        let view_projection = projection * view;
        let light = &scene.main_light;
        let towards_light = -light.direction.normalize();
        let color = light.color * light.intensity;
        let v4 = |v: Vec3| [v.x, v.y, v.z, 0.0];
        let shadows_on = light.shadows && self.shadow_map.is_some();

        self.cascades.clear();
        if shadows_on {
            self.cascades.extend(fit_cascades(
                &scene.camera,
                aspect,
                light.direction,
                &scene.shadows,
                light.shadow_near_plane,
            ));
        }
        let resolution = scene.shadows.resolution as f32;
        let mut forward = FrameUniforms {
            view: view.to_cols_array_2d(),
            projection: projection.to_cols_array_2d(),
            view_projection: view_projection.to_cols_array_2d(),
            camera_position_ws: v4(scene.camera.position),
            main_light_direction: v4(towards_light),
            main_light_color: [color.x, color.y, color.z, 0.0],
            ambient_sky: v4(scene.ambient.sky),
            ambient_equator: v4(scene.ambient.equator),
            ambient_ground: v4(scene.ambient.ground),
            time: [self.time, self.time.sin(), self.time.cos(), 0.0],
            screen_size: [
                self.options.width as f32,
                self.options.height as f32,
                1.0 / self.options.width as f32,
                1.0 / self.options.height as f32,
            ],
            shadow_light_direction: v4(towards_light),
            ..FrameUniforms::zeroed()
        };
        if shadows_on {
            let quality = match scene.shadows.filter {
                ShadowFilter::Hard => 0.0,
                ShadowFilter::Low => 1.0,
                ShadowFilter::Medium => 2.0,
                ShadowFilter::High => 3.0,
            };
            for (i, c) in self.cascades.iter().enumerate() {
                forward.world_to_shadow[i] = c.world_to_shadow.to_cols_array_2d();
                forward.cascade_spheres[i] = [
                    c.center.x,
                    c.center.y,
                    c.center.z,
                    c.selection_radius * c.selection_radius,
                ];
            }
            // URP's fade: saturate(d² * scale + bias), reaching 1 at the shadow distance.
            let max_distance = scene.shadows.distance.min(scene.camera.near_far().1);
            let max_sq = max_distance * max_distance;
            let fade_start = max_distance * (1.0 - scene.shadows.fade.clamp(0.0, 1.0));
            let fade_start_sq = fade_start * fade_start;
            let fade_scale = if max_sq > fade_start_sq {
                1.0 / (max_sq - fade_start_sq)
            } else {
                0.0
            };
            let fade_bias = if max_sq > fade_start_sq {
                -fade_start_sq * fade_scale
            } else {
                -1.0
            };
            forward.shadow_params = [
                light.shadow_strength,
                quality,
                self.cascades.len() as f32,
                1.0 / resolution,
            ];
            forward.shadow_fade = [fade_scale, fade_bias, scene.shadows.blend, resolution];
        }
        forward.debug = [
            if self.options.debug_view == DebugView::Cascades {
                1.0
            } else {
                0.0
            },
            0.0,
            0.0,
            0.0,
        ];
        self.frame_uniforms[0] = forward;

        // Caster slots: the cascade's light view-projection and its biases in world units.
        let kernel = if scene.shadows.filter == ShadowFilter::Hard {
            1.0
        } else {
            filter_radius_texels(scene.shadows.filter)
        };
        for (i, c) in self.cascades.iter().enumerate() {
            let mut slot = forward;
            slot.view = c.view.to_cols_array_2d();
            slot.projection = c.projection.to_cols_array_2d();
            slot.view_projection = c.view_projection.to_cols_array_2d();
            slot.shadow_bias = [
                light.depth_bias * c.texel_size * kernel,
                light.normal_bias * c.texel_size * kernel,
                if self.clamp_casters_in_vertex {
                    1.0
                } else {
                    0.0
                },
                0.0,
            ];
            self.frame_uniforms[1 + i] = slot;
        }
        for (slot, uniforms) in self.frame_uniforms.iter().enumerate() {
            queue.write_buffer(
                &self.frame_buffer,
                slot as u64 * self.frame_slot,
                bytemuck::bytes_of(uniforms),
            );
        }

        // Per-cascade caster culling into preallocated lists.
        for (i, list) in self.cascade_draws.iter_mut().enumerate() {
            list.clear();
            if let Some(cascade) = self.cascades.get(i) {
                for (d, draw) in self.draws.iter().enumerate() {
                    if draw.caster.is_some()
                        && caster_reaches_cascade(cascade, draw.center, draw.radius)
                    {
                        list.push(d as u32);
                    }
                }
            }
        }

        // Opaque forward draws front to back, so each pixel is shaded about once.
        let eye = scene.camera.position;
        self.forward_order.clear();
        self.forward_order.extend(
            (0..self.draws.len() as u32).filter(|&d| self.draws[d as usize].forward.is_some()),
        );
        let draws = &self.draws;
        self.forward_order.sort_by(|&a, &b| {
            let da = (draws[a as usize].center.distance(eye) - draws[a as usize].radius).max(0.0);
            let db = (draws[b as usize].center.distance(eye) - draws[b as usize].radius).max(0.0);
            da.total_cmp(&db)
        });
    }

    /// Records and submits one frame.
    pub fn render(&mut self, ctx: &GpuContext) {
        self.prepare_frame(&ctx.queue);
        let mut encoder = ctx
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("frame"),
            });
        for &pass in &self.passes {
            self.encode_pass(&mut encoder, pass, &PassRecording::default());
        }
        ctx.queue.submit([encoder.finish()]);
    }

    /// Records and submits one frame with GPU timestamps around each pass and an occlusion
    /// query around each forward draw, then reads them back.
    pub fn render_with_stats(&mut self, ctx: &GpuContext) -> Result<FrameStats, RenderError> {
        if self.profiler.is_none() {
            self.profiler = Some(Profiler::new(
                ctx,
                self.passes.len() as u32,
                self.draws.len() as u32,
            ));
        }
        self.prepare_frame(&ctx.queue);
        let profiler = self.profiler.as_ref().expect("created above");
        let mut encoder = ctx
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("frame (stats)"),
            });
        for (i, &pass) in self.passes.iter().enumerate() {
            let recording = PassRecording {
                timestamps: profiler.timestamps.as_ref().map(|q| (q, 2 * i as u32)),
                occlusion: Some(&profiler.occlusion),
                ..Default::default()
            };
            self.encode_pass(&mut encoder, pass, &recording);
        }
        profiler.resolve(&mut encoder);
        ctx.queue.submit([encoder.finish()]);
        let (ticks, samples) = profiler.read(ctx)?;
        let period_ms = ctx.queue.get_timestamp_period() as f64 / 1e6;
        let pass_ms: Vec<(FramePass, f64)> = match ticks {
            Some(ticks) => self
                .passes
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
        let samples_shaded: u64 = self
            .forward_order
            .iter()
            .map(|&d| samples[d as usize])
            .sum();
        Ok(FrameStats {
            pass_ms,
            samples_shaded,
            pixels: self.options.width as u64
                * self.options.height as u64
                * self.options.msaa as u64,
            samples_per_draw: samples,
        })
    }

    /// The passes of a frame, in order.
    pub fn frame_passes(&self) -> &[FramePass] {
        &self.passes
    }

    /// Records one pass into `encoder`. Draws beyond `recording.draw_limit` are left out (for
    /// stepping through a frame).
    pub fn encode_pass(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        pass: FramePass,
        recording: &PassRecording,
    ) {
        let timestamp_writes =
            recording
                .timestamps
                .map(|(query_set, index)| wgpu::RenderPassTimestampWrites {
                    query_set,
                    beginning_of_pass_write_index: Some(index),
                    end_of_pass_write_index: Some(index + 1),
                });
        match pass {
            FramePass::ShadowCascade(i) => {
                let Some(shadow_map) = &self.shadow_map else {
                    return;
                };
                let i = i as usize;
                if i == 0 || recording.standalone {
                    encoder.push_debug_group("shadow passes");
                }
                let mut render_pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                    label: Some(SHADOW_PASS_LABELS[i]),
                    color_attachments: &[],
                    depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                        view: &shadow_map.layer_views[i],
                        depth_ops: Some(wgpu::Operations {
                            load: wgpu::LoadOp::Clear(0.0),
                            store: wgpu::StoreOp::Store,
                        }),
                        stencil_ops: None,
                    }),
                    timestamp_writes,
                    ..Default::default()
                });
                render_pass.set_bind_group(
                    0,
                    &self.caster_frame_bind_group,
                    &[((1 + i) as u64 * self.frame_slot) as u32],
                );
                self.draw_list(&mut render_pass, &self.cascade_draws[i], true, recording);
                drop(render_pass);
                if i + 1 == shadow_map.layer_views.len() || recording.standalone {
                    encoder.pop_debug_group();
                }
            }
            FramePass::Forward => {
                encoder.push_debug_group("forward rendering pass");
                let c = self.scene.settings.clear_color;
                let mut render_pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                    label: Some("forward opaque"),
                    color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                        view: &self.targets.color,
                        depth_slice: None,
                        resolve_target: self.targets.resolve.as_ref(),
                        ops: wgpu::Operations {
                            load: wgpu::LoadOp::Clear(wgpu::Color {
                                r: c.x as f64,
                                g: c.y as f64,
                                b: c.z as f64,
                                a: c.w as f64,
                            }),
                            store: wgpu::StoreOp::Store,
                        },
                    })],
                    depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                        view: &self.targets.depth,
                        depth_ops: Some(wgpu::Operations {
                            load: wgpu::LoadOp::Clear(0.0),
                            store: wgpu::StoreOp::Store,
                        }),
                        stencil_ops: None,
                    }),
                    timestamp_writes,
                    occlusion_query_set: recording.occlusion,
                    ..Default::default()
                });
                render_pass.set_bind_group(0, &self.frame_bind_group, &[0]);
                self.draw_list(&mut render_pass, &self.forward_order, false, recording);
                drop(render_pass);
                encoder.pop_debug_group();
            }
            FramePass::Tonemap => {
                let Some(tonemap) = &self.tonemap else { return };
                encoder.push_debug_group("tonemap");
                let mut render_pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                    label: Some("tonemap"),
                    color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                        view: &self.targets.output_view,
                        depth_slice: None,
                        resolve_target: None,
                        ops: wgpu::Operations {
                            load: wgpu::LoadOp::Clear(wgpu::Color::BLACK),
                            store: wgpu::StoreOp::Store,
                        },
                    })],
                    timestamp_writes,
                    ..Default::default()
                });
                if recording.draw_limit != Some(0) {
                    render_pass.set_pipeline(&tonemap.pipeline);
                    render_pass.set_bind_group(0, &tonemap.bind_group, &[]);
                    render_pass.draw(0..3, 0..1);
                }
                drop(render_pass);
                encoder.pop_debug_group();
            }
        }
    }

    fn draw_list<'a>(
        &'a self,
        pass: &mut wgpu::RenderPass<'a>,
        order: &[u32],
        caster: bool,
        recording: &PassRecording,
    ) {
        let mut bound_pipeline = usize::MAX;
        let mut bound_material = usize::MAX;
        let mut bound_mesh = usize::MAX;
        let limit = recording.draw_limit.unwrap_or(usize::MAX);
        for &d in order.iter().take(limit) {
            let draw = &self.draws[d as usize];
            let Some((_, pipeline)) = (if caster { draw.caster } else { draw.forward }) else {
                continue;
            };
            if recording.labels {
                pass.push_debug_group(&draw.name);
            }
            if pipeline != bound_pipeline {
                pass.set_pipeline(&self.pipelines.pipelines[pipeline]);
                bound_pipeline = pipeline;
            }
            if draw.material != bound_material {
                pass.set_bind_group(2, &self.materials[draw.material].gpu.bind_group, &[]);
                bound_material = draw.material;
            }
            let mesh = &self.meshes[draw.mesh];
            if draw.mesh != bound_mesh {
                pass.set_vertex_buffer(0, mesh.vertex_buffer.slice(..));
                pass.set_index_buffer(mesh.index_buffer.slice(..), wgpu::IndexFormat::Uint32);
                bound_mesh = draw.mesh;
            }
            pass.set_bind_group(1, &self.object_bind_group, &[draw.object_offset]);
            let query = recording.occlusion.is_some() && !caster;
            if query {
                pass.begin_occlusion_query(d);
            }
            pass.draw_indexed(0..mesh.index_count, 0, 0..1);
            if query {
                pass.end_occlusion_query();
            }
            if recording.labels {
                pass.pop_debug_group();
            }
        }
    }

    /// Reads the output image back (after [`SceneRenderer::render`]).
    pub fn read_output(&self, ctx: &GpuContext) -> Result<OutputImage, RenderError> {
        let texture = &self.targets.output;
        let bytes_per_pixel = texture.format().block_copy_size(None).unwrap_or(4);
        let data = read_texture_layer(ctx, texture, 0, bytes_per_pixel)?;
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

/// One pass of a frame, in recording order.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FramePass {
    /// The ShadowCaster pass into one cascade's layer of the shadow map.
    ShadowCascade(u32),
    /// The ForwardLit (and Unlit) pass into the camera targets.
    Forward,
    /// Tonemapping of the HDR scene colour into the 8-bit output.
    Tonemap,
}

const SHADOW_PASS_LABELS: [&str; MAX_CASCADES] = [
    "shadow cascade 0",
    "shadow cascade 1",
    "shadow cascade 2",
    "shadow cascade 3",
];

impl FramePass {
    /// The pass's label, as in debug groups and captures.
    pub fn label(self) -> &'static str {
        match self {
            FramePass::ShadowCascade(i) => SHADOW_PASS_LABELS[i as usize],
            FramePass::Forward => "forward opaque",
            FramePass::Tonemap => "tonemap",
        }
    }
}

/// Options for recording one pass.
#[derive(Default)]
pub struct PassRecording<'a> {
    /// Record only this many draws (`None`: all).
    pub draw_limit: Option<usize>,
    /// Write begin/end timestamps at these query indices.
    pub timestamps: Option<(&'a wgpu::QuerySet, u32)>,
    /// Count samples passing the depth test per forward draw (query index = draw index).
    pub occlusion: Option<&'a wgpu::QuerySet>,
    /// Wrap each draw in a debug group named after its object (for GPU debuggers and captures).
    pub labels: bool,
    /// The pass is recorded alone in its encoder, so it opens and closes the debug group it
    /// belongs to ("shadow passes") itself.
    pub standalone: bool,
}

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

    /// Total GPU time of the shadow passes.
    pub fn shadow_ms(&self) -> f64 {
        self.pass_ms
            .iter()
            .filter(|(p, _)| matches!(p, FramePass::ShadowCascade(_)))
            .map(|(_, ms)| ms)
            .sum()
    }

    /// Total GPU time of all passes.
    pub fn total_ms(&self) -> f64 {
        self.pass_ms.iter().map(|(_, ms)| ms).sum()
    }
}

/// Query sets and buffers for [`FrameStats`], created on first use.
struct Profiler {
    timestamps: Option<wgpu::QuerySet>,
    timestamp_count: u32,
    occlusion: wgpu::QuerySet,
    occlusion_count: u32,
    resolve: wgpu::Buffer,
    readback: wgpu::Buffer,
}

impl Profiler {
    fn new(ctx: &GpuContext, passes: u32, draws: u32) -> Profiler {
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

    fn resolve(&self, encoder: &mut wgpu::CommandEncoder) {
        // Occlusion results first (offset 0), timestamps after them (offsets must be 256-aligned).
        encoder.resolve_query_set(&self.occlusion, 0..self.occlusion_count, &self.resolve, 0);
        if let Some(timestamps) = &self.timestamps {
            let offset = align_to(8 * self.occlusion_count as u64, 256);
            encoder.resolve_query_set(timestamps, 0..self.timestamp_count, &self.resolve, offset);
        }
        encoder.copy_buffer_to_buffer(&self.resolve, 0, &self.readback, 0, self.resolve.size());
    }

    fn read(&self, ctx: &GpuContext) -> Result<(Option<Vec<u64>>, Vec<u64>), RenderError> {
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
            aspect: wgpu::TextureAspect::All,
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

#[allow(clippy::too_many_arguments)]
fn default_material(
    materials: &mut Vec<MaterialEntry>,
    shaders: &mut Vec<ShaderEntry>,
    shader_for: &mut impl FnMut(&ShaderRef, &mut Vec<ShaderEntry>) -> Result<usize, RenderError>,
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    textures: &mut TextureCache,
) -> Result<usize, RenderError> {
    if let Some(i) = materials
        .iter()
        .position(|m| m.material.name == "default (lit)")
    {
        return Ok(i);
    }
    let shader = shader_for(&ShaderRef::Builtin("lit".into()), shaders)?;
    let material = Material::new("default (lit)", shaders[shader].asset.clone());
    let gpu = GpuMaterial::new(
        device,
        queue,
        &material,
        &shaders[shader].layout,
        &shaders[shader].bind_group_layout,
        textures,
    )?;
    materials.push(MaterialEntry {
        material,
        shader,
        gpu,
    });
    Ok(materials.len() - 1)
}

fn create_targets(
    device: &wgpu::Device,
    options: &RenderOptions,
    scene_format: wgpu::TextureFormat,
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
        DEPTH_FORMAT,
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
    }
}

const TONEMAP_WGSL: &str = r#"
@group(0) @binding(0) var scene_color: texture_2d<f32>;

const ACES: bool = __ACES__;

@vertex
fn vertex(@builtin(vertex_index) index: u32) -> @builtin(position) vec4<f32> {
    // One triangle covering the screen.
    let uv = vec2<f32>(f32((index << 1u) & 2u), f32(index & 2u));
    return vec4<f32>(uv * 2.0 - 1.0, 0.0, 1.0);
}

// Narkowicz's fit of the ACES filmic curve.
fn aces(x: vec3<f32>) -> vec3<f32> {
    return saturate((x * (2.51 * x + 0.03)) / (x * (2.43 * x + 0.59) + 0.14));
}

@fragment
fn fragment(@builtin(position) position: vec4<f32>) -> @location(0) vec4<f32> {
    let c = textureLoad(scene_color, vec2<i32>(position.xy), 0);
    var rgb = max(c.rgb, vec3<f32>(0.0));
    if ACES {
        rgb = aces(rgb);
    }
    // The sRGB target encodes; values above 1 clamp as in URP with tonemapping off.
    return vec4<f32>(saturate(rgb), saturate(c.a));
}
"#;

/// A pipeline drawing one screen-covering triangle (`vertex` and `fragment` entry points of
/// `module`, no vertex buffers) into one `format` target, for post passes.
pub(crate) fn fullscreen_pipeline(
    device: &wgpu::Device,
    label: &str,
    module: &wgpu::ShaderModule,
    layout: Option<&wgpu::PipelineLayout>,
    format: wgpu::TextureFormat,
) -> wgpu::RenderPipeline {
    device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some(label),
        layout,
        vertex: wgpu::VertexState {
            module,
            entry_point: Some("vertex"),
            compilation_options: Default::default(),
            buffers: &[],
        },
        primitive: Default::default(),
        depth_stencil: None,
        multisample: Default::default(),
        fragment: Some(wgpu::FragmentState {
            module,
            entry_point: Some("fragment"),
            compilation_options: Default::default(),
            targets: &[Some(wgpu::ColorTargetState {
                format,
                blend: None,
                write_mask: wgpu::ColorWrites::ALL,
            })],
        }),
        multiview_mask: None,
        cache: None,
    })
}

fn create_tonemap(
    device: &wgpu::Device,
    scene_color: &wgpu::TextureView,
    mode: Tonemapping,
) -> Tonemap {
    let source = TONEMAP_WGSL.replace(
        "__ACES__",
        if mode == Tonemapping::Aces {
            "true"
        } else {
            "false"
        },
    );
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some("tonemap"),
        source: wgpu::ShaderSource::Wgsl(source.into()),
    });
    let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some("tonemap"),
        entries: &[wgpu::BindGroupLayoutEntry {
            binding: 0,
            visibility: wgpu::ShaderStages::FRAGMENT,
            ty: wgpu::BindingType::Texture {
                sample_type: wgpu::TextureSampleType::Float { filterable: false },
                view_dimension: wgpu::TextureViewDimension::D2,
                multisampled: false,
            },
            count: None,
        }],
    });
    let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: Some("tonemap"),
        bind_group_layouts: &[Some(&layout)],
        immediate_size: 0,
    });
    let pipeline = fullscreen_pipeline(
        device,
        "tonemap",
        &module,
        Some(&pipeline_layout),
        LDR_FORMAT,
    );
    let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("tonemap"),
        layout: &layout,
        entries: &[wgpu::BindGroupEntry {
            binding: 0,
            resource: wgpu::BindingResource::TextureView(scene_color),
        }],
    });
    Tonemap {
        pipeline,
        bind_group,
    }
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
