//! Scene errors: each names the file and place, what was expected, and the fix.

use std::path::{Path, PathBuf};

/// An error loading a scene, mesh or texture. `Display` is the one-paragraph user message.
#[derive(Debug, thiserror::Error)]
pub enum SceneError {
    /// A file could not be read.
    #[error("{}: cannot read the file: {source}. Check that the path exists and is readable.", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// The file was read but its contents are wrong.
    #[error("{}{}: {message}", path.display(), location.map(|(l, c)| format!(":{l}:{c}")).unwrap_or_default())]
    Invalid {
        /// The file.
        path: PathBuf,
        /// 1-based line and column, when known.
        location: Option<(usize, usize)>,
        /// What was wrong and how to fix it.
        message: String,
    },
}

impl SceneError {
    /// An I/O error on `path`.
    pub fn io(path: &Path, source: std::io::Error) -> Self {
        SceneError::Io {
            path: path.to_path_buf(),
            source,
        }
    }

    /// An invalid-content error.
    pub fn invalid(
        path: &Path,
        location: Option<(usize, usize)>,
        message: impl Into<String>,
    ) -> Self {
        SceneError::Invalid {
            path: path.to_path_buf(),
            location,
            message: message.into(),
        }
    }
}
