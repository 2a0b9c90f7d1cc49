//! The forward opaque pass: every draw's ForwardLit (or Unlit) pass into the camera's colour
//! and depth targets, front to back so each pixel is shaded about once.

use super::{draw_list, DrawSource, FramePass, PassRecording};
use crate::resources::SceneResources;

/// Records the forward pass (clearing colour to the scene's clear colour and depth to 0).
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
        FramePass::Forward,
        &res.frame.forward_bind_group,
    );
    draw_list(
        res,
        pipelines,
        &mut pass,
        &res.forward_list,
        DrawSource::Forward,
        recording,
    );
    drop(pass);
    encoder.pop_debug_group();
}

/// Begins a render pass into the camera's colour and depth targets with `frame` (a forward
/// slot's bind group) and the objects bound: cleared by the frame's first pass into them (the
/// opaque pass, or a feature before it), loaded by passes drawn over it. Both are stored, since later passes and captures read them.
pub(crate) fn begin_camera_pass<'a>(
    res: &'a SceneResources,
    encoder: &'a mut wgpu::CommandEncoder,
    recording: &'a PassRecording,
    which: FramePass,
    frame: &'a wgpu::BindGroup,
) -> wgpu::RenderPass<'a> {
    let clear = res.first_camera_pass == Some(which);
    let c = res.prepared.scene.settings.clear_color;
    let color_load = if clear {
        wgpu::LoadOp::Clear(wgpu::Color {
            r: c.x as f64,
            g: c.y as f64,
            b: c.z as f64,
            a: c.w as f64,
        })
    } else {
        wgpu::LoadOp::Load
    };
    let depth_load = if clear {
        wgpu::LoadOp::Clear(0.0)
    } else {
        wgpu::LoadOp::Load
    };
    let stencil_ops = res.targets.depth_has_stencil.then_some(wgpu::Operations {
        load: if clear {
            wgpu::LoadOp::Clear(0)
        } else {
            wgpu::LoadOp::Load
        },
        store: wgpu::StoreOp::Store,
    });
    let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
        label: Some(res.pass_label(which)),
        color_attachments: &[Some(wgpu::RenderPassColorAttachment {
            view: &res.targets.color,
            depth_slice: None,
            resolve_target: res.targets.resolve.as_ref(),
            ops: wgpu::Operations {
                load: color_load,
                store: wgpu::StoreOp::Store,
            },
        })],
        depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
            view: &res.targets.depth,
            depth_ops: Some(wgpu::Operations {
                load: depth_load,
                store: wgpu::StoreOp::Store,
            }),
            stencil_ops,
        }),
        timestamp_writes: recording.timestamp_writes(),
        occlusion_query_set: recording.occlusion,
        ..Default::default()
    });
    pass.set_bind_group(0, frame, &[res.frame.slot_offset(0)]);
    pass.set_bind_group(1, &res.objects.bind_group, &[]);
    pass
}
