//! The project folder: path confinement (no `..`, no absolute paths, no symlinks leading out),
//! the file listing, file versions, and a [`FileSource`] the compiler reads through.

use std::path::{Component, Path, PathBuf};

use penumbra_graph::FileSource;
use serde::Serialize;

use crate::ApiError;

/// The project folder every request is confined to.
#[derive(Debug, Clone)]
pub struct Project {
    /// The folder, canonicalized (symlinks resolved), so prefix checks are exact.
    pub root: PathBuf,
}

/// The project's files by kind, as paths relative to the project folder with `/` separators.
#[derive(Debug, Clone, Default, Serialize, PartialEq)]
pub struct Listing {
    /// `*.graph.json`.
    pub graphs: Vec<String>,
    /// `*.subgraph.json`.
    pub subgraphs: Vec<String>,
    /// `*.png`, `*.exr`, `*.jpg`.
    pub textures: Vec<String>,
    /// `*.scene.toml`.
    pub scenes: Vec<String>,
    /// `*.gltf`, `*.glb`.
    pub meshes: Vec<String>,
}

/// Folders the listing skips: build outputs and dependencies, never project content.
const SKIPPED_DIRS: &[&str] = &["target", "node_modules", ".git", "dist"];

impl Project {
    /// Opens a project folder.
    pub fn new(root: &Path) -> std::io::Result<Project> {
        Ok(Project {
            root: root.canonicalize()?,
        })
    }

    /// A request's relative path to an absolute path inside the project. Refuses empty,
    /// absolute and `..` paths, and any path whose existing part resolves (through symlinks)
    /// outside the project.
    pub fn resolve(&self, rel: &str) -> Result<PathBuf, ApiError> {
        let refuse = |why: &str| {
            ApiError::forbidden(format!(
                "path `{rel}` is refused: {why}; give a path relative to the project folder {}",
                self.root.display()
            ))
        };
        if rel.is_empty() {
            return Err(refuse("it is empty"));
        }
        if rel.contains('\\') || rel.contains('\0') {
            return Err(refuse("it contains a backslash or NUL"));
        }
        let path = Path::new(rel);
        for c in path.components() {
            match c {
                Component::Normal(_) | Component::CurDir => {}
                Component::ParentDir => return Err(refuse("`..` leaves the project")),
                Component::RootDir | Component::Prefix(_) => {
                    return Err(refuse("absolute paths are not allowed"))
                }
            }
        }
        let joined = self.root.join(path);
        if !self.contains(&joined) {
            return Err(refuse("it leads out of the project (a symlink)"));
        }
        Ok(joined)
    }

    /// Whether `path` (absolute), or the nearest of its ancestors that exists, resolves inside
    /// the project.
    pub fn contains(&self, path: &Path) -> bool {
        let mut existing = path.to_path_buf();
        loop {
            match existing.canonicalize() {
                Ok(real) => return real.starts_with(&self.root),
                Err(_) => {
                    // A dangling symlink is refused, since it may point anywhere later.
                    if existing.symlink_metadata().is_ok() || !existing.pop() {
                        return false;
                    }
                }
            }
        }
    }

    /// The path relative to the project, with `/` separators.
    pub fn relative(&self, path: &Path) -> String {
        path.strip_prefix(&self.root)
            .unwrap_or(path)
            .components()
            .map(|c| c.as_os_str().to_string_lossy().into_owned())
            .collect::<Vec<_>>()
            .join("/")
    }

    /// Every graph, sub graph, texture, scene and mesh of the project (symlinks that lead out
    /// are skipped), sorted.
    pub fn list(&self) -> Listing {
        let mut listing = Listing::default();
        let mut stack = vec![self.root.clone()];
        while let Some(dir) = stack.pop() {
            let Ok(entries) = std::fs::read_dir(&dir) else {
                continue;
            };
            for entry in entries.flatten() {
                let path = entry.path();
                if !self.contains(&path) {
                    continue;
                }
                let name = entry.file_name().to_string_lossy().into_owned();
                if path.is_dir() {
                    if !SKIPPED_DIRS.contains(&name.as_str()) && !name.starts_with('.') {
                        stack.push(path);
                    }
                    continue;
                }
                let rel = self.relative(&path);
                let lower = name.to_lowercase();
                if lower.ends_with(".subgraph.json") {
                    listing.subgraphs.push(rel);
                } else if lower.ends_with(".graph.json") {
                    listing.graphs.push(rel);
                } else if lower.ends_with(".png")
                    || lower.ends_with(".exr")
                    || lower.ends_with(".jpg")
                {
                    listing.textures.push(rel);
                } else if lower.ends_with(".scene.toml") {
                    listing.scenes.push(rel);
                } else if lower.ends_with(".gltf") || lower.ends_with(".glb") {
                    listing.meshes.push(rel);
                }
            }
        }
        for list in [
            &mut listing.graphs,
            &mut listing.subgraphs,
            &mut listing.textures,
            &mut listing.scenes,
            &mut listing.meshes,
        ] {
            list.sort();
        }
        listing
    }
}

/// A file's version: a hash of its bytes (saves are refused when the file on disk no longer
/// has the version the page loaded).
pub fn version_of(bytes: &[u8]) -> String {
    format!("{:016x}", crate::previews::content_hash(&[bytes]))
}

/// Reads files for the compiler (sub graphs, custom-function files, textures) only inside the
/// project.
pub struct ConfinedFiles<'a> {
    /// The project.
    pub project: &'a Project,
}

impl FileSource for ConfinedFiles<'_> {
    fn read(&self, path: &Path) -> std::io::Result<String> {
        if !self.project.contains(path) {
            return Err(std::io::Error::new(
                std::io::ErrorKind::PermissionDenied,
                format!(
                    "{} is outside the project folder {}",
                    path.display(),
                    self.project.root.display()
                ),
            ));
        }
        std::fs::read_to_string(path)
    }
    fn exists(&self, path: &Path) -> bool {
        self.project.contains(path) && path.exists()
    }
}
