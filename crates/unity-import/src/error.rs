//! The importer's error: the file, the place in it, and what to do.

use std::fmt;
use std::path::{Path, PathBuf};

/// An import that could not produce a graph. Nothing is written when this is returned.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub struct ImportError {
    /// The file the problem is in.
    pub path: PathBuf,
    /// Where in it: `line:column`, an entry (`m_SerializableNodes[3]`), or a node.
    pub place: Option<String>,
    /// What is wrong and how to fix it.
    pub message: String,
}

impl ImportError {
    /// An error in `path` at `place`.
    pub fn new(path: &Path, place: Option<String>, message: impl Into<String>) -> ImportError {
        ImportError {
            path: path.to_path_buf(),
            place,
            message: message.into(),
        }
    }
}

impl fmt::Display for ImportError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match &self.place {
            Some(p) => write!(f, "{}:{p}: {}", self.path.display(), self.message),
            None => write!(f, "{}: {}", self.path.display(), self.message),
        }
    }
}
