//! Shared helpers of the GPU tests: a device, rendering scene text to float RGBA, and the
//! world position under each pixel.
#![allow(dead_code)]

use glam::{Vec3, Vec4, Vec4Swizzles};
use penumbra_render::{
    DebugView, GpuContext, OutputImage, OutputKind, RenderOptions, Renderer, SceneResources,
};
use penumbra_scene::Scene;
use penumbra_shader::{prepare_scene, StandardShaders};

/// A device, or a failure that says how to get one (GPU tests never skip). Also points the
/// variant cache of every renderer these tests build at a folder under target/tmp.
pub fn gpu() -> GpuContext {
    penumbra_shader::cache::set_process_default(penumbra_shader::CacheMode::Dir(
        std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("variant-cache"),
    ));
    GpuContext::new().unwrap_or_else(|e| panic!("GPU tests need an adapter: {e}"))
}

/// A float render of a scene.
pub struct Frame {
    /// Width.
    pub width: u32,
    /// Height.
    pub height: u32,
    /// Linear RGBA.
    pub rgba: Vec<f32>,
    /// The renderer, for its pipeline keys.
    pub renderer: Renderer,
    /// The scene's resources, for its cascades and draws.
    pub resources: SceneResources,
}

impl Frame {
    /// Red channel of pixel (x, y).
    pub fn red(&self, x: u32, y: u32) -> f32 {
        self.rgba[((y * self.width + x) * 4) as usize]
    }

    /// Where the ray through pixel centre (x, y) meets the plane y = `height`.
    pub fn ground_point(&self, x: u32, y: u32, height: f32) -> Option<Vec3> {
        let camera = &self.resources.scene().camera;
        let aspect = self.width as f32 / self.height as f32;
        let inverse = (camera.projection_matrix(aspect) * camera.view_matrix()).inverse();
        let ndc_x = (x as f32 + 0.5) / self.width as f32 * 2.0 - 1.0;
        let ndc_y = 1.0 - (y as f32 + 0.5) / self.height as f32 * 2.0;
        let unproject = |z: f32| {
            let p = inverse * Vec4::new(ndc_x, ndc_y, z, 1.0);
            p.xyz() / p.w
        };
        let (near, far) = (unproject(1.0), unproject(0.1));
        let dir = far - near;
        if dir.y.abs() < 1e-9 {
            return None;
        }
        let t = (height - near.y) / dir.y;
        (t > 0.0).then(|| near + dir * t)
    }
}

/// Renders scene text to float RGBA at the given size.
pub fn render(ctx: &GpuContext, text: &str, width: u32, height: u32) -> Frame {
    render_with(ctx, text, width, height, DebugView::None)
}

/// Renders scene text to float RGBA at the given size with a debug view.
pub fn render_with(
    ctx: &GpuContext,
    text: &str,
    width: u32,
    height: u32,
    debug_view: DebugView,
) -> Frame {
    let scene = Scene::parse(text, None).unwrap_or_else(|e| panic!("test scene: {e}\n{text}"));
    let mut options = RenderOptions::from_scene(&scene, OutputKind::Exr);
    options.width = width;
    options.height = height;
    options.msaa = 1;
    options.debug_view = debug_view;
    let prepared = prepare_scene(scene, &mut StandardShaders).unwrap_or_else(|e| panic!("{e}"));
    let mut renderer = Renderer::new(ctx.clone());
    let mut resources = renderer
        .prepare(prepared, options)
        .unwrap_or_else(|e| panic!("{e}"));
    renderer.render(&mut resources);
    let OutputImage::Float { rgba, .. } = renderer.read_output(&resources).unwrap() else {
        panic!("EXR output is float")
    };
    Frame {
        width,
        height,
        rgba,
        renderer,
        resources,
    }
}

/// Per pixel, how much light the shadow removed: 1 - lit(shadows on) / lit(shadows off), using
/// red (0 = unshadowed, 1 = fully shadowed). Pixels that are dark either way count as 0.
pub fn shadow_amount(on: &Frame, off: &Frame) -> Vec<f32> {
    (0..on.width * on.height)
        .map(|i| {
            let a = on.rgba[i as usize * 4];
            let b = off.rgba[i as usize * 4];
            if b <= 1e-4 {
                0.0
            } else {
                (1.0 - a / b).clamp(0.0, 1.0)
            }
        })
        .collect()
}
