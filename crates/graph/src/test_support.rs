//! What the node tests share: the setting combinations worth trying per node type, generated
//! inputs and edge cases per node, the cases left out of GPU comparisons (and why), the GPU
//! tolerance per node, and a grid graph that puts many one-node cases into one preview pass.
//!
//! Used by `crates/graph/tests/nodes.rs` (every node compiles for every setting and width; CPU
//! references) and the GPU comparison of every node with its CPU reference
//! (`crates/render/tests/graph_nodes.rs`). The choice settings come from the node table
//! ([`crate::nodes::choices`]), so a new option is tried everywhere without editing a test.

// Test support: its callers are tests, for which a panic is the failure report.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::sync::Arc;

use serde_json::{json, Map, Value as J};

use crate::nodes::{choices, PortType};
use crate::types::{Value, ValueType};
use crate::{single_node_graph, GraphErrors, ResolvedGraph};

fn obj(v: J) -> Map<String, J> {
    v.as_object().cloned().unwrap_or_default()
}

/// Every combination of a node type's choice settings (the cartesian product of
/// [`crate::nodes::choices`]), plus values of its other settings worth compiling. One empty
/// map for a node without settings.
pub fn setting_variants(name: &str) -> Vec<Map<String, J>> {
    let mut out = vec![Map::new()];
    for (key, options) in choices(name) {
        let mut next = Vec::new();
        for base in &out {
            for o in options {
                let mut m = base.clone();
                m.insert(key.to_string(), J::from(*o));
                next.push(m);
            }
        }
        out = next;
    }
    // The one refused combination of choices (tested in tests/errors.rs): anisotropy needs a
    // linear filter.
    out.retain(|m| {
        !(name == "SamplerState"
            && m.get("filter").and_then(J::as_str) == Some("Point")
            && m.get("anisotropic_filtering").and_then(J::as_str) != Some("None"))
    });
    out.extend(extra_settings(name));
    out
}

/// Settings besides the choices: values, booleans, masks.
fn extra_settings(name: &str) -> Vec<Map<String, J>> {
    let each = |key: &str, values: &[J]| -> Vec<Map<String, J>> {
        values.iter().map(|v| obj(json!({ key: v }))).collect()
    };
    match name {
        "Transform" => vec![obj(
            json!({"from": "object", "to": "view", "conversion": "direction", "normalize": false}),
        )],
        "Swizzle" => each(
            "mask",
            &["x", "yx", "zyx", "wzyx", "rgba", "bgr", "xxyy"].map(J::from),
        ),
        "Color" => vec![
            obj(json!({"value": [1, 0.5, 0.25, 0.75]})),
            obj(json!({"value": [2, 0, 0], "mode": "hdr"})),
        ],
        "Boolean" => each("value", &[json!(true), json!(false)]),
        "Matrix3x3" => vec![obj(json!({"value": [[1, 2, 3], [4, 5, 6], [7, 8, 9]]}))],
        "Matrix2x2" => vec![obj(json!({"value": [[1, 2], [-0.5, 3]]}))],
        "Gradient" => {
            let eight: Vec<[f32; 4]> = (0..8)
                .map(|i| [i as f32 / 8.0, 0.5, 1.0, i as f32 / 7.0])
                .collect();
            vec![
                obj(
                    json!({"value": {"mode": "fixed", "colors": [[1, 0, 0, 0.2], [0, 1, 0, 0.7]], "alphas": [[0.5, 0.0]]}}),
                ),
                obj(json!({"value": {"colors": eight, "alphas": [[1, 0], [0, 1]]}})),
            ]
        }
        "Flip" => vec![
            obj(json!({"red": true, "green": false, "blue": true, "alpha": false})),
            obj(json!({"red": false, "green": true, "blue": false, "alpha": true})),
        ],
        "InvertColors" => vec![
            obj(json!({"red": true, "green": true, "blue": true, "alpha": true})),
            obj(json!({"red": false, "green": true, "blue": false, "alpha": true})),
        ],
        "ChannelMask" => each("channels", &["r", "gb", "rba", "rgba", ""].map(J::from)),
        "ChannelMixer" => vec![obj(
            json!({"red": [0.5, 0.25, 0.0], "green": [0.0, 1.0, -1.0], "blue": [2.0, 0.0, 0.5]}),
        )],
        "Flipbook" => vec![
            obj(json!({"invert_x": true, "invert_y": false})),
            obj(json!({"invert_x": true, "invert_y": true})),
        ],
        "CalculateLevelOfDetailTexture2D" => vec![obj(json!({"clamp": false}))],
        "Integer" => each("value", &[json!(3), json!(-7)]),
        "Switch" => vec![
            obj(json!({"floor_predicate": true})),
            obj(json!({"conditions": [
                {"type": "Less", "value": 0},
                {"type": "Equal", "value": 1},
                {"type": "GreaterOrEqual", "value": 2}
            ], "floor_predicate": true})),
            obj(json!({"conditions": [
                {"type": "NotEqual", "value": 0.5},
                {"type": "LessOrEqual", "value": 2},
                {"type": "Greater", "value": -1}
            ]})),
        ],
        "Slider" => vec![obj(json!({"value": 0.25, "min": -1, "max": 2}))],
        // Every function, operator and conversion of the Expression node, over inputs of
        // each width (generated inputs from POOL stay inside each function's domain).
        "Expression" => EXPRESSION_CASES
            .iter()
            .map(|(e, t)| obj(json!({"expression": e, "value_type": t})))
            .collect(),
        "DielectricSpecular" => vec![
            obj(json!({"material": "Common", "range": 0.25})),
            obj(json!({"material": "Custom", "ior": 1.8})),
        ],
        _ => Vec::new(),
    }
}

/// Expressions (and their `value_type`) that the Expression node is compiled and compared
/// with: together they use every function, operator and implicit conversion it accepts, on
/// arguments inside each function's domain for any value of [`POOL`].
pub const EXPRESSION_CASES: &[(&str, &str)] = &[
    ("a + b * c / 2", "Vector1"),
    ("lerp(a, b, frac(t))", "Vector3"),
    ("saturate(a) * rsqrt(abs(b) + 1) + fmod(c, 0.75) - c % 0.65", "Vector2"),
    (
        "step(a, b) + smoothstep(-1, 2, c) - floor(a) + ceil(b) * round(c) + trunc(a)",
        "Vector4",
    ),
    ("dot(a, b) + length(c) * distance(a, b)", "Vector3"),
    ("cross(a, b) + normalize(c + 5)", "Vector3"),
    (
        "sin(a) * cos(b) + tan(c * 0.5) + atan2(a, b + 4) + atan(c) + atan2(b - 3, a)",
        "Vector2",
    ),
    (
        "asin(saturate(a)) + acos(clamp(b, -1, 1)) + sinh(c) - cosh(a) + tanh(b)",
        "Vector1",
    ),
    (
        "pow(abs(a) + 0.5, b) + exp(c * 0.5) + exp2(a) + log(abs(b) + 1) + log2(abs(c) + 0.5) + log10(abs(a) + 2)",
        "Vector4",
    ),
    ("a > b ? a : -b", "Vector3"),
    ("float3(a.x, b.yz) * a.zyx + b.rgb.bgr", "Vector3"),
    (
        "(float2)c.x + min(a, b) - max(a, 1) + sign(c) + abs(b) + radians(a) + degrees(b) * 0.01",
        "Vector2",
    ),
    ("mul(a, b) + mad(a, b, c) + rcp(abs(a) + 1) + sqrt(abs(b)) + mul(2, a)", "Vector3"),
    (
        "(a.x < b.y && c.z != 0 || !(a.y >= 1)) ? reflect(a, normalize(b + 5)) : all(a > 0) + any(b == 1)",
        "Vector3",
    ),
    ("a * (1 / 2) + 7 % 3 + 3 / 2.0 + a.xx.y", "Vector1"),
    ("float4(a, a) * b.x + (a <= b)", "Vector2"),
    ("a.w + normalize(b.x - 4) + length(b.y) + dot(a.z, b.z) + reflect(a.x, 1)", "Vector4"),
    ("-(a.yx - b) * 0.5h + 1.5e-1f", "Vector2"),
];

/// The settings compared on the GPU: all of [`setting_variants`] except Transform's tangent
/// space, which depends on the shaded point (the preview scene's values are checked instead).
pub fn gpu_setting_variants(name: &str) -> Vec<Map<String, J>> {
    setting_variants(name)
        .into_iter()
        .filter(|m| {
            name != "Transform"
                || !["from", "to"]
                    .iter()
                    .any(|k| m.get(*k).and_then(|v| v.as_str()) == Some("tangent"))
        })
        .collect()
}

/// Constant inputs a node needs for its settings to apply (Swizzle's mask may read any channel,
/// so its input is a vector4).
pub fn required_inputs(name: &str) -> Vec<(&'static str, Value)> {
    match name {
        "Swizzle" => vec![("In", Value::Vector4([0.1, -0.2, 0.3, 0.4]))],
        _ => Vec::new(),
    }
}

/// Node types built from a graph's declarations (not as one-node graphs).
pub fn is_special(name: &str) -> bool {
    matches!(
        name,
        "Property"
            | "Keyword"
            | "CustomFunction"
            | "SubGraph"
            | "Dropdown"
            | "BranchOnInputConnection"
    )
}

/// Nodes not compared with a CPU reference over generated inputs on the GPU, and why. The GPU
/// test checks each of them another way (named in the reason) and fails on a node type that is
/// neither compared nor listed here.
pub const GPU_NOT_GENERATED: &[(&str, &str)] = &[
    (
        "Property",
        "built from a graph's declarations: the cel graph tests render it",
    ),
    (
        "Keyword",
        "built from a graph's declarations: the cel graph tests render it",
    ),
    ("CustomFunction", "user code: the cel graph tests render it"),
    (
        "Dropdown",
        "built from a sub graph's dropdowns: rendered per SubGraph-node choice (keywords.rs)",
    ),
    (
        "BranchOnInputConnection",
        "built from a sub graph's inputs: rendered connected and not (keywords.rs)",
    ),
    (
        "SubGraph",
        "built from another file: the cel graph tests render it",
    ),
    ("Time", "frame value: checked against the preview scene"),
    ("Position", "geometry: checked against the preview scene"),
    (
        "NormalVector",
        "geometry: checked against the preview scene",
    ),
    (
        "TangentVector",
        "geometry: checked against the preview scene",
    ),
    (
        "BitangentVector",
        "geometry: checked against the preview scene",
    ),
    ("ViewDirection", "camera: checked against the preview scene"),
    (
        "ScreenPosition",
        "camera: checked against the preview scene",
    ),
    ("Ambient", "frame value: checked against the preview scene"),
    (
        "BakedGI",
        "reads the environment's SH: checked in a real scene with one (crates/assets/tests/environment.rs)",
    ),
    (
        "ReflectionProbe",
        "reads the environment cube: checked in a real scene with one (crates/assets/tests/environment.rs)",
    ),
    ("MainLight", "light: checked against the preview scene"),
    (
        "TransformationMatrix",
        "camera: checked through Multiply against the preview camera",
    ),
    (
        "Matrix3x3",
        "a matrix has no preview colour: reaches the GPU through Multiply",
    ),
    (
        "Matrix4x4",
        "a matrix has no preview colour: reaches the GPU through Multiply",
    ),
    (
        "Gradient",
        "a gradient has no preview colour: reaches the GPU through SampleGradient",
    ),
    (
        "Matrix2x2",
        "a matrix has no preview colour: reaches the GPU through Multiply in a chained graph",
    ),
    ("SamplerState", "a sampler has no preview colour"),
    ("UV", "mesh value: checked per pixel on the preview quad"),
    (
        "VertexColor",
        "mesh value: white on the preview quad; the vertex-colour example checks a glTF's",
    ),
    ("VertexID", "mesh value: checked on the preview quad"),
    ("InstanceID", "draw value: checked on the preview quad"),
    ("ViewVector", "camera: checked against the preview scene"),
    ("Camera", "camera: checked against the preview scene"),
    ("Object", "object: checked against the preview scene"),
    ("Screen", "frame value: checked against the preview scene"),
    (
        "SceneDepth",
        "reads the camera depth texture: checked in a real scene (crates/assets/tests/transparency.rs)",
    ),
    (
        "SceneDepthDifference",
        "reads the camera depth texture: checked in a real scene (crates/assets/tests/transparency.rs)",
    ),
    (
        "SceneColor",
        "reads the camera opaque texture: checked in a real scene (crates/assets/tests/transparency.rs)",
    ),
    (
        "SceneNormals",
        "reads the camera normals texture: checked in a real scene (crates/assets/tests/depth_normals.rs)",
    ),
    (
        "SampleTexture2D",
        "samples a texture: the white default is checked",
    ),
    (
        "SampleTexture2DLOD",
        "samples a texture: the white default is checked",
    ),
    (
        "NormalFromTexture",
        "samples a texture: checked on a height image with point sampling",
    ),
    (
        "GatherTexture2D",
        "gathers texels: checked texel by texel on a point-sampled 4 x 4 image",
    ),
    (
        "TextureSize",
        "reads a texture's size: checked on a 4 x 2 image and the 1 x 1 default",
    ),
    (
        "Texture2DAsset",
        "a texture constant: checked texel by texel through Sample Texture 2D (graph_nodes.rs)",
    ),
    (
        "SplitTextureTransform",
        "reads a texture's _ST: checked against graph and scene tilings (graph_nodes.rs)",
    ),
    (
        "CubemapAsset",
        "a cubemap constant: checked through Sample Cubemap on an equirectangular image",
    ),
    (
        "SampleCubemap",
        "samples a cubemap: checked along each axis on six single-colour faces",
    ),
    (
        "SampleReflectedCubemap",
        "samples a cubemap: checked on reflections that hit known faces",
    ),
    (
        "CalculateLevelOfDetailTexture2D",
        "derivatives of UV: checked analytically on the preview quad",
    ),
    (
        "Triplanar",
        "samples a texture: checked on point-sampled images against triplanar_* (graph_nodes.rs)",
    ),
    (
        "ParallaxMapping",
        "samples a texture and reads the view: checked on tilted quads (graph_nodes.rs)",
    ),
    (
        "ParallaxOcclusionMapping",
        "samples a texture and reads the view: checked on tilted quads (graph_nodes.rs)",
    ),
    ("DDX", "derivatives: checked on a constant (0)"),
    ("DDY", "derivatives: checked on a constant (0)"),
    ("DDXY", "derivatives: checked on a constant (0)"),
    (
        "IsFrontFace",
        "rasterizer value: checked on the preview quad",
    ),
    (
        "MatrixConstruction",
        "matrix outputs: checked through MatrixSplit in a chained graph",
    ),
    (
        "MatrixTranspose",
        "a matrix output: checked through MatrixSplit in a chained graph",
    ),
    (
        "Dither",
        "screen pixels: checked pixel by pixel against Unity's Bayer matrix",
    ),
];

/// The reason a node type is in [`GPU_NOT_GENERATED`].
pub fn gpu_not_generated(name: &str) -> Option<&'static str> {
    GPU_NOT_GENERATED
        .iter()
        .find(|(n, _)| *n == name)
        .map(|(_, why)| *why)
}

/// The GPU-vs-CPU tolerance of a node's outputs: 1e-4 x max(1, |value|) unless listed. Nodes
/// that hash with `fract(sin(x) * 43758.5453)` amplify the GPU's sine error (a few ulps of an
/// argument in the hundreds) by 43758, so their values agree only to ~1e-2; lavapipe's inverse
/// sine and cosine are accurate to ~3e-4.
pub fn gpu_tolerance(name: &str, settings: &Map<String, J>) -> f32 {
    let legacy = settings
        .get("hash_type")
        .and_then(|v| v.as_str())
        .is_some_and(|h| h.starts_with("Legacy"));
    match name {
        "RandomRange" | "NoiseSineWave" => 2e-2,
        // The Expression cases with inverse sines and cosines (see Arcsine).
        "Expression"
            if settings
                .get("expression")
                .and_then(|v| v.as_str())
                .is_some_and(|e| e.contains("asin") || e.contains("acos")) =>
        {
            1e-3
        }
        // lavapipe's asin/acos are polynomial fits good to ~3e-4 (absolute).
        "Arcsine" | "Arccosine" => 1e-3,
        "SimpleNoise" | "Voronoi" if legacy => 2e-2,
        _ => 1e-4,
    }
}

/// The inputs of a node that feed a sine hash (`fract(sin(x) * 43758.5453)`), if any. The hash
/// multiplies its argument's rounding by ~10^5 to 10^6 (Random Range: 12.99 × 43758 per unit
/// of Seed.x), so a value one ulp apart upstream (a length, an atan2 on the GPU) gives an
/// unrelated hash: these nodes are compared on exact constants only (the per-node tests), not
/// on values a graph computes. Not a math difference of either side (property-test seed 4).
pub fn sine_hash_inputs(name: &str) -> &'static [&'static str] {
    match name {
        "RandomRange" => &["Seed"],
        "NoiseSineWave" => &["In"],
        _ => &[],
    }
}

/// Whether `got` matches `want` within `tol` x max(1, |want|); NaN and infinities by class.
pub fn close_within(got: f32, want: f32, tol: f32) -> bool {
    if got.is_nan() || want.is_nan() {
        return got.is_nan() && want.is_nan();
    }
    if got.is_infinite() || want.is_infinite() {
        return got == want;
    }
    (got - want).abs() <= tol * 1f32.max(want.abs())
}

/// Ordinary input values, cycled through ports and channels.
pub const POOL: &[f32] = &[
    0.5, -1.25, 2.0, 0.0, 0.3, 1.0, -0.6, 3.5, 0.9, -2.0, 0.125, 1.7,
];

/// A node's input ports (name and type rule) for these settings.
pub fn input_ports(name: &str, settings: &Map<String, J>) -> Vec<(String, PortType)> {
    let graph = single_node_graph(name, settings.clone(), &required_inputs(name))
        .unwrap_or_else(|e| panic!("{name} {settings:?}: {e}"));
    let spec = graph.nodes[graph.node("node").unwrap()]
        .spec
        .clone()
        .unwrap();
    spec.inputs.iter().map(|p| (p.name.clone(), p.ty)).collect()
}

/// Generated input sets for a node: three sets per dynamic width (one set of three for nodes
/// without dynamic ports), values from [`POOL`]; boolean ports alternate.
pub fn generated_inputs(name: &str, ports: &[(String, PortType)]) -> Vec<Vec<(String, Value)>> {
    let dynamic = |t: &PortType| {
        matches!(
            t,
            PortType::Dynamic | PortType::DynamicMatrix | PortType::Any
        )
    };
    let has_dynamic = ports.iter().any(|(_, t)| dynamic(t));
    let widths: &[usize] = if has_dynamic { &[1, 2, 3, 4] } else { &[0] };
    let required = required_inputs(name);
    let mut sets = Vec::new();
    for &width in widths {
        for k in 0..3 {
            let mut set = Vec::new();
            for (j, (port, ty)) in ports.iter().enumerate() {
                if let Some((_, v)) = required.iter().find(|(p, _)| p == port) {
                    set.push((port.clone(), *v));
                    continue;
                }
                let ty = match ty {
                    PortType::Fixed(t) => *t,
                    t if dynamic(t) => ValueType::vector(width),
                    _ => continue,
                };
                let start = k * 5 + j * 3 + width;
                let channel = |c: usize| POOL[(start + c * 7) % POOL.len()];
                let v = match ty {
                    ValueType::Boolean => Value::Boolean((k + j) % 2 == 0),
                    ValueType::Float
                    | ValueType::Vector2
                    | ValueType::Vector3
                    | ValueType::Vector4 => {
                        let n = ty.width().unwrap();
                        Value::vector(&(0..n).map(channel).collect::<Vec<_>>())
                    }
                    _ => continue,
                };
                set.push((port.clone(), v));
            }
            sets.push(set);
        }
        if !required.is_empty() {
            break;
        }
    }
    sets
}

fn f(x: f32) -> Value {
    Value::Float(x)
}
fn v2(x: f32, y: f32) -> Value {
    Value::Vector2([x, y])
}
fn v3(x: f32, y: f32, z: f32) -> Value {
    Value::Vector3([x, y, z])
}
fn v4(x: f32, y: f32, z: f32, w: f32) -> Value {
    Value::Vector4([x, y, z, w])
}

/// Edge cases per node type, as docs/nodes.md defines them (undefined ones left out).
/// Constants are JSON numbers, so infinities and NaN come from the node's own arithmetic.
pub fn edge_cases(name: &str) -> Vec<Vec<(&'static str, Value)>> {
    let m3 = Value::Matrix3([[1.0, 0.0, 0.0], [0.0, 2.0, 0.0], [0.5, 0.0, 3.0]]);
    let m2 = Value::Matrix2([[1.0, -0.5], [2.0, 3.0]]);
    match name {
        // Each condition met once (first match wins), fractional predicates, none met.
        "Switch" => [0.0, 1.0, 1.5, 2.0, -0.5, 7.0]
            .iter()
            .map(|&p| {
                vec![
                    ("Predicate", f(p)),
                    ("Fallback", f(-1.0)),
                    ("A", f(0.25)),
                    ("B", v3(0.75, 0.5, 0.125)),
                ]
            })
            .collect(),
        "Add" => vec![
            vec![("A", f(3e38)), ("B", f(3e38))],
            vec![("A", v3(0.0, 0.0, 0.0)), ("B", v3(0.0, 0.0, 0.0))],
        ],
        "Multiply" => vec![
            vec![("A", f(1e30)), ("B", f(-1e30))],
            vec![("A", m3), ("B", v3(1.0, 2.0, 3.0))],
            vec![("A", v3(1.0, 2.0, 3.0)), ("B", m3)],
            vec![
                (
                    "A",
                    Value::Matrix4([
                        [1.0, 0.0, 0.0, 0.0],
                        [0.0, 1.0, 0.0, 0.0],
                        [0.0, 0.0, 1.0, 0.0],
                        [1.0, 2.0, 3.0, 1.0],
                    ]),
                ),
                ("B", v4(0.5, 0.25, -1.0, 1.0)),
            ],
            // matrix2 (rows (1, 2), (-0.5, 3)) with vectors and a wider vector (truncated);
            // matrix outputs have no preview colour (nodes.rs checks them on the CPU).
            vec![("A", m2), ("B", v2(0.25, -1.0))],
            vec![("A", v2(0.25, -1.0)), ("B", m2)],
            vec![("A", m2), ("B", v4(2.0, 0.5, 7.0, 9.0))],
        ],
        "SampleGradient" => {
            let g = |fixed: bool, colors: &[[f32; 4]], alphas: &[[f32; 2]]| {
                Value::Gradient(crate::types::Gradient::new(fixed, colors, alphas).unwrap())
            };
            // Three colour keys (unsorted: sorted on parsing), two alpha keys.
            let three = [
                [1.0, 0.0, 0.0, 0.0],
                [0.0, 0.0, 1.0, 1.0],
                [0.0, 1.0, 0.0, 0.4],
            ];
            let alphas = [[0.0, 0.25], [1.0, 0.75]];
            let eight: Vec<[f32; 4]> = (0..8)
                .map(|i| {
                    [
                        (i % 3) as f32 * 0.5,
                        (i % 2) as f32,
                        i as f32 / 7.0,
                        i as f32 / 7.0,
                    ]
                })
                .collect();
            let mut cases = Vec::new();
            for t in [-0.5, 0.0, 0.2, 0.4, 0.401, 0.7, 1.0, 1.5] {
                for fixed in [false, true] {
                    cases.push(vec![
                        ("Gradient", g(fixed, &three, &alphas)),
                        ("Time", f(t)),
                    ]);
                }
            }
            for t in [0.05, 0.33, 0.9] {
                cases.push(vec![
                    ("Gradient", g(false, &eight, &alphas)),
                    ("Time", f(t)),
                ]);
                cases.push(vec![("Gradient", g(true, &eight, &alphas)), ("Time", f(t))]);
            }
            // One key each: the key's value everywhere. Two keys at one time: a step (away
            // from the key's own time, where 0 / 0 is undefined).
            let one = g(false, &[[0.2, 0.4, 0.6, 0.5]], &[[0.3, 0.5]]);
            let step = g(
                false,
                &[[0.0, 0.0, 0.0, 0.5], [1.0, 1.0, 1.0, 0.5]],
                &[[1.0, 0.0]],
            );
            for t in [0.0, 0.75] {
                cases.push(vec![("Gradient", one), ("Time", f(t))]);
                cases.push(vec![("Gradient", step), ("Time", f(t))]);
            }
            cases
        }
        "Divide" => vec![
            vec![("A", f(1.0)), ("B", f(0.0))],
            vec![("A", f(-1.0)), ("B", f(0.0))],
            vec![("A", f(0.0)), ("B", f(0.0))],
        ],
        "Power" => vec![
            vec![("A", f(2.0)), ("B", f(-1.0))],
            vec![("A", f(0.0)), ("B", f(2.0))],
            vec![("A", f(0.0)), ("B", f(-1.0))],
            vec![("A", f(-2.0)), ("B", f(2.0))],
            vec![("A", v3(4.0, 0.25, 9.0)), ("B", f(-0.5))],
        ],
        "SquareRoot" => vec![
            vec![("In", f(-1.0))],
            vec![("In", f(0.0))],
            vec![("In", f(4.0))],
        ],
        "Reciprocal" => vec![
            vec![("In", f(0.0))],
            vec![("In", f(-0.0))],
            vec![("In", f(4.0))],
        ],
        "Clamp" => vec![vec![("In", f(0.5)), ("Min", f(2.0)), ("Max", f(1.0))]],
        "Saturate" => vec![vec![("In", f(-0.5))], vec![("In", f(1.5))]],
        "Lerp" => vec![vec![("A", f(1.0)), ("B", f(3.0)), ("T", f(1.5))]],
        "InverseLerp" => vec![
            vec![("A", f(1.0)), ("B", f(1.0)), ("T", f(2.0))],
            vec![("A", f(1.0)), ("B", f(1.0)), ("T", f(0.0))],
            vec![("A", f(1.0)), ("B", f(1.0)), ("T", f(1.0))],
        ],
        "Remap" => vec![
            vec![
                ("In", f(0.5)),
                ("InMinMax", v2(1.0, 1.0)),
                ("OutMinMax", v2(0.0, 1.0)),
            ],
            vec![
                ("In", f(1.0)),
                ("InMinMax", v2(1.0, 1.0)),
                ("OutMinMax", v2(0.0, 1.0)),
            ],
            vec![
                ("In", f(3.0)),
                ("InMinMax", v2(0.0, 2.0)),
                ("OutMinMax", v2(-1.0, 1.0)),
            ],
        ],
        "Step" => vec![
            vec![("Edge", f(0.5)), ("In", f(0.5))],
            vec![("Edge", f(0.5)), ("In", f(0.25))],
        ],
        "Smoothstep" => vec![
            vec![("Edge1", f(1.0)), ("Edge2", f(1.0)), ("In", f(0.5))],
            vec![("Edge1", f(1.0)), ("Edge2", f(1.0)), ("In", f(1.5))],
            vec![("Edge1", f(1.0)), ("Edge2", f(0.0)), ("In", f(0.25))],
            vec![("Edge1", f(0.0)), ("Edge2", f(1.0)), ("In", f(0.25))],
        ],
        "Ceiling" => vec![vec![("In", f(-0.5))]],
        "Round" => vec![
            vec![("In", f(2.5))],
            vec![("In", f(3.5))],
            vec![("In", f(-2.5))],
        ],
        "Fraction" => vec![vec![("In", f(-0.25))]],
        "Modulo" => vec![
            vec![("A", f(-3.5)), ("B", f(2.0))],
            vec![("A", f(3.0)), ("B", f(0.0))],
        ],
        "Exponential" => vec![vec![("In", f(200.0))]],
        "Log" => vec![
            vec![("In", f(0.0))],
            vec![("In", f(-1.0))],
            vec![("In", f(100.0))],
        ],
        "Posterize" => vec![
            vec![("In", f(0.3)), ("Steps", f(0.0))],
            vec![("In", f(0.7)), ("Steps", f(4.0))],
        ],
        "Normalize" => vec![vec![("In", v3(0.0, 0.0, 0.0))], vec![("In", f(-3.0))]],
        "Length" => vec![
            vec![("In", v3(0.0, 0.0, 0.0))],
            vec![("In", v4(1.0, 2.0, 2.0, 4.0))],
        ],
        "CrossProduct" => vec![vec![("A", v3(1.0, 0.0, 0.0)), ("B", v3(0.0, 1.0, 0.0))]],
        "Reflect" => vec![vec![
            ("In", v3(1.0, -1.0, 0.0)),
            ("Normal", v3(0.0, 1.0, 0.0)),
        ]],
        "FresnelEffect" => vec![
            vec![
                ("Normal", v3(0.0, 0.0, 1.0)),
                ("ViewDir", v3(0.0, 0.0, -1.0)),
                ("Power", f(2.0)),
            ],
            vec![
                ("Normal", v3(0.0, 0.0, 2.0)),
                ("ViewDir", v3(0.0, 1.0, 1.0)),
                ("Power", f(3.0)),
            ],
            vec![
                ("Normal", v3(0.0, 0.0, 0.0)),
                ("ViewDir", v3(0.0, 0.0, 1.0)),
                ("Power", f(1.0)),
            ],
        ],
        "NormalBlend" => vec![
            vec![("A", v3(0.0, 0.0, -1.0)), ("B", v3(0.0, 0.0, 1.0))],
            vec![("A", v3(0.3, 0.1, 0.9)), ("B", v3(-0.2, 0.4, 0.8))],
        ],
        "NormalStrength" => vec![vec![("In", v3(0.2, 0.3, 0.9)), ("Strength", f(0.0))]],
        "NormalUnpack" => vec![
            vec![("In", v4(0.5, 0.5, 1.0, 1.0))],
            vec![("In", v4(1.0, 1.0, 0.0, 0.0))],
            vec![("In", v4(0.75, 0.25, 0.9, 1.0))],
        ],
        "ColorspaceConversion" => vec![
            vec![("In", v3(0.5, 0.5, 0.5))],
            vec![("In", v3(-0.2, 0.02, 1.0))],
            vec![("In", v3(0.0, 0.0, 0.0))],
        ],
        "Blend" => vec![
            vec![("Base", f(0.0)), ("Blend", f(0.5)), ("Opacity", f(1.0))],
            vec![("Base", f(0.5)), ("Blend", f(1.0)), ("Opacity", f(0.5))],
            vec![("Base", f(0.6)), ("Blend", f(0.25)), ("Opacity", f(0.0))],
            vec![
                ("Base", v3(0.2, 0.6, 0.9)),
                ("Blend", v3(0.7, 0.3, 0.5)),
                ("Opacity", f(0.8)),
            ],
        ],
        "Hue" => vec![
            vec![("In", v3(1.0, 0.0, 0.0)), ("Offset", f(120.0))],
            vec![("In", v3(0.5, 0.5, 0.5)), ("Offset", f(-90.0))],
        ],
        "Saturation" => vec![
            vec![("In", v3(0.2, 0.6, 0.9)), ("Saturation", f(0.0))],
            vec![("In", v3(0.2, 0.6, 0.9)), ("Saturation", f(2.0))],
        ],
        "Contrast" => vec![vec![("In", v3(0.2, 0.6, 0.9)), ("Contrast", f(0.0))]],
        "Comparison" => vec![vec![("A", f(1.0)), ("B", f(1.0))]],
        "Split" => vec![vec![("In", v2(0.25, -0.5))]],
        "DotProduct" => vec![vec![("A", v3(0.0, 0.0, 0.0)), ("B", v3(1.0, 2.0, 3.0))]],
        "Distance" => vec![vec![("A", v3(1.0, 2.0, 3.0)), ("B", v3(1.0, 2.0, 3.0))]],
        _ => more_edge_cases(name),
    }
}

/// Edge cases of the nodes added for Unity parity.
fn more_edge_cases(name: &str) -> Vec<Vec<(&'static str, Value)>> {
    let uv = |x: f32, y: f32| vec![("UV", v2(x, y))];
    match name {
        "Arccosine" | "Arcsine" => vec![vec![("In", f(1.0))], vec![("In", f(-1.0))]],
        "Arctangent2" => vec![
            vec![("A", f(0.0)), ("B", f(-1.0))],
            vec![("A", f(-1.0)), ("B", f(0.0))],
        ],
        "HyperbolicCosine" | "HyperbolicSine" => vec![vec![("In", f(100.0))]],
        "Sign" => vec![vec![("In", v3(0.0, -0.0, -3.0))]],
        "Truncate" => vec![vec![("In", v3(-1.5, 1.5, -0.25))]],
        "ReciprocalSquareRoot" => vec![vec![("In", f(0.25))]],
        "SquareWave" => vec![vec![("In", f(0.5))], vec![("In", f(-0.25))]],
        "SawtoothWave" | "TriangleWave" => vec![vec![("In", f(0.5))], vec![("In", f(-0.5))]],
        "Projection" | "Rejection" => {
            vec![vec![("A", v3(1.0, 2.0, 3.0)), ("B", v3(0.0, 0.0, 0.0))]]
        }
        "SphereMask" => vec![vec![
            ("Coords", v2(0.5, 0.9)),
            ("Center", v2(0.5, 0.5)),
            ("Hardness", f(1.0)),
        ]],
        "RotateAboutAxis" => vec![vec![
            ("In", v3(1.0, 0.0, 0.0)),
            ("Axis", v3(0.0, 0.0, 2.0)),
            ("Rotation", f(1.5707964)),
        ]],
        "Refract" => vec![
            // Past the critical angle (glass to air) and straight through.
            vec![
                ("Incident", v3(0.995, -0.0995, 0.0)),
                ("Normal", v3(0.0, 1.0, 0.0)),
                ("IORSource", f(1.5)),
                ("IORMedium", f(1.0)),
            ],
            vec![
                ("Incident", v3(0.0, -1.0, 0.0)),
                ("Normal", v3(0.0, 1.0, 0.0)),
                ("IORSource", f(1.0)),
                ("IORMedium", f(1.33)),
            ],
        ],
        "Flipbook" => vec![
            vec![
                ("UV", v2(0.25, 0.5)),
                ("Width", f(4.0)),
                ("Height", f(2.0)),
                ("Tile", f(5.0)),
            ],
            vec![
                ("UV", v2(0.25, 0.5)),
                ("Width", f(4.0)),
                ("Height", f(2.0)),
                ("Tile", f(9.0)),
            ],
            vec![
                ("UV", v2(0.25, 0.5)),
                ("Width", f(4.0)),
                ("Height", f(2.0)),
                ("Tile", f(-1.0)),
            ],
        ],
        "GradientNoise" | "SimpleNoise" | "Voronoi" => {
            vec![
                uv(0.3, 0.7),
                uv(0.0, 0.0),
                uv(-2.37, 5.81),
                uv(12.5, -0.125),
            ]
        }
        "Ellipse" | "Polygon" | "Rectangle" | "RoundedRectangle" | "Checkerboard" => {
            vec![uv(0.5, 0.5), uv(0.0, 0.0), uv(0.9, 0.5), uv(0.6, 0.3)]
        }
        // Not the centre: atan2(0, 0) is undefined.
        "RoundedPolygon" => vec![
            uv(0.5, 0.6),
            uv(0.0, 0.0),
            uv(0.9, 0.5),
            uv(0.6, 0.3),
            vec![("UV", v2(0.7, 0.45)), ("Roundness", f(1.0))],
            vec![
                ("UV", v2(0.2, 0.8)),
                ("Roundness", f(0.0)),
                ("Sides", f(3.0)),
            ],
            vec![("UV", v2(0.55, 0.35)), ("Sides", f(4.7)), ("Width", f(0.0))],
            vec![("UV", v2(0.3, 0.4)), ("Sides", f(8.0)), ("Height", f(-0.5))],
        ],
        "WhiteBalance" => vec![
            vec![
                ("In", v3(0.2, 0.5, 0.8)),
                ("Temperature", f(0.0)),
                ("Tint", f(0.0)),
            ],
            vec![
                ("In", v3(0.2, 0.5, 0.8)),
                ("Temperature", f(-1.0)),
                ("Tint", f(0.5)),
            ],
        ],
        "ReplaceColor" | "ColorMask" => vec![vec![
            ("In", v3(0.5, 0.5, 0.5)),
            ("Range", f(0.0)),
            ("Fuzziness", f(0.0)),
        ]],
        "NormalReconstructZ" => vec![vec![("In", v2(0.8, 0.8))], vec![("In", v2(0.0, 0.0))]],
        "Blackbody" => vec![
            vec![("Temperature", f(500.0))],
            vec![("Temperature", f(6500.0))],
            vec![("Temperature", f(12000.0))],
        ],
        "IsNaN" | "IsInfinite" => vec![vec![("In", f(3e38))]],
        "Append" => vec![
            vec![("A", f(0.5)), ("B", v3(1.0, 2.0, 3.0))],
            vec![("A", v2(0.5, -1.0)), ("B", v2(2.0, 3.0))],
            vec![("A", v3(0.5, -1.0, 0.25)), ("B", v2(2.0, 3.0))],
            vec![("A", v4(0.5, -1.0, 0.25, 4.0)), ("B", f(9.0))],
            vec![("A", v2(0.5, -1.0)), ("B", f(7.0))],
        ],
        "MatrixSplit" | "MatrixDeterminant" => vec![
            vec![(
                "In",
                Value::Matrix4([
                    [1.0, 2.0, 0.5, 0.0],
                    [0.0, 3.0, -1.0, 0.25],
                    [2.0, 0.0, 1.0, 0.0],
                    [0.5, 1.5, -2.0, 1.0],
                ]),
            )],
            vec![(
                "In",
                Value::Matrix3([[2.0, 0.0, 1.0], [1.0, 3.0, 0.0], [0.0, -1.0, 4.0]]),
            )],
        ],
        _ => Vec::new(),
    }
}

/// Nodes whose NaN results come from `saturate(NaN)` or `min(x, NaN)` (undefined on GPUs).
const NAN_UNDEFINED: &[&str] = &[
    "Ellipse",
    "Polygon",
    "Rectangle",
    "RoundedRectangle",
    "RoundedPolygon",
    "Checkerboard",
    "SphereMask",
    "ReplaceColor",
    "ColorMask",
    "NormalReconstructZ",
    "FadeTransition",
];

/// Cases docs/nodes.md calls undefined (not compared), and generated inputs outside a
/// formula's well-conditioned range.
pub fn skip(name: &str, settings: &Map<String, J>, inputs: &[(String, Value)]) -> bool {
    let get = |p: &str| {
        inputs
            .iter()
            .find(|(n, _)| n == p)
            .map(|(_, v)| v.channels())
    };
    let any2 = |a: &str, b: &str, pred: &dyn Fn(f32, f32) -> bool| -> bool {
        match (get(a), get(b)) {
            (Some(x), Some(y)) => {
                let n = x.len().max(y.len());
                (0..n).any(|i| {
                    let xi = x[if x.len() == 1 { 0 } else { i }];
                    let yi = y[if y.len() == 1 { 0 } else { i }];
                    pred(xi, yi)
                })
            }
            _ => false,
        }
    };
    match name {
        // pow(0, 0) and negative bases are undefined (docs/nodes.md): lavapipe's pow gives the
        // real power for integer exponents (pow(-2, 2) = 4).
        "Power" => any2("A", "B", &|a, b| (a == 0.0 && b == 0.0) || a < 0.0),
        // Power 0 with dot = 1 is pow(0, 0). Zero vectors: normalize gives NaN, and
        // saturate(NaN) is undefined (lavapipe gives 0, so the result is 1).
        "FresnelEffect" => {
            get("Power").is_some_and(|p| p[0] == 0.0)
                || ["Normal", "ViewDir"]
                    .iter()
                    .any(|p| get(p).is_some_and(|v| v.iter().all(|x| *x == 0.0)))
        }
        // Exactly at equal edges: 0 / 0, undefined.
        "Smoothstep" => {
            let (e1, e2, x) = (get("Edge1"), get("Edge2"), get("In"));
            match (e1, e2, x) {
                (Some(a), Some(b), Some(x)) => (0..a.len().max(b.len()).max(x.len())).any(|i| {
                    let c = |v: &Vec<f32>| v[if v.len() == 1 { 0 } else { i }];
                    c(&a) == c(&b) && c(&a) == c(&x)
                }),
                _ => false,
            }
        }
        // SoftLight takes sqrt(Base) of negative generated bases (NaN in one branch, multiplied
        // by 0): the CPU and GPU agree only where Base >= 0; edge cases cover the mode.
        "Blend" => {
            settings.get("mode").and_then(|m| m.as_str()) == Some("SoftLight")
                && get("Base").is_some_and(|b| b.iter().any(|x| *x < 0.0))
        }
        _ => more_skips(name, settings, &get),
    }
}

fn more_skips(
    name: &str,
    settings: &Map<String, J>,
    get: &dyn Fn(&str) -> Option<Vec<f32>>,
) -> bool {
    let any =
        |p: &str, pred: &dyn Fn(f32) -> bool| get(p).is_some_and(|v| v.iter().any(|x| pred(*x)));
    let _ = settings;
    match name {
        // Outside the domain: indeterminate in WGSL.
        "Arccosine" | "Arcsine" => any("In", &|x| x.abs() > 1.0),
        "ReciprocalSquareRoot" => any("In", &|x| x <= 0.0),
        "Blackbody" => any("Temperature", &|t| t <= 0.0),
        // fmod(x, 0) is undefined (lavapipe: inf; IEEE: NaN).
        "Flipbook" => match (get("Width"), get("Height")) {
            (Some(w), Some(h)) => w[0] * h[0] == 0.0,
            (Some(w), None) => w[0] == 0.0,
            (None, Some(h)) => h[0] == 0.0,
            _ => false,
        },
        // At the centre the angle is atan2(0, 0), undefined (lavapipe: 3π/4).
        "PolarCoordinates" => match (get("UV"), get("Center")) {
            (Some(uv), Some(c)) => (0..2).all(|i| {
                uv[if uv.len() == 1 {
                    0
                } else {
                    i.min(uv.len() - 1)
                }] == c[if c.len() == 1 { 0 } else { i.min(c.len() - 1) }]
            }),
            _ => false,
        },
        // Fewer than 3 sides is no polygon: half a side's angle reaches π (or π/2) and the
        // chamfer ratio divides by tan(π) ≈ ±1e-7, whose sign and size differ between
        // implementations (docs/nodes.md: undefined).
        "RoundedPolygon" => any("Sides", &|n| n.abs().floor() < 3.0),
        // atan2(0, 0) is undefined.
        "Arctangent2" => match (get("A"), get("B")) {
            (Some(a), Some(b)) => (0..a.len().max(b.len())).any(|i| {
                a[if a.len() == 1 { 0 } else { i }] == 0.0
                    && b[if b.len() == 1 { 0 } else { i }] == 0.0
            }),
            _ => false,
        },
        _ => false,
    }
}

/// One one-node case: a node type, its settings and constant inputs.
#[derive(Debug, Clone)]
pub struct NodeCase {
    /// The node type.
    pub node_type: &'static str,
    /// Its settings.
    pub settings: Map<String, J>,
    /// Constant inputs by port.
    pub inputs: Vec<(String, Value)>,
}

impl NodeCase {
    /// A label for failure messages.
    pub fn label(&self) -> String {
        format!("{} {:?} {:?}", self.node_type, self.settings, self.inputs)
    }
}

/// The cases the GPU compares for a node type: every GPU setting variant with the generated
/// inputs and the edge cases, less the skipped ones.
pub fn gpu_cases(node_type: &'static str) -> Vec<NodeCase> {
    let mut cases = Vec::new();
    for settings in gpu_setting_variants(node_type) {
        let ports = input_ports(node_type, &settings);
        let mut sets = generated_inputs(node_type, &ports);
        for edge in edge_cases(node_type) {
            let mut set: Vec<(String, Value)> =
                edge.into_iter().map(|(p, v)| (p.to_string(), v)).collect();
            for (p, v) in required_inputs(node_type) {
                if !set.iter().any(|(q, _)| q == p) {
                    set.push((p.to_string(), v));
                }
            }
            sets.push(set);
        }
        for inputs in sets {
            if skip(node_type, &settings, &inputs) {
                continue;
            }
            if NAN_UNDEFINED.contains(&node_type) && cpu_has_nan(node_type, &settings, &inputs) {
                continue;
            }
            cases.push(NodeCase {
                node_type,
                settings: settings.clone(),
                inputs,
            });
        }
    }
    cases
}

/// Whether any output of the one-node case is NaN on the CPU reference.
fn cpu_has_nan(node_type: &str, settings: &Map<String, J>, inputs: &[(String, Value)]) -> bool {
    let refs: Vec<(&str, Value)> = inputs.iter().map(|(p, v)| (p.as_str(), *v)).collect();
    let Ok(graph) = single_node_graph(node_type, settings.clone(), &refs) else {
        return false;
    };
    let spec = graph.nodes[graph.node("node").unwrap()]
        .spec
        .clone()
        .unwrap();
    spec.outputs.iter().any(|p| {
        graph
            .evaluate("node", &p.name, &crate::EvalContext::default())
            .is_ok_and(|v| v.channels().iter().any(|x| x.is_nan()))
    })
}

/// One graph holding every case as node `c{i}` (its settings and constant inputs), for
/// [`crate::compile_preview_grid`] and [`ResolvedGraph::evaluate`].
pub fn grid_graph(cases: &[NodeCase]) -> Result<Arc<ResolvedGraph>, GraphErrors> {
    let nodes: Vec<J> = cases
        .iter()
        .enumerate()
        .map(|(i, c)| {
            let mut node = c.settings.clone();
            node.insert("id".into(), format!("c{i}").into());
            node.insert("type".into(), c.node_type.into());
            let constants: Map<String, J> = c
                .inputs
                .iter()
                .map(|(p, v)| (p.clone(), v.to_json()))
                .collect();
            node.insert("inputs".into(), J::Object(constants));
            J::Object(node)
        })
        .collect();
    let doc = json!({
        "format": 1,
        "kind": "unlit",
        "name": "node grid",
        "nodes": nodes,
        "edges": [],
    });
    let text = serde_json::to_string_pretty(&doc).expect("JSON");
    crate::parse(
        &text,
        std::path::Path::new("node_grid.graph.json"),
        &crate::FsFiles,
    )
}

// ---- random graphs (the property tests) ---------------------------------------------------------

/// A node type of the random-graph pool: its input ports (name, and whether an unconnected one
/// reads a mesh or camera binding) and output ports, with default settings.
#[derive(Debug, Clone)]
pub struct PoolNode {
    /// The node type.
    pub name: &'static str,
    /// Input ports: name, and whether the default is a [`crate::nodes::Binding`].
    pub inputs: Vec<(String, bool)>,
    /// Output ports.
    pub outputs: Vec<String>,
}

/// Node types whose ports, with default settings, are all floats or vectors (no textures,
/// samplers, matrices or booleans, which only specific sources can feed), and whose unconnected
/// inputs need nothing: any float or vector output may feed any of their inputs (Shader Graph's
/// promotion and truncation rules), so every graph of them is well typed.
pub fn numeric_nodes() -> Vec<PoolNode> {
    use crate::nodes::{library, PortDefault, Settings};
    let numeric = |ty: PortType| match ty {
        PortType::Dynamic => true,
        PortType::Fixed(t) => matches!(
            t,
            ValueType::Float | ValueType::Vector2 | ValueType::Vector3 | ValueType::Vector4
        ),
        _ => false,
    };
    let empty = Map::new();
    library()
        .iter()
        .filter(|d| {
            !matches!(
                d.name,
                "Property" | "Keyword" | "CustomFunction" | "SubGraph" | "Redirect"
                // Its mask must fit its input's width: a rule of its own, tested in nodes.rs.
                | "Swizzle"
                // Its settings are the point (the default passes one input through): its own
                // cases (EXPRESSION_CASES) cover it, and the seeds' pools stay as they were.
                | "Expression"
                // Full-screen graphs only (random graphs are unlit); tests/full_screen.rs.
                | "URPSampleBuffer"
            )
        })
        .filter_map(|d| {
            let spec = (d.build)(&Settings::new(&empty)).ok()?;
            let ok = spec.inputs.iter().all(|p| {
                numeric(p.ty)
                    && !matches!(
                        p.default,
                        PortDefault::Required | PortDefault::TextureSampler
                    )
            }) && !spec.outputs.is_empty()
                && spec.outputs.iter().all(|p| numeric(p.ty));
            ok.then(|| PoolNode {
                name: d.name,
                inputs: spec
                    .inputs
                    .iter()
                    .map(|p| (p.name.clone(), matches!(p.default, PortDefault::Binding(_))))
                    .collect(),
                outputs: spec.outputs.iter().map(|p| p.name.clone()).collect(),
            })
        })
        .collect()
}

/// [`numeric_nodes`] whose outputs depend on their inputs and settings only (not on the mesh,
/// camera, light, time or pixel: those in [`GPU_NOT_GENERATED`]), so a graph of them with
/// constant inputs has one value the CPU reference computes.
pub fn constant_nodes() -> Vec<PoolNode> {
    numeric_nodes()
        .into_iter()
        .filter(|n| gpu_not_generated(n.name).is_none())
        .collect()
}

/// One input port's source in a random graph: unconnected (its default), a constant, or an
/// edge from an earlier node (by index modulo how many precede) and one of its outputs (modulo
/// how many it has).
#[derive(Debug, Clone)]
pub enum Source {
    /// The port's default.
    Default,
    /// A constant.
    Constant(Value),
    /// An edge from (earlier node, output).
    Edge(usize, usize),
}

/// Builds the graph JSON of a random shape: per node, an index into `pool` (modulo its length)
/// and the sources of its first inputs; node `n{i}` for shape entry `i`, the last node's first
/// output feeding `BaseColor`. With `constant`, a port whose default is a binding (or an edge
/// on the first node, which has no earlier node) gets a constant from [`POOL`] instead, so the
/// whole graph is constant.
pub fn random_graph(pool: &[PoolNode], shape: &[(usize, Vec<Source>)], constant: bool) -> String {
    let mut nodes = Vec::new();
    let mut edges = Vec::new();
    let mut outputs_of: Vec<&[String]> = Vec::new();
    for (i, (type_index, sources)) in shape.iter().enumerate() {
        let Some(node) = pool.get(type_index % pool.len().max(1)) else {
            break;
        };
        let mut constants = Map::new();
        for (p, ((port, binding), source)) in node
            .inputs
            .iter()
            .zip(sources.iter().chain(std::iter::repeat(&Source::Default)))
            .enumerate()
        {
            let edge_from = match source {
                Source::Edge(n, o) if i > 0 => {
                    let from = n % i;
                    outputs_of
                        .get(from)
                        .and_then(|outs| outs.get(o % outs.len().max(1)))
                        .map(|out| (from, out))
                }
                _ => None,
            };
            match (source, edge_from) {
                (_, Some((from, out))) => edges
                    .push(json!({"from": format!("n{from}.{out}"), "to": format!("n{i}.{port}")})),
                (Source::Constant(v), _) => {
                    constants.insert(port.clone(), v.to_json());
                }
                _ if constant && *binding => {
                    let v = POOL[(i * 5 + p * 3) % POOL.len()];
                    constants.insert(port.clone(), Value::Float(v).to_json());
                }
                _ => {}
            }
        }
        nodes.push(json!({"id": format!("n{i}"), "type": node.name, "inputs": constants}));
        outputs_of.push(&node.outputs);
    }
    let last = outputs_of.len().saturating_sub(1);
    let base_color = outputs_of
        .last()
        .and_then(|outs| outs.first())
        .map(|out| format!("n{last}.{out}"));
    let doc = json!({
        "format": 1,
        "kind": "unlit",
        "nodes": nodes,
        "edges": edges,
        "outputs": {"BaseColor": base_color},
    });
    format!("{doc:#}")
}

/// A graph (with its sub graph in memory) that uses special node `name` (`Keyword` with an
/// enum keyword of three entries, `Dropdown`, `BranchOnInputConnection`) on values of vector
/// width `width` (1 to 4): the coverage of `every_node_compiles_for_every_setting_and_width`
/// for the nodes a one-node graph cannot hold. Its `Color` is the sum of every choice.
pub fn special_node_graph(name: &str, width: usize) -> Result<Arc<ResolvedGraph>, GraphErrors> {
    let ty = ValueType::vector(width);
    let c = |x: f32| Value::splat(ty, x).to_json();
    let type_name = ty.name();
    let sub = json!({
        "format": 1, "kind": "subgraph", "name": "choices",
        "dropdowns": [{"name": "Mode", "entries": ["A", "B", "C"], "default": "B"}],
        "inputs": [{"name": "Tint", "type": type_name, "default": c(0.5)}],
        "nodes": [
            {"id": "tint", "type": "Property", "property": "Tint"},
            {"id": "dd", "type": "Dropdown", "dropdown": "Mode",
             "inputs": {"A": c(0.1), "C": c(0.3)}},
            {"id": "boic", "type": "BranchOnInputConnection", "input": "Tint",
             "inputs": {"NotConnected": c(0.25)}}
        ],
        "edges": [
            {"from": "tint.Out", "to": "dd.B"},
            {"from": "tint.Out", "to": "boic.Connected"}
        ],
        "outputs": [
            {"name": "Dropdown", "type": type_name, "from": "dd.Out"},
            {"name": "Connection", "type": type_name, "from": "boic.Out"}
        ]
    });
    let (nodes, edges, keywords) = match name {
        "Keyword" => (
            json!([{"id": "k", "type": "Keyword", "keyword": "_MODE",
                    "inputs": {"First": c(0.1), "Second": c(0.2), "Third": c(0.3)}}]),
            json!([{"from": "k.Out", "to": "sum.A"}]),
            json!([{"name": "Mode", "reference": "_MODE", "type": "enum",
                    "definition": "multi_compile", "default": "Second",
                    "entries": [{"name": "First", "reference": "FIRST"},
                                {"name": "Second", "reference": "SECOND"},
                                {"name": "Third", "reference": "THIRD"}]}]),
        ),
        "Dropdown" | "BranchOnInputConnection" => {
            let port = if name == "Dropdown" {
                "Dropdown"
            } else {
                "Connection"
            };
            (
                json!([
                    {"id": "v", "type": "Float", "inputs": {"X": 0.75}},
                    {"id": "s1", "type": "SubGraph", "graph": "choices.subgraph.json",
                     "dropdowns": {"Mode": "C"}},
                    {"id": "s2", "type": "SubGraph", "graph": "choices.subgraph.json"}
                ]),
                json!([
                    {"from": "v.Out", "to": "s1.Tint"},
                    {"from": format!("s1.{port}"), "to": "sum.A"},
                    {"from": format!("s2.{port}"), "to": "sum.B"}
                ]),
                json!([]),
            )
        }
        other => panic!("{other} is no special node with a fixture"),
    };
    let mut nodes = nodes.as_array().cloned().unwrap_or_default();
    nodes.push(json!({"id": "sum", "type": "Add", "inputs": {"A": c(0.0), "B": c(0.0)}}));
    let doc = json!({
        "format": 1, "kind": "unlit", "name": format!("{name} {width}"),
        "settings": {"cast_shadows": false},
        "keywords": keywords,
        "nodes": nodes,
        "edges": edges,
        "outputs": {"Color": "sum.Out"}
    });
    let mut files = std::collections::HashMap::new();
    files.insert(
        std::path::PathBuf::from("special/choices.subgraph.json"),
        format!("{sub:#}"),
    );
    crate::parse(
        &format!("{doc:#}"),
        std::path::Path::new("special/graph.graph.json"),
        &files,
    )
}
