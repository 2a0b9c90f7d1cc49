//! Property test: random well-typed graphs built from the node library (random node types,
//! random vector widths, edges between float/vector ports, constants including zero, negative,
//! huge, tiny and subnormal values) compile to WGSL that naga_oil composes and naga validates,
//! for the shader and for the preview of every node.
//!
//! Any float or vector output may feed any float or vector input (Shader Graph's promotion and
//! truncation rules), so every generated graph is well typed; a compile error is a failure, as
//! is a variant naga rejects. A failing case found later becomes an explicit test in this file,
//! with the graph proptest prints.

use std::collections::HashMap;
use std::path::PathBuf;

use penumbra_graph::nodes::{library, PortDefault, PortType, Settings};
use penumbra_graph::{Value, ValueType};
use penumbra_shader::ShaderCompiler;
use proptest::prelude::*;
use serde_json::json;

/// Node types whose ports, with default settings, are all floats or vectors (no textures,
/// samplers, matrices or booleans, which only specific sources can feed), and whose unconnected
/// inputs need nothing.
fn numeric_nodes() -> Vec<(&'static str, Vec<String>, Vec<String>)> {
    let numeric = |ty: PortType| match ty {
        PortType::Dynamic => true,
        PortType::Fixed(t) => matches!(
            t,
            ValueType::Float | ValueType::Vector2 | ValueType::Vector3 | ValueType::Vector4
        ),
        _ => false,
    };
    let empty = serde_json::Map::new();
    library()
        .iter()
        .filter(|d| {
            !matches!(
                d.name,
                "Property" | "Keyword" | "CustomFunction" | "SubGraph" | "Redirect"
                // Its mask must fit its input's width: a rule of its own, tested in nodes.rs.
                | "Swizzle"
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
            ok.then(|| {
                (
                    d.name,
                    spec.inputs.iter().map(|p| p.name.clone()).collect(),
                    spec.outputs.iter().map(|p| p.name.clone()).collect(),
                )
            })
        })
        .collect()
}

/// A constant worth trying: the edges of f32 as well as ordinary values.
fn scalar() -> impl Strategy<Value = f32> {
    prop_oneof![
        3 => -10.0f32..10.0,
        1 => Just(0.0f32),
        1 => Just(-0.0f32),
        1 => Just(1.0f32),
        1 => Just(-1.0f32),
        1 => Just(1e30f32),
        1 => Just(-1e30f32),
        1 => Just(f32::MAX),
        1 => Just(f32::MIN),
        1 => Just(1e-30f32),
        1 => Just(f32::MIN_POSITIVE),
        1 => Just(1e-45f32),
        1 => -1e6f32..1e6,
    ]
}

fn constant() -> impl Strategy<Value = Value> {
    (1usize..=4, prop::collection::vec(scalar(), 4)).prop_map(|(width, v)| match width {
        1 => Value::Float(v[0]),
        2 => Value::Vector2([v[0], v[1]]),
        3 => Value::Vector3([v[0], v[1], v[2]]),
        _ => Value::Vector4([v[0], v[1], v[2], v[3]]),
    })
}

/// One input port's source: unconnected (its default), a constant, or an edge from an earlier
/// node (by index modulo how many precede) and one of its outputs.
#[derive(Debug, Clone)]
enum Source {
    Default,
    Constant(Value),
    Edge(usize, usize),
}

fn source() -> impl Strategy<Value = Source> {
    prop_oneof![
        1 => Just(Source::Default),
        2 => constant().prop_map(Source::Constant),
        3 => (any::<usize>(), any::<usize>()).prop_map(|(n, o)| Source::Edge(n, o)),
    ]
}

/// (node type index, sources for up to 4 inputs) per node.
fn graph_shape() -> impl Strategy<Value = Vec<(usize, Vec<Source>)>> {
    prop::collection::vec((any::<usize>(), prop::collection::vec(source(), 4)), 1..8)
}

fn build(shape: &[(usize, Vec<Source>)]) -> String {
    let pool = numeric_nodes();
    let mut nodes = Vec::new();
    let mut edges = Vec::new();
    let mut outputs_of: Vec<&[String]> = Vec::new();
    for (i, (type_index, sources)) in shape.iter().enumerate() {
        let (name, inputs, outputs) = &pool[type_index % pool.len()];
        let mut constants = serde_json::Map::new();
        for (port, source) in inputs.iter().zip(sources) {
            match source {
                Source::Default => {}
                Source::Constant(v) => {
                    constants.insert(port.clone(), v.to_json());
                }
                Source::Edge(_, _) if i == 0 => {}
                Source::Edge(n, o) => {
                    let from = n % i;
                    let out = &outputs_of[from][o % outputs_of[from].len()];
                    edges.push(
                        json!({"from": format!("n{from}.{out}"), "to": format!("n{i}.{port}")}),
                    );
                }
            }
        }
        nodes.push(json!({"id": format!("n{i}"), "type": name, "inputs": constants}));
        outputs_of.push(outputs);
    }
    let last = shape.len() - 1;
    let doc = json!({
        "format": 1,
        "kind": "unlit",
        "nodes": nodes,
        "edges": edges,
        "outputs": {"BaseColor": format!("n{last}.{}", outputs_of[last][0])},
    });
    serde_json::to_string_pretty(&doc).expect("JSON")
}

/// Compiles the graph and every node's preview, and validates every variant; `Err` says what
/// failed, with the generated WGSL.
fn check(text: &str, compiler: &mut ShaderCompiler) -> Result<usize, String> {
    let files: HashMap<PathBuf, String> = HashMap::new();
    let graph = penumbra_graph::parse(text, "prop.graph.json".as_ref(), &files)
        .map_err(|e| format!("does not resolve: {e}"))?;
    let mut assets =
        vec![penumbra_graph::compile(&graph).map_err(|e| format!("does not compile: {e}"))?];
    for node in &graph.nodes {
        assets.push(
            penumbra_graph::compile_preview(&graph, &node.id)
                .map_err(|e| format!("preview of {} does not compile: {e}", node.id))?,
        );
    }
    let mut variants = 0;
    for compiled in &assets {
        for pass in &compiled.asset.passes {
            for key in pass.declared_variants() {
                compiler
                    .compile(&compiled.asset, pass, &key, &[])
                    .map_err(|e| {
                        format!("{} [{key}]: {e}\n{}", compiled.asset.name, pass.source)
                    })?;
                variants += 1;
            }
        }
    }
    Ok(variants)
}

proptest! {
    // 300 graphs of up to 8 nodes: under 10 s on one core in the test profile.
    // Failing cases become explicit tests in this file rather than a regressions file.
    #![proptest_config(ProptestConfig {
        cases: 300,
        failure_persistence: None,
        ..ProptestConfig::default()
    })]

    #[test]
    fn random_graphs_compile_to_valid_wgsl(shape in graph_shape()) {
        let text = build(&shape);
        thread_local! {
            static COMPILER: std::cell::RefCell<ShaderCompiler> =
                std::cell::RefCell::new(ShaderCompiler::new().expect("the shader library compiles"));
        }
        let result = COMPILER.with(|c| check(&text, &mut c.borrow_mut()));
        prop_assert!(result.is_ok(), "{}\n---- graph ----\n{text}", result.unwrap_err());
    }
}
