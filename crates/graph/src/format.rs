//! The `.graph.json` / `.subgraph.json` document (format 1), as written in files. See
//! docs/graph-format.md. Parsing checks the JSON shape (unknown fields are errors, with
//! line:column); meaning is checked by the compiler.

use std::path::{Path, PathBuf};

use serde::Deserialize;

use crate::error::{ErrorKind, GraphError};

/// The newest format this build reads.
pub const FORMAT: u32 = 1;

/// What a graph compiles to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum GraphKind {
    /// The Lit master stack (Blinn-Phong `fragment_blinn_phong`, or URP's PBR `fragment_pbr`
    /// with the `workflow` setting; ForwardLit + ShadowCaster).
    Lit,
    /// The Unlit master stack (Unlit + optional ShadowCaster).
    Unlit,
    /// A sub graph: typed inputs and outputs, used by SubGraph nodes.
    SubGraph,
    /// Unity's Fullscreen target: a BaseColor and Alpha stack drawn over the whole screen by a
    /// Full Screen Pass render feature (one `FullScreen` pass), never on an object.
    FullScreen,
}

impl GraphKind {
    /// The name in files.
    pub fn name(self) -> &'static str {
        match self {
            GraphKind::Lit => "lit",
            GraphKind::Unlit => "unlit",
            GraphKind::SubGraph => "subgraph",
            GraphKind::FullScreen => "fullscreen",
        }
    }
}

/// Graph settings (`settings` in the file).
#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GraphSettings {
    /// `back` (default), `front` or `off`.
    pub cull: Option<String>,
    /// Draw both sides, flipping the normal on back faces (implies `cull: off`).
    pub two_sided: Option<bool>,
    /// Discard fragments whose Alpha is below Alpha Clip Threshold (also in the ShadowCaster).
    pub alpha_clip: Option<bool>,
    /// Emit a ShadowCaster pass (default true for opaque surfaces, false for transparent).
    pub cast_shadows: Option<bool>,
    /// Declare the main-light shadow keywords (default true for lit, false for unlit).
    pub receive_shadows: Option<bool>,
    /// Unity's Surface Type: `opaque` (default) or `transparent` (blended, in the
    /// transparent queue, no depth write by default).
    pub surface: Option<String>,
    /// Unity's Blending Mode of a transparent surface: `alpha` (default), `premultiply`,
    /// `additive` or `multiply`.
    pub blend: Option<String>,
    /// Unity's Preserve Specular Lighting (Lit, alpha and additive blending; default true):
    /// only the diffuse terms fade with alpha, specular highlights stay at full strength.
    pub preserve_specular: Option<bool>,
    /// Unity's Depth Write: `auto` (default: on for opaque, off for transparent), `on`, `off`.
    pub depth_write: Option<String>,
    /// Unity's Fragment Normal Space (lit graphs): `tangent` (default: the `NormalTS` block),
    /// `object` (`NormalOS`) or `world` (`NormalWS`).
    pub fragment_normal_space: Option<String>,
    /// The Lit stack's lighting model: `simple` (default: Blinn-Phong, URP's Simple Lit,
    /// `fragment_blinn_phong`), `metallic` or `specular` (URP's PBR Lit, `fragment_pbr`, with
    /// Unity's Workflow Mode of the same name).
    pub workflow: Option<String>,
    /// Unity's Depth Test, in the `.shader.toml` spelling (`less_equal` default, `less`,
    /// `equal`, `always`, `greater_equal`, `greater`).
    pub depth_test: Option<String>,
}

/// A blackboard property.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawProperty {
    /// Display name.
    pub name: String,
    /// The identifier shaders and materials use.
    pub reference: String,
    /// `color`, `float`, `vector2`, `vector3`, `vector4`, `texture2d`, `sampler`.
    #[serde(rename = "type")]
    pub ty: String,
    /// Default value.
    pub default: Option<serde_json::Value>,
    /// Colour: values above 1 allowed.
    pub hdr: Option<bool>,
    /// Float: `default` or `slider`.
    pub mode: Option<String>,
    /// Float range minimum.
    pub min: Option<f32>,
    /// Float range maximum.
    pub max: Option<f32>,
    /// Texture: sRGB-decode (default true, false for `bump`).
    pub srgb: Option<bool>,
    /// Texture: Unity's material Tiling, `[x, y]` (`[1, 1]`): the xy of `<reference>_ST`.
    pub tiling: Option<[f32; 2]>,
    /// Texture: Unity's material Offset, `[x, y]` (`[0, 0]`): the zw of `<reference>_ST`.
    pub offset: Option<[f32; 2]>,
    /// Sampler filter: `point` or `linear`.
    pub filter: Option<String>,
    /// Sampler wrap: `repeat`, `clamp` or `mirror`.
    pub wrap: Option<String>,
}

/// A blackboard keyword.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawKeyword {
    /// Display name.
    pub name: String,
    /// The keyword (`FRESNEL_ON`).
    pub reference: String,
    /// `boolean` or `enum`.
    #[serde(rename = "type")]
    pub ty: String,
    /// `shader_feature` (default), `multi_compile` or `predefined`.
    pub definition: Option<String>,
    /// What materials start with: a boolean keyword's `true` / `false`; an enum keyword's
    /// entry (its name, its reference suffix or its 0-based index; default the first).
    pub default: Option<serde_json::Value>,
    /// An enum keyword's entries (1 to 8), each a display name and a reference suffix: entry
    /// `{"name": "Low", "reference": "LOW"}` of keyword `QUALITY` is the keyword `QUALITY_LOW`,
    /// as Unity's `_KEYWORD_ENTRY`.
    pub entries: Option<Vec<RawKeywordEntry>>,
    /// `local` or `global` (informational; every keyword is per material here).
    pub scope: Option<String>,
    /// `all` (default) or `fragment` (a multi_compile keyword then becomes
    /// multi_compile_fragment).
    pub stage: Option<String>,
}

/// An enum keyword's entry.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawKeywordEntry {
    /// Display name (the Keyword node's input port).
    pub name: String,
    /// Reference suffix: the entry's keyword is `KEYWORD_SUFFIX`.
    pub reference: String,
}

/// A sub graph's Dropdown property: a compile-time choice made on each SubGraph node that uses
/// the sub graph (Unity's Sub Graph Dropdown).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawDropdown {
    /// Name: the Dropdown node's `dropdown` setting and the key in a SubGraph node's
    /// `dropdowns` setting.
    pub name: String,
    /// The options (at least one), each an input port of the Dropdown node.
    pub entries: Vec<String>,
    /// The option a SubGraph node that does not choose gets (default the first).
    pub default: Option<String>,
}

/// A typed sub-graph input.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawSubInput {
    /// Port name on the SubGraph node.
    pub name: String,
    /// Its type.
    #[serde(rename = "type")]
    pub ty: String,
    /// Value when the SubGraph node's port is unconnected.
    pub default: Option<serde_json::Value>,
}

/// A typed sub-graph output.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawSubOutput {
    /// Port name on the SubGraph node.
    pub name: String,
    /// Its type.
    #[serde(rename = "type")]
    pub ty: String,
    /// The edge source (`node.Port`).
    pub from: Option<String>,
    /// A constant, when there is no `from`.
    pub value: Option<serde_json::Value>,
}

/// A node as written: `id`, `type`, constant `inputs`, and its settings as plain fields.
#[derive(Debug, Clone, PartialEq, Deserialize)]
pub struct RawNode {
    /// Unique id within the graph.
    pub id: String,
    /// Node type (`Multiply`).
    #[serde(rename = "type")]
    pub ty: String,
    /// Constant values of unconnected input ports.
    #[serde(default)]
    pub inputs: serde_json::Map<String, serde_json::Value>,
    /// Every other field: the node's settings.
    #[serde(flatten)]
    pub settings: serde_json::Map<String, serde_json::Value>,
}

/// An edge `{"from": "node.Port", "to": "node.Port"}`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawEdge {
    /// Source output.
    pub from: String,
    /// Destination input.
    pub to: String,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawGraph {
    format: u32,
    kind: String,
    name: Option<String>,
    #[serde(default)]
    settings: GraphSettings,
    #[serde(default)]
    properties: Vec<RawProperty>,
    #[serde(default)]
    keywords: Vec<RawKeyword>,
    #[serde(default)]
    dropdowns: Vec<RawDropdown>,
    #[serde(default)]
    inputs: Vec<RawSubInput>,
    #[serde(default)]
    nodes: Vec<RawNode>,
    #[serde(default)]
    edges: Vec<RawEdge>,
    #[serde(default)]
    outputs: serde_json::Value,
    /// Layout, groups and notes: kept apart, ignored by the compiler.
    #[serde(default)]
    #[allow(dead_code)]
    editor: serde_json::Value,
}

/// A master-stack slot's source: an edge or a constant.
#[derive(Debug, Clone, PartialEq)]
pub enum OutputValue {
    /// `"node.Port"`.
    Edge(String),
    /// A constant.
    Constant(serde_json::Value),
}

/// A parsed graph document.
#[derive(Debug, Clone, PartialEq)]
pub struct GraphDocument {
    /// The file (errors name it; relative paths inside resolve against its folder).
    pub path: PathBuf,
    /// The text (for locating errors).
    pub text: String,
    /// lit, unlit or subgraph.
    pub kind: GraphKind,
    /// `name`, else the file name without `.graph.json` / `.subgraph.json`.
    pub name: String,
    /// Settings.
    pub settings: GraphSettings,
    /// Properties.
    pub properties: Vec<RawProperty>,
    /// Keywords.
    pub keywords: Vec<RawKeyword>,
    /// Sub-graph Dropdown properties.
    pub dropdowns: Vec<RawDropdown>,
    /// Sub-graph inputs.
    pub inputs: Vec<RawSubInput>,
    /// Nodes.
    pub nodes: Vec<RawNode>,
    /// Edges.
    pub edges: Vec<RawEdge>,
    /// Master-stack slots (lit/unlit): slot name and source, in file order.
    pub outputs: Vec<(String, OutputValue)>,
    /// Sub-graph outputs.
    pub sub_outputs: Vec<RawSubOutput>,
}

/// The display name a graph file gets without a `name`.
pub fn default_name(path: &Path) -> String {
    let file = path
        .file_name()
        .and_then(|f| f.to_str())
        .unwrap_or("graph")
        .to_string();
    for suffix in [".graph.json", ".subgraph.json", ".json"] {
        if let Some(stem) = file.strip_suffix(suffix) {
            return stem.to_string();
        }
    }
    file
}

/// serde_json's message without its trailing " at line L column C".
fn strip_position(message: &str) -> &str {
    match message.rfind(" at line ") {
        Some(at) => &message[..at],
        None => message,
    }
}

/// The largest graph file the parser reads: 16 MiB (the cel example is 30 KiB).
pub const MAX_GRAPH_BYTES: usize = 16 << 20;
/// The most nodes one graph file may have. Unity's biggest production graphs have a few hundred;
/// the compiler is linear in nodes, but the generated WGSL (one statement per node) is what naga
/// and the driver must then compile for every variant.
pub const MAX_NODES: usize = 4096;
/// The most edges one graph file may have (four per node on average).
pub const MAX_EDGES: usize = 4 * MAX_NODES;
/// The most properties, keywords or sub-graph inputs one graph file may have (uniform and
/// binding space is far smaller; keywords are further limited by the variant count).
pub const MAX_PROPERTIES: usize = 256;

/// The 1-based line:column of byte `offset` in `text`.
pub fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let offset = offset.min(text.len());
    let before = &text[..offset];
    let line = before.matches('\n').count() + 1;
    let column = before.rfind('\n').map(|i| offset - i).unwrap_or(offset + 1);
    (line, column)
}

/// Where `"key": "value"` occurs in the text (the value's position), for error messages.
pub fn locate(text: &str, key: &str, value: &str) -> Option<(usize, usize)> {
    let quoted_key = format!("\"{key}\"");
    let quoted_value = serde_json::to_string(value).ok()?;
    let mut from = 0;
    while let Some(at) = text[from..].find(&quoted_key) {
        let after = from + at + quoted_key.len();
        let rest = text[after..].trim_start();
        if let Some(rest) = rest.strip_prefix(':') {
            let trimmed = rest.trim_start();
            if trimmed.starts_with(&quoted_value) {
                let offset = text.len() - trimmed.len();
                return Some(line_col(text, offset));
            }
        }
        from = after;
    }
    None
}

impl GraphDocument {
    /// Parses graph JSON. `path` names the file in errors.
    pub fn parse(text: &str, path: &Path) -> Result<GraphDocument, GraphError> {
        let syntax = |e: serde_json::Error| {
            let mut message = strip_position(&e.to_string()).to_string();
            if message.contains("unknown field") {
                message.push_str(". Check the spelling against docs/graph-format.md");
            }
            GraphError::new(ErrorKind::Syntax, path, message).at(Some((e.line(), e.column())))
        };
        if text.len() > MAX_GRAPH_BYTES {
            return Err(GraphError::new(
                ErrorKind::Invalid,
                path,
                format!(
                    "the graph file is {} bytes, more than the limit of {MAX_GRAPH_BYTES} (16 MiB); \
                     check the path, or move repeated parts into sub graphs",
                    text.len()
                ),
            ));
        }
        // serde_json refuses nesting deeper than 128 levels with a located `recursion limit
        // exceeded` error, so deep JSON needs no check of its own.
        let raw: RawGraph = serde_json::from_str(text).map_err(syntax)?;
        let counts = [
            ("nodes", raw.nodes.len(), MAX_NODES),
            ("edges", raw.edges.len(), MAX_EDGES),
            ("properties", raw.properties.len(), MAX_PROPERTIES),
            ("keywords", raw.keywords.len(), MAX_PROPERTIES),
            ("dropdowns", raw.dropdowns.len(), MAX_PROPERTIES),
            ("inputs", raw.inputs.len(), MAX_PROPERTIES),
        ];
        for (key, count, limit) in counts {
            if count > limit {
                return Err(GraphError::new(
                    ErrorKind::Invalid,
                    path,
                    format!(
                        "the graph has {count} {key}, more than the limit of {limit}; move parts \
                         of it into sub graphs (each file has its own limit)"
                    ),
                )
                .at(text.find(&format!("\"{key}\"")).map(|o| line_col(text, o))));
            }
        }
        let at = |key: &str, value: &str| locate(text, key, value);
        if raw.format != FORMAT {
            return Err(GraphError::new(
                ErrorKind::Invalid,
                path,
                format!(
                    "`format` is {}, but this build reads format {FORMAT}; {}",
                    raw.format,
                    if raw.format > FORMAT {
                        "update Penumbra to open this graph"
                    } else {
                        "set `\"format\": 1`"
                    }
                ),
            ));
        }
        let kind = match raw.kind.as_str() {
            "lit" => GraphKind::Lit,
            "unlit" => GraphKind::Unlit,
            "subgraph" => GraphKind::SubGraph,
            "fullscreen" => GraphKind::FullScreen,
            other => {
                return Err(GraphError::new(
                    ErrorKind::Invalid,
                    path,
                    format!(
                    "`kind` is `{other}`; expected `lit`, `unlit`, `fullscreen` or `subgraph`.{}",
                    crate::error::suggest(other, ["lit", "unlit", "fullscreen", "subgraph"])
                ),
                )
                .at(at("kind", other)))
            }
        };
        let mut outputs = Vec::new();
        let mut sub_outputs = Vec::new();
        match (kind, &raw.outputs) {
            (_, serde_json::Value::Null) => {}
            (GraphKind::SubGraph, serde_json::Value::Array(_)) => {
                sub_outputs = serde_json::from_value(raw.outputs.clone()).map_err(|e| {
                    GraphError::new(
                        ErrorKind::Syntax,
                        path,
                        format!(
                            "sub-graph `outputs` entries are {{\"name\", \"type\", \"from\" or \"value\"}}: {}",
                            strip_position(&e.to_string())
                        ),
                    )
                    .at(text.find("\"outputs\"").map(|o| line_col(text, o)))
                })?;
            }
            (GraphKind::SubGraph, _) => {
                return Err(GraphError::new(
                    ErrorKind::Syntax,
                    path,
                    "a sub graph's `outputs` is an array of {\"name\": ..., \"type\": ..., \"from\": \"node.Port\"}",
                )
                .at(text.find("\"outputs\"").map(|o| line_col(text, o))))
            }
            (_, serde_json::Value::Object(map)) => {
                for (slot, value) in map {
                    let v = match value {
                        serde_json::Value::String(s) => OutputValue::Edge(s.clone()),
                        other => OutputValue::Constant(other.clone()),
                    };
                    outputs.push((slot.clone(), v));
                }
            }
            (_, _) => {
                return Err(GraphError::new(
                    ErrorKind::Syntax,
                    path,
                    "`outputs` is an object of master-stack slots, e.g. {\"BaseColor\": \"tint.Out\", \"Smoothness\": 0.5}",
                )
                .at(text.find("\"outputs\"").map(|o| line_col(text, o))))
            }
        }
        Ok(GraphDocument {
            path: path.to_path_buf(),
            text: text.to_string(),
            kind,
            name: raw.name.unwrap_or_else(|| default_name(path)),
            settings: raw.settings,
            properties: raw.properties,
            keywords: raw.keywords,
            dropdowns: raw.dropdowns,
            inputs: raw.inputs,
            nodes: raw.nodes,
            edges: raw.edges,
            outputs,
            sub_outputs,
        })
    }

    /// Where node `id` is declared.
    pub fn node_location(&self, id: &str) -> Option<(usize, usize)> {
        locate(&self.text, "id", id)
    }

    /// Where `"key": "value"` is.
    pub fn locate(&self, key: &str, value: &str) -> Option<(usize, usize)> {
        locate(&self.text, key, value)
    }

    /// The folder relative paths resolve against.
    pub fn dir(&self) -> PathBuf {
        self.path
            .parent()
            .map(Path::to_path_buf)
            .unwrap_or_default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_the_issue_example() {
        let text = r#"{
  "format": 1,
  "kind": "lit",
  "properties": [
    {"name": "Tint", "reference": "_Tint", "type": "color", "hdr": true, "default": [1, 1, 1, 1]}
  ],
  "keywords": [
    {"name": "Use Fresnel", "reference": "FRESNEL_ON", "type": "boolean", "definition": "shader_feature", "default": true}
  ],
  "nodes": [
    {"id": "tint", "type": "Property", "property": "_Tint"},
    {"id": "mul", "type": "Multiply", "inputs": {"B": [1, 1, 1, 1]}},
    {"id": "xf", "type": "Transform", "from": "tangent", "to": "world", "conversion": "direction"}
  ],
  "edges": [{"from": "tint.Out", "to": "mul.A"}],
  "outputs": {"Emission": "mul.Out", "BaseColor": [0, 0, 0]},
  "editor": {"positions": {"tint": [-400, 0]}, "groups": [], "notes": []}
}"#;
        let doc = GraphDocument::parse(text, Path::new("x/example.graph.json")).unwrap();
        assert_eq!(doc.name, "example");
        assert_eq!(doc.kind, GraphKind::Lit);
        assert_eq!(doc.nodes[2].settings["from"], "tangent");
        assert!(doc.nodes[0].inputs.is_empty());
        assert_eq!(doc.nodes[1].inputs["B"], serde_json::json!([1, 1, 1, 1]));
        assert!(doc
            .outputs
            .contains(&("Emission".into(), OutputValue::Edge("mul.Out".into()))));
        assert_eq!(doc.node_location("mul"), Some((12, 12)));
    }

    #[test]
    fn syntax_errors_have_line_and_column() {
        let e = GraphDocument::parse(
            "{\n  \"format\": 1,\n  \"kind\": \"lit\",,\n}",
            Path::new("g.graph.json"),
        )
        .unwrap_err();
        assert_eq!(e.kind, ErrorKind::Syntax);
        assert_eq!(e.location.map(|l| l.0), Some(3), "{e}");
        let e = GraphDocument::parse(
            "{\"format\": 1, \"kind\": \"lit\", \"nodez\": []}",
            Path::new("g.graph.json"),
        )
        .unwrap_err();
        assert!(e.message.contains("unknown field `nodez`"), "{e}");
        assert!(e.to_string().starts_with("g.graph.json:1:"), "{e}");
    }

    #[test]
    fn format_and_kind_are_checked() {
        let e = GraphDocument::parse("{\"format\": 2, \"kind\": \"lit\"}", Path::new("g.json"))
            .unwrap_err();
        assert!(e.message.contains("update Penumbra"), "{e}");
        let e = GraphDocument::parse("{\"format\": 1, \"kind\": \"lti\"}", Path::new("g.json"))
            .unwrap_err();
        assert!(e.message.contains("Did you mean `lit`"), "{e}");
        assert_eq!(e.location, Some((1, 23)));
    }
}
