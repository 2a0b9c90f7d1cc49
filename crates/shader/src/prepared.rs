//! A scene turned into what the GPU needs, on the CPU: every shader reference resolved, materials
//! with their values and keywords, meshes and images loaded, one draw per object (or glTF
//! primitive) with its transform. The renderer takes a [`PreparedScene`] and never reads files or
//! compiles graphs itself.
//!
//! Shader references are resolved by a [`ShaderSource`]: [`StandardShaders`] knows the built-in
//! shaders and `.shader.toml` files; `penumbra-assets` adds shader graphs, which this crate cannot
//! compile (the graph compiler sits above it).

use std::collections::{BTreeMap, BTreeSet, HashMap};
use std::path::{Path, PathBuf};
use std::sync::Arc;

use glam::Mat4;
use penumbra_scene::{
    load_gltf_scene, validate_lights, GltfSelection, ImageData, LightDesc, MeshData, MeshRef,
    Scene, ShaderRef,
};

use crate::asset::ShaderAsset;
use crate::error::ShaderError;
use crate::keywords::pipeline_keywords;
use crate::material::{Material, MaterialValue, TextureSource};
use crate::variant::VariantKey;

/// A shader ready for materials: the asset and the keywords a new material starts with (a
/// graph's boolean keywords whose default is on; none for `.shader.toml` shaders).
#[derive(Debug, Clone)]
pub struct LoadedShader {
    /// The asset.
    pub asset: Arc<ShaderAsset>,
    /// Keywords enabled on a new material.
    pub default_keywords: Vec<String>,
}

impl LoadedShader {
    /// A shader whose new materials start with no keyword enabled.
    pub fn new(asset: ShaderAsset) -> LoadedShader {
        LoadedShader {
            asset: Arc::new(asset),
            default_keywords: Vec::new(),
        }
    }
}

/// Resolves a scene's shader references.
pub trait ShaderSource {
    /// Loads (or compiles) the shader a reference names.
    fn load(&mut self, reference: &ShaderRef) -> Result<LoadedShader, ShaderError>;
}

/// The built-in shaders and `.shader.toml` files. Graphs are refused: they are compiled by
/// `penumbra-assets`, which wraps this source.
pub struct StandardShaders;

impl ShaderSource for StandardShaders {
    fn load(&mut self, reference: &ShaderRef) -> Result<LoadedShader, ShaderError> {
        match reference {
            ShaderRef::Builtin(name) => Ok(LoadedShader::new(ShaderAsset::builtin(name)?)),
            ShaderRef::File(path) => Ok(LoadedShader::new(ShaderAsset::load(path)?)),
            ShaderRef::Graph(path) => Err(ShaderError::Scene(format!(
                "{}: shader graphs are compiled by penumbra-assets; prepare the scene with \
                 `penumbra_assets::prepare` instead of `penumbra_shader::prepare_scene`",
                path.display()
            ))),
        }
    }
}

/// A mesh of the scene, shared by every draw that uses it.
#[derive(Debug, Clone)]
pub struct PreparedMesh {
    /// Name for captures (`sphere`, `model.glb:Body/0`).
    pub name: String,
    /// The vertex data.
    pub data: Arc<MeshData>,
}

/// A material with the index of its shader in [`PreparedScene::shaders`].
#[derive(Debug, Clone)]
pub struct PreparedMaterial {
    /// Values and keywords.
    pub material: Material,
    /// Index into [`PreparedScene::shaders`].
    pub shader: usize,
}

/// One draw: an object's mesh (or one glTF primitive of it) with a material.
#[derive(Debug, Clone)]
pub struct PreparedDraw {
    /// Object name (glTF primitives add `/mesh/index`).
    pub name: String,
    /// Index into [`PreparedScene::meshes`].
    pub mesh: usize,
    /// Index into [`PreparedScene::materials`].
    pub material: usize,
    /// Object to world.
    pub transform: Mat4,
    /// Whether the draw casts shadows.
    pub cast_shadows: bool,
    /// Whether the draw receives shadows.
    pub receive_shadows: bool,
    /// The object's layer (0 to 31), which render features filter on.
    pub layer: u32,
}

/// Everything a renderer needs to draw a scene, built on the CPU.
#[derive(Debug, Clone)]
pub struct PreparedScene {
    /// Camera, lights, ambient and settings (and the object and material descriptions).
    pub scene: Scene,
    /// Shaders, each once however many materials use it.
    pub shaders: Vec<LoadedShader>,
    /// Materials: the scene's, then glTF and default materials in first-use order.
    pub materials: Vec<PreparedMaterial>,
    /// Meshes, each once however many draws use it.
    pub meshes: Vec<PreparedMesh>,
    /// Decoded image files that materials reference, by path.
    pub images: BTreeMap<PathBuf, Arc<ImageData>>,
    /// Cubemaps that materials' Cubemap properties reference, each its mip chain (mip 0 to
    /// 1 x 1), by source: one equirectangular image's path or the six face paths.
    pub cubes: BTreeMap<Vec<PathBuf>, Arc<Vec<penumbra_scene::environment::CubeLevel>>>,
    /// Draws in scene order.
    pub draws: Vec<PreparedDraw>,
    /// Keywords the pipeline enables from the scene (shadow state, additional lights).
    pub pipeline_keywords: BTreeSet<String>,
    /// Every additional light: the scene file's `[[lights]]`, then each glTF object's
    /// `KHR_lights_punctual` lights placed by the object's transform (named `object/node/light`).
    pub lights: Vec<LightDesc>,
    /// The scene's `[environment]` baked (reflection cube mips and SH), when it has one.
    pub environment: Option<Arc<penumbra_scene::EnvironmentMap>>,
}

/// The name of the material objects without one get (Unity's default material is Lit too).
pub const DEFAULT_MATERIAL: &str = "default (lit)";

/// The most decoded image-file data one scene may hold: 1 GiB of RGBA8 (four 8192 x 8192
/// textures, or 64 at 2048 x 2048). The renderer uploads every image with its mip chain (a
/// third more), so this keeps a scene's textures within what a GPU with 2 GiB of memory, or an
/// integrated GPU sharing the system's, can hold next to its targets; a scene that needs more
/// nearly always names full-resolution source images by mistake.
pub const MAX_SCENE_TEXTURE_BYTES: usize = 1 << 30;

impl PreparedScene {
    /// The scene's file for messages, or `<built-in scene>`.
    pub fn scene_file(&self) -> String {
        scene_file(&self.scene)
    }

    /// The variant of pass `pass` a material draws with: the pass's selection from the
    /// material's keywords plus the pipeline's (the one path the renderer and
    /// `penumbra shader variants --scene` both take).
    pub fn material_variant(&self, material: &PreparedMaterial, pass: usize) -> VariantKey {
        let mut enabled = material.material.keywords().clone();
        enabled.extend(self.pipeline_keywords.iter().cloned());
        material.material.shader.passes[pass].select_variant(&enabled)
    }

    /// Loads any image file a material value names that is not loaded yet (after a value
    /// changed), so the renderer never reads files.
    pub fn load_material_images(&mut self) -> Result<(), ShaderError> {
        let scene_path = scene_file(&self.scene);
        for entry in &self.materials {
            let material = &entry.material;
            for property in &material.shader.properties {
                if let crate::asset::PropertyKind::Cubemap { .. } = property.kind {
                    let source = match material.value(&property.reference) {
                        Some(MaterialValue::Texture(TextureSource::File(path))) => {
                            penumbra_scene::EnvironmentSource::Equirect(path)
                        }
                        Some(MaterialValue::Texture(TextureSource::Faces(paths))) => {
                            penumbra_scene::EnvironmentSource::Cubemap(paths)
                        }
                        _ => continue,
                    };
                    if let std::collections::btree_map::Entry::Vacant(slot) =
                        self.cubes.entry(cube_key(&source))
                    {
                        let what = |message: String| {
                            ShaderError::Scene(format!(
                                "{scene_path}: material `{}`, cubemap `{}`: {message}",
                                material.name, property.reference
                            ))
                        };
                        let radiance = source
                            .load_radiance(&|m| {
                                penumbra_scene::SceneError::invalid(Path::new(""), None, m)
                            })
                            .map_err(|e| what(cube_error_message(e)))?;
                        let mips = penumbra_scene::environment::cube_mips(&radiance);
                        slot.insert(Arc::new(mips));
                    }
                    continue;
                }
                if let Some(MaterialValue::Texture(TextureSource::File(path))) =
                    material.value(&property.reference)
                {
                    #[allow(clippy::map_entry)] // the budget check reads the map first
                    if !self.images.contains_key(&path) {
                        let image = ImageData::load(&path)?;
                        within_texture_budget(
                            &self.images,
                            &path,
                            &image,
                            &scene_file(&self.scene),
                            MAX_SCENE_TEXTURE_BYTES,
                        )?;
                        self.images.insert(path, Arc::new(image));
                    }
                }
            }
        }
        Ok(())
    }
}

/// The key a cubemap source is found by in [`PreparedScene::cubes`].
pub fn cube_key(source: &penumbra_scene::EnvironmentSource) -> Vec<PathBuf> {
    match source {
        penumbra_scene::EnvironmentSource::Equirect(path) => vec![path.clone()],
        penumbra_scene::EnvironmentSource::Cubemap(paths) => paths.to_vec(),
    }
}

/// The message of a cubemap loading error, without the place its `what` left empty.
fn cube_error_message(e: penumbra_scene::SceneError) -> String {
    match e {
        penumbra_scene::SceneError::Invalid { message, .. } => message,
        other => other.to_string(),
    }
}

/// Refuses `image` (from `path`) when it would bring the decoded images over `limit` bytes.
fn within_texture_budget(
    images: &BTreeMap<PathBuf, Arc<ImageData>>,
    path: &Path,
    image: &ImageData,
    scene_file: &str,
    limit: usize,
) -> Result<(), ShaderError> {
    let total = images.values().map(|i| i.rgba8.len()).sum::<usize>() + image.rgba8.len();
    if total <= limit {
        return Ok(());
    }
    Err(ShaderError::Scene(format!(
        "{scene_file}: image {} ({}x{}) brings the scene's decoded textures to {} MiB, over the \
         limit of {} MiB; use smaller images (or fewer)",
        path.display(),
        image.width,
        image.height,
        total.div_ceil(1 << 20),
        limit >> 20
    )))
}

fn scene_file(scene: &Scene) -> String {
    scene
        .source
        .as_ref()
        .map(|p| p.display().to_string())
        .unwrap_or_else(|| "<built-in scene>".into())
}

/// Resolves shaders, builds materials, loads meshes and images: a scene as the GPU needs it.
/// Errors name the scene file and line and the fix.
pub fn prepare_scene(
    scene: Scene,
    shaders: &mut dyn ShaderSource,
) -> Result<PreparedScene, ShaderError> {
    let file = scene_file(&scene);
    // First: a missing or unreadable environment image fails before any other work.
    let environment = scene
        .environment
        .as_ref()
        .map(|e| e.load())
        .transpose()?
        .map(Arc::new);
    let mut prepared = PreparedScene {
        environment,
        shaders: Vec::new(),
        materials: Vec::new(),
        meshes: Vec::new(),
        images: BTreeMap::new(),
        cubes: BTreeMap::new(),
        draws: Vec::new(),
        pipeline_keywords: BTreeSet::new(),
        lights: scene.lights.clone(),
        scene: Scene::default(),
    };
    let mut builder = Builder {
        source: shaders,
        shader_index: HashMap::new(),
        prepared: &mut prepared,
    };
    let mut material_by_name = HashMap::new();
    for desc in &scene.materials {
        let shader = builder.shader(&desc.shader)?;
        let loaded = &builder.prepared.shaders[shader];
        let material =
            Material::from_desc(desc, loaded.asset.clone(), &loaded.default_keywords, &file)?;
        material_by_name.insert(desc.name.clone(), builder.prepared.materials.len());
        builder
            .prepared
            .materials
            .push(PreparedMaterial { material, shader });
    }

    let mut builtin_meshes = HashMap::new();
    for object in &scene.objects {
        let object_transform =
            Mat4::from_scale_rotation_translation(object.scale, object.rotation, object.position);
        let scene_material = match &object.material {
            Some(name) => Some(*material_by_name.get(name).ok_or_else(|| {
                let names: Vec<&str> = scene.materials.iter().map(|m| m.name.as_str()).collect();
                ShaderError::Scene(format!(
                    "{file}:{}: object `{}` uses material `{name}`, which the scene does not define; defined materials: {}",
                    object.line,
                    object.name,
                    names.join(", ")
                ))
            })?),
            None => None,
        };
        let push_draw = |prepared: &mut PreparedScene, name, mesh, material, transform| {
            prepared.draws.push(PreparedDraw {
                name,
                mesh,
                material,
                transform,
                cast_shadows: object.cast_shadows,
                receive_shadows: object.receive_shadows,
                layer: object.layer,
            })
        };
        match &object.mesh {
            MeshRef::Builtin(builtin) => {
                let smooth = object.smooth_normals;
                let mesh = *builtin_meshes.entry((*builtin, smooth)).or_insert_with(|| {
                    let mut data = MeshData::builtin(*builtin);
                    if smooth {
                        data.bake_smooth_normals();
                    }
                    builder.prepared.meshes.push(PreparedMesh {
                        name: format!("{builtin:?}").to_lowercase(),
                        data: Arc::new(data),
                    });
                    builder.prepared.meshes.len() - 1
                });
                let material = match scene_material {
                    Some(m) => m,
                    None => builder.default_material()?,
                };
                push_draw(
                    builder.prepared,
                    object.name.clone(),
                    mesh,
                    material,
                    object_transform,
                );
            }
            MeshRef::Gltf { path, node, mesh } => {
                let selection = GltfSelection {
                    node: node.clone(),
                    mesh: mesh.clone(),
                };
                let gltf = load_gltf_scene(path, &selection)?;
                for light in &gltf.lights {
                    let mut light = light.clone();
                    light.name = format!("{}/{}", object.name, light.name);
                    light.position = object_transform.transform_point3(light.position);
                    light.direction = object_transform
                        .transform_vector3(light.direction)
                        .try_normalize()
                        .unwrap_or(light.direction);
                    builder.prepared.lights.push(light);
                }
                if !gltf.lights.is_empty() {
                    // Named after the glTF file: its lights are where a bad value came from.
                    validate_lights(path, &builder.prepared.lights[scene.lights.len()..])
                        .map_err(|e| ShaderError::Scene(e.to_string()))?;
                }
                for mut primitive in gltf.primitives {
                    if object.smooth_normals {
                        primitive.mesh.bake_smooth_normals();
                    }
                    builder.prepared.meshes.push(PreparedMesh {
                        name: format!(
                            "{}:{}",
                            path.file_name().and_then(|f| f.to_str()).unwrap_or("gltf"),
                            primitive.name
                        ),
                        data: Arc::new(primitive.mesh),
                    });
                    let mesh = builder.prepared.meshes.len() - 1;
                    let material = match scene_material {
                        Some(m) => m,
                        None => builder.gltf_material(&primitive.name, &primitive.material)?,
                    };
                    push_draw(
                        builder.prepared,
                        format!("{}/{}", object.name, primitive.name),
                        mesh,
                        material,
                        object_transform * primitive.transform,
                    );
                }
            }
        }
    }
    if prepared.lights.len() > penumbra_scene::MAX_ADDITIONAL_LIGHTS {
        let extra = &prepared.lights[penumbra_scene::MAX_ADDITIONAL_LIGHTS];
        return Err(ShaderError::Scene(format!(
            "{file}: the scene has {} additional lights with those of its glTF files (`{}` is the \
             first over the limit), more than the {} a scene may have; remove lights from the \
             scene file or the models",
            prepared.lights.len(),
            extra.name,
            penumbra_scene::MAX_ADDITIONAL_LIGHTS
        )));
    }
    prepared.pipeline_keywords = pipeline_keywords(&scene, &prepared.lights);
    check_render_features(&scene, &prepared, &file)?;
    prepared.scene = scene;
    prepared.load_material_images()?;
    Ok(prepared)
}

/// Checks what the scene parser cannot: that each Render Objects feature's light-mode tags
/// are tags shaders can have, and that its override pass is a pass of the override material.
fn check_render_features(
    scene: &Scene,
    prepared: &PreparedScene,
    file: &str,
) -> Result<(), ShaderError> {
    use penumbra_scene::RenderFeatureKind;
    let full_screen_only = |shader: &ShaderAsset| {
        !shader.passes.is_empty()
            && shader
                .passes
                .iter()
                .all(|p| p.light_mode == crate::asset::LightMode::FullScreen)
    };
    for draw in &prepared.draws {
        let Some(entry) = prepared.materials.get(draw.material) else {
            continue;
        };
        if full_screen_only(&entry.material.shader) {
            return Err(ShaderError::Scene(format!(
                "{file}: object `{}` has material `{}`, whose shader `{}` is a full-screen shader \
                 (its only pass is FullScreen); a full-screen material draws over the whole \
                 screen from a `full_screen_pass` render feature, not on an object; give the \
                 object a lit or unlit material",
                draw.name, entry.material.name, entry.material.shader.name
            )));
        }
    }
    let material_named = |name: &str| prepared.materials.iter().find(|m| m.material.name == name);
    for feature in &scene.render_features {
        let objects = match &feature.kind {
            RenderFeatureKind::RenderObjects(objects) => objects,
            RenderFeatureKind::ScreenSpaceAmbientOcclusion(_) => continue,
            RenderFeatureKind::FullScreenPass(pass) => {
                let Some(entry) = material_named(&pass.material) else {
                    continue;
                };
                let passes = &entry.material.shader.passes;
                let chosen = match &pass.pass {
                    Some(name) => passes.iter().find(|p| &p.name == name),
                    None => passes
                        .iter()
                        .find(|p| p.light_mode == crate::asset::LightMode::FullScreen),
                };
                let names: Vec<&str> = passes.iter().map(|p| p.name.as_str()).collect();
                match chosen {
                    Some(p) if p.light_mode == crate::asset::LightMode::FullScreen => {}
                    Some(p) => {
                        return Err(ShaderError::Scene(format!(
                            "{file}:{}: full_screen_pass `{}` draws pass `{}` of material `{}`, \
                             whose light mode is {}; a full-screen pass draws one screen \
                             triangle with no mesh, so choose a pass with light_mode = \
                             \"FullScreen\" (a `fullscreen` graph has one)",
                            feature.line,
                            feature.name,
                            p.name,
                            pass.material,
                            p.light_mode.as_str()
                        )))
                    }
                    None => {
                        return Err(ShaderError::Scene(format!(
                            "{file}:{}: full_screen_pass `{}` draws material `{}`, whose shader \
                             `{}` has {}; its passes are {}. Use a material whose shader is a \
                             `fullscreen` graph or has a pass with light_mode = \"FullScreen\"",
                            feature.line,
                            feature.name,
                            pass.material,
                            entry.material.shader.name,
                            match &pass.pass {
                                Some(name) => format!("no pass `{name}`"),
                                None => "no FullScreen pass".to_string(),
                            },
                            names.join(", ")
                        )))
                    }
                }
                continue;
            }
        };
        if let Some(entry) = objects
            .override_material
            .as_deref()
            .and_then(material_named)
            .filter(|e| full_screen_only(&e.material.shader))
        {
            return Err(ShaderError::Scene(format!(
                "{file}:{}: render feature `{}` draws objects with material `{}`, a full-screen \
                 material (its only pass is FullScreen); draw it with a `full_screen_pass` \
                 feature instead",
                feature.line, feature.name, entry.material.name
            )));
        }
        for tag in &objects.light_modes {
            if crate::asset::LightMode::parse(tag).is_none() {
                return Err(ShaderError::Scene(format!(
                    "{file}:{}: render feature `{}` lists light mode `{tag}`, which no pass can \
                     have; the light modes are {}",
                    feature.line,
                    feature.name,
                    crate::asset::LightMode::NAMES.join(", ")
                )));
            }
            if crate::asset::LightMode::parse(tag) == Some(crate::asset::LightMode::FullScreen) {
                return Err(ShaderError::Scene(format!(
                    "{file}:{}: render feature `{}` lists light mode `FullScreen`, but a \
                     full-screen pass draws one screen triangle, not objects; draw it with a \
                     `full_screen_pass` feature",
                    feature.line, feature.name
                )));
            }
        }
        if let (Some(material), Some(pass)) = (&objects.override_material, &objects.override_pass) {
            let Some(entry) = prepared
                .materials
                .iter()
                .find(|m| &m.material.name == material)
            else {
                continue;
            };
            let passes = &entry.material.shader.passes;
            if !passes.iter().any(|p| &p.name == pass) {
                let names: Vec<&str> = passes.iter().map(|p| p.name.as_str()).collect();
                return Err(ShaderError::Scene(format!(
                    "{file}:{}: render feature `{}` draws pass `{pass}` of material `{material}`, \
                     whose shader `{}` has no such pass; its passes are {}",
                    feature.line,
                    feature.name,
                    entry.material.shader.name,
                    names.join(", ")
                )));
            }
        }
    }
    Ok(())
}

struct Builder<'a> {
    source: &'a mut dyn ShaderSource,
    shader_index: HashMap<ShaderRef, usize>,
    prepared: &'a mut PreparedScene,
}

impl Builder<'_> {
    fn shader(&mut self, reference: &ShaderRef) -> Result<usize, ShaderError> {
        if let Some(&i) = self.shader_index.get(reference) {
            return Ok(i);
        }
        let loaded = self.source.load(reference)?;
        self.prepared.shaders.push(loaded);
        let index = self.prepared.shaders.len() - 1;
        self.shader_index.insert(reference.clone(), index);
        Ok(index)
    }

    /// A material of a built-in shader with these values and keywords, added to the scene's materials.
    fn builtin_material(
        &mut self,
        shader_name: &str,
        name: &str,
        values: &[(&str, MaterialValue)],
        keywords: &[&str],
    ) -> Result<usize, ShaderError> {
        let shader = self.shader(&ShaderRef::Builtin(shader_name.into()))?;
        let mut material = Material::new(name, self.prepared.shaders[shader].asset.clone());
        for keyword in keywords {
            material
                .enable_keyword(keyword)
                .map_err(ShaderError::Scene)?;
        }
        for (reference, value) in values {
            material
                .set(reference, value.clone())
                .map_err(ShaderError::Scene)?;
        }
        self.prepared
            .materials
            .push(PreparedMaterial { material, shader });
        Ok(self.prepared.materials.len() - 1)
    }

    /// The one default material every object without a material shares.
    fn default_material(&mut self) -> Result<usize, ShaderError> {
        match self
            .prepared
            .materials
            .iter()
            .position(|m| m.material.name == DEFAULT_MATERIAL)
        {
            Some(i) => Ok(i),
            None => self.builtin_material("lit", DEFAULT_MATERIAL, &[], &[]),
        }
    }

    /// A `pbr` material from a glTF primitive's metallic-roughness material: base colour,
    /// metallic and roughness (smoothness = 1 - roughness), their texture, the normal map,
    /// occlusion and emission, each onto the `pbr` property of the same meaning.
    fn gltf_material(
        &mut self,
        primitive: &str,
        gltf: &penumbra_scene::GltfMaterial,
    ) -> Result<usize, ShaderError> {
        let image = |data: &penumbra_scene::ImageData| {
            MaterialValue::Texture(TextureSource::Image(Arc::new(data.clone())))
        };
        let mut values = vec![
            (
                "_BaseColor",
                MaterialValue::Vector(gltf.base_color_factor.to_array()),
            ),
            ("_Metallic", MaterialValue::Float(gltf.metallic_factor)),
            (
                "_Smoothness",
                MaterialValue::Float(1.0 - gltf.roughness_factor),
            ),
            (
                "_EmissionColor",
                MaterialValue::Vector(gltf.emissive_factor.extend(1.0).to_array()),
            ),
        ];
        if let Some(data) = &gltf.base_color_texture {
            values.push(("_BaseMap", image(data)));
        }
        if let Some(data) = &gltf.metallic_roughness_texture {
            values.push(("_MetallicRoughnessMap", image(data)));
        }
        if let Some((data, scale)) = &gltf.normal_texture {
            values.push(("_BumpMap", image(data)));
            values.push(("_BumpScale", MaterialValue::Float(*scale)));
        }
        if let Some((data, strength)) = &gltf.occlusion_texture {
            values.push(("_OcclusionMap", image(data)));
            values.push(("_OcclusionStrength", MaterialValue::Float(*strength)));
        }
        if let Some(data) = &gltf.emissive_texture {
            values.push(("_EmissionMap", image(data)));
        }
        // URP's Lit inspector enables _NORMALMAP when a normal map is assigned.
        let keywords: &[&str] = if gltf.normal_texture.is_some() {
            &["_NORMALMAP"]
        } else {
            &[]
        };
        self.builtin_material("pbr", &format!("{primitive} (glTF)"), &values, keywords)
    }
}

#[cfg(test)]
mod texture_budget_tests {
    use super::*;

    fn image(side: u32) -> Arc<ImageData> {
        Arc::new(ImageData {
            width: side,
            height: side,
            rgba8: vec![0; (side * side * 4) as usize],
        })
    }

    #[test]
    fn images_over_the_scene_texture_budget_are_refused_naming_the_file() {
        let mut images = BTreeMap::new();
        images.insert(PathBuf::from("a.png"), image(256));
        let limit = 2 << 20;
        // 256 KiB held + 1 MiB new fits 2 MiB; 256 KiB + 4 MiB does not.
        assert!(within_texture_budget(
            &images,
            Path::new("b.png"),
            &image(512),
            "s.scene.toml",
            limit
        )
        .is_ok());
        let e = within_texture_budget(
            &images,
            Path::new("big.png"),
            &image(1024),
            "s.scene.toml",
            limit,
        )
        .unwrap_err()
        .to_string();
        assert!(
            e.contains("s.scene.toml") && e.contains("big.png") && e.contains("1024x1024"),
            "{e}"
        );
        assert!(e.contains("over the limit of 2 MiB"), "{e}");
        assert_eq!(MAX_SCENE_TEXTURE_BYTES, 1 << 30);
    }
}

#[cfg(test)]
mod gltf_material_tests {
    use super::*;
    use glam::{Vec3, Vec4};

    fn image(value: u8) -> ImageData {
        ImageData {
            width: 1,
            height: 1,
            rgba8: vec![value; 4],
        }
    }

    #[test]
    fn gltf_metallic_roughness_maps_onto_the_pbr_shader() {
        let mut prepared = PreparedScene {
            scene: Scene::default(),
            shaders: Vec::new(),
            materials: Vec::new(),
            meshes: Vec::new(),
            images: BTreeMap::new(),
            cubes: BTreeMap::new(),
            draws: Vec::new(),
            pipeline_keywords: BTreeSet::new(),
            lights: Vec::new(),
            environment: None,
        };
        let mut builder = Builder {
            source: &mut StandardShaders,
            shader_index: HashMap::new(),
            prepared: &mut prepared,
        };
        let gltf = penumbra_scene::GltfMaterial {
            base_color_factor: Vec4::new(0.5, 0.25, 1.0, 0.8),
            base_color_texture: Some(image(10)),
            normal_texture: Some((image(20), 0.7)),
            metallic_factor: 0.9,
            roughness_factor: 0.3,
            metallic_roughness_texture: Some(image(30)),
            occlusion_texture: Some((image(40), 0.6)),
            emissive_factor: Vec3::new(0.1, 0.2, 0.3),
            emissive_texture: Some(image(50)),
        };
        let index = builder.gltf_material("Mesh/0", &gltf).unwrap();
        let material = &prepared.materials[index].material;
        assert_eq!(material.shader.name, "PBR");
        assert_eq!(material.name, "Mesh/0 (glTF)");
        assert!(material.keywords().contains("_NORMALMAP"));
        let float = |r: &str| match material.value(r) {
            Some(MaterialValue::Float(v)) => v,
            other => panic!("{r}: {other:?}"),
        };
        let vector = |r: &str| match material.value(r) {
            Some(MaterialValue::Vector(v)) => v,
            other => panic!("{r}: {other:?}"),
        };
        let texture = |r: &str| match material.value(r) {
            Some(MaterialValue::Texture(TextureSource::Image(data))) => data.rgba8[0],
            other => panic!("{r}: {other:?}"),
        };
        assert_eq!(vector("_BaseColor"), [0.5, 0.25, 1.0, 0.8]);
        assert_eq!(float("_Metallic"), 0.9);
        assert!((float("_Smoothness") - 0.7).abs() < 1e-6);
        assert_eq!(vector("_EmissionColor"), [0.1, 0.2, 0.3, 1.0]);
        assert_eq!(float("_BumpScale"), 0.7);
        assert_eq!(float("_OcclusionStrength"), 0.6);
        for (reference, value) in [
            ("_BaseMap", 10),
            ("_BumpMap", 20),
            ("_MetallicRoughnessMap", 30),
            ("_OcclusionMap", 40),
            ("_EmissionMap", 50),
        ] {
            assert_eq!(texture(reference), value, "{reference}");
        }
    }
}
