//! The `.scene.toml` parser: serde structs mirroring the file (`Raw*`, unknown fields denied),
//! then a conversion to the public model that checks every value and reports errors at their
//! line and column. docs/scene-format.md is the user-facing description of the same rules.

use std::collections::{BTreeMap, HashMap};
use std::ops::Range;
use std::path::{Path, PathBuf};

use glam::{Quat, Vec3, Vec4};
use serde::Deserialize;
use toml::{Spanned, Value};

use crate::camera::{look_rotation, Camera, Projection};
use crate::error::SceneError;
use crate::mesh::BuiltinMesh;
use crate::scene::*;

/// Every field that may be written with a line:column for errors.
pub(crate) type S<T> = Spanned<T>;

/// Where the format is documented, for error fixes.
pub(crate) const DOCS: &str = "docs/scene-format.md";

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawScene {
    camera: Option<RawCamera>,
    light: Option<RawLight>,
    ambient: Option<S<RawAmbient>>,
    settings: Option<RawSettings>,
    shadows: Option<RawShadows>,
    bloom: Option<S<crate::features_parse::RawBloom>>,
    fog: Option<S<RawFog>>,
    environment: Option<S<RawEnvironment>>,
    #[serde(default)]
    materials: BTreeMap<String, S<RawMaterial>>,
    #[serde(default)]
    objects: Vec<S<RawObject>>,
    #[serde(default)]
    lights: Vec<S<crate::lights_parse::RawLightDesc>>,
    #[serde(default)]
    render_features: Vec<S<crate::features_parse::RawFeature>>,
}

#[derive(Deserialize, Clone, Copy, PartialEq)]
#[serde(rename_all = "lowercase")]
enum RawProjection {
    Perspective,
    Orthographic,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawCamera {
    projection: Option<RawProjection>,
    fov: Option<S<f32>>,
    size: Option<S<f32>>,
    near: Option<S<f32>>,
    far: Option<S<f32>>,
    position: Option<S<[f32; 3]>>,
    target: Option<S<[f32; 3]>>,
    rotation: Option<S<[f32; 3]>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawLight {
    direction: Option<S<[f32; 3]>>,
    color: Option<S<Value>>,
    intensity: Option<S<f32>>,
    shadows: Option<bool>,
    shadow_strength: Option<S<f32>>,
    depth_bias: Option<S<f32>>,
    normal_bias: Option<S<f32>>,
    near_plane: Option<S<f32>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawAmbient {
    color: Option<S<Value>>,
    sky: Option<S<Value>>,
    equator: Option<S<Value>>,
    ground: Option<S<Value>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawEnvironment {
    equirect: Option<S<String>>,
    cubemap: Option<S<Vec<S<String>>>>,
    skybox: Option<bool>,
    intensity: Option<S<f32>>,
    rotation: Option<S<f32>>,
    resolution: Option<S<u32>>,
}

#[derive(Deserialize)]
#[serde(rename_all = "lowercase")]
enum RawTonemapping {
    None,
    Aces,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSettings {
    clear_color: Option<S<Value>>,
    hdr: Option<bool>,
    tonemapping: Option<RawTonemapping>,
    msaa: Option<S<u32>>,
    width: Option<S<u32>>,
    height: Option<S<u32>>,
    material_quality: Option<RawMaterialQuality>,
    opaque_downsampling: Option<RawDownsampling>,
    opaque_layers: Option<S<Vec<u32>>>,
    transparent_layers: Option<S<Vec<u32>>>,
}

#[derive(Deserialize)]
#[serde(rename_all = "lowercase")]
enum RawMaterialQuality {
    Low,
    Medium,
    High,
}

#[derive(Deserialize)]
enum RawDownsampling {
    #[serde(rename = "none")]
    None,
    #[serde(rename = "2x_bilinear")]
    Bilinear2x,
    #[serde(rename = "4x_box")]
    Box4x,
    #[serde(rename = "4x_bilinear")]
    Bilinear4x,
}

#[derive(Deserialize)]
#[serde(rename_all = "lowercase")]
enum RawFilter {
    Hard,
    Low,
    Medium,
    High,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawShadows {
    resolution: Option<S<u32>>,
    cascades: Option<S<u32>>,
    splits: Option<S<Vec<f32>>>,
    cascade_bounds: Option<S<Vec<f32>>>,
    distance: Option<S<f32>>,
    fade: Option<S<f32>>,
    blend: Option<S<f32>>,
    filter: Option<RawFilter>,
    depth_format: Option<RawDepthFormat>,
    additional_light_atlas: Option<S<u32>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawFog {
    mode: Option<RawFogMode>,
    color: Option<S<Value>>,
    start: Option<S<f32>>,
    end: Option<S<f32>>,
    density: Option<S<f32>>,
}

#[derive(Deserialize, Clone, Copy)]
#[serde(rename_all = "snake_case")]
enum RawFogMode {
    Linear,
    Exponential,
    ExponentialSquared,
}

#[derive(Deserialize, Clone, Copy)]
#[serde(rename_all = "lowercase")]
enum RawDepthFormat {
    Depth16,
    Depth32Float,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawMaterial {
    shader: Option<S<String>>,
    graph: Option<S<String>>,
    #[serde(default)]
    properties: BTreeMap<String, S<Value>>,
    #[serde(default)]
    keywords: Vec<S<String>>,
    #[serde(default)]
    disabled_keywords: Vec<S<String>>,
    render_queue: Option<S<Value>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawObject {
    name: S<String>,
    mesh: S<Value>,
    position: Option<S<[f32; 3]>>,
    rotation: Option<S<[f32; 3]>>,
    scale: Option<S<Value>>,
    material: Option<S<String>>,
    cast_shadows: Option<bool>,
    receive_shadows: Option<bool>,
    layer: Option<S<u32>>,
    smooth_normals: Option<bool>,
}

/// The parse state: the text (for line:column), the file name for errors and the folder paths
/// resolve against.
pub(crate) struct Parser<'a> {
    pub(crate) text: &'a str,
    pub(crate) path: PathBuf,
    pub(crate) base: PathBuf,
}

/// A byte range in the text.
pub(crate) type Span = Range<usize>;

impl Parser<'_> {
    /// 1-based line and column (in characters) of a byte offset.
    fn location(&self, offset: usize) -> (usize, usize) {
        let offset = offset.min(self.text.len());
        // Spans from the toml crate fall on character boundaries; be safe regardless.
        let before = self.text.get(..offset).unwrap_or(self.text);
        let line = before.matches('\n').count() + 1;
        let line_start = before.rfind('\n').map_or(0, |i| i + 1);
        let column = before[line_start..].chars().count() + 1;
        (line, column)
    }

    pub(crate) fn line(&self, span: &Span) -> usize {
        self.location(span.start).0
    }

    pub(crate) fn error(&self, span: &Span, message: impl Into<String>) -> SceneError {
        SceneError::invalid(&self.path, Some(self.location(span.start)), message)
    }

    /// `field = value: expected ...; fix` for a value that parsed but is out of range.
    pub(crate) fn bad_value(
        &self,
        span: &Span,
        field: &str,
        expected: &str,
        fix: &str,
    ) -> SceneError {
        let written = self.text.get(span.clone()).unwrap_or("?").trim();
        self.error(
            span,
            format!("`{field} = {written}`: expected {expected}; {fix}"),
        )
    }

    /// A relative path resolves against the scene file's folder; absolute paths stay as written.
    fn resolve(&self, path: &str) -> PathBuf {
        let path = Path::new(path);
        if path.is_absolute() || self.base == Path::new(".") {
            path.to_path_buf()
        } else {
            self.base.join(path)
        }
    }

    /// A number that must be finite and pass `valid`, else `default` when absent.
    pub(crate) fn number(
        &self,
        value: &Option<S<f32>>,
        field: &str,
        default: f32,
        valid: impl Fn(f32) -> bool,
        expected: &str,
    ) -> Result<f32, SceneError> {
        match value {
            None => Ok(default),
            Some(v) if v.get_ref().is_finite() && valid(*v.get_ref()) => Ok(*v.get_ref()),
            Some(v) => Err(self.bad_value(&v.span(), field, expected, "change the value")),
        }
    }

    /// Three finite numbers, else `default` when absent.
    pub(crate) fn vec3(
        &self,
        value: &Option<S<[f32; 3]>>,
        field: &str,
        default: Vec3,
    ) -> Result<Vec3, SceneError> {
        match value {
            None => Ok(default),
            Some(v) if v.get_ref().iter().all(|x| x.is_finite()) => Ok(Vec3::from(*v.get_ref())),
            Some(v) => Err(self.bad_value(
                &v.span(),
                field,
                "three finite numbers",
                "remove the nan or inf",
            )),
        }
    }

    /// An integer that must pass `valid`, else `default` when absent.
    pub(crate) fn integer(
        &self,
        value: &Option<S<u32>>,
        field: &str,
        default: u32,
        valid: impl Fn(u32) -> bool,
        expected: &str,
        fix: &str,
    ) -> Result<u32, SceneError> {
        match value {
            None => Ok(default),
            Some(v) if valid(*v.get_ref()) => Ok(*v.get_ref()),
            Some(v) => Err(self.bad_value(&v.span(), field, expected, fix)),
        }
    }

    /// A linear RGB colour (a grey number, `[r, g, b]` or `{ srgb = [r, g, b] }`).
    pub(crate) fn color3(&self, value: &S<Value>, field: &str) -> Result<Vec3, SceneError> {
        let channels = self.color_channels(value, field, 3..=3)?;
        if channels.iter().any(|&c| c < 0.0) {
            return Err(self.bad_value(
                &value.span(),
                field,
                "colour channels of 0 or more",
                "remove the minus sign",
            ));
        }
        Ok(Vec3::new(channels[0], channels[1], channels[2]))
    }

    /// Colour channels: a number (grey, three channels), an array of numbers, or
    /// `{ srgb = ... }` converted to linear with the sRGB EOTF (alpha, a fourth channel, is not).
    fn color_channels(
        &self,
        value: &S<Value>,
        field: &str,
        lengths: std::ops::RangeInclusive<usize>,
    ) -> Result<Vec<f32>, SceneError> {
        let span = value.span();
        let expected = if *lengths.start() == 3 && *lengths.end() == 4 {
            "a colour: a grey number, [r, g, b] or [r, g, b, a] in linear RGB, or { srgb = [r, g, b(, a)] }"
        } else {
            "a colour: a grey number, [r, g, b] in linear RGB, or { srgb = [r, g, b] }"
        };
        let bad = || {
            self.bad_value(
                &span,
                field,
                expected,
                &format!("write it in one of those forms (see {DOCS})"),
            )
        };
        let (raw, srgb) = match value.get_ref() {
            Value::Table(table) => match (table.len(), table.get("srgb")) {
                (1, Some(inner)) => (inner, true),
                _ => return Err(bad()),
            },
            other => (other, false),
        };
        let mut channels = match raw {
            Value::Array(items) => {
                let numbers: Option<Vec<f32>> = items.iter().map(as_number).collect();
                let numbers = numbers.ok_or_else(bad)?;
                if !lengths.contains(&numbers.len()) {
                    return Err(bad());
                }
                numbers
            }
            number => {
                let grey = as_number(number).ok_or_else(bad)?;
                vec![grey; 3]
            }
        };
        if channels.iter().any(|c| !c.is_finite()) {
            return Err(bad());
        }
        if srgb {
            for channel in channels.iter_mut().take(3) {
                *channel = srgb_to_linear(*channel);
            }
        }
        Ok(channels)
    }
}

/// A TOML integer or float as f32.
fn as_number(value: &Value) -> Option<f32> {
    match value {
        Value::Integer(i) => Some(*i as f32),
        Value::Float(f) => Some(*f as f32),
        _ => None,
    }
}

/// The exact sRGB electro-optical transfer function (IEC 61966-2-1), encoded to linear.
pub(crate) fn srgb_to_linear(encoded: f32) -> f32 {
    if encoded <= 0.04045 {
        encoded / 12.92
    } else {
        ((encoded + 0.055) / 1.055).powf(2.4)
    }
}

/// A fix hint for the toml crate's own errors, keyed on its message wording.
fn toml_error_fix(message: &str) -> String {
    if message.starts_with("unknown field") {
        format!("remove the field or correct its spelling ({DOCS} lists every field)")
    } else if message.starts_with("missing field") {
        format!("add the field ({DOCS} describes it)")
    } else if message.starts_with("unknown variant") {
        "use one of the values listed".to_string()
    } else if message.starts_with("invalid type")
        || message.starts_with("invalid length")
        || message.starts_with("invalid value")
    {
        format!("write the value as expected ({DOCS} gives each field's type)")
    } else if message.starts_with("duplicate key") {
        "remove one of the two definitions".to_string()
    } else {
        "fix the TOML syntax at this place".to_string()
    }
}

pub(crate) fn parse_scene(text: &str, source: Option<&Path>) -> Result<Scene, SceneError> {
    let parser = Parser {
        text,
        path: source.map_or_else(|| PathBuf::from(INLINE_SCENE_NAME), Path::to_path_buf),
        base: base_dir_of(source),
    };
    let raw: RawScene = toml::from_str(text).map_err(|e| {
        let message = e.message().trim().replace('\n', "; ");
        let location = e.span().map(|span| parser.location(span.start));
        SceneError::invalid(
            &parser.path,
            location,
            format!("{message}; {}", toml_error_fix(&message)),
        )
    })?;

    let camera = raw
        .camera
        .map_or_else(|| Ok(Camera::default()), |c| parser.camera(c))?;
    let main_light = raw
        .light
        .map_or_else(|| Ok(DirectionalLight::default()), |l| parser.light(l))?;
    let ambient = raw
        .ambient
        .map_or_else(|| Ok(Ambient::default()), |a| parser.ambient(a))?;
    let settings = raw
        .settings
        .map_or_else(|| Ok(Settings::default()), |s| parser.settings(s))?;
    let shadows = raw
        .shadows
        .map_or_else(|| Ok(ShadowSettings::default()), |s| parser.shadows(s))?;

    let mut raw_materials: Vec<(String, S<RawMaterial>)> = raw.materials.into_iter().collect();
    // The map sorted by name; the spans restore file order.
    raw_materials.sort_by_key(|(_, m)| m.span().start);
    let materials = raw_materials
        .into_iter()
        .map(|(name, m)| parser.material(name, m))
        .collect::<Result<Vec<_>, _>>()?;

    let mut objects = Vec::with_capacity(raw.objects.len());
    let mut names: HashMap<String, usize> = HashMap::new();
    for raw_object in raw.objects {
        let line = parser.line(&raw_object.span());
        let raw_object = raw_object.into_inner();
        let name = &raw_object.name;
        if let Some(&first_line) = names.get(name.get_ref()) {
            return Err(parser.error(
                &name.span(),
                duplicate_object_message(name.get_ref(), first_line, line),
            ));
        }
        names.insert(name.get_ref().clone(), line);
        objects.push(parser.object(raw_object, line, &materials)?);
    }

    let lights = parser.lights(raw.lights)?;
    let render_features = parser.render_features(raw.render_features, &materials)?;
    let environment = raw.environment.map(|e| parser.environment(e)).transpose()?;
    let bloom = match raw.bloom {
        None => crate::features::BloomSettings::default(),
        Some(b) => parser.bloom(b.get_ref(), &settings, &b.span())?,
    };

    let fog = match raw.fog {
        None => None,
        Some(f) => Some(parser.fog(f.get_ref(), &f.span())?),
    };

    Ok(Scene {
        source: source.map(Path::to_path_buf),
        camera,
        main_light,
        lights,
        ambient,
        materials,
        objects,
        settings,
        shadows,
        render_features,
        bloom,
        fog,
        environment,
    })
}

impl Parser<'_> {
    /// `[fog]`: URP's fog settings. Unity's defaults: linear from 0 to 300 m, density 0.01,
    /// grey (0.5).
    fn fog(&self, raw: &RawFog, span: &Span) -> Result<Fog, SceneError> {
        let mode = match raw.mode {
            None | Some(RawFogMode::Linear) => FogMode::Linear,
            Some(RawFogMode::Exponential) => FogMode::Exponential,
            Some(RawFogMode::ExponentialSquared) => FogMode::ExponentialSquared,
        };
        let fog = Fog {
            mode,
            color: match &raw.color {
                None => Vec3::splat(0.5),
                Some(c) => self.color3(c, "fog.color")?,
            },
            start: self.number(
                &raw.start,
                "fog.start",
                0.0,
                |x| x >= 0.0,
                "0 or more metres",
            )?,
            end: self.number(&raw.end, "fog.end", 300.0, |x| x > 0.0, "above 0 metres")?,
            density: self.number(
                &raw.density,
                "fog.density",
                0.01,
                |x| x >= 0.0,
                "0 or more per metre",
            )?,
        };
        if mode == FogMode::Linear && fog.end <= fog.start {
            return Err(self.error(
                span,
                format!(
                    "`fog.end` ({}) must be beyond `fog.start` ({}): linear fog fades from start to end; raise `end` or lower `start`",
                    fog.end, fog.start
                ),
            ));
        }
        Ok(fog)
    }

    fn camera(&self, raw: RawCamera) -> Result<Camera, SceneError> {
        let near = self.number(
            &raw.near,
            "camera.near",
            0.1,
            |_| true,
            "a finite distance in metres",
        )?;
        let far = self.number(
            &raw.far,
            "camera.far",
            100.0,
            |_| true,
            "a finite distance in metres",
        )?;
        let projection = match raw.projection.unwrap_or(RawProjection::Perspective) {
            RawProjection::Perspective => {
                let fov_y_degrees = self.number(
                    &raw.fov,
                    "camera.fov",
                    60.0,
                    |x| x > 0.0 && x < 180.0,
                    "a vertical field of view in degrees, more than 0 and less than 180",
                )?;
                if near <= 0.0 {
                    let span = raw.near.as_ref().map(|n| n.span()).unwrap_or_default();
                    return Err(self.bad_value(
                        &span,
                        "camera.near",
                        "a near plane distance above 0 m for a perspective camera",
                        "use a small positive distance such as 0.1",
                    ));
                }
                Projection::Perspective {
                    fov_y_degrees,
                    near,
                    far,
                }
            }
            RawProjection::Orthographic => {
                let size = self.number(
                    &raw.size,
                    "camera.size",
                    5.0,
                    |x| x > 0.0,
                    "the orthographic half-height in metres, above 0",
                )?;
                Projection::Orthographic { size, near, far }
            }
        };
        if far <= near {
            // Reported on `far` when written, else on `near` (the one that moved past the default).
            let span = raw
                .far
                .as_ref()
                .or(raw.near.as_ref())
                .map(|v| v.span())
                .unwrap_or_default();
            return Err(self.error(
                &span,
                format!(
                    "the camera's far plane ({far} m) must be beyond its near plane ({near} m); \
                     increase `far` or decrease `near`"
                ),
            ));
        }
        let position = self.vec3(&raw.position, "camera.position", Vec3::new(0.0, 1.0, 5.0))?;
        let mut target = None;
        let rotation = match (&raw.target, &raw.rotation) {
            (Some(_), Some(rotation)) => {
                return Err(self.error(
                    &rotation.span(),
                    "the camera has both `target` and `rotation`, which both set where it looks; \
                     keep only one of them",
                ));
            }
            (None, Some(_)) => rotation_from_euler_degrees(self.vec3(
                &raw.rotation,
                "camera.rotation",
                Vec3::ZERO,
            )?),
            (Some(target_span), None) => {
                let aim = self.vec3(&raw.target, "camera.target", Vec3::ZERO)?;
                target = Some(aim);
                if aim.distance_squared(position) < 1e-12 {
                    return Err(self.error(
                        &target_span.span(),
                        "the camera's `target` is its `position`, so it looks nowhere; move one of them",
                    ));
                }
                look_rotation(aim - position)
            }
            (None, None) => {
                if position.length_squared() < 1e-12 {
                    // The default target is the origin; at the origin there is no direction.
                    Quat::IDENTITY
                } else {
                    target = Some(Vec3::ZERO);
                    look_rotation(-position)
                }
            }
        };
        Ok(Camera {
            position,
            rotation,
            projection,
            target,
        })
    }

    fn light(&self, raw: RawLight) -> Result<DirectionalLight, SceneError> {
        let defaults = DirectionalLight::default();
        let direction = self.vec3(&raw.direction, "light.direction", defaults.direction)?;
        let Some(direction) = direction.try_normalize() else {
            let span = raw.direction.as_ref().map(|d| d.span()).unwrap_or_default();
            return Err(self.bad_value(
                &span,
                "light.direction",
                "the direction the light travels, a non-zero vector",
                "e.g. [-1, -1, -1] for light coming from above, front right",
            ));
        };
        let color = match &raw.color {
            Some(c) => self.color3(c, "light.color")?,
            None => defaults.color,
        };
        let non_negative = |x: f32| x >= 0.0;
        Ok(DirectionalLight {
            direction,
            color,
            intensity: self.number(
                &raw.intensity,
                "light.intensity",
                1.0,
                non_negative,
                "0 or more",
            )?,
            shadows: raw.shadows.unwrap_or(defaults.shadows),
            shadow_strength: self.number(
                &raw.shadow_strength,
                "light.shadow_strength",
                defaults.shadow_strength,
                |x| (0.0..=1.0).contains(&x),
                "a strength from 0 to 1",
            )?,
            depth_bias: self.number(
                &raw.depth_bias,
                "light.depth_bias",
                defaults.depth_bias,
                non_negative,
                "0 or more shadow-map texels",
            )?,
            normal_bias: self.number(
                &raw.normal_bias,
                "light.normal_bias",
                defaults.normal_bias,
                non_negative,
                "0 or more shadow-map texels",
            )?,
            shadow_near_plane: self.number(
                &raw.near_plane,
                "light.near_plane",
                defaults.shadow_near_plane,
                non_negative,
                "0 or more metres",
            )?,
        })
    }

    fn ambient(&self, raw: S<RawAmbient>) -> Result<Ambient, SceneError> {
        let span = raw.span();
        let raw = raw.into_inner();
        let gradient = [&raw.sky, &raw.equator, &raw.ground];
        match &raw.color {
            Some(color) => {
                if let Some(extra) = gradient.iter().copied().flatten().next() {
                    return Err(self.error(
                        &extra.span(),
                        "`[ambient]` mixes a flat `color` with gradient `sky`/`equator`/`ground` colours; \
                         keep either `color` alone or all three gradient colours",
                    ));
                }
                Ok(Ambient::flat(self.color3(color, "ambient.color")?))
            }
            None if gradient.iter().all(|c| c.is_none()) => Ok(Ambient::default()),
            None => {
                let [Some(sky), Some(equator), Some(ground)] = gradient else {
                    return Err(self.error(
                        &span,
                        "a gradient `[ambient]` needs all of `sky`, `equator` and `ground`; add the \
                         missing ones, or write one flat `color` instead",
                    ));
                };
                Ok(Ambient {
                    sky: self.color3(sky, "ambient.sky")?,
                    equator: self.color3(equator, "ambient.equator")?,
                    ground: self.color3(ground, "ambient.ground")?,
                })
            }
        }
    }

    fn environment(
        &self,
        raw: S<RawEnvironment>,
    ) -> Result<crate::environment::EnvironmentDesc, SceneError> {
        use crate::environment::{
            EnvironmentDesc, EnvironmentSource, MAX_RESOLUTION, MIN_RESOLUTION,
        };
        let span = raw.span();
        let raw = raw.into_inner();
        let (source, field, source_span) = match (&raw.equirect, &raw.cubemap) {
            (Some(_), Some(cube)) => {
                return Err(self.error(
                    &cube.span(),
                    "`[environment]` names both an `equirect` image and a `cubemap`; keep one of the two",
                ))
            }
            (None, None) => {
                return Err(self.error(
                    &span,
                    format!(
                        "`[environment]` needs its radiance: `equirect = \"sky.hdr\"` (a .hdr, .exr or .png \
                         panorama) or `cubemap = [six face images, +X -X +Y -Y +Z -Z]` ({DOCS}, \"Environment\")"
                    ),
                ))
            }
            (Some(path), None) => (
                EnvironmentSource::Equirect(self.resolve(path.get_ref())),
                "environment.equirect",
                path.span(),
            ),
            (None, Some(faces)) => {
                let paths: Vec<PathBuf> = faces.get_ref().iter().map(|f| self.resolve(f.get_ref())).collect();
                let count = paths.len();
                let Ok(paths) = <[PathBuf; 6]>::try_from(paths) else {
                    return Err(self.error(
                        &faces.span(),
                        format!(
                            "`environment.cubemap` lists {count} image(s); a cubemap needs exactly six, in the \
                             order +X, -X, +Y, -Y, +Z, -Z"
                        ),
                    ));
                };
                (
                    EnvironmentSource::Cubemap(Box::new(paths)),
                    "environment.cubemap",
                    faces.span(),
                )
            }
        };
        let resolution = self.integer(
            &raw.resolution,
            "environment.resolution",
            256,
            |r| r.is_power_of_two() && (MIN_RESOLUTION..=MAX_RESOLUTION).contains(&r),
            &format!("a power of two from {MIN_RESOLUTION} to {MAX_RESOLUTION}"),
            "use 64, 128, 256, 512 or 1024",
        )?;
        Ok(EnvironmentDesc {
            source,
            skybox: raw.skybox.unwrap_or(false),
            intensity: self.number(
                &raw.intensity,
                "environment.intensity",
                1.0,
                |v| v >= 0.0,
                "0 or more",
            )?,
            rotation: self.number(
                &raw.rotation,
                "environment.rotation",
                0.0,
                |_| true,
                "degrees",
            )?,
            resolution,
            origin: (self.path.clone(), Some(self.location(source_span.start))),
            field,
        })
    }

    fn settings(&self, raw: RawSettings) -> Result<Settings, SceneError> {
        let defaults = Settings::default();
        let clear_color = match &raw.clear_color {
            Some(c) => {
                let channels = self.color_channels(c, "settings.clear_color", 3..=4)?;
                Vec4::new(
                    channels[0],
                    channels[1],
                    channels[2],
                    channels.get(3).copied().unwrap_or(1.0),
                )
            }
            None => defaults.clear_color,
        };
        let size = |value: &Option<S<u32>>, field: &str, default: u32| {
            self.integer(
                value,
                field,
                default,
                |x| (1..=16384).contains(&x),
                "a size from 1 to 16384 pixels",
                "change the value",
            )
        };
        Ok(Settings {
            clear_color,
            hdr: raw.hdr.unwrap_or(defaults.hdr),
            tonemapping: match raw.tonemapping {
                None => defaults.tonemapping,
                Some(RawTonemapping::None) => Tonemapping::None,
                Some(RawTonemapping::Aces) => Tonemapping::Aces,
            },
            msaa: self.integer(
                &raw.msaa,
                "settings.msaa",
                defaults.msaa,
                |x| x == 1 || x == 4,
                "1 or 4 samples (the counts every wgpu adapter supports)",
                "set `msaa = 1` (off) or `msaa = 4`",
            )?,
            width: size(&raw.width, "settings.width", defaults.width)?,
            height: size(&raw.height, "settings.height", defaults.height)?,
            material_quality: match raw.material_quality {
                None => defaults.material_quality,
                Some(RawMaterialQuality::Low) => MaterialQuality::Low,
                Some(RawMaterialQuality::Medium) => MaterialQuality::Medium,
                Some(RawMaterialQuality::High) => MaterialQuality::High,
            },
            opaque_downsampling: match raw.opaque_downsampling {
                None => defaults.opaque_downsampling,
                Some(RawDownsampling::None) => OpaqueDownsampling::None,
                Some(RawDownsampling::Bilinear2x) => OpaqueDownsampling::Bilinear2x,
                Some(RawDownsampling::Box4x) => OpaqueDownsampling::Box4x,
                Some(RawDownsampling::Bilinear4x) => OpaqueDownsampling::Bilinear4x,
            },
            opaque_layer_mask: self.layer_mask(&raw.opaque_layers, "settings.opaque_layers")?,
            transparent_layer_mask: self
                .layer_mask(&raw.transparent_layers, "settings.transparent_layers")?,
        })
    }

    fn shadows(&self, raw: RawShadows) -> Result<ShadowSettings, SceneError> {
        let defaults = ShadowSettings::default();
        let resolution = self.integer(
            &raw.resolution,
            "shadows.resolution",
            defaults.resolution,
            |x| (256..=4096).contains(&x),
            "a shadow map size from 256 to 4096 texels",
            "use e.g. 1024, 2048 or 4096",
        )?;
        let cascade_count = self.integer(
            &raw.cascades,
            "shadows.cascades",
            defaults.cascade_count,
            |x| (1..=4).contains(&x),
            "1 to 4 cascades",
            "change the count",
        )?;
        let distance = self.number(
            &raw.distance,
            "shadows.distance",
            defaults.distance,
            |x| x > 0.0,
            "a shadow distance above 0 m",
        )?;
        let fraction = "a fraction from 0 to 1";
        let fade = self.number(
            &raw.fade,
            "shadows.fade",
            defaults.fade,
            |x| (0.0..=1.0).contains(&x),
            fraction,
        )?;
        let blend = self.number(
            &raw.blend,
            "shadows.blend",
            defaults.blend,
            |x| (0.0..=1.0).contains(&x),
            fraction,
        )?;
        let needed = cascade_count as usize - 1;
        let splits = match (&raw.splits, &raw.cascade_bounds) {
            (Some(_), Some(bounds)) => {
                return Err(self.error(
                    &bounds.span(),
                    "`[shadows]` has both `splits` (fractions) and `cascade_bounds` (metres), which set \
                     the same thing; keep only one of them",
                ));
            }
            (Some(splits), None) => {
                self.check_splits(
                    splits,
                    "shadows.splits",
                    needed,
                    |x| x > 0.0 && x < 1.0,
                    "fractions of `distance` between 0 and 1",
                )?;
                splits.get_ref().clone()
            }
            (None, Some(bounds)) => {
                self.check_splits(
                    bounds,
                    "shadows.cascade_bounds",
                    needed,
                    |x| x > 0.0 && x < distance,
                    &format!("distances in metres between 0 and `distance` ({distance})"),
                )?;
                bounds.get_ref().iter().map(|b| b / distance).collect()
            }
            (None, None) => ShadowSettings::default_splits(cascade_count),
        };
        let additional_atlas = self.integer(
            &raw.additional_light_atlas,
            "shadows.additional_light_atlas",
            defaults.additional_atlas,
            |x| (256..=8192).contains(&x) && x.is_power_of_two(),
            "the additional lights' shadow atlas size: a power of two from 256 to 8192 texels",
            "use e.g. 1024, 2048 or 4096",
        )?;
        Ok(ShadowSettings {
            resolution,
            cascade_count,
            additional_atlas,
            splits,
            blend,
            distance,
            fade,
            filter: match raw.filter {
                None => defaults.filter,
                Some(RawFilter::Hard) => ShadowFilter::Hard,
                Some(RawFilter::Low) => ShadowFilter::Low,
                Some(RawFilter::Medium) => ShadowFilter::Medium,
                Some(RawFilter::High) => ShadowFilter::High,
            },
            depth_format: match raw.depth_format {
                None => defaults.depth_format,
                Some(RawDepthFormat::Depth16) => ShadowDepthFormat::Depth16,
                Some(RawDepthFormat::Depth32Float) => ShadowDepthFormat::Depth32Float,
            },
        })
    }

    /// Cascade boundaries: one fewer than the cascades, strictly increasing, each passing `valid`.
    fn check_splits(
        &self,
        values: &S<Vec<f32>>,
        field: &str,
        needed: usize,
        valid: impl Fn(f32) -> bool,
        what: &str,
    ) -> Result<(), SceneError> {
        let list = values.get_ref();
        let count_ok = list.len() == needed;
        let values_ok =
            list.iter().all(|&x| x.is_finite() && valid(x)) && list.windows(2).all(|w| w[0] < w[1]);
        if count_ok && values_ok {
            return Ok(());
        }
        let expected = format!(
            "{needed} strictly increasing {what} (one boundary between each pair of the {} cascades)",
            needed + 1
        );
        let fix = if count_ok {
            "make each value larger than the one before, inside that range".to_string()
        } else {
            format!(
                "give {needed} values, or change `cascades` to {}",
                list.len() + 1
            )
        };
        Err(self.bad_value(&values.span(), field, &expected, &fix))
    }

    fn material(&self, name: String, raw: S<RawMaterial>) -> Result<MaterialDesc, SceneError> {
        let line = self.line(&raw.span());
        let raw = raw.into_inner();
        let shader = match (&raw.shader, &raw.graph) {
            (Some(_), Some(graph)) => {
                return Err(self.error(
                    &graph.span(),
                    format!(
                        "material `{name}` has both `shader` and `graph`; a material uses exactly one \
                         shader, so keep one of them"
                    ),
                ));
            }
            (Some(shader), None) => {
                let written = shader.get_ref();
                if written.ends_with(".shader.toml") {
                    ShaderRef::File(self.resolve(written))
                } else if written.ends_with(".toml") || written.is_empty() {
                    return Err(self.bad_value(
                        &shader.span(),
                        &format!("materials.{name}.shader"),
                        "a built-in shader name such as \"lit\", or a shader file ending in \".shader.toml\"",
                        "fix the name or rename the file",
                    ));
                } else {
                    ShaderRef::Builtin(written.clone())
                }
            }
            (None, Some(graph)) => ShaderRef::Graph(self.resolve(graph.get_ref())),
            (None, None) => ShaderRef::Builtin("lit".to_string()),
        };
        let mut properties = BTreeMap::new();
        for (property, value) in &raw.properties {
            properties.insert(property.clone(), self.property(&name, property, value)?);
        }
        let keywords = self.keywords(&name, "keywords", &raw.keywords)?;
        let disabled_keywords =
            self.keywords(&name, "disabled_keywords", &raw.disabled_keywords)?;
        if let Some(both) = raw
            .disabled_keywords
            .iter()
            .find(|k| keywords.contains(k.get_ref()))
        {
            return Err(self.error(
                &both.span(),
                format!(
                    "material `{name}` both enables and disables keyword `{}`; remove it from one of \
                     `keywords` and `disabled_keywords`",
                    both.get_ref()
                ),
            ));
        }
        // A name or a number; its range and spelling are checked with the shader's queues.
        let render_queue = match &raw.render_queue {
            None => None,
            Some(value) => match value.get_ref() {
                Value::String(text) => Some(text.clone()),
                Value::Integer(n) => Some(n.to_string()),
                _ => {
                    return Err(self.error(
                        &value.span(),
                        format!(
                            "material `{name}`: `render_queue` must be a queue name such as \
                             \"transparent+1\" or a number from 0 to 5000"
                        ),
                    ))
                }
            },
        };
        Ok(MaterialDesc {
            name,
            shader,
            properties,
            keywords,
            disabled_keywords,
            render_queue,
            line,
        })
    }

    fn property(
        &self,
        material: &str,
        property: &str,
        value: &S<Value>,
    ) -> Result<PropertyValue, SceneError> {
        let field = format!("materials.{material}.properties.{property}");
        Ok(match value.get_ref() {
            Value::Integer(_) | Value::Float(_) => {
                let number = as_number(value.get_ref()).unwrap_or_default();
                if !number.is_finite() {
                    return Err(self.bad_value(
                        &value.span(),
                        &field,
                        "a finite number",
                        "remove the nan or inf",
                    ));
                }
                PropertyValue::Float(number)
            }
            // Unity stores toggles as floats; accept the natural spelling.
            Value::Boolean(on) => PropertyValue::Float(if *on { 1.0 } else { 0.0 }),
            Value::String(texture) => match texture.as_str() {
                "" => {
                    return Err(self.bad_value(
                        &value.span(),
                        &field,
                        "a texture path or a default texture (white, black, grey, bump)",
                        "write a path",
                    ))
                }
                "white" | "black" | "grey" | "bump" => {
                    PropertyValue::Texture(TextureRef::Default(texture.clone()))
                }
                path => PropertyValue::Texture(TextureRef::File(self.resolve(path))),
            },
            // Six paths: a cubemap's faces.
            Value::Array(items) if !items.is_empty() && items.iter().all(Value::is_str) => {
                let paths: Vec<PathBuf> = items
                    .iter()
                    .filter_map(Value::as_str)
                    .map(|p| self.resolve(p))
                    .collect();
                let faces: Box<[PathBuf; 6]> = paths.try_into().map_err(|p: Vec<PathBuf>| {
                    self.bad_value(
                        &value.span(),
                        &field,
                        "six cubemap face paths (+X, -X, +Y, -Y, +Z, -Z)",
                        &format!(
                            "the list has {}; give all six faces, or one equirectangular image",
                            p.len()
                        ),
                    )
                })?;
                PropertyValue::Texture(TextureRef::Faces(faces))
            }
            Value::Array(_) | Value::Table(_) => {
                let expected =
                    "2 to 4 numbers, or a colour written { srgb = [r, g, b(, a)] }, a number, or a texture path";
                let is_srgb = matches!(value.get_ref(), Value::Table(_));
                let lengths = if is_srgb { 3..=4 } else { 2..=4 };
                let channels = self.color_channels(value, &field, lengths).map_err(|_| {
                    self.bad_value(&value.span(), &field, expected, &format!("see {DOCS}"))
                })?;
                PropertyValue::Vector(channels)
            }
            Value::Datetime(_) => {
                return Err(self.bad_value(
                    &value.span(),
                    &field,
                    "a number, 2 to 4 numbers or a texture path",
                    "change the value",
                ))
            }
        })
    }

    /// Keywords in UPPER_SNAKE_CASE (the shader library's convention), duplicates dropped.
    fn keywords(
        &self,
        material: &str,
        field: &str,
        raw: &[S<String>],
    ) -> Result<Vec<String>, SceneError> {
        let mut keywords: Vec<String> = Vec::with_capacity(raw.len());
        for keyword in raw {
            let name = keyword.get_ref();
            let valid = !name.is_empty()
                && !name.starts_with(|c: char| c.is_ascii_digit())
                && name
                    .chars()
                    .all(|c| c.is_ascii_uppercase() || c.is_ascii_digit() || c == '_');
            if !valid {
                return Err(self.bad_value(
                    &keyword.span(),
                    &format!("materials.{material}.{field}"),
                    "keywords in UPPER_SNAKE_CASE (letters A-Z, digits, underscores), as in URP",
                    &format!(
                        "write it as \"{}\"",
                        name.to_ascii_uppercase().replace(['-', ' ', '.'], "_")
                    ),
                ));
            }
            if !keywords.contains(name) {
                keywords.push(name.clone());
            }
        }
        Ok(keywords)
    }

    fn object(
        &self,
        raw: RawObject,
        line: usize,
        materials: &[MaterialDesc],
    ) -> Result<ObjectDesc, SceneError> {
        let name_span = raw.name.span();
        let name = raw.name.into_inner();
        if name.is_empty() {
            return Err(self.error(
                &name_span,
                "an object has an empty `name`; give it a unique name",
            ));
        }
        let mesh = self.mesh(&raw.mesh, &name)?;
        let scale = match &raw.scale {
            None => Vec3::ONE,
            Some(scale) => {
                let bad = || {
                    self.bad_value(
                        &scale.span(),
                        &format!("objects.{name}.scale"),
                        "one finite number (uniform) or [x, y, z]",
                        "change the value",
                    )
                };
                let numbers: Vec<f32> = match scale.get_ref() {
                    Value::Array(items) => items
                        .iter()
                        .map(as_number)
                        .collect::<Option<_>>()
                        .ok_or_else(bad)?,
                    number => vec![as_number(number).ok_or_else(bad)?; 3],
                };
                if numbers.len() != 3 || numbers.iter().any(|x| !x.is_finite()) {
                    return Err(bad());
                }
                Vec3::from_slice(&numbers)
            }
        };
        let material = match raw.material {
            None => None,
            Some(material) => {
                if !materials.iter().any(|m| &m.name == material.get_ref()) {
                    return Err(self.error(
                        &material.span(),
                        unknown_material_message(
                            &name,
                            material.get_ref(),
                            materials.iter().map(|m| m.name.as_str()),
                        ),
                    ));
                }
                Some(material.into_inner())
            }
        };
        Ok(ObjectDesc {
            position: self.vec3(
                &raw.position,
                &format!("objects.{name}.position"),
                Vec3::ZERO,
            )?,
            rotation: rotation_from_euler_degrees(self.vec3(
                &raw.rotation,
                &format!("objects.{name}.rotation"),
                Vec3::ZERO,
            )?),
            scale,
            material,
            cast_shadows: raw.cast_shadows.unwrap_or(true),
            receive_shadows: raw.receive_shadows.unwrap_or(true),
            layer: self.integer(
                &raw.layer,
                &format!("objects.{name}.layer"),
                0,
                |l| l <= 31,
                "a layer number from 0 to 31, as Unity's layers",
                "change the layer number",
            )?,
            smooth_normals: raw.smooth_normals.unwrap_or(false),
            line,
            mesh,
            name,
        })
    }

    fn mesh(&self, value: &S<Value>, object: &str) -> Result<MeshRef, SceneError> {
        let span = value.span();
        let field = format!("objects.{object}.mesh");
        let names = BuiltinMesh::NAMES.join(", ");
        let unknown = |problem: &str| {
            let written = self.text.get(span.clone()).unwrap_or("?").trim();
            self.error(
                &span,
                format!(
                    "`{field} = {written}`: {problem}. A mesh is one of {names}, a path ending in .gltf \
                     or .glb, {{ gltf = \"PATH\", node = \"NAME\" }}, {{ gltf = \"PATH\", mesh = \"NAME\" }} \
                     or {{ sphere = {{ sectors = 32, stacks = 16 }} }}; write one of those (see {DOCS})"
                ),
            )
        };
        let is_gltf_path = |path: &str| {
            let lower = path.to_ascii_lowercase();
            lower.ends_with(".gltf") || lower.ends_with(".glb")
        };
        match value.get_ref() {
            Value::String(name) => {
                if let Some(builtin) = BuiltinMesh::from_name(name) {
                    Ok(MeshRef::Builtin(builtin))
                } else if is_gltf_path(name) {
                    Ok(MeshRef::Gltf {
                        path: self.resolve(name),
                        node: None,
                        mesh: None,
                    })
                } else {
                    Err(unknown(&format!(
                        "`{name}` is not a mesh this renderer knows"
                    )))
                }
            }
            Value::Table(table) if table.contains_key("gltf") => {
                let string = |key: &str| match table.get(key) {
                    None => Ok(None),
                    Some(Value::String(s)) if !s.is_empty() => Ok(Some(s.clone())),
                    Some(_) => Err(unknown(&format!("`{key}` must be a non-empty string"))),
                };
                if let Some(extra) = table
                    .keys()
                    .find(|k| !["gltf", "node", "mesh"].contains(&k.as_str()))
                {
                    return Err(unknown(&format!("unknown key `{extra}` in a glTF mesh")));
                }
                let path = string("gltf")?.unwrap_or_default();
                if !is_gltf_path(&path) {
                    return Err(unknown("`gltf` must be a path ending in .gltf or .glb"));
                }
                let (node, mesh) = (string("node")?, string("mesh")?);
                if node.is_some() && mesh.is_some() {
                    return Err(self.error(
                        &span,
                        format!("`{field}` selects both a `node` and a `mesh`; keep one of them"),
                    ));
                }
                Ok(MeshRef::Gltf {
                    path: self.resolve(&path),
                    node,
                    mesh,
                })
            }
            Value::Table(table) if table.len() == 1 => {
                let Some((name, parameters)) = table.iter().next() else {
                    return Err(unknown("a mesh table names one built-in mesh"));
                };
                let Some(builtin) = BuiltinMesh::from_name(name) else {
                    return Err(unknown(&format!(
                        "`{name}` is not a mesh this renderer knows"
                    )));
                };
                let Value::Table(parameters) = parameters else {
                    return Err(unknown(&format!("`{name}` needs a table of parameters")));
                };
                match builtin {
                    BuiltinMesh::Sphere { sectors, stacks } => {
                        let count = |key: &str, default: u32, min: i64| match parameters.get(key) {
                            None => Ok(default),
                            Some(Value::Integer(n)) if (min..=1024).contains(n) => Ok(*n as u32),
                            Some(_) => Err(self.bad_value(
                                &span,
                                &field,
                                &format!("`{key}` as a whole number from {min} to 1024"),
                                "change the value",
                            )),
                        };
                        if let Some(extra) = parameters
                            .keys()
                            .find(|k| !["sectors", "stacks"].contains(&k.as_str()))
                        {
                            return Err(unknown(&format!(
                                "unknown sphere parameter `{extra}` (a sphere has `sectors` and `stacks`)"
                            )));
                        }
                        Ok(MeshRef::Builtin(BuiltinMesh::Sphere {
                            sectors: count("sectors", sectors, 3)?,
                            stacks: count("stacks", stacks, 2)?,
                        }))
                    }
                    other if parameters.is_empty() => Ok(MeshRef::Builtin(other)),
                    other => Err(unknown(&format!("`{}` has no parameters", other.name()))),
                }
            }
            _ => Err(unknown("this is not a mesh")),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Mat4;

    const FILE: &str = "scenes/test.scene.toml";

    fn parse(text: &str) -> Result<Scene, SceneError> {
        Scene::parse(text, Some(Path::new(FILE)))
    }

    /// Parses text that must fail and returns the message, checking it names the file and the
    /// expected 1-based line.
    fn error_at(text: &str, line: usize) -> String {
        let error = parse(text).expect_err("the scene should not parse");
        let message = error.to_string();
        match &error {
            SceneError::Invalid { path, location, .. } => {
                assert_eq!(path, Path::new(FILE), "{message}");
                let (got_line, column) =
                    location.unwrap_or_else(|| panic!("no location in: {message}"));
                assert_eq!(got_line, line, "wrong line in: {message}");
                assert!(column >= 1);
                assert!(
                    message.starts_with(&format!("{FILE}:{line}:{column}: ")),
                    "{message}"
                );
            }
            other => panic!("expected SceneError::Invalid, got {other:?}"),
        }
        message
    }

    const FULL: &str = r#"
[camera]
projection = "perspective"
fov = 45.0
near = 0.1
far = 100.0
position = [0, 6, 14]
target = [0, 0, 0]

[light]
direction = [-1, -1.5, -1]
color = [1.0, 0.98, 0.92]
intensity = 1.5
shadows = true
shadow_strength = 0.8
depth_bias = 1.0
normal_bias = 0.5
near_plane = 0.3

[ambient]
sky = [0.4, 0.5, 0.6]
equator = { srgb = [0.5, 0.5, 0.5] }
ground = 0.1

[settings]
clear_color = [0.32, 0.45, 0.62]
hdr = false
tonemapping = "aces"
msaa = 4
width = 640
height = 360

[shadows]
resolution = 1024
cascades = 3
cascade_bounds = [5, 20]
distance = 40.0
fade = 0.2
blend = 0.05
filter = "high"

[materials.ground]
shader = "lit"
properties = { _ColorTint = [0.5, 0.5, 0.5, 1.0], _Smoothness = 0.2, _ColorMap = "textures/checker.png", _BumpMap = "bump", _Emission = { srgb = [1, 0.5, 0] }, _Toggle = true }
keywords = ["FRESNEL_ON", "FRESNEL_ON"]
disabled_keywords = ["_RIM"]

[materials.cel]
graph = "graphs/cel.graph.json"

[materials.custom]
shader = "/abs/toon.shader.toml"

[[objects]]
name = "ground"
mesh = "plane"
scale = [40, 1, 40]
material = "ground"
receive_shadows = true

[[objects]]
name = "ball"
mesh = { sphere = { sectors = 8, stacks = 4 } }
position = [0, 1, 0]
rotation = [0, 90, 0]
scale = 2
material = "cel"
cast_shadows = false

[[objects]]
name = "model"
mesh = { gltf = "../models/demo.glb", node = "Body" }

[[objects]]
name = "model2"
mesh = "models/demo.gltf"
"#;

    #[test]
    fn full_scene() {
        let scene = parse(FULL).unwrap();
        assert_eq!(scene.source.as_deref(), Some(Path::new(FILE)));
        assert_eq!(scene.base_dir(), Path::new("scenes"));

        assert_eq!(scene.camera.position, Vec3::new(0.0, 6.0, 14.0));
        assert_eq!(
            scene.camera.projection,
            Projection::Perspective {
                fov_y_degrees: 45.0,
                near: 0.1,
                far: 100.0
            }
        );
        let forward = scene.camera.forward();
        assert!((forward - Vec3::new(0.0, -6.0, -14.0).normalize()).length() < 1e-5);

        let light = &scene.main_light;
        assert!((light.direction - Vec3::new(-1.0, -1.5, -1.0).normalize()).length() < 1e-6);
        assert!((light.direction.length() - 1.0).abs() < 1e-6);
        assert_eq!(light.color, Vec3::new(1.0, 0.98, 0.92));
        assert_eq!((light.intensity, light.shadow_strength), (1.5, 0.8));
        assert_eq!(
            (light.depth_bias, light.normal_bias, light.shadow_near_plane),
            (1.0, 0.5, 0.3)
        );

        assert_eq!(scene.ambient.sky, Vec3::new(0.4, 0.5, 0.6));
        assert!((scene.ambient.equator - Vec3::splat(0.21404114)).length() < 1e-6);
        assert_eq!(scene.ambient.ground, Vec3::splat(0.1));

        let settings = &scene.settings;
        assert_eq!(settings.clear_color, Vec4::new(0.32, 0.45, 0.62, 1.0));
        assert!(!settings.hdr);
        assert_eq!(settings.tonemapping, Tonemapping::Aces);
        assert_eq!(
            (settings.msaa, settings.width, settings.height),
            (4, 640, 360)
        );

        let shadows = &scene.shadows;
        assert_eq!((shadows.resolution, shadows.cascade_count), (1024, 3));
        assert_eq!(shadows.splits, vec![0.125, 0.5]);
        assert_eq!(
            (shadows.distance, shadows.fade, shadows.blend),
            (40.0, 0.2, 0.05)
        );
        assert_eq!(shadows.filter, ShadowFilter::High);
        assert_eq!(
            shadows.depth_format,
            ShadowDepthFormat::Depth16,
            "URP's default"
        );
        let wide = parse("[shadows]\ndepth_format = \"depth32float\"\n").unwrap();
        assert_eq!(wide.shadows.depth_format, ShadowDepthFormat::Depth32Float);

        let names: Vec<&str> = scene.materials.iter().map(|m| m.name.as_str()).collect();
        assert_eq!(
            names,
            ["ground", "cel", "custom"],
            "materials keep file order"
        );
        let ground = &scene.materials[0];
        assert_eq!(ground.line, 42);
        assert_eq!(ground.shader, ShaderRef::Builtin("lit".into()));
        assert_eq!(
            ground.properties["_ColorTint"],
            PropertyValue::Vector(vec![0.5, 0.5, 0.5, 1.0])
        );
        assert_eq!(ground.properties["_Smoothness"], PropertyValue::Float(0.2));
        assert_eq!(
            ground.properties["_ColorMap"],
            PropertyValue::Texture(TextureRef::File(PathBuf::from(
                "scenes/textures/checker.png"
            )))
        );
        assert_eq!(
            ground.properties["_BumpMap"],
            PropertyValue::Texture(TextureRef::Default("bump".into()))
        );
        let PropertyValue::Vector(emission) = &ground.properties["_Emission"] else {
            panic!()
        };
        assert_eq!(emission.len(), 3);
        assert!(
            (emission[1] - 0.21404114).abs() < 1e-6 && emission[0] == 1.0 && emission[2] == 0.0
        );
        assert_eq!(ground.properties["_Toggle"], PropertyValue::Float(1.0));
        assert_eq!(ground.keywords, ["FRESNEL_ON"]);
        assert_eq!(ground.disabled_keywords, ["_RIM"]);
        assert_eq!(
            scene.materials[1].shader,
            ShaderRef::Graph(PathBuf::from("scenes/graphs/cel.graph.json"))
        );
        assert_eq!(scene.materials[1].line, 48);
        assert_eq!(
            scene.materials[2].shader,
            ShaderRef::File(PathBuf::from("/abs/toon.shader.toml"))
        );

        let [ground, ball, model, model2] = &scene.objects[..] else {
            panic!("four objects")
        };
        assert_eq!(ground.line, 54);
        assert_eq!(ground.mesh, MeshRef::Builtin(BuiltinMesh::Plane));
        assert_eq!(ground.scale, Vec3::new(40.0, 1.0, 40.0));
        assert_eq!(ground.material.as_deref(), Some("ground"));
        assert!(ground.cast_shadows && ground.receive_shadows);
        assert_eq!(
            ball.mesh,
            MeshRef::Builtin(BuiltinMesh::Sphere {
                sectors: 8,
                stacks: 4
            })
        );
        assert_eq!(ball.scale, Vec3::splat(2.0));
        assert_eq!(ball.position, Vec3::Y);
        assert!(
            (ball.rotation * Vec3::Z - Vec3::X).length() < 1e-6,
            "90 degrees about +Y turns +Z to +X"
        );
        assert!(!ball.cast_shadows);
        assert_eq!(
            model.mesh,
            MeshRef::Gltf {
                path: PathBuf::from("scenes/../models/demo.glb"),
                node: Some("Body".into()),
                mesh: None
            }
        );
        assert_eq!(model.material, None);
        assert_eq!(
            model2.mesh,
            MeshRef::Gltf {
                path: PathBuf::from("scenes/models/demo.gltf"),
                node: None,
                mesh: None
            }
        );
        scene.validate().unwrap();
    }

    #[test]
    fn empty_scene_is_all_defaults() {
        let scene = Scene::parse("", None).unwrap();
        let defaults = Scene::default();
        assert_eq!(scene.camera, defaults.camera);
        assert_eq!(scene.camera.position, Vec3::new(0.0, 1.0, 5.0));
        assert_eq!(
            scene.camera.projection,
            Projection::Perspective {
                fov_y_degrees: 60.0,
                near: 0.1,
                far: 100.0
            }
        );
        assert!((scene.camera.forward() - Vec3::new(0.0, -1.0, -5.0).normalize()).length() < 1e-6);
        assert_eq!(scene.main_light, DirectionalLight::default());
        assert!((scene.main_light.direction - Vec3::splat(-1.0).normalize()).length() < 1e-6);
        assert_eq!(scene.ambient, Ambient::flat(Vec3::splat(0.2)));
        assert_eq!(scene.settings, Settings::default());
        assert_eq!(scene.shadows, ShadowSettings::default());
        assert_eq!(scene.shadows.splits, ShadowSettings::default_splits(4));
        assert_eq!(scene.base_dir(), Path::new("."));
        // Empty sections are the same as missing ones.
        let scene = Scene::parse(
            "[camera]\n[light]\n[ambient]\n[settings]\n[shadows]\n",
            None,
        )
        .unwrap();
        assert_eq!(scene.camera, defaults.camera);
        assert_eq!(scene.ambient, defaults.ambient);
        assert_eq!(scene.shadows, defaults.shadows);
    }

    #[test]
    fn relative_paths_without_a_folder() {
        let scene = Scene::parse(
            "[[objects]]\nname = \"a\"\nmesh = \"m.glb\"\n",
            Some(Path::new("x.scene.toml")),
        )
        .unwrap();
        assert_eq!(scene.base_dir(), Path::new("."));
        assert_eq!(
            scene.objects[0].mesh,
            MeshRef::Gltf {
                path: PathBuf::from("m.glb"),
                node: None,
                mesh: None
            }
        );
    }

    #[test]
    fn orthographic_camera_with_rotation() {
        let scene = parse(
            "[camera]\nprojection = \"orthographic\"\nsize = 3\nnear = -5\nfar = 20\nposition = [0, 10, 0]\nrotation = [-90, 0, 0]\n",
        )
        .unwrap();
        assert_eq!(
            scene.camera.projection,
            Projection::Orthographic {
                size: 3.0,
                near: -5.0,
                far: 20.0
            }
        );
        assert!(
            (scene.camera.forward() - Vec3::NEG_Y).length() < 1e-6,
            "-90 about X looks down"
        );
    }

    #[test]
    fn euler_order_is_z_then_x_then_y() {
        let (x, y, z) = (30.0f32, 45.0f32, 60.0f32);
        let q = rotation_from_euler_degrees(Vec3::new(x, y, z));
        let expected = Quat::from_rotation_y(y.to_radians())
            * Quat::from_rotation_x(x.to_radians())
            * Quat::from_rotation_z(z.to_radians());
        // Compare what they do to vectors (angle_between's acos is too coarse near zero in f32).
        for v in [Vec3::X, Vec3::Y, Vec3::Z] {
            assert!((q * v - expected * v).length() < 1e-6);
        }
    }

    #[test]
    fn srgb_colours_and_flat_ambient() {
        let scene = parse("[ambient]\ncolor = { srgb = [1.0, 0.5, 0.04] }\n[settings]\nclear_color = { srgb = [0.5, 0.5, 0.5, 0.5] }\n").unwrap();
        let expected = Vec3::new(1.0, 0.21404114, 0.04 / 12.92);
        assert!((scene.ambient.sky - expected).length() < 1e-6);
        assert_eq!(scene.ambient.sky, scene.ambient.equator);
        assert_eq!(scene.ambient.sky, scene.ambient.ground);
        let clear = scene.settings.clear_color;
        assert!(
            (clear.x - 0.21404114).abs() < 1e-6 && clear.w == 0.5,
            "alpha is not converted"
        );
        let scene = parse("[ambient]\ncolor = 0.15\n").unwrap();
        assert_eq!(scene.ambient, Ambient::flat(Vec3::splat(0.15)));
        assert_eq!(srgb_to_linear(0.0), 0.0);
        assert!((srgb_to_linear(1.0) - 1.0).abs() < 1e-6);
    }

    #[test]
    fn default_splits_follow_the_cascade_count() {
        let scene = parse("[shadows]\ncascades = 2\n").unwrap();
        assert_eq!(scene.shadows.splits, vec![0.25]);
        let scene = parse("[shadows]\ncascades = 1\n").unwrap();
        assert!(scene.shadows.splits.is_empty());
        let scene = parse("[shadows]\ncascades = 3\nsplits = [0.2, 0.6]\n").unwrap();
        assert_eq!(scene.shadows.splits, vec![0.2, 0.6]);
    }

    #[test]
    fn malformed_toml_has_line_and_column() {
        let message = error_at("[camera]\nfov = 45\nposition = [0, 1,, 2]\n", 3);
        assert!(message.contains("fix the TOML syntax"), "{message}");
        let error = parse("[camera]\nfov = = 3\n").unwrap_err();
        let SceneError::Invalid { location, .. } = error else {
            panic!()
        };
        assert_eq!(location, Some((2, 7)));
    }

    #[test]
    fn unknown_fields_are_errors() {
        let message = error_at("[camera]\nfov = 45\nfovv = 3\n", 3);
        assert!(
            message.contains("unknown field `fovv`") && message.contains("remove the field"),
            "{message}"
        );
        let message = error_at(
            "[[objects]]\nname = \"a\"\nmesh = \"cube\"\ncolour = 3\n",
            4,
        );
        assert!(message.contains("unknown field `colour`"), "{message}");
        let message = error_at("\n[lightz]\n", 2);
        assert!(message.contains("unknown field `lightz`"), "{message}");
        let message = error_at("[materials.a]\nshader = \"lit\"\nkeyword = []\n", 3);
        assert!(message.contains("unknown field `keyword`"), "{message}");
    }

    #[test]
    fn missing_fields_are_errors() {
        let message = error_at("\n[[objects]]\nmesh = \"cube\"\n", 2);
        assert!(
            message.contains("missing field `name`") && message.contains("add the field"),
            "{message}"
        );
    }

    #[test]
    fn unknown_mesh_lists_the_valid_names() {
        let message = error_at("[[objects]]\nname = \"a\"\nmesh = \"teapot\"\n", 3);
        assert!(message.contains("`teapot`"), "{message}");
        for name in BuiltinMesh::NAMES {
            assert!(message.contains(name), "{message}");
        }
        assert!(message.contains(".gltf or .glb"), "{message}");
        let message = error_at("[[objects]]\nname = \"a\"\nmesh = { cylinder = {} }\n", 3);
        assert!(message.contains("`cylinder`"), "{message}");
        let message = error_at(
            "[[objects]]\nname = \"a\"\nmesh = { sphere = { sectors = 2 } }\n",
            3,
        );
        assert!(message.contains("sectors"), "{message}");
        let message = error_at(
            "[[objects]]\nname = \"a\"\nmesh = { gltf = \"a.glb\", node = \"x\", mesh = \"y\" }\n",
            3,
        );
        assert!(message.contains("keep one"), "{message}");
        let message = error_at(
            "[[objects]]\nname = \"a\"\nmesh = { gltf = \"a.obj\" }\n",
            3,
        );
        assert!(message.contains(".gltf or .glb"), "{message}");
    }

    #[test]
    fn unknown_material_lists_the_valid_names() {
        let text = "[materials.red]\n[materials.blue]\n\n[[objects]]\nname = \"a\"\nmesh = \"cube\"\nmaterial = \"green\"\n";
        let message = error_at(text, 7);
        assert!(
            message.contains("`green`") && message.contains("`red`, `blue`"),
            "{message}"
        );
        let message = error_at(
            "[[objects]]\nname = \"a\"\nmesh = \"cube\"\nmaterial = \"green\"\n",
            4,
        );
        assert!(message.contains("defines no materials"), "{message}");
    }

    #[test]
    fn validate_checks_edited_scenes() {
        let mut scene = parse(
            "[materials.red]\n\n[[objects]]\nname = \"a\"\nmesh = \"cube\"\nmaterial = \"red\"\n",
        )
        .unwrap();
        scene.validate().unwrap();
        scene.objects[0].material = Some("green".into());
        let message = scene.validate().unwrap_err().to_string();
        assert!(
            message.starts_with(&format!("{FILE}:3:1: ")) && message.contains("`red`"),
            "{message}"
        );
        scene.objects[0].material = None;
        let mut copy = scene.objects[0].clone();
        copy.line = 9;
        scene.objects.push(copy);
        let message = scene.validate().unwrap_err().to_string();
        assert!(
            message.starts_with(&format!("{FILE}:9:1: ")) && message.contains("line 3 and line 9"),
            "{message}"
        );
    }

    #[test]
    fn material_quality_defaults_to_high_and_is_one_of_three() {
        assert_eq!(
            parse("").unwrap().settings.material_quality,
            MaterialQuality::High
        );
        for (text, want) in [
            ("low", MaterialQuality::Low),
            ("medium", MaterialQuality::Medium),
            ("high", MaterialQuality::High),
        ] {
            let scene = parse(&format!("[settings]\nmaterial_quality = \"{text}\"\n")).unwrap();
            assert_eq!(scene.settings.material_quality, want);
        }
        let message = error_at("[settings]\nmaterial_quality = \"ultra\"\n", 2);
        assert!(message.contains("ultra"), "{message}");
    }

    #[test]
    fn duplicate_object_names_name_both_lines() {
        let text = "[[objects]]\nname = \"box\"\nmesh = \"cube\"\n\n[[objects]]\nname = \"box\"\nmesh = \"sphere\"\n";
        let message = error_at(text, 6);
        assert!(
            message.contains("`box`") && message.contains("line 1 and line 5"),
            "{message}"
        );
    }

    #[test]
    fn msaa_must_be_1_or_4() {
        let message = error_at("[settings]\nmsaa = 2\n", 2);
        assert!(
            message.contains("msaa = 2") && message.contains("1 or 4"),
            "{message}"
        );
        error_at("[settings]\nmsaa = -1\n", 2);
        error_at("[settings]\nwidth = 0\n", 2);
    }

    #[test]
    fn cascades_and_splits_are_checked() {
        let message = error_at("[shadows]\ncascades = 5\n", 2);
        assert!(message.contains("1 to 4"), "{message}");
        error_at("[shadows]\ncascades = 0\n", 2);
        let message = error_at("[shadows]\ncascades = 4\nsplits = [0.1, 0.3]\n", 3);
        assert!(
            message.contains("3 strictly increasing") && message.contains("`cascades` to 3"),
            "{message}"
        );
        let message = error_at("[shadows]\ncascades = 3\nsplits = [0.5, 0.3]\n", 3);
        assert!(message.contains("larger than the one before"), "{message}");
        error_at("[shadows]\ncascades = 2\nsplits = [1.0]\n", 3);
        error_at("[shadows]\ncascades = 2\nsplits = [0.0]\n", 3);
        let message = error_at(
            "[shadows]\ncascades = 2\nsplits = [0.3]\ncascade_bounds = [10]\n",
            4,
        );
        assert!(message.contains("keep only one"), "{message}");
        let message = error_at(
            "[shadows]\ndistance = 20\ncascades = 2\ncascade_bounds = [25]\n",
            4,
        );
        assert!(
            message.contains("between 0 and `distance` (20)"),
            "{message}"
        );
        error_at("[shadows]\nresolution = 100\n", 2);
        error_at("[shadows]\nfilter = \"soft\"\n", 2);
        error_at("[shadows]\n\ndepth_format = \"depth24\"\n", 3);
    }

    #[test]
    fn camera_target_and_rotation_conflict() {
        let message = error_at("[camera]\ntarget = [0, 0, 0]\nrotation = [10, 0, 0]\n", 3);
        assert!(
            message.contains("both `target` and `rotation`") && message.contains("keep only one"),
            "{message}"
        );
        error_at("[camera]\nposition = [1, 2, 3]\ntarget = [1, 2, 3]\n", 3);
        error_at("[camera]\nfov = 180\n", 2);
        error_at("[camera]\nnear = 0\n", 2);
        error_at("[camera]\nnear = 10\nfar = 5\n", 3);
        error_at("[camera]\nprojection = \"fisheye\"\n", 2);
        error_at("[camera]\nprojection = \"orthographic\"\nsize = 0\n", 3);
        error_at("[camera]\nposition = [0, 1]\n", 2);
        error_at("[camera]\nposition = [0, nan, 1]\n", 2);
    }

    #[test]
    fn light_and_colour_errors() {
        let message = error_at("[light]\ndirection = [0, 0, 0]\n", 2);
        assert!(message.contains("non-zero"), "{message}");
        error_at("[light]\ncolor = [1, 1]\n", 2);
        error_at("[light]\ncolor = [1, 1, 1, 1]\n", 2);
        error_at("[light]\ncolor = { rgb = [1, 1, 1] }\n", 2);
        error_at("[light]\ncolor = [1, -1, 1]\n", 2);
        error_at("[light]\nshadow_strength = 2\n", 2);
        error_at("[light]\nintensity = -1\n", 2);
        let message = error_at("[ambient]\ncolor = 0.2\nsky = [1, 1, 1]\n", 3);
        assert!(message.contains("mixes"), "{message}");
        let message = error_at("\n[ambient]\nsky = [1, 1, 1]\n", 2);
        assert!(
            message.contains("all of `sky`, `equator` and `ground`"),
            "{message}"
        );
        error_at("[settings]\nclear_color = [1, 1, 1, 1, 1]\n", 2);
    }

    #[test]
    fn material_errors() {
        let message = error_at(
            "[materials.a]\nshader = \"lit\"\ngraph = \"a.graph.json\"\n",
            3,
        );
        assert!(message.contains("both `shader` and `graph`"), "{message}");
        error_at("[materials.a]\nshader = \"toon.toml\"\n", 2);
        let message = error_at("[materials.a]\nkeywords = [\"fresnel-on\"]\n", 2);
        assert!(message.contains("\"FRESNEL_ON\""), "{message}");
        let message = error_at(
            "[materials.a]\nkeywords = [\"A\"]\ndisabled_keywords = [\"A\"]\n",
            3,
        );
        assert!(message.contains("both enables and disables"), "{message}");
        error_at("[materials.a]\nproperties = { _V = [1] }\n", 2);
        error_at("[materials.a]\nproperties = { _V = [1, 2, 3, 4, 5] }\n", 2);
        error_at("[materials.a]\nproperties = { _V = \"\" }\n", 2);
        error_at(
            "[materials.a]\nproperties = { _V = { srgb = [1, 1] } }\n",
            2,
        );
        error_at("[materials.a]\n\n[materials.a]\n", 3);
    }

    #[test]
    fn object_value_errors() {
        error_at(
            "[[objects]]\nname = \"a\"\nmesh = \"cube\"\nscale = [1, 2]\n",
            4,
        );
        error_at(
            "[[objects]]\nname = \"a\"\nmesh = \"cube\"\nscale = \"big\"\n",
            4,
        );
        error_at(
            "[[objects]]\nname = \"a\"\nmesh = \"cube\"\nposition = [1, 2, inf]\n",
            4,
        );
        error_at("[[objects]]\nname = \"a\"\nmesh = 3\n", 3);
        error_at(
            "[[objects]]\nname = \"a\"\nmesh = \"cube\"\ncast_shadows = 1\n",
            4,
        );
    }

    #[test]
    fn never_panics_on_odd_input() {
        let inputs = [
            "objects = 3",
            "objects = [1, 2]",
            "materials = []",
            "[camera]\nposition = \"up\"",
            "\u{feff}[camera]\nfov = 40",
            "[[objects]]\nname = \"é\"\nmesh = \"ü\"",
            "[materials.\"\"]\nproperties = { \"\" = 1979-05-27 }",
            "[[objects]]\nname = \"\"\nmesh = \"cube\"",
            "\0",
        ];
        for input in inputs {
            let _ = parse(input);
        }
        let message = parse("[[objects]]\nname = \"é\"\nmesh = \"ü\"")
            .unwrap_err()
            .to_string();
        assert!(message.starts_with(&format!("{FILE}:3:8: ")), "{message}");
    }

    #[test]
    fn load_reads_files_and_reports_missing_ones() {
        let dir = std::env::temp_dir().join(format!("penumbra-scene-load-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("a.scene.toml");
        std::fs::write(&path, "[materials.m]\nproperties = { _Map = \"t.png\" }\n").unwrap();
        let scene = Scene::load(&path).unwrap();
        assert_eq!(scene.base_dir(), dir);
        assert_eq!(
            scene.materials[0].properties["_Map"],
            PropertyValue::Texture(TextureRef::File(dir.join("t.png")))
        );
        let missing = Scene::load(&dir.join("missing.scene.toml")).unwrap_err();
        assert!(matches!(missing, SceneError::Io { .. }));
        assert!(missing.to_string().contains("missing.scene.toml"));
        std::fs::remove_dir_all(&dir).unwrap();
    }

    /// The scenes the repository ships must parse, and the models they name must load: this
    /// catches drift between the format and its examples.
    #[test]
    fn repository_example_scenes_parse() {
        let folder = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/scenes");
        let Ok(entries) = std::fs::read_dir(&folder) else {
            return;
        };
        for entry in entries {
            let path = entry.unwrap().path();
            if !path.to_string_lossy().ends_with(".scene.toml") {
                continue;
            }
            let scene = Scene::load(&path).unwrap_or_else(|e| panic!("{e}"));
            scene.validate().unwrap();
            for object in &scene.objects {
                if let MeshRef::Gltf { path, node, mesh } = &object.mesh {
                    let selection = crate::GltfSelection {
                        node: node.clone(),
                        mesh: mesh.clone(),
                    };
                    crate::load_gltf(path, &selection).unwrap_or_else(|e| panic!("{e}"));
                }
            }
        }
    }

    /// The complete example in docs/scene-format.md must parse, so the documentation cannot
    /// drift from the parser.
    #[test]
    fn documented_example_parses() {
        let doc = std::fs::read_to_string(
            Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/scene-format.md"),
        )
        .unwrap();
        let after = doc
            .split("## A complete example")
            .nth(1)
            .expect("the example section");
        let block = after
            .split("```toml\n")
            .nth(1)
            .and_then(|b| b.split("```").next())
            .expect("a toml block");
        let scene = Scene::parse(block, Some(Path::new("docs/example.scene.toml")))
            .unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(scene.objects.len(), 5);
        assert_eq!(scene.materials.len(), 3);
        assert_eq!(scene.lights.len(), 2);
        let ball = &scene.objects[1];
        let expected = Mat4::from_translation(Vec3::new(0.0, 0.5, 0.0));
        assert!(ball.transform().abs_diff_eq(expected, 1e-6));
    }
}
