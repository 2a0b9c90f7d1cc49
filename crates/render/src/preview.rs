//! Node previews for shader graphs, as Shader Graph's preview windows: a graph node's value
//! compiled to an Unlit pass (`penumbra_graph::compile_preview`) and rendered on a preview mesh
//! that fills an orthographic view. Library code so an editor can keep one device and re-render
//! the node a user changed.

use std::sync::Arc;

use glam::{Quat, Vec3, Vec4};
use penumbra_scene::{
    BuiltinMesh, Camera, MaterialDesc, MeshRef, ObjectDesc, Projection, Scene, ShaderRef,
};

use crate::device::GpuContext;
use crate::error::RenderError;
use crate::renderer::{LoadedShader, OutputImage, OutputKind, RenderOptions, SceneRenderer};

/// The mesh a preview is drawn on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PreviewMesh {
    /// UV sphere, radius 0.5.
    Sphere,
    /// Unit cube.
    Cube,
    /// 1 x 1 quad facing the camera (uv (0, 0) at the top-left of the image).
    Quad,
    /// 1 x 1 plane seen from above.
    Plane,
}

const PREVIEW_SHADER: &str = "<graph preview>";

/// The preview scene: the mesh filling an orthographic view, lit by a fixed main light.
pub fn preview_scene(mesh: PreviewMesh) -> Scene {
    let mut scene = Scene::default();
    let (builtin, position, rotation) = match mesh {
        PreviewMesh::Sphere => (
            BuiltinMesh::DEFAULT_SPHERE,
            Vec3::new(0.0, 0.0, 3.0),
            Quat::IDENTITY,
        ),
        PreviewMesh::Cube => (BuiltinMesh::Cube, Vec3::new(0.0, 0.0, 3.0), Quat::IDENTITY),
        PreviewMesh::Quad => (BuiltinMesh::Quad, Vec3::new(0.0, 0.0, 3.0), Quat::IDENTITY),
        PreviewMesh::Plane => (
            BuiltinMesh::Plane,
            Vec3::new(0.0, 3.0, 0.0),
            Quat::from_rotation_x(-std::f32::consts::FRAC_PI_2),
        ),
    };
    let size = if mesh == PreviewMesh::Cube { 0.8 } else { 0.5 };
    scene.camera = Camera {
        position,
        rotation,
        projection: Projection::Orthographic {
            size,
            near: 0.1,
            far: 10.0,
        },
    };
    scene.main_light.shadows = false;
    scene.main_light.direction = Vec3::new(-0.4, -0.6, -0.7).normalize();
    scene.settings.clear_color = Vec4::ZERO;
    scene.settings.hdr = true;
    scene.settings.msaa = 1;
    scene.materials = vec![MaterialDesc {
        name: "preview".into(),
        shader: ShaderRef::Builtin(PREVIEW_SHADER.into()),
        properties: Default::default(),
        keywords: Vec::new(),
        disabled_keywords: Vec::new(),
        line: 0,
    }];
    scene.objects = vec![ObjectDesc {
        name: "preview".into(),
        mesh: MeshRef::Builtin(builtin),
        position: Vec3::ZERO,
        rotation: Quat::IDENTITY,
        scale: Vec3::ONE,
        material: Some("preview".into()),
        cast_shadows: false,
        receive_shadows: false,
        line: 0,
    }];
    scene
}

/// Renders a compiled preview (or any compiled graph) on `mesh` (default: a sphere when the
/// node depends on geometry, else a quad) into a `size` x `size` image: `OutputKind::Exr` keeps
/// exact float values.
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
    let scene = preview_scene(mesh);
    let options = RenderOptions {
        width: size,
        height: size,
        ..RenderOptions::from_scene(&scene, kind)
    };
    let shader = LoadedShader {
        asset: Arc::new(compiled.asset),
        default_keywords: compiled.default_keywords,
    };
    let mut renderer =
        SceneRenderer::with_shaders(ctx, scene, options, &[(PREVIEW_SHADER.to_string(), shader)])?;
    renderer.render(ctx);
    renderer.read_output(ctx)
}
