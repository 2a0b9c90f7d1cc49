//! The node table. Formulas follow Unity Shader Graph's node reference (see docs/nodes.md);
//! each entry pairs the WGSL template with a CPU reference of the same formula.

use std::sync::Arc;

use glam::{Mat3, Mat4, Vec3, Vec4};

use super::{
    Binding, Category, Code, EvalArgs, Field, NodeSpec, PortDefault, PortSpec, PortType, Settings,
};
use crate::eval::{
    fract, hsv_to_rgb, linear_to_srgb, map1, map2, map3, pow_gpu, rgb_to_hsv, saturate, smoothstep,
    srgb_to_linear, step, v3, val3,
};
use crate::types::{Value, ValueType};
use penumbra_shader::{PropertyDesc, PropertyKind, TextureDefault, IDENTITY_TILING_OFFSET};

/// A node type of the library.
#[derive(Clone, Copy)]
pub struct NodeDef {
    /// Unity's node name without spaces (`FresnelEffect`).
    pub name: &'static str,
    /// Menu category.
    pub category: Category,
    /// The settings (plain JSON fields) the node accepts.
    pub settings: &'static [&'static str],
    /// Builds the node's ports and code for its settings. Special nodes (Property, Keyword,
    /// CustomFunction, SubGraph) are built by the compiler, which knows the graph.
    pub build: fn(&Settings<'_>) -> Result<NodeSpec, String>,
}

/// Every node type: this file's table, then the tables of the other node files.
pub fn library() -> &'static [NodeDef] {
    static ALL: std::sync::OnceLock<Vec<NodeDef>> = std::sync::OnceLock::new();
    ALL.get_or_init(|| {
        let mut all: Vec<NodeDef> = Vec::new();
        for table in [
            LIBRARY,
            super::math::NODES,
            super::uv::NODES,
            super::procedural::NODES,
            super::artistic::NODES,
            super::utility::NODES,
            super::keywords::NODES,
            super::scene::NODES,
            super::environment::NODES,
        ] {
            all.extend(table.iter().copied());
        }
        all
    })
}

/// The node type with this name.
pub fn node_def(name: &str) -> Option<&'static NodeDef> {
    library().iter().find(|d| d.name == name)
}

// ---- port helpers ---------------------------------------------------------------------------

pub(super) const F: ValueType = ValueType::Float;
pub(super) const V2: ValueType = ValueType::Vector2;
pub(super) const V3: ValueType = ValueType::Vector3;
pub(super) const V4: ValueType = ValueType::Vector4;

pub(super) fn dynv(name: &str, x: f32) -> PortSpec {
    PortSpec::new(name, PortType::Dynamic, PortDefault::Value(Value::Float(x)))
}
pub(super) fn fixed(name: &str, v: Value) -> PortSpec {
    PortSpec::new(name, PortType::Fixed(v.ty()), PortDefault::Value(v))
}
pub(super) fn float(name: &str, x: f32) -> PortSpec {
    fixed(name, Value::Float(x))
}
pub(super) fn vec3p(name: &str, v: [f32; 3]) -> PortSpec {
    fixed(name, Value::Vector3(v))
}
pub(super) fn bound(name: &str, b: Binding) -> PortSpec {
    PortSpec::new(name, PortType::Fixed(b.ty()), PortDefault::Binding(b))
}
pub(super) fn required(name: &str, ty: ValueType) -> PortSpec {
    PortSpec::new(name, PortType::Fixed(ty), PortDefault::Required)
}
pub(super) fn out(name: &str, ty: ValueType) -> PortSpec {
    PortSpec::new(name, PortType::Fixed(ty), PortDefault::Required)
}
pub(super) fn dout(name: &str) -> PortSpec {
    PortSpec::new(name, PortType::Dynamic, PortDefault::Required)
}

pub(super) fn unary(expr: &str, f: fn(f32) -> f32) -> NodeSpec {
    NodeSpec::new(vec![dynv("In", 0.0)], vec![dout("Out")], Code::expr(expr))
        .eval(move |a| Ok(vec![map1(&a.inputs[0], f)]))
}

pub(super) fn binary(
    a: (&str, f32),
    b: (&str, f32),
    expr: &str,
    f: fn(f32, f32) -> f32,
) -> NodeSpec {
    NodeSpec::new(
        vec![dynv(a.0, a.1), dynv(b.0, b.1)],
        vec![dout("Out")],
        Code::expr(expr),
    )
    .eval(move |a| Ok(vec![map2(&a.inputs[0], &a.inputs[1], f)]))
}

pub(super) fn ternary(
    ports: [(&str, f32); 3],
    expr: &str,
    f: fn(f32, f32, f32) -> f32,
) -> NodeSpec {
    NodeSpec::new(
        ports.iter().map(|(n, d)| dynv(n, *d)).collect(),
        vec![dout("Out")],
        Code::expr(expr),
    )
    .eval(move |a| Ok(vec![map3(&a.inputs[0], &a.inputs[1], &a.inputs[2], f)]))
}

/// A node with no inputs reading one `GraphInputs` field or uniform.
pub(super) fn input_node(outputs: Vec<PortSpec>, exprs: &[&str], fields: &[Field]) -> NodeSpec {
    NodeSpec::new(vec![], outputs, Code::exprs(exprs)).requires(fields)
}

fn field_eval(field: Field) -> impl Fn(&EvalArgs<'_>) -> Result<Vec<Value>, String> {
    move |a| Ok(vec![a.ctx.field(field)])
}

// ---- vector helpers for dynamic-width code ------------------------------------------------------

pub(super) fn dot_values(a: &Value, b: &Value) -> f32 {
    a.channels()
        .iter()
        .zip(b.channels())
        .map(|(x, y)| x * y)
        .sum()
}

pub(super) fn length_value(a: &Value) -> f32 {
    dot_values(a, a).sqrt()
}

// ---- spaces -----------------------------------------------------------------------------------

const SPACES: &[&str] = &["object", "world", "view", "tangent", "absolute_world"];
const SPACES3: &[&str] = &["object", "world", "view", "tangent"];
const CONVERSIONS: &[&str] = &["position", "direction", "normal"];
const COLOR_SPACES: &[&str] = &["rgb", "linear", "hsv"];
const COLOR_MODES: &[&str] = &["default", "hdr"];
const MATRICES: &[&str] = &[
    "model",
    "inverse_model",
    "view",
    "projection",
    "view_projection",
];
/// UV sets a mesh carries (glTF TEXCOORD_0..3); Unity's UV4-UV7 have no glTF counterpart here.
pub const UV_CHANNELS: &[&str] = &["UV0", "UV1", "UV2", "UV3"];
const SCREEN_MODES: &[&str] = &["default", "raw", "center", "tiled", "pixel"];
const TEXTURE_TYPES: &[&str] = &["default", "normal"];
/// Sample Texture 2D's Mip Sampling Mode (Unity's names).
const MIP_SAMPLING_MODES: &[&str] = &["Standard", "LOD", "Gradient", "Bias"];
const NORMAL_SPACES: &[&str] = &["tangent", "object"];
const FILTERS: &[&str] = &["Point", "Linear", "Trilinear"];
const WRAPS: &[&str] = &["Repeat", "Clamp", "Mirror"];
/// Sampler State's Anisotropic Filtering (Unity's options).
const ANISOTROPY: &[&str] = &["None", "x2", "x4", "x8", "x16"];
const RECIPROCAL_METHODS: &[&str] = &["default", "fast"];
const EXP_BASES: &[&str] = &["BaseE", "Base2"];
const LOG_BASES: &[&str] = &["BaseE", "Base2", "Base10"];
const NORMAL_BLEND_MODES: &[&str] = &["default", "reoriented"];
const HUE_RANGES: &[&str] = &["degrees", "normalized"];
const COMPARISONS: &[&str] = &[
    "Equal",
    "NotEqual",
    "Less",
    "LessOrEqual",
    "Greater",
    "GreaterOrEqual",
];

/// Every choice setting: (node type, setting, its options). The builders read the same lists,
/// and `choices_match_the_builders` checks this table against them.
pub(super) static CHOICES: &[(&str, &str, &[&str])] = &[
    ("Position", "space", SPACES),
    ("NormalVector", "space", SPACES3),
    ("TangentVector", "space", SPACES3),
    ("BitangentVector", "space", SPACES3),
    ("ViewDirection", "space", SPACES3),
    ("ViewVector", "space", SPACES3),
    ("Transform", "from", SPACES),
    ("Transform", "to", SPACES),
    ("Transform", "conversion", CONVERSIONS),
    ("ColorspaceConversion", "from", COLOR_SPACES),
    ("ColorspaceConversion", "to", COLOR_SPACES),
    ("Blend", "mode", BLEND_MODES),
    ("Color", "mode", COLOR_MODES),
    ("TransformationMatrix", "matrix", MATRICES),
    ("UV", "channel", UV_CHANNELS),
    ("ScreenPosition", "mode", SCREEN_MODES),
    ("SampleTexture2D", "texture_type", TEXTURE_TYPES),
    ("SampleTexture2D", "space", NORMAL_SPACES),
    ("SampleTexture2D", "mip_sampling_mode", MIP_SAMPLING_MODES),
    ("SampleTexture2DLOD", "texture_type", TEXTURE_TYPES),
    ("SampleTexture2DLOD", "space", NORMAL_SPACES),
    ("SamplerState", "filter", FILTERS),
    ("SamplerState", "wrap", WRAPS),
    ("SamplerState", "anisotropic_filtering", ANISOTROPY),
    ("Reciprocal", "method", RECIPROCAL_METHODS),
    ("Exponential", "base", EXP_BASES),
    ("Log", "base", LOG_BASES),
    ("NormalBlend", "mode", NORMAL_BLEND_MODES),
    ("NormalUnpack", "space", NORMAL_SPACES),
    ("Hue", "range", HUE_RANGES),
    ("Comparison", "operation", COMPARISONS),
];

/// The choice settings of a node type and their options, in table order.
pub fn choices(node: &str) -> Vec<(&'static str, &'static [&'static str])> {
    [
        CHOICES,
        super::math::CHOICES,
        super::uv::CHOICES,
        super::procedural::CHOICES,
        super::artistic::CHOICES,
        super::utility::CHOICES,
        super::keywords::CHOICES,
        super::scene::CHOICES,
    ]
    .iter()
    .flat_map(|t| t.iter())
    .filter(|(n, _, _)| *n == node)
    .map(|(_, k, o)| (*k, *o))
    .collect()
}

/// (expression, field) of a Position/Normal/Tangent/Bitangent/ViewDirection node in a space.
fn space_expr(vector: &str, space: &str) -> (&'static str, Option<Field>) {
    use Field::*;
    match (vector, space) {
        ("position", "object") => ("IN.position_os", Some(PositionOS)),
        ("position", "world" | "absolute_world") => ("IN.position_ws", Some(PositionWS)),
        ("position", "view") => ("IN.position_vs", Some(PositionVS)),
        ("position", _) => ("vec3<f32>(0.0)", None),
        ("normal", "object") => ("IN.normal_os", Some(NormalOS)),
        ("normal", "world" | "absolute_world") => ("IN.normal_ws", Some(NormalWS)),
        ("normal", "view") => ("IN.normal_vs", Some(NormalVS)),
        ("normal", _) => ("vec3<f32>(0.0, 0.0, 1.0)", None),
        ("tangent", "object") => ("IN.tangent_os", Some(TangentOS)),
        ("tangent", "world" | "absolute_world") => ("IN.tangent_ws", Some(TangentWS)),
        ("tangent", "view") => ("IN.tangent_vs", Some(TangentVS)),
        ("tangent", _) => ("vec3<f32>(1.0, 0.0, 0.0)", None),
        ("bitangent", "object") => ("IN.bitangent_os", Some(BitangentOS)),
        ("bitangent", "world" | "absolute_world") => ("IN.bitangent_ws", Some(BitangentWS)),
        ("bitangent", "view") => ("IN.bitangent_vs", Some(BitangentVS)),
        ("bitangent", _) => ("vec3<f32>(0.0, 1.0, 0.0)", None),
        ("view", "object") => ("IN.view_dir_os", Some(ViewDirOS)),
        ("view", "world" | "absolute_world") => ("IN.view_dir_ws", Some(ViewDirWS)),
        ("view", "view") => ("IN.view_dir_vs", Some(ViewDirVS)),
        ("view", _) => ("IN.view_dir_ts", Some(ViewDirTS)),
        _ => ("vec3<f32>(0.0)", None),
    }
}

/// The `GraphInputs` field of a UV channel (one of `UV_CHANNELS`).
pub(crate) fn uv_field(channel: &str) -> Field {
    match channel {
        "UV1" => Field::Uv1,
        "UV2" => Field::Uv2,
        "UV3" => Field::Uv3,
        _ => Field::Uv0,
    }
}

/// Unity's View Vector: from the point towards the camera, unnormalized (URP's
/// GetWorldSpaceViewDir), in the chosen space; directions transform by the 3x3 part.
fn view_vector_node(s: &Settings<'_>) -> Result<NodeSpec, String> {
    let space = s.choice("space", SPACES3, "world")?;
    let world = "transforms::world_space_view_vector(IN.position_ws)";
    let (expr, fields): (String, Vec<Field>) = match space {
        "object" => (
            format!("sg_mat3(globals::object.world_to_object) * {world}"),
            vec![Field::PositionWS],
        ),
        "view" => (
            format!("sg_mat3(globals::frame.view) * {world}"),
            vec![Field::PositionWS],
        ),
        "tangent" => (
            format!(
                "transpose(mat3x3<f32>(IN.tangent_ws, IN.bitangent_ws, IN.normal_ws)) * {world}"
            ),
            vec![
                Field::PositionWS,
                Field::TangentWS,
                Field::BitangentWS,
                Field::NormalWS,
            ],
        ),
        _ => (world.to_string(), vec![Field::PositionWS]),
    };
    Ok(input_node(vec![out("Out", V3)], &[expr.as_str()], &fields)
        .helpers(&["sg_mat3"])
        .eval(move |a| {
            let c = a.ctx;
            let w = c.view_vector_ws();
            let v = match space {
                "object" => Mat3::from_mat4(c.world_to_object()) * w,
                "view" => Mat3::from_mat4(c.view) * w,
                "tangent" => c.to_tangent(w),
                _ => w,
            };
            Ok(vec![val3(v)])
        }))
}

fn geometry_node(vector: &'static str, s: &Settings<'_>) -> Result<NodeSpec, String> {
    let spaces = if vector == "position" {
        SPACES
    } else {
        SPACES3
    };
    let space = s.choice("space", spaces, "world")?;
    let (expr, field) = space_expr(vector, space);
    let fields: Vec<Field> = field.into_iter().collect();
    let constant = match expr {
        "vec3<f32>(0.0)" => Some(Value::Vector3([0.0; 3])),
        "vec3<f32>(0.0, 0.0, 1.0)" => Some(Value::Vector3([0.0, 0.0, 1.0])),
        "vec3<f32>(1.0, 0.0, 0.0)" => Some(Value::Vector3([1.0, 0.0, 0.0])),
        "vec3<f32>(0.0, 1.0, 0.0)" => Some(Value::Vector3([0.0, 1.0, 0.0])),
        _ => None,
    };
    Ok(
        input_node(vec![out("Out", V3)], &[expr], &fields).eval(move |a| match (field, constant) {
            (Some(f), _) => Ok(vec![a.ctx.field(f)]),
            (None, Some(c)) => Ok(vec![c]),
            _ => Err("no value".into()),
        }),
    )
}

/// The Transform node: via world space. Positions are affine, directions use the 3x3 part and
/// normals the inverse transpose; directions and normals are normalized unless
/// `normalize: false`. Tangent-space positions are relative to the shaded point.
fn transform_node(s: &Settings<'_>) -> Result<NodeSpec, String> {
    let from = s.choice("from", SPACES, "object")?;
    let to = s.choice("to", SPACES, "world")?;
    let conversion = s.choice("conversion", CONVERSIONS, "position")?;
    let normalize = s.boolean("normalize", true)?;
    let canon = |sp: &'static str| if sp == "absolute_world" { "world" } else { sp };
    let (from, to) = (canon(from), canon(to));
    let mut fields: Vec<Field> = Vec::new();
    let mut helpers: Vec<&'static str> = Vec::new();
    let tbn = |fields: &mut Vec<Field>| {
        fields.extend([Field::TangentWS, Field::BitangentWS, Field::NormalWS]);
    };
    // Step 1: into world space.
    let to_world = match (from, conversion) {
        (f, _) if f == to => String::from("{In}"),
        ("world", _) => String::from("{In}"),
        ("object", "position") => "transforms::object_to_world_position({In})".into(),
        ("object", "direction") => {
            helpers.push("sg_mat3");
            "sg_mat3(globals::object.object_to_world) * {In}".into()
        }
        ("object", _) => {
            helpers.push("sg_mat3");
            "transpose(sg_mat3(globals::object.world_to_object)) * {In}".into()
        }
        ("view", "position") => {
            helpers.push("sg_view_to_world_position");
            "sg_view_to_world_position({In})".into()
        }
        ("view", _) => {
            helpers.push("sg_mat3");
            "transpose(sg_mat3(globals::frame.view)) * {In}".into()
        }
        (_, conv) => {
            tbn(&mut fields);
            if conv == "position" {
                fields.push(Field::PositionWS);
                "({In}.x * IN.tangent_ws + {In}.y * IN.bitangent_ws + {In}.z * IN.normal_ws + IN.position_ws)".into()
            } else {
                "({In}.x * IN.tangent_ws + {In}.y * IN.bitangent_ws + {In}.z * IN.normal_ws)".into()
            }
        }
    };
    // Step 2: out of world space.
    let expr = if from == to {
        "{In}".to_string()
    } else {
        let w = format!("{{{}w}}", "$");
        let from_world = match (to, conversion) {
            ("world", _) => w.clone(),
            ("object", "position") => {
                format!("(globals::object.world_to_object * vec4<f32>({w}, 1.0)).xyz")
            }
            ("object", "direction") => {
                helpers.push("sg_mat3");
                format!("sg_mat3(globals::object.world_to_object) * {w}")
            }
            ("object", _) => {
                helpers.push("sg_mat3");
                format!("transpose(sg_mat3(globals::object.object_to_world)) * {w}")
            }
            ("view", "position") => format!("transforms::world_to_view({w})"),
            ("view", _) => {
                helpers.push("sg_mat3");
                format!("sg_mat3(globals::frame.view) * {w}")
            }
            (_, conv) => {
                tbn(&mut fields);
                if conv == "position" {
                    fields.push(Field::PositionWS);
                    format!("vec3<f32>(dot({w} - IN.position_ws, IN.tangent_ws), dot({w} - IN.position_ws, IN.bitangent_ws), dot({w} - IN.position_ws, IN.normal_ws))")
                } else {
                    format!("vec3<f32>(dot({w}, IN.tangent_ws), dot({w}, IN.bitangent_ws), dot({w}, IN.normal_ws))")
                }
            }
        };
        if conversion != "position" && normalize {
            format!("normalize({from_world})")
        } else {
            from_world
        }
    };
    let lines = format!(
        "let {{$}}w = {to_world};\nlet {{@Out}} = {};",
        expr.replace("{$w}", "{$}w")
    );
    fields.sort();
    fields.dedup();
    helpers.dedup();
    Ok(NodeSpec::new(
        vec![vec3p("In", [0.0; 3])],
        vec![out("Out", V3)],
        Code::lines(&lines),
    )
    .requires(&fields)
    .helpers(&helpers)
    .eval(move |a| {
        let x = v3(&a.inputs[0]);
        let c = a.ctx;
        let m3 = Mat3::from_mat4;
        let world = if from == to || from == "world" {
            x
        } else {
            match (from, conversion) {
                ("object", "position") => c.object_to_world.transform_point3(x),
                ("object", "direction") => m3(c.object_to_world) * x,
                ("object", _) => m3(c.world_to_object()).transpose() * x,
                ("view", "position") => c.view.inverse().transform_point3(x),
                ("view", _) => m3(c.view).transpose() * x,
                (_, conv) => {
                    let v = x.x * c.tangent_ws() + x.y * c.bitangent_ws() + x.z * c.normal_ws();
                    if conv == "position" {
                        v + c.position_ws()
                    } else {
                        v
                    }
                }
            }
        };
        if from == to {
            return Ok(vec![val3(x)]);
        }
        let r = match (to, conversion) {
            ("world", _) => world,
            ("object", "position") => c.world_to_object().transform_point3(world),
            ("object", "direction") => m3(c.world_to_object()) * world,
            ("object", _) => m3(c.object_to_world).transpose() * world,
            ("view", "position") => c.view.transform_point3(world),
            ("view", _) => m3(c.view) * world,
            (_, conv) => {
                let v = if conv == "position" {
                    world - c.position_ws()
                } else {
                    world
                };
                c.to_tangent(v)
            }
        };
        let r = if conversion != "position" && normalize {
            r.normalize()
        } else {
            r
        };
        Ok(vec![val3(r)])
    }))
}

// ---- colour -----------------------------------------------------------------------------------

fn colorspace_node(s: &Settings<'_>) -> Result<NodeSpec, String> {
    let from = s.choice("from", COLOR_SPACES, "rgb")?;
    let to = s.choice("to", COLOR_SPACES, "linear")?;
    let (expr, helpers): (&str, &[&'static str]) = match (from, to) {
        (a, b) if a == b => ("{In}", &[]),
        ("rgb", "linear") => ("sg_srgb_to_linear({In})", &["sg_srgb_to_linear"]),
        ("rgb", _) => ("sg_rgb_to_hsv({In}, 1e-10)", &["sg_rgb_to_hsv"]),
        ("linear", "rgb") => ("sg_linear_to_srgb({In})", &["sg_linear_to_srgb"]),
        ("linear", _) => (
            "sg_rgb_to_hsv(sg_linear_to_srgb({In}), 1e-10)",
            &["sg_rgb_to_hsv", "sg_linear_to_srgb"],
        ),
        (_, "rgb") => ("sg_hsv_to_rgb({In})", &["sg_hsv_to_rgb"]),
        _ => (
            "sg_srgb_to_linear(sg_hsv_to_rgb({In}))",
            &["sg_srgb_to_linear", "sg_hsv_to_rgb"],
        ),
    };
    Ok(NodeSpec::new(
        vec![vec3p("In", [0.0; 3])],
        vec![out("Out", V3)],
        Code::expr(expr),
    )
    .helpers(helpers)
    .eval(move |a| {
        let c = v3(&a.inputs[0]);
        let per = |v: Vec3, f: fn(f32) -> f32| Vec3::new(f(v.x), f(v.y), f(v.z));
        let r = match (from, to) {
            (a, b) if a == b => c,
            ("rgb", "linear") => per(c, srgb_to_linear),
            ("rgb", _) => rgb_to_hsv(c, 1e-10),
            ("linear", "rgb") => per(c, linear_to_srgb),
            ("linear", _) => rgb_to_hsv(per(c, linear_to_srgb), 1e-10),
            (_, "rgb") => hsv_to_rgb(c),
            _ => per(hsv_to_rgb(c), srgb_to_linear),
        };
        Ok(vec![val3(r)])
    }))
}

const BLEND_MODES: &[&str] = &[
    "Burn",
    "Darken",
    "Difference",
    "Dodge",
    "Divide",
    "Exclusion",
    "HardLight",
    "HardMix",
    "Lighten",
    "LinearBurn",
    "LinearDodge",
    "LinearLight",
    "LinearLightAddSub",
    "Multiply",
    "Negation",
    "Overlay",
    "PinLight",
    "Screen",
    "SoftLight",
    "Subtract",
    "VividLight",
    "Overwrite",
];

/// Unity's Blend modes (BlendNode.cs), before the final `lerp(Base, Out, Opacity)`.
fn blend_mode(mode: &str, base: f32, blend: f32) -> f32 {
    let s = step;
    match mode {
        "Burn" => 1.0 - (1.0 - blend) / base,
        "Darken" => blend.min(base),
        "Difference" => (blend - base).abs(),
        "Dodge" => base / (1.0 - blend),
        "Divide" => base / (blend + 0.000000000001),
        "Exclusion" => blend + base - (2.0 * blend * base),
        "HardLight" => {
            let r1 = 1.0 - 2.0 * (1.0 - base) * (1.0 - blend);
            let r2 = 2.0 * base * blend;
            let z = s(blend, 0.5);
            r2 * z + (1.0 - z) * r1
        }
        "HardMix" => s(1.0 - base, blend),
        "Lighten" => blend.max(base),
        "LinearBurn" => base + blend - 1.0,
        "LinearDodge" => base + blend,
        "LinearLight" => {
            if blend < 0.5 {
                (base + 2.0 * blend - 1.0).max(0.0)
            } else {
                (base + 2.0 * (blend - 0.5)).min(1.0)
            }
        }
        "LinearLightAddSub" => blend + 2.0 * base - 1.0,
        "Multiply" => base * blend,
        "Negation" => 1.0 - (1.0 - blend - base).abs(),
        "Overlay" => {
            let r1 = 1.0 - 2.0 * (1.0 - base) * (1.0 - blend);
            let r2 = 2.0 * base * blend;
            let z = s(base, 0.5);
            r2 * z + (1.0 - z) * r1
        }
        "PinLight" => {
            let check = s(0.5, blend);
            let r1 = check * (2.0 * (base - 0.5)).max(blend);
            r1 + (1.0 - check) * (2.0 * base).min(blend)
        }
        "Screen" => 1.0 - (1.0 - blend) * (1.0 - base),
        "SoftLight" => {
            let r1 = 2.0 * base * blend + base * base * (1.0 - 2.0 * blend);
            let r2 = base.sqrt() * (2.0 * blend - 1.0) + 2.0 * base * (1.0 - blend);
            let z = s(0.5, blend);
            r2 * z + (1.0 - z) * r1
        }
        "Subtract" => base - blend,
        "VividLight" => {
            let r1 = 1.0 - (1.0 - blend) / (2.0 * base);
            let r2 = blend / (2.0 * (1.0 - base));
            let z = s(0.5, base);
            r2 * z + (1.0 - z) * r1
        }
        _ => blend, // Overwrite
    }
}

fn blend_code(mode: &str) -> String {
    let body = match mode {
        "Burn" => "let {$}r = 1.0 - (1.0 - {Blend}) / {Base};",
        "Darken" => "let {$}r = min({Blend}, {Base});",
        "Difference" => "let {$}r = abs({Blend} - {Base});",
        "Dodge" => "let {$}r = {Base} / (1.0 - {Blend});",
        "Divide" => "let {$}r = {Base} / ({Blend} + 0.000000000001);",
        "Exclusion" => "let {$}r = {Blend} + {Base} - (2.0 * {Blend} * {Base});",
        "HardLight" => "let {$}r1 = 1.0 - 2.0 * (1.0 - {Base}) * (1.0 - {Blend});\nlet {$}r2 = 2.0 * {Base} * {Blend};\nlet {$}z = step({Blend}, {:T}(0.5));\nlet {$}r = {$}r2 * {$}z + (1.0 - {$}z) * {$}r1;",
        "HardMix" => "let {$}r = step(1.0 - {Base}, {Blend});",
        "Lighten" => "let {$}r = max({Blend}, {Base});",
        "LinearBurn" => "let {$}r = {Base} + {Blend} - 1.0;",
        "LinearDodge" => "let {$}r = {Base} + {Blend};",
        "LinearLight" => "let {$}r = select(min({Base} + 2.0 * ({Blend} - 0.5), {:T}(1.0)), max({Base} + (2.0 * {Blend}) - 1.0, {:T}(0.0)), {Blend} < {:T}(0.5));",
        "LinearLightAddSub" => "let {$}r = {Blend} + 2.0 * {Base} - 1.0;",
        "Multiply" => "let {$}r = {Base} * {Blend};",
        "Negation" => "let {$}r = 1.0 - abs(1.0 - {Blend} - {Base});",
        "Overlay" => "let {$}r1 = 1.0 - 2.0 * (1.0 - {Base}) * (1.0 - {Blend});\nlet {$}r2 = 2.0 * {Base} * {Blend};\nlet {$}z = step({Base}, {:T}(0.5));\nlet {$}r = {$}r2 * {$}z + (1.0 - {$}z) * {$}r1;",
        "PinLight" => "let {$}check = step({:T}(0.5), {Blend});\nlet {$}r1 = {$}check * max(2.0 * ({Base} - 0.5), {Blend});\nlet {$}r = {$}r1 + (1.0 - {$}check) * min(2.0 * {Base}, {Blend});",
        "Screen" => "let {$}r = 1.0 - (1.0 - {Blend}) * (1.0 - {Base});",
        "SoftLight" => "let {$}r1 = 2.0 * {Base} * {Blend} + {Base} * {Base} * (1.0 - 2.0 * {Blend});\nlet {$}r2 = sqrt({Base}) * (2.0 * {Blend} - 1.0) + 2.0 * {Base} * (1.0 - {Blend});\nlet {$}z = step({:T}(0.5), {Blend});\nlet {$}r = {$}r2 * {$}z + (1.0 - {$}z) * {$}r1;",
        "Subtract" => "let {$}r = {Base} - {Blend};",
        "VividLight" => "let {$}r1 = 1.0 - (1.0 - {Blend}) / (2.0 * {Base});\nlet {$}r2 = {Blend} / (2.0 * (1.0 - {Base}));\nlet {$}z = step({:T}(0.5), {Base});\nlet {$}r = {$}r2 * {$}z + (1.0 - {$}z) * {$}r1;",
        _ => "let {$}r = {Blend};",
    };
    format!("{body}\nlet {{@Out}} = mix({{Base}}, {{$}}r, {{Opacity}});")
}

fn blend_node(s: &Settings<'_>) -> Result<NodeSpec, String> {
    let mode = s.choice("mode", BLEND_MODES, "Overlay")?;
    Ok(NodeSpec::new(
        vec![dynv("Base", 0.0), dynv("Blend", 0.0), float("Opacity", 1.0)],
        vec![dout("Out")],
        Code::lines(&blend_code(mode)),
    )
    .eval(move |a| {
        let opacity = a.inputs[2].x();
        let r = map2(&a.inputs[0], &a.inputs[1], |b, l| {
            let r = blend_mode(mode, b, l);
            b * (1.0 - opacity) + r * opacity
        });
        Ok(vec![r])
    }))
}

// ---- the table --------------------------------------------------------------------------------

pub(super) fn special(_: &Settings<'_>) -> Result<NodeSpec, String> {
    Err("this node is built by the compiler".into())
}

fn swizzle_index(c: char) -> Option<usize> {
    match c {
        'x' | 'r' => Some(0),
        'y' | 'g' => Some(1),
        'z' | 'b' => Some(2),
        'w' | 'a' => Some(3),
        _ => None,
    }
}

static LIBRARY: &[NodeDef] = &[
    // ---- Input: constants
    node!("Float", Input, [], |_| Ok(NodeSpec::new(
        vec![float("X", 0.0)],
        vec![out("Out", F)],
        Code::expr("{X}")
    )
    .eval(|a| Ok(vec![a.inputs[0]])))),
    node!("Vector2", Input, [], |_| Ok(NodeSpec::new(
        vec![float("X", 0.0), float("Y", 0.0)],
        vec![out("Out", V2)],
        Code::expr("vec2<f32>({X}, {Y})")
    )
    .eval(|a| Ok(vec![Value::Vector2([
        a.inputs[0].x(),
        a.inputs[1].x()
    ])])))),
    node!("Vector3", Input, [], |_| Ok(NodeSpec::new(
        vec![float("X", 0.0), float("Y", 0.0), float("Z", 0.0)],
        vec![out("Out", V3)],
        Code::expr("vec3<f32>({X}, {Y}, {Z})")
    )
    .eval(|a| Ok(vec![Value::Vector3([
        a.inputs[0].x(),
        a.inputs[1].x(),
        a.inputs[2].x()
    ])])))),
    node!("Vector4", Input, [], |_| Ok(NodeSpec::new(
        vec![
            float("X", 0.0),
            float("Y", 0.0),
            float("Z", 0.0),
            float("W", 0.0)
        ],
        vec![out("Out", V4)],
        Code::expr("vec4<f32>({X}, {Y}, {Z}, {W})")
    )
    .eval(|a| Ok(vec![Value::Vector4([
        a.inputs[0].x(),
        a.inputs[1].x(),
        a.inputs[2].x(),
        a.inputs[3].x()
    ])])))),
    node!("Color", Input, ["value", "mode"], |s| {
        let v = s.value("value", V4, Value::Vector4([1.0; 4]))?;
        s.choice("mode", COLOR_MODES, "default")?;
        Ok(
            NodeSpec::new(vec![], vec![out("Out", V4)], Code::expr(&v.wgsl()))
                .value_setting(v)
                .eval(move |_| Ok(vec![v])),
        )
    }),
    node!("Boolean", Input, ["value"], |s| {
        let v = s.boolean("value", false)?;
        Ok(NodeSpec::new(
            vec![],
            vec![out("Out", ValueType::Boolean)],
            Code::expr(if v { "true" } else { "false" }),
        )
        .value_setting(Value::Boolean(v))
        .eval(move |_| Ok(vec![Value::Boolean(v)])))
    }),
    node!("Gradient", Input, ["value"], |s| {
        let v = s.value(
            "value",
            ValueType::Gradient,
            Value::Gradient(crate::types::Gradient::default()),
        )?;
        Ok(NodeSpec::new(
            vec![],
            vec![out("Out", ValueType::Gradient)],
            Code::expr(&v.wgsl()),
        )
        .helpers(&["sg_gradient"])
        .eval(move |_| Ok(vec![v])))
    }),
    node!("SampleGradient", Input, [], |_| Ok(NodeSpec::new(
        vec![
            fixed(
                "Gradient",
                Value::Gradient(crate::types::Gradient::default())
            ),
            float("Time", 0.0)
        ],
        vec![out("Out", V4)],
        Code::expr("sg_sample_gradient({Gradient}, {Time})"),
    )
    .helpers(&["sg_gradient", "sg_sample_gradient"])
    .eval(|a| match &a.inputs[0] {
        Value::Gradient(g) => Ok(vec![Value::Vector4(g.sample(a.inputs[1].x()))]),
        other => Err(format!("Gradient input is a {}", other.ty())),
    }))),
    node!("Matrix2x2", Input, ["value"], |s| {
        let v = s.value(
            "value",
            ValueType::Matrix2,
            Value::Matrix2([[1.0, 0.0], [0.0, 1.0]]),
        )?;
        Ok(NodeSpec::new(
            vec![],
            vec![out("Out", ValueType::Matrix2)],
            Code::expr(&v.wgsl()),
        )
        .value_setting(v)
        .eval(move |_| Ok(vec![v])))
    }),
    node!("Matrix3x3", Input, ["value"], |s| {
        let v = s.value(
            "value",
            ValueType::Matrix3,
            Value::Matrix3([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]),
        )?;
        Ok(NodeSpec::new(
            vec![],
            vec![out("Out", ValueType::Matrix3)],
            Code::expr(&v.wgsl()),
        )
        .value_setting(v)
        .eval(move |_| Ok(vec![v])))
    }),
    node!("Matrix4x4", Input, ["value"], |s| {
        let v = s.value(
            "value",
            ValueType::Matrix4,
            Value::Matrix4(Mat4::IDENTITY.to_cols_array_2d()),
        )?;
        Ok(NodeSpec::new(
            vec![],
            vec![out("Out", ValueType::Matrix4)],
            Code::expr(&v.wgsl()),
        )
        .value_setting(v)
        .eval(move |_| Ok(vec![v])))
    }),
    node!("TransformationMatrix", Input, ["matrix"], |s| {
        let m = s.choice("matrix", MATRICES, "model")?;
        let expr = match m {
            "model" => "globals::object.object_to_world",
            "inverse_model" => "globals::object.world_to_object",
            "view" => "globals::frame.view",
            "projection" => "globals::frame.projection",
            _ => "globals::frame.view_projection",
        };
        Ok(NodeSpec::new(
            vec![],
            vec![out("Out", ValueType::Matrix4)],
            Code::expr(expr),
        )
        .eval(move |a| {
            let c = a.ctx;
            let mat = match m {
                "model" => c.object_to_world,
                "inverse_model" => c.world_to_object(),
                "view" => c.view,
                "projection" => c.projection,
                _ => c.projection * c.view,
            };
            Ok(vec![Value::Matrix4(mat.to_cols_array_2d())])
        }))
    }),
    // ---- Input: graph data
    node!("Property", Input, ["property"], special),
    node!("Time", Input, [], |_| Ok(input_node(
        vec![
            out("Time", F),
            out("SineTime", F),
            out("CosineTime", F),
            out("DeltaTime", F),
            out("SmoothDelta", F)
        ],
        &[
            "globals::frame.time.x",
            "globals::frame.time.y",
            "globals::frame.time.z",
            "globals::frame.time.w",
            "globals::frame.smooth_delta.x"
        ],
        &[]
    )
    .eval(|a| {
        let t = a.ctx.time;
        Ok([t.x, t.y, t.z, t.w, t.w]
            .into_iter()
            .map(Value::Float)
            .collect())
    }))),
    node!("UV", Input, ["channel"], |s| {
        let field = uv_field(s.choice("channel", UV_CHANNELS, "UV0")?);
        let expr = format!("IN.{}", field.member());
        Ok(input_node(vec![out("Out", V4)], &[expr.as_str()], &[field]).eval(field_eval(field)))
    }),
    node!("VertexColor", Input, [], |_| Ok(input_node(
        vec![out("Out", V4)],
        &["IN.vertex_color"],
        &[Field::VertexColor]
    )
    .eval(field_eval(Field::VertexColor)))),
    node!("VertexID", Input, [], |_| Ok(input_node(
        vec![out("Out", F)],
        &["IN.vertex_id"],
        &[Field::VertexId]
    )
    .eval(field_eval(Field::VertexId)))),
    node!("InstanceID", Input, [], |_| Ok(input_node(
        vec![out("Out", F)],
        &["globals::object.params.y"],
        &[]
    )
    .eval(|a| Ok(vec![Value::Float(a.ctx.instance_id as f32)])))),
    node!("ViewVector", Input, ["space"], view_vector_node),
    node!("Position", Input, ["space"], |s| geometry_node(
        "position", s
    )),
    node!("NormalVector", Input, ["space"], |s| geometry_node(
        "normal", s
    )),
    node!("TangentVector", Input, ["space"], |s| geometry_node(
        "tangent", s
    )),
    node!("BitangentVector", Input, ["space"], |s| geometry_node(
        "bitangent",
        s
    )),
    node!("ViewDirection", Input, ["space"], |s| geometry_node(
        "view", s
    )),
    node!("ScreenPosition", Input, ["mode"], |s| {
        let mode = s.choice("mode", SCREEN_MODES, "default")?;
        let lines = match mode {
            "default" => "let {@Out} = vec4<f32>(IN.screen_position.xy / IN.screen_position.w, 0.0, 0.0);",
            "raw" => "let {@Out} = IN.screen_position;",
            "center" => "let {@Out} = vec4<f32>(IN.screen_position.xy / IN.screen_position.w * 2.0 - 1.0, 0.0, 0.0);",
            "tiled" => "let {$}t = fract(IN.screen_position.xy / IN.screen_position.w * 2.0 - 1.0);\nlet {@Out} = vec4<f32>({$}t.x * globals::frame.screen_size.x / globals::frame.screen_size.y, {$}t.y, 0.0, 0.0);",
            // Unity's pixel y counts up from the bottom row; Penumbra's screen y runs down.
            _ => "let {$}p = IN.screen_position.xy / IN.screen_position.w;\nlet {@Out} = vec4<f32>({$}p.x * globals::frame.screen_size.x, (1.0 - {$}p.y) * globals::frame.screen_size.y, 0.0, 0.0);",
        };
        Ok(
            NodeSpec::new(vec![], vec![out("Out", V4)], Code::lines(lines))
                .requires(&[Field::ScreenPosition])
                .eval(move |a| {
                    let r = a.ctx.screen_position();
                    let (x, y) = (r.x / r.w, r.y / r.w);
                    let v = match mode {
                        "default" => Vec4::new(x, y, 0.0, 0.0),
                        "raw" => r,
                        "center" => Vec4::new(x * 2.0 - 1.0, y * 2.0 - 1.0, 0.0, 0.0),
                        "pixel" => {
                            let s = a.ctx.screen_size;
                            Vec4::new(x * s.x, (1.0 - y) * s.y, 0.0, 0.0)
                        }
                        _ => {
                            let s = a.ctx.screen_size;
                            Vec4::new(
                                fract(x * 2.0 - 1.0) * s.x / s.y,
                                fract(y * 2.0 - 1.0),
                                0.0,
                                0.0,
                            )
                        }
                    };
                    Ok(vec![Value::Vector4(v.to_array())])
                }),
        )
    }),
    node!("Ambient", Input, [], |_| Ok(input_node(
        vec![out("ColorSky", V3), out("Equator", V3), out("Ground", V3)],
        &[
            "globals::frame.ambient_sky.rgb",
            "globals::frame.ambient_equator.rgb",
            "globals::frame.ambient_ground.rgb"
        ],
        &[]
    )
    .eval(|a| Ok(vec![
        val3(a.ctx.ambient_sky),
        val3(a.ctx.ambient_equator),
        val3(a.ctx.ambient_ground)
    ])))),
    node!("Camera", Input, [], |_| Ok(input_node(
        vec![
            out("Position", V3),
            out("Direction", V3),
            out("Orthographic", F),
            out("NearPlane", F),
            out("FarPlane", F),
            out("ZBufferSign", F),
            out("Width", F),
            out("Height", F)
        ],
        &[
            "globals::frame.camera_position_ws.xyz",
            "globals::frame.camera_direction_ws.xyz",
            "globals::frame.camera_params.z",
            "globals::frame.camera_params.x",
            "globals::frame.camera_params.y",
            "globals::frame.camera_params.w",
            "globals::frame.camera_ortho_size.x",
            "globals::frame.camera_ortho_size.y"
        ],
        &[]
    )
    .eval(|a| {
        let c = a.ctx;
        let size = c.orthographic.unwrap_or(glam::Vec2::ZERO);
        let f = Value::Float;
        Ok(vec![
            val3(c.camera_position),
            val3(c.camera_direction()),
            f(if c.orthographic.is_some() { 1.0 } else { 0.0 }),
            f(c.near_far.0),
            f(c.near_far.1),
            f(-1.0),
            f(size.x),
            f(size.y),
        ])
    }))),
    node!("Object", Input, [], |_| {
        Ok(NodeSpec::new(
        vec![],
        vec![
            out("Position", V3),
            out("Scale", V3),
            out("WorldBoundsMin", V3),
            out("WorldBoundsMax", V3),
            out("BoundsSize", V3)
        ],
        Code::exprs(&[
            "globals::object.object_to_world[3].xyz",
            "vec3<f32>(length(globals::object.object_to_world[0].xyz), length(globals::object.object_to_world[1].xyz), length(globals::object.object_to_world[2].xyz))",
            "globals::object.bounds_min_ws.xyz",
            "globals::object.bounds_max_ws.xyz",
            "globals::object.bounds_max_ws.xyz - globals::object.bounds_min_ws.xyz"
        ]),
    )
    .eval(|a| {
        let m = a.ctx.object_to_world;
        let (min, max) = a.ctx.world_bounds();
        Ok(vec![
            val3(m.w_axis.truncate()),
            val3(Vec3::new(
                m.x_axis.truncate().length(),
                m.y_axis.truncate().length(),
                m.z_axis.truncate().length(),
            )),
            val3(min),
            val3(max),
            val3(max - min),
        ])
    }))
    }),
    node!("Screen", Input, [], |_| Ok(input_node(
        vec![out("Width", F), out("Height", F)],
        &[
            "globals::frame.screen_size.x",
            "globals::frame.screen_size.y"
        ],
        &[]
    )
    .eval(|a| Ok(vec![
        Value::Float(a.ctx.screen_size.x),
        Value::Float(a.ctx.screen_size.y)
    ])))),
    node!("MainLight", Input, [], |_| {
        Ok(NodeSpec::new(
        vec![],
        vec![
            out("Direction", V3),
            out("Color", V3),
            out("Attenuation", F),
            out("ShadowAttenuation", F)
        ],
        Code::lines(
            "let {$}light = lighting::get_main_light_at(shadows::transform_world_to_shadow_coord(IN.position_ws), IN.position_ws);\n\
             let {@Direction} = {$}light.direction;\n\
             let {@Color} = {$}light.color;\n\
             let {@Attenuation} = {$}light.distance_attenuation;\n\
             let {@ShadowAttenuation} = {$}light.shadow_attenuation;"
        )
    )
    .requires(&[Field::PositionWS])
    .eval(|a| Ok(vec![
        val3(a.ctx.main_light_direction),
        val3(a.ctx.main_light_color),
        Value::Float(1.0),
        Value::Float(a.ctx.main_light_shadow)
    ])))
    }),
    node!(
        "SampleTexture2D",
        Input,
        ["texture_type", "space", "mip_sampling_mode"],
        |s| {
            let normal = s.choice("texture_type", TEXTURE_TYPES, "default")? == "normal";
            let object = s.choice("space", NORMAL_SPACES, "tangent")? == "object";
            // Unity's Mip Sampling Mode and the ports each mode adds.
            Ok(match s.choice("mip_sampling_mode", MIP_SAMPLING_MODES, "Standard")? {
                "LOD" => texture_node(
                    "textureSampleLevel({Texture}, {Sampler}, {UV}, {LOD})",
                    normal,
                    object,
                    vec![float("LOD", 0.0)],
                ),
                "Gradient" => texture_node(
                    "textureSampleGrad({Texture}, {Sampler}, {UV}, {DDX}, {DDY})",
                    normal,
                    object,
                    vec![
                        fixed("DDX", Value::Vector2([0.0, 0.0])),
                        fixed("DDY", Value::Vector2([0.0, 0.0])),
                    ],
                ),
                "Bias" => texture_node(
                    "textureSampleBias({Texture}, {Sampler}, {UV}, {Bias})",
                    normal,
                    object,
                    vec![float("Bias", 0.0)],
                )
                .fragment_only(
                    "samples with an implicit LOD plus a bias (screen-space derivatives); use the LOD or Gradient mode in the vertex stage",
                ),
                _ => texture_node("textureSample({Texture}, {Sampler}, {UV})", normal, object, vec![])
                    .fragment_only(
                        "samples with an implicit LOD (screen-space derivatives); use SampleTexture2DLOD or the LOD mode in the vertex stage",
                    ),
            })
        }
    ),
    node!(
        "SampleTexture2DLOD",
        Input,
        ["texture_type", "space"],
        |s| {
            let normal = s.choice("texture_type", TEXTURE_TYPES, "default")? == "normal";
            let object = s.choice("space", NORMAL_SPACES, "tangent")? == "object";
            Ok(texture_node(
                "textureSampleLevel({Texture}, {Sampler}, {UV}, {LOD})",
                normal,
                object,
                vec![float("LOD", 0.0)],
            ))
        }
    ),
    node!("GatherTexture2D", Input, [], |_| Ok(NodeSpec::new(
        vec![
            required("Texture", ValueType::Texture2D),
            bound("UV", Binding::Uv0),
            PortSpec::new(
                "Sampler",
                PortType::Fixed(ValueType::Sampler),
                PortDefault::TextureSampler,
            ),
            fixed("Offset", Value::Vector2([0.0, 0.0])),
        ],
        vec![
            out("RGBA", V4),
            out("R", F),
            out("G", F),
            out("B", F),
            out("A", F)
        ],
        // HLSL's GatherRed: the red channel of the 2 x 2 texels bilinear filtering would read,
        // counter-clockwise from the lower left (WGSL's textureGather order is the same). WGSL
        // offsets must be constants, so Offset (texels) moves the UV by Offset / size instead.
        Code::lines(
            "let {$}size = vec2<f32>(textureDimensions({Texture}));
             let {@RGBA} = textureGather(0, {Texture}, {Sampler}, {UV} + {Offset} / {$}size);
             let {@R} = {@RGBA}.x;
             let {@G} = {@RGBA}.y;
             let {@B} = {@RGBA}.z;
             let {@A} = {@RGBA}.w;"
        ),
    ))),
    node!("TextureSize", Input, [], |_| Ok(NodeSpec::new(
        vec![required("Texture", ValueType::Texture2D)],
        vec![
            out("Width", F),
            out("Height", F),
            out("TexelWidth", F),
            out("TexelHeight", F)
        ],
        // Unity's: the texture's `_TexelSize` (1/w, 1/h, w, h), which the renderer fills from
        // the bound texture.
        Code::lines(
            "let {@Width} = {Texture#TexelSize}.z;
             let {@Height} = {Texture#TexelSize}.w;
             let {@TexelWidth} = {Texture#TexelSize}.x;
             let {@TexelHeight} = {Texture#TexelSize}.y;"
        ),
    ))),
    node!("Texture2DAsset", Input, ["texture", "srgb"], |s| {
        // Unity's Texture 2D Asset: a texture the graph names, not a material property.
        let text = s.string("texture")?.unwrap_or("white");
        if text.trim().is_empty() {
            return Err(
                "setting `texture` is empty; give an image path relative to the graph, or white, black, grey or bump".into(),
            );
        }
        let default = match text {
            "white" => TextureDefault::White,
            "black" => TextureDefault::Black,
            "grey" | "gray" => TextureDefault::Grey,
            "bump" => TextureDefault::Bump,
            path => TextureDefault::File(path.into()),
        };
        let srgb = s.boolean("srgb", default != TextureDefault::Bump)?;
        let mut spec = NodeSpec::new(
            vec![],
            vec![out("Out", ValueType::Texture2D)],
            // The compiler names the hidden property and sets this handle to it.
            Code::Handle {
                expr: String::new(),
                sampler: None,
            },
        );
        spec.texture_asset = Some(PropertyDesc {
            display_name: format!("Texture 2D Asset {text}"),
            reference: String::new(),
            kind: PropertyKind::Texture2D {
                default,
                srgb,
                tiling_offset: IDENTITY_TILING_OFFSET,
            },
        });
        Ok(spec)
    }),
    node!("CubemapAsset", Input, ["cubemap"], |s| {
        // Unity's Cubemap Asset: a cube the graph names, not a material property.
        let default =
            cubemap_source(s.get("cubemap")).map_err(|m| format!("setting `cubemap` {m}"))?;
        let mut spec = NodeSpec::new(
            vec![],
            vec![out("Out", ValueType::Cubemap)],
            // The compiler names the hidden property and sets this handle to it.
            Code::Handle {
                expr: String::new(),
                sampler: None,
            },
        );
        spec.texture_asset = Some(PropertyDesc {
            display_name: "Cubemap Asset".into(),
            reference: String::new(),
            kind: PropertyKind::Cubemap { default },
        });
        Ok(spec)
    }),
    node!("SampleCubemap", Input, [], |_| Ok(NodeSpec::new(
        vec![
            required("Cube", ValueType::Cubemap),
            bound("Dir", Binding::NormalOS),
            PortSpec::new(
                "Sampler",
                PortType::Fixed(ValueType::Sampler),
                PortDefault::TextureSampler,
            ),
            float("LOD", 0.0),
        ],
        vec![out("Out", V4)],
        // Unity's SAMPLE_TEXTURECUBE_LOD(Cube, Sampler, Dir, LOD).
        Code::lines("let {@Out} = textureSampleLevel({Cube}, {Sampler}, {Dir}, {LOD});"),
    ))),
    node!("SampleReflectedCubemap", Input, [], |_| {
        Ok(NodeSpec::new(
        vec![
            required("Cube", ValueType::Cubemap),
            bound("ViewDir", Binding::ViewDirOS),
            bound("Normal", Binding::NormalOS),
            PortSpec::new(
                "Sampler",
                PortType::Fixed(ValueType::Sampler),
                PortDefault::TextureSampler,
            ),
            float("LOD", 0.0),
        ],
        vec![out("Out", V4)],
        // Unity's SAMPLE_TEXTURECUBE_LOD(Cube, Sampler, reflect(-ViewDir, Normal), LOD).
        Code::lines(
            "let {@Out} = textureSampleLevel({Cube}, {Sampler}, reflect(-{ViewDir}, {Normal}), {LOD});"
        ),
    ))
    }),
    node!("SplitTextureTransform", Input, [], |_| Ok(NodeSpec::new(
        vec![required("In", ValueType::Texture2D)],
        vec![
            out("Tiling", V2),
            out("Offset", V2),
            out("TextureOnly", ValueType::Texture2D)
        ],
        // Unity's: Tiling = In.scaleTranslate.xy, Offset = .zw (the material's `_ST`);
        // TextureOnly is In with the identity transform (the compiler passes the texture on).
        Code::lines(
            "let {@Tiling} = {In#ST}.xy;
             let {@Offset} = {In#ST}.zw;"
        ),
    ))),
    node!("CalculateLevelOfDetailTexture2D", Input, ["clamp"], |s| {
        let clamp = s.boolean("clamp", true)?;
        let result = if clamp {
            "clamp({$}lod, 0.0, f32(textureNumLevels({Texture})) - 1.0)"
        } else {
            "{$}lod"
        };
        Ok(NodeSpec::new(
            vec![
                required("Texture", ValueType::Texture2D),
                bound("UV", Binding::Uv0),
                PortSpec::new(
                    "Sampler",
                    PortType::Fixed(ValueType::Sampler),
                    PortDefault::TextureSampler,
                ),
            ],
            vec![out("LOD", F)],
            // WGSL has no LOD query: the Vulkan/D3D formula from the UV derivatives in
            // texels (isotropic: the longer axis), before any sampler clamp or bias.
            Code::lines(&format!(
                "let {{$}}size = vec2<f32>(textureDimensions({{Texture}}));
                     let {{$}}dx = dpdx({{UV}}) * {{$}}size;
                     let {{$}}dy = dpdy({{UV}}) * {{$}}size;
                     let {{$}}lod = 0.5 * log2(max(dot({{$}}dx, {{$}}dx), dot({{$}}dy, {{$}}dy)));
                     let {{@LOD}} = {result};"
            )),
        )
        .fragment_only("uses screen-space derivatives (dpdx, dpdy), as Unity's node"))
    }),
    node!(
        "SamplerState",
        Input,
        ["filter", "wrap", "anisotropic_filtering"],
        |s| {
            let filter = s.choice("filter", FILTERS, "Linear")?;
            let anisotropy = s.choice("anisotropic_filtering", ANISOTROPY, "None")?;
            if anisotropy != "None" && filter == "Point" {
                return Err(format!(
                "setting `anisotropic_filtering` is `{anisotropy}` with the Point filter; anisotropic filtering needs linear filtering (wgpu's rule): set `filter` to `Linear` or `Trilinear`, or `anisotropic_filtering` to `None`"
            ));
            }
            let filter = match (filter, anisotropy.strip_prefix('x')) {
                (_, Some(n)) => format!("Anisotropic{n}"),
                ("Trilinear", None) => "Linear".to_string(),
                (f, None) => f.to_string(),
            };
            let wrap = s.choice("wrap", WRAPS, "Repeat")?;
            let mut spec = NodeSpec::new(
                vec![],
                vec![out("Out", ValueType::Sampler)],
                Code::Handle {
                    expr: format!("SamplerState_{filter}_{wrap}"),
                    sampler: None,
                },
            );
            spec.sampler_state = Some((filter, wrap.to_string()));
            Ok(spec)
        }
    ),
    // ---- Math
    node!("Add", Math, [], |_| Ok(binary(
        ("A", 0.0),
        ("B", 0.0),
        "{A} + {B}",
        |a, b| a + b
    ))),
    node!("Subtract", Math, [], |_| Ok(binary(
        ("A", 1.0),
        ("B", 1.0),
        "{A} - {B}",
        |a, b| a - b
    ))),
    node!("Multiply", Math, [], |_| Ok(NodeSpec::new(
        vec![
            PortSpec::new(
                "A",
                PortType::DynamicMatrix,
                PortDefault::Value(Value::Float(0.0))
            ),
            PortSpec::new(
                "B",
                PortType::DynamicMatrix,
                PortDefault::Value(Value::Float(2.0))
            )
        ],
        vec![PortSpec::new(
            "Out",
            PortType::DynamicMatrix,
            PortDefault::Required
        )],
        Code::expr("{A} * {B}")
    )
    .eval(
        |a| multiply_values(&a.inputs[0], &a.inputs[1]).map(|v| vec![v])
    ))),
    node!("Divide", Math, [], |_| Ok(binary(
        ("A", 0.0),
        ("B", 2.0),
        "{A} / {B}",
        |a, b| a / b
    ))),
    node!("Power", Math, [], |_| Ok(binary(
        ("A", 0.0),
        ("B", 2.0),
        "pow({A}, {B})",
        pow_gpu
    ))),
    node!("SquareRoot", Math, [], |_| Ok(unary(
        "sqrt({In})",
        f32::sqrt
    ))),
    node!("Absolute", Math, [], |_| Ok(unary("abs({In})", f32::abs))),
    node!("Negate", Math, [], |_| Ok(unary("-({In})", |x| -x))),
    node!("Reciprocal", Math, ["method"], |s| {
        s.choice("method", RECIPROCAL_METHODS, "default")?;
        Ok(unary("1.0 / {In}", |x| 1.0 / x))
    }),
    node!("OneMinus", Math, [], |_| Ok(
        unary("1.0 - {In}", |x| 1.0 - x)
    )),
    node!("Minimum", Math, [], |_| Ok(binary(
        ("A", 0.0),
        ("B", 1.0),
        "min({A}, {B})",
        f32::min
    ))),
    node!("Maximum", Math, [], |_| Ok(binary(
        ("A", 0.0),
        ("B", 1.0),
        "max({A}, {B})",
        f32::max
    ))),
    node!("Clamp", Math, [], |_| Ok(ternary(
        [("In", 0.0), ("Min", 0.0), ("Max", 1.0)],
        "clamp({In}, {Min}, {Max})",
        |x, lo, hi| x.max(lo).min(hi)
    ))),
    node!("Saturate", Math, [], |_| Ok(unary(
        "saturate({In})",
        saturate
    ))),
    node!("Lerp", Math, [], |_| Ok(ternary(
        [("A", 0.0), ("B", 1.0), ("T", 0.0)],
        "mix({A}, {B}, {T})",
        |a, b, t| a * (1.0 - t) + b * t
    ))),
    node!("InverseLerp", Math, [], |_| Ok(ternary(
        [("A", 0.0), ("B", 1.0), ("T", 0.0)],
        "({T} - {A}) / ({B} - {A})",
        |a, b, t| (t - a) / (b - a)
    ))),
    node!("Remap", Math, [], |_| {
        Ok(NodeSpec::new(
        vec![
            dynv("In", -1.0),
            fixed("InMinMax", Value::Vector2([-1.0, 1.0])),
            fixed("OutMinMax", Value::Vector2([0.0, 1.0]))
        ],
        vec![dout("Out")],
        Code::expr("{OutMinMax}.x + ({In} - {InMinMax}.x) * ({OutMinMax}.y - {OutMinMax}.x) / ({InMinMax}.y - {InMinMax}.x)")
    )
    .eval(|a| {
        let i = a.inputs[1].channels();
        let o = a.inputs[2].channels();
        Ok(vec![map1(&a.inputs[0], |x| o[0] + (x - i[0]) * (o[1] - o[0]) / (i[1] - i[0]))])
    }))
    }),
    node!("Step", Math, [], |_| Ok(binary(
        ("Edge", 1.0),
        ("In", 0.0),
        "step({Edge}, {In})",
        step
    ))),
    node!("Smoothstep", Math, [], |_| Ok(ternary(
        [("Edge1", 0.0), ("Edge2", 1.0), ("In", 0.0)],
        "smoothstep({Edge1}, {Edge2}, {In})",
        smoothstep
    ))),
    node!("Floor", Math, [], |_| Ok(unary("floor({In})", f32::floor))),
    node!("Ceiling", Math, [], |_| Ok(unary("ceil({In})", f32::ceil))),
    node!("Round", Math, [], |_| Ok(unary(
        "round({In})",
        f32::round_ties_even
    ))),
    node!("Fraction", Math, [], |_| Ok(unary("fract({In})", fract))),
    node!("Modulo", Math, [], |_| Ok(binary(
        ("A", 0.0),
        ("B", 1.0),
        "{A} % {B}",
        |a, b| a % b
    ))),
    node!("Sine", Math, [], |_| Ok(unary("sin({In})", f32::sin))),
    node!("Cosine", Math, [], |_| Ok(unary("cos({In})", f32::cos))),
    node!("Exponential", Math, ["base"], |s| {
        Ok(match s.choice("base", EXP_BASES, "BaseE")? {
            "BaseE" => unary("exp({In})", f32::exp),
            _ => unary("exp2({In})", f32::exp2),
        })
    }),
    node!("Log", Math, ["base"], |s| {
        Ok(match s.choice("base", LOG_BASES, "BaseE")? {
            "BaseE" => unary("log({In})", f32::ln),
            "Base2" => unary("log2({In})", f32::log2),
            _ => unary("log2({In}) * 0.30102999566398120", |x| {
                x.log2() * std::f32::consts::LOG10_2
            }),
        })
    }),
    node!("Posterize", Math, [], |_| Ok(binary(
        ("In", 0.0),
        ("Steps", 4.0),
        "floor({In} / (1.0 / {Steps})) * (1.0 / {Steps})",
        |x, s| (x / (1.0 / s)).floor() * (1.0 / s)
    ))),
    // ---- Vector
    node!("DotProduct", Math, [], |_| Ok(NodeSpec::new(
        vec![dynv("A", 0.0), dynv("B", 1.0)],
        vec![out("Out", F)],
        Code::Exprs(Arc::new(|ty| Ok(vec![if ty == F {
            "{A} * {B}".to_string()
        } else {
            "dot({A}, {B})".to_string()
        }])))
    )
    .eval(|a| Ok(vec![Value::Float(dot_values(
        &a.inputs[0],
        &a.inputs[1]
    ))])))),
    node!("CrossProduct", Math, [], |_| Ok(NodeSpec::new(
        vec![vec3p("A", [0.0; 3]), vec3p("B", [0.0, 1.0, 0.0])],
        vec![out("Out", V3)],
        Code::expr("cross({A}, {B})")
    )
    .eval(|a| Ok(vec![val3(
        v3(&a.inputs[0]).cross(v3(&a.inputs[1]))
    )])))),
    node!("Normalize", Math, [], |_| Ok(NodeSpec::new(
        vec![dynv("In", 0.0)],
        vec![dout("Out")],
        Code::Exprs(Arc::new(|ty| Ok(vec![if ty == F {
            "{In} * inverseSqrt({In} * {In})".to_string()
        } else {
            "normalize({In})".to_string()
        }])))
    )
    .eval(|a| {
        let inv = 1.0 / length_value(&a.inputs[0]);
        Ok(vec![map1(&a.inputs[0], |x| x * inv)])
    }))),
    node!("Length", Math, [], |_| Ok(NodeSpec::new(
        vec![dynv("In", 0.0)],
        vec![out("Out", F)],
        Code::expr("length({In})")
    )
    .eval(|a| Ok(vec![Value::Float(length_value(&a.inputs[0]))])))),
    node!("Distance", Math, [], |_| Ok(NodeSpec::new(
        vec![dynv("A", 0.0), dynv("B", 1.0)],
        vec![out("Out", F)],
        Code::expr("distance({A}, {B})")
    )
    .eval(|a| {
        let d = map2(&a.inputs[0], &a.inputs[1], |x, y| x - y);
        Ok(vec![Value::Float(length_value(&d))])
    }))),
    node!("Reflect", Math, [], |_| Ok(NodeSpec::new(
        vec![dynv("In", 0.0), dynv("Normal", 0.0)],
        vec![dout("Out")],
        Code::Exprs(Arc::new(|ty| Ok(vec![if ty == F {
            "{In} - 2.0 * {Normal} * {In} * {Normal}".to_string()
        } else {
            "reflect({In}, {Normal})".to_string()
        }])))
    )
    .eval(|a| {
        let d = dot_values(&a.inputs[1], &a.inputs[0]);
        Ok(vec![map2(&a.inputs[0], &a.inputs[1], |i, n| {
            i - 2.0 * d * n
        })])
    }))),
    node!(
        "Transform",
        Math,
        ["from", "to", "conversion", "normalize"],
        transform_node
    ),
    node!("FresnelEffect", Math, [], |_| Ok(NodeSpec::new(
        vec![
            bound("Normal", Binding::NormalWS),
            bound("ViewDir", Binding::ViewDirWS),
            float("Power", 1.0)
        ],
        vec![out("Out", F)],
        Code::expr("pow(1.0 - saturate(dot(normalize({Normal}), normalize({ViewDir}))), {Power})")
    )
    .eval(|a| {
        let n = v3(&a.inputs[0]).normalize();
        let v = v3(&a.inputs[1]).normalize();
        Ok(vec![Value::Float(pow_gpu(
            1.0 - saturate(n.dot(v)),
            a.inputs[2].x(),
        ))])
    }))),
    node!("NormalBlend", Artistic, ["mode"], |s| {
        let reoriented = s.choice("mode", NORMAL_BLEND_MODES, "default")? == "reoriented";
        let code = if reoriented {
            Code::lines(
                "let {$}t = {A} + vec3<f32>(0.0, 0.0, 1.0);\n\
                 let {$}u = {B} * vec3<f32>(-1.0, -1.0, 1.0);\n\
                 let {@Out} = ({$}t / {$}t.z) * dot({$}t, {$}u) - {$}u;",
            )
        } else {
            Code::expr("normalize(vec3<f32>({A}.xy + {B}.xy, {A}.z * {B}.z))")
        };
        Ok(NodeSpec::new(
            vec![vec3p("A", [0.0, 0.0, 1.0]), vec3p("B", [0.0, 0.0, 1.0])],
            vec![out("Out", V3)],
            code,
        )
        .eval(move |a| {
            let (x, y) = (v3(&a.inputs[0]), v3(&a.inputs[1]));
            let r = if reoriented {
                let t = x + Vec3::Z;
                let u = y * Vec3::new(-1.0, -1.0, 1.0);
                (t / t.z) * t.dot(u) - u
            } else {
                Vec3::new(x.x + y.x, x.y + y.y, x.z * y.z).normalize()
            };
            Ok(vec![val3(r)])
        }))
    }),
    node!("NormalUnpack", Artistic, ["space"], |s| {
        let object = s.choice("space", NORMAL_SPACES, "tangent")? == "object";
        Ok(NodeSpec::new(
            vec![fixed("In", Value::Vector4([0.0; 4]))],
            vec![out("Out", V3)],
            Code::expr(if object {
                "{In}.xyz * 2.0 - 1.0"
            } else {
                "sg_unpack_normal_rg({In})"
            }),
        )
        .helpers(if object {
            &[]
        } else {
            &["sg_unpack_normal_rg"]
        })
        .eval(move |a| {
            let c = v3(&a.inputs[0]);
            Ok(vec![val3(if object {
                c * 2.0 - Vec3::ONE
            } else {
                unpack_normal_rg(c.x, c.y)
            })])
        }))
    }),
    node!("NormalStrength", Artistic, [], |_| Ok(NodeSpec::new(
        vec![vec3p("In", [0.0, 0.0, 1.0]), float("Strength", 1.0)],
        vec![out("Out", V3)],
        Code::expr("vec3<f32>({In}.xy * {Strength}, mix(1.0, {In}.z, saturate({Strength})))")
    )
    .eval(|a| {
        let (n, s) = (v3(&a.inputs[0]), a.inputs[1].x());
        let t = saturate(s);
        Ok(vec![val3(Vec3::new(n.x * s, n.y * s, (1.0 - t) + n.z * t))])
    }))),
    node!("Split", Channel, [], |_| Ok(NodeSpec::new(
        vec![dynv("In", 0.0)],
        vec![out("R", F), out("G", F), out("B", F), out("A", F)],
        Code::Exprs(Arc::new(|ty| {
            let w = ty.width().unwrap_or(1);
            Ok((0..4)
                .map(|i| {
                    if w == 1 {
                        if i == 0 {
                            "{In}".to_string()
                        } else {
                            "0.0".to_string()
                        }
                    } else if i < w {
                        format!("{{In}}.{}", ["x", "y", "z", "w"][i])
                    } else {
                        "0.0".to_string()
                    }
                })
                .collect())
        }))
    )
    .eval(|a| {
        let c = a.inputs[0].channels();
        Ok((0..4)
            .map(|i| Value::Float(*c.get(i).unwrap_or(&0.0)))
            .collect())
    }))),
    node!("Combine", Channel, [], |_| Ok(NodeSpec::new(
        vec![
            float("R", 0.0),
            float("G", 0.0),
            float("B", 0.0),
            float("A", 0.0)
        ],
        vec![out("RGBA", V4), out("RGB", V3), out("RG", V2)],
        Code::exprs(&[
            "vec4<f32>({R}, {G}, {B}, {A})",
            "vec3<f32>({R}, {G}, {B})",
            "vec2<f32>({R}, {G})"
        ])
    )
    .eval(|a| {
        let c: Vec<f32> = a.inputs.iter().map(|v| v.x()).collect();
        Ok(vec![
            Value::vector(&c[..4]),
            Value::vector(&c[..3]),
            Value::vector(&c[..2]),
        ])
    }))),
    node!("Swizzle", Channel, ["mask"], |s| {
        let mask = s.string("mask")?.unwrap_or("xyzw").to_string();
        let indices: Option<Vec<usize>> = mask.chars().map(swizzle_index).collect();
        let indices = match indices {
            Some(i) if (1..=4).contains(&i.len()) => i,
            _ => {
                return Err(format!(
                    "setting `mask` is `{mask}`; write 1 to 4 of x, y, z, w (or r, g, b, a), such as `\"xyz\"` or `\"bgr\"`"
                ))
            }
        };
        let n = indices.len();
        let out_ty = ValueType::vector(n);
        let swz: String = indices.iter().map(|i| ['x', 'y', 'z', 'w'][*i]).collect();
        let idx = indices.clone();
        let mask_text = mask.clone();
        Ok(NodeSpec::new(
            vec![dynv("In", 0.0)],
            vec![out("Out", out_ty)],
            Code::Exprs(Arc::new(move |ty| {
                let w = ty.width().unwrap_or(1);
                if let Some(bad) = idx.iter().find(|i| **i >= w) {
                    return Err(format!(
                        "mask `{mask_text}` reads channel `{}` but the input is a {ty}; connect a wider vector or shorten the mask",
                        ['x', 'y', 'z', 'w'][*bad]
                    ));
                }
                Ok(vec![if w == 1 {
                    if n == 1 { "{In}".to_string() } else { format!("{}({{In}})", out_ty.wgsl()) }
                } else {
                    format!("{{In}}.{swz}")
                }])
            })),
        )
        .eval(move |a| {
            let c = a.inputs[0].channels();
            let picked: Option<Vec<f32>> = indices.iter().map(|i| c.get(*i).copied()).collect();
            picked
                .map(|p| vec![Value::vector(&p)])
                .ok_or_else(|| "mask reads past the input".to_string())
        }))
    }),
    // ---- Colour
    node!(
        "ColorspaceConversion",
        Artistic,
        ["from", "to"],
        colorspace_node
    ),
    node!("Blend", Artistic, ["mode"], blend_node),
    node!("Hue", Artistic, ["range"], |s| {
        let degrees = s.choice("range", HUE_RANGES, "degrees")? == "degrees";
        let expr = if degrees {
            "sg_hue({In}, {Offset} / 360.0)"
        } else {
            "sg_hue({In}, {Offset})"
        };
        Ok(NodeSpec::new(
            vec![vec3p("In", [0.0; 3]), float("Offset", 0.5)],
            vec![out("Out", V3)],
            Code::expr(expr),
        )
        .helpers(&["sg_hue"])
        .eval(move |a| {
            let mut hsv = rgb_to_hsv(v3(&a.inputs[0]), 1e-4);
            let offset = a.inputs[1].x();
            let hue = hsv.x + if degrees { offset / 360.0 } else { offset };
            hsv.x = if hue < 0.0 {
                hue + 1.0
            } else if hue > 1.0 {
                hue - 1.0
            } else {
                hue
            };
            Ok(vec![val3(hsv_to_rgb(hsv))])
        }))
    }),
    node!("Saturation", Artistic, [], |_| Ok(NodeSpec::new(
        vec![vec3p("In", [0.0; 3]), float("Saturation", 1.0)],
        vec![out("Out", V3)],
        Code::lines(
            "let {$}luma = dot({In}, vec3<f32>(0.2126729, 0.7151522, 0.0721750));\n\
             let {@Out} = vec3<f32>({$}luma) + {Saturation} * ({In} - vec3<f32>({$}luma));"
        )
    )
    .eval(|a| {
        let c = v3(&a.inputs[0]);
        let luma = c.dot(Vec3::new(0.2126729, 0.7151522, 0.0721750));
        Ok(vec![val3(
            Vec3::splat(luma) + a.inputs[1].x() * (c - Vec3::splat(luma)),
        )])
    }))),
    node!("Contrast", Artistic, [], |_| Ok(NodeSpec::new(
        vec![vec3p("In", [0.0; 3]), float("Contrast", 1.0)],
        vec![out("Out", V3)],
        Code::lines(
            "let {$}midpoint = pow(0.5, 2.2);\n\
             let {@Out} = ({In} - {$}midpoint) * {Contrast} + {$}midpoint;"
        )
    )
    .eval(|a| {
        let mid = pow_gpu(0.5, 2.2);
        Ok(vec![map1(&a.inputs[0], |x| {
            (x - mid) * a.inputs[1].x() + mid
        })])
    }))),
    // ---- Utility
    node!("Keyword", Utility, ["keyword"], special),
    node!("Branch", Utility, [], |_| Ok(NodeSpec::new(
        vec![
            fixed("Predicate", Value::Boolean(false)),
            dynv("True", 1.0),
            dynv("False", 0.0)
        ],
        vec![dout("Out")],
        Code::expr("select({False}, {True}, {Predicate})")
    )
    .eval(|a| Ok(vec![if a.inputs[0].as_bool() {
        a.inputs[1]
    } else {
        a.inputs[2]
    }])))),
    node!("Comparison", Utility, ["operation"], |s| {
        let op = s.choice("operation", COMPARISONS, "Equal")?;
        let symbol = match op {
            "Equal" => "==",
            "NotEqual" => "!=",
            "Less" => "<",
            "LessOrEqual" => "<=",
            "Greater" => ">",
            _ => ">=",
        };
        Ok(NodeSpec::new(
            vec![float("A", 0.0), float("B", 0.0)],
            vec![out("Out", ValueType::Boolean)],
            Code::expr(&format!("{{A}} {symbol} {{B}}")),
        )
        .eval(move |a| {
            let (x, y) = (a.inputs[0].x(), a.inputs[1].x());
            Ok(vec![Value::Boolean(match op {
                "Equal" => x == y,
                "NotEqual" => x != y,
                "Less" => x < y,
                "LessOrEqual" => x <= y,
                "Greater" => x > y,
                _ => x >= y,
            })])
        }))
    }),
    node!(
        "CustomFunction",
        Utility,
        [
            "mode",
            "file",
            "function",
            "body",
            "input_ports",
            "output_ports"
        ],
        special
    ),
    node!(
        "SubGraph",
        Utility,
        ["graph", "dropdowns", "per_light"],
        special
    ),
    node!("Redirect", Utility, [], |_| Ok(NodeSpec::new(
        vec![PortSpec::new(
            "In",
            PortType::Any,
            PortDefault::Value(Value::Float(0.0))
        )],
        vec![PortSpec::new("Out", PortType::Any, PortDefault::Required)],
        Code::PassThrough
    )
    .eval(|a| Ok(vec![a.inputs[0]])))),
    node!("DDX", Math, [], |_| Ok(NodeSpec::new(
        vec![dynv("In", 0.0)],
        vec![dout("Out")],
        Code::expr("dpdx({In})")
    )
    .fragment_only("uses screen-space derivatives (dpdx)"))),
    node!("DDY", Math, [], |_| Ok(NodeSpec::new(
        vec![dynv("In", 0.0)],
        vec![dout("Out")],
        Code::expr("dpdy({In})")
    )
    .fragment_only("uses screen-space derivatives (dpdy)"))),
    node!("DDXY", Math, [], |_| Ok(NodeSpec::new(
        vec![dynv("In", 0.0)],
        vec![dout("Out")],
        Code::expr("fwidth({In})")
    )
    .fragment_only("uses screen-space derivatives (fwidth)"))),
];

/// Unity's desktop `UnpackNormalmapRGorAG` for a texture loaded as it is (never DXT5nm-packed,
/// so no alpha is folded into x): x, y = rg × 2 − 1, z = max(1e−16, sqrt(1 − saturate(x² + y²))).
pub fn unpack_normal_rg(r: f32, g: f32) -> Vec3 {
    let (x, y) = (r * 2.0 - 1.0, g * 2.0 - 1.0);
    Vec3::new(x, y, (1.0 - saturate(x * x + y * y)).sqrt().max(1e-16))
}

/// A cubemap source from JSON (a Cubemap property's `default`, a Cubemap Asset's `cubemap`),
/// paths as written: `white` (also when absent), `black`, `grey`, an equirectangular image
/// path, or a list of six face image paths (+X, -X, +Y, -Y, +Z, -Z). `Err` completes
/// "setting `cubemap` ..." or "property `_X` ...".
pub(crate) fn cubemap_source(value: Option<&serde_json::Value>) -> Result<TextureDefault, String> {
    const WANT: &str = "white, black, grey, an equirectangular image path (.hdr, .exr or .png) or a list of six face image paths (+X, -X, +Y, -Y, +Z, -Z), relative to the graph file";
    Ok(match value {
        None => TextureDefault::White,
        Some(serde_json::Value::String(s)) => match s.as_str() {
            "white" => TextureDefault::White,
            "black" => TextureDefault::Black,
            "grey" | "gray" => TextureDefault::Grey,
            "bump" | "" => return Err(format!("is `{s}`; a cubemap is {WANT}")),
            path => TextureDefault::File(path.into()),
        },
        Some(serde_json::Value::Array(items)) => {
            let paths: Vec<std::path::PathBuf> = items
                .iter()
                .filter_map(|v| v.as_str().filter(|s| !s.is_empty()).map(Into::into))
                .collect();
            if paths.len() != items.len() {
                return Err(format!(
                    "lists something that is no image path; a cubemap is {WANT}"
                ));
            }
            let n = paths.len();
            let faces: Box<[std::path::PathBuf; 6]> = paths
                .try_into()
                .map_err(|_| format!("lists {n} faces; a cubemap is {WANT}"))?;
            TextureDefault::Faces(faces)
        }
        Some(other) => {
            return Err(format!(
                "is {}; a cubemap is {WANT}",
                crate::types::json_kind(other)
            ))
        }
    })
}

fn texture_node(sample: &str, normal: bool, object: bool, extra: Vec<PortSpec>) -> NodeSpec {
    let mut inputs = vec![
        required("Texture", ValueType::Texture2D),
        bound("UV", Binding::Uv0),
        PortSpec::new(
            "Sampler",
            PortType::Fixed(ValueType::Sampler),
            PortDefault::TextureSampler,
        ),
    ];
    inputs.extend(extra);
    let unpack = if object {
        "{$}s.xyz * 2.0 - 1.0"
    } else {
        "sg_unpack_normal_rg({$}s)"
    };
    let first = if normal {
        format!("let {{$}}s = {sample};\nlet {{@RGBA}} = vec4<f32>({unpack}, {{$}}s.w);")
    } else {
        format!("let {{@RGBA}} = {sample};")
    };
    let lines = format!(
        "{first}\nlet {{@R}} = {{@RGBA}}.x;\nlet {{@G}} = {{@RGBA}}.y;\nlet {{@B}} = {{@RGBA}}.z;\nlet {{@A}} = {{@RGBA}}.w;"
    );
    let helpers: &[&'static str] = if normal && !object {
        &["sg_unpack_normal_rg"]
    } else {
        &[]
    };
    NodeSpec::new(
        inputs,
        vec![
            out("RGBA", V4),
            out("R", F),
            out("G", F),
            out("B", F),
            out("A", F),
        ],
        Code::lines(&lines),
    )
    .helpers(helpers)
}

/// Unity's Multiply on values: componentwise for vectors, matrix products otherwise.
pub fn multiply_values(a: &Value, b: &Value) -> Result<Value, String> {
    use Value::*;
    let m3 = |m: &[[f32; 3]; 3]| Mat3::from_cols_array_2d(m);
    let m4 = |m: &[[f32; 4]; 4]| Mat4::from_cols_array_2d(m);
    let m2 = |m: &[[f32; 2]; 2]| glam::Mat2::from_cols_array_2d(m);
    Ok(match (a, b) {
        (Matrix2(x), Matrix2(y)) => Matrix2((m2(x) * m2(y)).to_cols_array_2d()),
        (Matrix2(x), Vector2(v)) => Vector2((m2(x) * glam::Vec2::from_array(*v)).to_array()),
        (Vector2(v), Matrix2(x)) => {
            Vector2((m2(x).transpose() * glam::Vec2::from_array(*v)).to_array())
        }
        (Float(s), Matrix2(x)) | (Matrix2(x), Float(s)) => Matrix2((m2(x) * *s).to_cols_array_2d()),
        (Matrix3(x), Matrix3(y)) => Matrix3((m3(x) * m3(y)).to_cols_array_2d()),
        (Matrix4(x), Matrix4(y)) => Matrix4((m4(x) * m4(y)).to_cols_array_2d()),
        (Matrix3(x), Vector3(v)) => Vector3((m3(x) * Vec3::from_array(*v)).to_array()),
        (Matrix4(x), Vector4(v)) => Vector4((m4(x) * Vec4::from_array(*v)).to_array()),
        (Vector3(v), Matrix3(x)) => Vector3((m3(x).transpose() * Vec3::from_array(*v)).to_array()),
        (Vector4(v), Matrix4(x)) => Vector4((m4(x).transpose() * Vec4::from_array(*v)).to_array()),
        (Float(s), Matrix3(x)) | (Matrix3(x), Float(s)) => Matrix3((m3(x) * *s).to_cols_array_2d()),
        (Float(s), Matrix4(x)) | (Matrix4(x), Float(s)) => Matrix4((m4(x) * *s).to_cols_array_2d()),
        (x, y) if x.ty().is_vector() && y.ty().is_vector() => map2(x, y, |p, q| p * q),
        (x, y) => return Err(format!("cannot multiply {} by {}", x.ty(), y.ty())),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_node_builds_with_default_settings() {
        let empty = serde_json::Map::new();
        for def in library() {
            let built = (def.build)(&Settings::new(&empty));
            let is_special = matches!(
                def.name,
                "Property"
                    | "Keyword"
                    | "CustomFunction"
                    | "SubGraph"
                    | "Dropdown"
                    | "BranchOnInputConnection"
            );
            assert_eq!(built.is_err(), is_special, "{}", def.name);
        }
        let mut names: Vec<&str> = library().iter().map(|d| d.name).collect();
        names.sort();
        let n = names.len();
        names.dedup();
        assert_eq!(names.len(), n, "duplicate node names");
    }

    #[test]
    fn blend_overlay_matches_unity_halves() {
        // Base <= 0.5: 2 * base * blend; else screen-like.
        assert!((blend_mode("Overlay", 0.25, 0.5) - 0.25).abs() < 1e-6);
        assert!((blend_mode("Overlay", 0.75, 0.5) - 0.75).abs() < 1e-6);
        assert_eq!(blend_mode("Overwrite", 0.2, 0.9), 0.9);
    }

    #[test]
    fn multiply_matrix_vector_is_column_vector_product() {
        let m = Value::Matrix3(
            Mat3::from_cols(Vec3::new(0.0, 1.0, 0.0), Vec3::new(-1.0, 0.0, 0.0), Vec3::Z)
                .to_cols_array_2d(),
        );
        // 90 degrees about Z: x -> y.
        let r = multiply_values(&m, &Value::Vector3([1.0, 0.0, 0.0])).unwrap();
        assert_eq!(r, Value::Vector3([0.0, 1.0, 0.0]));
        // Row vector times matrix is the transpose: x -> -y.
        let r = multiply_values(&Value::Vector3([1.0, 0.0, 0.0]), &m).unwrap();
        assert_eq!(r, Value::Vector3([0.0, -1.0, 0.0]));
    }
}
