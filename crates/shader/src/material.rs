//! Materials, the CPU half: a shader plus property values plus enabled keywords. The renderer
//! turns one into a uniform buffer and bind group; nothing here needs a GPU.

use std::collections::{BTreeMap, BTreeSet};
use std::path::PathBuf;
use std::sync::Arc;

use penumbra_scene::{ImageData, MaterialDesc, PropertyValue, TextureRef};

use crate::asset::{PropertyKind, RenderQueue, ShaderAsset, TextureDefault};
use crate::error::ShaderError;
use crate::keywords::PIPELINE_KEYWORDS;
use crate::layout::MaterialLayout;

/// Unity's built-in default textures.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum DefaultTexture {
    /// (1, 1, 1, 1).
    White,
    /// (0, 0, 0, 0), as Unity's "black".
    Black,
    /// sRGB (0.5, 0.5, 0.5, 0.5), as Unity's "grey".
    Grey,
    /// Flat tangent-space normal, exactly (0.5, 0.5, 1, 1): a half-float texture, always linear
    /// (8-bit 128 / 255 would tilt the unpacked normal by 0.32 degrees).
    Bump,
}

impl DefaultTexture {
    /// Parses `white`, `black`, `grey`/`gray`, `bump`.
    pub fn from_name(name: &str) -> Option<DefaultTexture> {
        match name {
            "white" => Some(DefaultTexture::White),
            "black" => Some(DefaultTexture::Black),
            "grey" | "gray" => Some(DefaultTexture::Grey),
            "bump" => Some(DefaultTexture::Bump),
            _ => None,
        }
    }
}

/// A material property value.
#[derive(Debug, Clone, PartialEq)]
pub enum MaterialValue {
    /// A float.
    Float(f32),
    /// A colour or vector (unused components 0; colours given as RGB get alpha 1).
    Vector([f32; 4]),
    /// A texture.
    Texture(TextureSource),
}

/// Where a texture value comes from.
#[derive(Debug, Clone, PartialEq)]
pub enum TextureSource {
    /// One of Unity's default textures.
    Default(DefaultTexture),
    /// An image file.
    File(PathBuf),
    /// An image in memory (from a glTF file).
    Image(Arc<ImageData>),
    /// A cubemap's six face images (+X, -X, +Y, -Y, +Z, -Z); `File` is an equirectangular
    /// image for a cubemap.
    Faces(Box<[PathBuf; 6]>),
}

/// A shader plus property values and enabled keywords.
#[derive(Debug, Clone)]
pub struct Material {
    /// Name (scene material name, or the glTF material's).
    pub name: String,
    /// The shader.
    pub shader: Arc<ShaderAsset>,
    values: BTreeMap<String, MaterialValue>,
    keywords: BTreeSet<String>,
    queue: Option<RenderQueue>,
}

impl Material {
    /// A material with the shader's defaults.
    pub fn new(name: &str, shader: Arc<ShaderAsset>) -> Material {
        Material {
            name: name.to_string(),
            shader,
            values: BTreeMap::new(),
            keywords: BTreeSet::new(),
            queue: None,
        }
    }

    /// The queue the material's draws go in: its Render Queue override, else its shader's.
    pub fn queue(&self) -> RenderQueue {
        self.queue.unwrap_or(self.shader.queue)
    }

    /// Overrides the shader's queue (Unity's material Render Queue); `None` restores it.
    pub fn set_queue(&mut self, queue: Option<RenderQueue>) {
        self.queue = queue;
    }

    /// Builds a material from a scene description, starting from the shader's default keywords
    /// (a graph's keywords whose default is on); errors name the scene file and material.
    pub fn from_desc(
        desc: &MaterialDesc,
        shader: Arc<ShaderAsset>,
        default_keywords: &[String],
        scene_file: &str,
    ) -> Result<Material, ShaderError> {
        let mut material = Material::new(&desc.name, shader);
        material.keywords.extend(default_keywords.iter().cloned());
        let place = |message: String| {
            ShaderError::Scene(format!(
                "{scene_file}:{}: material `{}`: {message}",
                desc.line, desc.name
            ))
        };
        for (reference, value) in &desc.properties {
            material.set_from_scene(reference, value).map_err(place)?;
        }
        for keyword in &desc.keywords {
            material.enable_keyword(keyword).map_err(place)?;
        }
        for keyword in &desc.disabled_keywords {
            material.disable_keyword(keyword).map_err(place)?;
        }
        if let Some(queue) = &desc.render_queue {
            let queue = RenderQueue::parse(queue)
                .map_err(|message| place(format!("render_queue: {message}")))?;
            material.queue = Some(queue);
        }
        Ok(material)
    }

    fn valid_property_names(&self) -> String {
        self.shader
            .properties
            .iter()
            .map(|p| p.reference.as_str())
            .collect::<Vec<_>>()
            .join(", ")
    }

    /// The texture property whose Unity `_ST` (tiling, offset) `reference` names
    /// (`_ColorMap_ST` for `_ColorMap`), with its default.
    fn tiling_offset_of(&self, reference: &str) -> Option<[f32; 4]> {
        let texture = reference.strip_suffix("_ST")?;
        match self.shader.property(texture).map(|p| &p.kind) {
            Some(PropertyKind::Texture2D { tiling_offset, .. }) => Some(*tiling_offset),
            _ => None,
        }
    }

    /// Sets a property from a scene value, checking its name and type. `<texture>_ST` sets a
    /// texture property's tiling (x, y) and offset (z, w), as Unity's material does.
    pub fn set_from_scene(&mut self, reference: &str, value: &PropertyValue) -> Result<(), String> {
        if self.tiling_offset_of(reference).is_some() {
            return match value {
                PropertyValue::Vector(v) if v.len() == 4 => {
                    self.values.insert(
                        reference.to_string(),
                        MaterialValue::Vector([v[0], v[1], v[2], v[3]]),
                    );
                    Ok(())
                }
                _ => Err(format!(
                    "`{reference}` is the tiling and offset of texture `{}`, so its value must be 4 numbers: [tiling x, tiling y, offset x, offset y], e.g. [2.0, 2.0, 0.5, 0.0]",
                    reference.trim_end_matches("_ST")
                )),
            };
        }
        let Some(property) = self.shader.property(reference) else {
            return Err(format!(
                "shader `{}` has no property `{reference}`; its properties are: {}",
                self.shader.name,
                self.valid_property_names()
            ));
        };
        let converted = match (&property.kind, value) {
            (PropertyKind::Float { .. }, PropertyValue::Float(v)) => MaterialValue::Float(*v),
            (PropertyKind::Color { .. }, PropertyValue::Vector(v)) if v.len() == 3 || v.len() == 4 => {
                MaterialValue::Vector([v[0], v[1], v[2], v.get(3).copied().unwrap_or(1.0)])
            }
            (PropertyKind::Color { .. }, PropertyValue::Float(v)) => MaterialValue::Vector([*v, *v, *v, 1.0]),
            (PropertyKind::Vector { components, .. }, PropertyValue::Vector(v)) if v.len() == *components as usize => {
                let mut out = [0.0; 4];
                out[..v.len()].copy_from_slice(v);
                MaterialValue::Vector(out)
            }
            (PropertyKind::Texture2D { .. }, PropertyValue::Texture(t)) => MaterialValue::Texture(match t {
                TextureRef::Default(name) => TextureSource::Default(DefaultTexture::from_name(name).ok_or_else(|| {
                    format!("`{reference}`: unknown default texture `{name}`; use white, black, grey or bump, or a file path")
                })?),
                TextureRef::File(path) => TextureSource::File(path.clone()),
                TextureRef::Faces(_) => {
                    return Err(format!(
                        "`{reference}` is a 2D texture, so give one image path, not a list of six cubemap faces"
                    ))
                }
            }),
            (PropertyKind::Cubemap { .. }, PropertyValue::Texture(t)) => MaterialValue::Texture(match t {
                TextureRef::Default(name) => TextureSource::Default(
                    DefaultTexture::from_name(name)
                        .filter(|d| *d != DefaultTexture::Bump)
                        .ok_or_else(|| {
                            format!("`{reference}`: `{name}` is no default cubemap; use white, black or grey, an equirectangular image or six face images")
                        })?,
                ),
                TextureRef::File(path) => TextureSource::File(path.clone()),
                TextureRef::Faces(paths) => TextureSource::Faces(paths.clone()),
            }),
            (kind, _) => {
                return Err(format!(
                    "property `{reference}` is a {}, so its value must be {}",
                    kind_name(kind),
                    expected_value(kind)
                ))
            }
        };
        self.values.insert(reference.to_string(), converted);
        Ok(())
    }

    /// Sets a property value directly (no type conversion; the value's shape must match).
    pub fn set(&mut self, reference: &str, value: MaterialValue) -> Result<(), String> {
        if self.shader.property(reference).is_none() && self.tiling_offset_of(reference).is_none() {
            return Err(format!(
                "shader `{}` has no property `{reference}`; its properties are: {}",
                self.shader.name,
                self.valid_property_names()
            ));
        }
        self.values.insert(reference.to_string(), value);
        Ok(())
    }

    /// Every keyword any pass of the shader declares.
    pub fn declared_keywords(&self) -> BTreeSet<String> {
        self.shader
            .passes
            .iter()
            .flat_map(|p| p.declared_keywords())
            .collect()
    }

    fn check_keyword(&self, keyword: &str) -> Result<(), String> {
        if PIPELINE_KEYWORDS.contains(&keyword) {
            return Err(format!(
                "keyword `{keyword}` is set by the pipeline from the scene's light and [shadows] settings; remove it from the material"
            ));
        }
        let declared = self.declared_keywords();
        if !declared.contains(keyword) {
            let valid: Vec<&str> = declared
                .iter()
                .map(String::as_str)
                .filter(|k| !PIPELINE_KEYWORDS.contains(k))
                .collect();
            return Err(format!(
                "shader `{}` declares no keyword `{keyword}`; the keywords a material can set are: {}",
                self.shader.name,
                if valid.is_empty() { "(none)".to_string() } else { valid.join(", ") }
            ));
        }
        Ok(())
    }

    /// Enables a keyword the shader declares, disabling the other keywords of every keyword
    /// set that holds it: the entries of a set (an enum keyword's, `[_A, _B]`) are exclusive,
    /// so enabling one entry of an enum keyword switches the material to that entry even when
    /// another entry is its default.
    pub fn enable_keyword(&mut self, keyword: &str) -> Result<(), String> {
        self.check_keyword(keyword)?;
        let siblings: Vec<String> = self
            .shader
            .passes
            .iter()
            .flat_map(|p| p.keyword_sets())
            .filter(|set| set.iter().any(|k| k == keyword))
            .flatten()
            .filter(|k| k.as_str() != keyword)
            .collect();
        for other in siblings {
            self.keywords.remove(&other);
        }
        self.keywords.insert(keyword.to_string());
        Ok(())
    }

    /// Disables a keyword the shader declares.
    pub fn disable_keyword(&mut self, keyword: &str) -> Result<(), String> {
        self.check_keyword(keyword)?;
        self.keywords.remove(keyword);
        Ok(())
    }

    /// The enabled material keywords, sorted.
    pub fn keywords(&self) -> &BTreeSet<String> {
        &self.keywords
    }

    /// A property's value when one was set (not the shader's default).
    pub fn explicit_value(&self, reference: &str) -> Option<MaterialValue> {
        self.values.get(reference).cloned()
    }

    /// A property's value, or its default.
    pub fn value(&self, reference: &str) -> Option<MaterialValue> {
        if let Some(v) = self.values.get(reference) {
            return Some(v.clone());
        }
        if let Some(default) = self.tiling_offset_of(reference) {
            return Some(MaterialValue::Vector(default));
        }
        let property = self.shader.property(reference)?;
        Some(match &property.kind {
            PropertyKind::Float { default, .. } => MaterialValue::Float(*default),
            PropertyKind::Color { default, .. } | PropertyKind::Vector { default, .. } => {
                MaterialValue::Vector(*default)
            }
            PropertyKind::Texture2D { default, .. } | PropertyKind::Cubemap { default } => {
                MaterialValue::Texture(match default {
                    TextureDefault::White => TextureSource::Default(DefaultTexture::White),
                    TextureDefault::Black => TextureSource::Default(DefaultTexture::Black),
                    TextureDefault::Grey => TextureSource::Default(DefaultTexture::Grey),
                    TextureDefault::Bump => TextureSource::Default(DefaultTexture::Bump),
                    TextureDefault::File(path) => TextureSource::File(path.clone()),
                    TextureDefault::Faces(paths) => TextureSource::Faces(paths.clone()),
                })
            }
            PropertyKind::Sampler { .. } => return None,
        })
    }
}

fn kind_name(kind: &PropertyKind) -> &'static str {
    match kind {
        PropertyKind::Color { .. } => "color",
        PropertyKind::Float { .. } => "float",
        PropertyKind::Vector { components: 2, .. } => "vector2",
        PropertyKind::Vector { components: 3, .. } => "vector3",
        PropertyKind::Vector { .. } => "vector4",
        PropertyKind::Texture2D { .. } => "texture2d",
        PropertyKind::Cubemap { .. } => "cubemap",
        PropertyKind::Sampler { .. } => "sampler",
    }
}

fn expected_value(kind: &PropertyKind) -> String {
    match kind {
        PropertyKind::Color { .. } => {
            "3 or 4 numbers, e.g. [1.0, 0.5, 0.2, 1.0] (linear) or { srgb = [..] }".into()
        }
        PropertyKind::Float { .. } => "a number, e.g. 0.5".into(),
        PropertyKind::Vector { components, .. } => format!("{components} numbers"),
        PropertyKind::Texture2D { .. } => {
            "a texture path (relative to the scene file) or white, black, grey, bump".into()
        }
        PropertyKind::Cubemap { .. } => "an equirectangular image path, a list of six face image paths (+X, -X, +Y, -Y, +Z, -Z; relative to the scene file) or white, black, grey".into(),
        PropertyKind::Sampler { .. } => {
            "set in the shader file; a scene cannot override a sampler state".into()
        }
    }
}

impl Material {
    /// The material's uniform block (binding 0 of its group) as bytes, laid out by `layout`:
    /// what the renderer uploads, and rewrites when a value changes. Each texture's
    /// `_TexelSize` is left 0 here: only the renderer knows the bound texture's size
    /// ([`MaterialLayout::write_texel_size`]).
    pub fn uniform_bytes(&self, layout: &MaterialLayout) -> Vec<u8> {
        let mut bytes = vec![0u8; layout.uniform_size as usize];
        for field in &layout.fields {
            let values: [f32; 4] = match self.value(&field.reference) {
                Some(MaterialValue::Float(v)) => [v, 0.0, 0.0, 0.0],
                Some(MaterialValue::Vector(v)) => v,
                _ => [0.0; 4],
            };
            let start = field.offset as usize;
            for (i, v) in values[..field.components as usize].iter().enumerate() {
                bytes[start + 4 * i..start + 4 * i + 4].copy_from_slice(&v.to_le_bytes());
            }
        }
        bytes
    }
}
