//! Node and main previews: one long-lived GPU device on a dedicated render thread, and a cache
//! keyed by the content that determines an image (the compiled preview shader with its
//! material values, the mesh, the size), so an unchanged node is never rendered twice.
//!
//! This is the only module that calls the renderer; switching to another preview renderer
//! changes this file alone.

use std::collections::{HashMap, VecDeque};
use std::hash::{Hash, Hasher};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Condvar, Mutex};
use std::time::{Duration, Instant};

use penumbra_graph::CompiledGraph;
use penumbra_render::{GpuContext, OutputImage, OutputKind, PreviewMesh, Renderer};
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

struct Job {
    key: String,
    compiled: CompiledGraph,
    mesh: Option<MeshChoice>,
    size: u32,
}

struct Shared {
    entries: Mutex<HashMap<String, Entry>>,
    queue: Mutex<VecDeque<Job>>,
    wake: Condvar,
    events: broadcast::Sender<Event>,
    /// Bumped when a texture file of the project changes: images that sampled it are stale.
    texture_epoch: AtomicU64,
    adapter: Mutex<Option<String>>,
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
        });
        let thread_shared = shared.clone();
        std::thread::Builder::new()
            .name("penumbra-previews".into())
            .spawn(move || render_thread(thread_shared))
            .expect("spawning the preview thread");
        Previews { shared }
    }

    /// The adapter the previews render on, once the device is open.
    pub fn adapter(&self) -> Option<String> {
        self.shared.adapter.lock().unwrap().clone()
    }

    /// Marks images that sample textures as stale (a texture file changed on disk).
    pub fn textures_changed(&self) {
        self.shared.texture_epoch.fetch_add(1, Ordering::SeqCst);
    }

    /// The content key of a preview.
    pub fn key(&self, compiled: &CompiledGraph, mesh: Option<MeshChoice>, size: u32) -> String {
        let asset = format!("{:?}", compiled.asset);
        let rest = format!(
            "{:?}|{:?}|{}|{}|{}",
            compiled.default_keywords,
            mesh,
            size,
            compiled.preview_3d,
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
    pub fn request_batch(
        &self,
        batch: Vec<(CompiledGraph, Option<MeshChoice>, u32)>,
    ) -> Vec<String> {
        let mut keys = Vec::with_capacity(batch.len());
        let mut jobs = Vec::new();
        {
            let mut entries = self.shared.entries.lock().unwrap();
            for (compiled, mesh, size) in batch {
                let key = self.key(&compiled, mesh, size);
                if matches!(entries.get(&key), None | Some(Entry::Failed(_))) {
                    if entries.len() >= MAX_ENTRIES {
                        entries.retain(|_, e| matches!(e, Entry::Pending));
                    }
                    entries.insert(key.clone(), Entry::Pending);
                    jobs.push(Job {
                        key: key.clone(),
                        compiled,
                        mesh,
                        size,
                    });
                }
                keys.push(key);
            }
        }
        if !jobs.is_empty() {
            let mut queue = self.shared.queue.lock().unwrap();
            for job in jobs.into_iter().rev() {
                queue.push_front(job);
            }
            self.shared.wake.notify_one();
        }
        keys
    }

    /// Queues one preview (see [`Previews::request_batch`]); returns its key.
    pub fn request(&self, compiled: CompiledGraph, mesh: Option<MeshChoice>, size: u32) -> String {
        self.request_batch(vec![(compiled, mesh, size)]).remove(0)
    }

    /// Whether `key` is known (cached, queued or failed).
    pub fn known(&self, key: &str) -> bool {
        self.shared.entries.lock().unwrap().contains_key(key)
    }

    /// Waits until preview `key` is drawn (`Err` with the reason if it failed or is unknown).
    pub async fn wait(&self, key: &str, timeout: Duration) -> Result<Rendered, String> {
        let deadline = Instant::now() + timeout;
        let mut events = self.shared.events.subscribe();
        loop {
            match self.shared.entries.lock().unwrap().get(key) {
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
            *shared.adapter.lock().unwrap() = Some(ctx.adapter_description());
            Ok(Renderer::new(ctx))
        }
        Err(e) => Err(format!("no GPU adapter for previews: {e}")),
    };
    loop {
        let job = {
            let mut queue = shared.queue.lock().unwrap();
            loop {
                if let Some(job) = queue.pop_front() {
                    break job;
                }
                queue = shared.wake.wait(queue).unwrap();
            }
        };
        let start = Instant::now();
        let result = match &mut renderer {
            Ok(renderer) => render(renderer, job.compiled, job.mesh, job.size),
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
        shared.entries.lock().unwrap().insert(job.key, entry);
        let _ = shared.events.send(event);
    }
}

fn render(
    renderer: &mut Renderer,
    compiled: CompiledGraph,
    mesh: Option<MeshChoice>,
    size: u32,
) -> Result<Vec<u8>, String> {
    // As `penumbra graph preview`: a sphere for values that depend on geometry, else a quad.
    let mesh = match mesh {
        Some(choice) => choice.mesh(),
        None if compiled.preview_3d => PreviewMesh::Sphere,
        None => PreviewMesh::Quad,
    };
    let shader = penumbra_assets::loaded_graph(compiled);
    let image = renderer
        .preview(&shader, &[], mesh, size, OutputKind::Png)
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
