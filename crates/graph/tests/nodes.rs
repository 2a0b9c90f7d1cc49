//! Every node of the library: its generated code compiles (naga_oil + naga validation) for
//! every setting and dynamic width, and its CPU reference gives the documented values,
//! including the edge cases docs/nodes.md lists.

use penumbra_graph::eval::{close, values_close, EvalContext};
use penumbra_graph::nodes::{library, PortType};
use penumbra_graph::test_support::{is_special, required_inputs, setting_variants};
use penumbra_graph::{single_node_graph, PreviewOptions, Value, ValueType};
use penumbra_shader::ShaderCompiler;
use serde_json::{json, Map, Value as J};

fn obj(v: J) -> Map<String, J> {
    v.as_object().cloned().unwrap_or_default()
}

fn compile_all_outputs(
    compiler: &mut ShaderCompiler,
    node_type: &str,
    settings: Map<String, J>,
    inputs: &[(&str, Value)],
) -> usize {
    let graph = single_node_graph(node_type, settings.clone(), inputs)
        .unwrap_or_else(|e| panic!("{node_type} {settings:?} {inputs:?}: {e}"));
    let n = graph.node("node").unwrap();
    let spec = graph.nodes[n].spec.clone().unwrap();
    let mut compiled = 0;
    for (i, port) in spec.outputs.iter().enumerate() {
        let preview = penumbra_graph::compile_preview_with(
            &graph,
            PreviewOptions {
                node: "node",
                port: Some(&port.name),
                keep_alpha: i % 2 == 0,
            },
        )
        .unwrap_or_else(|e| panic!("{node_type} {settings:?} port {}: {e}", port.name));
        let pass = &preview.asset.passes[0];
        for key in pass.declared_variants() {
            compiler
                .compile(&preview.asset, pass, &key, &[])
                .unwrap_or_else(|e| {
                    panic!(
                        "{node_type} {settings:?} {inputs:?} port {} [{key}]: {e}\n{}",
                        port.name, pass.source
                    )
                });
            compiled += 1;
        }
    }
    compiled
}

#[test]
fn every_node_compiles_for_every_setting_and_width() {
    let mut compiler = ShaderCompiler::new().unwrap();
    let mut count = 0;
    for def in library().iter().filter(|d| !is_special(d.name)) {
        for settings in setting_variants(def.name) {
            let inputs = required_inputs(def.name);
            count += compile_all_outputs(&mut compiler, def.name, settings.clone(), &inputs);
            // Dynamic nodes: every width through their first dynamic input.
            let graph = single_node_graph(def.name, settings.clone(), &inputs).unwrap();
            let spec = graph.nodes[graph.node("node").unwrap()]
                .spec
                .clone()
                .unwrap();
            if !inputs.is_empty() {
                continue;
            }
            if let Some(port) = spec.inputs.iter().find(|p| p.ty == PortType::Dynamic) {
                for width in 1..=4 {
                    let v = Value::splat(ValueType::vector(width), 0.25);
                    count += compile_all_outputs(
                        &mut compiler,
                        def.name,
                        settings.clone(),
                        &[(&port.name, v)],
                    );
                }
            }
        }
    }
    // Multiply with matrices: matrix x vector, vector x matrix, matrix x matrix, scalar x matrix.
    let m3 = Value::Matrix3([[1.0, 0.0, 0.0], [0.0, 2.0, 0.0], [0.0, 0.0, 3.0]]);
    let m4 = Value::Matrix4([
        [1.0, 0.0, 0.0, 0.0],
        [0.0, 1.0, 0.0, 0.0],
        [0.0, 0.0, 1.0, 0.0],
        [1.0, 2.0, 3.0, 1.0],
    ]);
    for (a, b) in [
        (m3, Value::Vector3([1.0, 1.0, 1.0])),
        (Value::Vector3([1.0, 1.0, 1.0]), m3),
        (m4, Value::Vector4([1.0, 1.0, 1.0, 1.0])),
        (m4, m3),
        (Value::Float(2.0), m4),
        (m4, Value::Vector3([1.0, 2.0, 3.0])),
    ] {
        count += compile_all_outputs(&mut compiler, "Multiply", Map::new(), &[("A", a), ("B", b)]);
    }
    assert!(count > 400, "{count}");
}

fn eval(node_type: &str, settings: J, inputs: &[(&str, Value)], port: &str) -> Value {
    let graph =
        single_node_graph(node_type, obj(settings), inputs).unwrap_or_else(|e| panic!("{e}"));
    graph
        .evaluate("node", port, &EvalContext::default())
        .unwrap_or_else(|e| panic!("{node_type}: {e}"))
}

fn f(x: f32) -> Value {
    Value::Float(x)
}
fn v3(x: f32, y: f32, z: f32) -> Value {
    Value::Vector3([x, y, z])
}

#[track_caller]
fn expect(got: Value, want: Value) {
    assert!(values_close(&got, &want), "got {got:?}, want {want:?}");
}

#[test]
fn math_references_and_edge_cases() {
    let none = json!({});
    // Power: exp2(B * log2(A)).
    expect(
        eval(
            "Power",
            none.clone(),
            &[("A", f(2.0)), ("B", f(-1.0))],
            "Out",
        ),
        f(0.5),
    );
    expect(
        eval(
            "Power",
            none.clone(),
            &[("A", f(0.0)), ("B", f(-1.0))],
            "Out",
        ),
        f(f32::INFINITY),
    );
    expect(
        eval(
            "Power",
            none.clone(),
            &[("A", f(-2.0)), ("B", f(2.0))],
            "Out",
        ),
        f(f32::NAN),
    );
    expect(
        eval(
            "Power",
            none.clone(),
            &[("A", f(0.0)), ("B", f(2.0))],
            "Out",
        ),
        f(0.0),
    );
    // Defaults: A = 0, B = 2.
    expect(eval("Power", none.clone(), &[("A", f(3.0))], "Out"), f(9.0));
    expect(
        eval("SquareRoot", none.clone(), &[("In", f(-1.0))], "Out"),
        f(f32::NAN),
    );
    expect(
        eval(
            "Divide",
            none.clone(),
            &[("A", f(1.0)), ("B", f(0.0))],
            "Out",
        ),
        f(f32::INFINITY),
    );
    expect(
        eval(
            "Divide",
            none.clone(),
            &[("A", f(0.0)), ("B", f(0.0))],
            "Out",
        ),
        f(f32::NAN),
    );
    expect(
        eval("Reciprocal", none.clone(), &[("In", f(0.0))], "Out"),
        f(f32::INFINITY),
    );
    expect(
        eval("Reciprocal", none.clone(), &[("In", f(-4.0))], "Out"),
        f(-0.25),
    );
    expect(
        eval(
            "OneMinus",
            none.clone(),
            &[("In", v3(0.25, 1.0, 2.0))],
            "Out",
        ),
        v3(0.75, 0.0, -1.0),
    );
    expect(
        eval("Negate", none.clone(), &[("In", f(0.5))], "Out"),
        f(-0.5),
    );
    expect(
        eval(
            "Absolute",
            none.clone(),
            &[("In", v3(-1.0, 0.0, 2.0))],
            "Out",
        ),
        v3(1.0, 0.0, 2.0),
    );
    // Subtract defaults A = B = 1.
    expect(eval("Subtract", none.clone(), &[], "Out"), f(0.0));
    // Minimum / Maximum / Clamp (Min > Max gives Max).
    expect(
        eval("Minimum", none.clone(), &[("A", f(3.0))], "Out"),
        f(1.0),
    );
    expect(
        eval("Maximum", none.clone(), &[("A", f(-3.0))], "Out"),
        f(1.0),
    );
    expect(
        eval("Clamp", none.clone(), &[("In", f(2.0))], "Out"),
        f(1.0),
    );
    expect(
        eval(
            "Clamp",
            none.clone(),
            &[("In", f(0.5)), ("Min", f(0.8)), ("Max", f(0.2))],
            "Out",
        ),
        f(0.2),
    );
    expect(
        eval(
            "Saturate",
            none.clone(),
            &[("In", v3(-1.0, 0.5, 3.0))],
            "Out",
        ),
        v3(0.0, 0.5, 1.0),
    );
    // Lerp / InverseLerp (equal edges: (T - A) / 0).
    expect(
        eval(
            "Lerp",
            none.clone(),
            &[("A", f(2.0)), ("B", f(4.0)), ("T", f(0.25))],
            "Out",
        ),
        f(2.5),
    );
    expect(
        eval(
            "Lerp",
            none.clone(),
            &[("A", f(0.0)), ("B", f(1.0)), ("T", f(2.0))],
            "Out",
        ),
        f(2.0),
    );
    expect(
        eval(
            "InverseLerp",
            none.clone(),
            &[("A", f(2.0)), ("B", f(4.0)), ("T", f(3.0))],
            "Out",
        ),
        f(0.5),
    );
    expect(
        eval(
            "InverseLerp",
            none.clone(),
            &[("A", f(1.0)), ("B", f(1.0)), ("T", f(2.0))],
            "Out",
        ),
        f(f32::INFINITY),
    );
    expect(
        eval(
            "InverseLerp",
            none.clone(),
            &[("A", f(1.0)), ("B", f(1.0)), ("T", f(1.0))],
            "Out",
        ),
        f(f32::NAN),
    );
    // Remap: defaults In -1, InMinMax (-1, 1), OutMinMax (0, 1).
    expect(eval("Remap", none.clone(), &[], "Out"), f(0.0));
    expect(
        eval("Remap", none.clone(), &[("In", f(0.5))], "Out"),
        f(0.75),
    );
    expect(
        eval(
            "Remap",
            none.clone(),
            &[
                ("In", f(5.0)),
                ("InMinMax", Value::Vector2([0.0, 10.0])),
                ("OutMinMax", Value::Vector2([1.0, -1.0])),
            ],
            "Out",
        ),
        f(0.0),
    );
    // Step: In >= Edge gives 1 (equal edge included).
    expect(
        eval(
            "Step",
            none.clone(),
            &[("Edge", f(0.5)), ("In", f(0.5))],
            "Out",
        ),
        f(1.0),
    );
    expect(
        eval(
            "Step",
            none.clone(),
            &[("Edge", f(0.5)), ("In", f(0.4))],
            "Out",
        ),
        f(0.0),
    );
    // Smoothstep, including equal edges (0 below, 1 above, NaN exactly at the edge).
    expect(
        eval("Smoothstep", none.clone(), &[("In", f(0.5))], "Out"),
        f(0.5),
    );
    expect(
        eval("Smoothstep", none.clone(), &[("In", f(0.25))], "Out"),
        f(0.15625),
    );
    expect(
        eval(
            "Smoothstep",
            none.clone(),
            &[("Edge1", f(1.0)), ("Edge2", f(1.0)), ("In", f(2.0))],
            "Out",
        ),
        f(1.0),
    );
    expect(
        eval(
            "Smoothstep",
            none.clone(),
            &[("Edge1", f(1.0)), ("Edge2", f(1.0)), ("In", f(0.0))],
            "Out",
        ),
        f(0.0),
    );
    // Rounding family: Round is half-to-even, Fraction is x - floor(x).
    expect(
        eval("Round", none.clone(), &[("In", v3(2.5, 3.5, -0.5))], "Out"),
        v3(2.0, 4.0, -0.0),
    );
    expect(
        eval("Fraction", none.clone(), &[("In", f(-0.25))], "Out"),
        f(0.75),
    );
    expect(
        eval("Floor", none.clone(), &[("In", f(-0.5))], "Out"),
        f(-1.0),
    );
    expect(
        eval("Ceiling", none.clone(), &[("In", f(-0.5))], "Out"),
        f(-0.0),
    );
    // Modulo keeps A's sign (truncated, HLSL fmod); B = 0 is NaN.
    expect(
        eval(
            "Modulo",
            none.clone(),
            &[("A", f(-3.5)), ("B", f(2.0))],
            "Out",
        ),
        f(-1.5),
    );
    expect(
        eval(
            "Modulo",
            none.clone(),
            &[("A", f(1.0)), ("B", f(0.0))],
            "Out",
        ),
        f(f32::NAN),
    );
    // Exponential / Log.
    expect(
        eval(
            "Exponential",
            json!({"base": "Base2"}),
            &[("In", f(3.0))],
            "Out",
        ),
        f(8.0),
    );
    expect(
        eval("Exponential", none.clone(), &[("In", f(1.0))], "Out"),
        f(std::f32::consts::E),
    );
    expect(
        eval(
            "Log",
            json!({"base": "Base10"}),
            &[("In", f(1000.0))],
            "Out",
        ),
        f(3.0),
    );
    expect(
        eval("Log", none.clone(), &[("In", f(0.0))], "Out"),
        f(f32::NEG_INFINITY),
    );
    expect(
        eval("Log", json!({"base": "Base2"}), &[("In", f(-1.0))], "Out"),
        f(f32::NAN),
    );
    // Posterize: floor(In / (1 / Steps)) * (1 / Steps); Steps 0 is NaN.
    expect(
        eval("Posterize", none.clone(), &[("In", f(0.6))], "Out"),
        f(0.5),
    );
    expect(
        eval(
            "Posterize",
            none.clone(),
            &[("In", f(0.6)), ("Steps", f(0.0))],
            "Out",
        ),
        f(f32::NAN),
    );
    expect(
        eval(
            "Sine",
            none.clone(),
            &[("In", f(std::f32::consts::FRAC_PI_2))],
            "Out",
        ),
        f(1.0),
    );
    expect(
        eval("Cosine", none.clone(), &[("In", f(0.0))], "Out"),
        f(1.0),
    );
}

#[test]
fn dynamic_vectors_resolve_in_nodes() {
    let none = json!({});
    // vector4 and vector3 resolve to vector3 (the vector4 is truncated).
    let out = eval(
        "Add",
        none.clone(),
        &[
            ("A", Value::Vector4([1.0, 2.0, 3.0, 4.0])),
            ("B", v3(1.0, 1.0, 1.0)),
        ],
        "Out",
    );
    expect(out, v3(2.0, 3.0, 4.0));
    // A float promotes to every channel.
    let out = eval(
        "Multiply",
        none.clone(),
        &[("A", v3(1.0, 2.0, 3.0)), ("B", f(2.0))],
        "Out",
    );
    expect(out, v3(2.0, 4.0, 6.0));
    // Only floats: float.
    let graph = single_node_graph("Add", Map::new(), &[("A", f(1.0))]).unwrap();
    assert_eq!(graph.nodes[0].output_types[0], ValueType::Float);
    // Unset dynamic inputs do not take part: A vector2 and a default B give vector2.
    let graph = single_node_graph("Add", Map::new(), &[("A", Value::Vector2([1.0, 2.0]))]).unwrap();
    assert_eq!(graph.nodes[0].output_types[0], ValueType::Vector2);
    // Fixed ports promote narrower vectors with (0, 0, 0, 1) padding: NormalUnpack takes a vector4.
    let out = eval(
        "NormalUnpack",
        none.clone(),
        &[("In", v3(1.0, 0.5, 0.5))],
        "Out",
    );
    expect(out, v3(1.0, 0.0, 0.0));
    let out = eval(
        "Split",
        none.clone(),
        &[("In", Value::Vector2([0.5, 0.25]))],
        "A",
    );
    expect(out, f(0.0));
}

#[test]
fn vector_references() {
    let none = json!({});
    expect(
        eval(
            "DotProduct",
            none.clone(),
            &[("A", v3(1.0, 2.0, 3.0)), ("B", v3(4.0, 5.0, 6.0))],
            "Out",
        ),
        f(32.0),
    );
    expect(
        eval(
            "CrossProduct",
            none.clone(),
            &[("A", v3(1.0, 0.0, 0.0)), ("B", v3(0.0, 1.0, 0.0))],
            "Out",
        ),
        v3(0.0, 0.0, 1.0),
    );
    expect(
        eval(
            "Normalize",
            none.clone(),
            &[("In", v3(3.0, 0.0, 4.0))],
            "Out",
        ),
        v3(0.6, 0.0, 0.8),
    );
    // A zero vector normalizes to NaN.
    expect(
        eval(
            "Normalize",
            none.clone(),
            &[("In", v3(0.0, 0.0, 0.0))],
            "Out",
        ),
        v3(f32::NAN, f32::NAN, f32::NAN),
    );
    expect(
        eval("Length", none.clone(), &[("In", v3(3.0, 0.0, 4.0))], "Out"),
        f(5.0),
    );
    expect(
        eval(
            "Distance",
            none.clone(),
            &[("A", v3(1.0, 1.0, 1.0)), ("B", v3(1.0, 4.0, 5.0))],
            "Out",
        ),
        f(5.0),
    );
    expect(
        eval(
            "Reflect",
            none.clone(),
            &[("In", v3(1.0, -1.0, 0.0)), ("Normal", v3(0.0, 1.0, 0.0))],
            "Out",
        ),
        v3(1.0, 1.0, 0.0),
    );
    // Fresnel: pow(1 - saturate(dot(normalize(N), normalize(V))), Power).
    expect(
        eval(
            "FresnelEffect",
            none.clone(),
            &[
                ("Normal", v3(0.0, 0.0, 2.0)),
                ("ViewDir", v3(0.0, 1.0, 1.0)),
                ("Power", f(2.0)),
            ],
            "Out",
        ),
        f((1.0 - std::f32::consts::FRAC_1_SQRT_2).powi(2)),
    );
    // Facing away: saturate clamps the dot to 0, so the rim is 1.
    expect(
        eval(
            "FresnelEffect",
            none.clone(),
            &[
                ("Normal", v3(0.0, 0.0, 1.0)),
                ("ViewDir", v3(0.0, 0.0, -1.0)),
                ("Power", f(5.0)),
            ],
            "Out",
        ),
        f(1.0),
    );
    // Normal Blend: flat + flat is flat in both modes.
    for mode in ["default", "reoriented"] {
        expect(
            eval("NormalBlend", json!({"mode": mode}), &[], "Out"),
            v3(0.0, 0.0, 1.0),
        );
    }
    let d = eval(
        "NormalBlend",
        none.clone(),
        &[("A", v3(0.2, 0.0, 1.0)), ("B", v3(0.0, 0.2, 1.0))],
        "Out",
    );
    let n = glam::Vec3::new(0.2, 0.2, 1.0).normalize();
    expect(d, v3(n.x, n.y, n.z));
    expect(
        eval(
            "NormalStrength",
            none.clone(),
            &[("In", v3(0.5, 0.5, 0.5)), ("Strength", f(0.0))],
            "Out",
        ),
        v3(0.0, 0.0, 1.0),
    );
    expect(
        eval(
            "NormalStrength",
            none.clone(),
            &[("In", v3(0.5, 0.5, 0.5)), ("Strength", f(2.0))],
            "Out",
        ),
        v3(1.0, 1.0, 0.5),
    );
    expect(
        eval(
            "Swizzle",
            json!({"mask": "bgr"}),
            &[("In", Value::Vector4([1.0, 2.0, 3.0, 4.0]))],
            "Out",
        ),
        v3(3.0, 2.0, 1.0),
    );
    expect(
        eval(
            "Combine",
            none.clone(),
            &[("R", f(1.0)), ("G", f(2.0))],
            "RG",
        ),
        Value::Vector2([1.0, 2.0]),
    );
    // Transform: identity object and a camera at (0, 0, 3) looking down -Z.
    expect(
        eval(
            "Transform",
            json!({"from": "world", "to": "view", "conversion": "position"}),
            &[("In", v3(0.0, 0.0, 0.0))],
            "Out",
        ),
        v3(0.0, 0.0, -3.0),
    );
    expect(
        eval(
            "Transform",
            json!({"from": "view", "to": "world", "conversion": "position"}),
            &[("In", v3(0.0, 0.0, -3.0))],
            "Out",
        ),
        v3(0.0, 0.0, 0.0),
    );
    expect(
        eval(
            "Transform",
            json!({"from": "tangent", "to": "world", "conversion": "direction"}),
            &[("In", v3(0.0, 0.0, 1.0))],
            "Out",
        ),
        v3(0.0, 0.0, 1.0),
    );
    expect(
        eval(
            "Transform",
            json!({"from": "world", "to": "tangent", "conversion": "direction"}),
            &[("In", v3(1.0, 0.0, 0.0))],
            "Out",
        ),
        v3(1.0, 0.0, 0.0),
    );
}

#[test]
fn colour_references() {
    let none = json!({});
    let hsv = eval(
        "ColorspaceConversion",
        json!({"from": "rgb", "to": "hsv"}),
        &[("In", v3(1.0, 0.0, 0.0))],
        "Out",
    );
    expect(hsv, v3(0.0, 1.0, 1.0));
    let rgb = eval(
        "ColorspaceConversion",
        json!({"from": "hsv", "to": "rgb"}),
        &[("In", v3(1.0 / 3.0, 1.0, 0.5))],
        "Out",
    );
    expect(rgb, v3(0.0, 0.5, 0.0));
    // The HSV value of a grey is the grey (the cel shader's ramp coordinate).
    let v = eval(
        "ColorspaceConversion",
        json!({"from": "rgb", "to": "hsv"}),
        &[("In", v3(0.3, 0.3, 0.3))],
        "Out",
    );
    assert!(close(v.channels()[2], 0.3) && close(v.channels()[1], 0.0));
    let lin = eval(
        "ColorspaceConversion",
        json!({"from": "rgb", "to": "linear"}),
        &[("In", v3(0.5, 0.04, 1.0))],
        "Out",
    );
    expect(lin, v3(0.21404114, 0.04 / 12.92, 1.0));
    let srgb = eval(
        "ColorspaceConversion",
        json!({"from": "linear", "to": "rgb"}),
        &[("In", v3(0.21404114, 0.0, 1.0))],
        "Out",
    );
    expect(srgb, v3(0.5, 0.0, 1.0));
    // Blend with Opacity 0 is Base; Overwrite with Opacity 1 is Blend.
    expect(
        eval(
            "Blend",
            json!({"mode": "Screen"}),
            &[("Base", f(0.3)), ("Blend", f(0.6)), ("Opacity", f(0.0))],
            "Out",
        ),
        f(0.3),
    );
    expect(
        eval(
            "Blend",
            json!({"mode": "Overwrite"}),
            &[("Base", f(0.3)), ("Blend", f(0.6))],
            "Out",
        ),
        f(0.6),
    );
    expect(
        eval(
            "Blend",
            json!({"mode": "Screen"}),
            &[("Base", f(0.5)), ("Blend", f(0.5))],
            "Out",
        ),
        f(0.75),
    );
    expect(
        eval(
            "Blend",
            json!({"mode": "Multiply"}),
            &[("Base", v3(0.5, 1.0, 0.0)), ("Blend", f(0.5))],
            "Out",
        ),
        v3(0.25, 0.5, 0.0),
    );
    // Burn with Base 0 divides by zero: 1 - 0.5 / 0.
    expect(
        eval(
            "Blend",
            json!({"mode": "Burn"}),
            &[("Base", f(0.0)), ("Blend", f(0.5))],
            "Out",
        ),
        f(f32::NEG_INFINITY),
    );
    // Hue by 120 degrees: red to green. Unity's Hue uses e = 1e-4 in its RGB-to-HSV step, so the
    // saturation of pure red is 1 / 1.0001 and the other channels keep 1 - 1 / 1.0001.
    let e = 1.0 - 1.0 / 1.0001;
    expect(
        eval(
            "Hue",
            none.clone(),
            &[("In", v3(1.0, 0.0, 0.0)), ("Offset", f(120.0))],
            "Out",
        ),
        v3(e, 1.0, e),
    );
    expect(
        eval(
            "Hue",
            json!({"range": "normalized"}),
            &[("In", v3(1.0, 0.0, 0.0)), ("Offset", f(1.0 / 3.0))],
            "Out",
        ),
        v3(e, 1.0, e),
    );
    // Saturation 0 is the luma grey; Contrast 1 is identity.
    let g = eval(
        "Saturation",
        none.clone(),
        &[("In", v3(1.0, 0.0, 0.0)), ("Saturation", f(0.0))],
        "Out",
    );
    expect(g, v3(0.2126729, 0.2126729, 0.2126729));
    expect(
        eval(
            "Contrast",
            none.clone(),
            &[("In", v3(0.1, 0.5, 0.9))],
            "Out",
        ),
        v3(0.1, 0.5, 0.9),
    );
    let mid = 0.5f32.powf(2.2);
    expect(
        eval(
            "Contrast",
            none.clone(),
            &[("In", v3(0.1, 0.5, 0.9)), ("Contrast", f(0.0))],
            "Out",
        ),
        v3(mid, mid, mid),
    );
}

#[test]
fn utility_and_input_references() {
    let none = json!({});
    expect(
        eval(
            "Branch",
            none.clone(),
            &[
                ("Predicate", Value::Boolean(true)),
                ("True", f(2.0)),
                ("False", f(3.0)),
            ],
            "Out",
        ),
        f(2.0),
    );
    expect(
        eval(
            "Branch",
            none.clone(),
            &[("False", v3(1.0, 2.0, 3.0))],
            "Out",
        ),
        v3(1.0, 2.0, 3.0),
    );
    assert_eq!(
        eval(
            "Comparison",
            json!({"operation": "LessOrEqual"}),
            &[("A", f(1.0)), ("B", f(1.0))],
            "Out"
        ),
        Value::Boolean(true)
    );
    assert_eq!(
        eval(
            "Comparison",
            json!({"operation": "Greater"}),
            &[("A", f(1.0)), ("B", f(1.0))],
            "Out"
        ),
        Value::Boolean(false)
    );
    expect(
        eval(
            "Redirect",
            none.clone(),
            &[("In", v3(1.0, 2.0, 3.0))],
            "Out",
        ),
        v3(1.0, 2.0, 3.0),
    );
    let ctx = EvalContext::default();
    let graph = single_node_graph("UV", Map::new(), &[]).unwrap();
    expect(
        graph.evaluate("node", "Out", &ctx).unwrap(),
        Value::Vector4([0.5, 0.5, 0.0, 0.0]),
    );
    let graph = single_node_graph("ScreenPosition", Map::new(), &[]).unwrap();
    let s = graph.evaluate("node", "Out", &ctx).unwrap().channels();
    assert!(close(s[0], 0.5) && close(s[1], 0.5), "{s:?}");
    let graph = single_node_graph("ViewDirection", obj(json!({"space": "tangent"})), &[]).unwrap();
    expect(
        graph.evaluate("node", "Out", &ctx).unwrap(),
        v3(0.0, 0.0, 1.0),
    );
    let graph = single_node_graph("Vector4", Map::new(), &[("X", f(1.0)), ("W", f(4.0))]).unwrap();
    expect(
        graph.evaluate("node", "Out", &ctx).unwrap(),
        Value::Vector4([1.0, 0.0, 0.0, 4.0]),
    );
    // Nodes that sample textures have no CPU reference, and say so.
    let graph = single_node_graph("SampleTexture2D", Map::new(), &[]).unwrap();
    let e = graph.evaluate("node", "RGBA", &ctx).unwrap_err();
    assert!(e.contains("no CPU reference"), "{e}");
}

#[test]
fn preview_colours_follow_shader_graph() {
    use penumbra_graph::eval::preview_color;
    assert_eq!(preview_color(&f(0.25), false), [0.25, 0.25, 0.25, 1.0]);
    assert_eq!(
        preview_color(&Value::Vector2([0.1, 0.2]), false),
        [0.1, 0.2, 0.0, 1.0]
    );
    assert_eq!(
        preview_color(&v3(0.1, 0.2, 0.3), false),
        [0.1, 0.2, 0.3, 1.0]
    );
    assert_eq!(
        preview_color(&Value::Vector4([0.1, 0.2, 0.3, 0.4]), false),
        [0.1, 0.2, 0.3, 1.0]
    );
    assert_eq!(
        preview_color(&Value::Vector4([0.1, 0.2, 0.3, 0.4]), true),
        [0.1, 0.2, 0.3, 0.4]
    );
    // The generated preview code follows the same rules.
    let graph = single_node_graph("Vector2", Map::new(), &[("X", f(0.1))]).unwrap();
    let p = penumbra_graph::compile_preview(&graph, "node").unwrap();
    assert!(
        p.asset.passes[0]
            .source
            .contains("surface.preview = vec4<f32>(node_Out, 0.0, 1.0);"),
        "{}",
        p.asset.passes[0].source
    );
    assert!(!p.preview_3d);
    let graph = single_node_graph("Position", Map::new(), &[]).unwrap();
    assert!(
        penumbra_graph::compile_preview(&graph, "node")
            .unwrap()
            .preview_3d
    );
}

#[test]
fn docs_describe_every_node() {
    let docs = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../../docs/nodes.md"))
        .unwrap();
    let documented: Vec<&str> = docs
        .lines()
        .filter_map(|l| l.strip_prefix("### "))
        .flat_map(|h| h.split(" / "))
        .map(str::trim)
        .collect();
    for def in library() {
        assert!(
            documented.contains(&def.name),
            "docs/nodes.md has no `### {}` section",
            def.name
        );
    }
}
