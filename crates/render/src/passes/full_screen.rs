//! URP's Full Screen Pass feature: at its event, one screen-covering triangle of a material's
//! `FullScreen` pass drawn into the camera colour (docs/render-features.md). When the pass
//! reads URP Sample Buffer's BlitSource (`fullscreen::sample_blit_source`), the camera colour
//! is first copied into the blit texture, as URP's Fetch Color Buffer: a target cannot be read
//! while it is drawn into.

use penumbra_scene::RenderPassEvent;

use super::forward::begin_camera_pass;
use super::{FramePass, PassRecording};
use crate::resources::SceneResources;

/// The group 0 binding of the blit texture (`penumbra::fullscreen::camera_blit_texture`).
pub(crate) const BLIT_BINDING: u32 = 15;

/// The blit texture's layout entry in the frame layout: read with `textureLoad`, so any float
/// colour format (32-bit ones too) works without filtering.
pub(crate) fn frame_layout_entries() -> [wgpu::BindGroupLayoutEntry; 1] {
    [wgpu::BindGroupLayoutEntry {
        binding: BLIT_BINDING,
        visibility: wgpu::ShaderStages::FRAGMENT,
        ty: wgpu::BindingType::Texture {
            sample_type: wgpu::TextureSampleType::Float { filterable: false },
            view_dimension: wgpu::TextureViewDimension::D2,
            multisampled: false,
        },
        count: None,
    }]
}

/// Whether a composed module reads the blit texture.
pub(crate) fn module_reads_blit(module: &naga::Module) -> bool {
    crate::camera_textures::module_reads_frame_binding(module, BLIT_BINDING)
}

/// A Full Screen Pass feature prepared for a scene.
pub struct FullScreenDraw {
    /// The feature's name (the pass's label in captures and debug groups).
    pub name: String,
    /// Where in the frame it draws.
    pub event: RenderPassEvent,
    /// The feature's index among the scene's render features (file order at one event).
    pub order: usize,
    /// The material drawn (index into the scene's materials).
    pub material: usize,
    /// (pass index, pipeline index) of the material's full-screen pass.
    pub pipeline: (usize, usize),
    /// Whether the pass reads the blit texture, so the colour is copied before it.
    pub reads_blit: bool,
}

/// The blit texture: the single-sampled scene colour's size and format, copied into.
pub(crate) struct BlitTexture {
    pub(crate) texture: wgpu::Texture,
    pub(crate) view: wgpu::TextureView,
}

impl BlitTexture {
    /// A blit texture for `scene_color`.
    pub(crate) fn new(device: &wgpu::Device, scene_color: &wgpu::Texture) -> BlitTexture {
        let texture = device.create_texture(&wgpu::TextureDescriptor {
            label: Some("blit texture (camera colour before a full-screen pass)"),
            size: scene_color.size(),
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: scene_color.format(),
            usage: wgpu::TextureUsages::TEXTURE_BINDING
                | wgpu::TextureUsages::COPY_DST
                | wgpu::TextureUsages::COPY_SRC,
            view_formats: &[],
        });
        let view = texture.create_view(&Default::default());
        BlitTexture { texture, view }
    }
}

/// Records full-screen feature `index`: the blit copy when it reads one, then its triangle
/// over the camera colour (no draw when the capture stops before it: `draw_limit` 0).
pub fn encode(
    res: &SceneResources,
    pipelines: &[wgpu::RenderPipeline],
    encoder: &mut wgpu::CommandEncoder,
    index: u32,
    recording: &PassRecording,
) {
    let Some(feature) = res.full_screen.get(index as usize) else {
        return;
    };
    let Some(frame) = res.frame.full_screen_bind_group.as_ref() else {
        return;
    };
    encoder.push_debug_group(&feature.name);
    if let (true, Some(blit)) = (feature.reads_blit, res.blit.as_ref()) {
        encoder.copy_texture_to_texture(
            res.targets.scene_color.as_image_copy(),
            blit.texture.as_image_copy(),
            res.targets.scene_color.size(),
        );
    }
    let mut pass = begin_camera_pass(res, encoder, recording, FramePass::FullScreen(index), frame);
    if recording.draw_limit != Some(0) {
        if recording.labels {
            pass.push_debug_group("full-screen triangle");
        }
        pass.set_pipeline(&pipelines[feature.pipeline.1]);
        pass.set_bind_group(2, &res.materials[feature.material].bind_group, &[]);
        pass.draw(0..3, 0..1);
        if recording.labels {
            pass.pop_debug_group();
        }
    }
    drop(pass);
    encoder.pop_debug_group();
}
