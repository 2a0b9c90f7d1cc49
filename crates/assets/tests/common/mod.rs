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

/// Renders scene text (read as the file `path`, so its relative paths resolve from that folder)
/// through `penumbra_assets::prepare` to float RGBA at the scene's size, with its camera.
pub fn render_scene_text(
    ctx: &GpuContext,
    text: &str,
    path: &std::path::Path,
) -> (Vec<f32>, penumbra_scene::Camera) {
    let scene =
        penumbra_scene::Scene::parse(text, Some(path)).unwrap_or_else(|e| panic!("{e}\n{text}"));
    let camera = scene.camera;
    let prepared = penumbra_assets::prepare(scene).unwrap_or_else(|e| panic!("{e}"));
    let options = penumbra_render::RenderOptions::from_scene(&prepared.scene, OutputKind::Exr);
    let mut renderer = Renderer::new(ctx.clone());
    let mut res = renderer
        .prepare(prepared, options)
        .unwrap_or_else(|e| panic!("{e}"));
    renderer.render(&mut res);
    match renderer.read_output(&res).unwrap() {
        OutputImage::Float { rgba, .. } => (rgba, camera),
        OutputImage::Srgb8 { .. } => panic!("EXR output is float"),
    }
}

/// Where the ray through each pixel centre of a square `size` x `size` frame meets the ground
/// plane y = 0, in pixel order; `None` where the ray never reaches it (the sky).
pub fn ground_points(camera: &penumbra_scene::Camera, size: u32) -> Vec<Option<glam::Vec3>> {
    use glam::{Vec4, Vec4Swizzles};
    let inverse = (camera.projection_matrix(1.0) * camera.view_matrix()).inverse();
    (0..size * size)
        .map(|i| {
            let ndc_x = ((i % size) as f32 + 0.5) / size as f32 * 2.0 - 1.0;
            let ndc_y = 1.0 - ((i / size) as f32 + 0.5) / size as f32 * 2.0;
            let unproject = |z: f32| {
                let p = inverse * Vec4::new(ndc_x, ndc_y, z, 1.0);
                p.xyz() / p.w
            };
            let (near, far) = (unproject(1.0), unproject(0.1));
            let ray = far - near;
            let t = -near.y / ray.y;
            (ray.y < 0.0 && t > 0.0).then(|| near + ray * t)
        })
        .collect()
}

/// URP's DistanceAttenuation of a point light of `range` at squared distance `d2`:
/// (1 / d²) · saturate(1 − (d² / range²)²)².
pub fn urp_distance_attenuation(d2: f32, range: f32) -> f32 {
    let factor = d2 / (range * range);
    let window = (1.0 - factor * factor).clamp(0.0, 1.0);
    window * window / d2
}
