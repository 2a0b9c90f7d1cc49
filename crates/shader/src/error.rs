//! Shader errors: each names the file and place (line:column, keyword set) and the fix.

use std::path::PathBuf;

/// An error loading or compiling a shader. `Display` is the one-paragraph user message.
#[derive(Debug, thiserror::Error)]
pub enum ShaderError {
    /// A file could not be read.
    #[error("{}: cannot read the file: {source}. Check that the path exists and is readable.", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// The shader file's contents are wrong.
    #[error("{}{}: {message}", path.display(), location.map(|(l, c)| format!(":{l}:{c}")).unwrap_or_default())]
    Invalid {
        /// The file.
        path: PathBuf,
        /// 1-based line and column, when known.
        location: Option<(usize, usize)>,
        /// What was wrong and how to fix it.
        message: String,
    },
    /// WGSL of one variant failed to compose or validate.
    #[error("{file}{}: WGSL error in pass `{pass}` with keywords [{keywords}]: {message}", location.map(|(l, c)| format!(":{l}:{c}")).unwrap_or_default())]
    Wgsl {
        /// The WGSL file (or a generated name).
        file: String,
        /// 1-based line and column in that file, when known.
        location: Option<(usize, usize)>,
        /// The pass.
        pass: String,
        /// The variant's keywords, space-separated.
        keywords: String,
        /// naga's message, with the fix where one is known.
        message: String,
    },
    /// A scene's use of a shader is wrong (an unknown property or keyword on a material, a
    /// missing mesh or material); the message names the scene file and line.
    #[error("{0}")]
    Scene(String),
    /// A scene's mesh or texture failed to load.
    #[error(transparent)]
    Asset(#[from] penumbra_scene::SceneError),
}
