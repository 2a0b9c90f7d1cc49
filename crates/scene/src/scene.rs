//! The scene model. The `.scene.toml` parser behind [`Scene::parse`] lives in `crate::parse`;
//! docs/scene-format.md documents the format.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use glam::{EulerRot, Mat4, Quat, Vec3, Vec4};

use crate::camera::Camera;
use crate::error::SceneError;
use crate::lights::{LightDesc, LightKind, MAX_ADDITIONAL_LIGHTS};
use crate::mesh::BuiltinMesh;

/// A whole scene: what `penumbra render SCENE` draws.
#[derive(Debug, Clone)]
pub struct Scene {
    /// The file this scene came from, if any; relative paths inside it resolve against its folder.
    pub source: Option<PathBuf>,
    /// The camera the frame is rendered from.
    pub camera: Camera,
    /// The main directional light.
    pub main_light: DirectionalLight,
    /// Additional lights (`[[lights]]`: point, spot, directional), in file order; at most
    /// [`MAX_ADDITIONAL_LIGHTS`](crate::MAX_ADDITIONAL_LIGHTS).
    pub lights: Vec<LightDesc>,
    /// Ambient light in Unity's gradient form (a flat colour sets all three).
    pub ambient: Ambient,
    /// Materials by name, in file order.
    pub materials: Vec<MaterialDesc>,
    /// Objects in file order.
    pub objects: Vec<ObjectDesc>,
    /// Output and pipeline settings.
    pub settings: Settings,
    /// Main-light shadow settings (`[shadows]`).
    pub shadows: ShadowSettings,
    /// Render features (`[[render_features]]`), in file order (the order they run in at equal
    /// events).
    pub render_features: Vec<crate::features::RenderFeature>,
    /// URP's Bloom post effect (`[bloom]`), off unless its intensity is above 0.
    pub bloom: crate::features::BloomSettings,
    /// Fog (`[fog]`); `None` when the scene has none.
    pub fog: Option<Fog>,
    /// The environment (`[environment]`): skybox, SH ambient and reflections. None: the
    /// gradient ambient and URP's flat reflection fallback.
    pub environment: Option<crate::environment::EnvironmentDesc>,
}

/// The main directional light.
#[derive(Debug, Clone, PartialEq)]
pub struct DirectionalLight {
    /// The direction the light travels (normalized, world space). The shader library's
    /// `Light.direction` is the opposite: it points towards the light, as in URP.
    pub direction: Vec3,
    /// Linear RGB colour.
    pub color: Vec3,
    /// Multiplies `color`.
    pub intensity: f32,
    /// Whether this light casts shadows.
    pub shadows: bool,
    /// Shadow strength, 0 (no darkening) to 1 (full), as URP's light shadow strength.
    pub shadow_strength: f32,
    /// Depth bias in shadow-map texels (URP's "Depth Bias"), pushing casters away from the light.
    pub depth_bias: f32,
    /// Normal bias in shadow-map texels (URP's "Normal Bias"), moving casters in along their normal.
    pub normal_bias: f32,
    /// Distance (m) the shadow volume extends towards the light beyond each cascade's sphere;
    /// casters nearer the light than this are clamped ("pancaked") onto the near plane.
    pub shadow_near_plane: f32,
}

/// Ambient light as Unity's "Gradient" environment lighting mode, linear RGB.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ambient {
    /// Colour from above (normal +Y).
    pub sky: Vec3,
    /// Colour from the horizon.
    pub equator: Vec3,
    /// Colour from below (normal -Y).
    pub ground: Vec3,
}

/// URP's fog mode (Unity's Lighting window: Linear, Exponential, Exponential Squared).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FogMode {
    /// (end - z) / (end - start), clamped to 0..1.
    Linear,
    /// exp(-density · z).
    Exponential,
    /// exp(-(density · z)²).
    ExponentialSquared,
}

/// Scene fog as URP's (`[fog]`): the surface colour is mixed towards `color` with the
/// distance z along the camera's view axis, `rgb = mix(color, rgb, intensity(z))`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fog {
    /// How the intensity falls with distance.
    pub mode: FogMode,
    /// Fog colour, linear.
    pub color: Vec3,
    /// Linear mode: where fog starts (intensity 1 before it), metres.
    pub start: f32,
    /// Linear mode: where the fog is complete (intensity 0 beyond it), metres.
    pub end: f32,
    /// Exponential modes: density per metre.
    pub density: f32,
}

impl Fog {
    /// Unity's unity_FogParams: x = density / sqrt(ln 2) (exponential squared), y = density /
    /// ln 2 (exponential), z = -1 / (end - start), w = end / (end - start) (linear), so the
    /// shader's intensities are exp2(-(x z)²), exp2(-y z) and saturate(z · z + w).
    pub fn params(&self) -> [f32; 4] {
        let ln2 = std::f32::consts::LN_2;
        let range = self.end - self.start;
        [
            self.density / ln2.sqrt(),
            self.density / ln2,
            -1.0 / range,
            self.end / range,
        ]
    }

    /// The mode's number in the frame uniforms (0 is no fog): 1 linear, 2 exponential,
    /// 3 exponential squared.
    pub fn mode_index(&self) -> f32 {
        match self.mode {
            FogMode::Linear => 1.0,
            FogMode::Exponential => 2.0,
            FogMode::ExponentialSquared => 3.0,
        }
    }
}

/// Which shader a material uses.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub enum ShaderRef {
    /// A built-in shader by name (`lit`, ...).
    Builtin(String),
    /// A `.shader.toml` file (path already resolved against the scene file's folder).
    File(PathBuf),
    /// A `.graph.json` shader graph (path already resolved).
    Graph(PathBuf),
}

/// A value for a material property, as written in the scene file.
#[derive(Debug, Clone, PartialEq)]
pub enum PropertyValue {
    /// A single number (`_Smoothness = 0.5`).
    Float(f32),
    /// 2 to 4 numbers (`_ColorTint = [1, 0.5, 0.2, 1]`).
    Vector(Vec<f32>),
    /// A texture file (path resolved against the scene file's folder) or a default texture name
    /// (`white`, `black`, `grey`, `bump`), kept as written when it names a default.
    Texture(TextureRef),
}

/// A texture a property refers to.
#[derive(Debug, Clone, PartialEq)]
pub enum TextureRef {
    /// One of Unity's default textures: `white`, `black`, `grey`, `bump`.
    Default(String),
    /// An image file (resolved path); for a cubemap property an equirectangular image.
    File(PathBuf),
    /// Six square images of one size (resolved paths), a cubemap's faces in the order +X, -X,
    /// +Y, -Y, +Z, -Z (as `[environment]`'s `cubemap`).
    Faces(Box<[PathBuf; 6]>),
}

/// A material: a shader, property values and enabled keywords.
#[derive(Debug, Clone, PartialEq)]
pub struct MaterialDesc {
    /// The name objects refer to.
    pub name: String,
    /// The shader.
    pub shader: ShaderRef,
    /// Property values by reference name (`_ColorTint`), sorted by name (the map type does not
    /// keep file order; shaders look properties up by name, so order carries no meaning).
    pub properties: BTreeMap<String, PropertyValue>,
    /// Keywords the material enables (for `shader_feature` / material-level keywords).
    pub keywords: Vec<String>,
    /// Keywords the material explicitly disables (overriding a keyword's default).
    pub disabled_keywords: Vec<String>,
    /// Unity's material Render Queue override (`transparent+1`, `2450`), as written; checked
    /// when the material is built. `None`: the shader's queue.
    pub render_queue: Option<String>,
    /// Where in the scene file this material is declared (1-based line), for error messages.
    pub line: usize,
}

/// What mesh an object draws.
#[derive(Debug, Clone, PartialEq)]
pub enum MeshRef {
    /// A procedural built-in mesh.
    Builtin(BuiltinMesh),
    /// A glTF file (resolved path), optionally only one node or mesh of it by name.
    Gltf {
        /// The `.gltf` / `.glb` file.
        path: PathBuf,
        /// Only this node (and its children), by name.
        node: Option<String>,
        /// Only this mesh, by name.
        mesh: Option<String>,
    },
}

/// A placed object.
#[derive(Debug, Clone, PartialEq)]
pub struct ObjectDesc {
    /// Unique name (used in captures and errors).
    pub name: String,
    /// The mesh.
    pub mesh: MeshRef,
    /// Translation in metres.
    pub position: Vec3,
    /// Rotation (from Euler degrees in the file, applied as Unity does: Z, then X, then Y).
    pub rotation: Quat,
    /// Non-uniform scale.
    pub scale: Vec3,
    /// The material's name; `None` means the glTF file's own materials (drawn with `lit`).
    pub material: Option<String>,
    /// Whether the object is drawn into the shadow map.
    pub cast_shadows: bool,
    /// Whether the object's lit pass samples the shadow map.
    pub receive_shadows: bool,
    /// Unity's layer, 0 to 31, which render features filter on (`layers`).
    pub layer: u32,
    /// Whether the mesh's `smooth_normal_os` attribute holds normals averaged over vertices at
    /// the same position (for outlines on hard-edged meshes); otherwise it copies the normal.
    pub smooth_normals: bool,
    /// 1-based line of the object's table in the scene file, for error messages.
    pub line: usize,
}

impl ObjectDesc {
    /// Object-to-world matrix: scale, then rotation, then translation.
    pub fn transform(&self) -> Mat4 {
        Mat4::from_scale_rotation_translation(self.scale, self.rotation, self.position)
    }
}

/// Unity's Material Quality level, which sets the built-in enum keyword `MATERIAL_QUALITY`
/// (`MATERIAL_QUALITY_LOW`, `_MEDIUM`, `_HIGH`) for every material of the scene, as URP sets it
/// from its quality settings (`MaterialQualityUtilities.SetGlobalShaderKeywords`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum MaterialQuality {
    /// `MATERIAL_QUALITY_LOW`.
    Low,
    /// `MATERIAL_QUALITY_MEDIUM`.
    Medium,
    /// `MATERIAL_QUALITY_HIGH` (the default, as Unity's highest quality level).
    #[default]
    High,
}

/// Colour output mapping.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Tonemapping {
    /// Clamp only (URP's default), keeps cel bands crisp.
    None,
    /// The ACES filmic curve (Narkowicz fit).
    Aces,
}

/// Output and pipeline settings (`[settings]`).
#[derive(Debug, Clone, PartialEq)]
pub struct Settings {
    /// Linear RGBA clear colour.
    pub clear_color: Vec4,
    /// Render into a linear HDR target and tonemap; off renders straight into 8-bit sRGB.
    pub hdr: bool,
    /// Tonemapping for HDR output.
    pub tonemapping: Tonemapping,
    /// Multisample count, 1 or 4.
    pub msaa: u32,
    /// Output width in pixels.
    pub width: u32,
    /// Output height in pixels.
    pub height: u32,
    /// The Material Quality level (`MATERIAL_QUALITY_*` keyword) every material draws with.
    pub material_quality: MaterialQuality,
    /// URP's Opaque Downsampling of the opaque texture (Scene Color).
    pub opaque_downsampling: OpaqueDownsampling,
    /// URP's Opaque Layer Mask: bit `n` set, the opaque pass draws objects of layer `n`
    /// (objects left out are drawn only by render features).
    pub opaque_layer_mask: u32,
    /// URP's Transparent Layer Mask, for the transparent pass.
    pub transparent_layer_mask: u32,
}

/// URP's Opaque Downsampling: the size and filter of the copy Scene Color reads.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum OpaqueDownsampling {
    /// Full size, texel for texel.
    None,
    /// Half size, one bilinear tap per pixel (URP's default).
    #[default]
    Bilinear2x,
    /// Quarter size, URP's 4-tap box filter (the mean of each 4 x 4 block).
    Box4x,
    /// Quarter size, one bilinear tap per pixel.
    Bilinear4x,
}

/// Shadow filtering quality.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ShadowFilter {
    /// One hardware 2x2 comparison tap.
    Hard,
    /// Soft: 4 taps.
    Low,
    /// Soft: 5x5 tent, 9 taps (default).
    Medium,
    /// Soft: 7x7 tent, 16 taps.
    High,
}

/// The shadow map's depth format (`shadows.depth_format`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ShadowDepthFormat {
    /// 16-bit unsigned normalized depth, URP's default shadow-map format: half the memory and
    /// bandwidth of 32-bit float (default).
    #[default]
    Depth16,
    /// 32-bit float depth, for very long shadow distances where 16 bits band.
    Depth32Float,
}

/// Main-light shadow settings (`[shadows]`).
#[derive(Debug, Clone, PartialEq)]
pub struct ShadowSettings {
    /// Shadow map size in texels, 256 to 4096 (default 2048).
    pub resolution: u32,
    /// Number of cascades, 1 to 4 (default 4).
    pub cascade_count: u32,
    /// Cascade far bounds as fractions of `distance` (`cascade_count - 1` values, increasing).
    pub splits: Vec<f32>,
    /// Width of the blend band between neighbouring cascades, as a fraction of each cascade (0 = off,
    /// the default: URP does not blend cascades). A band costs a second filtered lookup in it.
    pub blend: f32,
    /// Shadow distance in metres (default 50).
    pub distance: f32,
    /// Fraction of `distance` over which shadows fade out at its end.
    pub fade: f32,
    /// Filtering.
    pub filter: ShadowFilter,
    /// The shadow map's depth format.
    pub depth_format: ShadowDepthFormat,
    /// The additional lights' shadow atlas size in texels, a power of two from 256 to 8192
    /// (URP's Additional Lights Shadow Atlas Resolution; default 2048). Every shadowed spot
    /// light takes one tile and every shadowed point light six.
    pub additional_atlas: u32,
}

impl Default for DirectionalLight {
    /// White light travelling along (-1, -1, -1), intensity 1, shadows on at full strength, URP's
    /// default biases (1 texel each) and shadow near plane (0.2 m).
    fn default() -> Self {
        DirectionalLight {
            direction: Vec3::splat(-1.0).normalize(),
            color: Vec3::ONE,
            intensity: 1.0,
            shadows: true,
            shadow_strength: 1.0,
            depth_bias: 1.0,
            normal_bias: 1.0,
            shadow_near_plane: 0.2,
        }
    }
}

impl Ambient {
    /// One colour from every direction (Unity's "Color" environment lighting mode).
    pub fn flat(color: Vec3) -> Self {
        Ambient {
            sky: color,
            equator: color,
            ground: color,
        }
    }
}

impl Default for Ambient {
    /// Flat grey 0.2.
    fn default() -> Self {
        Ambient::flat(Vec3::splat(0.2))
    }
}

impl Default for Settings {
    /// 1280 x 720, HDR on, no tonemapping, no MSAA, a linear sky-blue clear colour.
    fn default() -> Self {
        Settings {
            clear_color: Vec4::new(0.32, 0.45, 0.62, 1.0),
            hdr: true,
            tonemapping: Tonemapping::None,
            msaa: 1,
            width: 1280,
            height: 720,
            material_quality: MaterialQuality::High,
            opaque_downsampling: OpaqueDownsampling::default(),
            opaque_layer_mask: u32::MAX,
            transparent_layer_mask: u32::MAX,
        }
    }
}

impl Default for ShadowSettings {
    /// URP's defaults: 2048 texels, 4 cascades at URP's splits, 50 m, a 10 % fade, no blend band
    /// between cascades (URP has none), medium soft filtering, a 16-bit shadow map, a 2048-texel
    /// additional-light shadow atlas.
    fn default() -> Self {
        ShadowSettings {
            resolution: 2048,
            cascade_count: 4,
            splits: ShadowSettings::default_splits(4),
            blend: 0.0,
            distance: 50.0,
            fade: 0.1,
            filter: ShadowFilter::Medium,
            depth_format: ShadowDepthFormat::Depth16,
            additional_atlas: 2048,
        }
    }
}

impl ShadowSettings {
    /// URP's default split fractions for a cascade count (1 to 4).
    pub fn default_splits(cascade_count: u32) -> Vec<f32> {
        match cascade_count {
            2 => vec![0.25],
            3 => vec![0.067, 0.2],
            4 => vec![0.067, 0.2, 0.467],
            _ => vec![],
        }
    }
}

impl Scene {
    /// Reads and parses a scene file; relative paths resolve against its folder.
    pub fn load(path: &Path) -> Result<Scene, SceneError> {
        let text = std::fs::read_to_string(path).map_err(|e| SceneError::io(path, e))?;
        Scene::parse(&text, Some(path))
    }

    /// Parses scene text. `source` names the file in errors and anchors relative paths
    /// (the current folder when `None`). Every section is optional; an empty text is the
    /// [`Scene::default`] scene.
    pub fn parse(text: &str, source: Option<&Path>) -> Result<Scene, SceneError> {
        crate::parse::parse_scene(text, source)
    }

    /// The scene file's folder, against which relative paths resolve (`.` for a scene without a
    /// file or a file name without a folder).
    pub fn base_dir(&self) -> PathBuf {
        base_dir_of(self.source.as_deref())
    }

    /// The path errors name for this scene: its file, or `<scene text>` when it has none.
    pub fn display_path(&self) -> PathBuf {
        self.source
            .clone()
            .unwrap_or_else(|| PathBuf::from(INLINE_SCENE_NAME))
    }

    /// Looks a material up by name.
    pub fn material(&self, name: &str) -> Option<&MaterialDesc> {
        self.materials.iter().find(|m| m.name == name)
    }

    /// Checks what the parser checks across objects and lights, for scenes built or edited in
    /// code: object names are unique, every object's `material` names a material of the scene,
    /// and the lights pass [`validate_lights`]. Errors point at the object's (or light's) line.
    pub fn validate(&self) -> Result<(), SceneError> {
        let path = self.display_path();
        validate_lights(&path, &self.lights)?;
        let mut seen: Vec<&ObjectDesc> = Vec::new();
        for object in &self.objects {
            if let Some(first) = seen.iter().find(|o| o.name == object.name) {
                return Err(SceneError::invalid(
                    &path,
                    Some((object.line, 1)),
                    duplicate_object_message(&object.name, first.line, object.line),
                ));
            }
            seen.push(object);
            if let Some(material) = &object.material {
                if self.material(material).is_none() {
                    return Err(SceneError::invalid(
                        &path,
                        Some((object.line, 1)),
                        unknown_material_message(
                            &object.name,
                            material,
                            self.materials.iter().map(|m| m.name.as_str()),
                        ),
                    ));
                }
            }
        }
        Ok(())
    }
}

impl Default for Scene {
    /// The scene an empty file describes: the default camera, light, ambient and settings, no
    /// materials and no objects.
    fn default() -> Self {
        Scene {
            source: None,
            camera: Camera::default(),
            main_light: DirectionalLight::default(),
            lights: Vec::new(),
            ambient: Ambient::default(),
            materials: Vec::new(),
            objects: Vec::new(),
            settings: Settings::default(),
            shadows: ShadowSettings::default(),
            render_features: Vec::new(),
            bloom: crate::features::BloomSettings::default(),
            fog: None,
            environment: None,
        }
    }
}

/// Converts Euler angles in degrees to a rotation applied in Unity's order: about Z first, then
/// X, then Y (`Quat::from_euler(EulerRot::YXZ, y, x, z)`). Angles are right-handed
/// (counter-clockwise looking from the positive axis towards the origin); Unity's left-handed
/// angles about X and Y keep their sign only because a Unity importer also flips Z.
pub fn rotation_from_euler_degrees(degrees: Vec3) -> Quat {
    Quat::from_euler(
        EulerRot::YXZ,
        degrees.y.to_radians(),
        degrees.x.to_radians(),
        degrees.z.to_radians(),
    )
}

/// The checks the parser makes on each light, for lights made in code or read from glTF files:
/// at most [`MAX_ADDITIONAL_LIGHTS`], finite values, intensity 0 or more, range above 0, spot
/// angles with 0 <= inner <= outer < 180 degrees, a non-zero direction. `path` names the file
/// in errors; a light's `line` (when not 0) places it.
pub fn validate_lights(path: &Path, lights: &[LightDesc]) -> Result<(), SceneError> {
    if let Some(extra) = lights.get(MAX_ADDITIONAL_LIGHTS) {
        return Err(SceneError::invalid(
            path,
            (extra.line > 0).then_some((extra.line, 1)),
            format!(
                "the scene has {} additional lights (light `{}` is the first over the limit), more                  than the {MAX_ADDITIONAL_LIGHTS} a scene may have (URP's desktop limit); remove                  lights, or merge nearby ones into one brighter light",
                lights.len(),
                extra.name
            ),
        ));
    }
    for light in lights {
        let fail = |message: String| {
            Err(SceneError::invalid(
                path,
                (light.line > 0).then_some((light.line, 1)),
                format!("light `{}`: {message}", light.name),
            ))
        };
        let finite = light.position.is_finite()
            && light.direction.is_finite()
            && light.color.is_finite()
            && light.intensity.is_finite()
            && light.range.is_finite();
        if !finite {
            return fail("a value is nan or infinite; give finite numbers".into());
        }
        if light.intensity < 0.0 {
            return fail(format!(
                "`intensity` is {}, but it must be 0 or more; remove the minus sign",
                light.intensity
            ));
        }
        if light.color.min_element() < 0.0 {
            return fail("`color` has a negative channel; colour channels are 0 or more".into());
        }
        if light.kind != LightKind::Directional && light.range <= 0.0 {
            return fail(format!(
                "`range` is {} m, but it must be above 0 m (how far the light reaches)",
                light.range
            ));
        }
        if light.direction.length_squared() < 1e-12 {
            return fail("`direction` is zero; give the direction the light travels".into());
        }
        if let LightKind::Spot {
            inner_angle,
            outer_angle,
        } = light.kind
        {
            if !(inner_angle.is_finite() && outer_angle > 0.0 && outer_angle < 180.0) {
                return fail(format!(
                    "`outer_angle` is {outer_angle}°; it must be above 0 and below 180 (the full cone angle)"
                ));
            }
            if !(0.0..=outer_angle).contains(&inner_angle) {
                return fail(format!(
                    "`outer_angle` ({outer_angle}°) is below `inner_angle` ({inner_angle}°), or                      `inner_angle` is negative; make 0 <= inner_angle <= outer_angle"
                ));
            }
        }
    }
    Ok(())
}

/// What errors call a scene parsed from text without a file.
pub(crate) const INLINE_SCENE_NAME: &str = "<scene text>";

pub(crate) fn base_dir_of(source: Option<&Path>) -> PathBuf {
    match source.and_then(Path::parent) {
        Some(parent) if !parent.as_os_str().is_empty() => parent.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

pub(crate) fn duplicate_object_message(
    name: &str,
    first_line: usize,
    second_line: usize,
) -> String {
    format!(
        "object name `{name}` is used twice, on line {first_line} and line {second_line}; \
         names identify objects in captures and errors, so give each object a unique `name`"
    )
}

pub(crate) fn unknown_material_message<'a>(
    object: &str,
    material: &str,
    valid: impl Iterator<Item = &'a str>,
) -> String {
    let valid: Vec<String> = valid.map(|name| format!("`{name}`")).collect();
    let fix = if valid.is_empty() {
        "the scene defines no materials: add a `[materials.NAME]` table, or remove `material` to \
         draw the object with its glTF materials (or the default `lit`)"
            .to_string()
    } else {
        format!(
            "use one of {}, or add a `[materials.{material}]` table",
            valid.join(", ")
        )
    };
    format!("object `{object}` uses material `{material}`, which is not defined; {fix}")
}
