//! The forward transparent pass: the ForwardLit (or Unlit) passes of draws in the transparent
//! queues, back to front (ascending queue, then farthest first), blended over the opaque
//! colour and tested against its depth, as URP's DrawTransparentObjects. Its frame bind group
//! holds the camera textures copied after the opaques (Scene Depth, Scene Color).

use super::forward::begin_camera_pass;
use super::{draw_list, DrawSource, FramePass, PassRecording};
use crate::resources::SceneResources;

/// Records the transparent pass, loading the colour and depth the opaque pass left.
pub fn encode(
    res: &SceneResources,
    pipelines: &[wgpu::RenderPipeline],
    encoder: &mut wgpu::CommandEncoder,
    recording: &PassRecording,
) {
    encoder.push_debug_group("forward rendering pass");
    let mut pass = begin_camera_pass(
        res,
        encoder,
        recording,
        FramePass::Transparent,
        &res.frame.transparent_bind_group,
    );
    draw_list(
        res,
        pipelines,
        &mut pass,
        &res.transparent_list,
        DrawSource::Forward,
        recording,
    );
    drop(pass);
    encoder.pop_debug_group();
}
