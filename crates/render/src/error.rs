//! Renderer errors.

use crate::device::SOFTWARE_ADAPTER_PACKAGE;

/// An error preparing or rendering a frame. `Display` is the one-paragraph user message.
#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    /// No adapter matched (or none exists).
    #[error("{}", no_adapter_message(wanted, available))]
    NoAdapter {
        /// The `WGPU_ADAPTER_NAME` filter, if any.
        wanted: Option<String>,
        /// Adapters that do exist.
        available: Vec<String>,
    },
    /// The device could not be opened or failed.
    #[error("GPU device error: {0}")]
    Device(String),
    /// The device was lost (a driver reset, a removed GPU, or `Device::destroy`) during work.
    #[error(
        "the GPU device was lost ({0}); the render did not finish. The driver may have reset \
         the GPU (after a frame that ran too long, or a driver fault) or the GPU was removed: \
         run again, at a smaller --width/--height or with --msaa 1 if it happens again"
    )]
    DeviceLost(String),
    /// The GPU ran out of memory creating a resource or running a frame.
    #[error(
        "the GPU ran out of memory ({0}); the render did not finish. Render at a smaller \
         --width/--height, with --msaa 1, or with smaller shadow maps and textures"
    )]
    OutOfMemory(String),
    /// wgpu rejected a resource or command (a validation or internal error): a renderer bug
    /// or an input that reached the GPU without being checked.
    #[error(
        "the GPU rejected the render's commands: {0}. This is a bug in Penumbra (an input it \
         should have refused with a message): please report it with the scene or graph"
    )]
    Gpu(String),
    /// A scene, mesh or texture failed to load.
    #[error(transparent)]
    Scene(#[from] penumbra_scene::SceneError),
    /// A shader failed to load or compile.
    #[error(transparent)]
    Shader(#[from] penumbra_shader::ShaderError),
    /// A scene refers to something invalid for rendering (unknown property, keyword, ...).
    #[error("{0}")]
    Invalid(String),
    /// Writing an output file failed.
    #[error("{path}: cannot write the output: {message}")]
    Output {
        /// The output file.
        path: String,
        /// What went wrong.
        message: String,
    },
}

fn no_adapter_message(wanted: &Option<String>, available: &[String]) -> String {
    let found = if available.is_empty() {
        "no GPU adapters were found".to_string()
    } else {
        format!("the adapters found are: {}", available.join(", "))
    };
    let head = match wanted {
        Some(name) => format!("no GPU adapter matches WGPU_ADAPTER_NAME=\"{name}\"; {found}."),
        None => format!("no usable GPU adapter: {found}."),
    };
    format!(
        "{head} Set WGPU_ADAPTER_NAME to part of one of those names, or install a software adapter \
         (Debian: `apt-get install {SOFTWARE_ADAPTER_PACKAGE}` gives lavapipe for Vulkan)."
    )
}
