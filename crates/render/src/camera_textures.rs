//! URP's camera textures: the depth texture (`_CameraDepthTexture`, a copy of the camera depth
//! after the opaques) and the opaque texture (`_CameraOpaqueTexture`, a copy of the colour
//! after the opaques, optionally downsampled). They exist only while a draw of the transparent
//! queue reads them (the Scene Depth and Scene Color nodes, `globals::sample_scene_depth` and
//! `globals::sample_scene_color`), and are bound at group 0 in the transparent pass; every
//! other pass sees 1x1 stand-ins (depth 0, the far plane; colour black), since a target cannot
//! be sampled while it is drawn into.

use penumbra_scene::OpaqueDownsampling;

/// The opaque texture's format: HDR, filterable everywhere (a 32-bit float scene colour is
/// converted on the copy).
pub(crate) const OPAQUE_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba16Float;
/// The depth texture's format: the raw reversed-Z depth, read with `textureLoad`.
pub(crate) const DEPTH_COPY_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::R32Float;
/// The camera normals texture's format (the DepthNormals prepass): xyz the world-space normal,
/// w 1 where covered. Four 16-bit floats rather than an octahedral two-channel encoding: no
/// decode in every reader, about 1e-3 precision per component, and a covered flag for free.
pub(crate) const NORMALS_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba16Float;
/// The DepthNormals prepass's own depth target (single-sampled, so SSAO reads it directly).
pub(crate) const PREPASS_DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;

/// Which camera textures the frame's draws read.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct CameraTextureUse {
    /// The opaque texture (Scene Color).
    pub opaque: bool,
    /// The depth texture (Scene Depth).
    pub depth: bool,
    /// The blit texture (URP Sample Buffer's BlitSource): not a camera texture but a Full
    /// Screen Pass's own copy of the colour, made before the pass that reads it.
    pub blit: bool,
    /// The camera normals texture (Scene Normals, SSAO): the DepthNormals prepass runs.
    pub normals: bool,
}

impl CameraTextureUse {
    /// Whether either is read.
    pub fn any(self) -> bool {
        self.opaque || self.depth || self.normals
    }

    /// Both uses together.
    pub fn union(self, other: CameraTextureUse) -> CameraTextureUse {
        CameraTextureUse {
            opaque: self.opaque || other.opaque,
            depth: self.depth || other.depth,
            blit: self.blit || other.blit,
            normals: self.normals || other.normals,
        }
    }
}

/// The group 0 binding of the opaque texture, its sampler, and the depth texture.
pub(crate) const OPAQUE_BINDING: u32 = 6;
pub(crate) const SAMPLER_BINDING: u32 = 7;
pub(crate) const DEPTH_BINDING: u32 = 8;
/// The group 0 binding of the camera normals texture (`globals::camera_normals_texture`).
pub(crate) const NORMALS_BINDING: u32 = 14;

/// Whether any function of a composed module reads the group 0 global at `binding`.
pub(crate) fn module_reads_frame_binding(module: &naga::Module, binding: u32) -> bool {
    let Some((handle, _)) = module.global_variables.iter().find(|(_, v)| {
        v.binding
            .as_ref()
            .is_some_and(|b| b.group == 0 && b.binding == binding)
    }) else {
        return false;
    };
    let uses = |function: &naga::Function| {
        function
            .expressions
            .iter()
            .any(|(_, e)| matches!(e, naga::Expression::GlobalVariable(g) if *g == handle))
    };
    module.functions.iter().any(|(_, f)| uses(f))
        || module.entry_points.iter().any(|e| uses(&e.function))
}

/// What a composed module reads of the camera textures (group 0, bindings 6, 8 and 14) and the
/// blit texture (15).
pub fn module_camera_texture_use(module: &naga::Module) -> CameraTextureUse {
    CameraTextureUse {
        opaque: module_reads_frame_binding(module, OPAQUE_BINDING),
        depth: module_reads_frame_binding(module, DEPTH_BINDING),
        blit: crate::passes::full_screen::module_reads_blit(module),
        normals: module_reads_frame_binding(module, NORMALS_BINDING),
    }
}

/// The layout entries of the camera textures in the frame layout (group 0).
pub(crate) fn frame_layout_entries() -> [wgpu::BindGroupLayoutEntry; 4] {
    let texture = |binding, filterable| wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::FRAGMENT,
        ty: wgpu::BindingType::Texture {
            sample_type: wgpu::TextureSampleType::Float { filterable },
            view_dimension: wgpu::TextureViewDimension::D2,
            multisampled: false,
        },
        count: None,
    };
    [
        texture(OPAQUE_BINDING, true),
        wgpu::BindGroupLayoutEntry {
            binding: SAMPLER_BINDING,
            visibility: wgpu::ShaderStages::FRAGMENT,
            ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
            count: None,
        },
        texture(DEPTH_BINDING, false),
        texture(NORMALS_BINDING, false),
    ]
}

/// The opaque texture's size for a target size and downsampling (at least 1 x 1).
pub fn opaque_size(width: u32, height: u32, downsampling: OpaqueDownsampling) -> (u32, u32) {
    let factor = match downsampling {
        OpaqueDownsampling::None => 1,
        OpaqueDownsampling::Bilinear2x => 2,
        OpaqueDownsampling::Box4x | OpaqueDownsampling::Bilinear4x => 4,
    };
    ((width / factor).max(1), (height / factor).max(1))
}

/// The copy pipelines, built once per renderer.
pub(crate) struct CopyPipelines {
    color_layout: wgpu::BindGroupLayout,
    /// Opaque copies by downsampling: none, 2x bilinear, 4x box, 4x bilinear.
    color: [wgpu::RenderPipeline; 4],
    depth_layout: [wgpu::BindGroupLayout; 2],
    /// Depth copies: single-sampled, multisampled (sample 0).
    depth: [wgpu::RenderPipeline; 2],
    sampler: wgpu::Sampler,
}

const COPY_WGSL: &str = r#"
@group(0) @binding(0) var source: texture_2d<f32>;
@group(0) @binding(1) var linear_clamp: sampler;
// Source texels per target pixel along each axis (1, 2 or 4).
override factor: f32 = 1.0;

@vertex fn vertex(@builtin(vertex_index) i: u32) -> @builtin(position) vec4<f32> {
    let uv = vec2<f32>(f32((i << 1u) & 2u), f32(i & 2u));
    return vec4<f32>(uv * 2.0 - 1.0, 0.0, 1.0);
}

// Texel for texel.
@fragment fn copy(@builtin(position) p: vec4<f32>) -> @location(0) vec4<f32> {
    return textureLoad(source, vec2<i32>(p.xy), 0);
}

// URP's bilinear downsampling: one bilinear tap at the target pixel's centre (2x: the mean of
// its 2 x 2 source texels; 4x: of the 2 x 2 at the centre of its 4 x 4).
@fragment fn bilinear(@builtin(position) p: vec4<f32>) -> @location(0) vec4<f32> {
    let uv = p.xy * factor / vec2<f32>(textureDimensions(source));
    return textureSampleLevel(source, linear_clamp, uv, 0.0);
}

// URP's 4x box downsampling (DownsampleBox4Tap): four bilinear taps one source texel from the
// centre, each the mean of a 2 x 2 quadrant, so the mean of all 4 x 4 texels.
@fragment fn box(@builtin(position) p: vec4<f32>) -> @location(0) vec4<f32> {
    let texel = 1.0 / vec2<f32>(textureDimensions(source));
    let uv = p.xy * factor * texel;
    let d = texel.xyxy * vec4<f32>(-1.0, -1.0, 1.0, 1.0);
    let s = textureSampleLevel(source, linear_clamp, uv + d.xy, 0.0)
        + textureSampleLevel(source, linear_clamp, uv + d.zy, 0.0)
        + textureSampleLevel(source, linear_clamp, uv + d.xw, 0.0)
        + textureSampleLevel(source, linear_clamp, uv + d.zw, 0.0);
    return s * 0.25;
}
"#;

const DEPTH_WGSL: &str = r#"
@group(0) @binding(0) var depth: texture_depth_2d;

@vertex fn vertex(@builtin(vertex_index) i: u32) -> @builtin(position) vec4<f32> {
    let uv = vec2<f32>(f32((i << 1u) & 2u), f32(i & 2u));
    return vec4<f32>(uv * 2.0 - 1.0, 0.0, 1.0);
}

@fragment fn fragment(@builtin(position) p: vec4<f32>) -> @location(0) vec4<f32> {
    return vec4<f32>(textureLoad(depth, vec2<i32>(p.xy), 0), 0.0, 0.0, 1.0);
}
"#;

impl CopyPipelines {
    /// Builds the copy pipelines.
    pub(crate) fn new(device: &wgpu::Device) -> CopyPipelines {
        let color_module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("copy color"),
            source: wgpu::ShaderSource::Wgsl(COPY_WGSL.into()),
        });
        let color_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("copy color"),
            entries: &[
                wgpu::BindGroupLayoutEntry {
                    binding: 0,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Texture {
                        sample_type: wgpu::TextureSampleType::Float { filterable: true },
                        view_dimension: wgpu::TextureViewDimension::D2,
                        multisampled: false,
                    },
                    count: None,
                },
                wgpu::BindGroupLayoutEntry {
                    binding: 1,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
                    count: None,
                },
            ],
        });
        let color_pipeline_layout =
            device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                label: Some("copy color"),
                bind_group_layouts: &[Some(&color_layout)],
                immediate_size: 0,
            });
        let color = |entry: &str, factor: f64| {
            crate::fullscreen::pipeline(
                device,
                &format!("copy color ({entry}, {factor}x)"),
                &color_module,
                entry,
                Some(&color_pipeline_layout),
                OPAQUE_FORMAT,
                &[("factor", factor)],
            )
        };
        let depth_layout = |multisampled: bool| {
            device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                label: Some("copy depth"),
                entries: &[wgpu::BindGroupLayoutEntry {
                    binding: 0,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Texture {
                        sample_type: wgpu::TextureSampleType::Depth,
                        view_dimension: wgpu::TextureViewDimension::D2,
                        multisampled,
                    },
                    count: None,
                }],
            })
        };
        let depth_layouts = [depth_layout(false), depth_layout(true)];
        let depth = |multisampled: bool| {
            let source = if multisampled {
                DEPTH_WGSL.replace("texture_depth_2d", "texture_depth_multisampled_2d")
            } else {
                DEPTH_WGSL.to_string()
            };
            let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
                label: Some("copy depth"),
                source: wgpu::ShaderSource::Wgsl(source.into()),
            });
            let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                label: Some("copy depth"),
                bind_group_layouts: &[Some(&depth_layouts[multisampled as usize])],
                immediate_size: 0,
            });
            crate::fullscreen::pipeline(
                device,
                "copy depth",
                &module,
                "fragment",
                Some(&layout),
                DEPTH_COPY_FORMAT,
                &[],
            )
        };
        CopyPipelines {
            color: [
                color("copy", 1.0),
                color("bilinear", 2.0),
                color("box", 4.0),
                color("bilinear", 4.0),
            ],
            color_layout,
            depth: [depth(false), depth(true)],
            depth_layout: depth_layouts,
            sampler: device.create_sampler(&wgpu::SamplerDescriptor {
                label: Some("camera textures (linear clamp)"),
                mag_filter: wgpu::FilterMode::Linear,
                min_filter: wgpu::FilterMode::Linear,
                ..Default::default()
            }),
        }
    }

    /// The linear clamp sampler the camera textures are read with.
    pub(crate) fn sampler(&self) -> &wgpu::Sampler {
        &self.sampler
    }
}

/// The DepthNormals prepass's targets: the camera normals texture and the prepass's depth.
pub(crate) struct DepthNormalsTargets {
    pub(crate) normals: wgpu::Texture,
    pub(crate) normals_view: wgpu::TextureView,
    pub(crate) depth: wgpu::Texture,
    pub(crate) depth_view: wgpu::TextureView,
}

/// A scene's camera textures and the bind groups that copy into them.
pub(crate) struct CameraTextures {
    /// What they were made for.
    pub(crate) uses: CameraTextureUse,
    /// The DepthNormals prepass's targets, when something reads the normals.
    pub(crate) depth_normals: Option<DepthNormalsTargets>,
    pub(crate) opaque: Option<(wgpu::Texture, wgpu::TextureView, wgpu::BindGroup, usize)>,
    pub(crate) depth: Option<(wgpu::Texture, wgpu::TextureView, wgpu::BindGroup, usize)>,
}

impl CameraTextures {
    /// Creates the textures `uses` asks for, reading the scene's resolved colour and its depth.
    pub(crate) fn new(
        device: &wgpu::Device,
        copies: &CopyPipelines,
        uses: CameraTextureUse,
        color_source: &wgpu::TextureView,
        depth_source: &wgpu::Texture,
        (width, height): (u32, u32),
        downsampling: OpaqueDownsampling,
    ) -> CameraTextures {
        let texture = |label: &str, (w, h): (u32, u32), format| {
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
                format,
                usage: wgpu::TextureUsages::RENDER_ATTACHMENT
                    | wgpu::TextureUsages::TEXTURE_BINDING
                    | wgpu::TextureUsages::COPY_SRC,
                view_formats: &[],
            });
            let view = texture.create_view(&Default::default());
            (texture, view)
        };
        let opaque = uses.opaque.then(|| {
            let (texture, view) = texture(
                "camera opaque texture",
                opaque_size(width, height, downsampling),
                OPAQUE_FORMAT,
            );
            let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("copy color"),
                layout: &copies.color_layout,
                entries: &[
                    wgpu::BindGroupEntry {
                        binding: 0,
                        resource: wgpu::BindingResource::TextureView(color_source),
                    },
                    wgpu::BindGroupEntry {
                        binding: 1,
                        resource: wgpu::BindingResource::Sampler(&copies.sampler),
                    },
                ],
            });
            let pipeline = match downsampling {
                OpaqueDownsampling::None => 0,
                OpaqueDownsampling::Bilinear2x => 1,
                OpaqueDownsampling::Box4x => 2,
                OpaqueDownsampling::Bilinear4x => 3,
            };
            (texture, view, bind_group, pipeline)
        });
        let depth = uses.depth.then(|| {
            let (texture, view) =
                texture("camera depth texture", (width, height), DEPTH_COPY_FORMAT);
            let multisampled = depth_source.sample_count() > 1;
            let source = depth_source.create_view(&wgpu::TextureViewDescriptor {
                aspect: wgpu::TextureAspect::DepthOnly,
                ..Default::default()
            });
            let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("copy depth"),
                layout: &copies.depth_layout[multisampled as usize],
                entries: &[wgpu::BindGroupEntry {
                    binding: 0,
                    resource: wgpu::BindingResource::TextureView(&source),
                }],
            });
            (texture, view, bind_group, multisampled as usize)
        });
        let depth_normals = uses.normals.then(|| {
            let (normals, normals_view) =
                texture("camera normals texture", (width, height), NORMALS_FORMAT);
            let (depth, depth_view) =
                texture("depth normals depth", (width, height), PREPASS_DEPTH_FORMAT);
            DepthNormalsTargets {
                normals,
                normals_view,
                depth,
                depth_view,
            }
        });
        CameraTextures {
            uses,
            opaque,
            depth,
            depth_normals,
        }
    }

    /// The camera normals texture's view (group 0, binding 14), when the frame has the
    /// DepthNormals prepass; full-screen passes bind it too (URP Sample Buffer's
    /// NormalWorldSpace).
    pub(crate) fn normals_view(&self) -> Option<&wgpu::TextureView> {
        self.depth_normals.as_ref().map(|d| &d.normals_view)
    }
}

/// Records a full-screen copy into `target`.
fn copy_pass(
    encoder: &mut wgpu::CommandEncoder,
    label: &str,
    target: &wgpu::TextureView,
    pipeline: &wgpu::RenderPipeline,
    bind_group: &wgpu::BindGroup,
    timestamps: Option<wgpu::RenderPassTimestampWrites<'_>>,
) {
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
        timestamp_writes: timestamps,
        ..Default::default()
    });
    pass.set_pipeline(pipeline);
    pass.set_bind_group(0, bind_group, &[]);
    pass.draw(0..3, 0..1);
}

impl CopyPipelines {
    /// Records the depth copy (URP's CopyDepth), if the scene has a depth texture.
    pub(crate) fn encode_depth(
        &self,
        textures: &CameraTextures,
        encoder: &mut wgpu::CommandEncoder,
        timestamps: Option<wgpu::RenderPassTimestampWrites<'_>>,
    ) {
        if let Some((_, view, bind_group, pipeline)) = &textures.depth {
            copy_pass(
                encoder,
                "copy depth",
                view,
                &self.depth[*pipeline],
                bind_group,
                timestamps,
            );
        }
    }

    /// Records the colour copy (URP's CopyColor), if the scene has an opaque texture.
    pub(crate) fn encode_color(
        &self,
        textures: &CameraTextures,
        encoder: &mut wgpu::CommandEncoder,
        timestamps: Option<wgpu::RenderPassTimestampWrites<'_>>,
    ) {
        if let Some((_, view, bind_group, pipeline)) = &textures.opaque {
            copy_pass(
                encoder,
                "copy color",
                view,
                &self.color[*pipeline],
                bind_group,
                timestamps,
            );
        }
    }
}
