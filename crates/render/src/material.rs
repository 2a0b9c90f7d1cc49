//! Materials: a shader plus property values plus enabled keywords, and their GPU bind groups.

use std::collections::{BTreeMap, BTreeSet};
use std::path::PathBuf;
use std::sync::Arc;

use penumbra_scene::{ImageData, MaterialDesc, PropertyValue, TextureRef};
use penumbra_shader::{MaterialLayout, PropertyKind, ShaderAsset, TextureDefault};

use crate::error::RenderError;
use crate::texture::{DefaultTexture, TextureCache};

/// Keywords the pipeline sets from the scene; materials cannot set them.
pub const PIPELINE_KEYWORDS: [&str; 3] = [
    "_MAIN_LIGHT_SHADOWS",
    "_MAIN_LIGHT_SHADOWS_CASCADE",
    "_SHADOWS_SOFT",
];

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
}

impl Material {
    /// A material with the shader's defaults.
    pub fn new(name: &str, shader: Arc<ShaderAsset>) -> Material {
        Material {
            name: name.to_string(),
            shader,
            values: BTreeMap::new(),
            keywords: BTreeSet::new(),
        }
    }

    /// Builds a material from a scene description, starting from the shader's default keywords
    /// (a graph's keywords whose default is on); errors name the scene file and material.
    pub fn from_desc(
        desc: &MaterialDesc,
        shader: Arc<ShaderAsset>,
        default_keywords: &[String],
        scene_file: &str,
    ) -> Result<Material, RenderError> {
        let mut material = Material::new(&desc.name, shader);
        material.keywords.extend(default_keywords.iter().cloned());
        let place = |message: String| {
            RenderError::Invalid(format!(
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

    /// Sets a property from a scene value, checking its name and type.
    pub fn set_from_scene(&mut self, reference: &str, value: &PropertyValue) -> Result<(), String> {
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
        if self.shader.property(reference).is_none() {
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

    /// Enables a keyword the shader declares.
    pub fn enable_keyword(&mut self, keyword: &str) -> Result<(), String> {
        self.check_keyword(keyword)?;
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

    /// A property's value, or its default.
    pub fn value(&self, reference: &str) -> Option<MaterialValue> {
        if let Some(v) = self.values.get(reference) {
            return Some(v.clone());
        }
        let property = self.shader.property(reference)?;
        Some(match &property.kind {
            PropertyKind::Float { default, .. } => MaterialValue::Float(*default),
            PropertyKind::Color { default, .. } | PropertyKind::Vector { default, .. } => {
                MaterialValue::Vector(*default)
            }
            PropertyKind::Texture2D { default, .. } => MaterialValue::Texture(match default {
                TextureDefault::White => TextureSource::Default(DefaultTexture::White),
                TextureDefault::Black => TextureSource::Default(DefaultTexture::Black),
                TextureDefault::Grey => TextureSource::Default(DefaultTexture::Grey),
                TextureDefault::Bump => TextureSource::Default(DefaultTexture::Bump),
                TextureDefault::File(path) => TextureSource::File(path.clone()),
            }),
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
        PropertyKind::Sampler { .. } => {
            "set in the shader file; a scene cannot override a sampler state".into()
        }
    }
}

/// A material's GPU side: its uniform buffer and bind group (group 2).
pub struct GpuMaterial {
    /// The bind group.
    pub bind_group: wgpu::BindGroup,
    /// The uniform buffer at binding 0.
    pub uniform_buffer: wgpu::Buffer,
    /// Names of the bound textures in binding order, for captures.
    pub texture_names: Vec<(String, String)>,
}

/// Bind group layout for a material layout.
pub fn material_bind_group_layout(
    device: &wgpu::Device,
    layout: &MaterialLayout,
) -> wgpu::BindGroupLayout {
    let visibility = wgpu::ShaderStages::VERTEX | wgpu::ShaderStages::FRAGMENT;
    let mut entries = vec![wgpu::BindGroupLayoutEntry {
        binding: 0,
        visibility,
        ty: wgpu::BindingType::Buffer {
            ty: wgpu::BufferBindingType::Uniform,
            has_dynamic_offset: false,
            min_binding_size: wgpu::BufferSize::new(layout.uniform_size as u64),
        },
        count: None,
    }];
    for t in &layout.textures {
        entries.push(wgpu::BindGroupLayoutEntry {
            binding: t.texture_binding,
            visibility,
            ty: wgpu::BindingType::Texture {
                sample_type: wgpu::TextureSampleType::Float { filterable: true },
                view_dimension: wgpu::TextureViewDimension::D2,
                multisampled: false,
            },
            count: None,
        });
        entries.push(wgpu::BindGroupLayoutEntry {
            binding: t.sampler_binding,
            visibility,
            ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
            count: None,
        });
    }
    for (_, binding) in &layout.samplers {
        entries.push(wgpu::BindGroupLayoutEntry {
            binding: *binding,
            visibility,
            ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
            count: None,
        });
    }
    device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some("material layout"),
        entries: &entries,
    })
}

impl GpuMaterial {
    /// Creates the uniform buffer, textures and bind group of a material.
    pub fn new(
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        material: &Material,
        layout: &MaterialLayout,
        bind_group_layout: &wgpu::BindGroupLayout,
        textures: &mut TextureCache,
    ) -> Result<GpuMaterial, RenderError> {
        let mut uniform_bytes = vec![0u8; layout.uniform_size as usize];
        for field in &layout.fields {
            let values: [f32; 4] = match material.value(&field.reference) {
                Some(MaterialValue::Float(v)) => [v, 0.0, 0.0, 0.0],
                Some(MaterialValue::Vector(v)) => v,
                _ => [0.0; 4],
            };
            let bytes: &[u8] = bytemuck::cast_slice(&values[..field.components as usize]);
            let start = field.offset as usize;
            uniform_bytes[start..start + bytes.len()].copy_from_slice(bytes);
        }
        let uniform_buffer = wgpu::util::DeviceExt::create_buffer_init(
            device,
            &wgpu::util::BufferInitDescriptor {
                label: Some(&material.name),
                contents: &uniform_bytes,
                usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            },
        );
        let mut views = Vec::new();
        let mut texture_names = Vec::new();
        for t in &layout.textures {
            let srgb = match material.shader.property(&t.reference).map(|p| &p.kind) {
                Some(PropertyKind::Texture2D { srgb, .. }) => *srgb,
                _ => true,
            };
            let (view, name) = match material.value(&t.reference) {
                Some(MaterialValue::Texture(TextureSource::File(path))) => (
                    textures.file(device, queue, &path, srgb)?,
                    path.display().to_string(),
                ),
                Some(MaterialValue::Texture(TextureSource::Image(image))) => (
                    textures.image(device, queue, &image, srgb, &t.reference),
                    format!("{} (embedded)", material.name),
                ),
                Some(MaterialValue::Texture(TextureSource::Default(kind))) => (
                    textures.default_texture(device, queue, kind, srgb),
                    format!("{kind:?}").to_lowercase(),
                ),
                _ => (
                    textures.default_texture(device, queue, DefaultTexture::White, srgb),
                    "white".into(),
                ),
            };
            texture_names.push((t.reference.clone(), name));
            views.push(view);
        }
        let texture_sampler = textures.sampler(
            device,
            penumbra_shader::SamplerFilter::Linear,
            penumbra_shader::SamplerWrap::Repeat,
        );
        let mut property_samplers = Vec::new();
        for (reference, _) in &layout.samplers {
            let (filter, wrap) = match material.shader.property(reference).map(|p| &p.kind) {
                Some(PropertyKind::Sampler { filter, wrap }) => (*filter, *wrap),
                _ => (
                    penumbra_shader::SamplerFilter::Linear,
                    penumbra_shader::SamplerWrap::Repeat,
                ),
            };
            property_samplers.push(textures.sampler(device, filter, wrap));
        }
        let mut entries = vec![wgpu::BindGroupEntry {
            binding: 0,
            resource: uniform_buffer.as_entire_binding(),
        }];
        for (t, view) in layout.textures.iter().zip(&views) {
            entries.push(wgpu::BindGroupEntry {
                binding: t.texture_binding,
                resource: wgpu::BindingResource::TextureView(view),
            });
            entries.push(wgpu::BindGroupEntry {
                binding: t.sampler_binding,
                resource: wgpu::BindingResource::Sampler(&texture_sampler),
            });
        }
        for ((_, binding), sampler) in layout.samplers.iter().zip(&property_samplers) {
            entries.push(wgpu::BindGroupEntry {
                binding: *binding,
                resource: wgpu::BindingResource::Sampler(sampler),
            });
        }
        let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some(&material.name),
            layout: bind_group_layout,
            entries: &entries,
        });
        Ok(GpuMaterial {
            bind_group,
            uniform_buffer,
            texture_names,
        })
    }
}
