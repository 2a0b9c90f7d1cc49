//! Penumbra's wgpu renderer: the headless device, GPU resources for a scene, the shadow-caster
//! and forward passes, tonemapping and readback.

pub mod capture;
mod capture_page;
pub mod cascades;
pub mod device;
pub mod error;
pub mod material;
pub mod mesh;
pub mod pipeline;
pub mod preview;
pub mod renderer;
pub mod texture;
pub mod uniforms;

pub use capture::{capture_frame, CaptureOptions, CaptureSummary};
pub use device::GpuContext;
pub use error::RenderError;
pub use material::{Material, MaterialValue};
pub use renderer::{
    write_image, DebugView, FramePass, FrameStats, OutputImage, OutputKind, RenderOptions,
    SceneRenderer,
};
