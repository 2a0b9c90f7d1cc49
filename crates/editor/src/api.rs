//! The HTTP API (docs/editor.md lists each call) and the page's static files.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::{Duration, Instant};

use axum::extract::rejection::JsonRejection;
use axum::extract::ws::{Message, WebSocket, WebSocketUpgrade};
use axum::extract::{FromRequest, Path as UrlPath, Query, Request, State as AxumState};
use axum::http::{header, StatusCode};
use axum::response::{IntoResponse, Response};
use axum::routing::{get, post};
use axum::{Json, Router};
use penumbra_graph::compile::compile_with;
use penumbra_graph::resolve::{resolve, Loader, ResolvedGraph, Source};
use penumbra_graph::{CompileOptions, ExportTarget, GraphDocument, GraphError, GraphKind};
use serde::{Deserialize, Serialize};
use serde_json::Value;

use crate::canonical::to_canonical;
use crate::previews::{MeshChoice, PreviewSpec};
use crate::project::{version_of, ConfinedFiles};
use crate::{ApiError, State, BODY_LIMIT};

type Shared = AxumState<Arc<State>>;
type ApiResult<T> = Result<Json<T>, ApiError>;

/// A JSON body whose rejections (bad JSON, too large, wrong content type) are JSON errors too.
pub struct Body<T>(pub T);

impl<S: Send + Sync, T: serde::de::DeserializeOwned> FromRequest<S> for Body<T> {
    type Rejection = ApiError;
    async fn from_request(req: Request, state: &S) -> Result<Self, ApiError> {
        match Json::<T>::from_request(req, state).await {
            Ok(Json(v)) => Ok(Body(v)),
            Err(rejection) => {
                let status = rejection.status();
                let message = match &rejection {
                    JsonRejection::BytesRejection(_) if status == StatusCode::PAYLOAD_TOO_LARGE => {
                        format!("the request body is over the limit of {BODY_LIMIT} bytes")
                    }
                    _ => format!(
                        "the request body is not what this call takes: {}",
                        rejection.body_text()
                    ),
                };
                Err(ApiError::new(status, message))
            }
        }
    }
}

/// The router with every route, the security checks and the body limit.
pub fn router(state: Arc<State>) -> Router {
    Router::new()
        .route("/", get(index))
        .route("/api/project", get(project))
        .route("/api/graph", get(load_graph))
        .route("/api/nodes", get(nodes))
        .route("/api/check", post(check))
        .route("/api/connect", post(connect))
        .route("/api/compatible", post(compatible))
        .route("/api/compile", post(compile))
        .route("/api/previews", post(previews))
        .route("/api/preview/{key}", get(preview_image))
        .route("/api/save", post(save))
        .route("/api/new", post(new_graph))
        .route("/api/events", get(events))
        .fallback(get(static_file))
        .layer(axum::extract::DefaultBodyLimit::max(BODY_LIMIT))
        .layer(axum::middleware::from_fn_with_state(
            state.clone(),
            crate::security::guard,
        ))
        .layer(tower_http::catch_panic::CatchPanicLayer::custom(
            |_: Box<dyn std::any::Any + Send>| {
                ApiError::new(
                    StatusCode::INTERNAL_SERVER_ERROR,
                    "the server hit a bug handling this request (it keeps serving); please report it with the graph",
                )
                .into_response()
            },
        ))
        .with_state(state)
}

// ---- the page ---------------------------------------------------------------------------------

async fn index(state: Shared) -> Response {
    serve_file(&state.page.join("index.html")).await
}

async fn static_file(state: Shared, uri: axum::http::Uri) -> Response {
    match page_file(&state.page, uri.path()) {
        Ok(path) => serve_file(&path).await,
        Err(e) => e.into_response(),
    }
}

/// The file of the built page at `page` that a request's URI path names; refuses `..`, empty
/// components and backslashes, so nothing outside the page folder is served.
pub fn page_file(page: &Path, uri_path: &str) -> Result<PathBuf, ApiError> {
    let rel = uri_path.trim_start_matches('/');
    if rel.split('/').any(|c| c == ".." || c.is_empty()) || rel.contains('\\') {
        return Err(ApiError::not_found(format!("no file `{rel}`")));
    }
    Ok(page.join(rel))
}

async fn serve_file(path: &Path) -> Response {
    let Ok(bytes) = tokio::fs::read(path).await else {
        return ApiError::not_found(format!("no file `{}` in the built page", path.display()))
            .into_response();
    };
    let mime = match path.extension().and_then(|e| e.to_str()).unwrap_or("") {
        "html" => "text/html; charset=utf-8",
        "js" => "text/javascript; charset=utf-8",
        "css" => "text/css; charset=utf-8",
        "svg" => "image/svg+xml",
        "png" => "image/png",
        "json" => "application/json",
        _ => "application/octet-stream",
    };
    ([(header::CONTENT_TYPE, mime)], bytes).into_response()
}

// ---- project, graphs, metadata ----------------------------------------------------------------

#[derive(Serialize)]
struct ProjectInfo {
    root: String,
    open: Option<String>,
    adapter: Option<String>,
    #[serde(flatten)]
    listing: crate::project::Listing,
}

async fn project(state: Shared) -> ApiResult<ProjectInfo> {
    let s = state.clone();
    let listing = tokio::task::spawn_blocking(move || s.project.list())
        .await
        .map_err(|e| ApiError::new(StatusCode::INTERNAL_SERVER_ERROR, e.to_string()))?;
    Ok(Json(ProjectInfo {
        root: state.project.root.display().to_string(),
        open: state.open.clone(),
        adapter: state.previews.adapter(),
        listing,
    }))
}

#[derive(Deserialize)]
struct PathQuery {
    path: String,
}

/// A loaded graph.
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
pub struct Loaded {
    /// Relative to the project.
    pub path: String,
    /// The file's text.
    pub text: String,
    /// The document.
    pub doc: Value,
    /// The file's version (hash of its bytes).
    pub version: String,
}

fn graph_path(state: &State, rel: &str) -> Result<PathBuf, ApiError> {
    if !(rel.ends_with(".graph.json") || rel.ends_with(".subgraph.json")) {
        return Err(ApiError::bad_request(format!(
            "`{rel}` is not a graph: graph files end in .graph.json or .subgraph.json"
        )));
    }
    state.project.resolve(rel)
}

fn read_graph(state: &State, rel: &str) -> Result<Loaded, ApiError> {
    let path = graph_path(state, rel)?;
    let bytes = std::fs::read(&path)
        .map_err(|e| ApiError::not_found(format!("{rel}: cannot read ({e})")))?;
    let text = String::from_utf8(bytes.clone()).map_err(|_| {
        ApiError::new(
            StatusCode::UNPROCESSABLE_ENTITY,
            format!("{rel}: not UTF-8 text"),
        )
    })?;
    let doc: Value = serde_json::from_str(&text).map_err(|e| {
        ApiError::new(
            StatusCode::UNPROCESSABLE_ENTITY,
            format!(
                "{rel}:{}:{}: not valid JSON ({e}); fix the file in a text editor, then reload",
                e.line(),
                e.column()
            ),
        )
    })?;
    if !doc.is_object() {
        return Err(ApiError::new(
            StatusCode::UNPROCESSABLE_ENTITY,
            format!("{rel}: a graph file holds one JSON object (see docs/graph-format.md)"),
        ));
    }
    Ok(Loaded {
        path: rel.to_string(),
        text,
        doc,
        version: version_of(&bytes),
    })
}

async fn load_graph(state: Shared, Query(q): Query<PathQuery>) -> ApiResult<Loaded> {
    Ok(Json(read_graph(&state, &q.path)?))
}

async fn nodes() -> Json<crate::metadata::NodeLibrary> {
    static LIBRARY: std::sync::OnceLock<crate::metadata::NodeLibrary> = std::sync::OnceLock::new();
    Json(LIBRARY.get_or_init(crate::metadata::node_library).clone())
}

// ---- check ------------------------------------------------------------------------------------

/// A graph as the page holds it (possibly unsaved).
#[derive(Deserialize)]
pub struct GraphRequest {
    /// The graph's file, relative to the project (anchors sub-graph and texture paths).
    pub path: String,
    /// The document.
    pub doc: Value,
}

/// One error or warning, placed.
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
pub struct Problem {
    /// `Cycle`, `TypeMismatch`, ... (`Warning` for warnings).
    pub kind: String,
    /// The node at fault.
    pub node: Option<String>,
    /// The port (or setting, slot).
    pub port: Option<String>,
    /// The file, relative to the project when inside it.
    pub file: String,
    /// line:column in the canonical text of the document.
    pub location: Option<(usize, usize)>,
    /// The message, as `penumbra graph check` prints it.
    pub message: String,
}

/// A node's resolved ports.
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
pub struct NodePorts {
    /// Inputs: name, resolved type, whether connected.
    pub inputs: Vec<ResolvedPort>,
    /// Outputs: name, resolved type.
    pub outputs: Vec<ResolvedPort>,
}

/// A resolved port.
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
pub struct ResolvedPort {
    /// The name.
    pub name: String,
    /// The resolved type (`vector3`).
    #[serde(rename = "type")]
    pub ty: String,
    /// Connected by an edge.
    pub connected: bool,
    /// The constant it uses when unconnected.
    pub value: Option<Value>,
    /// The binding it uses when unconnected (`UV0`).
    pub binding: Option<String>,
}

/// The check result.
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
pub struct CheckResult {
    /// Errors (empty: the graph compiles and every variant validates).
    pub errors: Vec<Problem>,
    /// Warnings.
    pub warnings: Vec<Problem>,
    /// Every node's resolved ports.
    pub nodes: BTreeMap<String, NodePorts>,
    /// (pass, variant count) when the graph compiled.
    pub passes: Vec<(String, usize)>,
    /// The master stack's slots (or the sub graph's outputs), in stage order.
    pub slots: Vec<SlotInfo>,
}

/// A master-stack slot or sub-graph output.
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
pub struct SlotInfo {
    /// Its name in files (`BaseColor`).
    pub name: String,
    /// Its type.
    #[serde(rename = "type")]
    pub ty: String,
    /// `vertex` or `fragment`.
    pub stage: String,
    /// Fed by an edge.
    pub connected: bool,
    /// Its constant when not connected.
    pub value: Option<Value>,
}

fn slots(graph: &ResolvedGraph) -> Vec<SlotInfo> {
    graph
        .slots
        .iter()
        .map(|s| SlotInfo {
            name: s.slot.name.clone(),
            ty: s.slot.ty.name().to_string(),
            stage: s.slot.stage.name().to_string(),
            connected: matches!(s.source, Some(Source::Edge { .. })),
            value: match &s.source {
                Some(Source::Constant(v)) => Some(v.to_json()),
                None => Some(s.slot.default.to_json()),
                _ => None,
            },
        })
        .collect()
}

/// A document parsed and resolved as the compiler sees it.
pub struct Resolved {
    /// The resolved graph (as far as it could be built).
    pub graph: Option<Arc<ResolvedGraph>>,
    /// Every error.
    pub errors: Vec<GraphError>,
}

/// Parses and resolves a page's document (in its canonical text, so line numbers match the
/// file the editor saves).
pub fn resolve_doc(state: &State, rel: &str, doc: &Value) -> Result<Resolved, ApiError> {
    let path = graph_path(state, rel)?;
    if !doc.is_object() {
        return Err(ApiError::new(
            StatusCode::UNPROCESSABLE_ENTITY,
            "`doc` must be a graph object (see docs/graph-format.md)",
        ));
    }
    let text = to_canonical(doc);
    let parsed = match GraphDocument::parse(&text, &path) {
        Ok(d) => d,
        Err(e) => {
            return Ok(Resolved {
                graph: None,
                errors: vec![e],
            })
        }
    };
    let files = ConfinedFiles {
        project: &state.project,
    };
    let mut loader = Loader::new(&files);
    let (graph, errors) = resolve(parsed, &mut loader);
    Ok(Resolved {
        graph: Some(Arc::new(graph)),
        errors,
    })
}

fn problem(state: &State, e: &GraphError) -> Problem {
    Problem {
        kind: format!("{:?}", e.kind),
        node: e.node.clone(),
        port: e.port.clone(),
        file: state.project.relative(&e.file),
        location: e.location,
        message: e.to_string(),
    }
}

fn warning(w: &str) -> Problem {
    // Warnings are text; the node they name is the first `node `id`` in them.
    let node = w
        .split("node `")
        .nth(1)
        .and_then(|r| r.split('`').next())
        .map(str::to_string);
    Problem {
        kind: "Warning".into(),
        node,
        port: None,
        file: String::new(),
        location: None,
        message: w.to_string(),
    }
}

fn ports(graph: &ResolvedGraph) -> BTreeMap<String, NodePorts> {
    let mut out = BTreeMap::new();
    for n in &graph.nodes {
        let Some(spec) = &n.spec else { continue };
        let inputs = spec
            .inputs
            .iter()
            .enumerate()
            .map(|(i, p)| {
                let source = n.inputs.get(i);
                ResolvedPort {
                    name: p.name.clone(),
                    ty: n
                        .input_types
                        .get(i)
                        .map(|t| t.name())
                        .unwrap_or("float")
                        .to_string(),
                    connected: matches!(source, Some(Source::Edge { .. })),
                    value: match source {
                        Some(Source::Constant(v)) => Some(v.to_json()),
                        _ => None,
                    },
                    binding: match source {
                        Some(Source::Binding(b)) => Some(b.name().to_string()),
                        _ => None,
                    },
                }
            })
            .collect();
        let outputs = spec
            .outputs
            .iter()
            .enumerate()
            .map(|(i, p)| ResolvedPort {
                name: p.name.clone(),
                ty: n
                    .output_types
                    .get(i)
                    .map(|t| t.name())
                    .unwrap_or("float")
                    .to_string(),
                connected: false,
                value: None,
                binding: None,
            })
            .collect();
        out.insert(n.id.clone(), NodePorts { inputs, outputs });
    }
    out
}

/// Checks a document as `penumbra graph check` does: every error at once, then (when it
/// compiles) every variant of every pass validated.
pub fn check_doc(
    state: &State,
    rel: &str,
    doc: &Value,
    validate: bool,
) -> Result<CheckResult, ApiError> {
    let resolved = resolve_doc(state, rel, doc)?;
    let mut result = CheckResult {
        errors: resolved.errors.iter().map(|e| problem(state, e)).collect(),
        warnings: Vec::new(),
        nodes: resolved.graph.as_deref().map(ports).unwrap_or_default(),
        passes: Vec::new(),
        slots: resolved.graph.as_deref().map(slots).unwrap_or_default(),
    };
    let Some(graph) = resolved.graph else {
        return Ok(result);
    };
    if !resolved.errors.is_empty() || graph.doc.kind == GraphKind::SubGraph {
        return Ok(result);
    }
    match compile_with(&graph, CompileOptions::default()) {
        Err(errors) => result
            .errors
            .extend(errors.0.iter().map(|e| problem(state, e))),
        Ok(compiled) => {
            result.warnings = compiled.warnings.iter().map(|w| warning(w)).collect();
            if validate {
                let mut compiler = penumbra_shader::ShaderCompiler::new()
                    .map_err(|e| ApiError::new(StatusCode::INTERNAL_SERVER_ERROR, e.to_string()))?;
                match penumbra_graph::check(&compiled, &mut compiler) {
                    Ok(report) => result.passes = report.passes,
                    Err(errors) => result
                        .errors
                        .extend(errors.0.iter().map(|e| problem(state, e))),
                }
            }
        }
    }
    Ok(result)
}

#[derive(Deserialize)]
struct CheckRequest {
    path: String,
    doc: Value,
    #[serde(default = "yes")]
    validate: bool,
}

fn yes() -> bool {
    true
}

async fn blocking<T: Send + 'static>(
    f: impl FnOnce() -> Result<T, ApiError> + Send + 'static,
) -> ApiResult<T> {
    match tokio::task::spawn_blocking(f).await {
        Ok(r) => r.map(Json),
        Err(e) => Err(ApiError::new(
            StatusCode::INTERNAL_SERVER_ERROR,
            format!("the server hit a bug handling this request (it keeps serving): {e}"),
        )),
    }
}

async fn check(state: Shared, Body(req): Body<CheckRequest>) -> ApiResult<CheckResult> {
    let state = state.0.clone();
    blocking(move || check_doc(&state, &req.path, &req.doc, req.validate)).await
}

// ---- connect ----------------------------------------------------------------------------------

#[derive(Deserialize)]
struct ConnectRequest {
    path: String,
    doc: Value,
    /// `node.Port` of an output.
    from: String,
    /// `node.Port` of an input.
    to: String,
}

/// Whether the compiler accepts a new edge.
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
pub struct ConnectResult {
    /// The edge is accepted.
    pub ok: bool,
    /// Why not, as the compiler says it.
    pub reason: Option<String>,
    /// The document with the edge (replacing the input's old edge), when accepted.
    pub doc: Option<Value>,
}

/// Adds edge `from -> to` to `doc` (an input takes one edge: the old one goes).
pub fn with_edge(doc: &Value, from: &str, to: &str) -> Value {
    let mut doc = doc.clone();
    if let Some(obj) = doc.as_object_mut() {
        let edges = obj
            .entry("edges")
            .or_insert_with(|| Value::Array(Vec::new()));
        if let Some(list) = edges.as_array_mut() {
            list.retain(|e| e.get("to").and_then(Value::as_str) != Some(to));
            list.push(serde_json::json!({"from": from, "to": to}));
        }
    }
    doc
}

fn connect_doc(state: &State, req: &ConnectRequest) -> Result<ConnectResult, ApiError> {
    let before = resolve_doc(state, &req.path, &req.doc)?;
    let candidate = with_edge(&req.doc, &req.from, &req.to);
    let after = resolve_doc(state, &req.path, &candidate)?;
    let to_node = req.to.split('.').next().unwrap_or("");
    let old: Vec<String> = before.errors.iter().map(|e| e.to_string()).collect();
    // An error the edge introduced: a cycle, a type the port cannot take, a fragment-only node
    // reaching the vertex stage, ...
    let new = after
        .errors
        .iter()
        .find(|e| {
            !old.contains(&e.to_string())
                && (e.node.as_deref() == Some(to_node)
                    || e.node.is_none()
                    || e.kind == penumbra_graph::ErrorKind::Cycle)
        })
        .or_else(|| after.errors.iter().find(|e| !old.contains(&e.to_string())));
    Ok(match new {
        Some(e) => ConnectResult {
            ok: false,
            reason: Some(format!(
                "{}{}",
                e.message,
                match (&e.node, &e.port) {
                    (Some(n), Some(p)) => format!(" (node `{n}`, port `{p}`)"),
                    (Some(n), None) => format!(" (node `{n}`)"),
                    _ => String::new(),
                }
            )),
            doc: None,
        },
        None => ConnectResult {
            ok: true,
            reason: None,
            doc: Some(candidate),
        },
    })
}

async fn connect(state: Shared, Body(req): Body<ConnectRequest>) -> ApiResult<ConnectResult> {
    let state = state.0.clone();
    blocking(move || connect_doc(&state, &req)).await
}

// ---- compatible ports ---------------------------------------------------------------------------

#[derive(Deserialize)]
struct CompatibleRequest {
    path: String,
    doc: Value,
    /// A wire dragged from this output (`node.Port`)...
    from: Option<String>,
    /// ...or from this input.
    to: Option<String>,
}

/// A node type and the port of it a dragged wire can connect to.
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
pub struct CompatiblePort {
    /// The node type (`Multiply`).
    #[serde(rename = "type")]
    pub node_type: String,
    /// Its first port that takes the wire.
    pub port: String,
}

/// Whether a value of type `from` can feed a port of rule `to` (the compiler's conversions).
fn feeds(from: penumbra_graph::ValueType, to: &penumbra_graph::nodes::PortType) -> bool {
    use penumbra_graph::nodes::PortType;
    match to {
        PortType::Fixed(t) => from.converts_to(*t),
        // Appended is an output rule (Append's Out): as an input it would be a dynamic vector.
        PortType::Dynamic | PortType::Appended => from.is_vector(),
        PortType::DynamicMatrix => from.is_vector() || from.is_matrix(),
        PortType::Any => true,
    }
}

/// Whether an output of rule `from` can feed a port of type `to`.
fn fed_by(from: &penumbra_graph::nodes::PortType, to: penumbra_graph::ValueType) -> bool {
    use penumbra_graph::nodes::PortType;
    match from {
        PortType::Fixed(t) => t.converts_to(to),
        // Append's output is a float or vector as wide as its inputs together.
        PortType::Dynamic | PortType::Appended => to.is_vector(),
        PortType::DynamicMatrix => to.is_vector() || to.is_matrix(),
        PortType::Any => true,
    }
}

fn compatible_doc(state: &State, req: &CompatibleRequest) -> Result<Vec<CompatiblePort>, ApiError> {
    let resolved = resolve_doc(state, &req.path, &req.doc)?;
    let graph = resolved.graph.ok_or_else(|| {
        ApiError::new(StatusCode::UNPROCESSABLE_ENTITY, "the graph does not parse")
    })?;
    let port_type = |r: &str, output: bool| -> Result<penumbra_graph::ValueType, ApiError> {
        let (node, port) = r.rsplit_once('.').unwrap_or((r, ""));
        let n = graph
            .node(node)
            .map(|i| &graph.nodes[i])
            .ok_or_else(|| ApiError::bad_request(format!("no node `{node}`")))?;
        let spec = n
            .spec
            .as_ref()
            .ok_or_else(|| ApiError::bad_request(format!("node `{node}` has errors")))?;
        let (index, types) = if output {
            (spec.output(port), &n.output_types)
        } else {
            (spec.input(port), &n.input_types)
        };
        index
            .and_then(|i| types.get(i).copied())
            .ok_or_else(|| ApiError::bad_request(format!("node `{node}` has no port `{port}`")))
    };
    let empty = serde_json::Map::new();
    let mut out = Vec::new();
    for def in penumbra_graph::nodes::library() {
        let Ok(spec) = (def.build)(&penumbra_graph::nodes::Settings::new(&empty)) else {
            continue;
        };
        let port = match (&req.from, &req.to) {
            (Some(from), _) => {
                let t = port_type(from, true)?;
                spec.inputs.iter().find(|p| feeds(t, &p.ty))
            }
            (None, Some(to)) => {
                let t = port_type(to, false)?;
                spec.outputs.iter().find(|p| fed_by(&p.ty, t))
            }
            (None, None) => {
                return Err(ApiError::bad_request(
                    "give `from` (an output) or `to` (an input)",
                ))
            }
        };
        if let Some(p) = port {
            out.push(CompatiblePort {
                node_type: def.name.to_string(),
                port: p.name.clone(),
            });
        }
    }
    Ok(out)
}

async fn compatible(
    state: Shared,
    Body(req): Body<CompatibleRequest>,
) -> ApiResult<Vec<CompatiblePort>> {
    let state = state.0.clone();
    blocking(move || compatible_doc(&state, &req)).await
}

// ---- compile ----------------------------------------------------------------------------------

#[derive(Deserialize)]
struct CompileRequest {
    path: String,
    doc: Value,
    pass: Option<String>,
    #[serde(default)]
    keywords: Vec<String>,
    /// `wgsl` (the generated source), or an export: `glsl`, `hlsl`, `msl`.
    #[serde(default)]
    target: Option<String>,
}

/// The generated code of one pass.
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
pub struct CompileResult {
    /// Every pass with its declared keywords.
    pub passes: Vec<PassInfo>,
    /// The pass shown.
    pub pass: String,
    /// The generated WGSL as the shader compiler composes it (`#import`s, `#ifdef`s, material
    /// declarations), each node under its `// node` comment.
    pub source: String,
    /// The export of the variant selected by `keywords` (`glsl`: one file per stage).
    pub exported: Vec<ExportedText>,
}

/// A pass.
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
pub struct PassInfo {
    /// Its name.
    pub name: String,
    /// Its declared keywords.
    pub keywords: Vec<String>,
}

/// An exported file.
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
pub struct ExportedText {
    /// `vert`, `frag`, `hlsl`, `metal`, `wgsl`.
    pub extension: String,
    /// The text.
    pub text: String,
}

fn compile_doc(state: &State, req: &CompileRequest) -> Result<CompileResult, ApiError> {
    let resolved = resolve_doc(state, &req.path, &req.doc)?;
    let unprocessable = |errors: &[GraphError]| {
        ApiError::new(
            StatusCode::UNPROCESSABLE_ENTITY,
            errors
                .iter()
                .map(|e| e.to_string())
                .collect::<Vec<_>>()
                .join("\n"),
        )
    };
    if !resolved.errors.is_empty() {
        return Err(unprocessable(&resolved.errors));
    }
    let Some(graph) = resolved.graph else {
        return Err(ApiError::new(
            StatusCode::UNPROCESSABLE_ENTITY,
            "the graph did not resolve".to_string(),
        ));
    };
    let compiled =
        compile_with(&graph, CompileOptions::default()).map_err(|e| unprocessable(&e.0))?;
    let passes: Vec<PassInfo> = compiled
        .asset
        .passes
        .iter()
        .map(|p| PassInfo {
            name: p.name.clone(),
            keywords: p.declared_keywords().into_iter().collect(),
        })
        .collect();
    let pass = match &req.pass {
        Some(name) => compiled
            .asset
            .passes
            .iter()
            .find(|p| &p.name == name)
            .ok_or_else(|| {
                ApiError::bad_request(format!(
                    "the graph has no pass `{name}`; its passes are {}",
                    passes
                        .iter()
                        .map(|p| p.name.as_str())
                        .collect::<Vec<_>>()
                        .join(", ")
                ))
            })?,
        None => compiled
            .asset
            .passes
            .first()
            .ok_or_else(|| ApiError::bad_request("the graph has no passes"))?,
    };
    let source = format!(
        "{}\n{}",
        pass.source,
        penumbra_shader::MaterialLayout::of(&compiled.asset).wgsl(&compiled.asset)
    );
    let target = match req.target.as_deref() {
        None => None,
        Some("wgsl") => Some(ExportTarget::Wgsl),
        Some("glsl") => Some(ExportTarget::Glsl),
        Some("hlsl") => Some(ExportTarget::Hlsl),
        Some("msl") => Some(ExportTarget::Msl),
        Some(other) => {
            return Err(ApiError::bad_request(format!(
                "`target` is `{other}`; expected `wgsl`, `glsl`, `hlsl` or `msl`"
            )))
        }
    };
    let mut exported = Vec::new();
    if let Some(target) = target {
        let mut compiler = penumbra_shader::ShaderCompiler::new()
            .map_err(|e| ApiError::new(StatusCode::INTERNAL_SERVER_ERROR, e.to_string()))?;
        let files =
            penumbra_graph::export(&compiled, &pass.name, &req.keywords, target, &mut compiler)
                .map_err(|e| ApiError::bad_request(e.to_string()))?;
        exported = files
            .into_iter()
            .map(|f| ExportedText {
                extension: f.extension.to_string(),
                text: String::from_utf8_lossy(&f.contents).into_owned(),
            })
            .collect();
    }
    Ok(CompileResult {
        passes,
        pass: pass.name.clone(),
        source,
        exported,
    })
}

async fn compile(state: Shared, Body(req): Body<CompileRequest>) -> ApiResult<CompileResult> {
    let state = state.0.clone();
    blocking(move || compile_doc(&state, &req)).await
}

// ---- previews ---------------------------------------------------------------------------------

#[derive(Deserialize)]
struct PreviewRequest {
    path: String,
    doc: Value,
    /// Node previews' mesh (default: a sphere for nodes that depend on geometry, else a quad).
    mesh: Option<MeshChoice>,
    /// The main preview's mesh (default: sphere).
    main_mesh: Option<MeshChoice>,
    /// Pixels (default 128).
    size: Option<u32>,
    /// Only these nodes (default: every node with an output).
    nodes: Option<Vec<String>>,
    /// A glTF file of the project (`.gltf` / `.glb`, a project path) the main preview is drawn
    /// on instead of `main_mesh`.
    main_model: Option<String>,
    /// The main preview's camera orbit, zoom and light (default: the fixed view of
    /// `penumbra graph preview`).
    main_view: Option<ViewRequest>,
    /// Keywords enabled in the main preview (default: the graph's defaults).
    keywords: Option<Vec<String>>,
    /// Nodes to draw first (the one just edited).
    #[serde(default)]
    priority: Vec<String>,
}

/// How the main preview is looked at.
#[derive(Deserialize, Debug, Clone, Copy)]
#[serde(deny_unknown_fields)]
pub struct ViewRequest {
    /// Degrees orbited about the world's +Y axis (positive: the camera moves to the right).
    #[serde(default)]
    pub yaw: f32,
    /// Degrees orbited upwards (negative: down); the elevation stays within ±90°.
    #[serde(default)]
    pub pitch: f32,
    /// Magnification, 0.1 to 10 (default 1).
    #[serde(default = "one")]
    pub zoom: f32,
    /// The direction the preview light travels, world space (default: from the upper right
    /// front).
    #[serde(default)]
    pub light: Option<[f32; 3]>,
}

fn one() -> f32 {
    1.0
}

impl ViewRequest {
    fn view(&self) -> Result<penumbra_render::PreviewView, ApiError> {
        if !(self.yaw.is_finite() && self.pitch.is_finite()) {
            return Err(ApiError::bad_request(
                "`main_view.yaw` and `main_view.pitch` must be finite degrees",
            ));
        }
        if !(0.1..=10.0).contains(&self.zoom) {
            return Err(ApiError::bad_request(format!(
                "`main_view.zoom` is {}; use 0.1 to 10",
                self.zoom
            )));
        }
        let light_direction = match self.light {
            None => None,
            Some(l) => {
                let d = glam::Vec3::from(l);
                if !d.is_finite() || d.length() < 1e-6 {
                    return Err(ApiError::bad_request(format!(
                        "`main_view.light` is {l:?}; give a finite, non-zero direction [x, y, z]"
                    )));
                }
                Some(d)
            }
        };
        Ok(penumbra_render::PreviewView {
            yaw: self.yaw,
            pitch: self.pitch,
            zoom: self.zoom,
            light_direction,
        })
    }
}

/// A preview's key, or why there is none.
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
pub struct PreviewSlot {
    /// The image is at `/api/preview/{key}`.
    pub key: Option<String>,
    /// Why the node has no preview.
    pub error: Option<String>,
    /// CPU time to compile the preview shader, milliseconds.
    pub compile_ms: f64,
}

/// The previews of a document.
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
pub struct PreviewsResult {
    /// By node id.
    pub nodes: BTreeMap<String, PreviewSlot>,
    /// The main preview (lit and unlit graphs).
    pub main: Option<PreviewSlot>,
}

fn previews_doc(state: &State, req: PreviewRequest) -> Result<PreviewsResult, ApiError> {
    let size = req.size.unwrap_or(128);
    if !(8..=1024).contains(&size) {
        return Err(ApiError::bad_request(format!(
            "`size` must be 8 to 1024, not {size}"
        )));
    }
    let resolved = resolve_doc(state, &req.path, &req.doc)?;
    let Some(graph) = resolved.graph else {
        let message = resolved.errors.first().map_or_else(
            || "the graph did not resolve".to_string(),
            |e| e.to_string(),
        );
        return Err(ApiError::new(StatusCode::UNPROCESSABLE_ENTITY, message));
    };
    // Compile every preview first, then queue them as one batch: the nodes named in
    // `priority` (the one just edited) first, the main preview last.
    let mut order: Vec<&penumbra_graph::resolve::ResolvedNode> = graph
        .nodes
        .iter()
        .filter(|n| !(n.output_types.is_empty() && n.spec.is_some()))
        .filter(|n| req.nodes.as_ref().is_none_or(|only| only.contains(&n.id)))
        .collect();
    order.sort_by_key(|n| !req.priority.contains(&n.id));
    let mut nodes = BTreeMap::new();
    let mut batch = Vec::new();
    let mut queued = Vec::new();
    for n in order {
        let start = Instant::now();
        // A graph with errors still previews the nodes that compile. Constants are uniforms:
        // an edited constant redraws with the same pipeline (crate::previews).
        let compiled = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            let options = penumbra_graph::PreviewOptions {
                node: &n.id,
                port: None,
                keep_alpha: false,
            };
            penumbra_graph::compile_preview_uniforms(&graph, options).map(|u| u.compiled)
        }));
        let compile_ms = start.elapsed().as_secs_f64() * 1000.0;
        let error = match compiled {
            Ok(Ok(c)) => {
                batch.push(PreviewSpec::node(c, req.mesh, size));
                queued.push(n.id.clone());
                None
            }
            Ok(Err(e)) => Some(e.0.first().map(|e| e.message.clone()).unwrap_or_default()),
            Err(_) => Some("the preview compiler failed on this node".to_string()),
        };
        nodes.insert(
            n.id.clone(),
            PreviewSlot {
                key: None,
                error,
                compile_ms,
            },
        );
    }
    let view = match &req.main_view {
        Some(v) => v.view()?,
        None => penumbra_render::PreviewView::default(),
    };
    let model = match &req.main_model {
        None => Ok(None),
        Some(rel) => {
            let path = state.project.resolve(rel)?;
            let lower = rel.to_lowercase();
            if !(lower.ends_with(".gltf") || lower.ends_with(".glb")) {
                Err(format!(
                    "`{rel}` is not a glTF file; the main preview takes a .gltf or .glb file of the project"
                ))
            } else if !path.is_file() {
                Err(format!("there is no file `{rel}` in the project"))
            } else {
                Ok(Some(path))
            }
        }
    };
    let mut main = if graph.doc.kind == GraphKind::SubGraph || !resolved.errors.is_empty() {
        None
    } else {
        let start = Instant::now();
        let compiled = penumbra_graph::compile_main_preview_uniforms(&graph)
            .map_err(|e| e.to_string())
            .and_then(|u| model.map(|m| (u.compiled, m)));
        Some(match compiled {
            Ok((mut c, model)) => {
                if let Some(k) = req.keywords {
                    c.default_keywords = k;
                }
                batch.push(PreviewSpec {
                    compiled: c,
                    mesh: Some(req.main_mesh.unwrap_or(MeshChoice::Sphere)),
                    model,
                    view,
                    size: size.max(256),
                });
                PreviewSlot {
                    compile_ms: start.elapsed().as_secs_f64() * 1000.0,
                    key: None,
                    error: None,
                }
            }
            Err(e) => PreviewSlot {
                key: None,
                error: Some(e),
                compile_ms: start.elapsed().as_secs_f64() * 1000.0,
            },
        })
    };
    let mut keys = state.previews.request_batch(batch).into_iter();
    for id in queued {
        if let Some(node) = nodes.get_mut(&id) {
            node.key = keys.next();
        }
    }
    if let Some(m) = main.as_mut().filter(|m| m.error.is_none()) {
        m.key = keys.next();
    }
    Ok(PreviewsResult { nodes, main })
}

async fn previews(state: Shared, Body(req): Body<PreviewRequest>) -> ApiResult<PreviewsResult> {
    let state = state.0.clone();
    blocking(move || previews_doc(&state, req)).await
}

async fn preview_image(state: Shared, UrlPath(key): UrlPath<String>) -> Response {
    let key = key.trim_end_matches(".png").to_string();
    if !state.previews.known(&key) {
        return ApiError::not_found(format!(
            "no preview `{key}`; request it with POST /api/previews"
        ))
        .into_response();
    }
    match state.previews.wait(&key, Duration::from_secs(120)).await {
        Ok(r) => (
            [
                (header::CONTENT_TYPE, "image/png".to_string()),
                // The key is the content: the image never changes.
                (
                    header::CACHE_CONTROL,
                    "private, max-age=31536000, immutable".to_string(),
                ),
                (
                    header::HeaderName::from_static("x-draw-ms"),
                    format!("{:.2}", r.draw_ms),
                ),
            ],
            r.png.as_ref().clone(),
        )
            .into_response(),
        Err(m) => ApiError::new(StatusCode::UNPROCESSABLE_ENTITY, m).into_response(),
    }
}

// ---- save -------------------------------------------------------------------------------------

#[derive(Deserialize)]
struct SaveRequest {
    path: String,
    doc: Value,
    /// The version the page loaded (or last saved); `None` for a new file.
    base_version: Option<String>,
    /// Overwrite even if the file changed on disk.
    #[serde(default)]
    force: bool,
}

/// A saved graph.
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
pub struct Saved {
    /// Relative to the project.
    pub path: String,
    /// The new version.
    pub version: String,
    /// The canonical text written.
    pub text: String,
}

/// Writes `text` to `path` through a temporary file renamed into place (never a partial file).
pub fn write_atomic(path: &Path, text: &str) -> std::io::Result<()> {
    let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("graph");
    let tmp = path.with_file_name(format!(".{name}.saving"));
    std::fs::write(&tmp, text)?;
    if let Err(e) = std::fs::rename(&tmp, path) {
        let _ = std::fs::remove_file(&tmp);
        return Err(e);
    }
    Ok(())
}

fn save_doc(state: &State, req: &SaveRequest) -> Result<Saved, ApiError> {
    let path = graph_path(state, &req.path)?;
    if !req.doc.is_object() {
        return Err(ApiError::new(
            StatusCode::UNPROCESSABLE_ENTITY,
            "`doc` must be a graph object (see docs/graph-format.md)",
        ));
    }
    let disk = std::fs::read(&path).ok().map(|b| version_of(&b));
    if !req.force && disk != req.base_version {
        let message = match (&disk, &req.base_version) {
            (Some(_), None) => format!("{} already exists; overwrite it, or save under another name", req.path),
            (None, Some(_)) => format!("{} was removed on disk since it was loaded; save to write it again", req.path),
            _ => format!(
                "{} changed on disk since it was loaded (another program wrote it); reload to take its version, or overwrite it with yours",
                req.path
            ),
        };
        return Err(ApiError::new(StatusCode::CONFLICT, message)
            .with("conflict", true)
            .with(
                "disk_version",
                disk.map(Value::String).unwrap_or(Value::Null),
            ));
    }
    let text = to_canonical(&req.doc);
    if let Some(parent) = path.parent() {
        std::fs::create_dir_all(parent).map_err(|e| {
            ApiError::new(
                StatusCode::INTERNAL_SERVER_ERROR,
                format!("{}: {e}", req.path),
            )
        })?;
    }
    write_atomic(&path, &text).map_err(|e| {
        ApiError::new(
            StatusCode::INTERNAL_SERVER_ERROR,
            format!("{}: cannot write ({e})", req.path),
        )
    })?;
    Ok(Saved {
        path: req.path.clone(),
        version: version_of(text.as_bytes()),
        text,
    })
}

async fn save(state: Shared, Body(req): Body<SaveRequest>) -> ApiResult<Saved> {
    let state = state.0.clone();
    blocking(move || save_doc(&state, &req)).await
}

#[derive(Deserialize)]
struct NewRequest {
    path: String,
    /// `lit`, `unlit`, `fullscreen` or `subgraph`.
    kind: String,
}

/// The template a new graph of `kind` starts from.
pub fn template(kind: &str, name: &str) -> Option<Value> {
    Some(match kind {
        "lit" | "unlit" => serde_json::json!({
            "format": 1, "kind": kind, "name": name,
            "properties": [{"name": "Base Color", "reference": "_BaseColor", "type": "color", "default": [1, 1, 1, 1]}],
            "keywords": [],
            "nodes": [{"id": "base_color", "type": "Property", "property": "_BaseColor"}],
            "edges": [],
            "outputs": {"BaseColor": "base_color.Out"},
            "editor": {"positions": {"base_color": [-300, 0]}, "groups": [], "notes": []}
        }),
        // A full-screen graph starts as the identity: the frame before the pass.
        "fullscreen" => serde_json::json!({
            "format": 1, "kind": "fullscreen", "name": name,
            "properties": [],
            "keywords": [],
            "nodes": [{"id": "frame", "type": "URPSampleBuffer", "source_buffer": "blit_source"}],
            "edges": [],
            "outputs": {"BaseColor": "frame.Output"},
            "editor": {"positions": {"frame": [-300, 0]}, "groups": [], "notes": []}
        }),
        "subgraph" => serde_json::json!({
            "format": 1, "kind": "subgraph", "name": name,
            "inputs": [{"name": "In", "type": "vector3", "default": [0, 0, 0]}],
            "nodes": [{"id": "in", "type": "Property", "property": "In"}],
            "edges": [],
            "outputs": [{"name": "Out", "type": "vector3", "from": "in.Out"}],
            "editor": {"positions": {"in": [-300, 0]}, "groups": [], "notes": []}
        }),
        _ => return None,
    })
}

fn new_doc(state: &State, req: &NewRequest) -> Result<Loaded, ApiError> {
    let path = graph_path(state, &req.path)?;
    let name = penumbra_graph::format::default_name(&path);
    let doc = template(&req.kind, &name).ok_or_else(|| {
        ApiError::bad_request(format!(
            "`kind` is `{}`; expected `lit`, `unlit`, `fullscreen` or `subgraph`",
            req.kind
        ))
    })?;
    let sub = req.path.ends_with(".subgraph.json");
    if sub != (req.kind == "subgraph") {
        return Err(ApiError::bad_request(
            "a sub graph's file ends in .subgraph.json, a graph's in .graph.json",
        ));
    }
    let saved = save_doc(
        state,
        &SaveRequest {
            path: req.path.clone(),
            doc,
            base_version: None,
            force: false,
        },
    )?;
    read_graph(state, &saved.path)
}

async fn new_graph(state: Shared, Body(req): Body<NewRequest>) -> ApiResult<Loaded> {
    let state = state.0.clone();
    blocking(move || new_doc(&state, &req)).await
}

// ---- without HTTP ----------------------------------------------------------------------------

/// The API calls that take a JSON body, by the last part of their route (`POST /api/NAME`).
pub const JSON_CALLS: &[&str] = &[
    "check",
    "connect",
    "compatible",
    "compile",
    "previews",
    "save",
    "new",
];

/// Runs one `POST /api/NAME` call on a JSON body as its handler does, without the HTTP layer:
/// the body is deserialized into the call's request (as the `Body` extractor does, so a body
/// the server refuses is refused here, as a 400 or 422) and handed to the same function. Returns
/// the reply's JSON. For the `editor_request` fuzz target and tests; `GET /api/graph` is
/// [`load_graph_file`].
pub fn call_json(state: &State, name: &str, body: &[u8]) -> Result<Value, ApiError> {
    fn parse<T: serde::de::DeserializeOwned>(body: &[u8]) -> Result<T, ApiError> {
        serde_json::from_slice(body).map_err(|e| {
            let status = if e.is_data() {
                StatusCode::UNPROCESSABLE_ENTITY
            } else {
                StatusCode::BAD_REQUEST
            };
            ApiError::new(
                status,
                format!("the request body is not what this call takes: {e}"),
            )
        })
    }
    fn reply<T: Serialize>(value: T) -> Result<Value, ApiError> {
        serde_json::to_value(value)
            .map_err(|e| ApiError::new(StatusCode::INTERNAL_SERVER_ERROR, e.to_string()))
    }
    match name {
        "check" => {
            let req: CheckRequest = parse(body)?;
            reply(check_doc(state, &req.path, &req.doc, req.validate)?)
        }
        "connect" => reply(connect_doc(state, &parse(body)?)?),
        "compatible" => reply(compatible_doc(state, &parse(body)?)?),
        "compile" => reply(compile_doc(state, &parse(body)?)?),
        "previews" => reply(previews_doc(state, parse(body)?)?),
        "save" => reply(save_doc(state, &parse(body)?)?),
        "new" => reply(new_doc(state, &parse(body)?)?),
        _ => Err(ApiError::not_found(format!("no call `/api/{name}`"))),
    }
}

/// `GET /api/graph?path=REL` without the HTTP layer: the graph file `rel` of the project.
pub fn load_graph_file(state: &State, rel: &str) -> Result<Loaded, ApiError> {
    read_graph(state, rel)
}

// ---- events -----------------------------------------------------------------------------------

async fn events(state: Shared, ws: WebSocketUpgrade) -> Response {
    let receiver = state.events.subscribe();
    ws.on_upgrade(move |socket| forward_events(socket, receiver))
}

async fn forward_events(
    mut socket: WebSocket,
    mut events: tokio::sync::broadcast::Receiver<crate::Event>,
) {
    loop {
        tokio::select! {
            event = events.recv() => match event {
                Ok(event) => {
                    let text = serde_json::to_string(&event).unwrap_or_default();
                    if socket.send(Message::Text(text.into())).await.is_err() {
                        return;
                    }
                }
                Err(tokio::sync::broadcast::error::RecvError::Lagged(_)) => continue,
                Err(_) => return,
            },
            incoming = socket.recv() => match incoming {
                Some(Ok(_)) => {}
                _ => return,
            },
        }
    }
}
