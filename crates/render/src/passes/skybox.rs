//! The skybox pass (URP's DrawSkyboxPass): the environment cube's mip 0 wherever the opaques
//! left the far plane, into the camera targets after the opaque pass (skybox.wgsl).

use super::{FramePass, PassRecording};
use crate::resources::SceneResources;

/// Records the skybox over the camera targets (loaded; the opaque pass cleared them).
pub fn encode(res: &SceneResources, encoder: &mut wgpu::CommandEncoder, recording: &PassRecording) {
    let Some(sky) = &res.environment.skybox else {
        return;
    };
    encoder.push_debug_group("skybox");
    let mut pass = super::forward::begin_camera_pass(
        res,
        encoder,
        recording,
        FramePass::Skybox,
        &res.frame.forward_bind_group,
    );
    if recording.draw_limit.is_none_or(|limit| limit > 0) {
        pass.set_pipeline(&sky.pipeline);
        pass.set_bind_group(0, &sky.bind_group, &[]);
        pass.draw(0..3, 0..1);
    }
    drop(pass);
    encoder.pop_debug_group();
}
