//! Node and main previews: one long-lived GPU device on a dedicated render thread, and a cache
//! keyed by the content that determines an image (the compiled preview shader with its
//! material values, the mesh, the view, the size), so an unchanged node is never rendered twice.
//!
//! Previews are compiled with constants as uniforms (`penumbra_graph::compile_preview_uniforms`
//! and `compile_main_preview_uniforms`), and every value property's default is moved out of
//! the shader into the material's values before it reaches the renderer: the shader the
//! renderer sees depends on the graph's structure only, so an edited constant rewrites one
//! uniform block and draws, with no new shader, variant or pipeline. The values are the same
//! floats the defaults held, so the images are the bytes `penumbra graph preview` writes.
//!
//! This is the only module that calls the renderer; switching to another preview renderer
//! changes this file alone.

use std::collections::{HashMap, VecDeque};
use std::hash::{Hash, Hasher};
use std::sync::atomic::{AtomicU64, Ordering};
// A poisoned lock (a panic while held, caught by the server) still guards whole values:
// previews go on with them rather than panic in turn.
use std::sync::{Arc, Condvar, Mutex, PoisonError};
use std::time::{Duration, Instant};

use std::path::PathBuf;

use penumbra_graph::CompiledGraph;
use penumbra_render::{
    GpuContext, OutputImage, OutputKind, PreviewMesh, PreviewModel, PreviewView, Renderer,
    RendererCounters,
};
use penumbra_shader::{MaterialValue, PropertyKind};
use serde::{Deserialize, Serialize};
use tokio::sync::broadcast;

use crate::Event;

/// A 64-bit hash of byte strings (SipHash with fixed keys: the same content gives the same key
/// in every run).
pub fn content_hash(parts: &[&[u8]]) -> u64 {
    #[allow(deprecated)]
    let mut h = std::hash::SipHasher::new();
    for p in parts {
        p.hash(&mut h);
    }
    h.finish()
}

/// The preview meshes the page offers.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum MeshChoice {
    /// UV sphere.
    Sphere,
    /// Unit cube.
    Cube,
    /// Quad facing the camera.
    Quad,
    /// Plane seen from above.
    Plane,
}

impl MeshChoice {
    fn mesh(self) -> PreviewMesh {
        match self {
            MeshChoice::Sphere => PreviewMesh::Sphere,
            MeshChoice::Cube => PreviewMesh::Cube,
            MeshChoice::Quad => PreviewMesh::Quad,
            MeshChoice::Plane => PreviewMesh::Plane,
        }
    }
}

/// A finished preview.
#[derive(Debug, Clone)]
pub struct Rendered {
    /// The PNG file's bytes (the same encoder as `penumbra graph preview` writes).
    pub png: Arc<Vec<u8>>,
    /// Time to build the pipeline and draw, in milliseconds.
    pub draw_ms: f64,
}

#[derive(Debug, Clone)]
enum Entry {
    Pending,
    Ready(Rendered),
    Failed(String),
}

/// What a preview draws: its shader, mesh, view and size.
#[derive(Debug, Clone)]
pub struct PreviewSpec {
    /// The compiled preview (node or main preview; constants as uniforms).
    pub compiled: CompiledGraph,
    /// The mesh (`None`: a sphere for values that depend on geometry, else a quad).
    pub mesh: Option<MeshChoice>,
    /// A glTF file of the project (absolute, already confined), drawn instead of `mesh`.
    pub model: Option<PathBuf>,
    /// Orbit, zoom and light (the main preview's; node previews keep the default).
    pub view: PreviewView,
    /// Pixels.
    pub size: u32,
}

impl PreviewSpec {
    /// A node preview: default view, the given mesh.
    pub fn node(compiled: CompiledGraph, mesh: Option<MeshChoice>, size: u32) -> PreviewSpec {
        PreviewSpec {
            compiled,
            mesh,
            model: None,
            view: PreviewView::default(),
            size,
        }
    }
}

struct Job {
    key: String,
    /// The shader with every value property's default zeroed (see the module docs).
    compiled: CompiledGraph,
    /// Those defaults, as the material's values.
    values: Vec<(String, MaterialValue)>,
    model: PreviewModel,
    view: PreviewView,
    size: u32,
}

/// Moves the defaults of the asset's value properties (float, vector, colour) into material
/// values, zeroing them in the asset: shaders that differ only in those values become equal,
/// so the renderer reuses their pipelines and rewrites the uniform block.
fn split_values(compiled: &mut CompiledGraph) -> Vec<(String, MaterialValue)> {
    let mut values = Vec::new();
    for p in &mut compiled.asset.properties {
        match &mut p.kind {
            PropertyKind::Float { default, .. } => {
                values.push((p.reference.clone(), MaterialValue::Float(*default)));
                *default = 0.0;
            }
            PropertyKind::Color { default, .. } | PropertyKind::Vector { default, .. } => {
                values.push((p.reference.clone(), MaterialValue::Vector(*default)));
                *default = [0.0; 4];
            }
            PropertyKind::Texture2D { .. }
            | PropertyKind::Cubemap { .. }
            | PropertyKind::Sampler { .. } => {}
        }
    }
    values
}

struct Shared {
    entries: Mutex<HashMap<String, Entry>>,
    queue: Mutex<VecDeque<Job>>,
    wake: Condvar,
    events: broadcast::Sender<Event>,
    /// Bumped when a texture file of the project changes: images that sampled it are stale.
    texture_epoch: AtomicU64,
    adapter: Mutex<Option<String>>,
    /// The renderer's counters after the last preview (pipelines built, uniform writes).
    counters: Mutex<RendererCounters>,
}

/// The preview service.
#[derive(Clone)]
pub struct Previews {
    shared: Arc<Shared>,
}

/// Cache entries kept before the oldest are dropped (128 x 128 PNGs of a few KiB each).
const MAX_ENTRIES: usize = 4096;

impl Previews {
    /// Starts the render thread (which opens the GPU device).
    pub fn start(events: broadcast::Sender<Event>) -> Previews {
        let shared = Arc::new(Shared {
            entries: Mutex::new(HashMap::new()),
            queue: Mutex::new(VecDeque::new()),
            wake: Condvar::new(),
            events,
            texture_epoch: AtomicU64::new(0),
            adapter: Mutex::new(None),
            counters: Mutex::new(RendererCounters::default()),
        });
        let thread_shared = shared.clone();
        // Only at server start, from the OS's thread limit: no input reaches it.
        #[allow(clippy::expect_used)]
        std::thread::Builder::new()
            .name("penumbra-previews".into())
            .spawn(move || render_thread(thread_shared))
            .expect("spawning the preview thread");
        Previews { shared }
    }

    /// A preview service with no render thread and no GPU: requests are keyed and stay
    /// queued, never drawn. For running the API's request handling where no device should be
    /// opened (the `editor_request` fuzz target).
    pub fn without_renderer(events: broadcast::Sender<Event>) -> Previews {
        Previews {
            shared: Arc::new(Shared {
                entries: Mutex::new(HashMap::new()),
                queue: Mutex::new(VecDeque::new()),
                wake: Condvar::new(),
                events,
                texture_epoch: AtomicU64::new(0),
                adapter: Mutex::new(None),
                counters: Mutex::new(RendererCounters::default()),
            }),
        }
    }

    /// The adapter the previews render on, once the device is open.
    pub fn adapter(&self) -> Option<String> {
        self.shared
            .adapter
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .clone()
    }

    /// What the preview renderer has built so far (pipelines, variants, uniform writes), as
    /// of the last preview drawn: an edited constant adds a uniform write and no pipeline.
    pub fn counters(&self) -> RendererCounters {
        *self
            .shared
            .counters
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
    }

    /// Marks images drawn from files as stale (a texture or glTF file changed on disk).
    pub fn textures_changed(&self) {
        self.shared.texture_epoch.fetch_add(1, Ordering::SeqCst);
    }

    /// The content key of a preview whose values were split off (`split_values`).
    fn key(
        &self,
        compiled: &CompiledGraph,
        values: &[(String, MaterialValue)],
        model: &PreviewModel,
        view: &PreviewView,
        size: u32,
    ) -> String {
        let asset = format!("{:?}", compiled.asset);
        // A glTF file's modification time: an edited model is drawn again.
        let modified = match model {
            PreviewModel::Gltf(path) => std::fs::metadata(path).and_then(|m| m.modified()).ok(),
            PreviewModel::Builtin(_) => None,
        };
        let rest = format!(
            "{:?}|{:?}|{:?}|{:?}|{:?}|{}|{}",
            values,
            compiled.default_keywords,
            model,
            modified,
            view,
            size,
            self.shared.texture_epoch.load(Ordering::SeqCst)
        );
        format!(
            "{:016x}",
            content_hash(&[asset.as_bytes(), rest.as_bytes()])
        )
    }

    /// Queues previews unless their images are cached or queued; returns their keys. A batch
    /// goes ahead of the batches queued before it (the user's latest edit is drawn first), in
    /// its own order.
    pub fn request_batch(&self, batch: Vec<PreviewSpec>) -> Vec<String> {
        let mut keys = Vec::with_capacity(batch.len());
        let mut jobs = Vec::new();
        let prepared: Vec<Job> = batch
            .into_iter()
            .map(|spec| {
                let mut compiled = spec.compiled;
                let values = split_values(&mut compiled);
                // As `penumbra graph preview`: a sphere for values that depend on geometry,
                // else a quad.
                let model = match (spec.model, spec.mesh) {
                    (Some(path), _) => PreviewModel::Gltf(path),
                    (None, Some(choice)) => PreviewModel::Builtin(choice.mesh()),
                    (None, None) if compiled.preview_3d => {
                        PreviewModel::Builtin(PreviewMesh::Sphere)
                    }
                    (None, None) => PreviewModel::Builtin(PreviewMesh::Quad),
                };
                let key = self.key(&compiled, &values, &model, &spec.view, spec.size);
                Job {
                    key,
                    compiled,
                    values,
                    model,
                    view: spec.view,
                    size: spec.size,
                }
            })
            .collect();
        {
            let mut entries = self
                .shared
                .entries
                .lock()
                .unwrap_or_else(PoisonError::into_inner);
            for job in prepared {
                let key = job.key.clone();
                if matches!(entries.get(&key), None | Some(Entry::Failed(_))) {
                    if entries.len() >= MAX_ENTRIES {
                        entries.retain(|_, e| matches!(e, Entry::Pending));
                    }
                    entries.insert(key.clone(), Entry::Pending);
                    jobs.push(job);
                }
                keys.push(key);
            }
        }
        if !jobs.is_empty() {
            let mut queue = self
                .shared
                .queue
                .lock()
                .unwrap_or_else(PoisonError::into_inner);
            for job in jobs.into_iter().rev() {
                queue.push_front(job);
            }
            self.shared.wake.notify_one();
        }
        keys
    }

    /// Queues one preview (see [`Previews::request_batch`]); returns its key.
    pub fn request(&self, spec: PreviewSpec) -> String {
        self.request_batch(vec![spec]).remove(0)
    }

    /// Whether `key` is known (cached, queued or failed).
    pub fn known(&self, key: &str) -> bool {
        self.shared
            .entries
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .contains_key(key)
    }

    /// Waits until preview `key` is drawn (`Err` with the reason if it failed or is unknown).
    pub async fn wait(&self, key: &str, timeout: Duration) -> Result<Rendered, String> {
        let deadline = Instant::now() + timeout;
        let mut events = self.shared.events.subscribe();
        loop {
            match self
                .shared
                .entries
                .lock()
                .unwrap_or_else(PoisonError::into_inner)
                .get(key)
            {
                None => {
                    return Err(format!(
                        "no preview `{key}`; request it with POST /api/previews"
                    ))
                }
                Some(Entry::Ready(r)) => return Ok(r.clone()),
                Some(Entry::Failed(m)) => return Err(m.clone()),
                Some(Entry::Pending) => {}
            }
            let left = deadline.saturating_duration_since(Instant::now());
            if left.is_zero() {
                return Err(format!("preview `{key}` is still rendering; try again"));
            }
            // Any event (or a lagged channel) means: look again.
            let _ = tokio::time::timeout(left.min(Duration::from_millis(500)), events.recv()).await;
        }
    }
}

fn render_thread(shared: Arc<Shared>) {
    // One renderer for the server's life: its variants, pipelines and preview scenes stay warm,
    // so a preview after the first costs a draw (and a pipeline only for a changed shader).
    let mut renderer = match GpuContext::new() {
        Ok(ctx) => {
            *shared
                .adapter
                .lock()
                .unwrap_or_else(PoisonError::into_inner) = Some(ctx.adapter_description());
            Ok(Renderer::new(ctx))
        }
        Err(e) => Err(format!("no GPU adapter for previews: {e}")),
    };
    loop {
        let job = {
            let mut queue = shared.queue.lock().unwrap_or_else(PoisonError::into_inner);
            loop {
                if let Some(job) = queue.pop_front() {
                    break job;
                }
                queue = shared
                    .wake
                    .wait(queue)
                    .unwrap_or_else(PoisonError::into_inner);
            }
        };
        let start = Instant::now();
        let result = match &mut renderer {
            Ok(renderer) => {
                let result = render(renderer, &job);
                *shared
                    .counters
                    .lock()
                    .unwrap_or_else(PoisonError::into_inner) = renderer.counters();
                result
            }
            Err(e) => Err(e.clone()),
        };
        let draw_ms = start.elapsed().as_secs_f64() * 1000.0;
        let event = match &result {
            Ok(_) => Event::PreviewReady {
                key: job.key.clone(),
                draw_ms,
            },
            Err(message) => Event::PreviewFailed {
                key: job.key.clone(),
                message: message.clone(),
            },
        };
        let entry = match result {
            Ok(png) => Entry::Ready(Rendered {
                png: Arc::new(png),
                draw_ms,
            }),
            Err(m) => Entry::Failed(m),
        };
        shared
            .entries
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .insert(job.key, entry);
        let _ = shared.events.send(event);
    }
}

fn render(renderer: &mut Renderer, job: &Job) -> Result<Vec<u8>, String> {
    let shader = penumbra_assets::loaded_graph(job.compiled.clone());
    let image = renderer
        .preview_with(
            &shader,
            &job.values,
            &job.model,
            &job.view,
            job.size,
            OutputKind::Png,
        )
        .map_err(|e| e.to_string())?;
    encode_png(&image)
}

/// Encodes an sRGB image as PNG with the encoder and settings `penumbra_render::write_image`
/// uses, so the page's image and `penumbra graph preview`'s file have the same bytes.
pub fn encode_png(image: &OutputImage) -> Result<Vec<u8>, String> {
    let OutputImage::Srgb8 {
        width,
        height,
        rgba,
    } = image
    else {
        return Err("a preview must be an 8-bit sRGB image".into());
    };
    let img = image::RgbaImage::from_raw(*width, *height, rgba.clone())
        .ok_or_else(|| "image size mismatch".to_string())?;
    let mut bytes = std::io::Cursor::new(Vec::new());
    img.write_to(&mut bytes, image::ImageFormat::Png)
        .map_err(|e| e.to_string())?;
    Ok(bytes.into_inner())
}
