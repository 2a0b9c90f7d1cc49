//! Shared helpers of the GPU tests above the renderer: a device that fails (never skips) without
//! an adapter, and graph previews through one long-lived renderer per test thread.
#![allow(dead_code)]

use std::sync::{Mutex, OnceLock};

use penumbra_render::{GpuContext, OutputImage, OutputKind, PreviewMesh, RenderError, Renderer};

/// A device, or a failure that says how to get one (GPU tests never skip). Also points the
/// variant cache of every renderer these tests build at a folder under target/tmp.
pub fn gpu() -> GpuContext {
    penumbra_shader::cache::set_process_default(penumbra_shader::CacheMode::Dir(
        std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("variant-cache"),
    ));
    GpuContext::new().unwrap_or_else(|e| panic!("GPU tests need an adapter: {e}"))
}

/// One long-lived renderer for every test of the binary, as an editor keeps one: a static, so
/// it is never dropped while wgpu's thread-locals are being torn down.
static RENDERER: OnceLock<Mutex<Renderer>> = OnceLock::new();

/// Renders a compiled graph preview (or whole graph) on `mesh` (default: a sphere when the
/// node depends on geometry, else a quad) with the tests' shared renderer (created on the
/// first caller's device; `ctx` proves an adapter exists).
pub fn render_graph_preview(
    ctx: &GpuContext,
    compiled: penumbra_graph::CompiledGraph,
    mesh: Option<PreviewMesh>,
    size: u32,
    kind: OutputKind,
) -> Result<OutputImage, RenderError> {
    let mesh = mesh.unwrap_or(if compiled.preview_3d {
        PreviewMesh::Sphere
    } else {
        PreviewMesh::Quad
    });
    let shader = penumbra_assets::loaded_graph(compiled);
    let renderer = RENDERER.get_or_init(|| Mutex::new(Renderer::new(ctx.clone())));
    // A test that panicked while holding it leaves the renderer itself intact.
    let mut renderer = renderer
        .lock()
        .unwrap_or_else(|poisoned| poisoned.into_inner());
    renderer.preview(&shader, &[], mesh, size, kind)
}
