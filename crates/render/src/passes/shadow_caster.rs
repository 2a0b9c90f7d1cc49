//! The shadow-caster passes: the ShadowCaster pass of every caster that reaches a main-light
//! cascade, into that cascade's layer of the shadow map, and of every caster that reaches an
//! additional light's shadow slice, into its tile of the atlas (reversed-Z depth, cleared to 0).

use super::{draw_list, DrawSource, FramePass, PassRecording};
use crate::resources::SceneResources;
use crate::uniforms::MAX_CASCADES;

/// Records cascade `cascade`'s caster pass. The first cascade opens the "shadow passes" debug
/// group and the last closes it (a standalone recording opens and closes its own).
pub fn encode(
    res: &SceneResources,
    pipelines: &[wgpu::RenderPipeline],
    encoder: &mut wgpu::CommandEncoder,
    cascade: u32,
    recording: &PassRecording,
) {
    let Some(shadow_map) = &res.shadow_map else {
        return;
    };
    let i = cascade as usize;
    // Whoever records a caster pass outside a whole frame (a stepped capture, a pass alone)
    // leaves the map in a state no frame's inputs describe; `Renderer::render` marks it
    // complete again after drawing every cascade.
    res.shadow_reuse.map_complete.set(false);
    if i == 0 || recording.standalone {
        encoder.push_debug_group("shadow passes");
    }
    let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
        label: Some(FramePass::ShadowCascade(cascade).label()),
        color_attachments: &[],
        depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
            view: &shadow_map.layer_views[i],
            depth_ops: Some(wgpu::Operations {
                load: wgpu::LoadOp::Clear(0.0),
                store: wgpu::StoreOp::Store,
            }),
            stencil_ops: None,
        }),
        timestamp_writes: recording.timestamp_writes(),
        ..Default::default()
    });
    pass.set_bind_group(
        0,
        &res.frame.caster_bind_group,
        &[res.frame.slot_offset(1 + i)],
    );
    pass.set_bind_group(1, &res.objects.bind_group, &[]);
    draw_list(
        res,
        pipelines,
        &mut pass,
        &res.cascade_lists[i],
        DrawSource::Caster,
        recording,
    );
    drop(pass);
    if i + 1 == shadow_map.layer_views.len() || recording.standalone {
        encoder.pop_debug_group();
    }
}

/// Records the caster pass of additional-light shadow slice `slice`: the casters that reach it,
/// into its tile of the atlas (viewport and scissor on the tile). The first slice clears the
/// whole atlas (texels outside every tile stay at the far plane: unshadowed) and opens the
/// "additional light shadows" debug group, the last closes it.
pub fn encode_additional(
    res: &SceneResources,
    pipelines: &[wgpu::RenderPipeline],
    encoder: &mut wgpu::CommandEncoder,
    slice: u32,
    recording: &PassRecording,
) {
    let shadows = &res.light_shadows;
    let (Some(target), Some(tile)) = (&shadows.target, shadows.layout.slices.get(slice as usize))
    else {
        return;
    };
    let i = slice as usize;
    res.shadow_reuse.map_complete.set(false);
    if i == 0 || recording.standalone {
        encoder.push_debug_group("additional light shadows");
    }
    let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
        label: Some(res.pass_label(FramePass::AdditionalShadow(slice))),
        color_attachments: &[],
        depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
            view: target,
            depth_ops: Some(wgpu::Operations {
                load: if i == 0 {
                    wgpu::LoadOp::Clear(0.0)
                } else {
                    wgpu::LoadOp::Load
                },
                store: wgpu::StoreOp::Store,
            }),
            stencil_ops: None,
        }),
        timestamp_writes: recording.timestamp_writes(),
        ..Default::default()
    });
    let [x, y, size] = tile.rect;
    pass.set_viewport(x as f32, y as f32, size as f32, size as f32, 0.0, 1.0);
    pass.set_scissor_rect(x, y, size, size);
    pass.set_bind_group(
        0,
        &res.frame.caster_bind_group,
        &[res.frame.slot_offset(1 + MAX_CASCADES + i)],
    );
    pass.set_bind_group(1, &res.objects.bind_group, &[]);
    draw_list(
        res,
        pipelines,
        &mut pass,
        &shadows.lists[i],
        DrawSource::Caster,
        recording,
    );
    drop(pass);
    if i + 1 == shadows.layout.slices.len() || recording.standalone {
        encoder.pop_debug_group();
    }
}
