//! Material property layout: where each property lives in the material's uniform buffer and
//! bind group, and the WGSL declarations shaders see for them.

use crate::asset::{PropertyKind, ShaderAsset};

/// A uniform property's place in the material uniform buffer.
#[derive(Debug, Clone, PartialEq)]
pub struct UniformField {
    /// Property reference.
    pub reference: String,
    /// Byte offset (WGSL uniform layout rules).
    pub offset: u32,
    /// Number of f32 components (1 to 4).
    pub components: u32,
}

/// A texture property's bindings.
#[derive(Debug, Clone, PartialEq)]
pub struct TextureBinding {
    /// Property reference (`_ColorMap`); the WGSL texture has this name.
    pub reference: String,
    /// Binding of the `texture_2d<f32>` in group 2.
    pub texture_binding: u32,
    /// Binding of its own sampler, named as Unity's `sampler_ColorMap` for `_ColorMap`
    /// (`sampler` + reference), linear filtering with repeat wrap.
    pub sampler_binding: u32,
    /// Byte offset of its `vec4` `<reference>_ST` (Unity's tiling xy, offset zw) in the
    /// uniform block.
    pub st_offset: u32,
    /// Byte offset of its `vec4` `<reference>_TexelSize` (1 / width, 1 / height, width,
    /// height of the bound texture; the renderer writes it).
    pub texel_size_offset: u32,
    /// A cubemap (`texture_cube<f32>`, a face's size in `_TexelSize`) rather than a 2D texture.
    pub cube: bool,
}

/// The bind group 2 layout for a shader's properties.
///
/// Binding 0 is always the uniform buffer (a padding member keeps it valid when a shader has no
/// value properties), so every material has the same first binding whatever its properties.
#[derive(Debug, Clone, PartialEq)]
pub struct MaterialLayout {
    /// Size of the uniform buffer at binding 0 (at least 16, a multiple of 16).
    pub uniform_size: u32,
    /// Uniform properties (floats, colours, vectors).
    pub fields: Vec<UniformField>,
    /// Texture properties, each with its sampler.
    pub textures: Vec<TextureBinding>,
    /// Sampler properties: (reference, binding).
    pub samplers: Vec<(String, u32)>,
}

/// Name of the padding member of an otherwise empty `MaterialProperties`.
pub const PADDING_MEMBER: &str = "_penumbra_unused";

/// WGSL uniform-layout (alignment, size) in bytes of a value property, `None` for
/// textures and samplers. Colours are `vec4<f32>`.
fn value_layout(kind: &PropertyKind) -> Option<(u32, u32, u32)> {
    // (components, align, size)
    match kind {
        PropertyKind::Float { .. } => Some((1, 4, 4)),
        PropertyKind::Color { .. } => Some((4, 16, 16)),
        PropertyKind::Vector { components: 2, .. } => Some((2, 8, 8)),
        PropertyKind::Vector { components: 3, .. } => Some((3, 16, 12)),
        PropertyKind::Vector { .. } => Some((4, 16, 16)),
        PropertyKind::Texture2D { .. }
        | PropertyKind::Cubemap { .. }
        | PropertyKind::Sampler { .. } => None,
    }
}

fn wgsl_type(components: u32) -> &'static str {
    match components {
        1 => "f32",
        2 => "vec2<f32>",
        3 => "vec3<f32>",
        _ => "vec4<f32>",
    }
}

fn round_up(value: u32, align: u32) -> u32 {
    value.div_ceil(align) * align
}

impl MaterialLayout {
    /// Computes the layout of an asset's properties: binding 0 is a uniform struct
    /// `MaterialProperties` with the value properties in declaration order; then each texture
    /// and its sampler; then sampler properties.
    ///
    /// Offsets follow WGSL's uniform address-space rules: `f32` aligns to 4, `vec2` to 8, `vec3`
    /// to 16 (size 12, so a following `f32` packs into its last 4 bytes), `vec4` and colours to
    /// 16. Each texture then adds two `vec4` members, Unity's `<reference>_ST` and
    /// `<reference>_TexelSize`, in texture order. The size is rounded up to a multiple of 16
    /// and is at least 16.
    pub fn of(asset: &ShaderAsset) -> MaterialLayout {
        let mut fields = Vec::new();
        let mut cursor = 0u32;
        for property in &asset.properties {
            if let Some((components, align, size)) = value_layout(&property.kind) {
                let offset = round_up(cursor, align);
                fields.push(UniformField {
                    reference: property.reference.clone(),
                    offset,
                    components,
                });
                cursor = offset + size;
            }
        }

        let mut binding = 1;
        let mut textures = Vec::new();
        for property in &asset.properties {
            if property.kind.is_texture() {
                let st_offset = round_up(cursor, 16);
                let texel_size_offset = st_offset + 16;
                cursor = texel_size_offset + 16;
                for (suffix, offset) in [("_ST", st_offset), ("_TexelSize", texel_size_offset)] {
                    fields.push(UniformField {
                        reference: format!("{}{suffix}", property.reference),
                        offset,
                        components: 4,
                    });
                }
                textures.push(TextureBinding {
                    reference: property.reference.clone(),
                    texture_binding: binding,
                    sampler_binding: binding + 1,
                    st_offset,
                    texel_size_offset,
                    cube: matches!(property.kind, PropertyKind::Cubemap { .. }),
                });
                binding += 2;
            }
        }
        let uniform_size = round_up(cursor, 16).max(16);
        let mut samplers = Vec::new();
        for property in &asset.properties {
            if let PropertyKind::Sampler { .. } = property.kind {
                samplers.push((property.reference.clone(), binding));
                binding += 1;
            }
        }
        MaterialLayout {
            uniform_size,
            fields,
            textures,
            samplers,
        }
    }

    /// The names a texture property `reference` generates beside itself: its sampler,
    /// `<reference>_ST` and `<reference>_TexelSize` (Unity's names). No property may take one.
    pub fn generated_names(reference: &str) -> [String; 3] {
        [
            Self::texture_sampler_name(reference),
            format!("{reference}_ST"),
            format!("{reference}_TexelSize"),
        ]
    }

    /// Writes Unity's `_TexelSize` (1 / w, 1 / h, w, h) of texture `reference`, bound at size
    /// `width` x `height`, into a uniform block laid out by this layout. Other textures and
    /// blocks shorter than the layout are left alone.
    pub fn write_texel_size(&self, bytes: &mut [u8], reference: &str, width: u32, height: u32) {
        let Some(t) = self.textures.iter().find(|t| t.reference == reference) else {
            return;
        };
        let (w, h) = (width.max(1) as f32, height.max(1) as f32);
        let start = t.texel_size_offset as usize;
        for (i, v) in [1.0 / w, 1.0 / h, w, h].iter().enumerate() {
            if let Some(slot) = bytes.get_mut(start + 4 * i..start + 4 * i + 4) {
                slot.copy_from_slice(&v.to_le_bytes());
            }
        }
    }

    /// The sampler name a texture property gets: `sampler` + reference, as Unity's
    /// `sampler_ColorMap` for `_ColorMap`.
    pub fn texture_sampler_name(reference: &str) -> String {
        format!("sampler{reference}")
    }

    /// The WGSL declarations for this layout: `struct MaterialProperties {..}`,
    /// `@group(2) @binding(0) var<uniform> material: MaterialProperties;`, the textures and samplers.
    ///
    /// The last member carries an `@size` so the struct is exactly `uniform_size` bytes (the
    /// renderer uses that as the binding's minimum size). Shaders read values as
    /// `material._ColorTint`, textures and samplers by their reference (`_ColorMap`,
    /// `sampler_ColorMap`).
    pub fn wgsl(&self, asset: &ShaderAsset) -> String {
        use std::fmt::Write as _;
        let mut out = String::new();
        let _ = writeln!(
            out,
            "// Material properties of shader `{}` (generated by penumbra-shader: group 2).",
            asset.name.replace(['\n', '\r'], " ")
        );
        out.push_str("struct MaterialProperties {\n");
        if self.fields.is_empty() {
            let _ = writeln!(out, "    {PADDING_MEMBER}: vec4<f32>,");
        }
        for (i, field) in self.fields.iter().enumerate() {
            let size_attribute = if i + 1 == self.fields.len() {
                format!("@size({}) ", self.uniform_size - field.offset)
            } else {
                String::new()
            };
            let _ = writeln!(
                out,
                "    {size_attribute}{}: {},",
                field.reference,
                wgsl_type(field.components)
            );
        }
        out.push_str("}\n");
        out.push_str("@group(2) @binding(0) var<uniform> material: MaterialProperties;\n");
        for t in &self.textures {
            let _ = writeln!(
                out,
                "@group(2) @binding({}) var {}: {};",
                t.texture_binding,
                t.reference,
                if t.cube {
                    "texture_cube<f32>"
                } else {
                    "texture_2d<f32>"
                }
            );
            let _ = writeln!(
                out,
                "@group(2) @binding({}) var {}: sampler;",
                t.sampler_binding,
                Self::texture_sampler_name(&t.reference)
            );
        }
        for (reference, binding) in &self.samplers {
            let _ = writeln!(
                out,
                "@group(2) @binding({binding}) var {reference}: sampler;"
            );
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::asset::{PropertyDesc, SamplerFilter, SamplerWrap, TextureDefault};

    fn property(reference: &str, kind: PropertyKind) -> PropertyDesc {
        PropertyDesc {
            display_name: reference.trim_start_matches('_').into(),
            reference: reference.into(),
            kind,
        }
    }

    fn float() -> PropertyKind {
        PropertyKind::Float {
            default: 0.0,
            range: None,
            slider: false,
        }
    }

    fn color() -> PropertyKind {
        PropertyKind::Color {
            hdr: false,
            default: [1.0; 4],
        }
    }

    fn vector(components: u8) -> PropertyKind {
        PropertyKind::Vector {
            components,
            default: [0.0; 4],
        }
    }

    fn asset(properties: Vec<PropertyDesc>) -> ShaderAsset {
        ShaderAsset {
            name: "Test".into(),
            source: None,
            properties,
            passes: vec![],
            queue: Default::default(),
        }
    }

    /// Our offsets against naga's own layout of the generated WGSL.
    fn check_against_naga(asset: &ShaderAsset) {
        let layout = MaterialLayout::of(asset);
        let wgsl = layout.wgsl(asset);
        let module = naga::front::wgsl::parse_str(&wgsl)
            .unwrap_or_else(|e| panic!("{}\n{wgsl}", e.emit_to_string(&wgsl)));
        let info = naga::valid::Validator::new(
            naga::valid::ValidationFlags::all(),
            naga::valid::Capabilities::default(),
        )
        .validate(&module);
        assert!(info.is_ok(), "{info:?}\n{wgsl}");
        let (_, ty) = module
            .types
            .iter()
            .find(|(_, t)| t.name.as_deref() == Some("MaterialProperties"))
            .unwrap();
        let naga::TypeInner::Struct { members, span } = &ty.inner else {
            panic!()
        };
        assert_eq!(*span, layout.uniform_size, "{wgsl}");
        if layout.fields.is_empty() {
            assert_eq!(members[0].name.as_deref(), Some(PADDING_MEMBER));
        } else {
            let offsets: Vec<u32> = members.iter().map(|m| m.offset).collect();
            let ours: Vec<u32> = layout.fields.iter().map(|f| f.offset).collect();
            assert_eq!(offsets, ours, "{wgsl}");
        }
    }

    #[test]
    fn float_color_vec2_float() {
        let a = asset(vec![
            property("_A", float()),
            property("_B", color()),
            property("_C", vector(2)),
            property("_D", float()),
        ]);
        let layout = MaterialLayout::of(&a);
        let offsets: Vec<u32> = layout.fields.iter().map(|f| f.offset).collect();
        assert_eq!(offsets, [0, 16, 32, 40]);
        assert_eq!(layout.uniform_size, 48);
        assert_eq!(layout.fields[1].components, 4);
        check_against_naga(&a);
    }

    #[test]
    fn vec3_packs_a_following_float() {
        let a = asset(vec![
            property("_A", vector(3)),
            property("_B", float()),
            property("_C", vector(3)),
            property("_D", vector(4)),
        ]);
        let layout = MaterialLayout::of(&a);
        let offsets: Vec<u32> = layout.fields.iter().map(|f| f.offset).collect();
        assert_eq!(offsets, [0, 12, 16, 32]);
        assert_eq!(layout.uniform_size, 48);
        check_against_naga(&a);
        let a = asset(vec![property("_A", float())]);
        assert_eq!(MaterialLayout::of(&a).uniform_size, 16);
        check_against_naga(&a);
    }

    #[test]
    fn textures_then_samplers() {
        let texture = PropertyKind::Texture2D {
            default: TextureDefault::White,
            srgb: true,
            tiling_offset: crate::asset::IDENTITY_TILING_OFFSET,
        };
        let sampler = PropertyKind::Sampler {
            filter: SamplerFilter::Point,
            wrap: SamplerWrap::Clamp,
        };
        let a = asset(vec![
            property("_ColorMap", texture.clone()),
            property("_PointClamp", sampler),
            property("_Tint", color()),
            property("_NormalMap", texture),
        ]);
        let layout = MaterialLayout::of(&a);
        assert_eq!(
            layout.textures[0],
            TextureBinding {
                reference: "_ColorMap".into(),
                texture_binding: 1,
                sampler_binding: 2,
                st_offset: 16,
                texel_size_offset: 32,
                cube: false,
            }
        );
        assert_eq!(
            layout.textures[1],
            TextureBinding {
                reference: "_NormalMap".into(),
                texture_binding: 3,
                sampler_binding: 4,
                st_offset: 48,
                texel_size_offset: 64,
                cube: false,
            }
        );
        assert_eq!(layout.samplers, vec![("_PointClamp".to_string(), 5)]);
        // _Tint, then each texture's _ST and _TexelSize (Unity's names).
        let names: Vec<&str> = layout.fields.iter().map(|f| f.reference.as_str()).collect();
        assert_eq!(
            names,
            [
                "_Tint",
                "_ColorMap_ST",
                "_ColorMap_TexelSize",
                "_NormalMap_ST",
                "_NormalMap_TexelSize"
            ]
        );
        assert_eq!(layout.uniform_size, 80);
        let mut bytes = vec![0u8; 80];
        layout.write_texel_size(&mut bytes, "_NormalMap", 4, 2);
        let texel: Vec<f32> = bytes[64..80]
            .chunks(4)
            .map(|c| f32::from_le_bytes(c.try_into().unwrap()))
            .collect();
        assert_eq!(texel, [0.25, 0.5, 4.0, 2.0]);
        let wgsl = layout.wgsl(&a);
        assert!(
            wgsl.contains("@group(2) @binding(1) var _ColorMap: texture_2d<f32>;"),
            "{wgsl}"
        );
        assert!(
            wgsl.contains("@group(2) @binding(2) var sampler_ColorMap: sampler;"),
            "{wgsl}"
        );
        assert!(
            wgsl.contains("@group(2) @binding(5) var _PointClamp: sampler;"),
            "{wgsl}"
        );
        check_against_naga(&a);
    }

    #[test]
    fn no_value_properties_pads() {
        let a = asset(vec![]);
        let layout = MaterialLayout::of(&a);
        assert_eq!(layout.uniform_size, 16);
        assert!(layout.fields.is_empty());
        assert!(layout.wgsl(&a).contains("_penumbra_unused: vec4<f32>"));
        check_against_naga(&a);
    }
}
