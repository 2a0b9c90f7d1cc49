//! Per-scene GPU resources, built by [`Renderer::prepare`](crate::Renderer::prepare) from a
//! [`PreparedScene`] and reused across frames: meshes, material bind groups, the object buffer,
//! frame uniforms, render targets and the shadow map, and the frame plan.

use std::collections::BTreeSet;

use glam::{Mat4, Vec3};
use penumbra_scene::Aabb;
use penumbra_shader::{LightMode, PreparedScene};

use crate::cascades::Cascade;
use crate::material::GpuMaterial;
use crate::mesh::GpuMesh;
use crate::output::{OutputKind, FLOAT_FORMAT, HDR_FORMAT, LDR_FORMAT};
use crate::passes::{DrawList, FramePass};
use crate::stats::Profiler;
use crate::uniforms::{FrameUniforms, ObjectUniforms, MAX_CASCADES};

/// A debug visualisation replacing the lit result.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DebugView {
    /// Normal rendering.
    None,
    /// Tint each pixel by the shadow cascade that covers it.
    Cascades,
    /// Colour each pixel by how many additional lights its cluster lists (black 0, blue 1,
    /// green 16, red 32 or more).
    LightClusters,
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
    /// Skip the shadow-caster passes of a frame whose casters, cascades and caster shaders'
    /// inputs are exactly those of the frame that last drew the shadow map (a still camera over
    /// a still scene), as engines cache shadow maps that need no update. The image is the same
    /// either way; off forces every frame to redraw them (to measure the caster passes).
    pub reuse_shadow_maps: bool,
}

impl RenderOptions {
    /// Options from a scene's settings.
    pub fn from_scene(scene: &penumbra_scene::Scene, output: OutputKind) -> RenderOptions {
        RenderOptions {
            width: scene.settings.width,
            height: scene.settings.height,
            msaa: scene.settings.msaa,
            output,
            debug_view: DebugView::None,
            reuse_shadow_maps: true,
        }
    }

    /// The scene colour format these options render into.
    pub(crate) fn scene_format(&self, hdr: bool) -> wgpu::TextureFormat {
        match self.output {
            OutputKind::Exr => FLOAT_FORMAT,
            OutputKind::Png if hdr => HDR_FORMAT,
            OutputKind::Png => LDR_FORMAT,
        }
    }
}

/// One draw: a prepared draw with its pipelines and bounds.
pub struct Draw {
    /// Object name (glTF primitives add `/mesh/index`).
    pub name: String,
    /// Index into `meshes`.
    pub mesh: usize,
    /// Index into `materials`.
    pub material: usize,
    /// (pass index, pipeline index) of the forward pipeline (ForwardLit, else Unlit), if the
    /// shader has one.
    pub forward: Option<(usize, usize)>,
    /// (pass index, pipeline index) of the ShadowCaster pipeline, if the draw casts shadows, the
    /// main light has them and the shader has the pass.
    pub caster: Option<(usize, usize)>,
    /// (pass index, pipeline index) of the DepthNormals pipeline: an opaque draw whose shader
    /// has the pass, in a frame that has the prepass.
    pub depth_normals: Option<(usize, usize)>,
    /// World-space bounding sphere centre.
    pub center: Vec3,
    /// World-space bounding sphere radius.
    pub radius: f32,
    /// The shader's render queue: above 2500 the draw is in the transparent pass.
    pub queue: penumbra_shader::RenderQueue,
    /// The draw's object values, copied into the object buffer for each pass that draws it.
    pub(crate) object: ObjectUniforms,
}

/// The frame uniform buffer: one slot for the forward pass, one per cascade, chosen by dynamic
/// offset.
pub(crate) struct FrameResources {
    pub(crate) buffer: wgpu::Buffer,
    pub(crate) slot: u64,
    pub(crate) forward_bind_group: wgpu::BindGroup,
    /// The forward slot with the camera textures copied after the opaques.
    pub(crate) transparent_bind_group: wgpu::BindGroup,
    /// The same slots with the dummy shadow map: a texture cannot be sampled and written in one pass.
    pub(crate) caster_bind_group: wgpu::BindGroup,
    /// The transparent pass's slot with the blit texture, for Full Screen Pass features (only
    /// when the scene has one).
    pub(crate) full_screen_bind_group: Option<wgpu::BindGroup>,
}

impl FrameResources {
    pub(crate) fn slot_offset(&self, slot: usize) -> u32 {
        (slot as u64 * self.slot) as u32
    }
}

/// The object storage buffer: per frame, each pass's draws' values in that pass's order.
pub(crate) struct ObjectResources {
    pub(crate) buffer: wgpu::Buffer,
    pub(crate) bind_group: wgpu::BindGroup,
    /// CPU copy written each frame (capacity fixed at prepare: no steady-state allocation).
    pub(crate) staging: Vec<ObjectUniforms>,
}

pub(crate) struct Targets {
    /// The single-sampled scene colour (the MSAA resolve target when MSAA is on).
    pub(crate) scene_color: wgpu::Texture,
    /// The camera depth texture (multisampled with MSAA).
    pub(crate) depth_texture: wgpu::Texture,
    /// Where the forward pass renders (multisampled when MSAA is on).
    pub(crate) color: wgpu::TextureView,
    /// MSAA resolve target (single-sampled scene colour) when MSAA is on.
    pub(crate) resolve: Option<wgpu::TextureView>,
    pub(crate) depth: wgpu::TextureView,
    /// The image read back: the scene colour, or the tonemapped LDR image.
    pub(crate) output: wgpu::Texture,
    pub(crate) output_view: wgpu::TextureView,
    pub(crate) scene_format: wgpu::TextureFormat,
    /// The camera depth format: `Depth32Float`, or `Depth32FloatStencil8` when a render
    /// feature tests or writes stencil.
    pub(crate) depth_format: wgpu::TextureFormat,
    /// Whether `depth_format` has a stencil aspect (cleared with the depth, then kept).
    pub(crate) depth_has_stencil: bool,
}

pub(crate) struct ShadowMap {
    pub(crate) texture: wgpu::Texture,
    pub(crate) layer_views: Vec<wgpu::TextureView>,
}

/// All GPU state of one scene, reused across frames; the [`Renderer`](crate::Renderer) that
/// built it records its frames.
pub struct SceneResources {
    /// The scene as prepared on the CPU (materials' current values and keywords included).
    pub prepared: PreparedScene,
    /// Options it was prepared with.
    pub options: RenderOptions,
    /// GPU materials, parallel to `prepared.materials`.
    pub materials: Vec<GpuMaterial>,
    /// Meshes, parallel to `prepared.meshes`.
    pub meshes: Vec<GpuMesh>,
    /// Draws, parallel to `prepared.draws`.
    pub draws: Vec<Draw>,
    /// The current frame's cascades.
    pub cascades: Vec<Cascade>,
    /// Per cascade, the casters that reach it.
    pub cascade_lists: Vec<DrawList>,
    /// Forward draws of the opaque queues: by queue, then front to back.
    pub forward_list: DrawList,
    /// Forward draws of the transparent queues: by queue, then back to front.
    pub transparent_list: DrawList,
    /// Defines every variant of this scene is compiled with (soft quality, debug view).
    pub defines: Vec<&'static str>,
    pub(crate) frame: FrameResources,
    pub(crate) objects: ObjectResources,
    pub(crate) targets: Targets,
    pub(crate) shadow_map: Option<ShadowMap>,
    /// Additional lights and their cluster lists.
    pub(crate) lights: crate::lights::LightResources,
    /// The additional lights' shadow atlas, its slices and their caster lists.
    pub(crate) light_shadows: crate::light_shadows::LightShadowResources,
    /// The environment's SH, reflection cube and skybox (a black stand-in without one).
    pub(crate) environment: crate::environment::EnvironmentResources,
    pub(crate) tonemap: Option<wgpu::BindGroup>,
    /// The depth and opaque textures, when a transparent draw reads them.
    pub(crate) camera_textures: Option<crate::camera_textures::CameraTextures>,
    pub(crate) frame_uniforms: Vec<FrameUniforms>,
    pub(crate) time: f32,
    pub(crate) delta_time: f32,
    pub(crate) time_set: bool,
    pub(crate) smooth_delta: f32,
    pub(crate) smooth_delta_started: bool,
    pub(crate) plan: Vec<FramePass>,
    /// The plan's first pass into the camera targets, which clears them.
    pub(crate) first_camera_pass: Option<FramePass>,
    /// The Render Objects features, in the order of the scene's `[[render_features]]`.
    pub(crate) features: Vec<crate::passes::render_objects::FeatureDraws>,
    /// The Full Screen Pass features, in file order.
    pub(crate) full_screen: Vec<crate::passes::full_screen::FullScreenDraw>,
    /// The blit texture, when a full-screen pass reads the colour before it.
    pub(crate) blit: Option<crate::passes::full_screen::BlitTexture>,
    pub(crate) warnings: Vec<String>,
    /// The bloom chain, when the scene has bloom.
    pub(crate) bloom: Option<crate::passes::bloom::BloomResources>,
    /// The Screen Space Ambient Occlusion chain, when the scene has the feature enabled.
    pub(crate) ssao: Option<crate::passes::ssao::SsaoResources>,
    pub(crate) profiler: Option<Profiler>,
    /// Without unclipped depth (DEPTH_CLIP_CONTROL) casters are clamped onto the near plane per
    /// vertex instead.
    pub(crate) clamp_casters_in_vertex: bool,
    pub(crate) shadow_reuse: ShadowReuse,
}

/// Smooth Delta's exponential moving average factor (the weight of the newest delta).
const SMOOTH_DELTA_FACTOR: f32 = 0.2;

/// What the shadow map was drawn from, to tell whether a frame may reuse it.
#[derive(Default)]
pub(crate) struct ShadowReuse {
    /// This frame's caster-pass inputs, packed by `update_frame`: each cascade's frame slot
    /// (time zeroed when no caster shader reads it), and per listed caster its draw, pipeline,
    /// material, mesh and object values.
    pub(crate) inputs: Vec<u8>,
    /// The inputs the shadow map now holds the result of (valid only with `map_complete`).
    pub(crate) drawn_from: Vec<u8>,
    /// Whether the shadow map holds a complete frame's casters drawn from `drawn_from` (not
    /// when never drawn, or drawn in part by a stepped capture or a pass recorded alone).
    pub(crate) map_complete: std::cell::Cell<bool>,
    /// Whether any caster pipeline's shader reads `frame.time` (a vertex animation), so the
    /// time is part of the inputs.
    pub(crate) casters_read_time: bool,
    /// Bumped by every material change (values, textures, keywords, shader), which can change
    /// what a caster draws (alpha clip, vertex offsets).
    pub(crate) material_epoch: u64,
    /// Frames whose caster passes were skipped (for tests and stats).
    pub(crate) frames_reused: u64,
}

impl SceneResources {
    /// The scene being rendered.
    pub fn scene(&self) -> &penumbra_scene::Scene {
        &self.prepared.scene
    }

    /// Keywords the pipeline enables from the scene (shadow state).
    pub fn pipeline_keywords(&self) -> &BTreeSet<String> {
        &self.prepared.pipeline_keywords
    }

    /// How many additional lights each cluster of the current frame lists (in the shader's
    /// cluster order; all 0 without additional lights).
    pub fn cluster_light_counts(&self) -> impl Iterator<Item = u32> + '_ {
        self.lights.cluster_counts()
    }

    /// The environment's reflection cube (six layers, mip 0 the environment, mips 1 to 6
    /// prefiltered); a black 1x1 cube when the scene has no `[environment]`.
    pub fn environment_cube(&self) -> &wgpu::Texture {
        &self.environment.cube
    }

    /// The frame plan: the passes of a frame, in order.
    pub fn frame_passes(&self) -> &[FramePass] {
        &self.plan
    }

    /// The shadow map texture (one layer per cascade), when the main light casts shadows.
    pub fn shadow_map(&self) -> Option<&wgpu::Texture> {
        self.shadow_map.as_ref().map(|s| &s.texture)
    }

    /// The additional lights' shadow atlas (layer 0), when a point or spot light casts shadows.
    pub fn shadow_atlas(&self) -> Option<&wgpu::Texture> {
        self.light_shadows.atlas.as_ref()
    }

    /// The atlas layout: every shadowed light's slices and tiles.
    pub fn shadow_atlas_layout(&self) -> &crate::light_shadows::AtlasLayout {
        &self.light_shadows.layout
    }

    /// Whether the frame draws any shadow map (main-light cascades or the atlas).
    pub(crate) fn has_shadow_maps(&self) -> bool {
        self.shadow_map.is_some() || self.light_shadows.atlas.is_some()
    }

    /// Sets the time the frame's `time` uniform reports, in seconds; the frame delta
    /// (`time.w`) becomes the difference to the previous time set (0 for the first).
    pub fn set_time(&mut self, seconds: f32) {
        if self.time_set {
            self.set_frame_time(seconds, seconds - self.time);
        } else {
            self.time = seconds;
            self.delta_time = 0.0;
            self.time_set = true;
        }
    }

    /// Sets the time and the frame delta explicitly (a frame of a fixed-rate sequence: frame N
    /// at N / fps with delta 1 / fps, whatever frame the sequence starts at). Smooth Delta is
    /// an exponential moving average of the deltas with factor 0.2 (Unity does not publish
    /// its smoothing), starting at the first delta, so a fixed rate gives exactly 1 / fps.
    pub fn set_frame_time(&mut self, seconds: f32, delta: f32) {
        self.smooth_delta = match self.smooth_delta_started {
            true => self.smooth_delta + SMOOTH_DELTA_FACTOR * (delta - self.smooth_delta),
            false => delta,
        };
        self.smooth_delta_started = true;
        self.time = seconds;
        self.delta_time = delta;
        self.time_set = true;
    }

    /// How many frames reused the shadow map instead of drawing the caster passes
    /// ([`RenderOptions::reuse_shadow_maps`]).
    pub fn shadow_frames_reused(&self) -> u64 {
        self.shadow_reuse.frames_reused
    }

    /// The draw list a pass records.
    pub fn pass_list(&self, pass: FramePass) -> &[u32] {
        match pass {
            FramePass::ShadowCascade(i) => &self.cascade_lists[i as usize].draws,
            FramePass::AdditionalShadow(i) => self
                .light_shadows
                .lists
                .get(i as usize)
                .map_or(&[][..], |l| &l.draws),
            FramePass::Forward | FramePass::DepthNormals => &self.forward_list.draws,
            FramePass::Transparent => &self.transparent_list.draws,
            FramePass::CopyDepth | FramePass::CopyColor => &[],
            FramePass::Tonemap => &[],
            FramePass::RenderObjects(i) => self
                .features
                .get(i as usize)
                .map_or(&[][..], |f| &f.list.draws),
            FramePass::Bloom
            | FramePass::Skybox
            | FramePass::FullScreen(_)
            | FramePass::Ssao(_) => &[],
        }
    }

    /// The (pass index, pipeline) and material draw `d` is drawn with in `pass`, if it is.
    pub(crate) fn draw_in_pass(&self, pass: FramePass, d: u32) -> Option<((usize, usize), usize)> {
        use crate::passes::DrawSource;
        let source = match pass {
            FramePass::ShadowCascade(_) | FramePass::AdditionalShadow(_) => DrawSource::Caster,
            FramePass::Forward | FramePass::Transparent => DrawSource::Forward,
            FramePass::DepthNormals => DrawSource::DepthNormals,
            FramePass::RenderObjects(i) => DrawSource::Feature(self.features.get(i as usize)?),
            FramePass::CopyDepth
            | FramePass::CopyColor
            | FramePass::Tonemap
            | FramePass::Bloom
            | FramePass::Skybox
            | FramePass::Ssao(_)
            | FramePass::FullScreen(_) => return None,
        };
        Some((source.pipeline(self, d)?, source.material(self, d)))
    }

    /// A pass's label: a render feature's is its name.
    pub fn pass_label(&self, pass: FramePass) -> &str {
        match pass {
            FramePass::Ssao(i) => self
                .ssao
                .as_ref()
                .and_then(|s| s.labels.get(i as usize))
                .map_or(pass.label(), String::as_str),
            FramePass::RenderObjects(i) => self
                .features
                .get(i as usize)
                .map_or(pass.label(), |f| f.name.as_str()),
            FramePass::FullScreen(i) => self
                .full_screen
                .get(i as usize)
                .map_or(pass.label(), |f| f.name.as_str()),
            FramePass::AdditionalShadow(i) => self
                .light_shadows
                .labels
                .get(i as usize)
                .map_or(pass.label(), |l| l.as_str()),
            other => other.label(),
        }
    }

    /// Warnings from preparing the scene (a render feature whose filter matches nothing).
    pub fn warnings(&self) -> &[String] {
        &self.warnings
    }
}

/// The light modes a forward draw uses, in order of preference.
pub(crate) const FORWARD_MODES: [LightMode; 2] = [LightMode::ForwardLit, LightMode::Unlit];

/// A world-space bounding sphere of a transformed box.
pub(crate) fn world_sphere(bounds: &Aabb, transform: &Mat4) -> (Vec3, f32) {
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

/// The world-space axis-aligned box of a transformed box (Unity's renderer bounds).
pub(crate) fn world_bounds(bounds: &Aabb, transform: &Mat4) -> (Vec3, Vec3) {
    let center = transform.transform_point3((bounds.min + bounds.max) * 0.5);
    let half = (bounds.max - bounds.min) * 0.5;
    // Each world axis spans the absolute sum of the box's transformed half axes.
    let extent = (transform.x_axis.truncate() * half.x).abs()
        + (transform.y_axis.truncate() * half.y).abs()
        + (transform.z_axis.truncate() * half.z).abs();
    (center - extent, center + extent)
}

/// The object values of a draw; the Instance ID (`params.y`) is set per pass when the draw
/// lists are built.
pub(crate) fn object_uniforms(
    transform: &Mat4,
    bounds: &Aabb,
    receive_shadows: bool,
) -> ObjectUniforms {
    let (min, max) = world_bounds(bounds, transform);
    ObjectUniforms {
        object_to_world: transform.to_cols_array_2d(),
        world_to_object: transform.inverse().to_cols_array_2d(),
        params: [if receive_shadows { 1.0 } else { 0.0 }, 0.0, 0.0, 0.0],
        bounds_min_ws: [min.x, min.y, min.z, 0.0],
        bounds_max_ws: [max.x, max.y, max.z, 0.0],
    }
}

/// Capacity of the object buffer: every draw in the forward pass and in every cascade.
/// Object-buffer entries a frame may fill: each draw once in the forward or transparent list,
/// once per cascade and once per render feature.
pub(crate) fn object_capacity(draws: usize, features: usize) -> usize {
    draws.max(1) * (1 + MAX_CASCADES + features)
}
