//! The node library: each node type is a small declarative description (ports with types and
//! defaults, settings, a WGSL template and a CPU reference of its formula).
//!
//! Node and port names are Unity Shader Graph's (without spaces); docs/nodes.md lists every node
//! with its formula and edge cases.

/// A node table entry: name, category, settings, builder.
macro_rules! node {
    ($name:literal, $cat:ident, [$($s:literal),*], $build:expr) => {
        NodeDef {
            name: $name,
            category: Category::$cat,
            settings: &[$($s),*],
            build: $build,
        }
    };
}

mod artistic;
mod environment;
mod keywords;
mod library;
mod math;
mod procedural;
mod scene;
mod utility;
mod uv;

use std::sync::Arc;

use crate::eval::EvalContext;
use crate::types::{Value, ValueType};

pub use keywords::SWITCH_MAX_CONDITIONS;
pub(crate) use library::cubemap_source;
pub use library::{choices, library, node_def, unpack_normal_rg, NodeDef, UV_CHANNELS};
pub use uv::{
    parallax_occlusion_mapping, parallax_offset, triplanar_blend, triplanar_normal, triplanar_uvs,
    triplanar_weights, PomInputs, FLT_EPS, TRIPLANAR_MAX_BLEND,
};

/// Node categories: the top level of Unity's Node Library (docs/nodes.md has one section each).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Category {
    /// Adjustment, blend, filter, mask, normal and colour-space nodes.
    Artistic,
    /// Split, combine, swizzle, flip, append.
    Channel,
    /// Constants, geometry, gradients, matrices, PBR values, properties, scene, textures.
    Input,
    /// Arithmetic, trigonometry, vectors, waves, derivatives, matrices.
    Math,
    /// Noise and shapes.
    Procedural,
    /// Logic, keywords, custom functions, sub graphs.
    Utility,
    /// UV transformations.
    Uv,
}

impl Category {
    /// Display name (Unity's).
    pub fn name(self) -> &'static str {
        match self {
            Category::Artistic => "Artistic",
            Category::Channel => "Channel",
            Category::Input => "Input",
            Category::Math => "Math",
            Category::Procedural => "Procedural",
            Category::Utility => "Utility",
            Category::Uv => "UV",
        }
    }
}

/// How a port's type is decided.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PortType {
    /// Always this type; connections convert (promote/truncate) into it.
    Fixed(ValueType),
    /// A dynamic vector: every `Dynamic` port of the node resolves to one float/vector type.
    Dynamic,
    /// Multiply's ports: a vector or a matrix, resolved by Multiply's rules.
    DynamicMatrix,
    /// Any type, passed through (Redirect): the output has the input's type.
    Any,
    /// Append's output: a float or vector as wide as its (`Any`, float or vector) inputs
    /// together, at most 4; the second input is truncated to what fits.
    Appended,
}

/// What an unconnected input port uses.
// A gradient constant makes `Value` large; node specs are built once per node, so the size
// costs nothing worth a box.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone, PartialEq)]
pub enum PortDefault {
    /// A constant (converted to the port's resolved type).
    Value(Value),
    /// A mesh or camera value, as Unity's port bindings (UV0, world normal, ...).
    Binding(Binding),
    /// The input must be connected.
    Required,
    /// A Sampler port: the sampler of the node's `Texture` input.
    TextureSampler,
}

/// Port bindings: values an unconnected port reads from the mesh or camera.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Binding {
    /// UV0 (vector2).
    Uv0,
    /// UV1 (vector2; UV0 on a mesh without a second set).
    Uv1,
    /// UV2 (vector2; UV0 on a mesh without a third set).
    Uv2,
    /// UV3 (vector2; UV0 on a mesh without a fourth set).
    Uv3,
    /// Object-space position (vector3).
    PositionOS,
    /// Object-space normal.
    NormalOS,
    /// Object-space tangent.
    TangentOS,
    /// World-space position.
    PositionWS,
    /// World-space normal (normalized).
    NormalWS,
    /// World-space view direction (normalized, towards the camera).
    ViewDirWS,
    /// Object-space view direction (normalized; Unity's Reflection Probe default).
    ViewDirOS,
    /// Screen Position in its default mode: (x / w, y / w, 0, 0), (0, 0) at the top-left.
    ScreenPosition,
}

impl Binding {
    /// The binding's type.
    pub fn ty(self) -> ValueType {
        match self {
            Binding::Uv0 | Binding::Uv1 | Binding::Uv2 | Binding::Uv3 => ValueType::Vector2,
            Binding::ScreenPosition => ValueType::Vector4,
            _ => ValueType::Vector3,
        }
    }

    /// Name for docs ("UV0", "World Space Normal").
    pub fn name(self) -> &'static str {
        match self {
            Binding::Uv0 => "UV0",
            Binding::Uv1 => "UV1",
            Binding::Uv2 => "UV2",
            Binding::Uv3 => "UV3",
            Binding::PositionOS => "Object Space Position",
            Binding::NormalOS => "Object Space Normal",
            Binding::TangentOS => "Object Space Tangent",
            Binding::PositionWS => "World Space Position",
            Binding::NormalWS => "World Space Normal",
            Binding::ViewDirWS => "World Space View Direction",
            Binding::ViewDirOS => "Object Space View Direction",
            Binding::ScreenPosition => "Screen Position",
        }
    }
}

/// One port.
#[derive(Debug, Clone, PartialEq)]
pub struct PortSpec {
    /// Unity's port name (`A`, `UV`, `Out`, `RGBA`).
    pub name: String,
    /// Type rule.
    pub ty: PortType,
    /// Default when unconnected (inputs only).
    pub default: PortDefault,
}

impl PortSpec {
    /// An input or output port.
    pub fn new(name: &str, ty: PortType, default: PortDefault) -> PortSpec {
        PortSpec {
            name: name.to_string(),
            ty,
            default,
        }
    }
}

/// Fields of the per-stage `GraphInputs` struct that nodes read (`IN.uv0`, `IN.position_ws`).
/// The compiler fills only the fields a stage's nodes need, and passes only the interpolators
/// those fields need from the vertex to the fragment stage.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Field {
    /// Object-space position.
    PositionOS,
    /// World-space position.
    PositionWS,
    /// View-space position.
    PositionVS,
    /// Object-space normal.
    NormalOS,
    /// World-space normal (normalized).
    NormalWS,
    /// View-space normal.
    NormalVS,
    /// Object-space tangent.
    TangentOS,
    /// World-space tangent.
    TangentWS,
    /// View-space tangent.
    TangentVS,
    /// Object-space bitangent.
    BitangentOS,
    /// World-space bitangent.
    BitangentWS,
    /// View-space bitangent.
    BitangentVS,
    /// Object-space view direction.
    ViewDirOS,
    /// World-space view direction (normalized, towards the camera).
    ViewDirWS,
    /// View-space view direction.
    ViewDirVS,
    /// Tangent-space view direction.
    ViewDirTS,
    /// UV0 as a vector4 (u, v, 0, 0).
    Uv0,
    /// Raw screen position (clip xy remapped to [0, w], y down; z; w).
    ScreenPosition,
    /// Whether the fragment's triangle faces the camera (fragment stage only).
    FrontFace,
    /// UV1 as a vector4 (u, v, 0, 0).
    Uv1,
    /// UV2 as a vector4.
    Uv2,
    /// UV3 as a vector4.
    Uv3,
    /// Vertex colour (glTF COLOR_0; white when the mesh has none).
    VertexColor,
    /// The vertex's index in its mesh, as a float (flat in the fragment stage: the
    /// triangle's provoking vertex).
    VertexId,
}

impl Field {
    /// Whether the vertex stage reads this field from the second vertex stream
    /// (`penumbra::globals::ExtraAttributes`).
    pub fn extra_stream(self) -> bool {
        matches!(
            self,
            Field::Uv1 | Field::Uv2 | Field::Uv3 | Field::VertexColor
        )
    }

    /// The struct member name.
    pub fn member(self) -> &'static str {
        match self {
            Field::PositionOS => "position_os",
            Field::PositionWS => "position_ws",
            Field::PositionVS => "position_vs",
            Field::NormalOS => "normal_os",
            Field::NormalWS => "normal_ws",
            Field::NormalVS => "normal_vs",
            Field::TangentOS => "tangent_os",
            Field::TangentWS => "tangent_ws",
            Field::TangentVS => "tangent_vs",
            Field::BitangentOS => "bitangent_os",
            Field::BitangentWS => "bitangent_ws",
            Field::BitangentVS => "bitangent_vs",
            Field::ViewDirOS => "view_dir_os",
            Field::ViewDirWS => "view_dir_ws",
            Field::ViewDirVS => "view_dir_vs",
            Field::ViewDirTS => "view_dir_ts",
            Field::Uv0 => "uv0",
            Field::ScreenPosition => "screen_position",
            Field::FrontFace => "front_face",
            Field::Uv1 => "uv1",
            Field::Uv2 => "uv2",
            Field::Uv3 => "uv3",
            Field::VertexColor => "vertex_color",
            Field::VertexId => "vertex_id",
        }
    }

    /// The member's type.
    pub fn ty(self) -> ValueType {
        match self {
            Field::Uv0
            | Field::Uv1
            | Field::Uv2
            | Field::Uv3
            | Field::VertexColor
            | Field::ScreenPosition => ValueType::Vector4,
            Field::FrontFace => ValueType::Boolean,
            Field::VertexId => ValueType::Float,
            _ => ValueType::Vector3,
        }
    }
}

/// A WGSL generator: given the node's resolved dynamic type, the code (or why it cannot be
/// generated for that type).
pub type CodeFn = Arc<dyn Fn(ValueType) -> Result<String, String> + Send + Sync>;
/// A multi-output expression generator.
pub type ExprsFn = Arc<dyn Fn(ValueType) -> Result<Vec<String>, String> + Send + Sync>;

/// A generator that needs the resolved input types: (input types, first output type) to one
/// expression per output.
pub type TypedFn =
    Arc<dyn Fn(&[ValueType], ValueType) -> Result<Vec<String>, String> + Send + Sync>;

/// How a node's WGSL is written.
///
/// Templates substitute `{Port}` with the input port's expression (converted to the port's
/// resolved type), `{:T}` with the resolved dynamic type (`vec3<f32>`), `{@Port}` with an output
/// variable's name and `{$}` with a prefix for the node's temporaries; `{{` and `}}` are braces.
#[derive(Clone)]
pub enum Code {
    /// One expression per output, each bound to a `let`.
    Exprs(ExprsFn),
    /// As `Exprs`, from the resolved input types (Append).
    Typed(TypedFn),
    /// Statements that define every output with `let {@Port} = ...;`.
    Lines(CodeFn),
    /// A handle (texture or sampler) expression with the texture's own sampler; no `let`.
    Handle {
        /// The texture or sampler expression.
        expr: String,
        /// For a texture, its own sampler.
        sampler: Option<String>,
    },
    /// Redirect: the output is the input.
    PassThrough,
    /// A Keyword node (boolean or enum) or a Material Quality node: input `i` is the value
    /// when keyword `conditions[i]` is defined (tested in order), the last input when none is
    /// (`#ifdef C0 ... #else #ifdef C1 ... #else ... #endif #endif`, as Unity's
    /// `#if defined(...) #elif ... #else`). A boolean keyword has one condition (On, Off).
    Keyword {
        /// The keyword's reference (the name its declaration is found by).
        reference: String,
        /// The keywords tested, one fewer than the inputs.
        conditions: Vec<String>,
    },
    /// A compile-time choice inside a sub graph, made by the SubGraph node that calls it: the
    /// output is one input, the others are not generated.
    Choice(Choice),
    /// A Custom Function node (see `custom.rs`).
    Custom(Arc<crate::custom::CustomFunction>),
    /// A Sub Graph node.
    SubGraph(Arc<crate::subgraph::SubGraphFunction>),
}

impl std::fmt::Debug for Code {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Code::Exprs(_) => f.write_str("Exprs"),
            Code::Typed(_) => f.write_str("Typed"),
            Code::Lines(_) => f.write_str("Lines"),
            Code::Handle { expr, .. } => write!(f, "Handle({expr})"),
            Code::PassThrough => f.write_str("PassThrough"),
            Code::Keyword { reference, .. } => write!(f, "Keyword({reference})"),
            Code::Choice(c) => write!(f, "Choice({c:?})"),
            Code::Custom(c) => write!(f, "Custom({})", c.function),
            Code::SubGraph(s) => write!(f, "SubGraph({})", s.name),
        }
    }
}

impl Code {
    /// Fixed expressions.
    pub fn exprs(exprs: &[&str]) -> Code {
        let exprs: Vec<String> = exprs.iter().map(|s| s.to_string()).collect();
        Code::Exprs(Arc::new(move |_| Ok(exprs.clone())))
    }

    /// One fixed expression.
    pub fn expr(expr: &str) -> Code {
        Code::exprs(&[expr])
    }

    /// Fixed statements.
    pub fn lines(lines: &str) -> Code {
        let lines = lines.to_string();
        Code::Lines(Arc::new(move |_| Ok(lines.clone())))
    }
}

/// What picks the input of a [`Code::Choice`] node.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Choice {
    /// A Dropdown node: the sub graph's dropdown `index`, whose default option is `default`.
    Dropdown {
        /// The dropdown's index in the sub graph's `dropdowns`.
        index: usize,
        /// Its default option.
        default: usize,
    },
    /// A Branch On Input Connection node: `Connected` (input 0) when the SubGraph node
    /// connects the sub graph's input `input` (an index into its inputs), else `NotConnected`.
    Connection {
        /// The sub-graph input.
        input: usize,
    },
}

/// The compile-time choices of one SubGraph node's call: the option of each of the sub graph's
/// dropdowns and whether each of its inputs is connected. Equal calls share one WGSL function.
#[derive(Debug, Clone, Default, PartialEq, Eq, Hash)]
pub struct SubCall {
    /// The option chosen for each dropdown, in the sub graph's order.
    pub dropdowns: Vec<usize>,
    /// Whether each sub-graph input is connected on the SubGraph node.
    pub connected: Vec<bool>,
}

impl SubCall {
    /// The input a choice picks in this call (`None` when outside any call: the defaults, a
    /// dropdown's default option and `NotConnected`).
    pub fn pick(call: Option<&SubCall>, choice: Choice) -> usize {
        match choice {
            Choice::Dropdown { index, default } => call
                .and_then(|c| c.dropdowns.get(index).copied())
                .unwrap_or(default),
            Choice::Connection { input } => {
                if call.and_then(|c| c.connected.get(input).copied()) == Some(true) {
                    0
                } else {
                    1
                }
            }
        }
    }
}

/// Arguments of a CPU reference evaluation.
pub struct EvalArgs<'a> {
    /// Input values, in port order, converted to each port's resolved type.
    pub inputs: &'a [Value],
    /// The resolved dynamic type (float when the node has no dynamic ports).
    pub ty: ValueType,
    /// Mesh, camera and light values for input nodes.
    pub ctx: &'a EvalContext,
    /// Whether each input port is connected by an edge (Branch On Input Connection's rule).
    pub connected: &'a [bool],
}

/// A CPU reference of a node's formula: output values in port order.
pub type EvalFn = Arc<dyn Fn(&EvalArgs<'_>) -> Result<Vec<Value>, String> + Send + Sync>;

/// A node's description for one set of settings.
#[derive(Clone)]
pub struct NodeSpec {
    /// Input ports in order.
    pub inputs: Vec<PortSpec>,
    /// Output ports in order (the first is what a preview shows).
    pub outputs: Vec<PortSpec>,
    /// WGSL generation.
    pub code: Code,
    /// The CPU reference, `None` for nodes that sample textures or call user code.
    pub eval: Option<EvalFn>,
    /// Why the node is fragment-only (implicit-LOD sampling, derivatives), if it is.
    pub fragment_only: Option<String>,
    /// `GraphInputs` fields the node reads.
    pub requires: Vec<Field>,
    /// WGSL helper functions the code calls (see `helpers.rs`).
    pub helpers: Vec<&'static str>,
    /// A sampler state the node needs declared (SamplerState node): (filter, wrap) names.
    pub sampler_state: Option<(String, String)>,
    /// A texture constant the node needs declared as a hidden texture property (Texture 2D
    /// Asset): the library gives the file as written (relative to the graph); the compiler
    /// resolves it, names the property and points the node's handle at it.
    pub texture_asset: Option<penumbra_shader::PropertyDesc>,
    /// The node's `value` setting when its one output is that constant (Color, Boolean,
    /// Matrix3x3, Matrix4x4): uniform-constant previews read it from the material block.
    pub value_setting: Option<Value>,
    /// A SubGraph node's choice of option for each of its sub graph's dropdowns.
    pub dropdowns: Vec<usize>,
    /// A SubGraph node with `per_light`: the Custom Lighting stage. The sub graph runs once per
    /// light that reaches the pixel (the main light, then the cluster's additional lights),
    /// its light inputs bound to that light, and each output is the sum over the lights.
    pub per_light: bool,
}

impl std::fmt::Debug for NodeSpec {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("NodeSpec")
            .field("inputs", &self.inputs)
            .field("outputs", &self.outputs)
            .field("code", &self.code)
            .finish()
    }
}

impl NodeSpec {
    /// A spec with these ports and code, no CPU reference and no requirements.
    pub fn new(inputs: Vec<PortSpec>, outputs: Vec<PortSpec>, code: Code) -> NodeSpec {
        NodeSpec {
            inputs,
            outputs,
            code,
            eval: None,
            fragment_only: None,
            requires: Vec::new(),
            helpers: Vec::new(),
            sampler_state: None,
            texture_asset: None,
            value_setting: None,
            dropdowns: Vec::new(),
            per_light: false,
        }
    }

    /// Marks the node's output as its `value` setting `v` (see [`NodeSpec::value_setting`]).
    pub fn value_setting(mut self, v: Value) -> NodeSpec {
        self.value_setting = Some(v);
        self
    }

    /// Adds a CPU reference.
    pub fn eval(
        mut self,
        f: impl Fn(&EvalArgs<'_>) -> Result<Vec<Value>, String> + Send + Sync + 'static,
    ) -> NodeSpec {
        self.eval = Some(Arc::new(f));
        self
    }

    /// Adds required fields.
    pub fn requires(mut self, fields: &[Field]) -> NodeSpec {
        self.requires.extend_from_slice(fields);
        self
    }

    /// Adds helper functions.
    pub fn helpers(mut self, names: &[&'static str]) -> NodeSpec {
        self.helpers.extend_from_slice(names);
        self
    }

    /// Marks the node fragment-only.
    pub fn fragment_only(mut self, why: impl Into<String>) -> NodeSpec {
        self.fragment_only = Some(why.into());
        self
    }

    /// The input port with this name.
    pub fn input(&self, name: &str) -> Option<usize> {
        self.inputs.iter().position(|p| p.name == name)
    }

    /// The output port with this name.
    pub fn output(&self, name: &str) -> Option<usize> {
        self.outputs.iter().position(|p| p.name == name)
    }

    /// Whether any port is dynamic.
    pub fn has_dynamic(&self) -> bool {
        self.inputs
            .iter()
            .chain(&self.outputs)
            .any(|p| matches!(p.ty, PortType::Dynamic | PortType::DynamicMatrix))
    }
}

/// A node's settings (the plain fields of its JSON object besides `id`, `type`, `inputs`).
pub struct Settings<'a> {
    map: &'a serde_json::Map<String, serde_json::Value>,
}

impl<'a> Settings<'a> {
    /// Wraps a JSON object's settings.
    pub fn new(map: &'a serde_json::Map<String, serde_json::Value>) -> Self {
        Settings { map }
    }

    /// The raw value of a setting.
    pub fn get(&self, key: &str) -> Option<&'a serde_json::Value> {
        self.map.get(key)
    }

    /// The setting keys present.
    pub fn keys(&self) -> impl Iterator<Item = &'a String> {
        self.map.keys()
    }

    /// A string setting, `None` when absent.
    pub fn string(&self, key: &str) -> Result<Option<&'a str>, String> {
        match self.map.get(key) {
            None => Ok(None),
            Some(serde_json::Value::String(s)) => Ok(Some(s)),
            Some(other) => Err(format!(
                "setting `{key}` must be a string, found {}",
                crate::types::json_kind(other)
            )),
        }
    }

    /// A required string setting.
    pub fn required_string(&self, key: &str, what: &str) -> Result<&'a str, String> {
        self.string(key)?
            .ok_or_else(|| format!("setting `{key}` is missing; add `\"{key}\": {what}`"))
    }

    /// One of `options` (case-insensitive; `_`, `-` and spaces ignored), returned as written in
    /// `options`; `default` when absent.
    pub fn choice(
        &self,
        key: &str,
        options: &[&'static str],
        default: &'static str,
    ) -> Result<&'static str, String> {
        let Some(text) = self.string(key)? else {
            return Ok(default);
        };
        let norm = |s: &str| {
            s.chars()
                .filter(|c| !matches!(c, '_' | '-' | ' '))
                .collect::<String>()
                .to_lowercase()
        };
        options
            .iter()
            .find(|o| norm(o) == norm(text))
            .copied()
            .ok_or_else(|| {
                format!(
                    "setting `{key}` is `{text}`; expected one of {}.{}",
                    options
                        .iter()
                        .map(|o| format!("`{o}`"))
                        .collect::<Vec<_>>()
                        .join(", "),
                    crate::error::suggest(text, options.iter().copied())
                )
            })
    }

    /// A boolean setting.
    pub fn boolean(&self, key: &str, default: bool) -> Result<bool, String> {
        match self.map.get(key) {
            None => Ok(default),
            Some(serde_json::Value::Bool(b)) => Ok(*b),
            Some(other) => Err(format!(
                "setting `{key}` must be true or false, found {}",
                crate::types::json_kind(other)
            )),
        }
    }

    /// A constant setting of type `ty`.
    pub fn value(&self, key: &str, ty: ValueType, default: Value) -> Result<Value, String> {
        match self.map.get(key) {
            None => Ok(default),
            Some(v) => Value::from_json(v, ty).map_err(|e| format!("setting `{key}`: {e}")),
        }
    }
}

/// Substitutes a template: `{Port}` from `inputs`, `{@Port}` from `outputs`, `{:T}`, `{$}`.
/// `Err` names an unknown placeholder (a library bug).
pub fn substitute(
    template: &str,
    inputs: &dyn Fn(&str) -> Option<String>,
    outputs: &dyn Fn(&str) -> Option<String>,
    ty: ValueType,
    temp_prefix: &str,
) -> Result<String, String> {
    let mut out = String::with_capacity(template.len() + 32);
    let mut chars = template.char_indices().peekable();
    while let Some((i, c)) = chars.next() {
        match c {
            '{' if template[i + 1..].starts_with('{') => {
                chars.next();
                out.push('{');
            }
            '}' if template[i + 1..].starts_with('}') => {
                chars.next();
                out.push('}');
            }
            '{' => {
                let rest = &template[i + 1..];
                let end = rest
                    .find('}')
                    .ok_or_else(|| format!("unclosed placeholder in `{template}`"))?;
                let name = &rest[..end];
                let text = match name {
                    ":T" => ty.wgsl().to_string(),
                    "$" => temp_prefix.to_string(),
                    _ if name.starts_with('@') => outputs(&name[1..])
                        .ok_or_else(|| format!("unknown output `{name}` in `{template}`"))?,
                    _ => inputs(name)
                        .ok_or_else(|| format!("unknown input `{name}` in `{template}`"))?,
                };
                out.push_str(&text);
                for _ in 0..=end {
                    chars.next();
                }
            }
            _ => out.push(c),
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn substitution() {
        let inputs = |p: &str| match p {
            "A" => Some("a_Out".to_string()),
            "B" => Some("b_Out".to_string()),
            _ => None,
        };
        let outputs = |p: &str| (p == "Out").then(|| "n_Out".to_string());
        let s = substitute(
            "let {$}t = {A} + {B};\nlet {@Out} = {:T}({$}t);{{}}",
            &inputs,
            &outputs,
            ValueType::Vector3,
            "n__",
        )
        .unwrap();
        assert_eq!(
            s,
            "let n__t = a_Out + b_Out;\nlet n_Out = vec3<f32>(n__t);{}"
        );
        assert!(substitute("{C}", &inputs, &outputs, ValueType::Float, "").is_err());
    }

    #[test]
    fn choice_is_forgiving_about_case_and_separators() {
        let map: serde_json::Map<String, serde_json::Value> =
            serde_json::from_str(r#"{"space": "Absolute World", "bad": "wrld"}"#).unwrap();
        let s = Settings::new(&map);
        assert_eq!(
            s.choice("space", &["object", "world", "absolute_world"], "world"),
            Ok("absolute_world")
        );
        let e = s.choice("bad", &["object", "world"], "world").unwrap_err();
        assert!(e.contains("Did you mean `world`"), "{e}");
        assert_eq!(s.choice("missing", &["a"], "a"), Ok("a"));
    }
}
