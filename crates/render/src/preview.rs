//! Previews, as Shader Graph's preview windows: a shader (a graph node's value compiled to an
//! Unlit pass by penumbra-graph, or a whole graph) rendered on a preview mesh that fills an
//! orthographic view, by the long-lived [`Renderer`] so an editor re-renders only what changed.
//! [`Renderer::preview_with`] adds what a main preview window offers: a glTF model instead of
//! a built-in mesh, an orbiting and zooming camera, and the light's direction.

use std::path::PathBuf;
use std::sync::Arc;
use std::time::SystemTime;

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

/// What a preview is drawn on.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub enum PreviewModel {
    /// A built-in preview mesh.
    Builtin(PreviewMesh),
    /// Every mesh of a glTF file (`.gltf` / `.glb`) with its node transforms, centred and
    /// framed so its bounding sphere fills the view; every primitive gets the previewed shader.
    Gltf(PathBuf),
}

/// How a preview is looked at: the camera orbiting its target (the mesh's centre) and zoom,
/// and the main light. The default is the fixed view of [`Renderer::preview`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PreviewView {
    /// Degrees the camera has orbited about the world's +Y axis from the default view
    /// (positive: the camera moves towards +X, so the mesh turns to the left).
    pub yaw: f32,
    /// Degrees the camera has orbited upwards from the default view (negative: down). The
    /// total elevation stays within ±90° (straight down or up), so the view never turns over.
    pub pitch: f32,
    /// Magnification of the orthographic view: 1 frames the mesh as the default view does,
    /// 2 shows it twice as large. 0.1 to 10.
    pub zoom: f32,
    /// The direction the main light travels (world space, as a scene file's `direction`);
    /// `None` keeps the preview's default light, from the upper right front.
    pub light_direction: Option<Vec3>,
}

impl Default for PreviewView {
    fn default() -> Self {
        PreviewView {
            yaw: 0.0,
            pitch: 0.0,
            zoom: 1.0,
            light_direction: None,
        }
    }
}

impl PreviewView {
    fn validate(&self) -> Result<(), RenderError> {
        if !(self.yaw.is_finite() && self.pitch.is_finite()) {
            return Err(RenderError::Invalid(format!(
                "preview orbit yaw {} / pitch {} must be finite degrees",
                self.yaw, self.pitch
            )));
        }
        if !(0.1..=10.0).contains(&self.zoom) {
            return Err(RenderError::Invalid(format!(
                "preview zoom {} is out of range; use 0.1 to 10",
                self.zoom
            )));
        }
        if let Some(d) = self.light_direction {
            if !d.is_finite() || d.length() < 1e-6 {
                return Err(RenderError::Invalid(format!(
                    "preview light direction {d} must be a finite, non-zero vector"
                )));
            }
        }
        Ok(())
    }
}

/// The direction the preview light travels by default: from the upper right front (seen from
/// the default view) towards the lower left back.
pub fn default_preview_light() -> Vec3 {
    Vec3::new(-0.4, -0.6, -0.7).normalize()
}

/// The camera of `view`, orbiting `target` from `default` (which looks at `target`).
fn orbit_camera(default: &Camera, target: Vec3, view: &PreviewView) -> Camera {
    if view.yaw == 0.0 && view.pitch == 0.0 && view.zoom == 1.0 {
        // Exactly the default: the same bits as `Renderer::preview`.
        return *default;
    }
    let offset = default.position - target;
    let distance = offset.length();
    // The default view's elevation: 0 looking along -Z, 90 looking straight down (the plane).
    let base = (offset.y / distance).clamp(-1.0, 1.0).asin().to_degrees();
    let elevation = (base + view.pitch).clamp(-90.0, 90.0);
    let rotation = Quat::from_rotation_y(view.yaw.to_radians())
        * Quat::from_rotation_x(-elevation.to_radians());
    let projection = match default.projection {
        Projection::Orthographic { size, near, far } => Projection::Orthographic {
            size: size / view.zoom,
            near,
            far,
        },
        other => other,
    };
    Camera {
        position: target + rotation * Vec3::new(0.0, 0.0, distance),
        rotation,
        projection,
        target: Some(target),
    }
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
        target: None,
        position,
        rotation,
        projection: Projection::Orthographic {
            size,
            near: 0.1,
            far: 10.0,
        },
    };
    scene.main_light.shadows = false;
    scene.main_light.direction = default_preview_light();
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
        render_queue: None,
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
        layer: 0,
        smooth_normals: false,
        line: 0,
    }];
    scene
}

/// A kept preview scene's key: model, its file's modification time, size, output, and whether
/// the shader is full-screen.
type PreviewKey = (PreviewModel, Option<SystemTime>, u32, OutputKind, bool);

/// Preview scenes kept at most (each holds its targets and mesh buffers).
const MAX_PREVIEW_SCENES: usize = 12;

/// A kept preview scene.
struct PreviewScene {
    /// Model (with a glTF file's modification time, so an edited file is loaded again), size
    /// and output, and whether the previewed shader is full-screen (drawn as a feature over
    /// the mesh, not on it).
    key: PreviewKey,
    res: SceneResources,
    /// The default view's camera, and the point it looks at.
    camera: Camera,
    target: Vec3,
}

/// The scenes previews render in, one per (model, size, output), kept by the renderer so a
/// preview after the first only swaps the material's shader or values (most recently used
/// last).
#[derive(Default)]
pub(crate) struct PreviewCache {
    scenes: Vec<PreviewScene>,
}

/// Resolves the preview scene's shader references: the previewed shader, except for the
/// surface a full-screen shader is previewed over (the built-in `lit`).
struct PreviewShader(LoadedShader);

impl ShaderSource for PreviewShader {
    fn load(&mut self, reference: &ShaderRef) -> Result<LoadedShader, ShaderError> {
        if *reference == ShaderRef::Builtin(FULL_SCREEN_SURFACE.into()) {
            return penumbra_shader::StandardShaders.load(&ShaderRef::Builtin("lit".into()));
        }
        Ok(self.0.clone())
    }
}

/// The preview scene's name for the built-in `lit`, which the preview mesh has under a
/// full-screen shader's preview (every other reference means the previewed shader).
const FULL_SCREEN_SURFACE: &str = "preview surface: lit";

/// Whether a shader draws only full-screen passes (a `fullscreen` graph): it is previewed as
/// a Full Screen Pass over the lit preview mesh, not on it.
fn full_screen_only(shader: &LoadedShader) -> bool {
    let passes = &shader.asset.passes;
    !passes.is_empty()
        && passes
            .iter()
            .all(|p| p.light_mode == penumbra_shader::LightMode::FullScreen)
}

/// Puts the preview scene's material (the previewed shader) in a Full Screen Pass drawn over
/// the preview mesh, which gets a grey lit material: Unity previews a Fullscreen graph over
/// the frame too.
fn preview_over_frame(scene: &mut Scene) {
    scene.materials.push(MaterialDesc {
        name: "preview surface".into(),
        shader: ShaderRef::Builtin(FULL_SCREEN_SURFACE.into()),
        properties: Default::default(),
        keywords: Vec::new(),
        disabled_keywords: Vec::new(),
        render_queue: None,
        line: 0,
    });
    for object in &mut scene.objects {
        object.material = Some("preview surface".into());
    }
    scene.render_features.push(penumbra_scene::RenderFeature {
        name: "preview".into(),
        enabled: true,
        kind: penumbra_scene::RenderFeatureKind::FullScreenPass(penumbra_scene::FullScreenPass {
            event: penumbra_scene::RenderPassEvent::BeforeRenderingPostProcessing,
            material: "preview".into(),
            pass: None,
        }),
        line: 0,
    });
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
        self.preview_with(
            shader,
            values,
            &PreviewModel::Builtin(mesh),
            &PreviewView::default(),
            size,
            kind,
        )
    }

    /// [`Renderer::preview`] on any [`PreviewModel`] (a glTF file too) seen as `view` says
    /// (orbit, zoom, light). The scene is kept per (model, size, output); a changed view moves
    /// the camera and light of the kept scene, building nothing.
    pub fn preview_with(
        &mut self,
        shader: &LoadedShader,
        values: &[(String, MaterialValue)],
        model: &PreviewModel,
        view: &PreviewView,
        size: u32,
        kind: OutputKind,
    ) -> Result<OutputImage, RenderError> {
        view.validate()?;
        let modified = match model {
            PreviewModel::Builtin(_) => None,
            PreviewModel::Gltf(path) => std::fs::metadata(path).and_then(|m| m.modified()).ok(),
        };
        let key = (
            model.clone(),
            modified,
            size,
            kind,
            full_screen_only(shader),
        );
        let mut scene = match self.previews.scenes.iter().position(|s| s.key == key) {
            Some(i) => {
                let mut scene = self.previews.scenes.remove(i);
                let res = &mut scene.res;
                let result =
                    if !Arc::ptr_eq(&res.prepared.materials[0].material.shader, &shader.asset)
                        && *res.prepared.materials[0].material.shader != *shader.asset
                    {
                        self.set_material_shader(res, 0, shader.clone())
                    } else if let Some(wanted) =
                        changed_keywords(&res.prepared.materials[0].material, shader)
                    {
                        self.set_material_keywords(res, 0, &wanted)
                    } else {
                        Ok(())
                    };
                // A failed swap may leave the material half-replaced: the scene is dropped and
                // built again by the next preview.
                result?;
                scene
            }
            None => {
                if self.previews.scenes.len() >= MAX_PREVIEW_SCENES {
                    self.previews.scenes.remove(0);
                }
                self.preview_scene_resources(shader, model, key, size, kind)?
            }
        };
        let res = &mut scene.res;
        res.prepared.scene.camera = orbit_camera(&scene.camera, scene.target, view);
        res.prepared.scene.main_light.direction = view
            .light_direction
            .map(|d| d.normalize())
            .unwrap_or_else(default_preview_light);
        let result = (|| {
            for (reference, value) in values {
                if res.prepared.materials[0]
                    .material
                    .explicit_value(reference)
                    .as_ref()
                    != Some(value)
                {
                    self.set_material_value(res, 0, reference, value.clone())?;
                }
            }
            self.render(res);
            self.read_output(res)
        })();
        self.previews.scenes.push(scene);
        result
    }

    fn preview_scene_resources(
        &mut self,
        shader: &LoadedShader,
        model: &PreviewModel,
        key: PreviewKey,
        size: u32,
        kind: OutputKind,
    ) -> Result<PreviewScene, RenderError> {
        let scene = match model {
            PreviewModel::Builtin(mesh) => preview_scene(*mesh),
            PreviewModel::Gltf(path) => {
                let mut scene = preview_scene(PreviewMesh::Sphere);
                scene.objects[0].mesh = MeshRef::Gltf {
                    path: path.clone(),
                    node: None,
                    mesh: None,
                };
                scene
            }
        };
        let mut scene = scene;
        if key.4 {
            preview_over_frame(&mut scene);
        }
        let options = RenderOptions {
            width: size,
            height: size,
            ..RenderOptions::from_scene(&scene, kind)
        };
        let mut prepared = prepare_scene(scene, &mut PreviewShader(shader.clone()))?;
        let mut target = Vec3::ZERO;
        if let PreviewModel::Gltf(path) = model {
            let (centre, radius) = model_bounds(&prepared).ok_or_else(|| {
                RenderError::Invalid(format!(
                    "{}: the glTF file has no triangles to preview; choose a file with a mesh",
                    path.display()
                ))
            })?;
            // The built-in sphere's framing, scaled to the model: radius 0.5 at distance 3.
            let scale = radius / 0.5;
            target = centre;
            prepared.scene.camera = Camera {
                target: Some(centre),
                position: centre + Vec3::new(0.0, 0.0, 3.0 * scale),
                rotation: Quat::IDENTITY,
                projection: Projection::Orthographic {
                    size: radius,
                    near: 0.1 * scale,
                    far: 10.0 * scale,
                },
            };
        }
        let camera = prepared.scene.camera;
        let res = self.prepare(prepared, options)?;
        Ok(PreviewScene {
            key,
            res,
            camera,
            target,
        })
    }
}

/// The bounding sphere (centre, radius) of every draw of a prepared scene, from the
/// axis-aligned box of its transformed vertices; `None` without vertices.
fn model_bounds(prepared: &penumbra_shader::PreparedScene) -> Option<(Vec3, f32)> {
    let mut min = Vec3::splat(f32::INFINITY);
    let mut max = Vec3::splat(f32::NEG_INFINITY);
    for draw in &prepared.draws {
        let mesh = &prepared.meshes[draw.mesh].data;
        if mesh.indices.is_empty() {
            continue;
        }
        for p in &mesh.positions {
            let p = draw.transform.transform_point3(Vec3::from(*p));
            if p.is_finite() {
                min = min.min(p);
                max = max.max(p);
            }
        }
    }
    if !(min.is_finite() && max.is_finite()) {
        return None;
    }
    let radius = ((max - min).length() * 0.5).max(1e-4);
    Some(((min + max) * 0.5, radius))
}

/// The keywords the preview material should have for `shader` (its defaults that the shader
/// declares; a graph's default keywords include ones only other passes use), when they differ
/// from the material's.
fn changed_keywords(
    material: &penumbra_shader::Material,
    shader: &LoadedShader,
) -> Option<Vec<String>> {
    let declared = material.declared_keywords();
    let wanted: std::collections::BTreeSet<&String> = shader
        .default_keywords
        .iter()
        .filter(|k| declared.contains(*k))
        .collect();
    (!material.keywords().iter().eq(wanted.iter().copied()))
        .then(|| wanted.into_iter().cloned().collect())
}
