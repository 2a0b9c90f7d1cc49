//! The shader-graph editor's server (`penumbra edit`): an HTTP + WebSocket API over the graph
//! compiler and the preview renderer, serving the page built from `editor/`.
//!
//! Security model (docs/editor.md): the server binds 127.0.0.1 only; every request carries the
//! per-launch token (in the printed address, then a cookie); `Host` and `Origin` must be the
//! loopback address and port (no DNS rebinding, no cross-site requests); every path is confined
//! to the project folder (no `..`, no absolute paths, no symlinks leading out); request bodies
//! are limited in size; errors are JSON `{"error": message}`.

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

pub mod api;
pub mod canonical;
pub mod metadata;
pub mod previews;
pub mod project;
pub mod security;
pub mod watch;

use std::net::SocketAddr;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use axum::http::StatusCode;
use axum::response::{IntoResponse, Response};
use serde::Serialize;
use tokio::sync::broadcast;

pub use previews::Previews;
pub use project::Project;

/// The largest request body accepted (a graph document with its layout), in bytes.
pub const BODY_LIMIT: usize = 4 * 1024 * 1024;

/// What goes wrong while starting the editor.
#[derive(Debug, thiserror::Error)]
pub enum EditorError {
    /// The page has not been built.
    #[error("the editor's page is not built ({} has no index.html); build it with `npm ci && npm run build` in the editor/ folder (or run `bash scripts/editor-page.sh`), or point PENUMBRA_EDITOR_PAGE at a built page", .0.display())]
    PageMissing(PathBuf),
    /// The project folder or graph cannot be opened.
    #[error("{}: {message}", .path.display())]
    Project {
        /// The path given.
        path: PathBuf,
        /// What is wrong and the fix.
        message: String,
    },
    /// The socket cannot be bound.
    #[error("cannot listen on 127.0.0.1:{port}: {source}; choose another port with --port, or leave it out for a free one")]
    Bind {
        /// The port asked for.
        port: u16,
        /// The error.
        source: std::io::Error,
    },
    /// Anything else from the I/O layer.
    #[error("{0}")]
    Io(#[from] std::io::Error),
}

/// An API error: an HTTP status and a JSON body `{"error": message, ...}`.
#[derive(Debug, Clone)]
pub struct ApiError {
    /// The status.
    pub status: StatusCode,
    /// The message (what is wrong and the fix).
    pub message: String,
    /// Extra fields of the body (a save conflict's disk version).
    pub extra: serde_json::Map<String, serde_json::Value>,
}

impl ApiError {
    /// An error with this status.
    pub fn new(status: StatusCode, message: impl Into<String>) -> ApiError {
        ApiError {
            status,
            message: message.into(),
            extra: Default::default(),
        }
    }
    /// 400.
    pub fn bad_request(message: impl Into<String>) -> ApiError {
        ApiError::new(StatusCode::BAD_REQUEST, message)
    }
    /// 403.
    pub fn forbidden(message: impl Into<String>) -> ApiError {
        ApiError::new(StatusCode::FORBIDDEN, message)
    }
    /// 404.
    pub fn not_found(message: impl Into<String>) -> ApiError {
        ApiError::new(StatusCode::NOT_FOUND, message)
    }
    /// Adds a field to the body.
    pub fn with(mut self, key: &str, value: impl Into<serde_json::Value>) -> ApiError {
        self.extra.insert(key.into(), value.into());
        self
    }
}

impl IntoResponse for ApiError {
    fn into_response(self) -> Response {
        let mut body = self.extra;
        body.insert("error".into(), self.message.into());
        (self.status, axum::Json(serde_json::Value::Object(body))).into_response()
    }
}

/// Events pushed to the page over the WebSocket `/api/events`.
#[derive(Debug, Clone, Serialize, PartialEq)]
#[serde(tag = "type", rename_all = "snake_case")]
pub enum Event {
    /// A preview image is ready at `/api/preview/{key}`.
    PreviewReady {
        /// Its content key.
        key: String,
        /// Pipeline build and draw time, milliseconds.
        draw_ms: f64,
    },
    /// A preview failed to render.
    PreviewFailed {
        /// Its content key.
        key: String,
        /// Why.
        message: String,
    },
    /// A file of the project changed on disk (another program, or a save).
    FileChanged {
        /// Relative to the project.
        path: String,
        /// Its new version (`None`: it was removed).
        version: Option<String>,
    },
}

/// How to run the editor.
#[derive(Debug, Clone)]
pub struct Config {
    /// A project folder, or one graph file (its folder becomes the project, the graph opens).
    pub path: PathBuf,
    /// The port (0: a free one).
    pub port: u16,
    /// The built page (a folder with index.html).
    pub page: PathBuf,
    /// The token (`None`: a random one).
    pub token: Option<String>,
}

/// The server's shared state.
pub struct State {
    /// The project folder.
    pub project: Project,
    /// The graph to open first, relative to the project.
    pub open: Option<String>,
    /// The per-launch token.
    pub token: String,
    /// The port the server listens on (for the `Host`/`Origin` checks).
    pub port: u16,
    /// The built page.
    pub page: PathBuf,
    /// Previews.
    pub previews: Previews,
    /// Events for the WebSocket.
    pub events: broadcast::Sender<Event>,
}

/// The default place of the built page: `editor/dist` of the source tree this binary was built
/// from, unless `PENUMBRA_EDITOR_PAGE` names another folder.
pub fn default_page_dir() -> PathBuf {
    match std::env::var_os("PENUMBRA_EDITOR_PAGE") {
        Some(p) if !p.is_empty() => PathBuf::from(p),
        _ => Path::new(env!("CARGO_MANIFEST_DIR")).join("../../editor/dist"),
    }
}

/// A random token (128 bits, hex).
pub fn random_token() -> Result<String, EditorError> {
    let mut bytes = [0u8; 16];
    getrandom::fill(&mut bytes)
        .map_err(|e| std::io::Error::other(format!("no random source for the token: {e}")))?;
    Ok(bytes.iter().map(|b| format!("{b:02x}")).collect())
}

/// The project folder and the graph to open for a `penumbra edit PATH` argument.
pub fn open_project(path: &Path) -> Result<(Project, Option<String>), EditorError> {
    let fail = |message: &str| EditorError::Project {
        path: path.to_path_buf(),
        message: message.to_string(),
    };
    let meta = std::fs::metadata(path).map_err(|e| {
        fail(&format!(
            "cannot open ({e}); give a project folder or a .graph.json file"
        ))
    })?;
    if meta.is_dir() {
        let project = Project::new(path)?;
        return Ok((project, None));
    }
    let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("");
    if !(name.ends_with(".graph.json") || name.ends_with(".subgraph.json")) {
        return Err(fail(
            "is not a folder or a .graph.json / .subgraph.json file; give the project folder or one graph",
        ));
    }
    let real = path.canonicalize()?;
    let folder = real.parent().unwrap_or(Path::new("/"));
    let project = Project::new(folder)?;
    let rel = project.relative(&real);
    Ok((project, Some(rel)))
}

/// Builds the state: opens the project, checks the page, starts the preview thread.
pub fn build_state(config: &Config, port: u16) -> Result<Arc<State>, EditorError> {
    if !config.page.join("index.html").is_file() {
        return Err(EditorError::PageMissing(config.page.clone()));
    }
    let (project, open) = open_project(&config.path)?;
    let token = match &config.token {
        Some(t) => t.clone(),
        None => random_token()?,
    };
    let (events, _) = broadcast::channel(1024);
    let previews = Previews::start(events.clone());
    Ok(Arc::new(State {
        project,
        open,
        token,
        port,
        page: config.page.clone(),
        previews,
        events,
    }))
}

/// The state of an editor that serves nothing and opens no GPU (previews are queued, never
/// drawn), for calling the API's functions directly: the `editor_request` fuzz target.
pub fn state_without_server(project: Project, page: PathBuf) -> Arc<State> {
    let (events, _) = broadcast::channel(16);
    Arc::new(State {
        project,
        open: None,
        token: String::new(),
        port: 0,
        page,
        previews: Previews::without_renderer(events.clone()),
        events,
    })
}

/// A running editor server.
pub struct Server {
    /// The address it listens on.
    pub addr: SocketAddr,
    /// The state.
    pub state: Arc<State>,
    listener: tokio::net::TcpListener,
}

impl Server {
    /// Binds 127.0.0.1 and builds the state (call within a tokio runtime).
    pub async fn bind(config: &Config) -> Result<Server, EditorError> {
        let listener = tokio::net::TcpListener::bind(("127.0.0.1", config.port))
            .await
            .map_err(|source| EditorError::Bind {
                port: config.port,
                source,
            })?;
        let addr = listener.local_addr()?;
        let state = build_state(config, addr.port())?;
        watch::start(state.clone());
        Ok(Server {
            addr,
            state,
            listener,
        })
    }

    /// The address to open: the page with the token.
    pub fn url(&self) -> String {
        let mut url = format!(
            "http://127.0.0.1:{}/?token={}",
            self.addr.port(),
            self.state.token
        );
        if let Some(open) = &self.state.open {
            url.push_str("&graph=");
            url.push_str(&open.replace(' ', "%20"));
        }
        url
    }

    /// Serves until `shutdown` completes.
    pub async fn run(
        self,
        shutdown: impl std::future::Future<Output = ()> + Send + 'static,
    ) -> std::io::Result<()> {
        let app = api::router(self.state.clone());
        axum::serve(self.listener, app)
            .with_graceful_shutdown(shutdown)
            .await
    }
}
