//! The node library's metadata for the page, generated from the compiler's own node table
//! (`penumbra_graph::nodes::library`) and docs/nodes.md, so the page holds no node list.

use std::collections::HashMap;

use penumbra_graph::nodes::{library, NodeSpec, PortDefault, PortSpec, PortType, Settings};
use penumbra_graph::ValueType;
use serde::Serialize;

/// docs/nodes.md, compiled in so the metadata and the reference cannot drift apart.
const NODES_MD: &str = include_str!("../../../docs/nodes.md");

/// Every node type.
#[derive(Debug, Clone, Serialize)]
pub struct NodeLibrary {
    /// The node types, in the library's order.
    pub nodes: Vec<NodeType>,
    /// The value types and the colour the page draws each with (Unity's port colours).
    pub types: Vec<TypeInfo>,
}

/// A value type.
#[derive(Debug, Clone, Serialize)]
pub struct TypeInfo {
    /// The name in files (`vector3`).
    pub name: &'static str,
    /// Unity's port colour, as CSS.
    pub color: &'static str,
}

/// One node type.
#[derive(Debug, Clone, Serialize)]
pub struct NodeType {
    /// The name in files (`FresnelEffect`).
    pub name: &'static str,
    /// Unity's menu name (`Fresnel Effect`).
    pub unity_name: String,
    /// Menu category.
    pub category: &'static str,
    /// Input ports with their defaults, for the node's default settings.
    pub inputs: Vec<PortInfo>,
    /// Output ports.
    pub outputs: Vec<PortInfo>,
    /// The settings the node accepts.
    pub settings: Vec<SettingInfo>,
    /// Built by the compiler from the graph (Property, Keyword, CustomFunction, SubGraph): its
    /// ports depend on the blackboard or a file.
    pub special: bool,
    /// Its section of docs/nodes.md.
    pub docs: String,
}

/// A port.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct PortInfo {
    /// Unity's port name.
    pub name: String,
    /// `float`, `vector2`, ..., or `dynamic` (a dynamic vector), `dynamic_matrix`, `any`.
    #[serde(rename = "type")]
    pub ty: String,
    /// The constant used when unconnected (inputs).
    pub default: Option<serde_json::Value>,
    /// The mesh or camera value used when unconnected (`UV0`, `World Space Normal`).
    pub binding: Option<&'static str>,
    /// Whether the input must be connected.
    pub required: bool,
}

/// A setting.
#[derive(Debug, Clone, Serialize)]
pub struct SettingInfo {
    /// The JSON field.
    pub name: &'static str,
    /// `choice`, `boolean`, `string` or `value` (a constant such as a colour or matrix).
    pub kind: &'static str,
    /// The allowed values of a `choice`.
    pub choices: Vec<String>,
}

fn type_name(t: &PortType) -> String {
    match t {
        PortType::Fixed(v) => v.name().to_string(),
        // Append's output: a vector whose width the inputs decide, as a dynamic port shows.
        PortType::Dynamic | PortType::Appended => "dynamic".into(),
        PortType::DynamicMatrix => "dynamic_matrix".into(),
        PortType::Any => "any".into(),
    }
}

/// A port of a node spec.
pub fn port_info(p: &PortSpec) -> PortInfo {
    let (default, binding, required) = match &p.default {
        PortDefault::Value(v) => (Some(v.to_json()), None, false),
        PortDefault::Binding(b) => (None, Some(b.name()), false),
        PortDefault::Required => (None, None, true),
        PortDefault::TextureSampler => (None, Some("the texture's sampler"), false),
    };
    PortInfo {
        name: p.name.clone(),
        ty: type_name(&p.ty),
        default,
        binding,
        required,
    }
}

/// `FresnelEffect` to `Fresnel Effect`, `SampleTexture2DLOD` to `Sample Texture 2D LOD`.
pub fn unity_name(name: &str) -> String {
    let chars: Vec<char> = name.chars().collect();
    let mut out = String::new();
    for (i, &c) in chars.iter().enumerate() {
        if i > 0 {
            let prev = chars[i - 1];
            let next_lower = chars.get(i + 1).is_some_and(|n| n.is_lowercase());
            let digit_after_x = prev == 'x' && i >= 2 && chars[i - 2].is_ascii_digit();
            // "2D" and "3D" stay one word: `SampleTexture2DLOD` is `Sample Texture 2D LOD`.
            let after_nd = prev == 'D' && i >= 2 && chars[i - 2].is_ascii_digit();
            let space = (c.is_uppercase()
                && (prev.is_lowercase() || after_nd || (prev.is_uppercase() && next_lower)))
                || (c.is_ascii_digit() && prev.is_alphabetic() && !digit_after_x);
            if space {
                out.push(' ');
            }
        }
        out.push(c);
    }
    out
}

/// What kind of value a setting takes, found by asking the node's own builder: a value no
/// setting accepts makes `Settings::choice` list its options and `Settings::boolean` say so.
fn probe_setting(
    build: fn(&Settings<'_>) -> Result<NodeSpec, String>,
    key: &'static str,
) -> SettingInfo {
    let mut map = serde_json::Map::new();
    map.insert(key.into(), serde_json::Value::String("\u{1}".into()));
    let result = build(&Settings::new(&map));
    let (kind, choices) = match result {
        Ok(_) => ("string", Vec::new()),
        Err(e) if e.contains("expected one of") => {
            let list = e.split("expected one of").nth(1).unwrap_or("");
            let list = list.split('.').next().unwrap_or("");
            let choices = list
                .split('`')
                .enumerate()
                .filter(|(i, _)| i % 2 == 1)
                .map(|(_, s)| s.to_string())
                .collect();
            ("choice", choices)
        }
        Err(e) if e.contains("true or false") => ("boolean", Vec::new()),
        Err(e) if e.contains("must be a string") => ("string", Vec::new()),
        Err(_) => ("value", Vec::new()),
    };
    SettingInfo {
        name: key,
        kind,
        choices,
    }
}

/// The sections of docs/nodes.md by node name (`### Vector2 / Vector3 / Vector4` serves all three).
fn docs_by_name() -> HashMap<String, String> {
    let mut out = HashMap::new();
    let mut names: Vec<String> = Vec::new();
    let mut text = String::new();
    let flush = |names: &mut Vec<String>, text: &mut String, out: &mut HashMap<String, String>| {
        for n in names.drain(..) {
            out.insert(n, text.trim().to_string());
        }
        text.clear();
    };
    for line in NODES_MD.lines() {
        if let Some(heading) = line.strip_prefix("### ") {
            flush(&mut names, &mut text, &mut out);
            names = heading.split('/').map(|n| n.trim().to_string()).collect();
        } else if line.starts_with("## ") || line.starts_with("# ") {
            flush(&mut names, &mut text, &mut out);
        } else if !names.is_empty() {
            text.push_str(line);
            text.push('\n');
        }
    }
    flush(&mut names, &mut text, &mut out);
    out
}

const TYPE_COLORS: &[(ValueType, &str)] = &[
    (ValueType::Float, "#84e4e7"),
    (ValueType::Vector2, "#9aef92"),
    (ValueType::Vector3, "#f6ff9a"),
    (ValueType::Vector4, "#fbcbf4"),
    (ValueType::Matrix2, "#8fc1df"),
    (ValueType::Matrix3, "#8fc1df"),
    (ValueType::Matrix4, "#8fc1df"),
    (ValueType::Boolean, "#9481e6"),
    (ValueType::Gradient, "#c8c8c8"),
    (ValueType::Texture2D, "#ff8b8b"),
    (ValueType::Cubemap, "#ff8b8b"),
    (ValueType::Sampler, "#9c9c9c"),
];

/// The node library's metadata.
pub fn node_library() -> NodeLibrary {
    let docs = docs_by_name();
    let empty = serde_json::Map::new();
    let nodes = library()
        .iter()
        .map(|def| {
            let built = (def.build)(&Settings::new(&empty));
            let (inputs, outputs, special) = match &built {
                Ok(spec) => (
                    spec.inputs.iter().map(port_info).collect(),
                    spec.outputs.iter().map(port_info).collect(),
                    false,
                ),
                Err(_) => (Vec::new(), Vec::new(), true),
            };
            let settings = if special {
                def.settings
                    .iter()
                    .map(|&name| SettingInfo {
                        name,
                        kind: "string",
                        choices: Vec::new(),
                    })
                    .collect()
            } else {
                def.settings
                    .iter()
                    .map(|&s| probe_setting(def.build, s))
                    .collect()
            };
            NodeType {
                name: def.name,
                unity_name: unity_name(def.name),
                category: def.category.name(),
                inputs,
                outputs,
                settings,
                special,
                docs: docs.get(def.name).cloned().unwrap_or_default(),
            }
        })
        .collect();
    NodeLibrary {
        nodes,
        types: TYPE_COLORS
            .iter()
            .map(|(t, c)| TypeInfo {
                name: t.name(),
                color: c,
            })
            .collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unity_names() {
        assert_eq!(unity_name("FresnelEffect"), "Fresnel Effect");
        assert_eq!(unity_name("SampleTexture2DLOD"), "Sample Texture 2D LOD");
        assert_eq!(unity_name("Vector3"), "Vector 3");
        assert_eq!(unity_name("Matrix3x3"), "Matrix 3x3");
        assert_eq!(unity_name("UV"), "UV");
    }
}
