//! Previews, as Shader Graph's preview windows: a shader (a graph node's value compiled to an
//! Unlit pass by penumbra-graph, or a whole graph) rendered on a preview mesh that fills an
//! orthographic view, by the long-lived [`Renderer`] so an editor re-renders only what changed.

use std::sync::Arc;

use glam::{Quat, Vec3, Vec4};
use penumbra_scene::{
    BuiltinMesh, Camera, MaterialDesc, MeshRef, ObjectDesc, Projection, Scene, ShaderRef,
};

use penumbra_shader::{prepare_scene, LoadedShader, MaterialValue, ShaderError, ShaderSource};

use crate::error::RenderError;
use crate::output::{OutputImage, OutputKind};
use crate::renderer::Renderer;
use crate::resources::{RenderOptions, SceneResources};

/// The mesh a preview is drawn on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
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
        // Resolved to the previewed shader by `Renderer::preview`.
        shader: ShaderRef::Builtin("lit".into()),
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

/// The scenes previews render in, one per (mesh, size, output), kept by the renderer so a
/// preview after the first only swaps the material's shader or values.
#[derive(Default)]
pub(crate) struct PreviewCache {
    scenes: Vec<((PreviewMesh, u32, OutputKind), SceneResources)>,
}

/// Resolves every shader reference of the preview scene to the previewed shader.
struct PreviewShader(LoadedShader);

impl ShaderSource for PreviewShader {
    fn load(&mut self, _: &ShaderRef) -> Result<LoadedShader, ShaderError> {
        Ok(self.0.clone())
    }
}

impl Renderer {
    /// Renders `shader` (a node's preview, a graph's main preview, or any shader with an Unlit
    /// or ForwardLit pass) on `mesh` filling a `size` x `size` orthographic view, with the
    /// material's values set to `values` (a preview's constants block, say). `OutputKind::Exr`
    /// keeps exact float values. The preview scene is built once per (mesh, size, output) and
    /// kept: a changed value rewrites one uniform block, a changed shader builds its pipeline.
    pub fn preview(
        &mut self,
        shader: &LoadedShader,
        values: &[(String, MaterialValue)],
        mesh: PreviewMesh,
        size: u32,
        kind: OutputKind,
    ) -> Result<OutputImage, RenderError> {
        let key = (mesh, size, kind);
        let mut res = match self.previews.scenes.iter().position(|(k, _)| *k == key) {
            Some(i) => {
                let mut res = self.previews.scenes.swap_remove(i).1;
                if !Arc::ptr_eq(&res.prepared.materials[0].material.shader, &shader.asset)
                    && *res.prepared.materials[0].material.shader != *shader.asset
                {
                    self.set_material_shader(&mut res, 0, shader.clone())?;
                } else if !res.prepared.materials[0]
                    .material
                    .keywords()
                    .iter()
                    .eq(sorted(&shader.default_keywords).into_iter())
                {
                    self.set_material_keywords(&mut res, 0, &shader.default_keywords)?;
                }
                res
            }
            None => {
                let scene = preview_scene(mesh);
                let options = RenderOptions {
                    width: size,
                    height: size,
                    ..RenderOptions::from_scene(&scene, kind)
                };
                let prepared = prepare_scene(scene, &mut PreviewShader(shader.clone()))?;
                self.prepare(prepared, options)?
            }
        };
        let result = (|| {
            for (reference, value) in values {
                if res.prepared.materials[0]
                    .material
                    .explicit_value(reference)
                    .as_ref()
                    != Some(value)
                {
                    self.set_material_value(&mut res, 0, reference, value.clone())?;
                }
            }
            self.render(&mut res);
            self.read_output(&res)
        })();
        self.previews.scenes.push((key, res));
        result
    }
}

fn sorted(keywords: &[String]) -> Vec<&String> {
    let mut sorted: Vec<&String> = keywords.iter().collect();
    sorted.sort();
    sorted.dedup();
    sorted
}
