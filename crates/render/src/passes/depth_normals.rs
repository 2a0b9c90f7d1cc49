//! URP's DepthNormals prepass (`DepthNormalsOnlyPass`): every opaque draw's DepthNormals pass
//! into the camera normals texture (world-space normals, normalized per pixel) and the
//! prepass's own depth, front to back, before the opaques. It runs only when something in the
//! frame reads the normals (`camera_textures.rs`).

use super::{draw_list, DrawSource, FramePass, PassRecording};
use crate::resources::SceneResources;

/// Records the prepass, clearing the normals to (0, 0, 0, 0) (nothing drawn) and the depth to
/// 0 (the far plane, reversed Z). The frame bind group is the casters' (stand-ins for every
/// camera texture, since the normals texture is this pass's target) at the camera's slot.
pub fn encode(
    res: &SceneResources,
    pipelines: &[wgpu::RenderPipeline],
    encoder: &mut wgpu::CommandEncoder,
    recording: &PassRecording,
) {
    let Some(targets) = res
        .camera_textures
        .as_ref()
        .and_then(|c| c.depth_normals.as_ref())
    else {
        return;
    };
    encoder.push_debug_group(FramePass::DepthNormals.label());
    let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
        label: Some(FramePass::DepthNormals.label()),
        color_attachments: &[Some(wgpu::RenderPassColorAttachment {
            view: &targets.normals_view,
            depth_slice: None,
            resolve_target: None,
            ops: wgpu::Operations {
                load: wgpu::LoadOp::Clear(wgpu::Color::TRANSPARENT),
                store: wgpu::StoreOp::Store,
            },
        })],
        depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
            view: &targets.depth_view,
            depth_ops: Some(wgpu::Operations {
                load: wgpu::LoadOp::Clear(0.0),
                store: wgpu::StoreOp::Store,
            }),
            stencil_ops: None,
        }),
        timestamp_writes: recording.timestamp_writes(),
        ..Default::default()
    });
    pass.set_bind_group(0, &res.frame.caster_bind_group, &[res.frame.slot_offset(0)]);
    pass.set_bind_group(1, &res.objects.bind_group, &[]);
    draw_list(
        res,
        pipelines,
        &mut pass,
        &res.forward_list,
        DrawSource::DepthNormals,
        recording,
    );
    drop(pass);
    encoder.pop_debug_group();
}
