//! From a parsed document to a resolved graph: properties and keywords checked, every node's
//! ports and code built for its settings, edges connected, a topological order, and every port's
//! concrete type (Shader Graph's promotion, truncation and dynamic-vector rules).
//!
//! Errors are collected, not returned at the first one, so `penumbra graph check` lists them
//! all; a node with an error is left out of later checks that depend on it.

use std::collections::{BTreeSet, HashMap};
use std::path::{Path, PathBuf};
use std::sync::Arc;

use penumbra_shader::{PropertyDesc, PropertyKind, SamplerFilter, SamplerWrap, TextureDefault};

use crate::error::{suggest, ErrorKind, GraphError};
use crate::format::{GraphDocument, GraphKind, OutputValue, RawNode};
use crate::master::{slots_for, Slot, Stage};
use crate::nodes::{
    node_def, Binding, Choice, Code, EvalArgs, NodeSpec, PortDefault, PortType, Settings,
};
use crate::subgraph::SubGraphFunction;
use crate::types::{resolve_dynamic_vector, Value, ValueType};
use crate::{eval::EvalContext, FileSource};

/// Where an input port's value comes from.
#[derive(Debug, Clone, PartialEq)]
pub enum Source {
    /// An edge from output `port` of node `node` (indices into the resolved graph).
    Edge {
        /// Source node index.
        node: usize,
        /// Output port index.
        port: usize,
    },
    /// A constant (already converted to the port's type).
    Constant(Value),
    /// A mesh or camera binding.
    Binding(Binding),
    /// The sampler of the node's `Texture` input.
    TextureSampler,
    /// Nothing (an error was reported).
    Missing,
}

/// A node after resolution.
#[derive(Debug, Clone)]
pub struct ResolvedNode {
    /// The node id.
    pub id: String,
    /// Its type name.
    pub type_name: String,
    /// The WGSL name prefix of its variables (the sanitized id).
    pub var: String,
    /// The built spec, `None` when the node had an error.
    pub spec: Option<NodeSpec>,
    /// Input sources in port order.
    pub inputs: Vec<Source>,
    /// Whether an input's constant was written in the file (else it is the default).
    pub explicit: Vec<bool>,
    /// Resolved input types.
    pub input_types: Vec<ValueType>,
    /// Resolved output types.
    pub output_types: Vec<ValueType>,
    /// The resolved dynamic type (float when the node has none).
    pub ty: ValueType,
    /// Whether resolution of this node's types succeeded.
    pub typed: bool,
}

impl ResolvedNode {
    /// The name of input `i` ("" for a node without a spec or without that input).
    pub fn input_name(&self, i: usize) -> &str {
        let port = self.spec.as_ref().and_then(|s| s.inputs.get(i));
        port.map_or("", |p| p.name.as_str())
    }

    /// The name of output `p` ("" for a node without a spec or without that output).
    pub fn output_name(&self, p: usize) -> &str {
        let port = self.spec.as_ref().and_then(|s| s.outputs.get(p));
        port.map_or("", |p| p.name.as_str())
    }
}

/// A master-stack slot (or sub-graph output) and what feeds it.
#[derive(Debug, Clone)]
pub struct ResolvedSlot {
    /// The slot.
    pub slot: Slot,
    /// Its source; `None` when the file leaves it at its default.
    pub source: Option<Source>,
}

/// A keyword of a graph: a boolean, or an enum (`entries` not empty).
#[derive(Debug, Clone, PartialEq)]
pub struct Keyword {
    /// Display name.
    pub name: String,
    /// The keyword (`FRESNEL_ON`); an enum keyword's prefix (`QUALITY`, whose entries are
    /// `QUALITY_LOW`, ...).
    pub reference: String,
    /// An enum keyword's entries in order (empty for a boolean keyword).
    pub entries: Vec<KeywordEntry>,
    /// An enum keyword's default entry (an index into `entries`).
    pub default_entry: usize,
    /// `multi_compile` rather than `shader_feature`.
    pub multi_compile: bool,
    /// Fragment stage only (multi_compile_fragment).
    pub fragment: bool,
    /// Declared elsewhere (a pipeline keyword such as `_MAIN_LIGHT_SHADOWS`); not declared again.
    pub predefined: bool,
    /// Whether materials start with it enabled.
    pub default: bool,
}

/// An enum keyword's entry.
#[derive(Debug, Clone, PartialEq)]
pub struct KeywordEntry {
    /// Display name: the Keyword node's input port.
    pub name: String,
    /// The entry's keyword: the enum keyword's reference, `_`, the entry's suffix.
    pub keyword: String,
}

impl Keyword {
    /// Whether it is an enum keyword.
    pub fn is_enum(&self) -> bool {
        !self.entries.is_empty()
    }

    /// The keywords a material can enable: the boolean keyword itself, or the entries'.
    pub fn material_keywords(&self) -> Vec<String> {
        if self.is_enum() {
            self.entries.iter().map(|e| e.keyword.clone()).collect()
        } else {
            vec![self.reference.clone()]
        }
    }
}

/// A sub graph's Dropdown property.
#[derive(Debug, Clone, PartialEq)]
pub struct Dropdown {
    /// Name.
    pub name: String,
    /// The options, each an input port of the Dropdown node.
    pub entries: Vec<String>,
    /// The option a SubGraph node that does not choose gets.
    pub default: usize,
}

/// The most entries an enum keyword may have (Shader Graph's limit).
pub const MAX_ENUM_ENTRIES: usize = 8;

/// A sub graph's typed input.
#[derive(Debug, Clone, PartialEq)]
pub struct SubInput {
    /// Port name.
    pub name: String,
    /// Type.
    pub ty: ValueType,
    /// Default for an unconnected port (`None` for textures and samplers: required).
    pub default: Option<Value>,
    /// The WGSL parameter name.
    pub param: String,
}

/// A graph after resolution.
#[derive(Debug, Clone)]
pub struct ResolvedGraph {
    /// The document.
    pub doc: GraphDocument,
    /// Nodes in file order.
    pub nodes: Vec<ResolvedNode>,
    /// Node indices in dependency order (nodes on a cycle are left out).
    pub order: Vec<usize>,
    /// Master-stack slots (every slot of the kind) or sub-graph outputs.
    pub slots: Vec<ResolvedSlot>,
    /// Material properties, including samplers that SamplerState nodes add.
    pub properties: Vec<PropertyDesc>,
    /// Keywords, including those of sub graphs.
    pub keywords: Vec<Keyword>,
    /// A sub graph's Dropdown properties.
    pub dropdowns: Vec<Dropdown>,
    /// Sub-graph inputs.
    pub sub_inputs: Vec<SubInput>,
    /// Sub graphs used by SubGraph nodes (directly).
    pub subgraphs: Vec<Arc<SubGraphFunction>>,
}

/// How deep sub graphs may nest (a graph using a sub graph using a sub graph ... counts each
/// level). Each level is a recursion of the resolver and a function call in the WGSL; real
/// graphs nest two or three deep.
pub const MAX_SUBGRAPH_DEPTH: usize = 16;

/// Loads sub graphs and custom-function files, caching sub graphs and detecting recursion.
pub struct Loader<'a> {
    /// Where files come from.
    pub files: &'a dyn FileSource,
    stack: Vec<PathBuf>,
    cache: HashMap<PathBuf, Result<Arc<SubGraphFunction>, ()>>,
}

impl<'a> Loader<'a> {
    /// A loader reading through `files`.
    pub fn new(files: &'a dyn FileSource) -> Self {
        Loader {
            files,
            stack: Vec::new(),
            cache: HashMap::new(),
        }
    }

    /// Loads and resolves a sub graph for the SubGraph node `node` of `doc`; its errors are
    /// appended to `errors` (once per file).
    pub(crate) fn subgraph(
        &mut self,
        path: &Path,
        doc: &GraphDocument,
        node: &str,
        errors: &mut Vec<GraphError>,
    ) -> Option<Arc<SubGraphFunction>> {
        let path = crate::normalize_path(path);
        let here = || {
            GraphError::new(ErrorKind::SubGraph, &doc.path, String::new())
                .at_node(node)
                .at(doc.node_location(node))
        };
        if self.stack.contains(&path) {
            let chain: Vec<String> = self
                .stack
                .iter()
                .chain(std::iter::once(&path))
                .map(|p| p.display().to_string())
                .collect();
            let mut e = here();
            e.message = format!(
                "sub graph `{}` uses itself: {}; break the recursion",
                path.display(),
                chain.join(" -> ")
            );
            errors.push(e);
            return None;
        }
        if self.stack.len() >= MAX_SUBGRAPH_DEPTH {
            let mut e = here();
            e.message = format!(
                "sub graphs nest deeper than {MAX_SUBGRAPH_DEPTH} levels ({} -> ...); flatten \
                 some of them into their parents",
                self.stack
                    .iter()
                    .map(|p| p.display().to_string())
                    .collect::<Vec<_>>()
                    .join(" -> ")
            );
            errors.push(e);
            return None;
        }
        if let Some(cached) = self.cache.get(&path) {
            return match cached {
                Ok(f) => Some(f.clone()),
                Err(()) => {
                    let mut e = here();
                    e.message =
                        format!("sub graph `{}` has errors (reported above)", path.display());
                    errors.push(e);
                    None
                }
            };
        }
        let text = match self.files.read(&path) {
            Ok(t) => t,
            Err(io) => {
                let mut e = here();
                e.message = format!(
                    "cannot read sub graph `{}` ({io}); `graph` is relative to this graph's folder",
                    path.display()
                );
                errors.push(e);
                return None;
            }
        };
        let sub = match GraphDocument::parse(&text, &path) {
            Ok(d) => d,
            Err(e) => {
                errors.push(e);
                self.cache.insert(path, Err(()));
                return None;
            }
        };
        if sub.kind != GraphKind::SubGraph {
            let mut e = here();
            e.message = format!(
                "`{}` is a `{}` graph, not a sub graph; SubGraph nodes use files with `\"kind\": \"subgraph\"`",
                path.display(),
                sub.kind.name()
            );
            errors.push(e);
            return None;
        }
        self.stack.push(path.clone());
        let (resolved, sub_errors) = resolve(sub, self);
        self.stack.pop();
        if !sub_errors.is_empty() {
            errors.extend(sub_errors);
            self.cache.insert(path, Err(()));
            return None;
        }
        let function = Arc::new(SubGraphFunction::new(resolved));
        self.cache.insert(path, Ok(function.clone()));
        Some(function)
    }
}

/// WGSL keywords and names the generated code uses, which references may not take.
const RESERVED: &[&str] = &[
    "material",
    "MaterialProperties",
    "frame",
    "object",
    "IN",
    "input",
    "output",
    "Attributes",
    "Varyings",
    "GraphInputs",
    "SurfaceDescription",
    "VertexDescription",
    "vertex",
    "fragment",
    "vertex_description",
    "surface_description",
    "globals",
    "transforms",
    "shadows",
    "lighting",
    "fn",
    "let",
    "var",
    "const",
    "struct",
    "return",
    "if",
    "else",
    "loop",
    "for",
    "while",
    "switch",
    "case",
    "default",
    "break",
    "continue",
    "discard",
    "true",
    "false",
    "bool",
    "f32",
    "i32",
    "u32",
    "sampler",
    "texture",
];

/// Whether `name` is a WGSL identifier that is not reserved.
pub(crate) fn is_reference(name: &str) -> bool {
    let mut chars = name.chars();
    matches!(chars.next(), Some(c) if c.is_ascii_alphabetic() || c == '_')
        && chars.all(|c| c.is_ascii_alphanumeric() || c == '_')
        && !name.starts_with("__")
        && name != "_"
        && !RESERVED.contains(&name)
        && !name.starts_with("sg_")
}

/// A WGSL-safe version of `name` (letters, digits, `_`; never starting with a digit or `__`).
pub(crate) fn sanitize(name: &str) -> String {
    let mut s: String = name
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
        .collect();
    while s.contains("__") {
        s = s.replace("__", "_");
    }
    // A trailing `_` could meet the `__` of another node's temporaries.
    while s.len() > 1 && s.ends_with('_') {
        s.pop();
    }
    if s.is_empty() || s.starts_with(|c: char| c.is_ascii_digit()) || s.starts_with('_') {
        s = format!("n{s}");
    }
    s
}

fn number_list(v: &serde_json::Value) -> Option<Vec<f32>> {
    v.as_array()?
        .iter()
        .map(|x| x.as_f64().map(|x| x as f32))
        .collect()
}

/// Converts a file property into the shader asset's property.
fn property_desc(
    p: &crate::format::RawProperty,
    doc: &GraphDocument,
) -> Result<PropertyDesc, GraphError> {
    let err = |message: String| {
        GraphError::new(ErrorKind::Invalid, &doc.path, message)
            .at_port(&p.reference)
            .at(doc.locate("reference", &p.reference))
    };
    let not_for = |field: &str, ok: bool| -> Result<(), GraphError> {
        if ok {
            Ok(())
        } else {
            Err(err(format!(
                "property `{}` is a {}, which has no `{field}`; remove it",
                p.reference, p.ty
            )))
        }
    };
    if p.ty != "texture2d" {
        not_for("tiling", p.tiling.is_none() && p.offset.is_none())?;
    }
    let kind = match p.ty.as_str() {
        "color" => {
            not_for("mode", p.mode.is_none())?;
            not_for("min", p.min.is_none() && p.max.is_none())?;
            not_for("srgb", p.srgb.is_none())?;
            not_for("filter", p.filter.is_none() && p.wrap.is_none())?;
            let hdr = p.hdr.unwrap_or(false);
            let default = match &p.default {
                None => [1.0; 4],
                Some(v) => match number_list(v) {
                    Some(c) if c.len() == 3 => [c[0], c[1], c[2], 1.0],
                    Some(c) if c.len() == 4 => [c[0], c[1], c[2], c[3]],
                    _ => {
                        return Err(err(format!(
                            "colour property `{}` needs `default` = [r, g, b] or [r, g, b, a] (linear)",
                            p.reference
                        )))
                    }
                },
            };
            if !hdr && default.iter().any(|c| *c > 1.0) {
                return Err(err(format!(
                    "colour property `{}` has components above 1 but is not HDR; add `\"hdr\": true` or lower them",
                    p.reference
                )));
            }
            PropertyKind::Color { hdr, default }
        }
        "float" => {
            not_for("hdr", p.hdr.is_none())?;
            not_for("srgb", p.srgb.is_none())?;
            not_for("filter", p.filter.is_none() && p.wrap.is_none())?;
            let range = match (p.min, p.max) {
                (Some(lo), Some(hi)) if lo <= hi => Some((lo, hi)),
                (Some(lo), Some(hi)) => {
                    return Err(err(format!(
                        "float property `{}` has min {lo} above max {hi}; swap them",
                        p.reference
                    )))
                }
                (None, None) => None,
                _ => {
                    return Err(err(format!(
                        "float property `{}` needs both `min` and `max` for a range",
                        p.reference
                    )))
                }
            };
            let slider = match p.mode.as_deref() {
                None | Some("default") => false,
                Some("slider") => true,
                Some(other) => {
                    return Err(err(format!(
                        "float property `{}` has mode `{other}`; expected `default` or `slider`",
                        p.reference
                    )))
                }
            };
            if slider && range.is_none() {
                return Err(err(format!(
                    "float property `{}` is a slider and needs `min` and `max`",
                    p.reference
                )));
            }
            let mut default = match &p.default {
                None => 0.0,
                Some(v) => v.as_f64().ok_or_else(|| {
                    err(format!("float property `{}` needs a number `default`", p.reference))
                })? as f32,
            };
            if let Some((lo, hi)) = range {
                default = default.clamp(lo, hi);
            }
            PropertyKind::Float {
                default,
                range,
                slider,
            }
        }
        "vector2" | "vector3" | "vector4" => {
            not_for("mode", p.mode.is_none() && p.hdr.is_none() && p.srgb.is_none())?;
            not_for("min", p.min.is_none() && p.max.is_none())?;
            not_for("filter", p.filter.is_none() && p.wrap.is_none())?;
            let n: usize = match p.ty.as_str() {
                "vector2" => 2,
                "vector3" => 3,
                _ => 4,
            };
            let mut default = [0.0; 4];
            if let Some(v) = &p.default {
                match number_list(v) {
                    Some(c) if c.len() == n => default[..n].copy_from_slice(&c),
                    _ => {
                        return Err(err(format!(
                            "{} property `{}` needs `default` with exactly {n} numbers",
                            p.ty, p.reference
                        )))
                    }
                }
            }
            PropertyKind::Vector {
                components: n as u8,
                default,
            }
        }
        "texture2d" => {
            not_for("mode", p.mode.is_none() && p.hdr.is_none())?;
            not_for("min", p.min.is_none() && p.max.is_none())?;
            not_for("filter", p.filter.is_none() && p.wrap.is_none())?;
            let text = match &p.default {
                None => "white".to_string(),
                Some(serde_json::Value::String(s)) => s.clone(),
                Some(_) => {
                    return Err(err(format!(
                        "texture property `{}` needs a string `default`: white, black, grey, bump or an image path",
                        p.reference
                    )))
                }
            };
            let default = match text.as_str() {
                "white" => TextureDefault::White,
                "black" => TextureDefault::Black,
                "grey" | "gray" => TextureDefault::Grey,
                "bump" => TextureDefault::Bump,
                path => TextureDefault::File(crate::normalize_path(&doc.dir().join(path))),
            };
            let srgb = p.srgb.unwrap_or(default != TextureDefault::Bump);
            let [tx, ty] = p.tiling.unwrap_or([1.0, 1.0]);
            let [ox, oy] = p.offset.unwrap_or([0.0, 0.0]);
            if ![tx, ty, ox, oy].iter().all(|v| v.is_finite()) {
                return Err(err(format!(
                    "texture property `{}` has a tiling or offset that is not a finite number",
                    p.reference
                )));
            }
            PropertyKind::Texture2D {
                default,
                srgb,
                tiling_offset: [tx, ty, ox, oy],
            }
        }
        "cubemap" => {
            not_for("mode", p.mode.is_none() && p.hdr.is_none())?;
            not_for("min", p.min.is_none() && p.max.is_none())?;
            not_for("filter", p.filter.is_none() && p.wrap.is_none())?;
            not_for("srgb", p.srgb.is_none())?;
            let mut default = crate::nodes::cubemap_source(p.default.as_ref())
                .map_err(|m| err(format!("cubemap property `{}`'s `default` {m}", p.reference)))?;
            resolve_texture_paths(&mut default, doc);
            PropertyKind::Cubemap { default }
        }
        "sampler" => {
            not_for("default", p.default.is_none())?;
            not_for("mode", p.mode.is_none() && p.hdr.is_none() && p.srgb.is_none())?;
            not_for("min", p.min.is_none() && p.max.is_none())?;
            let filter = match p.filter.as_deref().map(str::to_lowercase).as_deref() {
                None | Some("linear") | Some("trilinear") => SamplerFilter::Linear,
                Some("point") => SamplerFilter::Point,
                Some(other) => {
                    return Err(err(format!(
                        "sampler `{}` has filter `{other}`; expected `point` or `linear`",
                        p.reference
                    )))
                }
            };
            let wrap = match p.wrap.as_deref().map(str::to_lowercase).as_deref() {
                None | Some("repeat") => SamplerWrap::Repeat,
                Some("clamp") => SamplerWrap::Clamp,
                Some("mirror") => SamplerWrap::Mirror,
                Some(other) => {
                    return Err(err(format!(
                        "sampler `{}` has wrap `{other}`; expected `repeat`, `clamp` or `mirror`",
                        p.reference
                    )))
                }
            };
            PropertyKind::Sampler { filter, wrap }
        }
        "boolean" => {
            return Err(err(format!(
                "property `{}` is a boolean; material booleans are keywords here: declare it under `keywords` and use a Keyword node",
                p.reference
            )))
        }
        other => {
            let types = ["color", "float", "vector2", "vector3", "vector4", "texture2d", "sampler"];
            return Err(err(format!(
                "property `{}` has type `{other}`; expected one of {}.{}",
                p.reference,
                types.join(", "),
                suggest(other, types)
            )));
        }
    };
    Ok(PropertyDesc {
        display_name: p.name.clone(),
        reference: p.reference.clone(),
        kind,
    })
}

/// The graph type a property gives a Property node.
pub(crate) fn property_type(kind: &PropertyKind) -> ValueType {
    match kind {
        PropertyKind::Color { .. } => ValueType::Vector4,
        PropertyKind::Float { .. } => ValueType::Float,
        PropertyKind::Vector { components, .. } => ValueType::vector(*components as usize),
        PropertyKind::Texture2D { .. } => ValueType::Texture2D,
        PropertyKind::Cubemap { .. } => ValueType::Cubemap,
        PropertyKind::Sampler { .. } => ValueType::Sampler,
    }
}

/// The default value of a value property.
pub(crate) fn property_value(kind: &PropertyKind) -> Option<Value> {
    match kind {
        PropertyKind::Color { default, .. } => Some(Value::Vector4(*default)),
        PropertyKind::Float { default, .. } => Some(Value::Float(*default)),
        PropertyKind::Vector {
            components,
            default,
        } => Some(Value::vector(&default[..*components as usize])),
        _ => None,
    }
}

/// Parses "node.Port" into (node, port): split at the last `.`.
pub(crate) fn split_ref(r: &str) -> Option<(&str, &str)> {
    let at = r.rfind('.')?;
    let (node, port) = (&r[..at], &r[at + 1..]);
    (!node.is_empty() && !port.is_empty()).then_some((node, port))
}

/// Port-name aliases (Unity display names with characters ids cannot hold).
fn port_alias(port: &str) -> &str {
    match port {
        "Color/Sky" | "Sky" => "ColorSky",
        other => other,
    }
}

struct Builder<'d> {
    doc: &'d GraphDocument,
    errors: Vec<GraphError>,
}

impl<'d> Builder<'d> {
    fn error(&mut self, kind: ErrorKind, node: Option<&str>, port: Option<&str>, message: String) {
        let mut e = GraphError::new(kind, &self.doc.path, message);
        if let Some(n) = node {
            e = e.at_node(n).at(self.doc.node_location(n));
        }
        if let Some(p) = port {
            e = e.at_port(p);
        }
        self.errors.push(e);
    }
}

/// Resolves a document. Returns the graph (as far as it could be built) and every error.
pub fn resolve(doc: GraphDocument, loader: &mut Loader<'_>) -> (ResolvedGraph, Vec<GraphError>) {
    let mut b = Builder {
        doc: &doc,
        errors: Vec::new(),
    };

    // ---- properties
    let mut properties: Vec<PropertyDesc> = Vec::new();
    if doc.kind == GraphKind::SubGraph && !doc.properties.is_empty() {
        b.error(
            ErrorKind::Invalid,
            None,
            Some("properties"),
            "a sub graph has no material properties; declare its values as typed `inputs` and read them with Property nodes".into(),
        );
    }
    for p in &doc.properties {
        if !is_reference(&p.reference) {
            b.errors.push(
                GraphError::new(
                    ErrorKind::Invalid,
                    &doc.path,
                    format!(
                        "property reference `{}` must be a WGSL identifier (letters, digits, `_`, not starting with a digit or `__`) and not a reserved name; Unity's style is `_Name`",
                        p.reference
                    ),
                )
                .at_port(&p.reference)
                .at(doc.locate("reference", &p.reference)),
            );
            continue;
        }
        match property_desc(p, &doc) {
            Ok(desc) => {
                let generates = |t: &PropertyDesc, name: &str| {
                    t.kind.is_texture()
                        && penumbra_shader::MaterialLayout::generated_names(&t.reference)
                            .iter()
                            .any(|g| g == name)
                };
                let clash = properties.iter().any(|q| {
                    q.reference == desc.reference
                        || generates(q, &desc.reference)
                        || generates(&desc, &q.reference)
                });
                if clash {
                    b.errors.push(
                        GraphError::new(
                            ErrorKind::Duplicate,
                            &doc.path,
                            format!(
                                "property reference `{}` is used twice (a texture `_X` also takes `sampler_X`, `_X_ST` and `_X_TexelSize`); give each property its own reference",
                                desc.reference
                            ),
                        )
                        .at_port(&desc.reference)
                        .at(doc.locate("reference", &desc.reference)),
                    );
                } else {
                    properties.push(desc);
                }
            }
            Err(e) => b.errors.push(e),
        }
    }
    for desc in &properties {
        for path in texture_files(&desc.kind) {
            if !loader.files.exists(path) {
                b.errors.push(
                    GraphError::new(
                        ErrorKind::Io,
                        &doc.path,
                        format!(
                            "texture property `{}` defaults to `{}`, which does not exist; the path is relative to the graph file",
                            desc.reference,
                            path.display()
                        ),
                    )
                    .at_port(&desc.reference)
                    .at(doc.locate("reference", &desc.reference)),
                );
            }
        }
    }

    // ---- keywords
    let mut keywords: Vec<Keyword> = Vec::new();
    for k in &doc.keywords {
        let at = doc.locate("reference", &k.reference);
        let mut fail = |kind: ErrorKind, message: String| {
            b.errors.push(
                GraphError::new(kind, &doc.path, message)
                    .at_port(&k.reference)
                    .at(at),
            )
        };
        let is_enum = match k.ty.as_str() {
            "boolean" => false,
            "enum" => true,
            other => {
                fail(
                    ErrorKind::Invalid,
                    format!(
                        "keyword `{}` has type `{other}`; expected `boolean` or `enum`",
                        k.reference
                    ),
                );
                continue;
            }
        };
        if !penumbra_shader::variant::is_valid_keyword(&k.reference) {
            fail(
                ErrorKind::Invalid,
                format!(
                    "keyword `{}` must be UPPER_SNAKE_CASE (capital letters, digits, `_`, optionally one leading `_`), e.g. `FRESNEL_ON`",
                    k.reference
                ),
            );
            continue;
        }
        let definition = k.definition.as_deref().unwrap_or("shader_feature");
        let (multi_compile, predefined) = match definition {
            "shader_feature" => (false, false),
            "multi_compile" => (true, false),
            "predefined" => (false, true),
            other => {
                fail(
                    ErrorKind::Invalid,
                    format!(
                        "keyword `{}` has definition `{other}`; expected `shader_feature`, `multi_compile` or `predefined`",
                        k.reference
                    ),
                );
                continue;
            }
        };
        let fragment = match k.stage.as_deref() {
            None | Some("all") => false,
            Some("fragment") => true,
            Some(other) => {
                fail(
                    ErrorKind::Invalid,
                    format!(
                        "keyword `{}` has stage `{other}`; expected `all` or `fragment`",
                        k.reference
                    ),
                );
                continue;
            }
        };
        if let Some(scope) = k.scope.as_deref() {
            if scope != "local" && scope != "global" {
                fail(
                    ErrorKind::Invalid,
                    format!(
                        "keyword `{}` has scope `{scope}`; expected `local` or `global`",
                        k.reference
                    ),
                );
                continue;
            }
        }
        let pipeline = crate::master::SHADOW_KEYWORDS.contains(&k.reference.as_str());
        if (pipeline && !predefined)
            || penumbra_shader::variant::RESERVED_DEFINES.contains(&k.reference.as_str())
            || k.reference == "SHADERGRAPH_PREVIEW"
        {
            fail(
                ErrorKind::Invalid,
                format!(
                    "keyword `{}` is set by the pipeline; declare it with `\"definition\": \"predefined\"` to read it, or pick another name",
                    k.reference
                ),
            );
            continue;
        }
        if keywords.iter().any(|o| o.reference == k.reference)
            || properties.iter().any(|p| p.reference == k.reference)
        {
            fail(
                ErrorKind::Duplicate,
                format!("keyword reference `{}` is declared twice", k.reference),
            );
            continue;
        }
        let (entries, default_entry, default) = if is_enum {
            match enum_entries(k) {
                Ok((entries, default_entry)) => (entries, default_entry, false),
                Err(m) => {
                    fail(ErrorKind::Invalid, m);
                    continue;
                }
            }
        } else {
            if k.entries.is_some() {
                fail(
                    ErrorKind::Invalid,
                    format!(
                        "keyword `{}` is a boolean, which has no `entries`; make it `\"type\": \"enum\"` or remove `entries`",
                        k.reference
                    ),
                );
                continue;
            }
            match &k.default {
                None => (Vec::new(), 0, false),
                Some(serde_json::Value::Bool(b)) => (Vec::new(), 0, *b),
                Some(other) => {
                    fail(
                        ErrorKind::Invalid,
                        format!(
                            "boolean keyword `{}` has default {other}; expected `true` or `false`",
                            k.reference
                        ),
                    );
                    continue;
                }
            }
        };
        let taken = |name: &str| {
            keywords
                .iter()
                .flat_map(|o| {
                    o.material_keywords()
                        .into_iter()
                        .chain([o.reference.clone()])
                })
                .any(|o| o == name)
                || properties.iter().any(|p| p.reference == name)
        };
        if k.reference == penumbra_shader::keywords::MATERIAL_QUALITY
            || entries
                .iter()
                .any(|e| crate::master::SHADOW_KEYWORDS.contains(&e.keyword.as_str()))
        {
            fail(
                ErrorKind::Invalid,
                format!(
                    "keyword `{}` is set by the pipeline (Unity's built-in Material Quality keyword); read it with a MaterialQuality node instead of declaring it",
                    k.reference
                ),
            );
            continue;
        }
        if let Some(clash) = entries.iter().find(|e| taken(&e.keyword)) {
            fail(
                ErrorKind::Duplicate,
                format!(
                    "entry `{}` of enum keyword `{}` is the keyword `{}`, which is already declared; rename the entry's reference",
                    clash.name, k.reference, clash.keyword
                ),
            );
            continue;
        }
        keywords.push(Keyword {
            name: k.name.clone(),
            reference: k.reference.clone(),
            entries,
            default_entry,
            multi_compile,
            fragment,
            predefined,
            default,
        });
    }

    // ---- sub-graph inputs
    let mut sub_inputs: Vec<SubInput> = Vec::new();
    if doc.kind != GraphKind::SubGraph && !doc.inputs.is_empty() {
        b.error(
            ErrorKind::Invalid,
            None,
            Some("inputs"),
            "only sub graphs have typed `inputs`; a lit or unlit graph takes its values from `properties`".into(),
        );
    }
    if doc.kind == GraphKind::SubGraph {
        for input in &doc.inputs {
            let at = doc.locate("name", &input.name);
            let Some(ty) = ValueType::parse(&input.ty) else {
                b.errors.push(
                    GraphError::new(
                        ErrorKind::Invalid,
                        &doc.path,
                        format!(
                            "sub-graph input `{}` has type `{}`; expected one of {}",
                            input.name,
                            input.ty,
                            ValueType::ALL.map(|t| t.name()).join(", ")
                        ),
                    )
                    .at_port(&input.name)
                    .at(at),
                );
                continue;
            };
            if sub_inputs.iter().any(|s| s.name == input.name) {
                b.errors.push(
                    GraphError::new(
                        ErrorKind::Duplicate,
                        &doc.path,
                        format!("sub-graph input `{}` is declared twice", input.name),
                    )
                    .at_port(&input.name)
                    .at(at),
                );
                continue;
            }
            let default = if ty.is_handle() {
                None
            } else {
                match &input.default {
                    Some(v) => match Value::from_json(v, ty) {
                        Ok(v) => Some(v),
                        Err(m) => {
                            b.errors.push(
                                GraphError::new(
                                    ErrorKind::Invalid,
                                    &doc.path,
                                    format!("default of input `{}`: {m}", input.name),
                                )
                                .at_port(&input.name)
                                .at(at),
                            );
                            continue;
                        }
                    },
                    None => Some(match ty {
                        ValueType::Boolean => Value::Boolean(false),
                        t if t.is_matrix() => {
                            Value::matrix(t.matrix_dim().unwrap_or(4), &|_, _| 0.0)
                        }
                        ValueType::Gradient => Value::Gradient(Default::default()),
                        t => Value::splat(t, 0.0),
                    }),
                }
            };
            sub_inputs.push(SubInput {
                name: input.name.clone(),
                ty,
                default,
                param: format!("in__{}", sanitize(&input.name)),
            });
        }
    }

    // ---- sub-graph dropdowns
    let mut dropdowns: Vec<Dropdown> = Vec::new();
    if doc.kind != GraphKind::SubGraph && !doc.dropdowns.is_empty() {
        b.error(
            ErrorKind::Invalid,
            None,
            Some("dropdowns"),
            "only sub graphs have `dropdowns` (the SubGraph node that uses the sub graph makes the choice); a lit or unlit graph uses a keyword".into(),
        );
    }
    for d in &doc.dropdowns {
        let at = doc.locate("name", &d.name);
        let mut fail = |message: String| {
            b.errors.push(
                GraphError::new(ErrorKind::Invalid, &doc.path, message)
                    .at_port(&d.name)
                    .at(at),
            )
        };
        if dropdowns.iter().any(|o| o.name == d.name) {
            fail(format!("dropdown `{}` is declared twice", d.name));
            continue;
        }
        if d.entries.is_empty() {
            fail(format!(
                "dropdown `{}` has no entries; give it its options, e.g. `\"entries\": [\"A\", \"B\"]`",
                d.name
            ));
            continue;
        }
        if let Some(dup) = d
            .entries
            .iter()
            .enumerate()
            .find(|(i, e)| d.entries[..*i].contains(e))
        {
            fail(format!(
                "dropdown `{}` has the entry `{}` twice; entries must be unique",
                d.name, dup.1
            ));
            continue;
        }
        let default = match &d.default {
            None => 0,
            Some(e) => match d.entries.iter().position(|o| o == e) {
                Some(i) => i,
                None => {
                    fail(format!(
                        "dropdown `{}` has default `{e}`, which is no entry; its entries are {}",
                        d.name,
                        d.entries.join(", ")
                    ));
                    continue;
                }
            },
        };
        dropdowns.push(Dropdown {
            name: d.name.clone(),
            entries: d.entries.clone(),
            default,
        });
    }

    // ---- nodes
    let mut nodes: Vec<ResolvedNode> = Vec::new();
    let mut index: HashMap<String, usize> = HashMap::new();
    let mut used_vars: BTreeSet<String> = BTreeSet::new();
    let mut subgraphs: Vec<Arc<SubGraphFunction>> = Vec::new();
    let mut raw_of: Vec<usize> = Vec::new();
    for (raw_index, raw) in doc.nodes.iter().enumerate() {
        if index.contains_key(&raw.id) {
            b.error(
                ErrorKind::Duplicate,
                Some(&raw.id),
                None,
                format!(
                    "node id `{}` is used by more than one node; ids must be unique",
                    raw.id
                ),
            );
            continue;
        }
        let mut var = sanitize(&raw.id);
        if used_vars.contains(&var) {
            let mut i = 2;
            while used_vars.contains(&format!("{var}{i}")) {
                i += 1;
            }
            var = format!("{var}{i}");
        }
        used_vars.insert(var.clone());
        let spec = build_node(
            raw,
            &doc,
            &properties,
            &keywords,
            &dropdowns,
            &sub_inputs,
            loader,
            &mut b.errors,
            &mut subgraphs,
        );
        index.insert(raw.id.clone(), nodes.len());
        raw_of.push(raw_index);
        let n_in = spec.as_ref().map_or(0, |s| s.inputs.len());
        nodes.push(ResolvedNode {
            id: raw.id.clone(),
            type_name: raw.ty.clone(),
            var,
            inputs: vec![Source::Missing; n_in],
            explicit: vec![false; n_in],
            input_types: Vec::new(),
            output_types: Vec::new(),
            ty: ValueType::Float,
            typed: false,
            spec,
        });
    }
    // Keywords and samplers of sub graphs join this graph's.
    for sub in &subgraphs {
        for k in &sub.graph.keywords {
            match keywords.iter().find(|o| o.reference == k.reference) {
                None => keywords.push(k.clone()),
                Some(o)
                    if o.multi_compile == k.multi_compile
                        && o.fragment == k.fragment
                        && o.entries == k.entries => {}
                Some(_) => b.error(
                    ErrorKind::Duplicate,
                    None,
                    Some(&k.reference),
                    format!(
                        "keyword `{}` is declared differently here and in sub graph `{}`; make the definitions match",
                        k.reference,
                        sub.graph.doc.path.display()
                    ),
                ),
            }
        }
    }

    // ---- constant inputs
    for i in 0..nodes.len() {
        let raw = &doc.nodes[raw_of[i]];
        let Some(spec) = nodes[i].spec.clone() else {
            continue;
        };
        for (port, value) in &raw.inputs {
            let port_name = port_alias(port);
            let Some(p) = spec.input(port_name) else {
                let names: Vec<&str> = spec.inputs.iter().map(|p| p.name.as_str()).collect();
                b.error(
                    ErrorKind::UnknownPort,
                    Some(&raw.id),
                    Some(port),
                    format!(
                        "`{}` nodes have no input port `{port}`; their inputs are {}.{}",
                        raw.ty,
                        if names.is_empty() {
                            "none".to_string()
                        } else {
                            names.join(", ")
                        },
                        suggest(port, names.iter().copied())
                    ),
                );
                continue;
            };
            let ty = match spec.inputs[p].ty {
                PortType::Fixed(t) => Some(t),
                _ => None,
            };
            if let serde_json::Value::String(s) = value {
                b.error(
                    ErrorKind::Invalid,
                    Some(&raw.id),
                    Some(port),
                    format!(
                        "`inputs` holds constants; to connect `{s}`, add an edge {{\"from\": \"{s}\", \"to\": \"{}.{port}\"}}",
                        raw.id
                    ),
                );
                continue;
            }
            let parsed = match ty {
                Some(t) if t.is_handle() => Err(format!(
                    "a {t} cannot be a constant; connect {}",
                    crate::types::example(t)
                )),
                Some(t) => Value::from_json(value, t),
                None => Value::parse_json(value),
            };
            match parsed {
                Ok(v) => {
                    nodes[i].inputs[p] = Source::Constant(v);
                    nodes[i].explicit[p] = true;
                }
                Err(m) => b.error(ErrorKind::TypeMismatch, Some(&raw.id), Some(port), m),
            }
        }
    }

    // ---- edges
    let lookup_port = |b: &mut Builder<'_>,
                       nodes: &[ResolvedNode],
                       reference: &str,
                       output: bool,
                       edge_text: &str|
     -> Option<(usize, usize)> {
        let Some((node, port)) = split_ref(reference) else {
            b.errors.push(
                GraphError::new(
                    ErrorKind::Syntax,
                    &doc.path,
                    format!("edge end `{reference}` must be `node.Port`"),
                )
                .at(doc.locate(if output { "from" } else { "to" }, edge_text)),
            );
            return None;
        };
        let Some(&i) = index.get(node) else {
            let ids: Vec<&str> = nodes.iter().map(|n| n.id.as_str()).collect();
            b.errors.push(
                GraphError::new(
                    ErrorKind::UnknownPort,
                    &doc.path,
                    format!(
                        "edge end `{reference}` names node `{node}`, which does not exist.{}",
                        suggest(node, ids)
                    ),
                )
                .at_node(node)
                .at_port(port)
                .at(doc.locate(if output { "from" } else { "to" }, edge_text)),
            );
            return None;
        };
        let spec = nodes[i].spec.as_ref()?;
        let port_name = port_alias(port);
        let list = if output { &spec.outputs } else { &spec.inputs };
        match list.iter().position(|p| p.name == port_name) {
            Some(p) => Some((i, p)),
            None => {
                let other = if output { &spec.inputs } else { &spec.outputs };
                let names: Vec<&str> = list.iter().map(|p| p.name.as_str()).collect();
                let hint = if other.iter().any(|p| p.name == port_name) {
                    format!(
                        " `{port}` is an {} port; edges go from an output to an input",
                        if output { "input" } else { "output" }
                    )
                } else {
                    suggest(port, names.iter().copied())
                };
                b.errors.push(
                    GraphError::new(
                        ErrorKind::UnknownPort,
                        &doc.path,
                        format!(
                            "`{}` nodes have no {} port `{port}`; their {}s are {}.{hint}",
                            nodes[i].type_name,
                            if output { "output" } else { "input" },
                            if output { "output" } else { "input" },
                            if names.is_empty() {
                                "none".to_string()
                            } else {
                                names.join(", ")
                            }
                        ),
                    )
                    .at_node(node)
                    .at_port(port)
                    .at(doc.locate(if output { "from" } else { "to" }, edge_text)),
                );
                None
            }
        }
    };
    let mut incoming: Vec<Vec<usize>> = vec![Vec::new(); nodes.len()];
    for edge in &doc.edges {
        let from = lookup_port(&mut b, &nodes, &edge.from, true, &edge.from);
        let to = lookup_port(&mut b, &nodes, &edge.to, false, &edge.to);
        let (Some((fnode, fport)), Some((tnode, tport))) = (from, to) else {
            continue;
        };
        if matches!(nodes[tnode].inputs[tport], Source::Edge { .. }) {
            b.errors.push(
                GraphError::new(
                    ErrorKind::Duplicate,
                    &doc.path,
                    format!(
                        "input `{}` has more than one edge; an input takes one edge",
                        edge.to
                    ),
                )
                .at_node(&nodes[tnode].id)
                .at_port(nodes[tnode].input_name(tport))
                .at(doc.locate("to", &edge.to)),
            );
            continue;
        }
        if nodes[tnode].explicit[tport] {
            nodes[tnode].explicit[tport] = false;
        }
        nodes[tnode].inputs[tport] = Source::Edge {
            node: fnode,
            port: fport,
        };
        incoming[tnode].push(fnode);
    }

    // ---- topological order (Kahn), cycles
    let mut order = Vec::new();
    {
        let mut remaining: Vec<usize> = incoming.iter().map(|v| v.len()).collect();
        let mut outgoing: Vec<Vec<usize>> = vec![Vec::new(); nodes.len()];
        for (to, froms) in incoming.iter().enumerate() {
            for &f in froms {
                outgoing[f].push(to);
            }
        }
        let mut ready: Vec<usize> = (0..nodes.len())
            .filter(|i| remaining[*i] == 0)
            .rev()
            .collect();
        while let Some(n) = ready.pop() {
            order.push(n);
            for &m in outgoing[n].iter().rev() {
                remaining[m] -= 1;
                if remaining[m] == 0 {
                    ready.push(m);
                }
            }
        }
        if order.len() < nodes.len() {
            // Report one cycle: walk back along unresolved inputs.
            let stuck: BTreeSet<usize> = (0..nodes.len()).filter(|i| remaining[*i] > 0).collect();
            let start = stuck.first().copied().unwrap_or_default();
            let mut path = vec![start];
            let mut current = start;
            loop {
                let next = incoming[current]
                    .iter()
                    .copied()
                    .find(|f| stuck.contains(f));
                let Some(next) = next else { break };
                if let Some(pos) = path.iter().position(|p| *p == next) {
                    path = path[pos..].to_vec();
                    break;
                }
                path.push(next);
                current = next;
            }
            path.reverse();
            let names: Vec<String> = path.iter().map(|i| format!("`{}`", nodes[*i].id)).collect();
            let first = path[0];
            let port = nodes[first]
                .inputs
                .iter()
                .position(|s| matches!(s, Source::Edge { node, .. } if stuck.contains(node)))
                .and_then(|p| nodes[first].spec.as_ref().map(|s| s.inputs[p].name.clone()));
            let mut e = GraphError::new(
                ErrorKind::Cycle,
                &doc.path,
                format!(
                    "the edges form a cycle: {} -> {}; a node cannot depend on its own output, remove one of these edges",
                    names.join(" -> "),
                    names[0]
                ),
            )
            .at_node(&nodes[first].id)
            .at(doc.node_location(&nodes[first].id));
            if let Some(p) = port {
                e = e.at_port(p);
            }
            b.errors.push(e);
        }
    }

    // ---- types
    for &n in &order {
        resolve_node_types(&mut b, &mut nodes, n);
    }

    // ---- slots
    let mut slots: Vec<ResolvedSlot> = Vec::new();
    if doc.kind == GraphKind::SubGraph {
        let mut seen = BTreeSet::new();
        for o in &doc.sub_outputs {
            let at = doc.locate("name", &o.name);
            let Some(ty) = ValueType::parse(&o.ty).filter(|t| !t.is_handle()) else {
                b.errors.push(
                    GraphError::new(
                        ErrorKind::Invalid,
                        &doc.path,
                        format!(
                            "sub-graph output `{}` has type `{}`; outputs are float, vector2-4, matrix3/4 or boolean",
                            o.name, o.ty
                        ),
                    )
                    .at_port(&o.name)
                    .at(at),
                );
                continue;
            };
            if !seen.insert(o.name.clone()) {
                b.errors.push(
                    GraphError::new(
                        ErrorKind::Duplicate,
                        &doc.path,
                        format!("sub-graph output `{}` is declared twice", o.name),
                    )
                    .at_port(&o.name)
                    .at(at),
                );
                continue;
            }
            let slot = Slot {
                name: o.name.clone(),
                member: sanitize(&o.name),
                ty,
                stage: Stage::Fragment,
                default: match ty {
                    ValueType::Boolean => Value::Boolean(false),
                    t if t.is_matrix() => Value::matrix(t.matrix_dim().unwrap_or(4), &|_, _| 0.0),
                    ValueType::Gradient => Value::Gradient(Default::default()),
                    t => Value::splat(t, 0.0),
                },
                binding: None,
            };
            let value = match (&o.from, &o.value) {
                (Some(f), None) => OutputValue::Edge(f.clone()),
                (None, Some(v)) => OutputValue::Constant(v.clone()),
                (None, None) => {
                    b.errors.push(
                        GraphError::new(
                            ErrorKind::MissingInput,
                            &doc.path,
                            format!(
                                "sub-graph output `{}` needs `from` (an edge source `node.Port`) or a constant `value`",
                                o.name
                            ),
                        )
                        .at_port(&o.name)
                        .at(at),
                    );
                    continue;
                }
                _ => {
                    b.errors.push(
                        GraphError::new(
                            ErrorKind::Invalid,
                            &doc.path,
                            format!(
                                "sub-graph output `{}` has both `from` and `value`; keep one",
                                o.name
                            ),
                        )
                        .at_port(&o.name)
                        .at(at),
                    );
                    continue;
                }
            };
            let source = slot_source(&mut b, &nodes, &index, &slot, &value, "from");
            slots.push(ResolvedSlot {
                slot,
                source: Some(source),
            });
        }
    } else {
        let all = slots_for(doc.kind);
        // An unknown workflow is reported by the code generator; its default here is simple's.
        let workflow = crate::master::Workflow::parse(doc.settings.workflow.as_deref())
            .unwrap_or(crate::master::Workflow::Simple);
        for slot in &all {
            let mut slot = slot.clone();
            if doc.kind == GraphKind::Lit && slot.name == "Specular" {
                slot.default = workflow.specular_default();
            }
            slots.push(ResolvedSlot { slot, source: None });
        }
        for (name, value) in &doc.outputs {
            let canonical = crate::master::slot_alias(doc.kind, name);
            let Some(i) = slots.iter().position(|s| s.slot.name == canonical) else {
                let names: Vec<&str> = all.iter().map(|s| s.name.as_str()).collect();
                b.errors.push(
                    GraphError::new(
                        ErrorKind::UnknownSlot,
                        &doc.path,
                        format!(
                            "the {} master stack has no slot `{name}`; its slots are {}.{}",
                            doc.kind.name(),
                            names.join(", "),
                            suggest(name, names.iter().copied())
                        ),
                    )
                    .at_port(name)
                    .at(doc
                        .text
                        .find(&format!("\"{name}\""))
                        .map(|o| crate::format::line_col(&doc.text, o))),
                );
                continue;
            };
            let slot = slots[i].slot.clone();
            let source = slot_source(&mut b, &nodes, &index, &slot, value, name);
            slots[i].source = Some(source);
        }
    }

    // ---- sampler states that SamplerState nodes (here and in sub graphs) need
    let mut states: Vec<(String, String)> = nodes
        .iter()
        .filter_map(|n| n.spec.as_ref()?.sampler_state.clone())
        .collect();
    for sub in &subgraphs {
        states.extend(sub.sampler_states.iter().cloned());
    }
    let mut auto_samplers = Vec::new();
    for (filter, wrap) in states {
        let reference = format!("SamplerState_{filter}_{wrap}");
        let kind = PropertyKind::Sampler {
            filter: match filter.strip_prefix("Anisotropic") {
                Some(n) => SamplerFilter::Anisotropic(n.parse().unwrap_or(1)),
                None if filter == "Point" => SamplerFilter::Point,
                None => SamplerFilter::Linear,
            },
            wrap: match wrap.as_str() {
                "Clamp" => SamplerWrap::Clamp,
                "Mirror" => SamplerWrap::Mirror,
                _ => SamplerWrap::Repeat,
            },
        };
        match properties.iter().find(|p| p.reference == reference) {
            Some(p) if p.kind == kind => {}
            Some(_) => b.error(
                ErrorKind::Duplicate,
                None,
                Some(&reference),
                format!(
                    "property `{reference}` is not a {filter} / {wrap} sampler, but a SamplerState node needs that name; rename the property"
                ),
            ),
            None if auto_samplers.iter().any(|p: &PropertyDesc| p.reference == reference) => {}
            None => auto_samplers.push(PropertyDesc {
                display_name: reference.clone(),
                reference,
                kind,
            }),
        }
    }
    properties.extend(auto_samplers);

    // ---- texture constants that Texture2DAsset nodes (here and in sub graphs) need
    let mut assets: Vec<PropertyDesc> = nodes
        .iter()
        .filter_map(|n| n.spec.as_ref()?.texture_asset.clone())
        .collect();
    for sub in &subgraphs {
        assets.extend(sub.texture_assets.iter().cloned());
    }
    for asset in assets {
        if !properties.iter().any(|p| p.reference == asset.reference) {
            properties.push(asset);
        }
    }

    let errors = b.errors;
    (
        ResolvedGraph {
            doc,
            nodes,
            order,
            slots,
            properties,
            keywords,
            dropdowns,
            sub_inputs,
            subgraphs,
        },
        errors,
    )
}

/// Resolves a slot's source and checks its type.
fn slot_source(
    b: &mut Builder<'_>,
    nodes: &[ResolvedNode],
    index: &HashMap<String, usize>,
    slot: &Slot,
    value: &OutputValue,
    key: &str,
) -> Source {
    let doc = b.doc;
    match value {
        OutputValue::Constant(v) => match Value::from_json(v, slot.ty) {
            Ok(v) => Source::Constant(v),
            Err(m) => {
                b.errors.push(
                    GraphError::new(
                        ErrorKind::TypeMismatch,
                        &doc.path,
                        format!("slot `{}`: {m}", slot.name),
                    )
                    .at_port(&slot.name),
                );
                Source::Missing
            }
        },
        OutputValue::Edge(r) => {
            let at = doc.locate(key, r);
            let Some((node, port)) = split_ref(r) else {
                b.errors.push(
                    GraphError::new(
                        ErrorKind::Syntax,
                        &doc.path,
                        format!(
                            "slot `{}` is `{r}`; write `node.Port` or a constant",
                            slot.name
                        ),
                    )
                    .at_port(&slot.name)
                    .at(at),
                );
                return Source::Missing;
            };
            let Some(&i) = index.get(node) else {
                let ids: Vec<&str> = nodes.iter().map(|n| n.id.as_str()).collect();
                b.errors.push(
                    GraphError::new(
                        ErrorKind::UnknownPort,
                        &doc.path,
                        format!(
                            "slot `{}` reads `{r}`, but there is no node `{node}`.{}",
                            slot.name,
                            suggest(node, ids)
                        ),
                    )
                    .at_node(node)
                    .at_port(port)
                    .at(at),
                );
                return Source::Missing;
            };
            let Some(spec) = &nodes[i].spec else {
                return Source::Missing;
            };
            let Some(p) = spec.output(port_alias(port)) else {
                let names: Vec<&str> = spec.outputs.iter().map(|p| p.name.as_str()).collect();
                b.errors.push(
                    GraphError::new(
                        ErrorKind::UnknownPort,
                        &doc.path,
                        format!(
                            "`{}` nodes have no output port `{port}`; their outputs are {}.{}",
                            nodes[i].type_name,
                            names.join(", "),
                            suggest(port, names.iter().copied())
                        ),
                    )
                    .at_node(node)
                    .at_port(port)
                    .at(at),
                );
                return Source::Missing;
            };
            if nodes[i].typed {
                let from = nodes[i].output_types[p];
                if !from.converts_to(slot.ty) {
                    b.errors.push(
                        GraphError::new(
                            ErrorKind::TypeMismatch,
                            &doc.path,
                            format!(
                                "slot `{}` takes a {} but `{r}` is a {from}; connect a {} output",
                                slot.name, slot.ty, slot.ty
                            ),
                        )
                        .at_node(node)
                        .at_port(port)
                        .at(at),
                    );
                    return Source::Missing;
                }
            }
            Source::Edge { node: i, port: p }
        }
    }
}

/// Multiply's type rule: (A, B, Out).
fn multiply_types(
    a: ValueType,
    b: ValueType,
    a_counts: bool,
    b_counts: bool,
) -> Result<(ValueType, ValueType, ValueType), String> {
    use ValueType::*;
    let dim = |m: ValueType| m.matrix_dim().unwrap_or(4);
    match (a.is_matrix(), b.is_matrix()) {
        (false, false) => {
            let participants: Vec<ValueType> = [(a, a_counts), (b, b_counts)]
                .iter()
                .filter(|(_, c)| *c)
                .map(|(t, _)| *t)
                .collect();
            let t = resolve_dynamic_vector(&participants)
                .map_err(|bad| format!("Multiply takes vectors or matrices, not a {bad}"))?;
            Ok((t, t, t))
        }
        (true, true) => {
            let m = ValueType::matrix(dim(a).min(dim(b)));
            Ok((m, m, m))
        }
        (true, false) if b == Float => Ok((a, Float, a)),
        (false, true) if a == Float => Ok((Float, b, b)),
        (true, false) => {
            let v = ValueType::vector(dim(a));
            Ok((a, v, v))
        }
        (false, true) => {
            let v = ValueType::vector(dim(b));
            Ok((v, b, v))
        }
    }
}

/// Resolves the port types of node `n` (its sources are resolved).
fn resolve_node_types(b: &mut Builder<'_>, nodes: &mut [ResolvedNode], n: usize) {
    let Some(spec) = nodes[n].spec.clone() else {
        return;
    };
    let id = nodes[n].id.clone();
    // Source types and whether each input takes part in dynamic resolution.
    let mut source_types: Vec<Option<ValueType>> = Vec::new();
    let mut counts: Vec<bool> = Vec::new();
    let mut ok = true;
    for (i, port) in spec.inputs.iter().enumerate() {
        let (st, c) = match &nodes[n].inputs[i] {
            Source::Edge { node, port } => {
                if nodes[*node].typed {
                    (Some(nodes[*node].output_types[*port]), true)
                } else {
                    ok = false;
                    (None, false)
                }
            }
            Source::Constant(v) => (Some(v.ty()), nodes[n].explicit[i]),
            _ => match &port.default {
                PortDefault::Value(v) => (Some(v.ty()), false),
                PortDefault::Binding(bind) => (Some(bind.ty()), false),
                _ => (None, false),
            },
        };
        source_types.push(st);
        counts.push(c);
    }
    if !ok {
        return; // an upstream node failed; its error is reported
    }
    let input_port_name = |i: usize| spec.inputs[i].name.clone();
    // Dynamic type.
    let dynamic: Vec<(usize, ValueType)> = spec
        .inputs
        .iter()
        .enumerate()
        .filter(|(i, p)| p.ty == PortType::Dynamic && counts[*i])
        .filter_map(|(i, _)| source_types[i].map(|t| (i, t)))
        .collect();
    let ty = match resolve_dynamic_vector(&dynamic.iter().map(|(_, t)| *t).collect::<Vec<_>>()) {
        Ok(t) => t,
        Err(bad) => {
            let port = dynamic
                .iter()
                .find(|(_, t)| *t == bad)
                .map(|(i, _)| input_port_name(*i));
            b.error(
                ErrorKind::TypeMismatch,
                Some(&id),
                port.as_deref(),
                format!(
                    "this port takes a float or vector (dynamic vector), but its source is a {bad}; connect a float or vector output"
                ),
            );
            return;
        }
    };
    let mut mul: Option<(ValueType, ValueType, ValueType)> = None;
    if spec.inputs.iter().any(|p| p.ty == PortType::DynamicMatrix) {
        let a = source_types[0].unwrap_or(ValueType::Float);
        let bt = source_types[1].unwrap_or(ValueType::Float);
        for (i, t) in [a, bt].iter().enumerate() {
            if !(t.is_vector() || t.is_matrix()) {
                b.error(
                    ErrorKind::TypeMismatch,
                    Some(&id),
                    Some(&input_port_name(i)),
                    format!("Multiply takes floats, vectors or matrices, but this source is a {t}"),
                );
                return;
            }
        }
        match multiply_types(a, bt, counts[0], counts[1]) {
            Ok(t) => mul = Some(t),
            Err(m) => {
                b.error(ErrorKind::TypeMismatch, Some(&id), Some("A"), m);
                return;
            }
        }
    }
    let mut input_types = Vec::new();
    for (i, port) in spec.inputs.iter().enumerate() {
        let t = match port.ty {
            PortType::Fixed(t) => t,
            PortType::Dynamic => ty,
            PortType::DynamicMatrix => {
                // Set above whenever a port is DynamicMatrix.
                let (a, bt, _) =
                    mul.unwrap_or((ValueType::Float, ValueType::Float, ValueType::Float));
                if i == 0 {
                    a
                } else {
                    bt
                }
            }
            PortType::Any => source_types[i].unwrap_or(ValueType::Float),
            PortType::Appended => ValueType::Float,
        };
        input_types.push(t);
    }
    // Append: both inputs must be floats or vectors; the second is cut to what fits in 4.
    let mut appended = None;
    if spec.outputs.iter().any(|p| p.ty == PortType::Appended) {
        if let Some((i, bad)) = input_types.iter().enumerate().find(|(_, t)| !t.is_vector()) {
            b.error(
                ErrorKind::TypeMismatch,
                Some(&id),
                Some(&input_port_name(i)),
                format!("Append joins floats and vectors, but this source is a {bad}; connect a float or vector"),
            );
            return;
        }
        let wa = input_types[0].width().unwrap_or(1);
        let wb = input_types[1].width().unwrap_or(1);
        if wa < 4 {
            input_types[1] = ValueType::vector(wb.min(4 - wa));
        }
        appended = Some(ValueType::vector((wa + wb).min(4)));
    }
    let mut failed = false;
    for (i, port) in spec.inputs.iter().enumerate() {
        let want = input_types[i];
        match nodes[n].inputs[i].clone() {
            Source::Edge { node, port: p } => {
                let from = nodes[node].output_types[p];
                if !from.converts_to(want) {
                    let src = format!("{}.{}", nodes[node].id, nodes[node].output_name(p));
                    b.error(
                        ErrorKind::TypeMismatch,
                        Some(&id),
                        Some(&port.name),
                        format!(
                            "this port takes a {want} but `{src}` is a {from}; {}",
                            if want.is_handle() || from.is_handle() {
                                format!("connect {}", crate::types::example(want))
                            } else if want == ValueType::Boolean || from == ValueType::Boolean {
                                "booleans only connect to boolean ports (use Comparison to make one)".to_string()
                            } else {
                                "vectors and matrices do not convert into each other".to_string()
                            }
                        ),
                    );
                    failed = true;
                }
            }
            Source::Constant(v) => match v.convert(want) {
                Some(c) => nodes[n].inputs[i] = Source::Constant(c),
                None => {
                    b.error(
                        ErrorKind::TypeMismatch,
                        Some(&id),
                        Some(&port.name),
                        format!(
                            "the constant is a {} but this port takes a {want}; write {}",
                            v.ty(),
                            crate::types::example(want)
                        ),
                    );
                    failed = true;
                }
            },
            _ => match &port.default {
                PortDefault::Value(v) => {
                    nodes[n].inputs[i] = Source::Constant(v.convert(want).unwrap_or(*v));
                }
                PortDefault::Binding(bind) => nodes[n].inputs[i] = Source::Binding(*bind),
                PortDefault::TextureSampler => nodes[n].inputs[i] = Source::TextureSampler,
                PortDefault::Required => {
                    b.error(
                        ErrorKind::MissingInput,
                        Some(&id),
                        Some(&port.name),
                        format!(
                            "`{}` needs this input connected: {}",
                            nodes[n].type_name,
                            crate::types::example(want)
                        ),
                    );
                    failed = true;
                }
            },
        }
    }
    let output_types: Vec<ValueType> = spec
        .outputs
        .iter()
        .map(|p| match p.ty {
            PortType::Fixed(t) => t,
            PortType::Dynamic => ty,
            PortType::DynamicMatrix => mul.map_or(ValueType::Float, |m| m.2),
            PortType::Any => input_types.first().copied().unwrap_or(ValueType::Float),
            PortType::Appended => appended.unwrap_or(ValueType::Float),
        })
        .collect();
    // Code that depends on the resolved type (Swizzle's mask, say).
    let code_check = match &spec.code {
        Code::Exprs(f) => f(ty).err(),
        Code::Typed(f) => f(&input_types, output_types.first().copied().unwrap_or(ty)).err(),
        Code::Lines(f) => f(ty).err(),
        _ => None,
    };
    if let Some(m) = code_check {
        b.error(ErrorKind::Invalid, Some(&id), None, m);
        failed = true;
    }
    let node = &mut nodes[n];
    node.input_types = input_types;
    node.output_types = output_types;
    node.ty = ty;
    node.typed = !failed;
}

/// An enum keyword's entries and default entry, or why they are refused: 1 to
/// [`MAX_ENUM_ENTRIES`] entries with distinct names and reference suffixes, each making a valid
/// keyword `REFERENCE_SUFFIX`.
fn enum_entries(k: &crate::format::RawKeyword) -> Result<(Vec<KeywordEntry>, usize), String> {
    let r = &k.reference;
    let raw = k.entries.as_deref().unwrap_or(&[]);
    if raw.is_empty() {
        return Err(format!(
            "enum keyword `{r}` has no entries; give it `\"entries\": [{{\"name\": \"A\", \"reference\": \"A\"}}, ...]` (1 to {MAX_ENUM_ENTRIES})"
        ));
    }
    if raw.len() > MAX_ENUM_ENTRIES {
        return Err(format!(
            "enum keyword `{r}` has {} entries, more than Shader Graph's limit of {MAX_ENUM_ENTRIES}; split it into two keywords",
            raw.len()
        ));
    }
    let mut entries: Vec<KeywordEntry> = Vec::new();
    for (i, e) in raw.iter().enumerate() {
        if let Some(j) = raw[..i].iter().position(|o| o.name == e.name) {
            return Err(format!(
                "enum keyword `{r}` has two entries named `{}` (entries {} and {}); entry names must be unique",
                e.name,
                j + 1,
                i + 1
            ));
        }
        if let Some(j) = raw[..i].iter().position(|o| o.reference == e.reference) {
            return Err(format!(
                "enum keyword `{r}` has two entries with reference `{}` (entries {} and {}); entry references must be unique",
                e.reference,
                j + 1,
                i + 1
            ));
        }
        if e.name.trim().is_empty() {
            return Err(format!(
                "entry {} of enum keyword `{r}` has an empty name",
                i + 1
            ));
        }
        let keyword = format!("{r}_{}", e.reference);
        if e.reference.is_empty()
            || !e
                .reference
                .chars()
                .all(|c| c.is_ascii_uppercase() || c.is_ascii_digit() || c == '_')
            || !penumbra_shader::variant::is_valid_keyword(&keyword)
        {
            return Err(format!(
                "entry `{}` of enum keyword `{r}` has reference `{}`; a reference suffix is UPPER_SNAKE_CASE (capital letters, digits, `_`), e.g. `LOW`",
                e.name, e.reference
            ));
        }
        entries.push(KeywordEntry {
            name: e.name.clone(),
            keyword,
        });
    }
    let default = match &k.default {
        None => 0,
        Some(serde_json::Value::Number(n)) => match n.as_u64() {
            Some(i) if (i as usize) < entries.len() => i as usize,
            _ => {
                return Err(format!(
                    "enum keyword `{r}` has default {n}; an index is 0 to {}",
                    entries.len() - 1
                ))
            }
        },
        Some(serde_json::Value::String(d)) => {
            match raw.iter().position(|e| &e.name == d || &e.reference == d) {
                Some(i) => i,
                None => {
                    let names: Vec<&str> = raw.iter().map(|e| e.name.as_str()).collect();
                    return Err(format!(
                        "enum keyword `{r}` has default `{d}`, which is no entry; its entries are {}",
                        names.join(", ")
                    ));
                }
            }
        }
        Some(other) => {
            return Err(format!(
                "enum keyword `{r}` has default {other}; give an entry's name, reference or index"
            ))
        }
    };
    Ok((entries, default))
}

/// Builds a node's spec (special nodes need the graph), reporting errors.
#[allow(clippy::too_many_arguments)]
fn build_node(
    raw: &RawNode,
    doc: &GraphDocument,
    properties: &[PropertyDesc],
    keywords: &[Keyword],
    dropdowns: &[Dropdown],
    sub_inputs: &[SubInput],
    loader: &mut Loader<'_>,
    errors: &mut Vec<GraphError>,
    subgraphs: &mut Vec<Arc<SubGraphFunction>>,
) -> Option<NodeSpec> {
    let err = |kind: ErrorKind, port: Option<&str>, message: String| {
        let mut e = GraphError::new(kind, &doc.path, message)
            .at_node(&raw.id)
            .at(doc.node_location(&raw.id));
        if let Some(p) = port {
            e = e.at_port(p);
        }
        e
    };
    let Some(def) = node_def(&raw.ty) else {
        let names: Vec<&str> = crate::nodes::library().iter().map(|d| d.name).collect();
        let spaced = raw.ty.replace(' ', "");
        let hint = if names.contains(&spaced.as_str()) {
            format!(" Node types are written without spaces: `{spaced}`.")
        } else if let Some(unity) = raw.ty.strip_prefix("Unity.") {
            format!(
                " It is a placeholder `penumbra graph import` left for Unity's `{unity}` node, which Penumbra does not have (see the import report and docs/unity-import.md): rebuild it from Penumbra nodes, or re-import once the node library has it."
            )
        } else {
            suggest(&raw.ty, names.iter().copied())
        };
        errors.push(err(
            ErrorKind::UnknownNodeType,
            None,
            format!(
                "unknown node type `{}`.{hint} docs/nodes.md lists every node",
                raw.ty
            ),
        ));
        return None;
    };
    for key in raw.settings.keys() {
        // `uv_channel` belongs to every node with a UV-bound port; checked once it is built.
        let uv_setting = key == UV_CHANNEL_SETTING
            && !matches!(
                def.name,
                "Property"
                    | "Keyword"
                    | "CustomFunction"
                    | "SubGraph"
                    | "Dropdown"
                    | "BranchOnInputConnection"
            );
        if !def.settings.contains(&key.as_str()) && !uv_setting {
            errors.push(err(
                ErrorKind::Invalid,
                Some(key),
                format!(
                    "`{}` nodes have no setting `{key}`; {}.{}",
                    def.name,
                    if def.settings.is_empty() {
                        "they have no settings".to_string()
                    } else {
                        format!("their settings are {}", def.settings.join(", "))
                    },
                    suggest(key, def.settings.iter().copied())
                ),
            ));
            return None;
        }
    }
    let settings = Settings::new(&raw.settings);
    match def.name {
        "Property" => {
            let reference = match settings.required_string("property", "\"_Reference\"") {
                Ok(r) => r,
                Err(m) => {
                    errors.push(err(ErrorKind::UnknownProperty, Some("property"), m));
                    return None;
                }
            };
            if doc.kind == GraphKind::SubGraph {
                let Some(input) = sub_inputs.iter().find(|i| i.name == reference) else {
                    let names: Vec<&str> = sub_inputs.iter().map(|i| i.name.as_str()).collect();
                    errors.push(err(
                        ErrorKind::UnknownProperty,
                        Some("property"),
                        format!(
                            "this sub graph has no input `{reference}`; its inputs are {}.{}",
                            if names.is_empty() {
                                "none".into()
                            } else {
                                names.join(", ")
                            },
                            suggest(reference, names.iter().copied())
                        ),
                    ));
                    return None;
                };
                let out = crate::nodes::PortSpec::new(
                    "Out",
                    PortType::Fixed(input.ty),
                    PortDefault::Required,
                );
                let code = if input.ty.is_handle() {
                    Code::Handle {
                        expr: input.param.clone(),
                        sampler: input
                            .ty
                            .is_texture()
                            .then(|| format!("{}_sampler", input.param)),
                    }
                } else {
                    Code::expr(&input.param)
                };
                let name = input.name.clone();
                let default = input.default;
                return Some(NodeSpec::new(vec![], vec![out], code).eval(move |a| {
                    a.ctx
                        .properties
                        .get(&name)
                        .copied()
                        .or(default)
                        .map(|v| vec![v])
                        .ok_or_else(|| format!("input `{name}` has no value"))
                }));
            }
            let Some(p) = properties
                .iter()
                .find(|p| p.reference == reference)
                .or_else(|| properties.iter().find(|p| p.display_name == reference))
            else {
                let names: Vec<&str> = properties.iter().map(|p| p.reference.as_str()).collect();
                errors.push(err(
                    ErrorKind::UnknownProperty,
                    Some("property"),
                    format!(
                        "there is no property `{reference}`; the properties are {}.{}",
                        if names.is_empty() {
                            "none".into()
                        } else {
                            names.join(", ")
                        },
                        suggest(reference, names.iter().copied())
                    ),
                ));
                return None;
            };
            let ty = property_type(&p.kind);
            let out =
                crate::nodes::PortSpec::new("Out", PortType::Fixed(ty), PortDefault::Required);
            let code = match ty {
                ValueType::Texture2D | ValueType::Cubemap => Code::Handle {
                    expr: p.reference.clone(),
                    sampler: Some(penumbra_shader::MaterialLayout::texture_sampler_name(
                        &p.reference,
                    )),
                },
                ValueType::Sampler => Code::Handle {
                    expr: p.reference.clone(),
                    sampler: None,
                },
                _ => Code::expr(&format!("material.{}", p.reference)),
            };
            let reference = p.reference.clone();
            let default = property_value(&p.kind);
            Some(
                NodeSpec::new(vec![], vec![out], code).eval(move |a: &EvalArgs<'_>| {
                    a.ctx
                        .properties
                        .get(&reference)
                        .copied()
                        .or(default)
                        .map(|v| vec![v])
                        .ok_or_else(|| format!("property `{reference}` is a texture or sampler"))
                }),
            )
        }
        "Keyword" => {
            let reference = match settings.required_string("keyword", "\"KEYWORD_ON\"") {
                Ok(r) => r,
                Err(m) => {
                    errors.push(err(ErrorKind::UnknownKeyword, Some("keyword"), m));
                    return None;
                }
            };
            let Some(k) = keywords
                .iter()
                .find(|k| k.reference == reference)
                .or_else(|| keywords.iter().find(|k| k.name == reference))
            else {
                let names: Vec<&str> = keywords.iter().map(|k| k.reference.as_str()).collect();
                errors.push(err(
                    ErrorKind::UnknownKeyword,
                    Some("keyword"),
                    format!(
                        "there is no keyword `{reference}`; declare it under `keywords` (the keywords are {}).{}",
                        if names.is_empty() { "none".into() } else { names.join(", ") },
                        suggest(reference, names.iter().copied())
                    ),
                ));
                return None;
            };
            Some(keyword_node(k))
        }
        "CustomFunction" => match crate::custom::build(raw, doc, loader.files) {
            Ok(s) => Some(s),
            Err(e) => {
                errors.push(e);
                None
            }
        },
        "SubGraph" => {
            let file = match settings.required_string("graph", "\"my.subgraph.json\"") {
                Ok(f) => f,
                Err(m) => {
                    errors.push(err(ErrorKind::SubGraph, Some("graph"), m));
                    return None;
                }
            };
            let path = doc.dir().join(file);
            let function = loader.subgraph(&path, doc, &raw.id, errors)?;
            if !subgraphs.iter().any(|s| Arc::ptr_eq(s, &function)) {
                subgraphs.push(function.clone());
            }
            let per_light = match settings.boolean("per_light", false) {
                Ok(b) => b,
                Err(m) => {
                    errors.push(err(ErrorKind::Invalid, Some("per_light"), m));
                    return None;
                }
            };
            if per_light {
                if doc.kind == GraphKind::SubGraph {
                    errors.push(err(
                        ErrorKind::SubGraph,
                        Some("per_light"),
                        "a per-light SubGraph node (the Custom Lighting stage) works in lit and unlit graphs, not inside a sub graph; move it to the graph that uses this one".into(),
                    ));
                    return None;
                }
                if let Err(m) = crate::subgraph::check_light_inputs(&function) {
                    errors.push(err(ErrorKind::SubGraph, Some("per_light"), m));
                    return None;
                }
            }
            match dropdown_choices(&function.graph.dropdowns, settings.get("dropdowns")) {
                Ok(choices) => Some(if per_light {
                    function.per_light_node_spec(choices)
                } else {
                    function.node_spec(choices)
                }),
                Err(m) => {
                    errors.push(err(ErrorKind::Invalid, Some("dropdowns"), m));
                    None
                }
            }
        }
        "Dropdown" | "BranchOnInputConnection" if doc.kind != GraphKind::SubGraph => {
            errors.push(err(
                ErrorKind::Invalid,
                None,
                format!(
                    "`{}` nodes work only in sub graphs: the SubGraph node that uses the sub graph makes the choice; in a lit or unlit graph use a Keyword or Branch node",
                    def.name
                ),
            ));
            None
        }
        "Dropdown" => {
            let name = match settings.required_string("dropdown", "\"Mode\"") {
                Ok(r) => r,
                Err(m) => {
                    errors.push(err(ErrorKind::Invalid, Some("dropdown"), m));
                    return None;
                }
            };
            let Some(index) = dropdowns.iter().position(|d| d.name == name) else {
                let names: Vec<&str> = dropdowns.iter().map(|d| d.name.as_str()).collect();
                errors.push(err(
                    ErrorKind::Invalid,
                    Some("dropdown"),
                    format!(
                        "this sub graph has no dropdown `{name}`; declare it under `dropdowns` (the dropdowns are {}).{}",
                        if names.is_empty() { "none".into() } else { names.join(", ") },
                        suggest(name, names.iter().copied())
                    ),
                ));
                return None;
            };
            let d = &dropdowns[index];
            Some(choice_node(
                d.entries.iter().map(String::as_str).collect(),
                Choice::Dropdown {
                    index,
                    default: d.default,
                },
            ))
        }
        "BranchOnInputConnection" => {
            let name = match settings.required_string("input", "\"Color\"") {
                Ok(r) => r,
                Err(m) => {
                    errors.push(err(ErrorKind::Invalid, Some("input"), m));
                    return None;
                }
            };
            let Some(input) = sub_inputs.iter().position(|i| i.name == name) else {
                let names: Vec<&str> = sub_inputs.iter().map(|i| i.name.as_str()).collect();
                errors.push(err(
                    ErrorKind::Invalid,
                    Some("input"),
                    format!(
                        "this sub graph has no input `{name}`; its inputs are {}.{}",
                        if names.is_empty() {
                            "none".into()
                        } else {
                            names.join(", ")
                        },
                        suggest(name, names.iter().copied())
                    ),
                ));
                return None;
            };
            Some(choice_node(
                vec!["Connected", "NotConnected"],
                Choice::Connection { input },
            ))
        }
        _ => match (def.build)(&settings).and_then(|spec| uv_channel(spec, def.name, &settings)) {
            Ok(mut spec) => {
                if let Some(asset) = spec.texture_asset.take() {
                    let setting = match asset.kind {
                        PropertyKind::Cubemap { .. } => "cubemap",
                        _ => "texture",
                    };
                    match texture_asset(asset, doc, loader) {
                        Ok(asset) => {
                            spec.code = Code::Handle {
                                expr: asset.reference.clone(),
                                sampler: Some(
                                    penumbra_shader::MaterialLayout::texture_sampler_name(
                                        &asset.reference,
                                    ),
                                ),
                            };
                            spec.texture_asset = Some(asset);
                        }
                        Err(m) => {
                            errors.push(err(ErrorKind::Io, Some(setting), m));
                            return None;
                        }
                    }
                }
                Some(spec)
            }
            Err(m) => {
                errors.push(err(ErrorKind::Invalid, None, m));
                None
            }
        },
    }
}

/// A Texture 2D Asset node's hidden property: its file resolved against the graph's folder
/// (it must exist) and a reference named after the file and colour space, so nodes naming the
/// same texture share one binding.
fn texture_asset(
    mut asset: PropertyDesc,
    doc: &GraphDocument,
    loader: &Loader<'_>,
) -> Result<PropertyDesc, String> {
    let (setting, prefix) = match asset.kind {
        PropertyKind::Cubemap { .. } => ("cubemap", "_CubemapAsset"),
        _ => ("texture", "_Texture2DAsset"),
    };
    let written: Vec<String> = texture_files(&asset.kind)
        .iter()
        .map(|p| p.display().to_string())
        .collect();
    match &mut asset.kind {
        PropertyKind::Texture2D { default, .. } | PropertyKind::Cubemap { default } => {
            resolve_texture_paths(default, doc)
        }
        _ => {}
    }
    for (path, written) in texture_files(&asset.kind).iter().zip(&written) {
        if !loader.files.exists(path) {
            return Err(format!(
                "setting `{setting}` names `{written}`, which does not exist at {}; the path is relative to the graph file",
                path.display()
            ));
        }
    }
    let key = format!("{:?}", asset.kind);
    // FNV-1a: a stable name for the same file in every compile.
    let hash = key.bytes().fold(0xcbf2_9ce4_8422_2325u64, |h, b| {
        (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3)
    });
    asset.reference = format!("{prefix}_{hash:016x}");
    Ok(asset)
}

/// The image files a texture or cubemap property's default names.
fn texture_files(kind: &PropertyKind) -> Vec<&PathBuf> {
    match kind {
        PropertyKind::Texture2D { default, .. } | PropertyKind::Cubemap { default } => {
            match default {
                TextureDefault::File(path) => vec![path],
                TextureDefault::Faces(paths) => paths.iter().collect(),
                _ => Vec::new(),
            }
        }
        _ => Vec::new(),
    }
}

/// Resolves a texture default's paths against the graph's folder.
fn resolve_texture_paths(default: &mut TextureDefault, doc: &GraphDocument) {
    match default {
        TextureDefault::File(path) => *path = crate::normalize_path(&doc.dir().join(&*path)),
        TextureDefault::Faces(paths) => {
            for path in paths.iter_mut() {
                *path = crate::normalize_path(&doc.dir().join(&*path));
            }
        }
        _ => {}
    }
}

/// A SubGraph node's `dropdowns` setting (`{"Mode": "B"}`) as the option of each of the sub
/// graph's dropdowns (the default where it does not choose).
fn dropdown_choices(
    dropdowns: &[Dropdown],
    setting: Option<&serde_json::Value>,
) -> Result<Vec<usize>, String> {
    let mut choices: Vec<usize> = dropdowns.iter().map(|d| d.default).collect();
    let Some(setting) = setting else {
        return Ok(choices);
    };
    let Some(map) = setting.as_object() else {
        return Err(format!(
            "setting `dropdowns` must be an object of dropdown name to option, e.g. {{\"Mode\": \"B\"}}; found {}",
            crate::types::json_kind(setting)
        ));
    };
    let names: Vec<&str> = dropdowns.iter().map(|d| d.name.as_str()).collect();
    for (name, option) in map {
        let Some(i) = dropdowns.iter().position(|d| &d.name == name) else {
            return Err(format!(
                "the sub graph has no dropdown `{name}`; its dropdowns are {}.{}",
                if names.is_empty() {
                    "none".into()
                } else {
                    names.join(", ")
                },
                suggest(name, names.iter().copied())
            ));
        };
        let d = &dropdowns[i];
        let Some(o) = option
            .as_str()
            .and_then(|o| d.entries.iter().position(|e| e == o))
        else {
            return Err(format!(
                "dropdown `{name}` has no option {option}; its options are {}",
                d.entries.join(", ")
            ));
        };
        choices[i] = o;
    }
    Ok(choices)
}

/// A Dropdown or Branch On Input Connection node: inputs `ports`, the output the one `choice`
/// picks (a compile-time choice of the SubGraph node's call; the defaults outside one).
fn choice_node(ports: Vec<&str>, choice: Choice) -> NodeSpec {
    let inputs = ports
        .iter()
        .map(|name| {
            crate::nodes::PortSpec::new(
                name,
                PortType::Dynamic,
                PortDefault::Value(Value::Float(0.0)),
            )
        })
        .collect();
    let out = vec![crate::nodes::PortSpec::new(
        "Out",
        PortType::Dynamic,
        PortDefault::Required,
    )];
    NodeSpec::new(inputs, out, Code::Choice(choice)).eval(move |a| {
        let i = crate::nodes::SubCall::pick(a.ctx.sub_call.as_ref(), choice);
        a.inputs
            .get(i)
            .copied()
            .map(|v| vec![v])
            .ok_or_else(|| format!("no input {i}"))
    })
}

/// A Keyword node's spec: a boolean keyword's On and Off inputs, or one input per entry of an
/// enum keyword (named by the entries' display names); the output is the input of the enabled
/// keyword (CPU: the material's keywords when given, else the keyword's default).
fn keyword_node(k: &Keyword) -> NodeSpec {
    let port = |name: &str, v: f32| {
        crate::nodes::PortSpec::new(name, PortType::Dynamic, PortDefault::Value(Value::Float(v)))
    };
    let out = vec![crate::nodes::PortSpec::new(
        "Out",
        PortType::Dynamic,
        PortDefault::Required,
    )];
    if !k.is_enum() {
        let reference = k.reference.clone();
        let default = k.default;
        return NodeSpec::new(
            vec![port("On", 1.0), port("Off", 0.0)],
            out,
            Code::Keyword {
                reference: reference.clone(),
                conditions: vec![reference.clone()],
            },
        )
        .eval(move |a| {
            let on = match &a.ctx.keywords {
                Some(list) => list.contains(&reference),
                None => default,
            };
            Ok(vec![if on { a.inputs[0] } else { a.inputs[1] }])
        });
    }
    let entries: Vec<String> = k.entries.iter().map(|e| e.keyword.clone()).collect();
    enum_keyword_node(
        &k.reference,
        k.entries.iter().map(|e| e.name.as_str()).collect(),
        entries,
        k.default_entry,
    )
}

/// A node that outputs the input of the enabled entry of an enum keyword: inputs named
/// `ports`, entry keywords `entries` (same order). CPU: the first entry the given keywords
/// enable, else the first entry when keywords are given (the variant a material without any of
/// them draws), else entry `default`.
pub(crate) fn enum_keyword_node(
    reference: &str,
    ports: Vec<&str>,
    entries: Vec<String>,
    default: usize,
) -> NodeSpec {
    let inputs = ports
        .iter()
        .map(|name| {
            crate::nodes::PortSpec::new(
                name,
                PortType::Dynamic,
                PortDefault::Value(Value::Float(0.0)),
            )
        })
        .collect();
    let out = vec![crate::nodes::PortSpec::new(
        "Out",
        PortType::Dynamic,
        PortDefault::Required,
    )];
    let conditions = entries[..entries.len().saturating_sub(1)].to_vec();
    NodeSpec::new(
        inputs,
        out,
        Code::Keyword {
            reference: reference.to_string(),
            conditions,
        },
    )
    .eval(move |a| {
        let active = match &a.ctx.keywords {
            Some(list) => entries.iter().position(|e| list.contains(e)).unwrap_or(0),
            None => default,
        };
        a.inputs
            .get(active)
            .copied()
            .map(|v| vec![v])
            .ok_or_else(|| format!("no input for entry {active}"))
    })
}

/// The setting that picks the UV set of a node's UV-bound ports (Unity's UV channel dropdown
/// on an unconnected UV port).
pub const UV_CHANNEL_SETTING: &str = "uv_channel";

/// Applies a node's `uv_channel` setting to its UV0-bound ports.
fn uv_channel(mut spec: NodeSpec, node: &str, settings: &Settings<'_>) -> Result<NodeSpec, String> {
    if settings.get(UV_CHANNEL_SETTING).is_none() {
        return Ok(spec);
    }
    let bound: Vec<usize> = (0..spec.inputs.len())
        .filter(|&i| spec.inputs[i].default == PortDefault::Binding(Binding::Uv0))
        .collect();
    if bound.is_empty() {
        return Err(format!(
            "`{node}` nodes have no UV port, so no setting `{UV_CHANNEL_SETTING}`; remove it"
        ));
    }
    let channel = settings.choice(UV_CHANNEL_SETTING, crate::nodes::UV_CHANNELS, "UV0")?;
    let binding = match channel {
        "UV1" => Binding::Uv1,
        "UV2" => Binding::Uv2,
        "UV3" => Binding::Uv3,
        _ => Binding::Uv0,
    };
    for i in bound {
        spec.inputs[i].default = PortDefault::Binding(binding);
    }
    Ok(spec)
}

impl ResolvedGraph {
    /// The node with this id.
    pub fn node(&self, id: &str) -> Option<usize> {
        self.nodes.iter().position(|n| n.id == id)
    }

    /// The slot with this name.
    pub fn slot(&self, name: &str) -> Option<&ResolvedSlot> {
        self.slots.iter().find(|s| s.slot.name == name)
    }

    /// Evaluates output `port` of node `id` with the CPU references, reading input nodes from
    /// `ctx`. `Err` names the node that has no CPU reference (texture sampling, custom code).
    pub fn evaluate(&self, id: &str, port: &str, ctx: &EvalContext) -> Result<Value, String> {
        let n = self.node(id).ok_or_else(|| format!("no node `{id}`"))?;
        let spec = self.nodes[n]
            .spec
            .as_ref()
            .ok_or_else(|| format!("node `{id}` has errors"))?;
        let p = spec
            .output(port_alias(port))
            .ok_or_else(|| format!("node `{id}` has no output `{port}`"))?;
        let mut memo: HashMap<usize, Vec<Value>> = HashMap::new();
        let outs = self.eval_node(n, ctx, &mut memo)?;
        Ok(outs[p])
    }

    pub(crate) fn eval_node(
        &self,
        n: usize,
        ctx: &EvalContext,
        memo: &mut HashMap<usize, Vec<Value>>,
    ) -> Result<Vec<Value>, String> {
        if let Some(v) = memo.get(&n) {
            return Ok(v.clone());
        }
        let node = &self.nodes[n];
        let spec = node
            .spec
            .as_ref()
            .ok_or_else(|| format!("node `{}` has errors", node.id))?;
        if !node.typed {
            return Err(format!("node `{}` has type errors", node.id));
        }
        let eval = spec.eval.as_ref().ok_or_else(|| {
            format!(
                "node `{}` ({}) has no CPU reference: it samples a texture, uses derivatives or runs custom code",
                node.id, node.type_name
            )
        })?;
        let mut inputs = Vec::new();
        for (i, source) in node.inputs.iter().enumerate() {
            let want = node.input_types[i];
            let v = match source {
                Source::Edge { node: m, port } => {
                    let outs = self.eval_node(*m, ctx, memo)?;
                    outs[*port]
                }
                Source::Constant(v) => *v,
                Source::Binding(b) => ctx.binding(*b),
                Source::TextureSampler | Source::Missing => {
                    return Err(format!("node `{}` reads a texture or sampler", node.id))
                }
            };
            inputs.push(
                v.convert(want)
                    .ok_or_else(|| format!("cannot convert input {i} of `{}`", node.id))?,
            );
        }
        let connected: Vec<bool> = node
            .inputs
            .iter()
            .map(|s| matches!(s, Source::Edge { .. }))
            .collect();
        let out = eval(&EvalArgs {
            inputs: &inputs,
            ty: node.ty,
            ctx,
            connected: &connected,
        })
        .map_err(|m| format!("node `{}`: {m}", node.id))?;
        memo.insert(n, out.clone());
        Ok(out)
    }
}
