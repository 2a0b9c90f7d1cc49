//! Preview compilation with constants as uniforms (as Unity's preview shaders expose
//! `_Node_Port` properties): the unconnected input constants of every node a preview depends
//! on, and the values of its Color, Boolean and Matrix nodes, become fields of the preview material's uniform block instead of WGSL literals, so the
//! shader's text does not depend on their values. Editing a constant is then: [`pack`] the
//! graph's constants, rewrite the material's uniform buffer, re-render; same WGSL, same
//! pipeline.
//!
//! The fields are ordinary material properties of the preview's `ShaderAsset` (appended after
//! the graph's own properties, with the current values as defaults), so any renderer binds
//! them as it binds a material: group 2, binding 0, laid out by
//! `penumbra_shader::MaterialLayout`. A float or vector constant is one property; a boolean is
//! a float (0 or 1) tested with `!= 0.0`; a matrix is one vector property per column
//! (`<reference>_c0`, ...: 16 bytes apart, as WGSL lays out `mat3x3`/`mat4x4` columns).
//!
//! Constants inside sub graphs stay literals: they belong to the sub graph's file, and its own
//! previews make them uniforms.
//!
//! [`pack`]: PreviewConstants::pack

use penumbra_shader::{MaterialLayout, PropertyDesc, PropertyKind, ShaderAsset};

use crate::error::{ErrorKind, GraphError};
use crate::resolve::{ResolvedGraph, Source};
use crate::types::{Value, ValueType};

/// One constant of the preview's uniform block.
#[derive(Debug, Clone, PartialEq)]
pub struct PreviewConstant {
    /// The node id.
    pub node: String,
    /// The input port, or `value` for the value setting of a Color, Boolean, Matrix3x3 or
    /// Matrix4x4 node (its output is that constant).
    pub port: String,
    /// Its type (the port's resolved type).
    pub ty: ValueType,
    /// The material property reference (`_Multiply_B`); a matrix's columns are
    /// `<reference>_c0`, `_c1`, ...
    pub reference: String,
    /// The WGSL variable the generated code holds the value in (`Multiply_B`).
    pub variable: String,
    /// Byte offset in the uniform block (of the first column for a matrix; columns are 16
    /// bytes apart).
    pub offset: u32,
    /// The value the preview was compiled with.
    pub value: Value,
}

/// The layout of a preview's uniform block (the material's group 2, binding 0 buffer): the
/// graph's own value properties at their defaults, then the node constants.
#[derive(Debug, Clone, PartialEq)]
pub struct PreviewConstants {
    /// The node constants, in the order the generated code reads them.
    pub constants: Vec<PreviewConstant>,
    /// The block's size in bytes (`MaterialLayout::uniform_size` of the preview's asset).
    pub uniform_size: u32,
    /// The whole block's layout.
    pub layout: MaterialLayout,
}

/// A constant found while generating code, before it has an offset.
#[derive(Debug, Clone)]
pub(crate) struct FoundConstant {
    pub node: String,
    pub port: String,
    pub variable: String,
    pub reference: String,
    pub value: Value,
}

/// The float as the generated WGSL would spell it (`types::float_literal`): NaN as 0, infinities
/// as the largest finite float, so a packed value and a baked literal are the same bits.
fn as_literal(x: f32) -> f32 {
    if x.is_nan() {
        0.0
    } else if x.is_infinite() {
        f32::MAX.copysign(x)
    } else {
        x
    }
}

/// The property references a constant of type `ty` occupies, and each one's component count.
fn columns(reference: &str, ty: ValueType) -> Vec<(String, u8)> {
    match ty {
        // vector4 fields (zw unused), so that columns are 16 bytes apart as for the others.
        ValueType::Matrix2 => (0..2).map(|c| (format!("{reference}_c{c}"), 4)).collect(),
        ValueType::Matrix3 => (0..3).map(|c| (format!("{reference}_c{c}"), 3)).collect(),
        ValueType::Matrix4 => (0..4).map(|c| (format!("{reference}_c{c}"), 4)).collect(),
        ValueType::Boolean => vec![(reference.to_string(), 1)],
        other => vec![(reference.to_string(), other.width().unwrap_or(1) as u8)],
    }
}

/// The channels of `value` per column (booleans as 0 or 1).
fn column_values(value: &Value) -> Vec<Vec<f32>> {
    value
        .matrix_columns()
        .unwrap_or_else(|| vec![value.channels()])
}

/// The WGSL expression reading constant `reference` of type `ty` from the material block.
pub(crate) fn uniform_expr(reference: &str, ty: ValueType) -> String {
    match ty {
        ValueType::Boolean => format!("(material.{reference} != 0.0)"),
        ValueType::Matrix2 => {
            format!("mat2x2<f32>(material.{reference}_c0.xy, material.{reference}_c1.xy)")
        }
        ValueType::Matrix3 | ValueType::Matrix4 => format!(
            "{}({})",
            ty.wgsl(),
            columns(reference, ty)
                .iter()
                .map(|(r, _)| format!("material.{r}"))
                .collect::<Vec<_>>()
                .join(", ")
        ),
        _ => format!("material.{reference}"),
    }
}

/// A reference for node variable `variable`'s constant that no graph property and no earlier
/// constant (or its matrix columns) uses.
pub(crate) fn unique_reference(
    variable: &str,
    ty: ValueType,
    graph_properties: &[PropertyDesc],
    found: &[FoundConstant],
) -> String {
    let taken = |r: &str| {
        graph_properties.iter().any(|p| p.reference == r)
            || found.iter().any(|f| {
                columns(&f.reference, f.value.ty())
                    .iter()
                    .any(|(c, _)| c == r)
            })
    };
    let mut reference = format!("_{variable}");
    let mut i = 2;
    while columns(&reference, ty).iter().any(|(c, _)| taken(c)) {
        reference = format!("_{variable}_{i}");
        i += 1;
    }
    reference
}

/// Appends the constants to `asset` as properties (current values as defaults) and returns
/// the block's layout.
pub(crate) fn add_properties(
    asset: &mut ShaderAsset,
    found: Vec<FoundConstant>,
) -> PreviewConstants {
    for f in &found {
        let values = column_values(&f.value);
        for ((reference, components), channels) in
            columns(&f.reference, f.value.ty()).into_iter().zip(values)
        {
            let kind = if components == 1 {
                PropertyKind::Float {
                    default: as_literal(channels[0]),
                    range: None,
                    slider: false,
                }
            } else {
                let mut default = [0.0; 4];
                for (d, c) in default.iter_mut().zip(&channels) {
                    *d = as_literal(*c);
                }
                PropertyKind::Vector {
                    components,
                    default,
                }
            };
            asset.properties.push(PropertyDesc {
                display_name: format!("{} {} (preview constant)", f.node, f.port),
                reference,
                kind,
            });
        }
    }
    let layout = MaterialLayout::of(asset);
    // The constants were appended as properties just above: the layout has a field for each.
    #[allow(clippy::expect_used)]
    let constants = found
        .into_iter()
        .map(|f| {
            let offset = layout
                .fields
                .iter()
                .find(|field| field.reference == columns(&f.reference, f.value.ty())[0].0)
                .map(|field| field.offset)
                .expect("every constant is a field of the layout");
            PreviewConstant {
                node: f.node,
                port: f.port,
                ty: f.value.ty(),
                reference: f.reference,
                variable: f.variable,
                offset,
                value: f.value,
            }
        })
        .collect();
    PreviewConstants {
        constants,
        uniform_size: layout.uniform_size,
        layout,
    }
}

impl PreviewConstants {
    /// The block's bytes with the values the preview was compiled with (what a renderer
    /// writes from the asset's property defaults).
    pub fn current_bytes(&self, graph_properties: &[PropertyDesc]) -> Vec<u8> {
        let mut bytes = vec![0u8; self.uniform_size as usize];
        write_properties(&self.layout, graph_properties, &mut bytes);
        for c in &self.constants {
            write_value(&mut bytes, c.offset, &c.value);
        }
        bytes
    }

    /// Packs `graph`'s current constants (and its properties' defaults) into the block's
    /// bytes, ready to write into the preview material's uniform buffer. `graph` is the
    /// previewed graph after an edit that changed only values: an edit that connected,
    /// disconnected or retyped one of the constants needs a new preview compilation, and the
    /// error says which node and port.
    pub fn pack(&self, graph: &ResolvedGraph) -> Result<Vec<u8>, GraphError> {
        let mut bytes = vec![0u8; self.uniform_size as usize];
        write_properties(&self.layout, &graph.properties, &mut bytes);
        for c in &self.constants {
            let stale = |why: &str| {
                GraphError::new(
                    ErrorKind::Invalid,
                    &graph.doc.path,
                    format!(
                        "the preview's constant `{}` ({}) {why}; compile the preview again",
                        c.port, c.ty
                    ),
                )
                .at_node(&c.node)
                .at_port(&c.port)
            };
            let n = graph
                .node(&c.node)
                .ok_or_else(|| stale("belongs to a node the graph no longer has"))?;
            let node = &graph.nodes[n];
            let spec = node
                .spec
                .as_ref()
                .ok_or_else(|| stale("belongs to a node with errors"))?;
            let current = match spec.input(&c.port) {
                Some(port) => match &node.inputs[port] {
                    Source::Constant(v) => *v,
                    _ => return Err(stale("is connected now")),
                },
                None if c.port == "value" => spec
                    .value_setting
                    .ok_or_else(|| stale("is no longer the node's value"))?,
                None => return Err(stale("is no longer an input of the node")),
            };
            if current.ty() != c.ty {
                return Err(stale(&format!("is now a {}", current.ty())));
            }
            write_value(&mut bytes, c.offset, &current);
        }
        Ok(bytes)
    }
}

/// Writes the graph properties' defaults (the fields the constants do not own).
fn write_properties(layout: &MaterialLayout, properties: &[PropertyDesc], bytes: &mut [u8]) {
    for field in &layout.fields {
        // A texture's Unity `_ST` (tiling, offset) default; `_TexelSize` is the renderer's.
        let st = field.reference.strip_suffix("_ST").and_then(|t| {
            properties.iter().find_map(|p| match &p.kind {
                PropertyKind::Texture2D { tiling_offset, .. } if p.reference == t => {
                    Some(*tiling_offset)
                }
                _ => None,
            })
        });
        let Some(p) = properties.iter().find(|p| p.reference == field.reference) else {
            if let Some(values) = st {
                for (i, v) in values.iter().enumerate() {
                    let at = field.offset as usize + 4 * i;
                    bytes[at..at + 4].copy_from_slice(&v.to_le_bytes());
                }
            }
            continue;
        };
        let values: [f32; 4] = match &p.kind {
            PropertyKind::Float { default, .. } => [*default, 0.0, 0.0, 0.0],
            PropertyKind::Color { default, .. } | PropertyKind::Vector { default, .. } => *default,
            _ => continue,
        };
        for (i, v) in values.iter().take(field.components as usize).enumerate() {
            let at = field.offset as usize + 4 * i;
            bytes[at..at + 4].copy_from_slice(&v.to_le_bytes());
        }
    }
}

fn write_value(bytes: &mut [u8], offset: u32, value: &Value) {
    for (c, channels) in column_values(value).iter().enumerate() {
        for (i, x) in channels.iter().enumerate() {
            let at = offset as usize + 16 * c + 4 * i;
            bytes[at..at + 4].copy_from_slice(&as_literal(*x).to_le_bytes());
        }
    }
}
