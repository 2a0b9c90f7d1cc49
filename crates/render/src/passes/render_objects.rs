//! URP's Render Objects feature: at its event, the filtered objects drawn again into the
//! camera targets with their own pass of a light mode, or with an override material, and the
//! feature's depth and stencil state (docs/render-features.md).

use penumbra_scene::{QueueFilter, RenderPassEvent};

use super::forward::begin_camera_pass;
use super::{draw_list, DrawList, DrawSource, FramePass, PassRecording};
use crate::resources::SceneResources;

/// A Render Objects feature prepared for a scene: which draws it draws, with which pipeline.
pub struct FeatureDraws {
    /// The feature's name (the pass's label in captures and debug groups).
    pub name: String,
    /// Where in the frame it draws.
    pub event: RenderPassEvent,
    /// The feature's index among the scene's render features (file order at one event).
    pub order: usize,
    /// Opaque (front to back) or transparent (back to front) queues.
    pub queue: QueueFilter,
    /// Per scene draw: (pass index, pipeline index) when the feature draws it.
    pub pipelines: Vec<Option<(usize, usize)>>,
    /// The override material, when the feature has one (index into the scene's materials).
    pub override_material: Option<usize>,
    /// The stencil reference value the pass sets (0 without stencil).
    pub stencil_reference: u32,
    /// This frame's draws, in order (rebuilt each frame).
    pub list: DrawList,
}

/// Records feature `index`'s pass over the camera targets.
pub fn encode(
    res: &SceneResources,
    pipelines: &[wgpu::RenderPipeline],
    encoder: &mut wgpu::CommandEncoder,
    index: u32,
    recording: &PassRecording,
) {
    let Some(feature) = res.features.get(index as usize) else {
        return;
    };
    encoder.push_debug_group(&feature.name);
    // After URP's copies the camera textures hold this frame's opaques.
    let frame = if feature.event >= RenderPassEvent::BeforeRenderingTransparents {
        &res.frame.transparent_bind_group
    } else {
        &res.frame.forward_bind_group
    };
    let mut pass = begin_camera_pass(
        res,
        encoder,
        recording,
        FramePass::RenderObjects(index),
        frame,
    );
    pass.set_stencil_reference(feature.stencil_reference);
    draw_list(
        res,
        pipelines,
        &mut pass,
        &feature.list,
        DrawSource::Feature(feature),
        recording,
    );
    drop(pass);
    encoder.pop_debug_group();
}
