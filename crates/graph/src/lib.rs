//! Penumbra shader graphs: the `.graph.json` format (docs/graph-format.md), the node library
//! with Unity Shader Graph's names and math (docs/nodes.md), type resolution, and WGSL
//! generation to the same `penumbra_shader::ShaderAsset` a `.shader.toml` describes.
//!
//! ```no_run
//! let compiled = penumbra_graph::compile_file("examples/graphs/cel/cel.graph.json".as_ref())?;
//! let asset = &compiled.asset; // passes ForwardLit + ShadowCaster, keywords, WGSL
//! # Ok::<(), penumbra_graph::GraphErrors>(())
//! ```
//!
//! Everything runs on the CPU. Previews of single nodes ([`compile_preview`]) are ordinary
//! `Unlit` shader assets that the renderer draws like any other; [`compile_preview_uniforms`]
//! reads their node constants from the material block instead, so an edited constant is a
//! buffer write ([`PreviewConstants::pack`]), not a new shader.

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
// GraphError carries the file, place, node, port and message a user needs; boxing it everywhere
// would only obscure the code.
#![allow(clippy::result_large_err)]

pub mod codegen;
pub mod compile;
pub mod custom;
pub mod error;
pub mod eval;
pub mod export;
pub mod expression;
pub mod format;
pub mod helpers;
pub mod master;
pub mod nodes;
pub mod preview;
pub mod resolve;
pub mod subgraph;
pub mod test_support;
pub mod types;

use std::path::{Component, Path, PathBuf};
use std::sync::Arc;

pub use compile::{
    check, compile_main_preview_uniforms, compile_preview_uniforms, compile_variant, CheckReport,
    CompileOptions, CompiledGraph, PreviewOptions, UniformPreview,
};
pub use error::{ErrorKind, GraphError, GraphErrors};
pub use eval::EvalContext;
pub use export::{ExportTarget, ExportedFile};
pub use format::{GraphDocument, GraphKind};
pub use preview::{PreviewConstant, PreviewConstants};
pub use resolve::ResolvedGraph;
pub use types::{Value, ValueType};

/// Where graph, sub-graph, custom-function and texture files are read from (the file system,
/// or an editor's unsaved buffers).
pub trait FileSource {
    /// Reads a text file.
    fn read(&self, path: &Path) -> std::io::Result<String>;
    /// Whether a file exists (texture defaults).
    fn exists(&self, path: &Path) -> bool;
}

/// The file system.
#[derive(Debug, Clone, Copy, Default)]
pub struct FsFiles;

impl FileSource for FsFiles {
    fn read(&self, path: &Path) -> std::io::Result<String> {
        std::fs::read_to_string(path)
    }
    fn exists(&self, path: &Path) -> bool {
        path.exists()
    }
}

/// In-memory files (tests, editors): path to contents. Paths are compared after
/// [`normalize_path`].
impl FileSource for std::collections::HashMap<PathBuf, String> {
    fn read(&self, path: &Path) -> std::io::Result<String> {
        let path = normalize_path(path);
        self.iter()
            .find(|(p, _)| normalize_path(p) == path)
            .map(|(_, t)| t.clone())
            .ok_or_else(|| std::io::Error::new(std::io::ErrorKind::NotFound, "no such file"))
    }
    fn exists(&self, path: &Path) -> bool {
        let path = normalize_path(path);
        self.keys().any(|p| normalize_path(p) == path)
    }
}

/// Removes `.` and resolves `..` lexically (no file-system access).
pub fn normalize_path(path: &Path) -> PathBuf {
    let mut out = PathBuf::new();
    for c in path.components() {
        match c {
            Component::CurDir => {}
            Component::ParentDir => {
                if !out.pop() {
                    out.push("..");
                }
            }
            other => out.push(other.as_os_str()),
        }
    }
    out
}

/// Parses and resolves graph text (`path` names it and anchors relative paths); sub graphs and
/// custom-function files are read through `files`. Returns every error at once.
pub fn parse(
    text: &str,
    path: &Path,
    files: &dyn FileSource,
) -> Result<Arc<ResolvedGraph>, GraphErrors> {
    let doc = GraphDocument::parse(text, path)?;
    let mut loader = resolve::Loader::new(files);
    let (graph, errors) = resolve::resolve(doc, &mut loader);
    if errors.is_empty() {
        Ok(Arc::new(graph))
    } else {
        Err(GraphErrors(errors))
    }
}

/// Loads and resolves a graph file through `files`.
pub fn load_with(path: &Path, files: &dyn FileSource) -> Result<Arc<ResolvedGraph>, GraphErrors> {
    let text = files.read(path).map_err(|e| {
        GraphError::new(
            ErrorKind::Io,
            path,
            format!("cannot read the graph ({e}); check that the path exists"),
        )
    })?;
    parse(&text, path, files)
}

/// Loads and resolves a graph file from disk.
pub fn load(path: &Path) -> Result<Arc<ResolvedGraph>, GraphErrors> {
    load_with(path, &FsFiles)
}

/// Compiles a resolved lit or unlit graph to a shader asset.
pub fn compile(graph: &Arc<ResolvedGraph>) -> Result<CompiledGraph, GraphErrors> {
    compile::compile_with(graph, CompileOptions::default())
}

/// Compiles with options (e.g. the editor's main preview with `SHADERGRAPH_PREVIEW`).
pub fn compile_with(
    graph: &Arc<ResolvedGraph>,
    options: CompileOptions,
) -> Result<CompiledGraph, GraphErrors> {
    compile::compile_with(graph, options)
}

/// **The renderer's entry point**: a `.graph.json` path to a shader asset (plus the keywords
/// its materials start with). Every error of the graph is in the `Err`.
pub fn compile_file(path: &Path) -> Result<CompiledGraph, GraphErrors> {
    compile(&load(path)?)
}

/// A preview of node `node`'s first output: an `Unlit` pass that outputs the value as Shader
/// Graph's preview colour (float grey, vector2 red-green, vector3/4 colour), with
/// `SHADERGRAPH_PREVIEW` defined. See [`compile_preview_with`] for a port or exact alpha.
pub fn compile_preview(
    graph: &Arc<ResolvedGraph>,
    node: &str,
) -> Result<CompiledGraph, GraphErrors> {
    compile::compile_preview_with(
        graph,
        PreviewOptions {
            node,
            port: None,
            keep_alpha: false,
        },
    )
}

/// A preview with options.
pub fn compile_preview_with(
    graph: &Arc<ResolvedGraph>,
    options: PreviewOptions<'_>,
) -> Result<CompiledGraph, GraphErrors> {
    compile::compile_preview_with(graph, options)
}

/// A grid of previews in one pass (see [`compile::compile_preview_grid`]).
pub fn compile_preview_grid(
    graph: &Arc<ResolvedGraph>,
    outputs: &[(&str, &str)],
    columns: u32,
    keep_alpha: bool,
) -> Result<CompiledGraph, GraphErrors> {
    compile::compile_preview_grid(graph, outputs, columns, keep_alpha)
}

/// The main preview: the whole graph with `SHADERGRAPH_PREVIEW` defined.
pub fn compile_main_preview(graph: &Arc<ResolvedGraph>) -> Result<CompiledGraph, GraphErrors> {
    compile::compile_with(
        graph,
        CompileOptions {
            preview: true,
            uniform_constants: false,
        },
    )
}

/// Loads, compiles and validates every variant of a graph file (`penumbra graph check`).
pub fn check_file(path: &Path) -> Result<(CompiledGraph, CheckReport), GraphErrors> {
    let compiled = compile_file(path)?;
    let mut compiler = penumbra_shader::ShaderCompiler::new()
        .map_err(|e| GraphErrors::from(GraphError::new(ErrorKind::Wgsl, path, e.to_string())))?;
    let report = check(&compiled, &mut compiler)?;
    Ok((compiled, report))
}

/// Exports the variant of `pass` selected by `keywords` with a naga backend.
pub fn export(
    compiled: &CompiledGraph,
    pass: &str,
    keywords: &[String],
    target: ExportTarget,
    compiler: &mut penumbra_shader::ShaderCompiler,
) -> Result<Vec<ExportedFile>, GraphErrors> {
    let g = &compiled.graph;
    let Some(pass_desc) = compiled.asset.passes.iter().find(|p| p.name == pass) else {
        let names: Vec<&str> = compiled
            .asset
            .passes
            .iter()
            .map(|p| p.name.as_str())
            .collect();
        return Err(GraphError::new(
            ErrorKind::Invalid,
            &g.doc.path,
            format!(
                "the graph has no pass `{pass}`; its passes are {}",
                names.join(", ")
            ),
        )
        .into());
    };
    let declared = pass_desc.declared_keywords();
    if let Some(bad) = keywords.iter().find(|k| !declared.contains(*k)) {
        return Err(GraphError::new(
            ErrorKind::Invalid,
            &g.doc.path,
            format!(
                "pass `{pass}` declares no keyword `{bad}`; its keywords are {}",
                if declared.is_empty() {
                    "none".to_string()
                } else {
                    declared.iter().cloned().collect::<Vec<_>>().join(", ")
                }
            ),
        )
        .into());
    }
    let enabled = keywords.iter().cloned().collect();
    let (_, variant) = compile_variant(compiled, pass_desc, &enabled, compiler)?;
    let mut entries = vec![(naga::ShaderStage::Vertex, pass_desc.vertex_entry.clone())];
    if let Some(f) = &pass_desc.fragment_entry {
        entries.push((naga::ShaderStage::Fragment, f.clone()));
    }
    export::export_module(&variant.module, &entries, target).map_err(|m| {
        GraphError::new(ErrorKind::Wgsl, &g.doc.path, format!("pass `{pass}`: {m}")).into()
    })
}

/// A one-node unlit graph (node id `node`) with constant inputs, for testing a node's formula:
/// compile it with [`compile_preview_with`] (`keep_alpha: true` for exact vector4 readback) and
/// compare the rendered value with [`ResolvedGraph::evaluate`]`("node", port, ctx)`.
///
/// `settings` are the node's plain fields (`{"mode": "Overlay"}`); `inputs` are constants by
/// port name. Nodes with a required texture input (`Texture`, `Heightmap`) get a white texture
/// property `_Texture` connected to it.
pub fn single_node_graph(
    node_type: &str,
    settings: serde_json::Map<String, serde_json::Value>,
    inputs: &[(&str, Value)],
) -> Result<Arc<ResolvedGraph>, GraphErrors> {
    // A node with a required texture input gets the white texture property.
    let spec =
        nodes::node_def(node_type).and_then(|d| (d.build)(&nodes::Settings::new(&settings)).ok());
    let required = |ty: ValueType| {
        spec.as_ref().and_then(|spec| {
            spec.inputs
                .iter()
                .find(|p| {
                    p.ty == nodes::PortType::Fixed(ty) && p.default == nodes::PortDefault::Required
                })
                .map(|p| p.name.clone())
        })
    };
    let needs_texture = required(ValueType::Texture2D);
    // A node with a required cubemap input gets the white cubemap property.
    let needs_cube = required(ValueType::Cubemap);
    let mut node = settings;
    node.insert("id".into(), "node".into());
    node.insert("type".into(), node_type.into());
    let constants: serde_json::Map<String, serde_json::Value> = inputs
        .iter()
        .map(|(p, v)| (p.to_string(), v.to_json()))
        .collect();
    node.insert("inputs".into(), serde_json::Value::Object(constants));
    let mut nodes = vec![serde_json::Value::Object(node)];
    let mut edges = Vec::new();
    if let Some(port) = needs_texture {
        nodes
            .push(serde_json::json!({"id": "texture", "type": "Property", "property": "_Texture"}));
        edges.push(serde_json::json!({"from": "texture.Out", "to": format!("node.{port}")}));
    }
    if let Some(port) = needs_cube {
        nodes.push(serde_json::json!({"id": "cube", "type": "Property", "property": "_Cube"}));
        edges.push(serde_json::json!({"from": "cube.Out", "to": format!("node.{port}")}));
    }
    let doc = serde_json::json!({
        "format": 1,
        "kind": "unlit",
        "name": format!("{node_type} test"),
        "properties": [
            {"name": "Texture", "reference": "_Texture", "type": "texture2d", "default": "white"},
            {"name": "Cube", "reference": "_Cube", "type": "cubemap", "default": "white"}
        ],
        "nodes": nodes,
        "edges": edges,
    });
    let text = format!("{doc:#}");
    parse(&text, Path::new("single_node.graph.json"), &FsFiles)
}
