//! Penumbra's wgpu renderer: a long-lived [`Renderer`] (device, shader compiler, pipeline and
//! texture caches, layouts, full-screen pipelines) and per-scene [`SceneResources`] built from a
//! CPU-side [`PreparedScene`](penumbra_shader::PreparedScene); the frame plan runs one pass module
//! after another (`passes/`): shadow casters, forward opaque, tonemap; then readback.
//! docs/renderer.md documents the API and how to add a pass.

// No panics on input-derived data outside tests (docs/reliability.md, "Panics").
#![cfg_attr(
    not(test),
    deny(
        clippy::unwrap_used,
        clippy::expect_used,
        clippy::panic,
        clippy::unreachable,
        clippy::todo,
        clippy::unimplemented
    )
)]

pub mod camera_textures;
pub mod capture;
mod capture_page;
pub mod cascades;
pub mod device;
pub mod environment;
pub mod error;
mod frame;
mod fullscreen;
pub mod light_shadows;
pub mod lights;
pub mod material;
pub mod mesh;
pub mod output;
pub mod passes;
pub mod pipeline;
pub mod preview;
pub mod renderer;
pub mod resources;
pub mod stats;
pub mod texture;
pub mod uniforms;

pub use capture::{capture_frame, CaptureOptions, CaptureSummary};
pub use device::{GpuContext, GpuFault};
pub use error::RenderError;
pub use output::{write_image, OutputImage, OutputKind};
pub use passes::{FramePass, PassRecording};
pub use preview::{default_preview_light, PreviewMesh, PreviewModel, PreviewView};
pub use renderer::{
    pipeline_defines, shadow_depth_format, Renderer, RendererCounters, DEPTH_FORMAT,
};
pub use resources::{DebugView, RenderOptions, SceneResources};
pub use stats::FrameStats;
