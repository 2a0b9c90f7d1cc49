//! The passes of a frame, one module each: every pass owns its pipeline setup (where it has its
//! own) and its `encode`. The frame plan (`SceneResources::plan`) is the ordered list of
//! [`FramePass`]es the renderer runs; docs/renderer.md says how to add one.

pub mod bloom;
pub mod depth_normals;
pub mod forward;
pub mod full_screen;
pub mod render_objects;
pub mod shadow_caster;
pub mod skybox;
pub mod ssao;
pub mod tonemap;
pub mod transparent;

use crate::resources::SceneResources;
use crate::uniforms::MAX_CASCADES;

/// One pass of a frame, in recording order.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FramePass {
    /// The ShadowCaster pass into one cascade's layer of the shadow map.
    ShadowCascade(u32),
    /// The ShadowCaster pass into one slice (a spot light's tile, or one cube face of a point
    /// light) of the additional lights' shadow atlas (index into the atlas's slices).
    AdditionalShadow(u32),
    /// URP's DepthNormals prepass: the opaque draws' DepthNormals pass into the camera normals
    /// texture and the prepass depth, front to back; in the plan only when something reads the
    /// normals (a Scene Normals node, `globals::sample_scene_normal`, SSAO).
    DepthNormals,
    /// The ForwardLit (and Unlit) pass of the opaque queues (up to 2500) into the camera
    /// targets, front to back.
    Forward,
    /// The same passes of the transparent queues (above 2500), back to front, blended over the
    /// opaque result (URP's DrawTransparentObjects); in the plan only when a draw needs it.
    Transparent,
    /// URP's CopyDepth: the camera depth into the depth texture (Scene Depth), after the
    /// opaques; in the plan only when a transparent draw reads it.
    CopyDepth,
    /// URP's CopyColor: the colour after the opaques into the opaque texture (Scene Color),
    /// downsampled as the scene says; in the plan only when a transparent draw reads it.
    CopyColor,
    /// Tonemapping of the HDR scene colour into the 8-bit output.
    Tonemap,
    /// A Render Objects feature's draws (index into `SceneResources::features`), at its event.
    RenderObjects(u32),
    /// URP's Bloom over the HDR scene colour (`[bloom]`), before tonemapping.
    Bloom,
    /// URP's Screen Space Ambient Occlusion feature, after the DepthNormals prepass: 0 the
    /// occlusion, 1 its horizontal blur, 2 the vertical blur into the texture the opaques read.
    Ssao(u32),
    /// URP's DrawSkyboxPass: the environment behind the opaques (`skybox = true` in
    /// `[environment]`), before the copies and the transparents.
    Skybox,
    /// A Full Screen Pass feature's triangle (index into `SceneResources::full_screen`), at
    /// its event, after the blit copy when it reads one.
    FullScreen(u32),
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
            FramePass::AdditionalShadow(_) => "additional light shadow",
            FramePass::Forward => "forward opaque",
            FramePass::DepthNormals => "depth normals prepass",
            FramePass::Transparent => "forward transparent",
            FramePass::CopyDepth => "copy depth",
            FramePass::CopyColor => "copy color",
            FramePass::Tonemap => "tonemap",
            FramePass::RenderObjects(_) => "render objects",
            FramePass::Bloom => "bloom",
            FramePass::Skybox => "skybox",
            FramePass::FullScreen(_) => "full screen pass",
            FramePass::Ssao(0) => "ssao",
            FramePass::Ssao(1) => "ssao blur horizontal",
            FramePass::Ssao(_) => "ssao blur vertical",
        }
    }
}

/// Where a draw list's pipelines and materials come from.
#[derive(Clone, Copy)]
pub(crate) enum DrawSource<'a> {
    /// Each draw's forward pipeline and material.
    Forward,
    /// Each draw's shadow-caster pipeline and material.
    Caster,
    /// Each draw's DepthNormals pipeline and material.
    DepthNormals,
    /// A render feature's pipeline per draw, and its override material if it has one.
    Feature(&'a render_objects::FeatureDraws),
}

impl DrawSource<'_> {
    /// (pass index, pipeline index) of draw `d`, if it is drawn.
    pub(crate) fn pipeline(&self, res: &SceneResources, d: u32) -> Option<(usize, usize)> {
        match self {
            DrawSource::Forward => res.draws[d as usize].forward,
            DrawSource::Caster => res.draws[d as usize].caster,
            DrawSource::DepthNormals => res.draws[d as usize].depth_normals,
            DrawSource::Feature(feature) => feature.pipelines[d as usize],
        }
    }

    /// The material draw `d` binds.
    pub(crate) fn material(&self, res: &SceneResources, d: u32) -> usize {
        match self {
            DrawSource::Feature(feature) => feature
                .override_material
                .unwrap_or(res.draws[d as usize].material),
            _ => res.draws[d as usize].material,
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

impl PassRecording<'_> {
    /// Whether draws may be merged into instanced draws: not when each draw needs its own
    /// query or debug group.
    fn batches(&self) -> bool {
        self.occlusion.is_none() && !self.labels
    }

    pub(crate) fn timestamp_writes(&self) -> Option<wgpu::RenderPassTimestampWrites<'_>> {
        self.timestamps
            .map(|(query_set, index)| wgpu::RenderPassTimestampWrites {
                query_set,
                beginning_of_pass_write_index: Some(index),
                end_of_pass_write_index: Some(index + 1),
            })
    }
}

/// A pass's draw list for one frame: draw indices in order, with the object-buffer slot of the
/// first (the rest follow it), rebuilt each frame without reallocating.
#[derive(Debug, Default)]
pub struct DrawList {
    /// Draw indices, in drawing order.
    pub draws: Vec<u32>,
    /// The instance (object-buffer entry) of `draws[0]`; `draws[i]` is at `first_instance + i`.
    pub first_instance: u32,
}

/// Records a draw list: consecutive draws that share pipeline, material and mesh become one
/// instanced draw (their object values are consecutive in the object buffer), each pipeline,
/// material and mesh is bound only when it changes.
pub(crate) fn draw_list<'a>(
    res: &'a SceneResources,
    pipelines: &'a [wgpu::RenderPipeline],
    pass: &mut wgpu::RenderPass<'a>,
    list: &DrawList,
    source: DrawSource,
    recording: &PassRecording,
) {
    let pipeline_of = |d: u32| source.pipeline(res, d);
    // Occlusion queries are indexed by draw: only the forward passes count samples.
    let queried = matches!(source, DrawSource::Forward);
    let order = &list.draws[..list
        .draws
        .len()
        .min(recording.draw_limit.unwrap_or(usize::MAX))];
    let mut bound = (usize::MAX, usize::MAX, usize::MAX);
    let mut start = 0;
    while start < order.len() {
        let draw = &res.draws[order[start] as usize];
        let material = source.material(res, order[start]);
        let Some((_, pipeline)) = pipeline_of(order[start]) else {
            start += 1;
            continue;
        };
        let mut end = start + 1;
        if recording.batches() {
            while end < order.len() {
                let next = &res.draws[order[end] as usize];
                let same = pipeline_of(order[end]).map(|p| p.1) == Some(pipeline)
                    && source.material(res, order[end]) == material
                    && next.mesh == draw.mesh;
                if !same {
                    break;
                }
                end += 1;
            }
        }
        if recording.labels {
            pass.push_debug_group(&draw.name);
        }
        if pipeline != bound.0 {
            pass.set_pipeline(&pipelines[pipeline]);
            bound.0 = pipeline;
        }
        if material != bound.1 {
            pass.set_bind_group(2, &res.materials[material].bind_group, &[]);
            bound.1 = material;
        }
        let mesh = &res.meshes[draw.mesh];
        if draw.mesh != bound.2 {
            pass.set_vertex_buffer(0, mesh.vertex_buffer.slice(..));
            pass.set_vertex_buffer(1, mesh.extra_buffer.slice(..));
            pass.set_index_buffer(mesh.index_buffer.slice(..), wgpu::IndexFormat::Uint32);
            bound.2 = draw.mesh;
        }
        let first = list.first_instance + start as u32;
        let instances = first..list.first_instance + end as u32;
        let query = recording.occlusion.is_some() && queried;
        if query {
            pass.begin_occlusion_query(order[start]);
        }
        pass.draw_indexed(0..mesh.index_count, 0, instances);
        if query {
            pass.end_occlusion_query();
        }
        if recording.labels {
            pass.pop_debug_group();
        }
        start = end;
    }
}
