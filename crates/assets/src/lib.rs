//! Penumbra's CPU half of rendering: a [`Scene`] turned into the [`PreparedScene`] a renderer
//! draws, with every shader reference resolved (shader graphs compiled to the same
//! [`ShaderAsset`] a `.shader.toml` gives), materials built, meshes and images loaded.
//!
//! This crate sits above the graph compiler and beside the renderer: the CLI and the editor
//! prepare scenes here and hand them to `penumbra-render`, which never sees a graph.
//!
//! ```no_run
//! let scene = penumbra_scene::Scene::load(std::path::Path::new("examples/scenes/demo.scene.toml"))?;
//! let prepared = penumbra_assets::prepare(scene)?;
//! println!("{} draws, {} shaders", prepared.draws.len(), prepared.shaders.len());
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

#![warn(missing_docs)]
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

use std::collections::BTreeSet;
use std::path::Path;

use penumbra_scene::{Scene, ShaderRef};
pub use penumbra_shader::{LoadedShader, PreparedScene};
use penumbra_shader::{ShaderAsset, ShaderError, ShaderSource, StandardShaders, VariantKey};

/// An error preparing a scene or loading a shader. `Display` is the user message (file, place, fix).
#[derive(Debug, thiserror::Error)]
pub enum AssetError {
    /// A shader, material or mesh of the scene failed.
    #[error(transparent)]
    Shader(#[from] ShaderError),
    /// A shader graph failed to load or compile (every error of the graph, each with its node).
    #[error(transparent)]
    Graph(#[from] penumbra_graph::GraphErrors),
    /// A scene file failed to load.
    #[error(transparent)]
    Scene(#[from] penumbra_scene::SceneError),
}

/// Every kind of shader reference: built-in shaders, `.shader.toml` files and shader graphs.
pub struct AllShaders;

impl ShaderSource for AllShaders {
    fn load(&mut self, reference: &ShaderRef) -> Result<LoadedShader, ShaderError> {
        match reference {
            // The graph's errors keep their own formatting (file, node id and port).
            ShaderRef::Graph(path) => penumbra_graph::compile_file(path)
                .map(loaded_graph)
                .map_err(|e| ShaderError::Scene(e.to_string())),
            other => StandardShaders.load(other),
        }
    }
}

/// A compiled graph as a shader for materials.
pub fn loaded_graph(compiled: penumbra_graph::CompiledGraph) -> LoadedShader {
    LoadedShader {
        asset: std::sync::Arc::new(compiled.asset),
        default_keywords: compiled.default_keywords,
    }
}

/// Prepares a scene for rendering: shaders resolved (graphs compiled), materials built,
/// meshes and images loaded.
pub fn prepare(scene: Scene) -> Result<PreparedScene, AssetError> {
    Ok(penumbra_shader::prepare_scene(scene, &mut AllShaders)?)
}

/// Loads a scene file and prepares it.
pub fn load(path: &Path) -> Result<PreparedScene, AssetError> {
    prepare(Scene::load(path)?)
}

/// Loads a shader reference: a built-in name, a `.shader.toml` file, or a `.graph.json` graph.
pub fn load_shader(reference: &ShaderRef) -> Result<LoadedShader, AssetError> {
    match reference {
        ShaderRef::Graph(path) => Ok(loaded_graph(penumbra_graph::compile_file(path)?)),
        other => Ok(StandardShaders.load(other)?),
    }
}

/// Resolves a shader named on a command line: a path ending in `.graph.json` is a graph, one
/// ending in `.toml` (or any existing file) a `.shader.toml`, anything else a built-in name.
pub fn shader_reference(name: &str) -> ShaderRef {
    if name.ends_with(".graph.json") {
        ShaderRef::Graph(name.into())
    } else if name.ends_with(".toml") || Path::new(name).exists() {
        ShaderRef::File(name.into())
    } else {
        ShaderRef::Builtin(name.into())
    }
}

/// The variants of pass `pass` of `asset` that a prepared scene's materials using that shader
/// draw with (their keywords plus the pipeline's), sorted: the same selection the renderer makes.
pub fn used_variants(
    prepared: &PreparedScene,
    asset: &ShaderAsset,
    pass: usize,
) -> Vec<VariantKey> {
    let used: BTreeSet<VariantKey> = prepared
        .materials
        .iter()
        .filter(|m| same_shader(&m.material.shader, asset))
        .map(|m| prepared.material_variant(m, pass))
        .collect();
    used.into_iter().collect()
}

fn same_shader(a: &ShaderAsset, b: &ShaderAsset) -> bool {
    let canonical = |p: &Path| p.canonicalize().unwrap_or_else(|_| p.to_path_buf());
    match (&a.source, &b.source) {
        (Some(x), Some(y)) => canonical(x) == canonical(y) && a.passes.len() == b.passes.len(),
        _ => a == b,
    }
}
